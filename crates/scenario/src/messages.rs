//! The protobuf messages of a run, period by period: what the MCAP log (module `log`) writes
//! and the live view (module `live`) serves, so that both carry the same channels.
//!
//! Units and frames as in [`crate::write_mcap`]: SI, world frame z up; t in s from the start of
//! the run; numbers on the log's [`Grid`].

use std::error::Error;

use foxglove::schemas::{FrameTransforms, SceneUpdate};
use foxglove::Encode;
use prost::Message;

use crate::grid::Grid;
use crate::{proto, view, Run, Sample, Scenario};

/// The channels, in the order a log declares them: topic, and whether its schema is the
/// project's own (`stancekit.*`, the `FileDescriptorSet` of module `proto`) or Foxglove's.
pub(crate) const CHANNELS: [(&str, Schema); 13] = [
    (
        "/stancekit/joint_states",
        Schema::Own("stancekit.JointState"),
    ),
    ("/stancekit/com", Schema::Own("stancekit.Com")),
    (
        "/stancekit/contact_forces",
        Schema::Own("stancekit.ContactForces"),
    ),
    ("/stancekit/kappa", Schema::Own("stancekit.Kappa")),
    ("/stancekit/polygon", Schema::Own("stancekit.RunPolygon")),
    ("/stancekit/events", Schema::Own("stancekit.Event")),
    ("/tf", Schema::FrameTransforms),
    ("/view/robot", Schema::SceneUpdate),
    ("/view/environment", Schema::SceneUpdate),
    ("/view/forces", Schema::SceneUpdate),
    ("/view/com", Schema::SceneUpdate),
    ("/view/polygon", Schema::SceneUpdate),
    ("/view/target_polygon", Schema::SceneUpdate),
];

/// A channel's schema.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Schema {
    /// A `stancekit.*` message by name.
    Own(&'static str),
    /// `foxglove.FrameTransforms`.
    FrameTransforms,
    /// `foxglove.SceneUpdate`.
    SceneUpdate,
}

impl Schema {
    /// (name, encoding, data) of the schema.
    pub(crate) fn definition(self) -> Result<(String, String, Vec<u8>), Box<dyn Error>> {
        let foxglove = |s: Option<foxglove::Schema>, name: &str| {
            s.map(|s| (s.name, s.encoding, s.data.into_owned()))
                .ok_or_else(|| format!("{name} has no schema").into())
        };
        match self {
            Self::Own(name) => Ok((
                name.to_owned(),
                "protobuf".to_owned(),
                proto::descriptor_set(),
            )),
            Self::FrameTransforms => {
                foxglove(FrameTransforms::get_schema(), "foxglove.FrameTransforms")
            }
            Self::SceneUpdate => foxglove(SceneUpdate::get_schema(), "foxglove.SceneUpdate"),
        }
    }
}

/// Where a message goes: (topic, time s, encoded message).
pub(crate) type Emit<'e> = dyn FnMut(&str, f64, &[u8]) -> Result<(), Box<dyn Error>> + 'e;

/// Entries of `v` on `grid`, as f32 and f64 for the protobuf messages: non-finite ones become 0
/// and are counted in `bad`.
fn f32s(grid: Grid, v: &[f64], bad: &mut usize) -> Vec<f32> {
    v.iter()
        .map(|&x| {
            if x.is_finite() {
                #[allow(clippy::cast_possible_truncation)]
                let y = grid.x(x) as f32;
                if y.is_finite() {
                    return y;
                }
            }
            *bad += 1;
            0.0
        })
        .collect()
}

fn f64s(grid: Grid, v: &[f64], bad: &mut usize) -> Vec<f64> {
    v.iter()
        .map(|&x| {
            if x.is_finite() {
                grid.x(x)
            } else {
                *bad += 1;
                0.0
            }
        })
        .collect()
}

/// The polygon and its CoM rows, as last sent.
type Sent = (Vec<[f64; 2]>, Vec<usize>, Vec<usize>);

/// Encodes a run's messages period by period, remembering what it sent (the polygon is sent
/// when it changes, the target polygon when a phase starts).
pub(crate) struct Encoder<'a> {
    sc: &'a Scenario,
    grid: Grid,
    frames: view::RobotFrames,
    data: rbd::Data,
    names: Vec<String>,
    contact_frames: Vec<Option<rbd::FrameId>>,
    /// The plane the polygons are drawn in (m, world z): the lowest contact at the start.
    ground: f64,
    last_polygon: Option<Sent>,
    last_phase: Option<usize>,
    /// Non-finite numbers sent as 0 so far.
    pub(crate) bad: usize,
}

impl<'a> Encoder<'a> {
    pub(crate) fn new(sc: &'a Scenario, grid: Grid) -> Self {
        let model = &sc.model;
        let ground = sc
            .file
            .contacts
            .iter()
            .map(|c| c.position[2])
            .fold(f64::INFINITY, f64::min);
        Self {
            sc,
            grid,
            frames: view::RobotFrames::new(model),
            data: rbd::Data::new(model),
            names: model
                .joints
                .iter()
                .skip(1)
                .map(|j| j.name.clone())
                .collect(),
            contact_frames: sc
                .file
                .contacts
                .iter()
                .map(|c| model.link(&c.frame))
                .collect(),
            ground: if ground.is_finite() { ground } else { 0.0 },
            last_polygon: None,
            last_phase: None,
            bad: 0,
        }
    }

    /// What does not change during a run, at time `t`: the fixed link frames, the robot's shapes
    /// and the environment's solids.
    pub(crate) fn fixed(&self, t: f64, emit: &mut Emit<'_>) -> Result<(), Box<dyn Error>> {
        emit("/tf", t, &self.frames.fixed(t).encode_to_vec())?;
        emit(
            "/view/robot",
            t,
            &view::robot(&self.sc.model, &self.frames, t).encode_to_vec(),
        )?;
        emit(
            "/view/environment",
            t,
            &view::environment(&self.sc.file.environment, t).encode_to_vec(),
        )
    }

    /// An event's message.
    pub(crate) fn event(&self, t: f64, text: &str) -> Vec<u8> {
        proto::Event {
            t: self.grid.x(t),
            text: text.to_owned(),
        }
        .encode_to_vec()
    }

    /// Whether sample `s` starts a phase that [`Encoder::period`] has not sent yet (it then
    /// sends the phase's target polygon).
    pub(crate) fn starts_phase(&self, s: &Sample) -> bool {
        self.last_phase != Some(s.phase)
    }

    /// What a run's messages end with, at the run's last time: a count of the non-finite values
    /// sent as 0 (if any) and the reason the run stopped early (if it did), as events.
    pub(crate) fn closing(&self, run: &Run, emit: &mut Emit<'_>) -> Result<(), Box<dyn Error>> {
        let t_end = run.samples.last().map_or(0.0, |s| s.t);
        if self.bad > 0 {
            let text = format!("{} non-finite values were written as 0", self.bad);
            emit("/stancekit/events", t_end, &self.event(t_end, &text))?;
        }
        if let Some(fail) = &run.failure {
            let text = format!("run stopped: {fail}");
            emit("/stancekit/events", t_end, &self.event(t_end, &text))?;
        }
        Ok(())
    }

    /// The target polygon of the phase (the one it ends in), as `/view/target_polygon` sends it.
    pub(crate) fn target(&self, t: f64, target: &[[f64; 2]]) -> Vec<u8> {
        let mut u = view::target(t, target, self.ground);
        self.grid.scene(&mut u);
        u.encode_to_vec()
    }

    /// Every message of one period's sample `s`: `target` is the polygon its phase ends in (sent
    /// when the phase starts).
    #[allow(clippy::too_many_lines)]
    pub(crate) fn period(
        &mut self,
        run: &Run,
        s: &Sample,
        target: &[[f64; 2]],
        emit: &mut Emit<'_>,
    ) -> Result<(), Box<dyn Error>> {
        let grid = self.grid;
        let t = s.t;
        // The messages' own time field on the grid; the records' log time stays exact (ns).
        let tg = grid.x(t);
        let mut bad = 0;
        if self.starts_phase(s) {
            self.last_phase = Some(s.phase);
            emit("/view/target_polygon", t, &self.target(t, target))?;
        }
        emit(
            "/stancekit/joint_states",
            t,
            &proto::JointState {
                t: tg,
                names: self.names.clone(),
                position: f32s(grid, &s.q, &mut bad),
                velocity: f32s(grid.velocity(), &s.v, &mut bad),
                effort: f32s(grid.effort(), &s.tau, &mut bad),
                reference: f32s(grid, &s.q_ref, &mut bad),
            }
            .encode_to_vec(),
        )?;
        emit(
            "/stancekit/com",
            t,
            &proto::Com {
                t: tg,
                com: f64s(grid, &s.com, &mut bad),
                com_reference: f64s(grid, &s.com_ref, &mut bad),
            }
            .encode_to_vec(),
        )?;
        emit(
            "/stancekit/contact_forces",
            t,
            &proto::ContactForces {
                t: tg,
                names: run.contacts.clone(),
                measured: f64s(grid, &s.measured, &mut bad),
                commanded: f64s(grid, &s.commanded, &mut bad),
                active: s.active.clone(),
            }
            .encode_to_vec(),
        )?;
        emit(
            "/stancekit/kappa",
            t,
            &proto::Kappa {
                t: tg,
                kappa: f64s(grid, &[s.kappa], &mut bad)[0],
                phase: u32::try_from(s.phase).unwrap_or(u32::MAX),
                phase_name: run.phase_names.get(s.phase).cloned().unwrap_or_default(),
                slack: f64s(grid, &[s.slack], &mut bad)[0],
                depth: [s.depth]
                    .into_iter()
                    .filter(|d| d.is_finite())
                    .map(|d| grid.x(d))
                    .collect(),
                depth_reference: [s.depth_ref]
                    .into_iter()
                    .filter(|d| d.is_finite())
                    .map(|d| grid.x(d))
                    .collect(),
            }
            .encode_to_vec(),
        )?;
        let changed = self
            .last_polygon
            .as_ref()
            .is_none_or(|(p, r, a)| p != &s.polygon || r != &s.com_rows || a != &s.com_rows_active);
        if changed {
            self.last_polygon = Some((
                s.polygon.clone(),
                s.com_rows.clone(),
                s.com_rows_active.clone(),
            ));
            let finite: Vec<[f64; 2]> = s
                .polygon
                .iter()
                .filter(|p| p.iter().all(|x| x.is_finite()))
                .copied()
                .collect();
            let as_u32 = |v: &[usize]| -> Vec<u32> {
                v.iter().filter_map(|&k| u32::try_from(k).ok()).collect()
            };
            emit(
                "/stancekit/polygon",
                t,
                &proto::RunPolygon {
                    t: tg,
                    kappa: f64s(grid, &[s.kappa], &mut bad)[0],
                    x: f32s(
                        grid,
                        &finite.iter().map(|p| p[0]).collect::<Vec<_>>(),
                        &mut bad,
                    ),
                    y: f32s(
                        grid,
                        &finite.iter().map(|p| p[1]).collect::<Vec<_>>(),
                        &mut bad,
                    ),
                    com_rows: as_u32(&s.com_rows),
                    com_rows_active: as_u32(&s.com_rows_active),
                }
                .encode_to_vec(),
            )?;
            let mut u = view::polygons(t, &finite, &s.com_rows, &s.com_rows_active, self.ground);
            grid.scene(&mut u);
            emit("/view/polygon", t, &u.encode_to_vec())?;
        }
        // Link frames and contact places at the simulated q (skipped for a q the kinematics
        // refuse: the run's own checks report it).
        let model = &self.sc.model;
        if rbd::forward_kinematics(model, &mut self.data, &s.q).is_ok() {
            let mut f = self.frames.moving(model, &self.data, t);
            grid.frames(&mut f);
            emit("/tf", t, &f.encode_to_vec())?;
            let places: Vec<view::ContactPlace> = self
                .contact_frames
                .iter()
                .map(|f| {
                    f.map_or(
                        view::ContactPlace {
                            origin: nalgebra::Vector3::zeros(),
                            normal: nalgebra::Vector3::z(),
                        },
                        |f| {
                            let x = rbd::frame_placement(model, &self.data, f);
                            view::ContactPlace {
                                origin: x.translation,
                                normal: x.rotation.column(2).into_owned(),
                            }
                        },
                    )
                })
                .collect();
            let weight = (run.mass * run.gravity).max(f64::MIN_POSITIVE);
            let mut u = view::forces(t, &places, &s.measured, &s.commanded, &s.active, weight);
            grid.scene(&mut u);
            emit("/view/forces", t, &u.encode_to_vec())?;
        }
        let mut u = view::com(t, &s.com, &s.com_ref, self.ground);
        grid.scene(&mut u);
        self.bad += bad;
        emit("/view/com", t, &u.encode_to_vec())
    }
}

//! The MCAP log of a run, zstd chunks, the scenario file and the URDF attached. Written to a
//! temporary file and renamed, also for a failed run.
//!
//! Encoding (format version 2, the default): protobuf. Foxglove's own messages with the schemas
//! Foxglove publishes, which its 3D panel shows with no set-up: `/tf` (`foxglove.FrameTransforms`:
//! every link's frame each control period, parented as in [`crate::view`]), `/view/robot` (the
//! URDF's collision shapes on those frames, once), `/view/environment` (the solids, once),
//! `/view/forces` (measured and commanded normal forces as arrows, each period), `/view/com`
//! (simulated and reference CoM and the ground projection, each period), `/view/polygon` (the
//! polygon at κ, the edges with CoM rows and the active ones, when it changes),
//! `/view/target_polygon` (the polygon the phase ends in, when a phase starts): all
//! `foxglove.SceneUpdate`. The project's own messages (`stancekit.*`, module
//! `proto`, schema written as a `FileDescriptorSet`): `/stancekit/joint_states` (names, position
//! rad, velocity rad/s, effort N m, the controller's reference; the base as q's first 7 entries,
//! Pinocchio's conventions), `/stancekit/com` (m, world), `/stancekit/contact_forces` (normal
//! forces N, measured and commanded, and whether each contact is active), `/stancekit/kappa` (κ,
//! phase, CoM row slack m/s, CoM depth in the polygon m), `/stancekit/polygon` (vertices at κ and
//! the CoM rows, when it changes), `/stancekit/events`.
//!
//! [`LogEncoding::Json`] writes format version 1 instead: the same own channels as JSON with JSON
//! Schemas (every period, polygon included) and `/view/polygon` as JSON.

use crate::grid::Grid;
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::Path;

use serde_json::{json, Value};

use crate::{Run, Scenario, ScenarioError};

fn schema(title: &str, fields: &[&str]) -> String {
    let props: serde_json::Map<String, Value> = fields
        .iter()
        .map(|k| ((*k).to_owned(), json!({})))
        .collect();
    json!({"title": title, "type": "object", "properties": props, "required": fields,
           "$comment": "stancekit simulation log, format version 1: see crates/scenario/src/log.rs"})
    .to_string()
}

fn finite(v: &[f64]) -> Vec<Option<f64>> {
    v.iter().map(|x| x.is_finite().then_some(*x)).collect()
}

/// How a log's messages are encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LogEncoding {
    /// Protobuf with Foxglove's schemas and the project's own (format version 2), every number
    /// that changes between periods rounded to a multiple of 2⁻¹⁶ of its SI unit (15 µm,
    /// 15 µrad, 15 µN; the joint arrays' velocities to 2⁻¹² and efforts to 2⁻¹⁰; module `grid`),
    /// so that the log compresses.
    #[default]
    Protobuf,
    /// [`LogEncoding::Protobuf`] with every digit.
    ProtobufExact,
    /// JSON with JSON Schemas (format version 1: no link frames, robot, forces or CoM scenes).
    Json,
}

/// Writes the run's log to `path` (atomically) in protobuf ([`LogEncoding::Protobuf`]).
///
/// # Errors
/// [`ScenarioError::Write`] if the folder is not writable.
pub fn write_mcap(run: &Run, scenario: &Scenario, path: &Path) -> Result<(), ScenarioError> {
    write_mcap_as(run, scenario, path, LogEncoding::Protobuf)
}

/// Writes the run's log to `path` (atomically) in `encoding`.
///
/// # Errors
/// [`ScenarioError::Write`] if the folder is not writable.
pub fn write_mcap_as(
    run: &Run,
    scenario: &Scenario,
    path: &Path,
    encoding: LogEncoding,
) -> Result<(), ScenarioError> {
    let err = |e: &dyn std::fmt::Display| ScenarioError::Write {
        path: path.to_owned(),
        message: e.to_string(),
    };
    files::write_atomic_with(path, |f| match encoding {
        LogEncoding::Protobuf => write_protobuf(run, scenario, BufWriter::new(f), Grid::DEFAULT),
        LogEncoding::ProtobufExact => write_protobuf(run, scenario, BufWriter::new(f), Grid::EXACT),
        LogEncoding::Json => write_to(run, scenario, BufWriter::new(f)),
    })
    .map_err(|e| match e {
        files::AtomicWriteError::File(e) => err(&e.detail()),
        files::AtomicWriteError::Write(e) => err(&files::describe_write_error(e.as_ref())),
    })?;
    Ok(())
}

#[allow(clippy::too_many_lines)]
fn write_to<W: std::io::Write + std::io::Seek>(
    run: &Run,
    sc: &Scenario,
    w: W,
) -> Result<(), Box<dyn std::error::Error>> {
    let options = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .profile("")
        .library(format!("stancekit {}", env!("CARGO_PKG_VERSION")));
    let mut writer = options.create(w)?;
    let mut ids: BTreeMap<&str, u16> = BTreeMap::new();
    let own: [(&str, &str, &[&str]); 6] = [
        (
            "/stancekit/joint_states",
            "stancekit.JointState",
            &["t", "names", "position", "velocity", "effort", "reference"],
        ),
        (
            "/stancekit/com",
            "stancekit.Com",
            &["t", "com", "com_reference"],
        ),
        (
            "/stancekit/contact_forces",
            "stancekit.ContactForces",
            &["t", "names", "measured", "commanded", "active"],
        ),
        (
            "/stancekit/kappa",
            "stancekit.Kappa",
            &[
                "t",
                "kappa",
                "phase",
                "phase_name",
                "slack",
                "depth",
                "depth_reference",
            ],
        ),
        (
            "/stancekit/polygon",
            "stancekit.RunPolygon",
            &["t", "kappa", "vertices"],
        ),
        ("/stancekit/events", "stancekit.Event", &["t", "text"]),
    ];
    for (topic, name, fields) in own {
        let sid = writer.add_schema(name, "jsonschema", schema(name, fields).as_bytes())?;
        ids.insert(
            topic,
            writer.add_channel(sid, topic, "json", &BTreeMap::new())?,
        );
    }
    let (scene_name, scene_schema) = library::foxglove::SCHEMAS[0];
    let sid = writer.add_schema(scene_name, "jsonschema", scene_schema.as_bytes())?;
    ids.insert(
        "/view/polygon",
        writer.add_channel(sid, "/view/polygon", "json", &BTreeMap::new())?,
    );

    write_metadata(&mut writer, run, "1")?;

    let names: Vec<String> = sc
        .model
        .joints
        .iter()
        .skip(1)
        .map(|j| j.name.clone())
        .collect();
    let mut seq = 0u32;
    let mut put = |writer: &mut mcap::Writer<W>,
                   topic: &str,
                   t: f64,
                   v: &Value|
     -> Result<(), Box<dyn std::error::Error>> {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let ns = (t * 1e9).round() as u64;
        seq += 1;
        let header = mcap::records::MessageHeader {
            channel_id: ids[topic],
            sequence: seq,
            log_time: ns,
            publish_time: ns,
        };
        writer.write_to_known_channel(&header, &serde_json::to_vec(v)?)?;
        Ok(())
    };
    let mut events = run.events.iter().peekable();
    for s in &run.samples {
        while let Some(e) = events.next_if(|e| e.t <= s.t) {
            put(
                &mut writer,
                "/stancekit/events",
                e.t,
                &json!({"t": e.t, "text": e.text}),
            )?;
        }
        put(
            &mut writer,
            "/stancekit/joint_states",
            s.t,
            &json!({
                "t": s.t, "names": names, "position": finite(&s.q), "velocity": finite(&s.v), "effort": finite(&s.tau), "reference": finite(&s.q_ref)
            }),
        )?;
        put(
            &mut writer,
            "/stancekit/com",
            s.t,
            &json!({"t": s.t, "com": finite(&s.com), "com_reference": finite(&s.com_ref)}),
        )?;
        put(
            &mut writer,
            "/stancekit/contact_forces",
            s.t,
            &json!({
                "t": s.t, "names": run.contacts, "measured": finite(&s.measured), "commanded": finite(&s.commanded), "active": s.active
            }),
        )?;
        put(
            &mut writer,
            "/stancekit/kappa",
            s.t,
            &json!({
                "t": s.t, "kappa": s.kappa, "phase": s.phase, "phase_name": run.phase_names[s.phase], "slack": s.slack,
                "depth": s.depth.is_finite().then_some(s.depth), "depth_reference": s.depth_ref.is_finite().then_some(s.depth_ref)
            }),
        )?;
        put(
            &mut writer,
            "/stancekit/polygon",
            s.t,
            &json!({"t": s.t, "kappa": s.kappa, "vertices": s.polygon}),
        )?;
        let entity =
            library::foxglove::polygon_entity(s.t, "polygon", &s.polygon, 0.0, [0.2, 0.4, 0.9]);
        put(
            &mut writer,
            "/view/polygon",
            s.t,
            &library::foxglove::scene_update(&[entity]),
        )?;
    }
    for e in events {
        put(
            &mut writer,
            "/stancekit/events",
            e.t,
            &json!({"t": e.t, "text": e.text}),
        )?;
    }
    if let Some(fail) = &run.failure {
        let t = run.samples.last().map_or(0.0, |s| s.t);
        put(
            &mut writer,
            "/stancekit/events",
            t,
            &json!({"t": t, "text": format!("run stopped: {fail}")}),
        )?;
    }
    attach(&mut writer, sc)?;
    writer.finish()?;
    Ok(())
}

fn write_metadata<W: std::io::Write + std::io::Seek>(
    writer: &mut mcap::Writer<W>,
    run: &Run,
    version: &str,
) -> Result<(), Box<dyn std::error::Error>> {
    let mut meta: BTreeMap<String, String> = BTreeMap::new();
    meta.insert("format_version".into(), version.into());
    meta.insert("generator".into(), "stancekit".into());
    meta.insert("generator_version".into(), env!("CARGO_PKG_VERSION").into());
    meta.insert("kind".into(), "simulation".into());
    meta.insert("scenario".into(), run.name.clone());
    meta.insert("units".into(), "SI: m, kg, N, N m, s, rad".into());
    meta.insert(
        "frame".into(),
        "world, z up, gravity along -z; q and v in Pinocchio's conventions".into(),
    );
    meta.insert("mass".into(), format!("{}", run.mass));
    meta.insert("gravity".into(), format!("{}", run.gravity));
    meta.insert("control_dt".into(), format!("{}", run.control_dt));
    meta.insert("physics_dt".into(), format!("{}", run.physics_dt));
    meta.insert(
        "result".into(),
        run.failure.clone().unwrap_or_else(|| "completed".into()),
    );
    writer.write_metadata(&mcap::records::Metadata {
        name: "stancekit".into(),
        metadata: meta,
    })?;

    Ok(())
}

fn attach<W: std::io::Write + std::io::Seek>(
    writer: &mut mcap::Writer<W>,
    sc: &Scenario,
) -> Result<(), Box<dyn std::error::Error>> {
    let file_name = |p: &Path| {
        p.file_name().map_or_else(
            || p.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        )
    };
    writer.attach(&mcap::Attachment {
        log_time: 0,
        create_time: 0,
        name: file_name(&sc.path),
        media_type: if sc.path.extension().is_some_and(|e| e == "json") {
            "application/json".into()
        } else {
            "application/toml".into()
        },
        data: std::borrow::Cow::Borrowed(&sc.bytes),
    })?;
    writer.attach(&mcap::Attachment {
        log_time: 0,
        create_time: 0,
        name: file_name(&sc.robot.0),
        media_type: "application/xml".into(),
        data: std::borrow::Cow::Borrowed(&sc.robot.1),
    })?;
    Ok(())
}

fn write_protobuf<W: std::io::Write + std::io::Seek>(
    run: &Run,
    sc: &Scenario,
    w: W,
    grid: Grid,
) -> Result<(), Box<dyn std::error::Error>> {
    use crate::messages::{Encoder, CHANNELS};

    let options = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .profile("")
        .library(format!("stancekit {}", env!("CARGO_PKG_VERSION")));
    let mut writer = options.create(w)?;
    let mut ids: BTreeMap<&str, u16> = BTreeMap::new();
    let mut schemas: BTreeMap<String, u16> = BTreeMap::new();
    for (topic, schema) in CHANNELS {
        let (name, encoding, data) = schema.definition()?;
        let sid = if let Some(&sid) = schemas.get(&name) {
            sid
        } else {
            let sid = writer.add_schema(&name, &encoding, &data)?;
            schemas.insert(name, sid);
            sid
        };
        ids.insert(
            topic,
            writer.add_channel(sid, topic, "protobuf", &BTreeMap::new())?,
        );
    }
    write_metadata(&mut writer, run, "2")?;
    let mut seq = 0u32;
    let mut put = |topic: &str, t: f64, bytes: &[u8]| -> Result<(), Box<dyn std::error::Error>> {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let ns = (t.max(0.0) * 1e9).round() as u64;
        seq += 1;
        let header = mcap::records::MessageHeader {
            channel_id: *ids
                .get(topic)
                .ok_or_else(|| format!("no channel {topic}"))?,
            sequence: seq,
            log_time: ns,
            publish_time: ns,
        };
        writer.write_to_known_channel(&header, bytes)?;
        Ok(())
    };
    // Each phase's target polygon: the one its last period reached.
    let mut targets: BTreeMap<usize, &[[f64; 2]]> = BTreeMap::new();
    for s in &run.samples {
        targets.insert(s.phase, &s.polygon);
    }
    let mut enc = Encoder::new(sc, grid);
    let t0 = run.samples.first().map_or(0.0, |s| s.t);
    enc.fixed(t0, &mut put)?;
    let mut events = run.events.iter().peekable();
    for s in &run.samples {
        while let Some(e) = events.next_if(|e| e.t <= s.t) {
            put("/stancekit/events", e.t, &enc.event(e.t, &e.text))?;
        }
        let target = targets.get(&s.phase).copied().unwrap_or(&[]);
        enc.period(run, s, target, &mut put)?;
    }
    for e in events {
        put("/stancekit/events", e.t, &enc.event(e.t, &e.text))?;
    }
    enc.closing(run, &mut put)?;
    attach(&mut writer, sc)?;
    writer.finish()?;
    Ok(())
}

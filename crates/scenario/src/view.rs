//! What a run looks like in Foxglove's 3D panel, as Foxglove's own protobuf messages: the
//! robot's link frames (`foxglove.FrameTransforms`), its URDF collision shapes, the environment,
//! the contact forces, the CoM and the polygons (`foxglove.SceneUpdate`).
//!
//! Frames: `world` (z up) is the root. Each joint's child link is a frame parented on its parent
//! joint's link (`world` for the free flyer), moved every period; a link welded to another by a
//! fixed URDF joint is parented on the link it is welded to, once. Units: m, and forces drawn at
//! 1 m per m g of the robot.

use foxglove::schemas::{
    line_primitive, ArrowPrimitive, Color, CubePrimitive, CylinderPrimitive, FrameTransform,
    FrameTransforms, LinePrimitive, Point3, Pose, Quaternion, SceneEntity, SceneUpdate,
    SpherePrimitive, Timestamp, Vector3,
};
use nalgebra::{Matrix3, UnitQuaternion, Vector3 as V3};
use rbd::spatial::Se3;
use rbd::{Geometry, JointId, Model};

use crate::file::SolidFile;

/// The protobuf timestamp of `t` (s from the start of the run; negative or non-finite as 0).
pub(crate) fn stamp(t: f64) -> Timestamp {
    let t = if t.is_finite() && t > 0.0 { t } else { 0.0 };
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let ns = (t * 1e9).round().min(4.0e18) as u64;
    #[allow(clippy::cast_possible_truncation)]
    Timestamp::new(
        (ns / 1_000_000_000).min(u64::from(u32::MAX)) as u32,
        (ns % 1_000_000_000) as u32,
    )
}

fn v3(v: &V3<f64>) -> Vector3 {
    Vector3 {
        x: v.x,
        y: v.y,
        z: v.z,
    }
}

fn quat(r: &Matrix3<f64>) -> Quaternion {
    let q = UnitQuaternion::from_matrix(r);
    Quaternion {
        x: q.i,
        y: q.j,
        z: q.k,
        w: q.w,
    }
}

fn pose(x: &Se3) -> Pose {
    Pose {
        position: Some(v3(&x.translation)),
        orientation: Some(quat(&x.rotation)),
    }
}

fn color(rgb: [f64; 3], a: f64) -> Color {
    Color {
        r: rgb[0],
        g: rgb[1],
        b: rgb[2],
        a,
    }
}

fn entity(t: f64, frame: &str, id: &str) -> SceneEntity {
    SceneEntity {
        timestamp: Some(stamp(t)),
        frame_id: frame.to_owned(),
        id: id.to_owned(),
        ..Default::default()
    }
}

fn is_identity(x: &Se3) -> bool {
    x.translation.norm() <= 1e-12 && (x.rotation - Matrix3::identity()).amax() <= 1e-12
}

/// The robot's frame tree for `/tf`.
pub(crate) struct RobotFrames {
    /// Per joint: the frame of the link it moves (a link's name, or the joint's own for a joint
    /// whose link is welded with an offset), `world` for the universe.
    link: Vec<String>,
    /// Links welded with an offset: (parent frame, link, placement in the parent).
    welded: Vec<(String, String, Se3)>,
}

impl RobotFrames {
    pub(crate) fn new(model: &Model) -> Self {
        let mut link: Vec<String> = model.joints.iter().map(|j| j.name.clone()).collect();
        link[0] = "world".into();
        let mut main = vec![false; model.joints.len()];
        for f in &model.frames {
            let j = f.parent.index();
            if j > 0 && f.kind == rbd::FrameKind::Body && !main[j] && is_identity(&f.placement) {
                link[j].clone_from(&f.name);
                main[j] = true;
            }
        }
        let mut welded = Vec::new();
        for f in &model.frames {
            let j = f.parent.index();
            if f.kind == rbd::FrameKind::Body && f.name != link[j] && f.name != "world" {
                welded.push((link[j].clone(), f.name.clone(), f.placement));
            }
        }
        Self { link, welded }
    }

    /// The frame a joint's shapes are drawn in.
    pub(crate) fn of_joint(&self, j: JointId) -> &str {
        &self.link[j.index()]
    }

    fn transform(t: f64, parent: &str, child: &str, x: &Se3) -> FrameTransform {
        FrameTransform {
            timestamp: Some(stamp(t)),
            parent_frame_id: parent.to_owned(),
            child_frame_id: child.to_owned(),
            translation: Some(v3(&x.translation)),
            rotation: Some(quat(&x.rotation)),
        }
    }

    /// The welded links' constant transforms.
    pub(crate) fn fixed(&self, t: f64) -> FrameTransforms {
        FrameTransforms {
            transforms: self
                .welded
                .iter()
                .map(|(p, c, x)| Self::transform(t, p, c, x))
                .collect(),
        }
    }

    /// Every moving joint's link in its parent's, from `data`'s placements (after forward
    /// kinematics at the period's q).
    pub(crate) fn moving(&self, model: &Model, data: &rbd::Data, t: f64) -> FrameTransforms {
        FrameTransforms {
            transforms: (1..model.joints.len())
                .map(|j| {
                    let parent = model.joints[j].parent.index();
                    Self::transform(t, &self.link[parent], &self.link[j], &data.li_m_i[j])
                })
                .collect(),
        }
    }
}

/// The robot's URDF collision shapes, one entity per link frame (meshes are left out: this
/// project never loads them), drawn once and moved by `/tf`.
pub(crate) fn robot(model: &Model, frames: &RobotFrames, t: f64) -> SceneUpdate {
    let mut entities: Vec<SceneEntity> = Vec::new();
    let grey = color([0.72, 0.74, 0.78], 1.0);
    for s in &model.collisions {
        let frame = frames.of_joint(s.joint);
        let id = format!("robot/{}", s.link);
        let k = if let Some(k) = entities.iter().position(|e| e.id == id) {
            k
        } else {
            entities.push(entity(t, frame, &id));
            entities.len() - 1
        };
        let e = &mut entities[k];
        let p = pose(&s.placement);
        match &s.geometry {
            Geometry::Box { size } => e.cubes.push(CubePrimitive {
                pose: Some(p),
                size: Some(v3(size)),
                color: Some(grey),
            }),
            Geometry::Cylinder { radius, length } => e.cylinders.push(CylinderPrimitive {
                pose: Some(p),
                size: Some(Vector3 {
                    x: 2.0 * radius,
                    y: 2.0 * radius,
                    z: *length,
                }),
                bottom_scale: 1.0,
                top_scale: 1.0,
                color: Some(grey),
            }),
            Geometry::Sphere { radius } => e.spheres.push(SpherePrimitive {
                pose: Some(p),
                size: Some(Vector3 {
                    x: 2.0 * radius,
                    y: 2.0 * radius,
                    z: 2.0 * radius,
                }),
                color: Some(grey),
            }),
            Geometry::Capsule { radius, length } => {
                e.cylinders.push(CylinderPrimitive {
                    pose: Some(p),
                    size: Some(Vector3 {
                        x: 2.0 * radius,
                        y: 2.0 * radius,
                        z: *length,
                    }),
                    bottom_scale: 1.0,
                    top_scale: 1.0,
                    color: Some(grey),
                });
                for end in [-0.5, 0.5] {
                    let c = s.placement.act_point(&V3::new(0.0, 0.0, end * length));
                    e.spheres.push(SpherePrimitive {
                        pose: Some(Pose {
                            position: Some(v3(&c)),
                            orientation: Some(quat(&s.placement.rotation)),
                        }),
                        size: Some(Vector3 {
                            x: 2.0 * radius,
                            y: 2.0 * radius,
                            z: 2.0 * radius,
                        }),
                        color: Some(grey),
                    });
                }
            }
            Geometry::Mesh { .. } => {}
        }
    }
    SceneUpdate {
        deletions: Vec::new(),
        entities,
    }
}

/// The environment's solids in `world`.
pub(crate) fn environment(solids: &[SolidFile], t: f64) -> SceneUpdate {
    let brown = color([0.62, 0.55, 0.45], 0.85);
    let entities = solids
        .iter()
        .map(|s| {
            let mut e = entity(t, "world", &format!("environment/{}", s.name));
            let x = Se3::from_xyz_rpy(s.position, s.rpy);
            let p = Some(pose(&x));
            match s.shape.as_str() {
                "box" => {
                    let size = s.size.unwrap_or([0.0; 3]);
                    e.cubes.push(CubePrimitive {
                        pose: p,
                        size: Some(v3(&V3::from(size))),
                        color: Some(brown),
                    });
                }
                "cylinder" => {
                    let (r, l) = (s.radius.unwrap_or(0.0), s.length.unwrap_or(0.0));
                    e.cylinders.push(CylinderPrimitive {
                        pose: p,
                        size: Some(Vector3 {
                            x: 2.0 * r,
                            y: 2.0 * r,
                            z: l,
                        }),
                        bottom_scale: 1.0,
                        top_scale: 1.0,
                        color: Some(brown),
                    });
                }
                _ => {
                    let r = s.radius.unwrap_or(0.0);
                    e.spheres.push(SpherePrimitive {
                        pose: p,
                        size: Some(Vector3 {
                            x: 2.0 * r,
                            y: 2.0 * r,
                            z: 2.0 * r,
                        }),
                        color: Some(brown),
                    });
                }
            }
            e
        })
        .collect();
    SceneUpdate {
        deletions: Vec::new(),
        entities,
    }
}

/// An arrow from `from` along `dir` (unit) of `length` (m).
fn arrow(from: &V3<f64>, dir: &V3<f64>, length: f64, c: Color) -> ArrowPrimitive {
    // Foxglove's arrow points along its pose's +x.
    let rot = UnitQuaternion::rotation_between(&V3::x(), dir)
        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&V3::y_axis(), std::f64::consts::PI));
    let length = length.clamp(0.0, 10.0);
    ArrowPrimitive {
        pose: Some(Pose {
            position: Some(v3(from)),
            orientation: Some(Quaternion {
                x: rot.i,
                y: rot.j,
                z: rot.k,
                w: rot.w,
            }),
        }),
        shaft_length: 0.8 * length,
        shaft_diameter: 0.012,
        head_length: 0.2 * length,
        head_diameter: 0.03,
        color: Some(c),
    }
}

/// One contact's place for the force arrows: the frame's origin and its z axis (the normal),
/// world.
pub(crate) struct ContactPlace {
    pub(crate) origin: V3<f64>,
    pub(crate) normal: V3<f64>,
}

/// Measured (green) and commanded (orange) normal forces as arrows along each contact's normal
/// at its frame's origin, 1 m per m g (`weight`, N); the commanded arrow of a contact out of the
/// QP is left out.
pub(crate) fn forces(
    t: f64,
    places: &[ContactPlace],
    measured: &[f64],
    commanded: &[f64],
    active: &[bool],
    weight: f64,
) -> SceneUpdate {
    let mut e = entity(t, "world", "forces");
    for (i, p) in places.iter().enumerate() {
        let m = measured.get(i).copied().unwrap_or(0.0);
        let c = commanded.get(i).copied().unwrap_or(0.0);
        if m.is_finite() && m > 0.0 {
            e.arrows.push(arrow(
                &p.origin,
                &p.normal,
                m / weight,
                color([0.1, 0.7, 0.2], 0.9),
            ));
        }
        if c.is_finite() && c > 0.0 && active.get(i).copied().unwrap_or(false) {
            let beside = p.origin
                + 0.02
                    * p.normal
                        .cross(&V3::z())
                        .try_normalize(1e-9)
                        .unwrap_or(V3::x());
            e.arrows.push(arrow(
                &beside,
                &p.normal,
                c / weight,
                color([0.95, 0.55, 0.1], 0.9),
            ));
        }
    }
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![e],
    }
}

/// The simulated CoM (a red sphere), the controller's (a small blue one), and the simulated
/// CoM's vertical projection onto the polygons' plane z = `ground` (a line and a disc).
pub(crate) fn com(t: f64, com: &[f64; 3], reference: &[f64; 3], ground: f64) -> SceneUpdate {
    let mut e = entity(t, "world", "com");
    let ball = |c: &[f64; 3], d: f64, rgb: [f64; 3]| SpherePrimitive {
        pose: Some(Pose {
            position: Some(Vector3 {
                x: c[0],
                y: c[1],
                z: c[2],
            }),
            orientation: Some(Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 1.0,
            }),
        }),
        size: Some(Vector3 { x: d, y: d, z: d }),
        color: Some(color(rgb, 1.0)),
    };
    e.spheres.push(ball(com, 0.05, [0.85, 0.1, 0.1]));
    e.spheres.push(ball(reference, 0.03, [0.1, 0.3, 0.9]));
    e.cylinders.push(CylinderPrimitive {
        pose: Some(Pose {
            position: Some(Vector3 {
                x: com[0],
                y: com[1],
                z: ground,
            }),
            orientation: Some(Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 1.0,
            }),
        }),
        size: Some(Vector3 {
            x: 0.03,
            y: 0.03,
            z: 0.002,
        }),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: Some(color([0.85, 0.1, 0.1], 1.0)),
    });
    e.lines.push(LinePrimitive {
        r#type: line_primitive::Type::LineStrip as i32,
        pose: Some(pose(&Se3::identity())),
        thickness: 2.0,
        scale_invariant: true,
        points: vec![
            Point3 {
                x: com[0],
                y: com[1],
                z: com[2],
            },
            Point3 {
                x: com[0],
                y: com[1],
                z: ground,
            },
        ],
        color: Some(color([0.85, 0.1, 0.1], 0.6)),
        colors: Vec::new(),
        indices: Vec::new(),
    });
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![e],
    }
}

fn loop_line(points: &[[f64; 2]], z: f64, thickness: f64, c: Color) -> LinePrimitive {
    LinePrimitive {
        r#type: line_primitive::Type::LineLoop as i32,
        pose: Some(pose(&Se3::identity())),
        thickness,
        scale_invariant: true,
        points: points
            .iter()
            .map(|p| Point3 {
                x: p[0],
                y: p[1],
                z,
            })
            .collect(),
        color: Some(c),
        colors: Vec::new(),
        indices: Vec::new(),
    }
}

/// The phase's target polygon (grey) at z = `ground`.
pub(crate) fn target(t: f64, target: &[[f64; 2]], ground: f64) -> SceneUpdate {
    let mut e = entity(t, "world", "target");
    if target.len() >= 2 {
        e.lines.push(loop_line(
            target,
            ground + 0.002,
            1.5,
            color([0.5, 0.5, 0.5], 0.8),
        ));
    }
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![e],
    }
}

/// The polygon at κ (blue), and its edges that had a CoM row (orange) or an active one (red,
/// thicker), at z = `ground`. Edge e runs from vertex e to vertex e + 1.
pub(crate) fn polygons(
    t: f64,
    polygon: &[[f64; 2]],
    rows: &[usize],
    active: &[usize],
    ground: f64,
) -> SceneUpdate {
    let mut e = entity(t, "world", "polygon");
    let z = ground + 0.002;
    if polygon.len() >= 2 {
        e.lines
            .push(loop_line(polygon, z, 3.0, color([0.2, 0.4, 0.9], 1.0)));
    }
    let n = polygon.len();
    for (list, rgb, width) in [
        (rows, [0.95, 0.6, 0.1], 5.0),
        (active, [0.9, 0.1, 0.1], 8.0),
    ] {
        if n < 2 {
            break;
        }
        let mut points = Vec::new();
        for &k in list.iter().filter(|&&k| k < n) {
            for p in [polygon[k], polygon[(k + 1) % n]] {
                points.push(Point3 {
                    x: p[0],
                    y: p[1],
                    z: z + 0.001,
                });
            }
        }
        if !points.is_empty() {
            e.lines.push(LinePrimitive {
                r#type: line_primitive::Type::LineList as i32,
                pose: Some(pose(&Se3::identity())),
                thickness: width,
                scale_invariant: true,
                points,
                color: Some(color(rgb, 1.0)),
                colors: Vec::new(),
                indices: Vec::new(),
            });
        }
    }
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![e],
    }
}

//! Side views of the robot at the start of each phase and at the end of the run, drawn from the
//! URDF's collision shapes (as the paper's Fig. 7 and 9 show the robot), for the run's figure.
//!
//! View: the world's x (forward) to the right, z (up) upwards, looking along +y; each shape is
//! its outline in that plane (the convex hull of its projected corners and rims), in m.

use geom::{hull_points, Point2};
use nalgebra::Vector3;
use rbd::spatial::Se3;
use rbd::{Geometry, Model};

use crate::file::SolidFile;
use crate::{Run, Scenario};

/// One side view: when, what, and the outlines (m, world x and z) of the robot's shapes and of
/// the environment's solids.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// Time (s).
    pub t: f64,
    /// The phase it shows (its name), or "end".
    pub label: String,
    /// One closed outline per collision shape of the robot.
    pub robot: Vec<Vec<[f64; 2]>>,
    /// One closed outline per solid of the environment.
    pub environment: Vec<Vec<[f64; 2]>>,
}

/// Points of a shape in its own frame whose hull, projected, is its outline.
fn shape_points(g: &Geometry) -> Vec<Vector3<f64>> {
    let ring = |r: f64, z: f64| -> Vec<Vector3<f64>> {
        (0..16)
            .map(|k| {
                let a = f64::from(k) * std::f64::consts::TAU / 16.0;
                Vector3::new(r * a.cos(), r * a.sin(), z)
            })
            .collect()
    };
    let ball = |r: f64, z: f64| -> Vec<Vector3<f64>> {
        let mut v = ring(r, z);
        v.extend(ring(r, z).iter().map(|p| Vector3::new(p.x, 0.0, z + p.y)));
        v.extend(ring(r, z).iter().map(|p| Vector3::new(0.0, p.x, z + p.y)));
        v
    };
    match *g {
        Geometry::Box { size } => {
            let h = size / 2.0;
            (0..8)
                .map(|k| {
                    Vector3::new(
                        if k & 1 == 0 { -h.x } else { h.x },
                        if k & 2 == 0 { -h.y } else { h.y },
                        if k & 4 == 0 { -h.z } else { h.z },
                    )
                })
                .collect()
        }
        Geometry::Cylinder { radius, length } => {
            let mut v = ring(radius, -length / 2.0);
            v.extend(ring(radius, length / 2.0));
            v
        }
        Geometry::Capsule { radius, length } => {
            let mut v = ball(radius, -length / 2.0);
            v.extend(ball(radius, length / 2.0));
            v
        }
        Geometry::Sphere { radius } => ball(radius, 0.0),
        Geometry::Mesh { .. } => Vec::new(),
    }
}

/// The outline in the x-z plane of `points` placed by `x`.
fn outline(x: &Se3, points: &[Vector3<f64>]) -> Option<Vec<[f64; 2]>> {
    let projected: Vec<Point2<f64>> = points
        .iter()
        .map(|p| {
            let w = x.act_point(p);
            Point2::new(w.x, w.z)
        })
        .filter(|p| p.x.is_finite() && p.y.is_finite())
        .collect();
    let hull = hull_points(&projected, 1e-12);
    (hull.len() >= 3).then(|| hull.iter().map(|p| [p.x, p.y]).collect())
}

fn solid_outline(s: &SolidFile) -> Option<Vec<[f64; 2]>> {
    let g = match s.shape.as_str() {
        "box" => Geometry::Box {
            size: Vector3::from(s.size?),
        },
        "cylinder" => Geometry::Cylinder {
            radius: s.radius?,
            length: s.length?,
        },
        _ => Geometry::Sphere { radius: s.radius? },
    };
    outline(&Se3::from_xyz_rpy(s.position, s.rpy), &shape_points(&g))
}

/// The robot's outlines at configuration `q` (Pinocchio's), or none for a q the kinematics
/// refuse.
fn robot_outlines(model: &Model, data: &mut rbd::Data, q: &[f64]) -> Vec<Vec<[f64; 2]>> {
    if rbd::forward_kinematics(model, data, q).is_err() {
        return Vec::new();
    }
    model
        .collisions
        .iter()
        .filter_map(|s| {
            let x = data.o_m_i[s.joint.index()].compose(&s.placement);
            outline(&x, &shape_points(&s.geometry))
        })
        .collect()
}

/// Side views at the first period of each phase and at the run's last period.
#[must_use]
pub fn snapshots(run: &Run, scenario: &Scenario) -> Vec<Snapshot> {
    let model = &scenario.model;
    let mut data = rbd::Data::new(model);
    let environment: Vec<Vec<[f64; 2]>> = scenario
        .file
        .environment
        .iter()
        .filter_map(solid_outline)
        .collect();
    let mut picks: Vec<(usize, String)> = Vec::new();
    let mut last_phase = None;
    for (k, s) in run.samples.iter().enumerate() {
        if last_phase != Some(s.phase) {
            last_phase = Some(s.phase);
            let name = run.phase_names.get(s.phase).cloned().unwrap_or_default();
            picks.push((k, name));
        }
    }
    if let Some(k) = run.samples.len().checked_sub(1) {
        if picks.last().is_none_or(|p| p.0 != k) {
            picks.push((k, "end".into()));
        }
    }
    picks
        .into_iter()
        .map(|(k, label)| {
            let s = &run.samples[k];
            Snapshot {
                t: s.t,
                label,
                robot: robot_outlines(model, &mut data, &s.q),
                environment: environment.clone(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit box rotated 90° about y shows the same square; a cylinder along z of radius 0.1
    /// and length 0.4 shows a 0.2 × 0.4 rectangle from the side.
    #[test]
    fn outlines_of_boxes_and_cylinders() {
        let b = Geometry::Box {
            size: Vector3::new(1.0, 2.0, 0.5),
        };
        let o = outline(&Se3::identity(), &shape_points(&b)).unwrap();
        let (xs, zs): (Vec<f64>, Vec<f64>) = o.iter().map(|p| (p[0], p[1])).unzip();
        let span = |v: &[f64]| {
            v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                - v.iter().copied().fold(f64::INFINITY, f64::min)
        };
        assert!((span(&xs) - 1.0).abs() < 1e-12 && (span(&zs) - 0.5).abs() < 1e-12);
        let c = Geometry::Cylinder {
            radius: 0.1,
            length: 0.4,
        };
        let o = outline(
            &Se3::from_xyz_rpy([1.0, 0.0, 2.0], [0.0; 3]),
            &shape_points(&c),
        )
        .unwrap();
        let (xs, zs): (Vec<f64>, Vec<f64>) = o.iter().map(|p| (p[0], p[1])).unzip();
        assert!((span(&xs) - 0.2).abs() < 1e-12 && (span(&zs) - 0.4).abs() < 1e-12);
        assert!(zs.iter().all(|z| (1.8 - 1e-12..=2.2 + 1e-12).contains(z)));
    }
}

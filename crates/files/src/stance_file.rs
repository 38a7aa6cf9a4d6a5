//! The stance file structure (serde), shared by TOML and JSON.

use geom::{
    ComBound, Contact, Point2, Point3, Problem, Stance, StanceError, Vector2, Vector3,
    STANDARD_GRAVITY,
};
use serde::{Deserialize, Serialize};

/// A stance file: mass, gravity, contacts and CoM bounds. SI units, world frame z up.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StanceFile {
    /// Name of the stance.
    pub name: String,
    /// Robot mass (kg).
    pub mass: f64,
    /// Gravity magnitude (m/s²), along −z; default 9.81.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<f64>,
    /// The contacts.
    pub contacts: Vec<ContactFile>,
    /// Bounds on the CoM's horizontal position; all hold at once.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub com_bounds: Vec<ComBoundFile>,
}

/// One contact of a stance file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactFile {
    /// Unique name.
    pub name: String,
    /// Coulomb friction coefficient μ (exact cone ‖f_t‖ ≤ μ f_n).
    pub friction: f64,
    /// Contact points (m, world).
    #[serde(deserialize_with = "crate::exact::vec")]
    pub points: Vec<[f64; 3]>,
    /// One normal per point, from the environment into the robot.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::exact::option_vec"
    )]
    pub normals: Option<Vec<[f64; 3]>>,
    /// Instead of `normals`: one normal for every point.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::exact::option"
    )]
    pub normal: Option<[f64; 3]>,
    /// Limit on ‖Σ f_i‖ over this contact's points (N).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_force: Option<f64>,
    /// Limit on each world-axis component of the torque about `torque_point` (N m).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::exact::option"
    )]
    pub max_torque: Option<[f64; 3]>,
    /// Point the torque limit applies about (m, world); default the centroid of the points.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::exact::option"
    )]
    pub torque_point: Option<[f64; 3]>,
}

/// A CoM bound of a stance file, tagged by `shape`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "lowercase", deny_unknown_fields)]
pub enum ComBoundFile {
    /// ‖c − center‖ ≤ radius (m).
    Circle {
        /// Centre (m, world xy).
        #[serde(deserialize_with = "crate::exact::center")]
        center: [f64; 2],
        /// Radius (m).
        radius: f64,
    },
    /// |c_k − center_k| ≤ half_extents_k (m).
    Box {
        /// Centre (m, world xy).
        #[serde(deserialize_with = "crate::exact::center")]
        center: [f64; 2],
        /// Half extents (m).
        #[serde(deserialize_with = "crate::exact::half_extents")]
        half_extents: [f64; 2],
    },
}

impl ContactFile {
    fn into_contact(self, prefix: &str) -> Result<Contact, StanceError> {
        let normals: Vec<Vector3<f64>> = match (self.normals, self.normal) {
            (Some(_), Some(_)) => {
                return Err(StanceError {
                    field: format!("{prefix}.normal"),
                    problem: Problem::Conflict("normals"),
                })
            }
            (None, None) => {
                return Err(StanceError {
                    field: format!("{prefix}.normals"),
                    problem: Problem::Missing("normal"),
                })
            }
            (Some(ns), None) => ns.iter().map(|n| Vector3::from(*n)).collect(),
            (None, Some(n)) => vec![Vector3::from(n); self.points.len()],
        };
        Ok(Contact {
            name: self.name,
            friction: self.friction,
            points: self.points.iter().map(|p| Point3::from(*p)).collect(),
            normals,
            max_force: self.max_force,
            max_torque: self.max_torque.map(Vector3::from),
            torque_point: self.torque_point.map(Point3::from),
        })
    }
}

impl StanceFile {
    /// Converts to a validated [`Stance`].
    ///
    /// # Errors
    /// [`StanceError`] naming the field path and the problem.
    pub fn into_stance(self) -> Result<Stance, StanceError> {
        let contacts = self
            .contacts
            .into_iter()
            .enumerate()
            .map(|(i, c)| c.into_contact(&format!("contacts[{i}]")))
            .collect::<Result<Vec<_>, _>>()?;
        let com_bounds = self
            .com_bounds
            .into_iter()
            .map(|b| match b {
                ComBoundFile::Circle { center, radius } => ComBound::Circle {
                    center: Point2::from(center),
                    radius,
                },
                ComBoundFile::Box {
                    center,
                    half_extents,
                } => ComBound::Box {
                    center: Point2::from(center),
                    half_extents: Vector2::from(half_extents),
                },
            })
            .collect();
        let stance = Stance {
            name: self.name,
            mass: self.mass,
            gravity: self.gravity.unwrap_or(STANDARD_GRAVITY),
            contacts,
            com_bounds,
        };
        stance.validate()?;
        Ok(stance)
    }
}

impl From<&Stance> for StanceFile {
    fn from(s: &Stance) -> Self {
        let p3 = |p: &Point3<f64>| [p.x, p.y, p.z];
        StanceFile {
            name: s.name.clone(),
            mass: s.mass,
            gravity: Some(s.gravity),
            contacts: s
                .contacts
                .iter()
                .map(|c| ContactFile {
                    name: c.name.clone(),
                    friction: c.friction,
                    points: c.points.iter().map(p3).collect(),
                    normals: Some(c.normals.iter().map(|n| [n.x, n.y, n.z]).collect()),
                    normal: None,
                    max_force: c.max_force,
                    max_torque: c.max_torque.map(|t| [t.x, t.y, t.z]),
                    torque_point: c.torque_point.as_ref().map(p3),
                })
                .collect(),
            com_bounds: s
                .com_bounds
                .iter()
                .map(|b| match b {
                    ComBound::Circle { center, radius } => ComBoundFile::Circle {
                        center: [center.x, center.y],
                        radius: *radius,
                    },
                    ComBound::Box {
                        center,
                        half_extents,
                    } => ComBoundFile::Box {
                        center: [center.x, center.y],
                        half_extents: [half_extents.x, half_extents.y],
                    },
                })
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::{parse_stance, to_string, FileError, Format};
    use std::path::Path;

    const GOOD: &str = r#"
name = "stairs"
mass = 38.0
gravity = 9.81

[[contacts]]
name = "foot"
friction = 0.7
points = [[0.1, 0.05, 0.0], [-0.1, 0.05, 0.0], [-0.1, -0.05, 0.0]]
normal = [0, 0, 1]

[[contacts]]
name = "gripper"
friction = 0.7
points = [[0.3, 0.2, 0.9], [0.3, 0.22, 0.92]]
normals = [[0, -1, 0], [0, 0, -1]]
max_force = 1864.0
max_torque = [5.0, 5.0, 5.0]
torque_point = [0.3, 0.21, 0.91]

[[com_bounds]]
shape = "circle"
center = [0.3, 0.2]
radius = 1.0

[[com_bounds]]
shape = "box"
center = [0.0, 0.0]
half_extents = [1.0, 1.0]
"#;

    fn toml_err(text: &str) -> String {
        parse_stance(text, Format::Toml, Path::new("s.toml"))
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn good_file_round_trips_through_both_formats() {
        let s = parse_stance(GOOD, Format::Toml, Path::new("s.toml")).unwrap();
        assert_eq!(s.contacts.len(), 2);
        assert_eq!(s.com_bounds.len(), 2);
        assert_eq!(s.contacts[0].normals.len(), 3);
        for f in [Format::Toml, Format::Json] {
            let text = to_string(&s, f).unwrap();
            let back = parse_stance(&text, f, Path::new("x")).unwrap();
            assert_eq!(back, s);
        }
    }

    #[test]
    fn errors_name_file_line_and_field() {
        let e = toml_err(&GOOD.replace(
            "friction = 0.7\npoints = [[0.3",
            "friction = -1.0\npoints = [[0.3",
        ));
        assert_eq!(e, "s.toml:14: contacts[1].friction: must be >= 0, got -1");
        let e = toml_err(&GOOD.replace("mass = 38.0", "mass = nan"));
        assert_eq!(e, "s.toml:3: mass: must be finite, got NaN");
        let e = toml_err(&GOOD.replace(
            "normals = [[0, -1, 0], [0, 0, -1]]",
            "normals = [[0, -1, 0]]",
        ));
        assert!(
            e.contains("contacts[1].normals: must have one entry per point (2), got 1"),
            "{e}"
        );
        let e = toml_err(&GOOD.replace(
            "normals = [[0, -1, 0], [0, 0, -1]]",
            "normals = [[0, -1, 0], [0, 0, 0]]",
        ));
        assert!(
            e.starts_with("s.toml:16: contacts[1].normals[1]: must be a non-zero vector"),
            "{e}"
        );
        let e = toml_err(&GOOD.replace(
            "points = [[0.1, 0.05, 0.0], [-0.1, 0.05, 0.0], [-0.1, -0.05, 0.0]]",
            "points = []",
        ));
        assert!(e.contains("contacts[0].points: must not be empty"), "{e}");
        let e = toml_err(&GOOD.replace("radius = 1.0", "radius = -1.0"));
        assert!(e.contains("com_bounds[0].radius: must be > 0"), "{e}");
    }

    #[test]
    fn structural_errors_name_the_field() {
        let e = toml_err(&GOOD.replace("max_force = 1864.0", "max_force = 1864.0\ncolour = 3"));
        assert!(
            e.starts_with("s.toml:") && e.contains("contacts[1]") && e.contains("colour"),
            "{e}"
        );
        let e = toml_err(&GOOD.replace(
            "friction = 0.7\npoints = [[0.3",
            "friction = \"high\"\npoints = [[0.3",
        ));
        assert!(e.contains("contacts[1].friction"), "{e}");
        let e = toml_err(&GOOD.replace("shape = \"box\"", "shape = \"hexagon\""));
        assert!(e.contains("com_bounds[1]") && e.contains("hexagon"), "{e}");
        // A tagged bound's field names itself (serde's path stops at the bound).
        let e = toml_err(&GOOD.replace("center = [0.3, 0.2]", "center = [0.3, 0.2, 0.1]"));
        assert!(
            e.contains("com_bounds[0]: center: expected 2 numbers, got 3"),
            "{e}"
        );
        let e = toml_err(&GOOD.replace("half_extents = [1.0, 1.0]", "half_extents = [1.0]"));
        assert!(
            e.contains("com_bounds[1]: half_extents: expected 2 numbers, got 1"),
            "{e}"
        );
        let e = toml_err(&GOOD.replace(
            "max_torque = [5.0, 5.0, 5.0]",
            "max_torque = [5.0, 5.0, 5.0, 5.0]",
        ));
        assert!(
            e.contains("contacts[1].max_torque: expected 3 numbers, got 4"),
            "{e}"
        );
        let e = toml_err(&GOOD.replace("mass = 38.0", "mass = "));
        assert!(e.starts_with("s.toml:3:"), "{e}");
        let e = toml_err(&GOOD.replace("normal = [0, 0, 1]", ""));
        assert!(e.contains("contacts[0].normals: missing"), "{e}");
        let e = toml_err(&GOOD.replace(
            "normal = [0, 0, 1]",
            "normal = [0, 0, 1]\nnormals = [[0,0,1],[0,0,1],[0,0,1]]",
        ));
        assert!(
            e.contains("contacts[0].normal: conflicts with normals"),
            "{e}"
        );
    }

    #[test]
    fn json_errors_name_line_and_field() {
        let s = parse_stance(GOOD, Format::Toml, Path::new("s.toml")).unwrap();
        let text = to_string(&s, Format::Json)
            .unwrap()
            .replace("\"friction\": 0.7", "\"friction\": true");
        let e = parse_stance(&text, Format::Json, Path::new("s.json")).unwrap_err();
        let FileError::Parse { line, field, .. } = &e else {
            panic!("{e}")
        };
        assert!(line.is_some());
        assert_eq!(field, "contacts[0].friction");
        assert!(e.to_string().starts_with("s.json:"), "{e}");
    }
}

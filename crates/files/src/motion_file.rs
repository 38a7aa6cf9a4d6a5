//! Motion files: contacts defined once, then a list of stances naming their active contacts.

use std::collections::HashMap;

use geom::{Problem, Stance, StanceError, STANDARD_GRAVITY};
use serde::{Deserialize, Serialize};

use crate::{ComBoundFile, ContactFile, StanceFile};

/// Which outputs `stancekit precompute` makes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Output {
    /// For each stance and contact: the polygon without it (P_d) and the morph to it.
    Removals,
    /// For each stance and contact, when gammas are given: force-restricted polygons and κ-γ.
    Restricted,
    /// For each pair of consecutive stances: the morph between their polygons.
    Transitions,
}

/// Precompute settings of a motion file; each can be overridden on the command line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionSettings {
    /// Polygon precision (m²), default 1e-3.
    #[serde(default = "default_precision")]
    pub precision: f64,
    /// Force fractions γ for the restricted polygons (empty: none).
    #[serde(default)]
    pub gammas: Vec<f64>,
    /// Contacts that get restricted polygons (default, or empty: every contact).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub gamma_contacts: Vec<String>,
    /// Outputs to make (default: all).
    #[serde(default = "all_outputs")]
    pub outputs: Vec<Output>,
}

fn default_precision() -> f64 {
    1e-3
}

fn all_outputs() -> Vec<Output> {
    vec![Output::Removals, Output::Restricted, Output::Transitions]
}

impl Default for MotionSettings {
    fn default() -> Self {
        Self {
            precision: default_precision(),
            gammas: Vec::new(),
            gamma_contacts: Vec::new(),
            outputs: all_outputs(),
        }
    }
}

/// One stance of a motion: its name, active contacts and extra CoM bounds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionStanceFile {
    /// Name of the stance.
    pub name: String,
    /// Names of the active contacts (defined in the motion's `contacts`).
    pub contacts: Vec<String>,
    /// CoM bounds of this stance, added to the motion's.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub com_bounds: Vec<ComBoundFile>,
}

/// A motion file (TOML or JSON). SI units, world frame z up, gravity along −z.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionFile {
    /// Name of the motion.
    pub name: String,
    /// Robot mass (kg).
    pub mass: f64,
    /// Gravity (m/s²), default 9.81.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<f64>,
    /// Optional robot URDF (attached to the library byte for byte), relative to the motion file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
    /// Precompute settings.
    #[serde(default)]
    pub settings: MotionSettings,
    /// Every contact of the motion, defined once.
    pub contacts: Vec<ContactFile>,
    /// CoM bounds of every stance.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub com_bounds: Vec<ComBoundFile>,
    /// The stances, in order.
    pub stances: Vec<MotionStanceFile>,
}

/// A validated motion: full stances in order, and the settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    /// Name of the motion.
    pub name: String,
    /// The stances, in order; consecutive ones differ by exactly one contact.
    pub stances: Vec<Stance>,
    /// Precompute settings.
    pub settings: MotionSettings,
    /// Robot URDF path as written in the file, if any.
    pub robot: Option<String>,
}

impl MotionFile {
    /// Validates the motion and builds every stance.
    ///
    /// # Errors
    /// [`StanceError`] naming the field path: an unknown contact name, a stance that differs from
    /// the previous one by anything but one contact added or removed (naming both), bad values.
    pub fn into_motion(self) -> Result<Motion, StanceError> {
        let err = |field: String, problem: Problem| StanceError { field, problem };
        if self.stances.is_empty() {
            return Err(err("stances".into(), Problem::Empty));
        }
        let mut by_name: HashMap<&str, usize> = HashMap::new();
        for (i, c) in self.contacts.iter().enumerate() {
            if let Some(first) = by_name.insert(c.name.as_str(), i) {
                return Err(err(
                    format!("contacts[{i}].name"),
                    Problem::Duplicate {
                        first,
                        name: c.name.clone(),
                    },
                ));
            }
        }
        let s = &self.settings;
        if !(s.precision.is_finite() && s.precision > 0.0) {
            return Err(err(
                "settings.precision".into(),
                Problem::NotPositive(s.precision),
            ));
        }
        if let Some((i, g)) = s
            .gammas
            .iter()
            .enumerate()
            .find(|(_, g)| !(g.is_finite() && **g >= 0.0))
        {
            return Err(err(format!("settings.gammas[{i}]"), Problem::Negative(*g)));
        }
        for (i, name) in s.gamma_contacts.iter().enumerate() {
            if !by_name.contains_key(name.as_str()) {
                return Err(err(
                    format!("settings.gamma_contacts[{i}]"),
                    Problem::Unknown(name.clone()),
                ));
            }
        }
        let mut stances = Vec::with_capacity(self.stances.len());
        for (k, st) in self.stances.iter().enumerate() {
            let mut contacts = Vec::with_capacity(st.contacts.len());
            for (j, name) in st.contacts.iter().enumerate() {
                if let Some(first) = st.contacts[..j].iter().position(|n| n == name) {
                    // Named by this list's own path (the motion's contacts are defined once).
                    return Err(err(
                        format!("stances[{k}].contacts[{j}]"),
                        Problem::Duplicate {
                            first,
                            name: name.clone(),
                        },
                    ));
                }
                let Some(&i) = by_name.get(name.as_str()) else {
                    return Err(err(
                        format!("stances[{k}].contacts[{j}]"),
                        Problem::Unknown(name.clone()),
                    ));
                };
                contacts.push(self.contacts[i].clone());
            }
            let file = StanceFile {
                name: st.name.clone(),
                mass: self.mass,
                gravity: Some(self.gravity.unwrap_or(STANDARD_GRAVITY)),
                contacts,
                com_bounds: self
                    .com_bounds
                    .iter()
                    .chain(&st.com_bounds)
                    .cloned()
                    .collect(),
            };
            let stance = file.into_stance().map_err(|e| {
                // Paths inside the assembled stance point back to the motion file's own fields.
                let field = if let Some(rest) = e.field.strip_prefix("contacts[") {
                    let (idx, tail) = rest.split_once(']').unwrap_or((rest, ""));
                    let name = idx.parse::<usize>().ok().and_then(|j| st.contacts.get(j));
                    match name.and_then(|n| by_name.get(n.as_str())) {
                        Some(i) => format!("contacts[{i}]{tail}"),
                        None => format!("stances[{k}].{}", e.field),
                    }
                } else if e.field == "mass" || e.field == "gravity" {
                    e.field.clone()
                } else {
                    format!("stances[{k}].{}", e.field)
                };
                StanceError {
                    field,
                    problem: e.problem,
                }
            })?;
            if let Some(prev) = stances.last() {
                check_step(prev, &stance, k)?;
            }
            stances.push(stance);
        }
        Ok(Motion {
            name: self.name,
            stances,
            settings: self.settings,
            robot: self.robot,
        })
    }
}

/// Consecutive stances differ by exactly one contact added or removed.
fn check_step(prev: &Stance, next: &Stance, k: usize) -> Result<(), StanceError> {
    let names = |s: &Stance| {
        s.contacts
            .iter()
            .map(|c| c.name.clone())
            .collect::<Vec<_>>()
    };
    let (a, b) = (names(prev), names(next));
    let added: Vec<&String> = b.iter().filter(|n| !a.contains(n)).collect();
    let removed: Vec<&String> = a.iter().filter(|n| !b.contains(n)).collect();
    if added.len() + removed.len() == 1 {
        return Ok(());
    }
    Err(StanceError {
        field: format!("stances[{k}].contacts"),
        problem: Problem::Step {
            from: prev.name.clone(),
            to: next.name.clone(),
            added: added.into_iter().cloned().collect(),
            removed: removed.into_iter().cloned().collect(),
        },
    })
}

#[cfg(test)]
mod tests {
    use crate::{parse_motion, Format};
    use std::path::Path;

    const GOOD: &str = r#"
name = "walk"
mass = 50.0
[settings]
gammas = [0.5]
[[contacts]]
name = "a"
friction = 0.7
points = [[0.1, 0.0, 0.0], [-0.1, 0.05, 0.0], [-0.1, -0.05, 0.0]]
normal = [0, 0, 1]
[[contacts]]
name = "b"
friction = 0.7
points = [[0.1, 0.3, 0.0], [-0.1, 0.35, 0.0], [-0.1, 0.25, 0.0]]
normal = [0, 0, 1]
[[contacts]]
name = "c"
friction = 0.7
points = [[0.4, 0.3, 0.0], [0.3, 0.35, 0.0], [0.3, 0.25, 0.0]]
normal = [0, 0, 1]
[[stances]]
name = "both"
contacts = ["a", "b"]
[[stances]]
name = "three"
contacts = ["a", "b", "c"]
"#;

    fn err(text: &str) -> String {
        parse_motion(text, Format::Toml, Path::new("m.toml"))
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn good_motion_builds_full_stances() {
        let m = parse_motion(GOOD, Format::Toml, Path::new("m.toml")).unwrap();
        assert_eq!(m.stances.len(), 2);
        assert_eq!(m.stances[1].contacts.len(), 3);
        assert_eq!(m.settings.gammas, vec![0.5]);
        assert_eq!(m.settings.precision, 1e-3);
    }

    #[test]
    fn bad_motions_name_the_problem() {
        let e = err(&GOOD.replace(
            r#"contacts = ["a", "b", "c"]"#,
            r#"contacts = ["a", "b", "d"]"#,
        ));
        assert!(
            e.contains("stances[1].contacts[2]") && e.contains("\"d\" is not defined"),
            "{e}"
        );
        let e = err(&GOOD.replace(r#"contacts = ["a", "b", "c"]"#, r#"contacts = ["a", "c"]"#));
        assert!(
            e.contains("\"both\"") && e.contains("\"three\"") && e.contains("exactly one contact"),
            "{e}"
        );
        let e = err(&GOOD.replace(
            "friction = 0.7\npoints = [[0.4",
            "friction = -2.0\npoints = [[0.4",
        ));
        assert!(e.contains("contacts[2].friction"), "{e}");
        let e = err(&GOOD.replace("gammas = [0.5]", "gammas = [-0.5]"));
        assert!(e.contains("settings.gammas[0]"), "{e}");
        let e = err(&GOOD.replace("[settings]", "[settings]\nspeed = 3"));
        assert!(e.contains("speed"), "{e}");
        // A contact listed twice in one stance is named in that stance's list.
        let e = err(&GOOD.replace(
            r#"contacts = ["a", "b", "c"]"#,
            r#"contacts = ["a", "b", "c", "b"]"#,
        ));
        assert!(
            e.contains("stances[1].contacts[3]: name \"b\" is already used by contacts[1]"),
            "{e}"
        );
    }
}

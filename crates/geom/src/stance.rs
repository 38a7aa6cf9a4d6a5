//! Contacts and stances: where the robot touches the world and what it weighs.

use nalgebra::{Point2, Point3, Vector2, Vector3};

use crate::{Problem, StanceError};

/// Standard gravity (m/s²), the default of [`Stance::gravity`].
pub const STANDARD_GRAVITY: f64 = 9.81;

/// One contact of the robot with the environment: a set of points, each with a Coulomb friction
/// cone around its normal. All in the world frame (z up), metres and newtons.
///
/// A bilateral contact (a gripper around a rail) is a contact whose points have non-aligned normals:
/// nothing else is needed.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    /// Name, unique within a stance (for example `"left_foot"`).
    pub name: String,
    /// Coulomb friction coefficient μ ≥ 0: each point force obeys ‖f_t‖ ≤ μ f_n (exact cone).
    pub friction: f64,
    /// Contact points (m, world).
    pub points: Vec<Point3<f64>>,
    /// One normal per point, from the environment into the robot (any positive length; used normalised).
    pub normals: Vec<Vector3<f64>>,
    /// Optional limit on the norm of the sum of this contact's point forces (N).
    pub max_force: Option<f64>,
    /// Optional limit on each world-axis component of this contact's torque about
    /// [`Contact::torque_point`] (N m): |(Σ (p_i − torque_point) × f_i)_k| ≤ max_torque_k.
    pub max_torque: Option<Vector3<f64>>,
    /// Point about which [`Contact::max_torque`] applies (m, world); default: centroid of the points.
    pub torque_point: Option<Point3<f64>>,
}

/// A bound on the horizontal CoM position (m, world xy). All bounds of a stance hold at once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ComBound {
    /// ‖c − center‖ ≤ radius: the paper's limb-length bound (one per contact).
    Circle {
        /// Centre (m).
        center: Point2<f64>,
        /// Radius (m), > 0.
        radius: f64,
    },
    /// |c_k − center_k| ≤ half_extents_k for k = x, y.
    Box {
        /// Centre (m).
        center: Point2<f64>,
        /// Half extents along x and y (m), > 0.
        half_extents: Vector2<f64>,
    },
}

/// A multi-contact stance: the robot's mass, gravity, its contacts and optional CoM bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct Stance {
    /// Name of the stance.
    pub name: String,
    /// Total mass (kg), > 0.
    pub mass: f64,
    /// Gravity magnitude (m/s²), > 0, acting along −z.
    pub gravity: f64,
    /// The contacts.
    pub contacts: Vec<Contact>,
    /// Bounds on the CoM's horizontal position.
    pub com_bounds: Vec<ComBound>,
}

fn finite3(v: &[f64; 3]) -> Option<f64> {
    v.iter().copied().find(|x| !x.is_finite())
}

/// Accepted ranges of a stance's numbers (magnitudes, SI units): beyond them the polygon's
/// solvers lose their digits or overflow. Positions (points, torque points, CoM bound centres
/// and sizes) within 1000 m of the origin, as the simulator's solids.
pub const MAX_POSITION: f64 = 1e3;
/// Largest accepted mass (kg).
pub const MAX_MASS: f64 = 1e6;
/// Largest accepted gravity (m/s²).
pub const MAX_GRAVITY: f64 = 1e3;
/// Largest accepted friction coefficient.
pub const MAX_FRICTION: f64 = 1e3;
/// Largest accepted force limit (N) and torque limit (N m).
pub const MAX_LIMIT: f64 = 1e9;

/// The first entry of `v` beyond `max` in magnitude, as a problem.
fn beyond(v: &[f64], max: f64) -> Option<Problem> {
    v.iter()
        .find(|x| x.abs() > max)
        .map(|&value| Problem::OutOfRange { value, max })
}

/// `n` scaled to unit length without overflow or underflow (any finite non-zero length).
fn unit(n: &Vector3<f64>) -> Vector3<f64> {
    let scaled = n / n.amax();
    scaled / scaled.norm()
}

impl Contact {
    /// A rectangular flat sole: four corner points of a `length` × `width` rectangle (m) centred on
    /// `center`, axis-aligned, normal +z.
    #[must_use]
    pub fn flat_rectangle(
        name: &str,
        center: Point3<f64>,
        length: f64,
        width: f64,
        friction: f64,
    ) -> Self {
        let (hx, hy) = (length / 2.0, width / 2.0);
        let points: Vec<Point3<f64>> = [(hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy)]
            .iter()
            .map(|(dx, dy)| center + Vector3::new(*dx, *dy, 0.0))
            .collect();
        let normals = vec![Vector3::z(); points.len()];
        Self {
            name: name.to_owned(),
            friction,
            points,
            normals,
            max_force: None,
            max_torque: None,
            torque_point: None,
        }
    }

    /// Mean of the contact points (m), the default torque point.
    #[must_use]
    pub fn centroid(&self) -> Point3<f64> {
        let sum: Vector3<f64> = self.points.iter().map(|p| p.coords).sum();
        #[allow(clippy::cast_precision_loss)]
        Point3::from(sum / self.points.len().max(1) as f64)
    }

    /// The point about which [`Contact::max_torque`] applies.
    #[must_use]
    pub fn effective_torque_point(&self) -> Point3<f64> {
        self.torque_point.unwrap_or_else(|| self.centroid())
    }

    /// Unit normals, one per point (any finite length is scaled without overflow). Call after
    /// [`Contact::validate`] (a zero normal gives NaN).
    #[must_use]
    pub fn unit_normals(&self) -> Vec<Vector3<f64>> {
        self.normals.iter().map(unit).collect()
    }

    /// Checks every field; `prefix` is the field path of this contact (`contacts[1]`).
    ///
    /// # Errors
    /// [`StanceError`] naming the field (`contacts[1].friction`) and the problem.
    pub fn validate(&self, prefix: &str) -> Result<(), StanceError> {
        let err = |field: String, problem: Problem| Err(StanceError { field, problem });
        if self.name.trim().is_empty() {
            return err(format!("{prefix}.name"), Problem::Empty);
        }
        if !self.friction.is_finite() {
            return err(
                format!("{prefix}.friction"),
                Problem::NotFinite(self.friction),
            );
        }
        if self.friction < 0.0 {
            return err(
                format!("{prefix}.friction"),
                Problem::Negative(self.friction),
            );
        }
        if let Some(p) = beyond(&[self.friction], MAX_FRICTION) {
            return err(format!("{prefix}.friction"), p);
        }
        if self.points.is_empty() {
            return err(format!("{prefix}.points"), Problem::Empty);
        }
        if self.normals.len() != self.points.len() {
            return err(
                format!("{prefix}.normals"),
                Problem::LengthMismatch {
                    expected: self.points.len(),
                    found: self.normals.len(),
                },
            );
        }
        for (i, p) in self.points.iter().enumerate() {
            if let Some(x) = finite3(&[p.x, p.y, p.z]) {
                return err(format!("{prefix}.points[{i}]"), Problem::NotFinite(x));
            }
            if let Some(problem) = beyond(&[p.x, p.y, p.z], MAX_POSITION) {
                return err(format!("{prefix}.points[{i}]"), problem);
            }
        }
        for (i, n) in self.normals.iter().enumerate() {
            if let Some(x) = finite3(&[n.x, n.y, n.z]) {
                return err(format!("{prefix}.normals[{i}]"), Problem::NotFinite(x));
            }
            if n.amax() == 0.0 {
                return err(format!("{prefix}.normals[{i}]"), Problem::ZeroVector);
            }
        }
        if let Some(f) = self.max_force {
            if !f.is_finite() {
                return err(format!("{prefix}.max_force"), Problem::NotFinite(f));
            }
            if f <= 0.0 {
                return err(format!("{prefix}.max_force"), Problem::NotPositive(f));
            }
            if let Some(p) = beyond(&[f], MAX_LIMIT) {
                return err(format!("{prefix}.max_force"), p);
            }
        }
        if let Some(t) = self.max_torque {
            for k in 0..3 {
                if !t[k].is_finite() {
                    return err(
                        format!("{prefix}.max_torque[{k}]"),
                        Problem::NotFinite(t[k]),
                    );
                }
                if t[k] < 0.0 {
                    return err(format!("{prefix}.max_torque[{k}]"), Problem::Negative(t[k]));
                }
                if let Some(p) = beyond(&[t[k]], MAX_LIMIT) {
                    return err(format!("{prefix}.max_torque[{k}]"), p);
                }
            }
        }
        if let Some(p) = self.torque_point {
            if let Some(x) = finite3(&[p.x, p.y, p.z]) {
                return err(format!("{prefix}.torque_point"), Problem::NotFinite(x));
            }
            if let Some(problem) = beyond(&[p.x, p.y, p.z], MAX_POSITION) {
                return err(format!("{prefix}.torque_point"), problem);
            }
        }
        Ok(())
    }
}

impl ComBound {
    /// Checks the bound; `prefix` is its field path (`com_bounds[0]`).
    ///
    /// # Errors
    /// [`StanceError`] naming the field and the problem.
    pub fn validate(&self, prefix: &str) -> Result<(), StanceError> {
        let err = |field: String, problem: Problem| Err(StanceError { field, problem });
        match self {
            ComBound::Circle { center, radius } => {
                if let Some(x) = finite3(&[center.x, center.y, 0.0]) {
                    return err(format!("{prefix}.center"), Problem::NotFinite(x));
                }
                if let Some(p) = beyond(&[center.x, center.y], MAX_POSITION) {
                    return err(format!("{prefix}.center"), p);
                }
                if !radius.is_finite() {
                    return err(format!("{prefix}.radius"), Problem::NotFinite(*radius));
                }
                if *radius <= 0.0 {
                    return err(format!("{prefix}.radius"), Problem::NotPositive(*radius));
                }
                if let Some(p) = beyond(&[*radius], MAX_POSITION) {
                    return err(format!("{prefix}.radius"), p);
                }
            }
            ComBound::Box {
                center,
                half_extents,
            } => {
                if let Some(x) = finite3(&[center.x, center.y, 0.0]) {
                    return err(format!("{prefix}.center"), Problem::NotFinite(x));
                }
                if let Some(p) = beyond(&[center.x, center.y], MAX_POSITION) {
                    return err(format!("{prefix}.center"), p);
                }
                for k in 0..2 {
                    let h = half_extents[k];
                    if !h.is_finite() {
                        return err(format!("{prefix}.half_extents[{k}]"), Problem::NotFinite(h));
                    }
                    if h <= 0.0 {
                        return err(
                            format!("{prefix}.half_extents[{k}]"),
                            Problem::NotPositive(h),
                        );
                    }
                    if let Some(p) = beyond(&[h], MAX_POSITION) {
                        return err(format!("{prefix}.half_extents[{k}]"), p);
                    }
                }
            }
        }
        Ok(())
    }

    /// The bound moved by `offset` (m).
    #[must_use]
    pub fn translated(&self, offset: &Vector2<f64>) -> Self {
        match *self {
            ComBound::Circle { center, radius } => ComBound::Circle {
                center: center + offset,
                radius,
            },
            ComBound::Box {
                center,
                half_extents,
            } => ComBound::Box {
                center: center + offset,
                half_extents,
            },
        }
    }
}

impl Stance {
    /// Two level feet: `length` × `width` soles (m) at z = 0, centred at y = ±`separation`/2, μ = `friction`.
    /// Mass 58 kg, standard gravity.
    #[must_use]
    pub fn flat_feet(separation: f64, length: f64, width: f64, friction: f64) -> Self {
        let half = separation / 2.0;
        Self {
            name: "flat_feet".to_owned(),
            mass: 58.0,
            gravity: STANDARD_GRAVITY,
            contacts: vec![
                Contact::flat_rectangle(
                    "left_foot",
                    Point3::new(0.0, half, 0.0),
                    length,
                    width,
                    friction,
                ),
                Contact::flat_rectangle(
                    "right_foot",
                    Point3::new(0.0, -half, 0.0),
                    length,
                    width,
                    friction,
                ),
            ],
            com_bounds: Vec::new(),
        }
    }

    /// Weight m g (N).
    #[must_use]
    pub fn weight(&self) -> f64 {
        self.mass * self.gravity
    }

    /// Index of the contact called `name`.
    #[must_use]
    pub fn contact_index(&self, name: &str) -> Option<usize> {
        self.contacts.iter().position(|c| c.name == name)
    }

    /// Checks every field of the stance.
    ///
    /// # Errors
    /// [`StanceError`] naming the first offending field (`contacts[1].friction`) and the problem.
    pub fn validate(&self) -> Result<(), StanceError> {
        let err = |field: &str, problem: Problem| {
            Err(StanceError {
                field: field.to_owned(),
                problem,
            })
        };
        if !self.mass.is_finite() {
            return err("mass", Problem::NotFinite(self.mass));
        }
        if self.mass <= 0.0 {
            return err("mass", Problem::NotPositive(self.mass));
        }
        if let Some(p) = beyond(&[self.mass], MAX_MASS) {
            return err("mass", p);
        }
        if !self.gravity.is_finite() {
            return err("gravity", Problem::NotFinite(self.gravity));
        }
        if self.gravity <= 0.0 {
            return err("gravity", Problem::NotPositive(self.gravity));
        }
        if let Some(p) = beyond(&[self.gravity], MAX_GRAVITY) {
            return err("gravity", p);
        }
        if self.contacts.is_empty() {
            return err("contacts", Problem::Empty);
        }
        for (i, c) in self.contacts.iter().enumerate() {
            c.validate(&format!("contacts[{i}]"))?;
            if let Some(j) = self.contacts[..i].iter().position(|o| o.name == c.name) {
                return err(
                    &format!("contacts[{i}].name"),
                    Problem::Duplicate {
                        first: j,
                        name: c.name.clone(),
                    },
                );
            }
        }
        for (i, b) in self.com_bounds.iter().enumerate() {
            b.validate(&format!("com_bounds[{i}]"))?;
        }
        Ok(())
    }

    /// The same stance with every point, torque point and CoM bound moved by `offset` (m).
    #[must_use]
    pub fn translated(&self, offset: &Vector3<f64>) -> Self {
        let mut s = self.clone();
        for c in &mut s.contacts {
            for p in &mut c.points {
                *p += offset;
            }
            if let Some(tp) = &mut c.torque_point {
                *tp += offset;
            }
        }
        let off2 = Vector2::new(offset.x, offset.y);
        s.com_bounds = s.com_bounds.iter().map(|b| b.translated(&off2)).collect();
        s
    }

    /// The same stance without contact `index` (the paper's P_d, eq. 13).
    #[must_use]
    pub fn without_contact(&self, index: usize) -> Self {
        let mut s = self.clone();
        if index < s.contacts.len() {
            s.contacts.remove(index);
        }
        s
    }

    /// The same stance with contact `index`'s force norm limited to `gamma · m g` (paper eq. 9).
    #[must_use]
    pub fn with_force_fraction(&self, index: usize, gamma: f64) -> Self {
        let mut s = self.clone();
        let limit = gamma * self.weight();
        if let Some(c) = s.contacts.get_mut(index) {
            c.max_force = Some(c.max_force.map_or(limit, |f| f.min(limit)));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_names_the_field() {
        let mut s = Stance::flat_feet(0.2, 0.22, 0.1, 0.7);
        assert!(s.validate().is_ok());
        s.contacts[1].friction = -0.1;
        let e = s.validate().unwrap_err();
        assert_eq!(e.field, "contacts[1].friction");
        assert_eq!(e.problem, Problem::Negative(-0.1));
        s.contacts[1].friction = 0.5;
        s.contacts[0].normals[2] = Vector3::zeros();
        assert_eq!(s.validate().unwrap_err().field, "contacts[0].normals[2]");
        s.contacts[0].normals.pop();
        assert!(matches!(
            s.validate().unwrap_err().problem,
            Problem::LengthMismatch {
                expected: 4,
                found: 3
            }
        ));
        let mut s = Stance::flat_feet(0.2, 0.22, 0.1, 0.7);
        s.mass = f64::NAN;
        assert_eq!(s.validate().unwrap_err().field, "mass");
        let mut s = Stance::flat_feet(0.2, 0.22, 0.1, 0.7);
        s.contacts[1].name = "left_foot".into();
        assert!(matches!(
            s.validate().unwrap_err().problem,
            Problem::Duplicate { first: 0, .. }
        ));
        let mut s = Stance::flat_feet(0.2, 0.22, 0.1, 0.7);
        s.com_bounds.push(ComBound::Circle {
            center: Point2::origin(),
            radius: 0.0,
        });
        assert_eq!(s.validate().unwrap_err().field, "com_bounds[0].radius");
    }

    #[test]
    fn normals_of_any_finite_length_and_ranges() {
        let mut s = Stance::flat_feet(0.2, 0.22, 0.1, 0.7);
        // 1e160 squared overflows a plain norm (a zero normal once divided); 1e-200 underflows.
        for scale in [1e160, 1e-200, f64::MAX] {
            s.contacts[0].normals[1] = Vector3::new(0.0, 0.6, 0.8) * scale;
            assert!(s.validate().is_ok(), "{scale}");
            let n = s.contacts[0].unit_normals()[1];
            assert!(
                (n - Vector3::new(0.0, 0.6, 0.8)).norm() < 1e-15,
                "{scale}: {n}"
            );
        }
        let mut s = Stance::flat_feet(0.2, 0.22, 0.1, 0.7);
        s.contacts[1].points[3].y = -2e3;
        let e = s.validate().unwrap_err();
        assert_eq!(e.field, "contacts[1].points[3]");
        assert_eq!(
            e.problem,
            Problem::OutOfRange {
                value: -2e3,
                max: MAX_POSITION
            }
        );
        assert!(e.to_string().contains("at most 1e3"), "{e}");
        let mut s = Stance::flat_feet(0.2, 0.22, 0.1, 0.7);
        s.mass = 1e300;
        assert_eq!(s.validate().unwrap_err().field, "mass");
        let mut s = Stance::flat_feet(0.2, 0.22, 0.1, 0.7);
        s.contacts[0].max_force = Some(1e200);
        assert_eq!(s.validate().unwrap_err().field, "contacts[0].max_force");
    }

    #[test]
    fn force_fraction_keeps_the_tighter_limit() {
        let mut s = Stance::flat_feet(0.2, 0.22, 0.1, 0.7);
        s.contacts[0].max_force = Some(10.0);
        let r = s.with_force_fraction(0, 0.5);
        assert_eq!(r.contacts[0].max_force, Some(10.0));
        let r = s.with_force_fraction(1, 0.5);
        assert_eq!(r.contacts[1].max_force, Some(0.5 * s.weight()));
        assert_eq!(s.without_contact(0).contacts.len(), 1);
    }
}

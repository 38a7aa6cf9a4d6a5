//! The support problem in closed form for a stance on one horizontal plane.
//!
//! # When it applies
//! Every contact point lies at the same height h (within [`HEIGHT_TOLERANCE`], m), no contact
//! has a force or torque limit, the CoM bounds are boxes only, and each point's friction cone
//! (unit normal n = (n_h, n_z), Coulomb μ) both contains +e_z (‖n_h‖ ≤ μ n_z) and lies in the
//! half-space f_z ≥ 0 (μ ‖n_h‖ ≤ n_z). Vertical normals meet both for every μ ≥ 0.
//!
//! # Why the region is the hull of the points (derived here, not taken from the paper)
//! Take the static equilibrium of the formulation in `socp.rs`: Σ f_i = m g e_z and, about the
//! origin, Σ p_i × f_i + c × (−m g e_z) = 0 (gravity at the CoM c).
//! - Inside the hull: write the x and y rows of the moment balance. With p_i = (x_i, y_i, h),
//!   (p_i × f_i)_x = y_i f_iz − h f_iy and (p_i × f_i)_y = h f_ix − x_i f_iz, and the gravity term
//!   is (−c_y m g, c_x m g). Summing, the h terms are h (−Σ f_iy, Σ f_ix) = 0 by force balance, so
//!   c_xy = Σ (f_iz / m g) p_i,xy. Every f_iz ≥ 0 (the cones lie in f_z ≥ 0) and they sum to m g,
//!   so c_xy is a convex combination of the points: the region lies in their hull.
//! - The whole hull: with c_xy at a point p_k, the force m g e_z at p_k alone is in its cone (the
//!   cone contains +e_z), balances gravity and has no moment about the vertical through p_k. The
//!   region is convex, so it holds the hull of the points.
//!
//! Box bounds constrain c only, so the region is the hull clipped by the boxes, and the support
//! point along d is the clipped hull's vertex with the largest dᵀv: exact, no solver, no
//! tolerance. Different heights break the first step (horizontal forces at different heights
//! have a moment), limits break the second (the weight on one point may exceed them).

use geom::{hull_points, ComBound, Point2, Stance, Vector2};

/// Largest spread of the points' heights (m) taken as one plane. Horizontal forces up to μ times
/// the weight at heights this far apart move the region by at most μ times this (m).
pub(crate) const HEIGHT_TOLERANCE: f64 = 1e-12;

/// The region of a stance on one horizontal plane: the vertices of the hull of its points clipped
/// by its boxes (m, world xy, counter-clockwise; one for a point, two for a segment).
pub(crate) struct Flat {
    vertices: Vec<Point2<f64>>,
}

impl Flat {
    /// The closed form of a validated stance, `None` when it does not apply (see the module doc).
    pub(crate) fn new(stance: &Stance) -> Option<Self> {
        let first = stance.contacts.first()?.points.first()?.z;
        let mut points = Vec::new();
        for c in &stance.contacts {
            if c.max_force.is_some() || c.max_torque.is_some() {
                return None;
            }
            for (p, n) in c.points.iter().zip(c.unit_normals()) {
                let horizontal = n.x.hypot(n.y);
                let upright = horizontal <= c.friction * n.z && c.friction * horizontal <= n.z;
                if (p.z - first).abs() > HEIGHT_TOLERANCE || !upright {
                    return None;
                }
                points.push(p.xy());
            }
        }
        let mut vertices = hull_points(&points, 0.0);
        for bound in &stance.com_bounds {
            let ComBound::Box {
                center,
                half_extents,
            } = *bound
            else {
                return None;
            };
            for (normal, offset) in [
                (Vector2::x(), center.x + half_extents.x),
                (-Vector2::x(), half_extents.x - center.x),
                (Vector2::y(), center.y + half_extents.y),
                (-Vector2::y(), half_extents.y - center.y),
            ] {
                vertices = clip(&vertices, &normal, offset);
            }
        }
        Some(Self { vertices })
    }

    /// The support point along `d` (world xy): the vertex with the largest dᵀv, the first of
    /// equal ones. `None` when the region is empty (the boxes miss the hull).
    pub(crate) fn support(&self, d: &Vector2<f64>) -> Option<Point2<f64>> {
        let mut best: Option<(f64, Point2<f64>)> = None;
        for v in &self.vertices {
            let value = d.dot(&v.coords);
            if best.is_none_or(|(b, _)| value > b) {
                best = Some((value, *v));
            }
        }
        best.map(|(_, v)| v)
    }
}

/// The convex polygon (or segment, or point) `vertices` clipped to the half-plane
/// normalᵀx ≤ offset (Sutherland–Hodgman; a segment is the closed path there and back), as its
/// hull.
fn clip(vertices: &[Point2<f64>], normal: &Vector2<f64>, offset: f64) -> Vec<Point2<f64>> {
    let mut out = Vec::with_capacity(vertices.len() + 2);
    let n = vertices.len();
    for i in 0..n {
        let (a, b) = (vertices[i], vertices[(i + 1) % n]);
        let (sa, sb) = (
            normal.dot(&a.coords) - offset,
            normal.dot(&b.coords) - offset,
        );
        if sa <= 0.0 {
            out.push(a);
        }
        if (sa < 0.0 && sb > 0.0) || (sa > 0.0 && sb < 0.0) {
            out.push(a + (b - a) * (sa / (sa - sb)));
        }
    }
    hull_points(&out, 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use geom::{Point3, Vector3};

    #[test]
    fn a_tilted_cone_or_a_second_height_or_a_limit_leaves_the_closed_form() {
        let feet = Stance::flat_feet(0.2, 0.22, 0.1, 0.7);
        assert!(Flat::new(&feet).is_some());
        let mut higher = feet.clone();
        higher.contacts[1].points[0].z += 1e-6;
        assert!(Flat::new(&higher).is_none());
        let mut limited = feet.clone();
        limited.contacts[0].max_force = Some(100.0);
        assert!(Flat::new(&limited).is_none());
        // Tilted by 0.5 rad: within atan(0.7) = 0.61 rad, so +e_z is in the cone, and the cone's
        // far side is at 1.11 rad from +e_z, below π/2: still the closed form.
        let mut tilted = feet.clone();
        tilted.contacts[0].normals[0] = Vector3::new(0.5f64.sin(), 0.0, 0.5f64.cos());
        assert!(Flat::new(&tilted).is_some());
        // Tilted by 0.7 rad: +e_z leaves the cone.
        tilted.contacts[0].normals[0] = Vector3::new(0.7f64.sin(), 0.0, 0.7f64.cos());
        assert!(Flat::new(&tilted).is_none());
        // Frictionless: only an exactly vertical normal.
        let mut slippery = Stance::flat_feet(0.2, 0.22, 0.1, 0.0);
        assert!(Flat::new(&slippery).is_some());
        slippery.contacts[0].normals[0] = Vector3::new(1e-9, 0.0, 1.0);
        assert!(Flat::new(&slippery).is_none());
    }

    #[test]
    fn a_box_clips_the_hull_and_a_box_beside_it_empties_it() {
        let mut feet = Stance::flat_feet(0.2, 0.22, 0.1, 0.7);
        let hull = Flat::new(&feet).expect("flat");
        let right = hull.support(&Vector2::x()).expect("point");
        feet.com_bounds.push(ComBound::Box {
            center: Point2::new(right.x, 0.0),
            half_extents: Vector2::new(0.05, 0.02),
        });
        let clipped = Flat::new(&feet).expect("flat");
        let p = clipped.support(&Vector2::new(1.0, 1.0)).expect("point");
        assert!((p - Point2::new(right.x, 0.02)).norm() < 1e-12, "{p}");
        feet.com_bounds.push(ComBound::Box {
            center: Point2::new(right.x + 1.0, 0.0),
            half_extents: Vector2::new(0.05, 0.02),
        });
        assert!(Flat::new(&feet)
            .expect("flat")
            .support(&Vector2::x())
            .is_none());
    }

    #[test]
    fn a_segment_clips_to_a_segment() {
        let mut line = Stance::flat_feet(0.2, 0.22, 0.1, 0.7);
        line.contacts.truncate(1);
        line.contacts[0].points = vec![Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 1.0, 0.0)];
        line.contacts[0].normals = vec![Vector3::z(); 2];
        line.com_bounds.push(ComBound::Box {
            center: Point2::new(0.0, 0.0),
            half_extents: Vector2::new(0.5, 0.5),
        });
        let flat = Flat::new(&line).expect("flat");
        let top = flat.support(&Vector2::new(1.0, 0.0)).expect("point");
        let bottom = flat.support(&Vector2::new(-1.0, 0.0)).expect("point");
        assert!((top - Point2::new(0.5, 0.5)).norm() < 1e-12, "{top}");
        assert!(bottom.coords.norm() < 1e-12, "{bottom}");
    }
}

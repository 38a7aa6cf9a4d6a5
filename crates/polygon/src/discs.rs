//! Circular CoM bounds handled exactly instead of by SOCP directions.
//!
//! The CoM bounds constrain c only, never the forces, so the stability region is
//!
//!   P = {c : ∃ f balancing gravity at c} ∩ boxes ∩ D,   D = ∩ᵢ disc(centerᵢ, rᵢ)
//!     = Q ∩ D,   Q = {c : ∃ f ...} ∩ boxes ∩ bbox(D),
//!
//! where bbox(D) is the intersection of the discs' bounding boxes (a superset of D, so adding it
//! changes nothing but makes Q bounded). Q is found by the iterative projection with one SOCP per
//! direction, refined only where its gap triangles can meet D; D is known in closed form. With
//! inner(Q) ⊆ Q ⊆ outer(Q):
//!
//!   inner(Q) ∩ inscribed(D)  ⊆  P  ⊆  outer(Q) ∩ circumscribed(D).
//!
//! Both sides are built from the boundary pieces of a convex polygon clipped by the discs: the
//! polygon's edges cut to the discs (segments) and the discs' circles cut to the polygon and to the
//! other discs (arcs, as sets of angle intervals). The inner polygon is the hull of the segment
//! endpoints and of points on the arcs every Δ radians (chords lie inside the arcs); the outer
//! polygon replaces each arc piece of angle Δ by the two tangents at its ends, which meet at radius
//! r / cos(Δ/2) (each arc piece lies in the triangle of its chord and tangents). Between chord and
//! tangents a piece of angle Δ leaves r² (tan(Δ/2) − sin(Δ)/2) ≈ r² Δ³/8 of area and a distance of
//! r (1/cos(Δ/2) − cos(Δ/2)) ≈ r Δ²/4, from which Δ is chosen for the precision asked.
//!
//! On a stairs stance whose region is bounded by three limb-length circles this replaces about
//! 100 directions (a gap of 1e-3 m² along arcs of radius 0.8 to 1 m) by the 8 that Q needs.

use std::f64::consts::{PI, TAU};

use geom::{Point2, Vector2};

/// A circular CoM bound ‖c − center‖ ≤ radius (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Disc {
    pub(crate) center: Point2<f64>,
    pub(crate) radius: f64,
}

impl Disc {
    fn point(&self, angle: f64, radius: f64) -> Point2<f64> {
        self.center + Vector2::new(angle.cos(), angle.sin()) * radius
    }

    /// Whether the disc meets the triangle (a, b, c) (any orientation).
    pub(crate) fn meets_triangle(&self, a: &Point2<f64>, b: &Point2<f64>, c: &Point2<f64>) -> bool {
        let p = self.center;
        let (d1, d2, d3) = (
            geom::cross(a, b, &p),
            geom::cross(b, c, &p),
            geom::cross(c, a, &p),
        );
        let inside = (d1 >= 0.0 && d2 >= 0.0 && d3 >= 0.0) || (d1 <= 0.0 && d2 <= 0.0 && d3 <= 0.0);
        inside
            || [(a, b), (b, c), (c, a)]
                .iter()
                .any(|(s, e)| segment_distance(&p, s, e) <= self.radius)
    }
}

fn segment_distance(p: &Point2<f64>, a: &Point2<f64>, b: &Point2<f64>) -> f64 {
    let e = b - a;
    let l2 = e.norm_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(&e) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + e * t - p).norm()
}

/// The bounding box of the intersection of the discs' bounding boxes: (min corner, max corner),
/// `None` when it is empty (then D is empty).
pub(crate) fn bounding_box(discs: &[Disc]) -> Option<(Point2<f64>, Point2<f64>)> {
    let mut lo = Point2::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
    let mut hi = Point2::new(f64::INFINITY, f64::INFINITY);
    for d in discs {
        for k in 0..2 {
            lo[k] = lo[k].max(d.center[k] - d.radius);
            hi[k] = hi[k].min(d.center[k] + d.radius);
        }
    }
    (lo.x < hi.x && lo.y < hi.y).then_some((lo, hi))
}

/// A set of angle intervals [a, b] ⊆ [0, 2π], sorted and disjoint.
#[derive(Debug, Clone, PartialEq)]
struct Angles(Vec<(f64, f64)>);

/// Where on a circle a condition holds.
#[derive(Clone, Copy)]
enum Arc {
    All,
    Nothing,
    /// The angles [lo, lo + width], width in (0, 2π).
    From(f64, f64),
}

impl Angles {
    fn full() -> Self {
        Self(vec![(0.0, TAU)])
    }

    fn restrict(&mut self, arc: Arc) {
        let (lo, width) = match arc {
            Arc::All => return,
            Arc::Nothing => {
                self.0.clear();
                return;
            }
            Arc::From(lo, width) => (lo.rem_euclid(TAU), width),
        };
        let hi = lo + width;
        let pieces: [(f64, f64); 2] = if hi <= TAU {
            [(lo, hi), (0.0, 0.0)]
        } else {
            [(lo, TAU), (0.0, hi - TAU)]
        };
        let mut out = Vec::with_capacity(self.0.len() + 1);
        for &(a, b) in &self.0 {
            for &(c, d) in &pieces {
                let (s, e) = (a.max(c), b.min(d));
                if e > s {
                    out.push((s, e));
                }
            }
        }
        out.sort_by(|x, y| x.0.total_cmp(&y.0));
        self.0 = out;
    }
}

/// Angles of circle `c` inside disc `d`.
fn inside_disc(c: &Disc, d: &Disc) -> Arc {
    let v = d.center - c.center;
    let dist = v.norm();
    if dist + c.radius <= d.radius {
        return Arc::All;
    }
    if dist >= c.radius + d.radius || dist + d.radius <= c.radius {
        return Arc::Nothing;
    }
    let cos_half = ((c.radius * c.radius + dist * dist - d.radius * d.radius)
        / (2.0 * c.radius * dist))
        .clamp(-1.0, 1.0);
    let half = cos_half.acos();
    Arc::From(v.y.atan2(v.x) - half, 2.0 * half)
}

/// Angles of circle `c` in the half-plane n·x ≤ h (n a unit vector).
fn inside_half_plane(c: &Disc, n: &Vector2<f64>, h: f64) -> Arc {
    let s = (h - n.dot(&c.center.coords)) / c.radius;
    if s >= 1.0 {
        return Arc::All;
    }
    if s <= -1.0 {
        return Arc::Nothing;
    }
    let a = s.acos();
    Arc::From(n.y.atan2(n.x) + a, TAU - 2.0 * a)
}

/// The part [t0, t1] ⊆ [0, 1] of the segment a + t (b − a) inside disc `d`, if any.
fn segment_in_disc(
    a: &Point2<f64>,
    b: &Point2<f64>,
    d: &Disc,
    t: (f64, f64),
) -> Option<(f64, f64)> {
    let e = b - a;
    let w = a - d.center;
    let (qa, qb, qc) = (
        e.norm_squared(),
        2.0 * e.dot(&w),
        w.norm_squared() - d.radius * d.radius,
    );
    if qa <= 0.0 {
        return (qc <= 0.0).then_some(t);
    }
    let disc = qb * qb - 4.0 * qa * qc;
    if disc < 0.0 {
        return None;
    }
    let root = disc.sqrt();
    // Stable roots of qa t² + qb t + qc.
    let q = -0.5 * (qb + qb.signum() * root);
    let (mut r1, mut r2) = if q == 0.0 {
        (0.0, 0.0)
    } else {
        (q / qa, qc / q)
    };
    if r1 > r2 {
        std::mem::swap(&mut r1, &mut r2);
    }
    let (s, e) = (t.0.max(r1), t.1.min(r2));
    (e >= s).then_some((s, e))
}

/// Which side of the arcs to sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Side {
    /// Points on the arcs (chords inside): for the inner approximation.
    Inner,
    /// Tangent corners outside the arcs: for the outer approximation.
    Outer,
}

/// Σ over the arc pieces of `polygon ∩ D` of angle × r² (m² rad), and the largest arc radius: what
/// the chord-tangent gaps scale with.
pub(crate) fn arc_measure(polygon: &[Point2<f64>], discs: &[Disc]) -> (f64, f64) {
    let mut total = 0.0;
    let mut r_max: f64 = 0.0;
    for (i, d) in discs.iter().enumerate() {
        let angles = arcs_of(i, polygon, discs);
        let len: f64 = angles.0.iter().map(|(a, b)| b - a).sum();
        if len > 0.0 {
            total += len * d.radius * d.radius;
            r_max = r_max.max(d.radius);
        }
    }
    (total, r_max)
}

fn arcs_of(i: usize, polygon: &[Point2<f64>], discs: &[Disc]) -> Angles {
    let c = &discs[i];
    let mut angles = Angles::full();
    for (j, d) in discs.iter().enumerate() {
        if j != i {
            angles.restrict(inside_disc(c, d));
        }
    }
    let n = polygon.len();
    for k in 0..n {
        let (a, b) = (polygon[k], polygon[(k + 1) % n]);
        let e = b - a;
        let len = e.norm();
        if len > 0.0 {
            let normal = Vector2::new(e.y, -e.x) / len;
            angles.restrict(inside_half_plane(c, &normal, normal.dot(&a.coords)));
        }
        if angles.0.is_empty() {
            break;
        }
    }
    angles
}

/// Boundary samples of `polygon ∩ D` (`polygon` convex, counter-clockwise, at least 3 vertices)
/// appended to `out`: the polygon's edges clipped to the discs, and the discs' arcs in pieces of at
/// most `step` radians (≤ π/2), on them (`Side::Inner`) or at the tangent corners
/// (`Side::Outer`). Their hull is inside the region (inner) or contains it (outer).
pub(crate) fn boundary_samples(
    polygon: &[Point2<f64>],
    discs: &[Disc],
    step: f64,
    side: Side,
    out: &mut Vec<Point2<f64>>,
) {
    let step = step.clamp(1e-6, PI / 2.0);
    let n = polygon.len();
    for k in 0..n {
        let (a, b) = (polygon[k], polygon[(k + 1) % n]);
        let mut t = Some((0.0, 1.0));
        for d in discs {
            t = t.and_then(|t| segment_in_disc(&a, &b, d, t));
        }
        if let Some((t0, t1)) = t {
            for p in [a + (b - a) * t0, a + (b - a) * t1] {
                // The chord ends come from a quadratic's roots: round-off can leave one a few
                // nanometres outside a disc; an inner sample is pulled back onto it.
                out.push(if side == Side::Inner {
                    pulled_inside(p, discs)
                } else {
                    p
                });
            }
        }
    }
    for (i, d) in discs.iter().enumerate() {
        for &(lo, hi) in &arcs_of(i, polygon, discs).0 {
            // Ceil of a positive finite ratio, at least one piece.
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let m = ((hi - lo) / step).ceil().max(1.0) as usize;
            #[allow(clippy::cast_precision_loss)]
            let delta = (hi - lo) / m as f64;
            let ends = [d.point(lo, d.radius), d.point(hi, d.radius)];
            // An arc's end can be a corner with another disc or a chord: pulled inside them all.
            let ends = if side == Side::Inner {
                ends.map(|p| pulled_inside(p, discs))
            } else {
                ends
            };
            out.push(ends[0]);
            match side {
                Side::Inner => out.extend(
                    (1..m).map(|k| pulled_inside(d.point(lo + delta * k as f64, d.radius), discs)),
                ),
                Side::Outer => {
                    let r = d.radius / (0.5 * delta).cos();
                    out.extend((0..m).map(|k| d.point(lo + delta * (k as f64 + 0.5), r)));
                }
            }
            out.push(ends[1]);
        }
    }
}

/// `p` moved radially onto every disc it lies (by round-off) outside of.
fn pulled_inside(mut p: Point2<f64>, discs: &[Disc]) -> Point2<f64> {
    for d in discs {
        let r = p - d.center;
        let n = r.norm();
        if n > d.radius {
            p = d.center + r * (d.radius / n);
        }
    }
    p
}

/// The arc step Δ (rad) whose chord-tangent gaps total at most `area` (m²) over arcs of measure
/// `arc` (Σ angle r², m² rad) and stay within `distance` (m) of the chords on radius `r_max`.
pub(crate) fn arc_step(area: f64, distance: f64, arc: f64, r_max: f64) -> f64 {
    let mut step = PI / 8.0;
    if arc > 0.0 {
        // Per radian of arc: r² (tan(Δ/2) − sin(Δ)/2) / Δ ≈ r² Δ² / 8, and distance r Δ² / 4;
        // 0.9 covers the neglected higher-order terms at Δ ≤ π/8.
        step = step.min(0.9 * (8.0 * area / arc).sqrt());
    }
    if r_max > 0.0 {
        step = step.min(0.9 * (4.0 * distance / r_max).sqrt());
    }
    step
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn square(h: f64) -> Vec<Point2<f64>> {
        vec![
            Point2::new(-h, -h),
            Point2::new(h, -h),
            Point2::new(h, h),
            Point2::new(-h, h),
        ]
    }

    fn hull_area(pts: &[Point2<f64>]) -> f64 {
        geom::shoelace_area(&geom::hull_points(pts, 1e-12))
    }

    #[test]
    fn a_disc_inside_a_large_square_is_bracketed() {
        let discs = [Disc {
            center: Point2::new(0.1, -0.2),
            radius: 0.5,
        }];
        let poly = square(10.0);
        let (arc, r) = arc_measure(&poly, &discs);
        assert_relative_eq!(arc, TAU * 0.25, epsilon = 1e-12);
        assert_relative_eq!(r, 0.5);
        let exact = PI * 0.25;
        for step in [0.3, 0.1, 0.01] {
            let (mut inner, mut outer) = (Vec::new(), Vec::new());
            boundary_samples(&poly, &discs, step, Side::Inner, &mut inner);
            boundary_samples(&poly, &discs, step, Side::Outer, &mut outer);
            let (ai, ao) = (hull_area(&inner), hull_area(&outer));
            assert!(ai < exact && exact < ao, "{ai} {exact} {ao}");
            // Gap within the closed form r² (tan(Δ/2) − sin(Δ)/2) per piece.
            let m = (TAU / step).ceil();
            let d = TAU / m;
            assert_relative_eq!(
                ao - ai,
                m * 0.25 * ((d / 2.0).tan() - d.sin() / 2.0),
                max_relative = 1e-9
            );
        }
    }

    #[test]
    fn lens_of_two_discs_clipped_by_a_square() {
        // Two unit discs 1 apart: the lens has area 2 acos(1/2) - (1/2) sqrt(3) = 1.2284.
        let discs = [
            Disc {
                center: Point2::new(-0.5, 0.0),
                radius: 1.0,
            },
            Disc {
                center: Point2::new(0.5, 0.0),
                radius: 1.0,
            },
        ];
        let lens = 2.0 * (0.5f64).acos() - 0.5 * 3f64.sqrt();
        let (mut inner, mut outer) = (Vec::new(), Vec::new());
        boundary_samples(&square(5.0), &discs, 0.002, Side::Inner, &mut inner);
        boundary_samples(&square(5.0), &discs, 0.002, Side::Outer, &mut outer);
        let (ai, ao) = (hull_area(&inner), hull_area(&outer));
        assert!(ai < lens && lens < ao && ao - ai < 1e-5, "{ai} {lens} {ao}");
        // Cut by the square |y| <= 0.5: the lens minus two caps, checked by sampling.
        let cut = square(0.5);
        let (mut inner, mut outer) = (Vec::new(), Vec::new());
        boundary_samples(&cut, &discs, 0.002, Side::Inner, &mut inner);
        boundary_samples(&cut, &discs, 0.002, Side::Outer, &mut outer);
        let (ai, ao) = (hull_area(&inner), hull_area(&outer));
        let n = 2000;
        let mut hits = 0usize;
        for i in 0..n {
            for j in 0..n {
                let p = Point2::new(
                    -0.5 + (f64::from(i) + 0.5) / f64::from(n),
                    -0.5 + (f64::from(j) + 0.5) / f64::from(n),
                );
                if discs.iter().all(|d| (p - d.center).norm() <= d.radius) {
                    hits += 1;
                }
            }
        }
        let sampled = hits as f64 / f64::from(n * n);
        assert!(
            ai < sampled + 1e-4 && sampled < ao + 1e-4 && ao - ai < 1e-5,
            "{ai} {sampled} {ao}"
        );
    }

    #[test]
    fn inner_samples_are_in_the_region_and_outer_hull_contains_it() {
        let discs = [
            Disc {
                center: Point2::new(0.0, -0.1),
                radius: 0.8,
            },
            Disc {
                center: Point2::new(0.3, 0.1),
                radius: 0.8,
            },
            Disc {
                center: Point2::new(0.35, 0.45),
                radius: 1.0,
            },
        ];
        let poly = vec![
            Point2::new(-0.6, -0.5),
            Point2::new(0.9, -0.7),
            Point2::new(0.8, 0.6),
            Point2::new(-0.5, 0.4),
        ];
        let inside = |p: &Point2<f64>, slack: f64| {
            discs
                .iter()
                .all(|d| (p - d.center).norm() <= d.radius + slack)
                && (0..4).all(|k| geom::cross(&poly[k], &poly[(k + 1) % 4], p) >= -slack)
        };
        let (mut inner, mut outer) = (Vec::new(), Vec::new());
        boundary_samples(&poly, &discs, 0.05, Side::Inner, &mut inner);
        boundary_samples(&poly, &discs, 0.05, Side::Outer, &mut outer);
        assert!(inner.iter().all(|p| inside(p, 1e-12)));
        let outer = geom::ConvexPolygon::hull(&outer).unwrap();
        for i in 0..300 {
            for j in 0..300 {
                let p = Point2::new(
                    -0.7 + 1.7 * f64::from(i) / 299.0,
                    -0.8 + 1.5 * f64::from(j) / 299.0,
                );
                if inside(&p, 0.0) {
                    assert!(outer.contains(&p), "{p}");
                }
            }
        }
    }

    #[test]
    fn empty_and_degenerate_intersections() {
        // Disjoint discs: no arcs, no segments.
        let discs = [
            Disc {
                center: Point2::new(-2.0, 0.0),
                radius: 1.0,
            },
            Disc {
                center: Point2::new(2.0, 0.0),
                radius: 1.0,
            },
        ];
        let mut out = Vec::new();
        boundary_samples(&square(5.0), &discs, 0.1, Side::Inner, &mut out);
        assert!(out.is_empty());
        assert_eq!(bounding_box(&discs), None);
        // A polygon outside the disc.
        let far = [Disc {
            center: Point2::new(20.0, 0.0),
            radius: 1.0,
        }];
        boundary_samples(&square(1.0), &far, 0.1, Side::Outer, &mut out);
        assert!(out.is_empty());
        // A disc containing the polygon: the polygon itself.
        let big = [Disc {
            center: Point2::origin(),
            radius: 100.0,
        }];
        boundary_samples(&square(1.0), &big, 0.1, Side::Inner, &mut out);
        assert_relative_eq!(hull_area(&out), 4.0, epsilon = 1e-12);
    }

    #[test]
    fn triangle_tests_and_steps() {
        let d = Disc {
            center: Point2::new(0.0, 0.0),
            radius: 1.0,
        };
        let (a, b, c) = (
            Point2::new(2.0, 0.0),
            Point2::new(3.0, 0.0),
            Point2::new(2.0, 1.0),
        );
        assert!(!d.meets_triangle(&a, &b, &c));
        assert!(d.meets_triangle(&Point2::new(0.5, 0.0), &b, &c));
        assert!(d.meets_triangle(
            &Point2::new(-5.0, -5.0),
            &Point2::new(5.0, -5.0),
            &Point2::new(0.0, 5.0)
        ));
        for (area, distance) in [(1e-4, 1e-3), (1e-3, 1e-6), (1e-8, 1.0)] {
            let s = arc_step(area, distance, TAU, 1.0);
            let m = (TAU / s).ceil();
            let d = TAU / m;
            assert!(m * ((d / 2.0).tan() - d.sin() / 2.0) <= area, "{area} {s}");
            assert!(
                1.0 / (d / 2.0).cos() - (d / 2.0).cos() <= distance,
                "{distance} {s}"
            );
        }
    }
}

//! Bretl & Lall iterative projection (IEEE T-RO 2008, section IV), as the paper's section II uses it.
//!
//! The state is a cyclic list of support samples sorted by the angle of their direction. Between
//! two consecutive samples (d_i, p_i) and (d_j, p_j) the inner approximation has the edge p_i p_j and
//! the outer one the corner q where the support lines dᵢ·x = dᵢ·pᵢ and dⱼ·x = dⱼ·pⱼ meet; the gap
//! between the approximations is the union of the triangles (p_i, q, p_j). Each step queries the
//! outward normal of the edge whose triangle is largest, which lies strictly between d_i and d_j,
//! so the list stays sorted and every gap stays narrower than π.

use geom::{cross, cross2, hull_points, Point2, Vector2};

use crate::discs::Disc;

/// Output vertices closer than this (m) to a neighbour or to the chord of their neighbours are merged.
pub(crate) const VERTEX_TOLERANCE: f64 = 1e-7;

/// One solved direction: the unit direction, the extreme CoM found and the support value dᵀp (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Support {
    /// Unit search direction (world xy).
    pub direction: Vector2<f64>,
    /// Extreme stable CoM in that direction (m, world xy).
    pub point: Point2<f64>,
}

impl Support {
    /// Support value h(d) = dᵀ point (m).
    #[must_use]
    pub fn value(&self) -> f64 {
        self.direction.dot(&self.point.coords)
    }
}

/// Angle of a direction in [0, 2π).
fn angle(d: &Vector2<f64>) -> f64 {
    let a = d.y.atan2(d.x);
    if a < 0.0 {
        a + std::f64::consts::TAU
    } else {
        a
    }
}

/// Corner of the outer approximation between two consecutive samples, and the area (m²) of the
/// triangle it adds to the inner edge.
pub(crate) fn outer_corner(a: &Support, b: &Support) -> (Point2<f64>, f64) {
    let edge = b.point - a.point;
    let det = cross2(&a.direction, &b.direction);
    if edge.norm() < 1e-12 || det < 1e-12 {
        return (a.point, 0.0);
    }
    let (ha, hb) = (a.value(), b.value());
    // Solve [d_aᵀ; d_bᵀ] q = [h_a; h_b].
    let q = Point2::new(
        (ha * b.direction.y - hb * a.direction.y) / det,
        (a.direction.x * hb - b.direction.x * ha) / det,
    );
    // The triangle lies to the right of the CCW edge a -> b.
    let area = 0.5 * -cross(&a.point, &b.point, &q);
    (q, area.max(0.0))
}

/// The sorted support samples and the triangle of each gap.
pub(crate) struct Projection {
    pub(crate) samples: Vec<Support>,
    /// Gaps whose triangle misses one of these discs cannot reach the region and count as closed.
    relevant_to: Vec<Disc>,
    /// Per gap: triangle area (m²) and distance (m) of its outer corner to the inner edge.
    gaps: Vec<Gap>,
}

#[derive(Debug, Clone, Copy)]
struct Gap {
    area: f64,
    distance: f64,
}

/// What to refine next: the largest triangle by area or by distance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Criterion {
    Area,
    Distance,
}

impl Projection {
    pub(crate) fn new(samples: Vec<Support>) -> Self {
        Self::within(samples, Vec::new())
    }

    /// A projection whose gaps count only where they can meet every disc of `discs`.
    pub(crate) fn within(mut samples: Vec<Support>, discs: Vec<Disc>) -> Self {
        samples.sort_by(|a, b| angle(&a.direction).total_cmp(&angle(&b.direction)));
        let mut p = Self {
            samples,
            relevant_to: discs,
            gaps: Vec::new(),
        };
        p.gaps = (0..p.samples.len()).map(|i| p.measure(i)).collect();
        p
    }

    fn corner(&self, i: usize) -> (Point2<f64>, f64) {
        let n = self.samples.len();
        outer_corner(&self.samples[i], &self.samples[(i + 1) % n])
    }

    fn measure(&self, i: usize) -> Gap {
        let n = self.samples.len();
        let (q, area) = self.corner(i);
        let (a, b) = (self.samples[i].point, self.samples[(i + 1) % n].point);
        if area > 0.0
            && self
                .relevant_to
                .iter()
                .any(|d| !d.meets_triangle(&a, &q, &b))
        {
            return Gap {
                area: 0.0,
                distance: 0.0,
            };
        }
        let edge = geom::Edge { start: a, end: b };
        let distance = if area > 0.0 {
            (edge.closest_point(&q).0 - q).norm()
        } else {
            0.0
        };
        Gap { area, distance }
    }

    /// Area of the inner approximation (m²).
    #[cfg(test)]
    pub(crate) fn inner_area(&self) -> f64 {
        let pts: Vec<Point2<f64>> = self.samples.iter().map(|s| s.point).collect();
        geom::shoelace_area(&pts).max(0.0)
    }

    /// Area between the inner and outer approximations (m²).
    pub(crate) fn gap_area(&self) -> f64 {
        self.gaps.iter().map(|g| g.area).sum()
    }

    /// Largest distance (m) of an outer corner to the inner polygon: a bound on the Hausdorff
    /// distance between the inner approximation and the true region.
    pub(crate) fn gap_distance(&self) -> f64 {
        self.gaps.iter().map(|g| g.distance).fold(0.0, f64::max)
    }

    /// The gap with the largest triangle and the direction to query there, or `None` when every
    /// triangle is empty.
    pub(crate) fn next_direction(&self, by: Criterion) -> Option<(usize, Vector2<f64>)> {
        let key = |g: &Gap| {
            if by == Criterion::Area {
                g.area
            } else {
                g.distance
            }
        };
        let (i, best) = self
            .gaps
            .iter()
            .map(key)
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(&b.1))?;
        if best <= 0.0 {
            return None;
        }
        let n = self.samples.len();
        let (a, b) = (&self.samples[i], &self.samples[(i + 1) % n]);
        let e = b.point - a.point;
        let mut d = Vector2::new(e.y, -e.x).normalize();
        // The outward normal lies strictly between the two directions for a convex region; solver
        // round-off can break that on a nearly flat gap, then bisect the angle instead.
        if !(cross2(&a.direction, &d) > 0.0 && cross2(&d, &b.direction) > 0.0) {
            d = (a.direction + b.direction).normalize();
        }
        Some((i, d))
    }

    /// Inserts a new sample after gap `i` and updates the two triangles it touches.
    pub(crate) fn insert(&mut self, i: usize, s: Support) {
        let n = self.samples.len();
        let at = i + 1;
        self.samples.insert(at, s);
        self.gaps.insert(
            at,
            Gap {
                area: 0.0,
                distance: 0.0,
            },
        );
        let n1 = n + 1;
        self.gaps[i] = self.measure(i);
        self.gaps[at] = self.measure(at % n1);
    }

    /// Inner approximation: hull of the support points (CCW, 1 to N vertices).
    pub(crate) fn inner_vertices(&self) -> Vec<Point2<f64>> {
        let pts: Vec<Point2<f64>> = self.samples.iter().map(|s| s.point).collect();
        hull_points(&pts, VERTEX_TOLERANCE)
    }

    /// Outer approximation: the corners of the support half-planes (CCW).
    pub(crate) fn outer_vertices(&self) -> Vec<Point2<f64>> {
        let mut pts: Vec<Point2<f64>> = (0..self.samples.len()).map(|i| self.corner(i).0).collect();
        pts.extend(self.samples.iter().map(|s| s.point));
        hull_points(&pts, VERTEX_TOLERANCE)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn sample(dx: f64, dy: f64, px: f64, py: f64) -> Support {
        Support {
            direction: Vector2::new(dx, dy).normalize(),
            point: Point2::new(px, py),
        }
    }

    #[test]
    fn corner_of_a_unit_square_gap() {
        let a = sample(1.0, 0.0, 1.0, 0.0);
        let b = sample(0.0, 1.0, 0.0, 1.0);
        let (q, area) = outer_corner(&a, &b);
        assert_relative_eq!(q, Point2::new(1.0, 1.0), epsilon = 1e-12);
        assert_relative_eq!(area, 0.5, epsilon = 1e-12);
    }

    #[test]
    fn square_converges_after_its_corners() {
        // Support samples of the square [-1, 1]^2 at the four axes, then refinement on the
        // diagonals finds the corners and every triangle closes.
        let mut p = Projection::new(vec![
            sample(0.0, 1.0, 0.0, 1.0),
            sample(1.0, 0.0, 1.0, 0.0),
            sample(-1.0, 0.0, -1.0, 0.0),
            sample(0.0, -1.0, 0.0, -1.0),
        ]);
        assert_relative_eq!(p.inner_area(), 2.0, epsilon = 1e-12);
        assert_relative_eq!(p.gap_area(), 2.0, epsilon = 1e-12);
        let mut steps = 0;
        while let Some((i, d)) = p.next_direction(Criterion::Area) {
            let corner = Point2::new(d.x.signum(), d.y.signum());
            p.insert(
                i,
                Support {
                    direction: d,
                    point: corner,
                },
            );
            steps += 1;
            assert!(steps <= 4);
        }
        assert_eq!(steps, 4);
        assert_relative_eq!(p.inner_area(), 4.0, epsilon = 1e-12);
        assert_eq!(p.inner_vertices().len(), 4);
        assert_eq!(p.outer_vertices().len(), 4);
    }
}

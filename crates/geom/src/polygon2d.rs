//! Convex polygons in the world xy-plane (m).

use nalgebra::{Point2, Vector2};

use crate::GeomError;

/// Points closer than this (m) are the same point when building a hull.
pub const HULL_TOLERANCE: f64 = 1e-12;

/// A convex polygon in the plane: at least three vertices, counter-clockwise, no three collinear,
/// the first vertex not repeated at the end. Coordinates in metres.
#[derive(Debug, Clone, PartialEq)]
pub struct ConvexPolygon {
    vertices: Vec<Point2<f64>>,
}

/// One edge of a [`ConvexPolygon`], from `start` to `end` (counter-clockwise order).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    /// First endpoint (m).
    pub start: Point2<f64>,
    /// Second endpoint (m).
    pub end: Point2<f64>,
}

impl Edge {
    /// Unit normal pointing into the polygon (the left of `start -> end`).
    #[must_use]
    pub fn inward_normal(&self) -> Vector2<f64> {
        let e = self.end - self.start;
        Vector2::new(-e.y, e.x) / e.norm()
    }

    /// Signed distance (m) from `p` to the edge's line: positive on the polygon's side.
    #[must_use]
    pub fn signed_distance(&self, p: &Point2<f64>) -> f64 {
        self.inward_normal().dot(&(p - self.start))
    }

    /// Closest point of the segment to `p`, with its parameter `alpha` in [0, 1] from `start`.
    #[must_use]
    pub fn closest_point(&self, p: &Point2<f64>) -> (Point2<f64>, f64) {
        let e = self.end - self.start;
        let len2 = e.norm_squared();
        let alpha = if len2 > 0.0 {
            ((p - self.start).dot(&e) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (self.start + e * alpha, alpha)
    }
}

/// z-component of the cross product of `a - o` and `b - o`: positive when `o, a, b` turn left.
#[must_use]
pub fn cross(o: &Point2<f64>, a: &Point2<f64>, b: &Point2<f64>) -> f64 {
    cross2(&(a - o), &(b - o))
}

/// z-component of the cross product of two plane vectors, `a.x b.y - a.y b.x`: positive when
/// `b` lies counter-clockwise of `a`.
#[must_use]
pub fn cross2(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Signed area (m²) of a closed polyline by the shoelace formula: positive when counter-clockwise.
#[must_use]
pub fn shoelace_area(points: &[Point2<f64>]) -> f64 {
    let n = points.len();
    if n < 3 {
        return 0.0;
    }
    let o = points[0];
    (1..n - 1)
        .map(|i| cross(&o, &points[i], &points[i + 1]))
        .sum::<f64>()
        * 0.5
}

/// Convex hull of `points` by Andrew's monotone chain, counter-clockwise, collinear and repeated
/// points dropped. Returns 0 (no input), 1 (all points equal), 2 (all collinear) or more vertices.
/// After the exact hull, a vertex closer than `tolerance` (m) to its predecessor, or to the chord of
/// its two neighbours (and projecting inside it), is dropped, repeatedly; this keeps the hull convex.
#[must_use]
pub fn hull_points(points: &[Point2<f64>], tolerance: f64) -> Vec<Point2<f64>> {
    let mut order = Vec::with_capacity(points.len());
    let mut hull = Vec::with_capacity(points.len() + 1);
    hull_indices(points, tolerance, &mut order, &mut hull);
    hull.iter().map(|&i| points[i]).collect()
}

/// The same hull as [`hull_points`], as indices into `points` written to `hull` (counter-clockwise).
/// `order` is scratch space. Neither allocates once their capacities reach `points.len() + 1`, so a
/// control loop can call this every period. Non-finite points are skipped.
pub fn hull_indices(
    points: &[Point2<f64>],
    tolerance: f64,
    order: &mut Vec<usize>,
    hull: &mut Vec<usize>,
) {
    order.clear();
    hull.clear();
    order.extend((0..points.len()).filter(|&i| points[i].x.is_finite() && points[i].y.is_finite()));
    order.sort_unstable_by(|&a, &b| {
        points[a]
            .x
            .total_cmp(&points[b].x)
            .then(points[a].y.total_cmp(&points[b].y))
    });
    order.dedup_by(|a, b| points[*a] == points[*b]);
    if order.len() < 3 {
        hull.extend_from_slice(order);
        if hull.len() == 2 && (points[hull[0]] - points[hull[1]]).norm() <= tolerance {
            hull.pop();
        }
        return;
    }
    let turns_left = |hull: &[usize], p: usize| {
        let n = hull.len();
        cross(&points[hull[n - 2]], &points[hull[n - 1]], &points[p]) > 0.0
    };
    for &p in order.iter() {
        while hull.len() >= 2 && !turns_left(hull, p) {
            hull.pop();
        }
        hull.push(p);
    }
    hull.pop();
    let start = hull.len();
    for &p in order.iter().rev() {
        while hull.len() >= start + 2 && !turns_left(hull, p) {
            hull.pop();
        }
        hull.push(p);
    }
    hull.pop();
    // Drop near-duplicate and near-collinear vertices.
    let mut changed = true;
    while changed && hull.len() >= 3 {
        changed = false;
        let n = hull.len();
        for i in 0..n {
            let (a, v, b) = (
                points[hull[(i + n - 1) % n]],
                points[hull[i]],
                points[hull[(i + 1) % n]],
            );
            let chord = (b - a).norm();
            // Only a vertex that projects inside its neighbours' chord is near-collinear; one beyond
            // an end (a spike of a thin polygon) is an end point of the hull and stays.
            let along = if chord > 0.0 {
                (v - a).dot(&(b - a)) / (chord * chord)
            } else {
                -1.0
            };
            let between = along > 0.0 && along < 1.0;
            let off_line = if chord > 0.0 {
                cross(&a, &b, &v).abs() / chord
            } else {
                f64::INFINITY
            };
            if (v - a).norm() <= tolerance || (between && off_line <= tolerance) {
                hull.remove(i);
                changed = true;
                break;
            }
        }
    }
    if hull.len() == 2 && (points[hull[0]] - points[hull[1]]).norm() <= tolerance {
        hull.pop();
    }
}

impl ConvexPolygon {
    /// A polygon from vertices that are already convex and counter-clockwise.
    ///
    /// # Errors
    /// [`GeomError::TooFewVertices`] for fewer than 3 points, [`GeomError::NonFinite`] for a NaN or
    /// infinite coordinate, [`GeomError::NotConvex`] if some three consecutive vertices do not turn left.
    pub fn new(vertices: Vec<Point2<f64>>) -> Result<Self, GeomError> {
        if let Some(i) = vertices
            .iter()
            .position(|p| !(p.x.is_finite() && p.y.is_finite()))
        {
            return Err(GeomError::NonFinite { index: i });
        }
        let n = vertices.len();
        if n < 3 {
            return Err(GeomError::TooFewVertices { count: n });
        }
        for i in 0..n {
            let (a, b, c) = (&vertices[i], &vertices[(i + 1) % n], &vertices[(i + 2) % n]);
            if cross(a, b, c) <= 0.0 {
                return Err(GeomError::NotConvex { index: (i + 1) % n });
            }
        }
        Ok(Self { vertices })
    }

    /// The axis-aligned rectangle [x0, x1] × [y0, y1] (m), counter-clockwise from (x0, y0).
    ///
    /// # Errors
    /// [`GeomError::TooFewVertices`] unless x0 < x1 and y0 < y1, [`GeomError::NonFinite`] for a
    /// NaN or infinite bound.
    pub fn rectangle(x0: f64, y0: f64, x1: f64, y1: f64) -> Result<Self, GeomError> {
        Self::hull(&[
            Point2::new(x0, y0),
            Point2::new(x1, y0),
            Point2::new(x1, y1),
            Point2::new(x0, y1),
        ])
    }

    /// Convex hull of `points` (any order, interior, repeated and collinear points dropped).
    ///
    /// # Errors
    /// [`GeomError::TooFewVertices`] when the hull has fewer than 3 vertices (a point or a segment),
    /// [`GeomError::NonFinite`] for a NaN or infinite coordinate.
    pub fn hull(points: &[Point2<f64>]) -> Result<Self, GeomError> {
        if let Some(i) = points
            .iter()
            .position(|p| !(p.x.is_finite() && p.y.is_finite()))
        {
            return Err(GeomError::NonFinite { index: i });
        }
        let vertices = hull_points(points, HULL_TOLERANCE);
        if vertices.len() < 3 {
            return Err(GeomError::TooFewVertices {
                count: vertices.len(),
            });
        }
        Ok(Self { vertices })
    }

    /// The vertices, counter-clockwise, first not repeated (m).
    #[must_use]
    pub fn vertices(&self) -> &[Point2<f64>] {
        &self.vertices
    }

    /// Number of vertices (and of edges).
    #[must_use]
    pub fn len(&self) -> usize {
        self.vertices.len()
    }

    /// Always false: a polygon has at least three vertices.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Edge `i`, from vertex `i` to vertex `i + 1` (cyclic).
    #[must_use]
    pub fn edge(&self, i: usize) -> Edge {
        let n = self.vertices.len();
        Edge {
            start: self.vertices[i % n],
            end: self.vertices[(i + 1) % n],
        }
    }

    /// The edges in counter-clockwise order.
    pub fn edges(&self) -> impl Iterator<Item = Edge> + '_ {
        (0..self.vertices.len()).map(|i| self.edge(i))
    }

    /// Area (m², positive).
    #[must_use]
    pub fn area(&self) -> f64 {
        shoelace_area(&self.vertices)
    }

    /// Area centroid (m).
    #[must_use]
    pub fn centroid(&self) -> Point2<f64> {
        let o = self.vertices[0];
        let mut acc = Vector2::zeros();
        let mut total = 0.0;
        for i in 1..self.vertices.len() - 1 {
            let (a, b) = (self.vertices[i], self.vertices[i + 1]);
            let w = cross(&o, &a, &b);
            acc += (o.coords + a.coords + b.coords) * (w / 3.0);
            total += w;
        }
        Point2::from(acc / total)
    }

    /// Signed distance (m) from `p` to each edge's line, in edge order: positive on the inner side.
    #[must_use]
    pub fn edge_distances(&self, p: &Point2<f64>) -> Vec<f64> {
        self.edges().map(|e| e.signed_distance(p)).collect()
    }

    /// Depth (m) of `p`: the smallest of its [`edge_distances`](Self::edge_distances), without
    /// allocating. Positive inside, where it equals the distance to the nearest edge; zero on the
    /// boundary; negative outside (minus the distance to the line of the most violated edge).
    #[must_use]
    pub fn depth(&self, p: &Point2<f64>) -> f64 {
        self.edges()
            .map(|e| e.signed_distance(p))
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether `p` is inside or on the boundary (within 1e-12 m).
    #[must_use]
    pub fn contains(&self, p: &Point2<f64>) -> bool {
        self.edges().all(|e| e.signed_distance(p) >= -1e-12)
    }

    /// Closest point of the boundary to `p`, with the index of the edge it lies on.
    #[must_use]
    pub fn closest_boundary_point(&self, p: &Point2<f64>) -> (Point2<f64>, usize) {
        let mut best = (self.vertices[0], 0, f64::INFINITY);
        for (i, e) in self.edges().enumerate() {
            let (c, _) = e.closest_point(p);
            let d = (c - p).norm();
            if d < best.2 {
                best = (c, i, d);
            }
        }
        (best.0, best.1)
    }

    /// Euclidean signed distance (m) from `p` to the boundary: positive inside, negative outside.
    #[must_use]
    pub fn signed_distance(&self, p: &Point2<f64>) -> f64 {
        let (c, _) = self.closest_boundary_point(p);
        let d = (c - p).norm();
        if self.contains(p) {
            d
        } else {
            -d
        }
    }

    /// Distance (m) from `p` to the polygon as a filled region: 0 inside.
    #[must_use]
    pub fn distance(&self, p: &Point2<f64>) -> f64 {
        self.signed_distance(p).min(0.0).abs()
    }

    /// Hausdorff distance (m) between the two filled polygons. For convex regions the farthest point
    /// of one from the other is a vertex, so this is exact.
    #[must_use]
    pub fn hausdorff(&self, other: &ConvexPolygon) -> f64 {
        let a = self
            .vertices
            .iter()
            .map(|p| other.distance(p))
            .fold(0.0, f64::max);
        let b = other
            .vertices
            .iter()
            .map(|p| self.distance(p))
            .fold(0.0, f64::max);
        a.max(b)
    }

    /// The polygon moved by `offset` (m).
    #[must_use]
    pub fn translated(&self, offset: &Vector2<f64>) -> Self {
        Self {
            vertices: self.vertices.iter().map(|p| p + offset).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    #[test]
    fn a_rectangle_is_its_four_corners() {
        let r = ConvexPolygon::rectangle(-1.0, 0.0, 2.0, 0.5).unwrap();
        assert_eq!(r.vertices.len(), 4);
        assert!((r.area() - 1.5).abs() < 1e-12);
        assert!(ConvexPolygon::rectangle(1.0, 0.0, 1.0, 2.0).is_err());
        assert!(ConvexPolygon::rectangle(0.0, 0.0, f64::NAN, 1.0).is_err());
    }

    fn square() -> ConvexPolygon {
        ConvexPolygon::hull(&[
            Point2::new(0.0, 0.0),
            Point2::new(2.0, 0.0),
            Point2::new(2.0, 1.0),
            Point2::new(0.0, 1.0),
        ])
        .unwrap()
    }

    #[test]
    fn depth_is_the_distance_to_the_nearest_edge_inside_and_negative_outside() {
        let p = square();
        assert_relative_eq!(p.depth(&Point2::new(0.5, 0.5)), 0.5, epsilon = 1e-15);
        assert_relative_eq!(p.depth(&Point2::new(1.8, 0.4)), 0.2, epsilon = 1e-15);
        assert_relative_eq!(p.depth(&Point2::new(2.0, 0.4)), 0.0, epsilon = 1e-15);
        assert_relative_eq!(p.depth(&Point2::new(2.5, 0.4)), -0.5, epsilon = 1e-15);
        let inside = Point2::new(0.3, 0.6);
        assert_relative_eq!(
            p.depth(&inside),
            p.signed_distance(&inside),
            epsilon = 1e-15
        );
        assert_relative_eq!(cross2(&Vector2::x(), &Vector2::y()), 1.0);
    }

    #[test]
    fn hull_drops_interior_collinear_and_repeated_points() {
        let pts = [
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(2.0, 0.0),
            Point2::new(2.0, 1.0),
            Point2::new(2.0, 1.0),
            Point2::new(1.0, 0.5),
            Point2::new(0.0, 1.0),
        ];
        let p = ConvexPolygon::hull(&pts).unwrap();
        assert_eq!(p.len(), 4);
        assert_relative_eq!(p.area(), 2.0, epsilon = 1e-12);
    }

    #[test]
    fn degenerate_hulls_are_reported() {
        assert_eq!(
            hull_points(&[Point2::new(1.0, 1.0), Point2::new(1.0, 1.0)], 1e-12).len(),
            1
        );
        let seg = hull_points(
            &[
                Point2::new(0.0, 0.0),
                Point2::new(1.0, 1.0),
                Point2::new(0.5, 0.5),
            ],
            1e-12,
        );
        assert_eq!(seg.len(), 2);
        // Nearly collinear points keep both far ends, whatever the round-off.
        let thin = [
            Point2::new(0.4, 0.3 - 4e-10),
            Point2::new(0.2 + 1e-8, 0.15 + 8e-9),
            Point2::new(5e-10, 3e-10),
            Point2::new(1.8e-9, 1.3e-9),
            Point2::new(0.4 - 2e-9, 0.3 - 1e-9),
        ];
        let seg = hull_points(&thin, 1e-7);
        assert_eq!(seg.len(), 2, "{seg:?}");
        assert!(((seg[0] - seg[1]).norm() - 0.5).abs() < 1e-7);
        assert!(matches!(
            ConvexPolygon::hull(&seg),
            Err(GeomError::TooFewVertices { count: 2 })
        ));
    }

    #[test]
    fn new_rejects_clockwise_and_nan() {
        let cw = vec![
            Point2::new(0.0, 0.0),
            Point2::new(0.0, 1.0),
            Point2::new(1.0, 0.0),
        ];
        assert!(matches!(
            ConvexPolygon::new(cw),
            Err(GeomError::NotConvex { .. })
        ));
        let nan = vec![
            Point2::new(0.0, 0.0),
            Point2::new(f64::NAN, 1.0),
            Point2::new(1.0, 0.0),
        ];
        assert!(matches!(
            ConvexPolygon::new(nan),
            Err(GeomError::NonFinite { index: 1 })
        ));
    }

    #[test]
    fn distances_and_closest_points() {
        let s = square();
        assert_relative_eq!(
            s.signed_distance(&Point2::new(1.0, 0.25)),
            0.25,
            epsilon = 1e-12
        );
        assert_relative_eq!(
            s.signed_distance(&Point2::new(3.0, 2.0)),
            -(2.0f64).sqrt(),
            epsilon = 1e-12
        );
        let (c, _) = s.closest_boundary_point(&Point2::new(1.0, -3.0));
        assert_relative_eq!(c, Point2::new(1.0, 0.0), epsilon = 1e-12);
        let d = s.edge_distances(&Point2::new(0.5, 0.5));
        assert_eq!(d.len(), 4);
        assert!(d.iter().all(|x| *x > 0.0));
        assert_relative_eq!(s.centroid(), Point2::new(1.0, 0.5), epsilon = 1e-12);
    }

    #[test]
    fn hausdorff_of_nested_squares() {
        let s = square();
        let big = ConvexPolygon::hull(&[
            Point2::new(-1.0, 0.0),
            Point2::new(2.0, 0.0),
            Point2::new(2.0, 1.0),
            Point2::new(-1.0, 1.0),
        ])
        .unwrap();
        assert_relative_eq!(s.hausdorff(&big), 1.0, epsilon = 1e-12);
        assert_relative_eq!(big.hausdorff(&s), 1.0, epsilon = 1e-12);
    }

    proptest! {
        #[test]
        fn hull_is_ccw_convex_and_contains_inputs(raw in proptest::collection::vec((-5.0f64..5.0, -5.0f64..5.0), 3..40)) {
            let pts: Vec<Point2<f64>> = raw.iter().map(|(x, y)| Point2::new(*x, *y)).collect();
            if let Ok(h) = ConvexPolygon::hull(&pts) {
                prop_assert!(ConvexPolygon::new(h.vertices().to_vec()).is_ok());
                prop_assert!(h.area() > 0.0);
                for p in &pts {
                    prop_assert!(h.signed_distance(p) > -1e-9);
                }
            }
        }
    }
}

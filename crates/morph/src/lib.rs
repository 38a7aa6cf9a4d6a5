#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod kinematics;
mod profile;

use geom::{ConvexPolygon, GeomError, Point2};

pub use kinematics::{EdgeKinematics, Frame};
pub use profile::KappaProfile;

/// Errors of this crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MorphError {
    /// A polygon given as vertices is not a valid convex polygon.
    #[error("{which} polygon: {source}")]
    Polygon {
        /// `"start"` or `"target"`.
        which: &'static str,
        /// What is wrong.
        source: GeomError,
    },
    /// κ or one of its derivatives is outside its domain.
    #[error("{name} = {value} must be {expected}")]
    BadKappa {
        /// Which argument.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The domain, in words.
        expected: &'static str,
    },
    /// A profile parameter is outside its domain.
    #[error("profile {name} = {value} must be {expected}")]
    BadProfile {
        /// Which parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The domain, in words.
        expected: &'static str,
    },
    /// The edge kinematics overflow floating point (κ̇ or κ̈ so large that their squares and
    /// products with the polygon's size leave f64).
    #[error("edge kinematics not finite ({quantity}): kappa_dot = {kappa_dot:e}, kappa_ddot = {kappa_ddot:e} are too large for this morph")]
    NotFinite {
        /// The first quantity found not finite.
        quantity: &'static str,
        /// κ̇ given (1/s).
        kappa_dot: f64,
        /// κ̈ given (1/s²).
        kappa_ddot: f64,
    },
    /// The query point is not finite.
    #[error("query point ({x}, {y}) must be finite")]
    BadPoint {
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
    },
    /// Saved correspondences are inconsistent.
    #[error("correspondences: {0}")]
    Correspondences(String),
    /// The assignment solver failed (it cannot on finite costs; reported rather than hidden).
    #[error("assignment solver failed")]
    Assignment,
    /// A polygon with more vertices than a morph takes ([`MAX_VERTICES`]: the assignment's cost
    /// matrix grows with the product of the two counts).
    #[error("{which} polygon has {count} vertices, more than {max}")]
    TooManyVertices {
        /// "start" or "target".
        which: &'static str,
        /// Its vertices.
        count: usize,
        /// [`MAX_VERTICES`].
        max: usize,
    },
}

/// Most vertices a morph's polygon may have (stability polygons have tens to hundreds).
pub const MAX_VERTICES: usize = 2000;

/// A morph between two convex polygons (the paper's Algorithm 1), saved as correspondences:
/// point k moves on the segment from `start_points[k]` (κ = 0) to `target_points[k]` (κ = 1).
/// Coordinates in metres, world xy. Building it is the only expensive step; [`Morph::at`] and
/// [`Morph::evaluate`] then cost O(K log K) for K correspondences.
#[derive(Debug, Clone, PartialEq)]
pub struct Morph {
    start: ConvexPolygon,
    target: ConvexPolygon,
    start_points: Vec<Point2<f64>>,
    target_points: Vec<Point2<f64>>,
    matched: Vec<Option<usize>>,
    cost: f64,
}

/// Subdivides a CCW vertex list by edge midpoints until it has at least `n` points (Algorithm 1).
fn subdivide(vertices: &[Point2<f64>], n: usize) -> Vec<Point2<f64>> {
    let mut pts = vertices.to_vec();
    while pts.len() < n {
        let m = pts.len();
        let mut next = Vec::with_capacity(2 * m);
        for i in 0..m {
            let (a, b) = (pts[i], pts[(i + 1) % m]);
            next.push(a);
            next.push(Point2::from((a.coords + b.coords) * 0.5));
        }
        pts = next;
    }
    pts
}

impl Morph {
    /// Algorithm 1 of Audren et al. 2016: subdivide `start` with edge midpoints until it has at
    /// least as many points as `target`, match every target vertex to a distinct start point so
    /// that the sum of distances is minimal (rectangular linear assignment, `lsap`), and send every
    /// unmatched start point to its orthogonal projection on the target's boundary. When `target`
    /// has more vertices than `start`, `start` is subdivided; when fewer, no subdivision is needed.
    ///
    /// # Errors
    /// [`MorphError::TooManyVertices`] for a polygon of more than [`MAX_VERTICES`] vertices,
    /// [`MorphError::Assignment`] if the assignment solver fails (not expected on finite input).
    pub fn between(start: &ConvexPolygon, target: &ConvexPolygon) -> Result<Self, MorphError> {
        for (which, p) in [("start", start), ("target", target)] {
            if p.len() > MAX_VERTICES {
                return Err(MorphError::TooManyVertices {
                    which,
                    count: p.len(),
                    max: MAX_VERTICES,
                });
            }
        }
        let start_points = subdivide(start.vertices(), target.len());
        let (rows, cols) = (target.len(), start_points.len());
        let mut costs = Vec::with_capacity(rows * cols);
        for t in target.vertices() {
            costs.extend(start_points.iter().map(|s| (t - s).norm()));
        }
        let (r, c) = lsap::solve(rows, cols, &costs, false).map_err(|_| MorphError::Assignment)?;
        let mut matched = vec![None; cols];
        let mut cost = 0.0;
        for (&ti, &si) in r.iter().zip(&c) {
            matched[si] = Some(ti);
            cost += costs[ti * cols + si];
        }
        let target_points = start_points
            .iter()
            .zip(&matched)
            .map(|(s, m)| match m {
                Some(ti) => target.vertices()[*ti],
                None => target.closest_boundary_point(s).0,
            })
            .collect();
        Ok(Self {
            start: start.clone(),
            target: target.clone(),
            start_points,
            target_points,
            matched,
            cost,
        })
    }

    /// [`Morph::between`] from raw vertex lists (CCW, convex, at least 3 each).
    ///
    /// # Errors
    /// [`MorphError::Polygon`] naming the list that is not a convex CCW polygon.
    pub fn between_vertices(
        start: &[Point2<f64>],
        target: &[Point2<f64>],
    ) -> Result<Self, MorphError> {
        let s = ConvexPolygon::new(start.to_vec()).map_err(|source| MorphError::Polygon {
            which: "start",
            source,
        })?;
        let t = ConvexPolygon::new(target.to_vec()).map_err(|source| MorphError::Polygon {
            which: "target",
            source,
        })?;
        Self::between(&s, &t)
    }

    /// A morph from saved correspondences (as a stance library stores them): start point k moves
    /// to target point k; `pairs` are the matched (start point, target vertex) indices and `cost`
    /// the assignment optimum (m), both kept as given. The start and target polygons are the hulls
    /// of the two point lists.
    ///
    /// # Errors
    /// [`MorphError::Correspondences`] for lists of different lengths, non-finite points or pairs
    /// out of range; [`MorphError::Polygon`] if either list spans no area.
    pub fn from_correspondences(
        start_points: Vec<Point2<f64>>,
        target_points: Vec<Point2<f64>>,
        pairs: &[(usize, usize)],
        cost: f64,
    ) -> Result<Self, MorphError> {
        let bad = |why: String| Err(MorphError::Correspondences(why));
        if start_points.len() != target_points.len() {
            return bad(format!(
                "{} start points but {} target points",
                start_points.len(),
                target_points.len()
            ));
        }
        if let Some(k) = start_points
            .iter()
            .chain(&target_points)
            .position(|p| !(p.x.is_finite() && p.y.is_finite()))
        {
            let (which, k) = if k < start_points.len() {
                ("start", k)
            } else {
                ("target", k - start_points.len())
            };
            return bad(format!("{which} point {k} is not finite"));
        }
        if !(cost.is_finite() && cost >= 0.0) {
            return bad(format!("cost {cost} must be finite and >= 0"));
        }
        let start = ConvexPolygon::hull(&start_points).map_err(|source| MorphError::Polygon {
            which: "start",
            source,
        })?;
        let target = ConvexPolygon::hull(&target_points).map_err(|source| MorphError::Polygon {
            which: "target",
            source,
        })?;
        let mut matched = vec![None; start_points.len()];
        for &(k, j) in pairs {
            if k >= matched.len() || matched[k].is_some() {
                return bad(format!(
                    "pair ({k}, {j}): start point out of range or matched twice"
                ));
            }
            if j >= target.vertices().len() {
                return bad(format!(
                    "pair ({k}, {j}): target vertex {j} out of range (the target has {})",
                    target.vertices().len()
                ));
            }
            matched[k] = Some(j);
        }
        Ok(Self {
            start,
            target,
            start_points,
            target_points,
            matched,
            cost,
        })
    }

    /// The start polygon (κ = 0).
    #[must_use]
    pub fn start(&self) -> &ConvexPolygon {
        &self.start
    }

    /// The target polygon (κ = 1).
    #[must_use]
    pub fn target(&self) -> &ConvexPolygon {
        &self.target
    }

    /// a_cur: the (subdivided) start points, in start order (m).
    #[must_use]
    pub fn start_points(&self) -> &[Point2<f64>] {
        &self.start_points
    }

    /// a_tar: where each start point goes at κ = 1 (m): a target vertex or a boundary projection.
    #[must_use]
    pub fn target_points(&self) -> &[Point2<f64>] {
        &self.target_points
    }

    /// The assignment: `(k, j)` for start point `k` matched to target vertex `j`, in start order.
    /// Start points not listed go to their projection on the target's boundary.
    #[must_use]
    pub fn pairs(&self) -> Vec<(usize, usize)> {
        self.matched
            .iter()
            .enumerate()
            .filter_map(|(k, m)| m.map(|j| (k, j)))
            .collect()
    }

    /// Sum of the matched distances (m): the assignment optimum.
    #[must_use]
    pub fn cost(&self) -> f64 {
        self.cost
    }

    /// Number of correspondences K.
    #[must_use]
    pub fn len(&self) -> usize {
        self.start_points.len()
    }

    /// Always false: a morph has at least three correspondences.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Point k at κ: (1 − κ) a_cur_k + κ a_tar_k.
    #[must_use]
    pub fn point(&self, k: usize, kappa: f64) -> Point2<f64> {
        Point2::from(
            self.start_points[k].coords * (1.0 - kappa) + self.target_points[k].coords * kappa,
        )
    }

    /// The convex polygon of the interpolated points at κ ∈ [0, 1]: `at(0)` is the start polygon
    /// and `at(1)` the target, as point sets. Allocates; a control loop uses [`Morph::evaluate`].
    ///
    /// # Errors
    /// [`MorphError::BadKappa`] for κ outside [0, 1] or NaN; [`MorphError::Polygon`] if the
    /// interpolated points degenerate to a segment or a point (possible only for polygons that
    /// cross over each other, such as a polygon and its point reflection, never for nested ones).
    pub fn at(&self, kappa: f64) -> Result<ConvexPolygon, MorphError> {
        check_kappa(kappa)?;
        let pts: Vec<Point2<f64>> = (0..self.len()).map(|k| self.point(k, kappa)).collect();
        ConvexPolygon::hull(&pts).map_err(|source| MorphError::Polygon {
            which: "interpolated",
            source,
        })
    }

    /// Area (m²) of the polygon at κ.
    ///
    /// # Errors
    /// As [`Morph::at`].
    pub fn area_at(&self, kappa: f64) -> Result<f64, MorphError> {
        Ok(self.at(kappa)?.area())
    }
}

pub(crate) fn check_kappa(kappa: f64) -> Result<(), MorphError> {
    if (0.0..=1.0).contains(&kappa) {
        Ok(())
    } else {
        Err(MorphError::BadKappa {
            name: "kappa",
            value: kappa,
            expected: "in [0, 1]",
        })
    }
}

#[cfg(test)]
mod size_tests {
    use super::*;

    #[test]
    fn a_polygon_of_too_many_vertices_is_refused_not_assigned() {
        let circle = |n: usize| {
            let pts: Vec<Point2<f64>> = (0..n)
                .map(|k| {
                    #[allow(clippy::cast_precision_loss)]
                    let a = k as f64 * std::f64::consts::TAU / n as f64;
                    Point2::new(a.cos(), a.sin())
                })
                .collect();
            ConvexPolygon::new(pts).unwrap()
        };
        let (small, big) = (circle(8), circle(MAX_VERTICES + 1));
        let e = Morph::between(&small, &big).unwrap_err().to_string();
        assert!(e.contains("target") && e.contains("2001"), "{e}");
        assert!(Morph::between(&small, &circle(40)).is_ok());
    }
}

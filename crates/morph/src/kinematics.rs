//! Analytic edge kinematics of a morphing polygon (paper section IV, eqs. 5 to 8).
//!
//! Point k moves as v_k(κ) = (1 − κ) a_cur_k + κ a_tar_k, so v̇_k = (a_tar_k − a_cur_k) κ̇ and
//! v̈_k = (a_tar_k − a_cur_k) κ̈ (κ is linear in the points).
//!
//! For a hull edge from v_k to v_l the paper's unnormalised normal is n = N (v_l − v_k) with
//! N = [[0, −1], [1, 0]] (eq. 6): a +90° rotation, so for a counter-clockwise polygon n points
//! **into** the polygon. Then n = (1 − κ) n_cur + κ n_tar (eq. 7) with n_cur = N (a_cur_l − a_cur_k)
//! and n_tar = N (a_tar_l − a_tar_k), and
//!
//!   dⁿn/dtⁿ = (n_tar − n_cur) dⁿκ/dtⁿ.
//!
//! The paper's eq. 8 prints (n_cur − n_tar): differentiating eq. 7 gives −n_cur + n_tar, so eq. 8
//! has a sign slip. The finite-difference tests below check the sign used here.
//!
//! Unit normal u = n / r, r = ‖n‖: u̇ = (ṅ − u (u·ṅ)) / r and
//! ü = (n̈ − u (u·n̈) − u (u̇·ṅ) − 2 u̇ (u·ṅ)) / r (differentiate r u = n twice with ṙ = u·ṅ).
//! When two points map to the same target point, n_tar = 0 and n = (1 − κ) n_cur keeps its
//! direction while its norm goes to zero; as the paper does, the direction is then held constant
//! (the formulas give u̇ = ü = 0 exactly, and at r ≈ 0 the direction of n_cur is used).
//!
//! Closest point p = v_k + α e on the edge, e = v_l − v_k, α = (c − v_k)·e / (e·e) clamped to
//! [0, 1], for a query point c held fixed. With g = (c − v_k)·e and h = e·e (g = α h):
//! α̇ = (ġ − α ḣ)/h, α̈ = (g̈ − 2 α̇ ḣ − α ḧ)/h, ṗ = v̇_k + α̇ e + α ė, p̈ = v̈_k + α̈ e + 2 α̇ ė + α ë
//! (eq. 5 with the α terms kept; the paper then neglects them, a choice left to the controller;
//! on a clamped end α̇ = α̈ = 0).
//!
//! Signed distance of c to the edge's line, positive inside: δ = uᵀ(c − v_k), and with c fixed
//! δ̇ = u̇ᵀ(c − v_k) − uᵀv̇_k, δ̈ = üᵀ(c − v_k) − 2 u̇ᵀv̇_k − uᵀv̈_k. A moving CoM adds uᵀċ to δ̇ and
//! 2 u̇ᵀċ + uᵀc̈ to δ̈ (eqs. 2 and 3).

use geom::{hull_indices, Point2, Vector2};

use crate::{check_kappa, Morph, MorphError};

/// Below this norm (m) an edge normal has no direction of its own.
const TINY_NORMAL: f64 = 1e-12;

/// Kinematics of one edge of the polygon at κ, from correspondence `start_index` to `end_index`
/// (counter-clockwise), given κ, κ̇ (1/s), κ̈ (1/s²) and a fixed query point c (m).
/// Positions in m, velocities in m/s, accelerations in m/s² (world xy).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EdgeKinematics {
    /// Index k of the first endpoint among the correspondences.
    pub start_index: usize,
    /// Index l of the second endpoint.
    pub end_index: usize,
    /// v_k and its derivatives.
    pub start: [Vector2<f64>; 3],
    /// v_l and its derivatives.
    pub end: [Vector2<f64>; 3],
    /// Unnormalised inward normal n = N (v_l − v_k) (m) and its derivatives (eqs. 6 to 8).
    pub normal: [Vector2<f64>; 3],
    /// Unit inward normal u and its derivatives.
    pub unit_normal: [Vector2<f64>; 3],
    /// Closest point p of the edge to c and its derivatives.
    pub closest: [Vector2<f64>; 3],
    /// Parameter α of p from v_k (0 at v_k, 1 at v_l) and its derivatives.
    pub alpha: [f64; 3],
    /// Signed distance δ of c to the edge's line (positive inside) and its derivatives, c fixed.
    pub delta: [f64; 3],
}

/// Buffers for [`Morph::evaluate`]: built once, reused every control period without allocation.
#[derive(Debug, Clone, Default)]
pub struct Frame {
    /// Interpolated points v_k at κ (m), one per correspondence.
    pub points: Vec<Point2<f64>>,
    /// Hull of `points`, counter-clockwise, as indices into `points`.
    pub hull: Vec<usize>,
    /// One entry per hull edge, in hull order.
    pub edges: Vec<EdgeKinematics>,
    order: Vec<usize>,
}

impl Frame {
    /// Buffers sized for `morph`.
    #[must_use]
    pub fn new(morph: &Morph) -> Self {
        let k = morph.len() + 1;
        Self {
            points: Vec::with_capacity(k),
            hull: Vec::with_capacity(k),
            edges: Vec::with_capacity(k),
            order: Vec::with_capacity(k),
        }
    }
}

/// N = [[0, −1], [1, 0]]: rotation by +90°.
fn rot(v: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-v.y, v.x)
}

impl EdgeKinematics {
    /// The name of the first quantity with a non-finite entry, if any.
    fn first_not_finite(&self) -> Option<&'static str> {
        let finite = |v: &[Vector2<f64>; 3]| v.iter().all(|x| x.x.is_finite() && x.y.is_finite());
        [
            ("start", finite(&self.start)),
            ("end", finite(&self.end)),
            ("normal", finite(&self.normal)),
            ("unit_normal", finite(&self.unit_normal)),
            ("closest", finite(&self.closest)),
            ("alpha", self.alpha.iter().all(|x| x.is_finite())),
            ("delta", self.delta.iter().all(|x| x.is_finite())),
        ]
        .into_iter()
        .find(|(_, ok)| !ok)
        .map(|(name, _)| name)
    }
}

impl Morph {
    /// The polygon at κ and the kinematics of all its edges, into `frame` (no allocation once
    /// `frame` comes from [`Frame::new`] for this morph). `kappa` in [0, 1]; `kappa_dot` (1/s) and
    /// `kappa_ddot` (1/s²) finite; `point` is the query point c (the CoM, m).
    ///
    /// # Errors
    /// [`MorphError::BadKappa`] or [`MorphError::BadPoint`] for out-of-domain arguments,
    /// [`MorphError::NotFinite`] when κ̇ or κ̈ are so large that the kinematics overflow.
    pub fn evaluate(
        &self,
        kappa: f64,
        kappa_dot: f64,
        kappa_ddot: f64,
        point: &Point2<f64>,
        frame: &mut Frame,
    ) -> Result<(), MorphError> {
        check_kappa(kappa)?;
        for (name, value) in [("kappa_dot", kappa_dot), ("kappa_ddot", kappa_ddot)] {
            if !value.is_finite() {
                return Err(MorphError::BadKappa {
                    name,
                    value,
                    expected: "finite",
                });
            }
        }
        if !(point.x.is_finite() && point.y.is_finite()) {
            return Err(MorphError::BadPoint {
                x: point.x,
                y: point.y,
            });
        }
        frame.points.clear();
        frame
            .points
            .extend((0..self.len()).map(|k| self.point(k, kappa)));
        hull_indices(&frame.points, 1e-12, &mut frame.order, &mut frame.hull);
        frame.edges.clear();
        let m = frame.hull.len();
        if m < 2 {
            return Ok(());
        }
        let kd = [1.0, kappa_dot, kappa_ddot];
        for h in 0..m {
            let (k, l) = (frame.hull[h], frame.hull[(h + 1) % m]);
            let edge = self.edge(k, l, kappa, kd, point);
            if let Some(quantity) = edge.first_not_finite() {
                frame.edges.clear();
                return Err(MorphError::NotFinite {
                    quantity,
                    kappa_dot,
                    kappa_ddot,
                });
            }
            frame.edges.push(edge);
        }
        Ok(())
    }

    fn edge(
        &self,
        k: usize,
        l: usize,
        kappa: f64,
        kd: [f64; 3],
        c: &Point2<f64>,
    ) -> EdgeKinematics {
        let (ck, cl) = (self.start_points[k].coords, self.start_points[l].coords);
        let (tk, tl) = (self.target_points[k].coords, self.target_points[l].coords);
        let vk = ck * (1.0 - kappa) + tk * kappa;
        let vl = cl * (1.0 - kappa) + tl * kappa;
        let start = [vk, (tk - ck) * kd[1], (tk - ck) * kd[2]];
        let end = [vl, (tl - cl) * kd[1], (tl - cl) * kd[2]];
        // Eqs. 6-8 (with eq. 8's sign corrected): n^(i) = (n_tar − n_cur) κ^(i).
        let n_cur = rot(cl - ck);
        let n_tar = rot(tl - tk);
        let n = n_cur * (1.0 - kappa) + n_tar * kappa;
        let normal = [n, (n_tar - n_cur) * kd[1], (n_tar - n_cur) * kd[2]];
        let r = n.norm();
        let unit_normal = if r > TINY_NORMAL {
            let u = n / r;
            let (nd, ndd) = (normal[1], normal[2]);
            let ud = (nd - u * u.dot(&nd)) / r;
            let udd = (ndd - u * u.dot(&ndd) - u * ud.dot(&nd) - ud * (2.0 * u.dot(&nd))) / r;
            [u, ud, udd]
        } else {
            // Zero-length edge (two points on one target point at κ = 1): keep the direction.
            let dir = if n_cur.norm() > TINY_NORMAL {
                n_cur
            } else {
                n_tar
            };
            let u = if dir.norm() > TINY_NORMAL {
                dir.normalize()
            } else {
                Vector2::zeros()
            };
            [u, Vector2::zeros(), Vector2::zeros()]
        };
        // Closest point with α's derivatives.
        let e = [end[0] - start[0], end[1] - start[1], end[2] - start[2]];
        let w = c.coords - vk;
        let (g, hh) = (w.dot(&e[0]), e[0].dot(&e[0]));
        let mut alpha = [0.0; 3];
        if hh > 0.0 {
            let raw = g / hh;
            alpha[0] = raw.clamp(0.0, 1.0);
            if raw > 0.0 && raw < 1.0 {
                let gd = -start[1].dot(&e[0]) + w.dot(&e[1]);
                let gdd = -start[2].dot(&e[0]) - 2.0 * start[1].dot(&e[1]) + w.dot(&e[2]);
                let hd = 2.0 * e[0].dot(&e[1]);
                let hdd = 2.0 * (e[1].dot(&e[1]) + e[0].dot(&e[2]));
                alpha[1] = (gd - raw * hd) / hh;
                alpha[2] = (gdd - 2.0 * alpha[1] * hd - raw * hdd) / hh;
            }
        }
        let closest = [
            start[0] + e[0] * alpha[0],
            start[1] + e[0] * alpha[1] + e[1] * alpha[0],
            start[2] + e[0] * alpha[2] + e[1] * (2.0 * alpha[1]) + e[2] * alpha[0],
        ];
        let [u, ud, udd] = unit_normal;
        let delta = [
            u.dot(&w),
            ud.dot(&w) - u.dot(&start[1]),
            udd.dot(&w) - 2.0 * ud.dot(&start[1]) - u.dot(&start[2]),
        ];
        EdgeKinematics {
            start_index: k,
            end_index: l,
            start,
            end,
            normal,
            unit_normal,
            closest,
            alpha,
            delta,
        }
    }
}

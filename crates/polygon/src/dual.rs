//! The support problem in its Lagrange dual, solved by the small dense methods of [`crate::ssn`],
//! [`crate::ipm6`] and [`crate::ipm`] and certified by the contact forces it yields (design note:
//! `../shared/notes/polygon-support-dual.md`).
//!
//! # Formulation
//! The primal (module `socp`) is max dᵀc over the point forces f̂ᵢ ∈ Kᵢ (units of m g, world
//! axes) and the CoM c (relative to the origin o, the mean contact point), subject to
//! Σ f̂ᵢ = e_z, Σ rᵢ × f̂ᵢ + (−c_y, c_x, 0) = 0 and the extra cone constraints A_j x + b_j ∈ C_j
//! (force limits (F̂, Σ_C f̂) ∈ SOC(4); torque boxes τ̂ ∓ Σ_C qᵢ × f̂ᵢ ≥ 0, qᵢ = pᵢ − p_τ; CoM boxes
//! and circles on c). With multipliers y_f, y_m of the balance rows and λ_j ∈ C_j* (each C_j is
//! self-dual), the Lagrangian's supremum over f̂ and c gives the dual
//!
//!   h(d) = min −y_f,z + Σ_j b_jᵀ λ_j
//!   s.t.   Jᵀ y_m + Σ_j A_{j,c}ᵀ λ_j = −d                       (c's stationarity, 2 rows)
//!          −gᵢ ∈ Kᵢ*,  gᵢ = y_f + y_m × rᵢ + Σ_j A_{j,i}ᵀ λ_j      (every point)
//!          λ_j ∈ C_j,
//!
//! with J c = (−c_y, c_x, 0) and Kᵢ* = {s : μ‖s_t‖ ≤ s_n}, in the standard cone as
//! (s_n, μ s_t₁, μ s_t₂) ∈ Q (a non-negative s_n alone for μ = 0). Unknowns: 6 plus 4 per force
//! limit, 6 per torque limit and 4 or 3 per CoM bound, however many points there are.
//!
//! # Certificate
//! The interior-point method's multipliers zᵢ of the rows −gᵢ ∈ Kᵢ* are the primal forces:
//! f̂ᵢ = Mᵢᵀ zᵢ (Mᵢ the rows n, μ t₁, μ t₂), inside their friction cones by construction, and c
//! follows from the moment rows. An answer is used only if those forces balance the weight to
//! [`RESIDUAL`] (m g), meet every limit and CoM bound to [`RESIDUAL`], and the gap between the dual
//! objective and dᵀc is at most [`GAP`] (m). Anything else goes to Clarabel.
//!
//! The dual objective bounds h(d) from above only at a dual-feasible point. The interior-point
//! iterates are strictly inside the cones and meet the equality rows to the feasibility
//! tolerance; the Newton answers meet G x + s = h with s ∈ K and A x = b to [`NEWTON_TOLERANCE`],
//! the same bound.
//!
//! # Which method answers
//! Directions come in neighbouring pairs (the iterative projection queries between two solved
//! directions), and the dual's answer moves little between neighbours unless its active cones
//! change. So, per direction:
//! 1. Newton's method ([`crate::ssn`]) from the combination of the kept answers on either side
//!    (`combine`: for d = α d_a + β d_b, the slacks and unknowns weighted by α, β and the
//!    forces and CoM by α/(α+β), β/(α+β), a feasible point), if both sides' cones are on the
//!    same pieces. Then from the kept answer nearest in angle on each side (within
//!    [`START_ANGLE`]), nearer first, unless the two sides differ on [`SKIP_DIFFERENT`] cones or
//!    more. It converges in three to five steps when the active cones are those of the start,
//!    and gives up within one or two otherwise. These runs take the sharper penalty
//!    [`NEIGHBOUR_PENALTY`].
//! 2. Otherwise the interior-point method, which hands its iterate to Newton's method once μ is
//!    below each of [`HANDOFF`]'s levels ([`HANDOFF_WARM`]'s from a warm start: its central
//!    path has found the active cones by then), and goes on to its own end if that fails too.
//!    The fixed-size one starts from the combination of step 1 moved [`BETWEEN_SHIFT`] into the
//!    cones, else from the nearest kept answer within [`START_ANGLE`] moved [`WARM_SHIFT`], if
//!    there is one, and runs again from the cones' centres if that run gives no certified
//!    answer. The general solver (a frictionless contact) runs from the cones' centres to its
//!    end.
//!
//! Measured with `polygon_stats` against the single-neighbour starts (Newton steps and
//! interior-point iterations per polygon at 1e-3 m², which repeat exactly): four limited
//! contacts 788 and 456 → 625 and 362, the limited ramp 314 and 276 → 258 and 230, the ramp
//! with a bilateral hand 362 and 91 → 303 and 85, the ladder 250 and 118 → 210 and 116; the
//! three-contact ramp, far inside its target, 146 and 49 → 138 and 69.
//! 3. Otherwise Clarabel (the caller).

use geom::{ComBound, Point2, Stance, Vector2, Vector3};
use nalgebra::{DMatrix, DVector, Matrix3};

use crate::ipm::{Cone, Ipm, Options, Problem, Solution};
use crate::ipm6::Ipm6;
use crate::ssn::{project_soc, Ssn};
use crate::ssn6::Ssn6;

/// Largest equilibrium and limit residual (units of m g, and m for CoM bounds) of a certified
/// answer.
pub(crate) const RESIDUAL: f64 = 1e-9;
/// Largest gap (m) between the dual objective and dᵀc of a certified answer.
pub(crate) const GAP: f64 = 1e-8;

/// The iteration stops where its answer can be certified: residuals within [`RESIDUAL`], the
/// complementarity gap within [`GAP`] (tighter stops cost iterations and, at degenerate faces,
/// accuracy the refinement cannot recover).
const OPTIONS: Options = Options {
    feasibility: RESIDUAL,
    gap: GAP,
    max_iterations: 30,
};

/// One contact point of the stance.
struct Point {
    /// Rows n, μ t₁, μ t₂ (μ = 0: n only).
    m: Matrix3<f64>,
    frictionless: bool,
    /// Arm from the origin (m).
    r: Vector3<f64>,
    /// Its contact.
    contact: usize,
}

/// A limit or bound with its multiplier block's first column.
enum Extra {
    Force {
        contact: usize,
        limit: f64,
        col: usize,
    },
    Torque {
        contact: usize,
        arm_origin: Vector3<f64>,
        limit: Vector3<f64>,
        col: usize,
    },
    Box {
        center: Vector2<f64>,
        half: Vector2<f64>,
    },
    Circle {
        center: Vector2<f64>,
        radius: f64,
    },
}

/// The dual support problem of one stance, assembled once; only b = −d changes per direction.
pub(crate) struct DualSupport {
    problem: Problem,
    solver: Solver,
    points: Vec<Point>,
    extras: Vec<Extra>,
    origin: Point2<f64>,
    /// The origin (m, world), the mean contact point.
    origin3: Vector3<f64>,
    /// Work: each point's and each contact's force of the last answer (units of m g).
    point_forces: Vec<Vector3<f64>>,
    contact_forces: Vec<Vector3<f64>>,
    /// Interior-point iterations of the solved directions, in all.
    pub(crate) iterations: usize,
    /// The Newton method, the certified answers it starts from, and a start's buffer.
    newton: Newton,
    starts: Starts,
    start: Vec<f64>,
    /// The slacks s and multipliers z of the combined start (`combine`), apart.
    point: Vec<f64>,
    /// Directions Newton's method answered: from a neighbouring answer, and from a paused
    /// interior-point iterate.
    pub(crate) newton_solves: usize,
    pub(crate) handoffs: usize,
}

/// Newton starts further than this (rad) from the direction are not tried.
const START_ANGLE: f64 = 0.6;
/// The interior-point method hands its iterate to the Newton method once μ is below each of
/// these, from the cones' centres.
const HANDOFF: [f64; 3] = [1e-2, 1e-5, 1e-7];
/// The same from a kept answer: measured with `polygon_stats`, hand-offs at μ < 1e-2 from a warm
/// start answered 10 of 257 directions on the shipped and limited stances, each failure a
/// Newton step spent.
const HANDOFF_WARM: [f64; 2] = [1e-5, 1e-7];
/// How far into the cones (along their axes) a kept answer is shifted to start the
/// interior-point method from.
const WARM_SHIFT: f64 = 0.03;
/// The same for the combination of the answers on either side, which is feasible (module
/// docs): measured against 0.01, 0.03 and 0.1, fewest interior-point iterations on the limited
/// stances.
const BETWEEN_SHIFT: f64 = 0.003;
/// The penalty factor of Newton's method from kept answers (and 1 from a paused interior-point
/// iterate, whose nearly degenerate cones a sharp penalty throws far): measured against 0.01,
/// 0.1, 0.3 and 1, fewest Newton steps on the limited stances and the ladder.
const NEIGHBOUR_PENALTY: f64 = 0.03;
/// Starts tried per direction: the nearest kept answer on each side, nearer first.
const TRIED: usize = 2;
/// Neighbours whose answers have at least this many cones on different pieces (`combine`) are
/// not tried as Newton starts: the interior-point method runs at once. Measured with
/// `polygon_stats` (one run at 1e-3 and one at 1e-4 m²), Newton's method from a neighbour
/// answered 17 of the 80 directions between neighbours differing in 6 or more on
/// `limited_four_contacts`, none of 27 on `ramp_limited` and 2 of 6 on the ladder, and each
/// failure costs one to three steps per start. Against trying every start, in two runs each,
/// a threshold of 12 or 8 changed little and 5 or 4 lost more Newton answers than it saved
/// (4: `limited_four_contacts` 4.68-4.93 ms against 4.55-4.59). With 6, in four interleaved
/// pairs (best of 40 each), `ramp_limited` went from 1.78 to 1.60 ms (1e-4: 2.42 to 2.24),
/// `limited_four_contacts` from 4.61 to 4.50 ms (8.01 to 7.68 at 1e-4, where the default 200
/// steps stopped it short of the precision), and the other stances moved within ±1.5%.
const SKIP_DIFFERENT: usize = 6;
/// Equality rows of the dual (c's stationarity): the multipliers ν at a start's end.
const EQUALITIES: usize = 2;
/// Certified answers kept as Newton starts by a run of support directions one at a time
/// ([`crate::SupportProblem`]): the newest this many. A polygon keeps every answer it makes
/// instead (4 plus `Settings::max_iterations`, 204 by default). With 64 kept there,
/// `limited_four_contacts` lost the neighbours of its later directions (106 at 1e-3 m², 309 at
/// 1e-4): measured with `polygon_stats` (3 interleaved pairs, best of 40 each), keeping them all
/// gave it 61 answers by Newton's method from a neighbour instead of 57 at 1e-3 m² (3.96 to 3.76
/// ms) and 249 of 309 instead of 196 at 1e-4 (10.15 to 7.20 ms), `ramp_bilateral_hand` at 1e-4
/// 1.49 to 1.42 ms, the others within 1%. A run of 2,000 turning directions (`support_stats`)
/// was 2-4% slower with 256 kept than with 64, so it keeps 64.
pub(crate) const STREAM_KEPT: usize = 64;
/// Kept answers the buffers have room for from the start: a polygon's at the default settings.
const RESERVED: usize = 204;
/// The Newton path's residual tolerance: the certificate's [`RESIDUAL`], the bound the
/// interior-point answers meet too. Its residual's rows include the certificate's (equilibrium
/// and limits, in m g), so a run stopped here nearly always certifies. Two digits inside
/// (1e-11), as before, cost one more step in about a third of the answered runs: 3-4% more
/// instructions on the limited stances and the ladder (`crates/polygon/README.md`).
const NEWTON_TOLERANCE: f64 = RESIDUAL;

/// An angle (rad) ordered by `total_cmp`, as a map key.
#[derive(Clone, Copy, PartialEq)]
struct Angle(f64);

impl Eq for Angle {}

impl PartialOrd for Angle {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Angle {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

/// Certified answers by the angle of their direction (in (−π, π]), the newest `cap` of them,
/// with an index by angle for the neighbours' look-up.
struct Starts {
    len: usize,
    cap: usize,
    angles: Vec<f64>,
    data: Vec<f64>,
    by_angle: std::collections::BTreeMap<Angle, usize>,
    next: usize,
}

impl Starts {
    fn new(len: usize, cap: usize) -> Self {
        // Room for a polygon's answers at the default settings; more grow the buffers.
        let cap = cap.max(1);
        Self {
            len,
            cap,
            angles: Vec::with_capacity(RESERVED.min(cap)),
            data: Vec::with_capacity(RESERVED.min(cap) * len),
            by_angle: std::collections::BTreeMap::new(),
            next: 0,
        }
    }

    /// The kept answers nearest `angle` on either side within [`START_ANGLE`], nearer first
    /// (one at `angle` itself counts as above it).
    fn neighbours(&self, angle: f64) -> [Option<usize>; 2] {
        use std::f64::consts::TAU;
        let angle = Self::normal(angle);
        let key = Angle(angle);
        let above = self
            .by_angle
            .range(key..)
            .next()
            .or_else(|| self.by_angle.iter().next())
            .map(|(a, &k)| ((a.0 - angle).rem_euclid(TAU), k))
            .filter(|&(gap, _)| gap < START_ANGLE);
        let below = self
            .by_angle
            .range(..key)
            .next_back()
            .or_else(|| self.by_angle.iter().next_back())
            .map(|(a, &k)| ((angle - a.0).rem_euclid(TAU), k))
            // Not the answer at `angle` itself (reached round the circle when none is below);
            // never the one above either, since START_ANGLE < π.
            .filter(|&(gap, _)| gap > 0.0 && gap < START_ANGLE);
        let (below, above) = (
            below.map_or((START_ANGLE, None), |(g, k)| (g, Some(k))),
            above.map_or((START_ANGLE, None), |(g, k)| (g, Some(k))),
        );
        if below.0 <= above.0 {
            [below.1, above.1]
        } else {
            [above.1, below.1]
        }
    }

    /// `angle` (rad, in [−π, π] as `atan2` gives it) in (−π, π]: −π and π are one direction.
    fn normal(angle: f64) -> f64 {
        if angle <= -std::f64::consts::PI {
            angle + std::f64::consts::TAU
        } else {
            angle
        }
    }

    fn row(&self, k: usize) -> &[f64] {
        &self.data[k * self.len..(k + 1) * self.len]
    }

    /// The unit direction of kept answer `k`.
    fn direction(&self, k: usize) -> Vector2<f64> {
        Vector2::new(self.angles[k].cos(), self.angles[k].sin())
    }

    /// A slot for the answer at `angle`: the one already kept at that angle, a new one, or the
    /// oldest once `cap` are kept.
    fn slot(&mut self, angle: f64) -> &mut [f64] {
        let angle = Self::normal(angle);
        let k = if let Some(&k) = self.by_angle.get(&Angle(angle)) {
            k
        } else if self.angles.len() < self.cap {
            self.angles.push(angle);
            self.data.resize(self.angles.len() * self.len, 0.0);
            self.by_angle.insert(Angle(angle), self.angles.len() - 1);
            self.angles.len() - 1
        } else {
            let k = self.next;
            self.next = (self.next + 1) % self.cap;
            self.by_angle.remove(&Angle(self.angles[k]));
            self.angles[k] = angle;
            self.by_angle.insert(Angle(angle), k);
            k
        };
        &mut self.data[k * self.len..(k + 1) * self.len]
    }
}

impl DualSupport {
    /// Unknowns of the dual problem of `stance`: 6, plus 4 per force limit, 6 per torque limit,
    /// 4 per CoM box and 3 per CoM circle.
    pub(crate) fn unknowns(stance: &Stance) -> usize {
        6 + stance
            .contacts
            .iter()
            .map(|c| {
                4 * usize::from(c.max_force.is_some()) + 6 * usize::from(c.max_torque.is_some())
            })
            .sum::<usize>()
            + stance
                .com_bounds
                .iter()
                .map(|b| match b {
                    ComBound::Box { .. } => 4,
                    ComBound::Circle { .. } => 3,
                })
                .sum::<usize>()
    }

    /// The dual problem of a validated stance.
    pub(crate) fn new(stance: &Stance, keep: usize) -> Option<Self> {
        let k: usize = stance.contacts.iter().map(|c| c.points.len()).sum();
        if k == 0 {
            return None;
        }
        let weight = stance.weight();
        let o3 = crate::socp::origin(stance);
        let origin = Point2::new(o3.x, o3.y);
        // Columns: y_f (0..3), y_m (3..6), then the multiplier blocks.
        let mut n = 6;
        let mut extras = Vec::new();
        let mut cones = Vec::new();
        for (ci, c) in stance.contacts.iter().enumerate() {
            if let Some(f) = c.max_force {
                extras.push(Extra::Force {
                    contact: ci,
                    limit: f / weight,
                    col: n,
                });
                n += 4;
            }
            if let Some(t) = c.max_torque {
                extras.push(Extra::Torque {
                    contact: ci,
                    arm_origin: c.effective_torque_point().coords,
                    limit: t / weight,
                    col: n,
                });
                n += 6;
            }
        }
        for b in &stance.com_bounds {
            match b.translated(&-origin.coords) {
                ComBound::Box {
                    center,
                    half_extents,
                } => {
                    extras.push(Extra::Box {
                        center: center.coords,
                        half: half_extents,
                    });
                    n += 4;
                }
                ComBound::Circle { center, radius } => {
                    extras.push(Extra::Circle {
                        center: center.coords,
                        radius,
                    });
                    n += 3;
                }
            }
        }
        let mut points = Vec::with_capacity(k);
        for (ci, c) in stance.contacts.iter().enumerate() {
            for (p, nrm) in c.points.iter().zip(c.unit_normals()) {
                let (t1, t2) = geom::tangent_basis(&nrm);
                points.push(Point {
                    m: Matrix3::from_rows(&[
                        nrm.transpose(),
                        (t1 * c.friction).transpose(),
                        (t2 * c.friction).transpose(),
                    ]),
                    frictionless: !(c.friction > 0.0),
                    r: p.coords - o3,
                    contact: ci,
                });
            }
        }
        // Rows: one block per point (the dual friction cone), then one per multiplier block.
        let rows: usize = points
            .iter()
            .map(|p| if p.frictionless { 1 } else { 3 })
            .sum::<usize>()
            + (n - 6);
        let mut g = DMatrix::zeros(rows, n);
        let mut c = DVector::zeros(n);
        c[2] = -1.0;
        let mut a = DMatrix::zeros(EQUALITIES, n);
        // Jᵀ y_m = (y_m1, −y_m0).
        a[(0, 4)] = 1.0;
        a[(1, 3)] = -1.0;
        let mut row = 0;
        let mut gi = DMatrix::zeros(3, n);
        let mut mg = DMatrix::zeros(3, n);
        for pt in &points {
            // gᵢ = y_f + y_m × rᵢ + Σ A_{j,i}ᵀ λ_j as a 3 × n coefficient block.
            gi.fill(0.0);
            for a in 0..3 {
                gi[(a, a)] = 1.0;
            }
            // y_m × r = −[r]× y_m.
            let skew = geom::skew(&pt.r);
            for a in 0..3 {
                for b in 0..3 {
                    gi[(a, 3 + b)] = -skew[(a, b)];
                }
            }
            for e in &extras {
                match *e {
                    Extra::Force { contact, col, .. } if contact == pt.contact => {
                        for a in 0..3 {
                            gi[(a, col + 1 + a)] = 1.0;
                        }
                    }
                    Extra::Torque {
                        contact,
                        arm_origin,
                        col,
                        ..
                    } if contact == pt.contact => {
                        // Aᵀλ = [q]× (λ⁺ − λ⁻), q = p − p_τ.
                        let q = geom::skew(&(pt.r + o3 - arm_origin));
                        for a in 0..3 {
                            for b in 0..3 {
                                gi[(a, col + b)] = q[(a, b)];
                                gi[(a, col + 3 + b)] = -q[(a, b)];
                            }
                        }
                    }
                    _ => {}
                }
            }
            // Cone rows: s = −M gᵢ(v) ∈ Q, that is h = 0, G = M gᵢ.
            if pt.frictionless {
                let nrm = pt.m.row(0);
                for col in 0..n {
                    g[(row, col)] = (0..3).map(|a| nrm[a] * gi[(a, col)]).sum();
                }
                cones.push(Cone::Nonneg(1));
                row += 1;
            } else {
                pt.m.mul_to(&gi, &mut mg);
                g.view_mut((row, 0), (3, n)).copy_from(&mg);
                cones.push(Cone::Soc(3));
                row += 3;
            }
        }
        // Multiplier blocks: λ_j ∈ C_j (s = λ_j, G = −I), their objective b_jᵀλ_j and, for CoM
        // bounds, their part of c's stationarity.
        let mut col = 6;
        for e in &extras {
            let dim = match *e {
                Extra::Force { limit, .. } => {
                    c[col] = limit;
                    cones.push(Cone::Soc(4));
                    4
                }
                Extra::Torque { limit, .. } => {
                    for a in 0..3 {
                        c[col + a] = limit[a];
                        c[col + 3 + a] = limit[a];
                    }
                    cones.push(Cone::Nonneg(6));
                    6
                }
                Extra::Box { center, half } => {
                    // Rows h + center − c ≥ 0, h − center + c ≥ 0 (x then y).
                    c[col] = half.x + center.x;
                    c[col + 1] = half.y + center.y;
                    c[col + 2] = half.x - center.x;
                    c[col + 3] = half.y - center.y;
                    a[(0, col)] = -1.0;
                    a[(1, col + 1)] = -1.0;
                    a[(0, col + 2)] = 1.0;
                    a[(1, col + 3)] = 1.0;
                    cones.push(Cone::Nonneg(4));
                    4
                }
                Extra::Circle { center, radius } => {
                    // (r, c − center) ∈ Q.
                    c[col] = radius;
                    c[col + 1] = -center.x;
                    c[col + 2] = -center.y;
                    a[(0, col + 1)] = 1.0;
                    a[(1, col + 2)] = 1.0;
                    cones.push(Cone::Soc(3));
                    3
                }
            };
            for i in 0..dim {
                g[(row + i, col + i)] = -1.0;
            }
            row += dim;
            col += dim;
        }
        // Each contact's limit multipliers (its force then its torque block, adjacent columns)
        // touch only that contact's rows: the solver eliminates them contact by contact.
        let mut groups: Vec<(usize, usize)> = Vec::new();
        let mut last = None;
        for e in &extras {
            let (contact, col, dim) = match *e {
                Extra::Force { contact, col, .. } => (contact, col, 4),
                Extra::Torque { contact, col, .. } => (contact, col, 6),
                _ => continue,
            };
            match groups.last_mut() {
                Some((_, len)) if last == Some(contact) => *len += dim,
                _ => groups.push((col, dim)),
            }
            last = Some(contact);
        }
        let problem = Problem {
            c,
            a,
            b: DVector::zeros(EQUALITIES),
            g,
            h: DVector::zeros(rows),
            cones,
            groups,
        };
        let start_len = Ssn::start_len(&problem);
        let starts = Starts::new(start_len, keep);
        let solver = match Ipm6::new(&problem, points.len()) {
            Some(fixed) => Solver::Fixed(Box::new(fixed)),
            None => Solver::General(Box::new(Ipm::new(&problem))),
        };
        let newton = match &solver {
            Solver::Fixed(fixed) => Ssn6::new(fixed)
                .map(|n| Newton::Fixed(Box::new(n)))
                .or_else(|| Ssn6::new(fixed).map(|n| Newton::Bounded(Box::new(n))))
                .or_else(|| Ssn6::new(fixed).map(|n| Newton::Bounds(Box::new(n)))),
            Solver::General(_) => None,
        }
        .unwrap_or_else(|| Newton::General(Box::new(Ssn::new(&problem))));
        Some(Self {
            problem,
            solver,
            point_forces: vec![Vector3::zeros(); points.len()],
            contact_forces: vec![Vector3::zeros(); stance.contacts.len()],
            points,
            extras,
            origin,
            origin3: o3,
            iterations: 0,
            newton,
            starts,
            newton_solves: 0,
            handoffs: 0,
            start: vec![0.0; start_len],
            point: vec![0.0; 2 * rows],
        })
    }

    /// The support point (m, world xy) along unit `d`, certified, or `None` (then the caller
    /// asks Clarabel).
    pub(crate) fn support(&mut self, d: &Vector2<f64>) -> Option<Point2<f64>> {
        self.problem.b[0] = -d.x;
        self.problem.b[1] = -d.y;
        let mut check = Certificate {
            points: &self.points,
            extras: &self.extras,
            origin: &self.origin,
            origin3: &self.origin3,
            c: &self.problem.c,
            point_forces: &mut self.point_forces,
            contact_forces: &mut self.contact_forces,
        };
        let angle = d.y.atan2(d.x);
        let near = self.starts.neighbours(angle);
        // Between two kept answers: their combination (`combine`), tried first if their cones
        // agree on every piece, and kept as the interior-point method's start. Where they
        // differ on many, Newton's method from either rarely answers: see [`SKIP_DIFFERENT`].
        let mut between = false;
        let mut tried = TRIED;
        if let [Some(ka), Some(kb)] = near {
            let (da, db) = (self.starts.direction(ka), self.starts.direction(kb));
            // d = α d_a + β d_b.
            let det = da.perp(&db);
            let (alpha, beta) = (d.perp(&db) / det, da.perp(d) / det);
            if det.abs() > 1e-12 && alpha > 0.0 && beta > 0.0 {
                between = true;
                let differ = combine(
                    &self.problem.cones,
                    (self.starts.row(ka), self.starts.row(kb)),
                    (alpha, beta),
                    &mut self.start,
                    &mut self.point,
                );
                if differ >= SKIP_DIFFERENT {
                    tried = 0;
                }
                if differ == 0 {
                    if let Some((c, sol)) = newton_answer(
                        &mut self.newton,
                        &self.problem,
                        self.solver.fixed(),
                        &self.start,
                        NEIGHBOUR_PENALTY,
                        &mut check,
                        d,
                    ) {
                        self.newton_solves += 1;
                        Ssn::start_from(sol, self.starts.slot(angle));
                        return Some(c);
                    }
                }
            }
        }
        for k in near.into_iter().take(tried).flatten() {
            if let Some((c, sol)) = newton_answer(
                &mut self.newton,
                &self.problem,
                self.solver.fixed(),
                self.starts.row(k),
                NEIGHBOUR_PENALTY,
                &mut check,
                d,
            ) {
                self.newton_solves += 1;
                Ssn::start_from(sol, self.starts.slot(angle));
                return Some(c);
            }
        }
        let b = Vector2::new(-d.x, -d.y);
        let fixed = match &mut self.solver {
            Solver::Fixed(fixed) => fixed,
            Solver::General(general) => {
                let sol = general.solve(&self.problem, &OPTIONS)?;
                self.iterations += sol.iterations;
                let c = check.certify(sol, d)?;
                Ssn::start_from(sol, self.starts.slot(angle));
                return Some(c);
            }
        };
        // From the combination of the answers on either side (feasible, so shifted only a
        // little), else from the nearest kept answer shifted into the cones, then from the
        // cones' centres.
        let warm = near[0].map(|k| {
            if between {
                Warm::Between
            } else {
                Warm::Near(k)
            }
        });
        let m = self.problem.h.len();
        for from in warm.into_iter().map(Some).chain(std::iter::once(None)) {
            let levels: &[f64] = if from.is_some() {
                &HANDOFF_WARM
            } else {
                &HANDOFF
            };
            match from {
                Some(Warm::Between) => {
                    let sz = self.point.split_at(m);
                    let xy = &self.start[m..];
                    fixed.begin_point(&b, &OPTIONS, levels[0], sz, xy, BETWEEN_SHIFT)
                }
                Some(Warm::Near(k)) => {
                    fixed.begin_warm(&b, &OPTIONS, levels[0], self.starts.row(k), WARM_SHIFT)
                }
                None => fixed.begin(&b, &OPTIONS, levels[0]),
            };
            let mut level = 1;
            while fixed.paused() {
                let Some(paused) = fixed.last() else { break };
                Ssn::start_from(paused, &mut self.start);
                if let Some((c, sol)) = newton_answer(
                    &mut self.newton,
                    &self.problem,
                    Some(fixed),
                    &self.start,
                    1.0,
                    &mut check,
                    d,
                ) {
                    self.handoffs += 1;
                    Ssn::start_from(sol, self.starts.slot(angle));
                    return Some(c);
                }
                let pause = levels.get(level).copied().unwrap_or(0.0);
                level += 1;
                fixed.resume(&b, &OPTIONS, pause);
            }
            if let Some(sol) = fixed.last() {
                self.iterations += sol.iterations;
                if let Some(c) = check.certify(sol, d) {
                    Ssn::start_from(sol, self.starts.slot(angle));
                    return Some(c);
                }
            }
        }
        None
    }

    /// Whether the fixed-size solver takes this stance (every contact with friction).
    pub(crate) fn structured(&self) -> bool {
        matches!(self.solver, Solver::Fixed(_))
    }
}

/// Where the warm interior-point run of a direction starts.
enum Warm {
    /// The combination of the kept answers on either side.
    Between,
    /// A kept answer.
    Near(usize),
}

/// The start α a + β b of the kept answers `a`, `b` (laid out as [`Ssn::start_from`] writes
/// them) for the direction d = α d_a + β d_b, α, β > 0, into `out` (the same layout), with its
/// slacks and multipliers apart into `point` (s, then z): the slacks s = Π(w) and the unknowns
/// x weighted by α and β, the multipliers z = Π(−w) and ν by α/(α+β) and β/(α+β). The dual is
/// positively homogeneous in d (its cone rows have h = 0) and the primal rows are affine, so
/// this point is feasible: A x = b, G x + s = h and c + Aᵀν + Gᵀz = 0 hold, s and z are in
/// their cones, and only the complementarity sᵀz = 0 is lost (where a and b differ). Whether a
/// and b have every cone on the same piece (w inside, polar or across for a second-order cone,
/// the sign for an orthant): then the combination is nearly an answer. Returns how many cones
/// (orthant rows counted one by one) are on different pieces: 0 when they agree.
fn combine(
    cones: &[Cone],
    (a, b): (&[f64], &[f64]),
    (alpha, beta): (f64, f64),
    out: &mut [f64],
    point: &mut [f64],
) -> usize {
    let m = point.len() / 2;
    let (pa, pb) = (alpha / (alpha + beta), beta / (alpha + beta));
    let (s_out, z_out) = point.split_at_mut(m);
    let mut differ = 0;
    let mut off = 0;
    let [mut sa, mut za, mut sb, mut zb, mut ubar] = [[0.0; 8]; 5];
    for cone in cones {
        let dim = match *cone {
            Cone::Nonneg(dim) => {
                for j in off..off + dim {
                    differ += usize::from((a[j] > 0.0) != (b[j] > 0.0));
                    s_out[j] = alpha * a[j].max(0.0) + beta * b[j].max(0.0);
                    z_out[j] = pa * (-a[j]).max(0.0) + pb * (-b[j]).max(0.0);
                }
                dim
            }
            Cone::Soc(dim) => {
                let r = off..off + dim;
                let qa = project_soc(
                    &a[r.clone()],
                    &mut sa[..dim],
                    &mut za[..dim],
                    &mut ubar[..dim],
                );
                let qb = project_soc(&b[r], &mut sb[..dim], &mut zb[..dim], &mut ubar[..dim]);
                differ += usize::from(std::mem::discriminant(&qa) != std::mem::discriminant(&qb));
                for j in 0..dim {
                    s_out[off + j] = alpha * sa[j] + beta * sb[j];
                    z_out[off + j] = pa * za[j] + pb * zb[j];
                }
                dim
            }
        };
        off += dim;
    }
    for j in 0..m {
        out[j] = s_out[j] - z_out[j];
    }
    let n = out.len() - m - EQUALITIES;
    for j in m..m + n {
        out[j] = alpha * a[j] + beta * b[j];
    }
    for j in m + n..out.len() {
        out[j] = pa * a[j] + pb * b[j];
    }
    differ
}

/// Newton's answer from `start` with the penalty factor `penalty` (see [`crate::ssn::newton`]),
/// if it converges and `check` certifies it: the support point
/// and the answer (to keep as a start).
fn newton_answer<'n>(
    newton: &'n mut Newton,
    problem: &Problem,
    fixed: Option<&Ipm6>,
    start: &[f64],
    penalty: f64,
    check: &mut Certificate<'_>,
    d: &Vector2<f64>,
) -> Option<(Point2<f64>, &'n Solution)> {
    let b = Vector2::new(problem.b[0], problem.b[1]);
    let tol = NEWTON_TOLERANCE;
    let sol = match (newton, fixed) {
        (Newton::Fixed(n), Some(layout)) => n.solve(layout, &b, start, tol, penalty)?,
        (Newton::Bounded(n), Some(layout)) => n.solve(layout, &b, start, tol, penalty)?,
        (Newton::Bounds(n), Some(layout)) => n.solve(layout, &b, start, tol, penalty)?,
        (Newton::General(n), _) => n.solve(problem, start, tol, penalty)?,
        (Newton::Fixed(_) | Newton::Bounded(_) | Newton::Bounds(_), None) => return None,
    };
    Some((check.certify(sol, d)?, sol))
}

/// The Newton method a stance's dual problem gets: the fixed-size one of [`crate::ssn6`] on
/// the fixed-size interior-point method's layout wherever it takes the stance, with a core of 6
/// columns (no CoM bound), of 10 (bounds of 4 columns in all: one box or one circle) or of 16
/// (up to 10: the limb-length circles of both legs and an arm, say), the generic one otherwise.
/// All run the same iteration.
enum Newton {
    Fixed(Box<Ssn6<6>>),
    Bounded(Box<Ssn6<10>>),
    Bounds(Box<Ssn6<16>>),
    General(Box<Ssn>),
}

/// The interior-point method a stance's dual problem gets: the fixed-size one wherever it
/// takes the problem (every point with friction), the general one otherwise. Both run the
/// same iteration, so an answer one cannot certify goes to Clarabel, not to the other (on the
/// shipped stances the general solver certified 1 of the fixed-size one's 176 failures).
enum Solver {
    Fixed(Box<Ipm6>),
    General(Box<Ipm>),
}

impl Solver {
    /// The fixed-size solver, whose layout [`Ssn6`] reads.
    fn fixed(&self) -> Option<&Ipm6> {
        match self {
            Solver::Fixed(f) => Some(f),
            Solver::General(_) => None,
        }
    }
}

/// What certifies an answer: the stance's points and limits, and work buffers.
struct Certificate<'a> {
    points: &'a [Point],
    extras: &'a [Extra],
    origin: &'a Point2<f64>,
    origin3: &'a Vector3<f64>,
    c: &'a DVector<f64>,
    point_forces: &'a mut [Vector3<f64>],
    contact_forces: &'a mut [Vector3<f64>],
}

impl Certificate<'_> {
    /// The support point of `sol` if its forces balance the weight, meet every limit and bound
    /// and close the duality gap (module docs), else `None`.
    fn certify(&mut self, sol: &Solution, d: &Vector2<f64>) -> Option<Point2<f64>> {
        // Forces from the multipliers of the point rows.
        let mut force = Vector3::zeros();
        let mut moment = Vector3::zeros();
        self.contact_forces.fill(Vector3::zeros());
        let mut row = 0;
        for (i, pt) in self.points.iter().enumerate() {
            let f = if pt.frictionless {
                let v = pt.m.row(0).transpose() * sol.z[row];
                row += 1;
                v
            } else {
                let z = Vector3::new(sol.z[row], sol.z[row + 1], sol.z[row + 2]);
                row += 3;
                pt.m.transpose() * z
            };
            force += f;
            moment += pt.r.cross(&f);
            self.contact_forces[pt.contact] += f;
            self.point_forces[i] = f;
        }
        let c = Vector2::new(-moment.y, moment.x);
        let mut residual = (force - Vector3::z()).amax().max(moment.z.abs());
        for e in self.extras {
            let excess = match *e {
                Extra::Force { contact, limit, .. } => self.contact_forces[contact].norm() - limit,
                Extra::Torque {
                    contact,
                    arm_origin,
                    limit,
                    ..
                } => {
                    let t: Vector3<f64> = self
                        .points
                        .iter()
                        .zip(self.point_forces.iter())
                        .filter(|(pt, _)| pt.contact == contact)
                        .map(|(pt, f)| (pt.r + self.origin3 - arm_origin).cross(f))
                        .sum();
                    (t.abs() - limit).max()
                }
                Extra::Box { center, half } => ((c - center).abs() - half).max(),
                Extra::Circle { center, radius } => (c - center).norm() - radius,
            };
            residual = residual.max(excess);
        }
        let dual = self.c.dot(&sol.x);
        let gap = dual - d.dot(&c);
        if residual <= RESIDUAL && gap.abs() <= GAP && c.iter().all(|x| x.is_finite()) {
            Some(Point2::from(c + self.origin.coords))
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::socp::{ClarabelSocp, SupportAnswer};

    /// Directions certified, by Newton's method from a neighbour, and from a paused iterate.
    fn agree(s: &Stance, directions: usize) -> (usize, usize, usize) {
        let mut dual = DualSupport::new(s, STREAM_KEPT).expect("a stance with points");
        let mut cl = ClarabelSocp::new(s, &crate::Tolerances::default()).unwrap();
        let mut certified = 0;
        for i in 0..directions {
            #[allow(clippy::cast_precision_loss)]
            let a = i as f64 * std::f64::consts::TAU / directions as f64 + 0.1;
            let d = Vector2::new(a.cos(), a.sin());
            let SupportAnswer::Point(want) = cl.support(&d) else {
                panic!("clarabel")
            };
            if let Some(got) = dual.support(&d) {
                assert!(
                    (d.dot(&got.coords) - d.dot(&want.coords)).abs() < 1e-7,
                    "{d:?}: {got} vs {want}"
                );
                certified += 1;
            }
        }
        #[allow(clippy::cast_precision_loss)]
        let mean = dual.iterations as f64 / certified.max(1) as f64;
        eprintln!(
            "{certified} of {directions} certified, {} by Newton from a neighbour, {} from a \
             paused iterate, {mean:.1} interior-point iterations each",
            dual.newton_solves, dual.handoffs
        );
        (certified, dual.newton_solves, dual.handoffs)
    }

    /// Two flat feet and an 8 × 6 cm hand at `at` pressing along `normal` (μ 0.6).
    fn feet_and_hand(at: geom::Point3<f64>, normal: Vector3<f64>) -> Stance {
        let mut s = Stance::flat_feet(0.2, 0.24, 0.14, 0.7);
        s.contacts
            .push(geom::Contact::flat_rectangle("hand", at, 0.08, 0.06, 0.6));
        s.contacts[2].normals = vec![normal.normalize(); 4];
        s
    }

    #[test]
    fn the_fixed_size_solver_matches_the_general_one_with_every_kind_of_limit_and_bound() {
        // A force and torque limit, a torque limit alone, a force limit alone, a box and a
        // circle: every block shape the fixed-size solver eliminates.
        let mut s = feet_and_hand(
            geom::Point3::new(0.3, 0.0, 0.9),
            Vector3::new(-1.0, 0.0, 0.3),
        );
        let w = s.weight();
        s.contacts[0].max_force = Some(0.8 * w);
        s.contacts[0].max_torque = Some(Vector3::new(25.0, 25.0, 8.0));
        s.contacts[1].max_torque = Some(Vector3::new(15.0, 15.0, 5.0));
        s.contacts[2].max_force = Some(0.3 * w);
        s.com_bounds = vec![
            ComBound::Box {
                center: Point2::new(0.05, 0.0),
                half_extents: Vector2::new(0.3, 0.25),
            },
            ComBound::Circle {
                center: Point2::new(0.0, 0.1),
                radius: 0.35,
            },
        ];
        let mut dual = DualSupport::new(&s, STREAM_KEPT).unwrap();
        assert!(dual.structured());
        let mut general = Ipm::new(&dual.problem);
        let mut certified = 0;
        for i in 0..64 {
            let a = f64::from(i) * std::f64::consts::TAU / 64.0 + 0.05;
            let d = Vector2::new(a.cos(), a.sin());
            dual.problem.b[0] = -d.x;
            dual.problem.b[1] = -d.y;
            let Some(want) = general.solve(&dual.problem, &OPTIONS).map(|s| s.x.clone()) else {
                continue;
            };
            let Some(got) = dual.support(&d) else {
                continue;
            };
            // The same dual objective (the support value about the origin), and a certified
            // point on it.
            let value = dual.problem.c.dot(&want);
            let got = d.dot(&(got.coords - dual.origin.coords));
            assert!((got - value).abs() < 1e-7, "{d:?}: {got} vs {value}");
            certified += 1;
        }
        assert!(certified >= 60, "{certified} of 64 certified");
    }

    #[test]
    fn the_dual_agrees_with_clarabel_on_feet_and_limits() {
        let s = Stance::flat_feet(0.2, 0.24, 0.14, 0.7);
        assert_eq!(agree(&s, 32).0, 32);
        let many = agree(&s, 997).0;
        assert!(many >= 990, "{many} of 997 certified");
        let mut limited = s.clone();
        limited.contacts[0].max_force = Some(0.7 * s.weight());
        limited.contacts[1].max_torque = Some(Vector3::new(20.0, 20.0, 5.0));
        assert_eq!(agree(&limited, 32).0, 32);
    }

    #[test]
    fn newton_answers_neighbouring_directions_as_clarabel_does() {
        // Directions 2π/200 apart: after the first, nearly every one has a neighbour to start
        // from, and each answer is checked against Clarabel's (in `agree`).
        let mut s = feet_and_hand(
            geom::Point3::new(0.35, 0.1, 1.0),
            Vector3::new(-1.0, -0.2, 0.3),
        );
        let w = s.weight();
        for c in &mut s.contacts {
            c.max_force = Some(0.8 * w);
            c.max_torque = Some(Vector3::new(30.0, 30.0, 10.0));
        }
        for stance in [Stance::flat_feet(0.2, 0.24, 0.14, 0.7), s] {
            let (certified, newton, handoffs) = agree(&stance, 200);
            assert_eq!(certified, 200, "{}", stance.name);
            assert!(newton >= 150, "{}: {newton} of 200 by Newton", stance.name);
            assert!(newton + handoffs <= certified);
        }
    }

    /// The limited feet-and-hand stance with `bounds`.
    fn limited_with(bounds: Vec<ComBound>) -> Stance {
        let mut s = feet_and_hand(
            geom::Point3::new(0.3, 0.05, 0.95),
            Vector3::new(-1.0, -0.1, 0.3),
        );
        let w = s.weight();
        s.contacts[0].max_force = Some(0.8 * w);
        s.contacts[0].max_torque = Some(Vector3::new(25.0, 25.0, 8.0));
        s.contacts[2].max_force = Some(0.3 * w);
        s.contacts[2].max_torque = Some(Vector3::new(10.0, 10.0, 4.0));
        s.com_bounds = bounds;
        s
    }

    /// [`limited_with`] and one CoM box: every kind of cone the dual has.
    fn limited_boxed() -> Stance {
        limited_with(vec![ComBound::Box {
            center: Point2::new(0.05, 0.0),
            half_extents: Vector2::new(0.3, 0.25),
        }])
    }

    #[test]
    fn newton_at_fixed_sizes_takes_the_generic_newton_steps() {
        // No bound (a core of 6), a box (10), a circle (9, padded to 10) and both (13, padded to
        // 16): from the same start,
        // `ssn6` must reach the generic method's support value in as many steps (give or take
        // the last) or give up with it.
        let boxed = ComBound::Box {
            center: Point2::new(0.05, 0.0),
            half_extents: Vector2::new(0.3, 0.25),
        };
        let circle = ComBound::Circle {
            center: Point2::new(0.0, 0.05),
            radius: 0.3,
        };
        let cases = [
            (vec![], 6),
            (vec![boxed], 10),
            (vec![circle], 10),
            (vec![boxed, circle], 16),
        ];
        for (bounds, core) in cases {
            let s = limited_with(bounds);
            let mut dual = DualSupport::new(&s, STREAM_KEPT).unwrap();
            let Solver::Fixed(layout) = &dual.solver else {
                panic!("the fixed-size layout")
            };
            match (&dual.newton, core) {
                (Newton::Fixed(_), 6) | (Newton::Bounded(_), 10) | (Newton::Bounds(_), 16) => {}
                _ => panic!("not the fixed-size Newton method of a core of {core}"),
            }
            let mut generic = Ssn::new(&dual.problem);
            let mut cold = Ipm::new(&dual.problem);
            let mut start = vec![0.0; Ssn::start_len(&dual.problem)];
            let (mut answered, mut tried, mut split) = (0, 0, 0);
            for i in 0..48 {
                let a = f64::from(i) * std::f64::consts::TAU / 48.0 + 0.05;
                dual.problem.b[0] = -a.cos();
                dual.problem.b[1] = -a.sin();
                let Some(from) = cold.solve(&dual.problem, &OPTIONS) else {
                    continue;
                };
                Ssn::start_from(from, &mut start);
                let b = a + 0.15;
                dual.problem.b[0] = -b.cos();
                dual.problem.b[1] = -b.sin();
                let want = generic
                    .solve(&dual.problem, &start, NEWTON_TOLERANCE, NEIGHBOUR_PENALTY)
                    .cloned();
                let got = match &mut dual.newton {
                    Newton::Fixed(n) => n
                        .solve(
                            layout,
                            &Vector2::new(-b.cos(), -b.sin()),
                            &start,
                            NEWTON_TOLERANCE,
                            NEIGHBOUR_PENALTY,
                        )
                        .cloned(),
                    Newton::Bounded(n) => n
                        .solve(
                            layout,
                            &Vector2::new(-b.cos(), -b.sin()),
                            &start,
                            NEWTON_TOLERANCE,
                            NEIGHBOUR_PENALTY,
                        )
                        .cloned(),
                    Newton::Bounds(n) => n
                        .solve(
                            layout,
                            &Vector2::new(-b.cos(), -b.sin()),
                            &start,
                            NEWTON_TOLERANCE,
                            NEIGHBOUR_PENALTY,
                        )
                        .cloned(),
                    Newton::General(_) => unreachable!(),
                };
                tried += 1;
                match (want, got) {
                    (Some(want), Some(got)) => {
                        answered += 1;
                        // The same support value (the dual objective); x itself need not be
                        // unique where a direction's answer is degenerate.
                        let (vw, vg) = (dual.problem.c.dot(&want.x), dual.problem.c.dot(&got.x));
                        assert!((vw - vg).abs() < 1e-9, "core {core}, {b}: {vw} vs {vg}");
                        // The same steps up to rounding: the last may land either side of
                        // the tolerance.
                        assert!(
                            want.iterations.abs_diff(got.iterations) <= 1,
                            "core {core}, {b}: {} against {} steps",
                            want.iterations,
                            got.iterations
                        );
                    }
                    (None, None) => {}
                    (want, got) => {
                        eprintln!(
                            "core {core}, {b}: generic {:?}, fixed {:?}",
                            want.map(|w| w.iterations),
                            got.map(|g| g.iterations)
                        );
                        split += 1;
                    }
                }
            }
            eprintln!("core {core}: {answered} of {tried} answered by both, {split} by one");
            assert!(
                answered * 2 >= tried,
                "core {core}: {answered} of {tried} answered"
            );
            assert!(
                split * 10 <= tried,
                "core {core}: {split} of {tried} answered by one"
            );
        }
    }

    #[test]
    fn a_warm_interior_point_run_reaches_the_cold_answer_in_fewer_iterations() {
        // From the answer 0.3 rad away shifted into the cones, the fixed-size method run to its
        // end must give the support value its cold run gives.
        let s = limited_boxed();
        let mut dual = DualSupport::new(&s, STREAM_KEPT).unwrap();
        let Solver::Fixed(fixed) = &mut dual.solver else {
            panic!("the fixed-size layout")
        };
        let mut start = vec![0.0; Ssn::start_len(&dual.problem)];
        let (mut warm_its, mut cold_its, mut compared) = (0, 0, 0);
        for i in 0..32 {
            let a = f64::from(i) * std::f64::consts::TAU / 32.0 + 0.05;
            let Some(from) = fixed.begin(&Vector2::new(-a.cos(), -a.sin()), &OPTIONS, 0.0) else {
                continue;
            };
            Ssn::start_from(from, &mut start);
            let b = Vector2::new(-(a + 0.3).cos(), -(a + 0.3).sin());
            let Some(cold) = fixed.begin(&b, &OPTIONS, 0.0).cloned() else {
                continue;
            };
            let warm = fixed
                .begin_warm(&b, &OPTIONS, 0.0, &start, WARM_SHIFT)
                .cloned();
            let warm = warm.expect("a warm answer");
            let value = |x: &DVector<f64>| dual.problem.c.dot(x);
            assert!(
                (value(&warm.x) - value(&cold.x)).abs() < 1e-7,
                "{a}: {} vs {}",
                value(&warm.x),
                value(&cold.x)
            );
            warm_its += warm.iterations;
            cold_its += cold.iterations;
            compared += 1;
        }
        eprintln!("{compared} compared: {warm_its} warm against {cold_its} cold iterations");
        assert!(compared >= 28, "{compared} of 32 compared");
        assert!(
            warm_its < cold_its,
            "{warm_its} warm against {cold_its} cold iterations"
        );
    }

    #[test]
    fn the_combination_of_two_answers_is_feasible_between_them() {
        // Answers 0.3 rad apart, combined for the direction 0.1 rad from the first: A x = −d,
        // G x + s = h and c + Aᵀν + Gᵀz = 0 to the answers' own tolerance, s and z in their
        // cones (force and torque limits, a CoM box: every kind of cone), and Newton's method
        // from it reaches the cold run's support value.
        let st = limited_boxed();
        let mut dual = DualSupport::new(&st, STREAM_KEPT).unwrap();
        let len = Ssn::start_len(&dual.problem);
        let m = dual.problem.h.len();
        let n = dual.problem.c.len();
        let (mut out, mut point) = (vec![0.0; len], vec![0.0; 2 * m]);
        let mut checked = 0;
        for i in 0..16 {
            let t = f64::from(i) * std::f64::consts::TAU / 16.0 + 0.05;
            let dir = |a: f64| Vector2::new(a.cos(), a.sin());
            let Solver::Fixed(fixed) = &mut dual.solver else {
                panic!("the fixed-size layout")
            };
            let Newton::Bounded(newton) = &mut dual.newton else {
                panic!("a core of 10 columns with one CoM box")
            };
            // Each answer: the interior-point method's, then Newton's from it (to 1e-12).
            let mut rows = [vec![0.0; len], vec![0.0; len]];
            let mut solved = true;
            for (row, a) in rows.iter_mut().zip([t, t + 0.3]) {
                let b = -dir(a);
                let Some(sol) = fixed.begin(&b, &OPTIONS, 0.0) else {
                    solved = false;
                    continue;
                };
                Ssn::start_from(sol, row);
                match newton.solve(fixed, &b, row, 1e-12, 1.0) {
                    Some(sol) => Ssn::start_from(sol, row),
                    None => solved = false,
                }
            }
            let Some(cold) = fixed.begin(&(-dir(t + 0.1)), &OPTIONS, 0.0).cloned() else {
                continue;
            };
            if !solved {
                continue;
            }
            let (da, db, d) = (dir(t), dir(t + 0.3), dir(t + 0.1));
            let det = da.perp(&db);
            let (alpha, beta) = (d.perp(&db) / det, da.perp(&d) / det);
            combine(
                &dual.problem.cones,
                (&rows[0], &rows[1]),
                (alpha, beta),
                &mut out,
                &mut point,
            );
            let p = &dual.problem;
            let x = DVector::from_column_slice(&out[m..m + n]);
            let nu = DVector::from_column_slice(&out[m + n..]);
            let (sv, zv) = (
                DVector::from_column_slice(&point[..m]),
                DVector::from_column_slice(&point[m..]),
            );
            let b = DVector::from_column_slice(&[-d.x, -d.y]);
            let r_eq = (&p.a * &x - b).amax();
            let r_cone = (&p.g * &x + &sv - &p.h).amax();
            let r_dual = (&p.c + p.a.transpose() * &nu + p.g.transpose() * &zv).amax();
            assert!(
                r_eq < 1e-7 && r_cone < 1e-7 && r_dual < 1e-7,
                "{t}: {r_eq} {r_cone} {r_dual}"
            );
            let mut off = 0;
            for cone in &p.cones {
                let (dim, soc) = match *cone {
                    Cone::Nonneg(d) => (d, false),
                    Cone::Soc(d) => (d, true),
                };
                for v in [&sv, &zv] {
                    let u = v.rows(off, dim);
                    let margin = if soc {
                        u[0] - u.rows(1, dim - 1).norm()
                    } else {
                        u.min()
                    };
                    assert!(margin > -1e-12, "{t}: a combined row outside its cone");
                }
                off += dim;
            }
            let differ = combine(
                &p.cones,
                (&rows[0], &rows[0]),
                (alpha, beta),
                &mut out,
                &mut point,
            );
            assert_eq!(differ, 0, "an answer agrees with itself");
            combine(
                &p.cones,
                (&rows[0], &rows[1]),
                (alpha, beta),
                &mut out,
                &mut point,
            );
            let Solver::Fixed(fixed) = &dual.solver else {
                unreachable!()
            };
            let Newton::Bounded(newton) = &mut dual.newton else {
                panic!("a core of 10 columns with one CoM box")
            };
            let b2 = Vector2::new(-d.x, -d.y);
            if let Some(sol) = newton.solve(fixed, &b2, &out, NEWTON_TOLERANCE, NEIGHBOUR_PENALTY) {
                let value = |x: &DVector<f64>| dual.problem.c.dot(x);
                assert!((value(&sol.x) - value(&cold.x)).abs() < 1e-7, "{t}");
                checked += 1;
            }
        }
        eprintln!("{checked} of 16 combined starts answered by Newton's method");
        assert!(checked >= 8, "{checked} of 16");
    }

    /// The kept answers nearest an angle on either side, by a scan of every kept angle: what
    /// [`Starts::neighbours`] finds through its index.
    fn neighbours_by_scan(starts: &Starts, angle: f64) -> [Option<usize>; 2] {
        let (mut below, mut above) = ((START_ANGLE, None), (START_ANGLE, None));
        for (k, &a) in starts.angles.iter().enumerate() {
            let mut gap = a - angle;
            if gap > std::f64::consts::PI {
                gap -= std::f64::consts::TAU;
            } else if gap <= -std::f64::consts::PI {
                gap += std::f64::consts::TAU;
            }
            if gap >= 0.0 && gap < above.0 {
                above = (gap, Some(k));
            } else if gap < 0.0 && -gap < below.0 {
                below = (-gap, Some(k));
            }
        }
        if below.0 <= above.0 {
            [below.1, above.1]
        } else {
            [above.1, below.1]
        }
    }

    #[test]
    fn kept_answers_are_found_by_angle_across_the_wrap_and_after_eviction() {
        let cap = 700;
        let mut starts = Starts::new(1, cap);
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut uniform = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            #[allow(clippy::cast_precision_loss)]
            let v = (state >> 11) as f64 / (1u64 << 53) as f64;
            v
        };
        let pi = std::f64::consts::PI;
        // Sparse first (neighbours often out of reach), then dense, past the cap (eviction),
        // with repeats and the ends of (−π, π].
        for i in 0..cap + 300 {
            let a = match i % 97 {
                0 => pi,
                1 => -pi + 1e-12,
                _ => pi * (2.0 * uniform() - 1.0),
            };
            for q in [a, -a, a + 0.3, pi, -pi + 1e-9, 0.0] {
                let q = if q > pi { q - std::f64::consts::TAU } else { q };
                assert_eq!(
                    starts.neighbours(q),
                    neighbours_by_scan(&starts, q),
                    "at {q} after {i}"
                );
            }
            starts.slot(a)[0] = a;
            if i % 5 == 0 {
                starts.slot(a)[0] = a; // the same direction again keeps one slot
            }
        }
        assert_eq!(starts.angles.len(), cap);
        assert_eq!(starts.by_angle.len(), cap);
        for (k, &a) in starts.angles.iter().enumerate() {
            assert_eq!(starts.by_angle.get(&Angle(a)), Some(&k));
            assert_eq!(starts.row(k)[0].to_bits(), a.to_bits());
        }
    }
}

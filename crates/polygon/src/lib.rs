#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod discs;
mod dual;
mod flat;
mod ipm;
mod ipm6;
mod projection;
mod reduced;
mod socp;
mod ssn;
mod ssn6;

use geom::{ComBound, ConvexPolygon, GeomError, Point2, Stance, StanceError, Vector2};

pub use projection::Support;
use projection::{Criterion, Projection};
use socp::{SupportAnswer, SupportSocp};

/// Settings of [`compute`]. Plain fields with units; `Default` gives the documented values.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Stop when outer area minus inner area is below this (m²). Default 1e-3.
    pub precision: f64,
    /// Also refine until every outer corner is within this distance (m) of the inner polygon, which
    /// bounds the Hausdorff distance between the inner polygon and the true region (an area
    /// criterion alone lets thin slivers at sharp corners through). `None`: `0.05 * sqrt(precision)`,
    /// that is 1.6 mm at the default precision and 0.5 mm at 1e-4 m².
    pub distance_tolerance: Option<f64>,
    /// Stop after this many refinement steps (solves after the four initial ones). Default 200.
    pub max_iterations: usize,
    /// Tolerances of each SOCP.
    pub tolerances: Tolerances,
    /// Handle circular CoM bounds in closed form (default true): project the stance without them,
    /// only where it can matter, and clip by the discs, with arcs bracketed by chords and
    /// tangents. `false`: as second-order-cone constraints of every SOCP, which needs about one
    /// direction per arc piece (the paper's formulation; slower on limb-length circles).
    pub circles_in_closed_form: bool,
    /// How each support problem is solved (default [`SupportSolver::Auto`]).
    pub solver: SupportSolver,
}

/// The solver of the support problems.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SupportSolver {
    /// The closed form where the stance lies on one horizontal plane (every point at one height,
    /// no force or torque limit, box CoM bounds only, each cone holding +z and staying above the
    /// plane): the region is then the hull of the points clipped by the boxes, and each
    /// direction's support point is its farthest vertex ([`StabilityPolygon::closed_form_solves`]).
    /// Elsewhere [`SupportSolver::Dual`] wherever every contact has friction (its fixed-size solver
    /// then takes any limits and CoM bounds; a whole polygon 2.4x to 6x faster than with
    /// Clarabel on the shipped stances), or, with a frictionless contact, where the general dual
    /// problem is small (at most [`AUTO_DUAL_UNKNOWNS`] unknowns); Clarabel elsewhere.
    #[default]
    Auto,
    /// The support problem's Lagrange dual (6 unknowns, plus 4 per force limit, 6 per torque
    /// limit, 3 or 4 per CoM bound, whatever the number of points): first by Newton's method
    /// from the answer of the nearest solved direction on either side
    /// ([`StabilityPolygon::newton_solves`]), then by a dense primal-dual interior-point method
    /// (Nesterov–Todd scaling, Mehrotra steps) that hands its iterate to Newton's method part way
    /// ([`StabilityPolygon::handoff_solves`]). Each answer is certified by the contact forces it
    /// yields: equilibrium, cones, limits and CoM bounds to 1e-9 (m g, m) and a duality gap
    /// within 1e-8 m. Clarabel answers what neither can certify (no equilibrium, an unbounded
    /// region, a degenerate direction), counted in [`StabilityPolygon::fallbacks`].
    Dual,
    /// Clarabel (the solver of record) on the primal SOCP for every direction.
    Clarabel,
}

/// The largest dual problem with a frictionless contact that [`SupportSolver::Auto`] gives the
/// dual solver (unknowns).
pub const AUTO_DUAL_UNKNOWNS: usize = 16;

impl Default for Settings {
    fn default() -> Self {
        Self {
            precision: 1e-3,
            distance_tolerance: None,
            max_iterations: 200,
            tolerances: Tolerances::default(),
            circles_in_closed_form: true,
            solver: SupportSolver::Auto,
        }
    }
}

/// Interior-point tolerances of the support SOCPs (forces in units of the weight m g, positions in m).
#[derive(Debug, Clone, PartialEq)]
pub struct Tolerances {
    /// Absolute and relative duality gap. Default 1e-8.
    pub gap: f64,
    /// Primal and dual feasibility. Default 1e-8.
    pub feasibility: f64,
    /// Iterative refinement of the KKT solves. Default off: it cost about 45% more time for the
    /// same support points to 1e-5 m on these problems.
    pub iterative_refinement: bool,
    /// Interior-point iteration limit per solve. Default 100.
    pub max_solver_iterations: u32,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            gap: 1e-8,
            feasibility: 1e-8,
            iterative_refinement: false,
            max_solver_iterations: 100,
        }
    }
}

/// The smallest accepted [`Settings::precision`] (m²). Support values are exact to the solvers'
/// tolerance, about 1e-7 m (the dual solver and Clarabel agree to that), so over a polygon a few
/// metres around the gap between inner and outer areas cannot be resolved below a few 1e-7 m²:
/// a finer precision would only spin on rounding.
pub const MIN_PRECISION: f64 = 1e-6;

/// The smallest accepted [`Settings::distance_tolerance`] (m), ten times the support values'
/// accuracy.
pub const MIN_DISTANCE_TOLERANCE: f64 = 1e-6;

impl Settings {
    /// The distance tolerance in force (m): [`Settings::distance_tolerance`] or its default.
    #[must_use]
    pub fn effective_distance_tolerance(&self) -> f64 {
        self.distance_tolerance
            .unwrap_or_else(|| 0.05 * self.precision.sqrt())
    }

    /// Checks the settings.
    ///
    /// # Errors
    /// [`PolygonError::BadSetting`] naming the field.
    pub fn validate(&self) -> Result<(), PolygonError> {
        let bad = |field: &'static str, value: f64| Err(PolygonError::BadSetting { field, value });
        if !(self.precision.is_finite() && self.precision > 0.0) {
            return bad("precision", self.precision);
        }
        if self.precision < MIN_PRECISION {
            return Err(PolygonError::BelowResolution {
                field: "precision",
                value: self.precision,
                min: MIN_PRECISION,
            });
        }
        if let Some(d) = self.distance_tolerance {
            if !(d.is_finite() && d > 0.0) {
                return bad("distance_tolerance", d);
            }
            if d < MIN_DISTANCE_TOLERANCE {
                return Err(PolygonError::BelowResolution {
                    field: "distance_tolerance",
                    value: d,
                    min: MIN_DISTANCE_TOLERANCE,
                });
            }
        }
        if !(self.tolerances.gap.is_finite() && self.tolerances.gap > 0.0) {
            return bad("tolerances.gap", self.tolerances.gap);
        }
        if !(self.tolerances.feasibility.is_finite() && self.tolerances.feasibility > 0.0) {
            return bad("tolerances.feasibility", self.tolerances.feasibility);
        }
        if self.tolerances.max_solver_iterations == 0 {
            return bad("tolerances.max_solver_iterations", 0.0);
        }
        Ok(())
    }
}

/// Why a support SOCP stopped short, in our own words (independent of the solver used).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum SolverFailure {
    /// The solver could not be set up or updated.
    Setup,
    /// Iteration limit reached.
    MaxIterations,
    /// Time limit reached.
    MaxTime,
    /// Numerical trouble (for example a non-finite iterate).
    NumericalError,
    /// No further progress.
    InsufficientProgress,
}

/// Errors of [`compute`]. An unbalanceable stance is not an error: it is `Ok(None)`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PolygonError {
    /// The stance is invalid.
    #[error("invalid stance: {0}")]
    Stance(#[from] StanceError),
    /// A setting is out of range.
    #[error("setting {field} = {value}: must be finite and > 0")]
    BadSetting {
        /// Field path in [`Settings`].
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// A tolerance finer than the support values' accuracy can resolve.
    #[error("setting {field} = {value:e}: below what the solvers resolve; the smallest accepted is {min:e}")]
    BelowResolution {
        /// Field path in [`Settings`].
        field: &'static str,
        /// Its value.
        value: f64,
        /// The smallest accepted value.
        min: f64,
    },
    /// The CoM region is unbounded: the contacts can balance any CoM far enough along `direction`.
    #[error(
        "the stability region is unbounded in direction [{:.3}, {:.3}]: add a com_bounds entry (circle or box) or force/torque limits",
        direction[0], direction[1]
    )]
    Unbounded {
        /// Unit direction (world xy) in which the region has no end.
        direction: [f64; 2],
    },
    /// A support SOCP stopped short.
    #[error("SOCP for direction [{:.4}, {:.4}] stopped: {status:?} after {iterations} iterations", direction[0], direction[1])]
    Solver {
        /// Unit search direction.
        direction: [f64; 2],
        /// Why it stopped.
        status: SolverFailure,
        /// Interior-point iterations done.
        iterations: u32,
    },
    /// The contact index is out of range.
    #[error("contact index {index} is out of range (the stance has {count} contacts)")]
    NoSuchContact {
        /// The index asked for.
        index: usize,
        /// Number of contacts.
        count: usize,
    },
}

/// The static stability polygon of a stance: an inner and an outer approximation of the region of
/// horizontal CoM positions (m, world xy) that contact forces can hold in static equilibrium.
/// The true region lies between them.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityPolygon {
    /// Inner approximation: the hull of the support points, counter-clockwise, first vertex not
    /// repeated. One vertex for a point region, two for a segment, otherwise a convex polygon.
    pub vertices: Vec<Point2<f64>>,
    /// Outer approximation: the corners of the support half-planes, counter-clockwise.
    pub outer_vertices: Vec<Point2<f64>>,
    /// Area of the inner approximation (m²); 0 for a point or a segment.
    pub area: f64,
    /// Area of the outer approximation (m²).
    pub outer_area: f64,
    /// Refinement steps done after the four initial directions.
    pub iterations: usize,
    /// SOCPs solved (4 + iterations).
    pub solves: usize,
    /// Of those, the ones Clarabel solved although the dual solver had the stance (directions
    /// it could not certify); 0 when Clarabel had every direction.
    pub fallbacks: usize,
    /// Of the solves, the ones the dual solver answered by Newton's method started from a
    /// neighbouring direction's answer, without its interior-point method.
    pub newton_solves: usize,
    /// Of the solves, the ones the dual solver answered by Newton's method started from its
    /// interior-point method's iterate part way (once the central path had found the active
    /// cones). The dual solver's other answers are the interior-point method's own.
    pub handoff_solves: usize,
    /// Of the solves, the ones answered in closed form, without a solver ([`SupportSolver::Auto`]
    /// on a stance whose points all lie on one horizontal plane, with no force or torque limits,
    /// box CoM bounds only, and cones that hold +z and stay above the plane: the region is then
    /// the hull of the points clipped by the boxes). Either all the solves or none.
    pub closed_form_solves: usize,
    /// Largest distance (m) from an outer corner to the inner polygon: the true region is within
    /// this distance of the inner polygon (Hausdorff bound).
    pub max_gap_distance: f64,
    /// Whether both stopping criteria were met (false: `max_iterations` hit first).
    pub converged: bool,
    /// Every solved direction with its support point, sorted by direction angle.
    pub supports: Vec<Support>,
}

impl StabilityPolygon {
    /// The inner approximation as a [`ConvexPolygon`].
    ///
    /// # Errors
    /// [`GeomError::TooFewVertices`] for a degenerate region (a point or a segment).
    pub fn inner(&self) -> Result<ConvexPolygon, GeomError> {
        ConvexPolygon::new(self.vertices.clone())
    }

    /// The outer approximation as a [`ConvexPolygon`].
    ///
    /// # Errors
    /// [`GeomError::TooFewVertices`] for a degenerate region.
    pub fn outer(&self) -> Result<ConvexPolygon, GeomError> {
        ConvexPolygon::new(self.outer_vertices.clone())
    }
}

/// The support problem of one stance, for queries one direction at a time: the extreme CoM
/// (m, world xy) along a direction, by [`Settings::solver`] (with Clarabel for what the dual
/// solver cannot certify), as [`compute`] solves it.
pub struct SupportProblem {
    socp: SupportSocp,
}

impl SupportProblem {
    /// The support problem of `stance` (validated) with `settings`' solver and tolerances.
    ///
    /// # Errors
    /// [`PolygonError::Stance`], [`PolygonError::BadSetting`], or [`PolygonError::Solver`] when
    /// Clarabel refuses the problem.
    pub fn new(stance: &Stance, settings: &Settings) -> Result<Self, PolygonError> {
        stance.validate()?;
        settings.validate()?;
        Ok(Self {
            socp: new_socp(stance, settings, Some(dual::STREAM_KEPT))?,
        })
    }

    /// The support point along `direction` (normalised here; world xy), `None` when the stance
    /// has no static equilibrium.
    ///
    /// # Errors
    /// [`PolygonError::BadSetting`] for a zero or non-finite direction,
    /// [`PolygonError::Unbounded`], [`PolygonError::Solver`].
    pub fn support(
        &mut self,
        direction: Vector2<f64>,
    ) -> Result<Option<Point2<f64>>, PolygonError> {
        let norm = direction.norm();
        if !(norm > 0.0 && norm.is_finite()) {
            return Err(PolygonError::BadSetting {
                field: "direction",
                value: norm,
            });
        }
        Ok(solve_one(&mut self.socp, direction / norm)?.map(|s| s.point))
    }

    /// Directions solved so far.
    #[must_use]
    pub fn solves(&self) -> usize {
        self.socp.solves()
    }

    /// Of those, the ones Clarabel solved although the dual solver had the stance.
    #[must_use]
    pub fn fallbacks(&self) -> usize {
        self.socp.clarabel_solves()
    }

    /// Of those, the ones the dual solver answered by Newton's method from a neighbouring
    /// direction's answer (see [`StabilityPolygon::newton_solves`]).
    #[must_use]
    pub fn newton_solves(&self) -> usize {
        self.socp.newton_solves().0
    }

    /// Of those, the ones the dual solver answered by Newton's method from its interior-point
    /// iterate part way (see [`StabilityPolygon::handoff_solves`]).
    #[must_use]
    pub fn handoff_solves(&self) -> usize {
        self.socp.newton_solves().1
    }

    /// Of those, the ones answered in closed form (see [`StabilityPolygon::closed_form_solves`]).
    #[must_use]
    pub fn closed_form_solves(&self) -> usize {
        self.socp.closed_form_solves()
    }
}

fn solve_one(socp: &mut SupportSocp, d: Vector2<f64>) -> Result<Option<Support>, PolygonError> {
    match socp.support(&d) {
        SupportAnswer::Point(point) => Ok(Some(Support {
            direction: d,
            point,
        })),
        SupportAnswer::Infeasible => Ok(None),
        SupportAnswer::Unbounded => Err(PolygonError::Unbounded {
            direction: [d.x, d.y],
        }),
        SupportAnswer::Failed { status, iterations } => Err(PolygonError::Solver {
            direction: [d.x, d.y],
            status,
            iterations,
        }),
    }
}

/// Most chords a circular CoM bound's arcs are sampled with, per full circle.
const MAX_ARC_SAMPLES: f64 = 1024.0;

/// Static stability polygon of `stance`: the horizontal CoM positions where gravity can be balanced
/// by contact forces inside their friction cones and limits (Bretl & Lall, IEEE T-RO 2008; the
/// paper's section II and eq. 1).
///
/// # Conventions
/// - Frame: world, z up, gravity `-stance.gravity * e_z` (m/s²). Output lies in the world xy-plane.
/// - Units: SI (m, kg, N). `Contact::friction` is the Coulomb μ. Cones are exact SOCs, not pyramids.
/// - Output: vertices counter-clockwise, first vertex not repeated. Without force or torque limits
///   the result does not depend on mass or gravity.
/// - Cost: one SOCP per direction (none on one horizontal plane, see [`SupportSolver::Auto`]):
///   four axis directions, then one per refinement step, each along
///   the outward normal of the inner edge with the largest outer triangle. Stops when outer minus
///   inner area < `settings.precision` (m²) and every outer corner is within
///   `settings.distance_tolerance` (m) of the inner polygon, when every triangle is empty (an
///   exact polygon), or after `settings.max_iterations` steps (`converged == false`).
/// - Circular CoM bounds: with `settings.circles_in_closed_form` (default) the directions are
///   those of the stance without its circles (inside their bounding box), refined only where a gap
///   can meet them, and both approximations are then clipped by the discs (arcs sampled as chords
///   inside, tangents outside, finely enough for both tolerances); `supports` are then the
///   supports of that stance. A region too thin for this falls back to circles in every SOCP.
///
/// # Errors
/// [`PolygonError::Stance`] or [`PolygonError::BadSetting`] for bad input,
/// [`PolygonError::Unbounded`] if the region has no end in some direction,
/// [`PolygonError::Solver`] if a SOCP stops short. No static equilibrium at all is `Ok(None)`.
///
/// # Example
/// ```
/// use polygon::{compute, Settings};
/// use geom::{Stance, Point2};
/// let stance = Stance::flat_feet(0.20, 0.22, 0.10, 0.7); // feet 0.2 m apart, 22x10 cm soles, μ = 0.7
/// let poly = compute(&stance, &Settings::default())?.expect("balanced");
/// assert!(poly.inner()?.contains(&Point2::origin()));
/// assert!((poly.area - 0.22 * 0.30).abs() < 1e-6); // the hull of the soles
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn compute(
    stance: &Stance,
    settings: &Settings,
) -> Result<Option<StabilityPolygon>, PolygonError> {
    stance.validate()?;
    settings.validate()?;
    let discs: Vec<discs::Disc> = stance
        .com_bounds
        .iter()
        .filter_map(|b| match *b {
            ComBound::Circle { center, radius } => Some(discs::Disc { center, radius }),
            ComBound::Box { .. } => None,
        })
        .collect();
    if settings.circles_in_closed_form && !discs.is_empty() {
        if let Some(answer) = with_exact_discs(stance, settings, &discs)? {
            return Ok(answer);
        }
    }
    let mut socp = new_socp(stance, settings, None)?;
    let Some(initial) = initial_supports(&mut socp)? else {
        return Ok(None);
    };
    let mut proj = Projection::new(initial);
    let mut iterations = 0;
    let converged = refine(
        &mut socp,
        &mut proj,
        settings.precision,
        settings.effective_distance_tolerance(),
        settings.max_iterations,
        &mut iterations,
    )?;
    let vertices = proj.inner_vertices();
    let outer_vertices = proj.outer_vertices();
    let area = geom::shoelace_area(&vertices).max(0.0);
    let outer_area = geom::shoelace_area(&outer_vertices).max(area);
    Ok(Some(StabilityPolygon {
        vertices,
        outer_vertices,
        area,
        outer_area,
        iterations,
        solves: 4 + iterations,
        fallbacks: socp.clarabel_solves(),
        newton_solves: socp.newton_solves().0,
        handoff_solves: socp.newton_solves().1,
        closed_form_solves: socp.closed_form_solves(),
        max_gap_distance: proj.gap_distance(),
        converged,
        supports: proj.samples,
    }))
}

/// The support problem for `compute` (keeping every answer the polygon can make as a Newton start,
/// `keep: None`) or for a run of directions (the newest [`dual::STREAM_KEPT`]).
fn new_socp(
    stance: &Stance,
    settings: &Settings,
    keep: Option<usize>,
) -> Result<SupportSocp, PolygonError> {
    let keep = keep.unwrap_or(settings.max_iterations.saturating_add(4));
    SupportSocp::new(stance, &settings.tolerances, settings.solver, keep).map_err(|status| {
        PolygonError::Solver {
            direction: [1.0, 0.0],
            status,
            iterations: 0,
        }
    })
}

/// The supports along ±x and ±y, or `None` when there is no equilibrium.
fn initial_supports(socp: &mut SupportSocp) -> Result<Option<Vec<Support>>, PolygonError> {
    let mut initial = Vec::with_capacity(4);
    for d in [Vector2::x(), Vector2::y(), -Vector2::x(), -Vector2::y()] {
        match solve_one(socp, d)? {
            Some(s) => initial.push(s),
            None => return Ok(None),
        }
    }
    Ok(Some(initial))
}

/// Refines `proj` until its (relevant) gap area is below `precision` and its gap distance within
/// `distance_tolerance`, or `*iterations` reaches `max_iterations`. Returns whether it converged.
fn refine(
    socp: &mut SupportSocp,
    proj: &mut Projection,
    precision: f64,
    distance_tolerance: f64,
    max_iterations: usize,
    iterations: &mut usize,
) -> Result<bool, PolygonError> {
    loop {
        // Bretl & Lall's rule first (largest triangle by area), then the slivers.
        let criterion = if proj.gap_area() >= precision {
            Criterion::Area
        } else if proj.gap_distance() > distance_tolerance {
            Criterion::Distance
        } else {
            return Ok(true);
        };
        if *iterations >= max_iterations {
            return Ok(false);
        }
        let Some((gap, d)) = proj.next_direction(criterion) else {
            return Ok(true);
        };
        // A direction that is feasible once is feasible always: None here is solver noise.
        let s = solve_one(socp, d)?.ok_or(PolygonError::Solver {
            direction: [d.x, d.y],
            status: SolverFailure::NumericalError,
            iterations: 0,
        })?;
        proj.insert(gap, s);
        *iterations += 1;
    }
}

/// The polygon with the circular CoM bounds handled in closed form (see `discs`): the iterative
/// projection runs on Q (the stance without its circles, inside their bounding box), refined only
/// where its gaps can meet the discs, and the result is Q's inner and outer polygons clipped by
/// the discs. `Ok(None)`: this route cannot answer (a region too thin for it), use the SOCPs with
/// the circles instead.
#[allow(clippy::option_option)] // outer None: this route cannot answer; inner None: no equilibrium
fn with_exact_discs(
    stance: &Stance,
    settings: &Settings,
    discs: &[discs::Disc],
) -> Result<Option<Option<StabilityPolygon>>, PolygonError> {
    let Some((lo, hi)) = discs::bounding_box(discs) else {
        // The discs have no common point.
        return Ok(Some(None));
    };
    let mut q_stance = stance.clone();
    q_stance
        .com_bounds
        .retain(|b| matches!(b, ComBound::Box { .. }));
    q_stance.com_bounds.push(ComBound::Box {
        center: Point2::from((lo.coords + hi.coords) * 0.5),
        half_extents: (hi - lo) * 0.5,
    });
    let mut socp = new_socp(&q_stance, settings, None)?;
    let Some(initial) = initial_supports(&mut socp)? else {
        // Q ⊇ P is empty.
        return Ok(Some(None));
    };
    let mut proj = Projection::within(initial, discs.to_vec());
    let (precision, distance) = (settings.precision, settings.effective_distance_tolerance());
    let mut iterations = 0;
    let mut samples = Vec::new();
    for round in 0..4 {
        // Most of each tolerance for Q (its directions cost SOCPs, arc points cost nothing), the
        // rest for the arcs; tighter on each round.
        let scale = 0.5f64.powi(round);
        let q_converged = refine(
            &mut socp,
            &mut proj,
            0.8 * scale * precision,
            0.8 * scale * distance,
            settings.max_iterations,
            &mut iterations,
        )?;
        let (inner_q, outer_q) = (proj.inner_vertices(), proj.outer_vertices());
        if inner_q.len() < 3 {
            return Ok(None);
        }
        // The arcs get what Q leaves of each tolerance (Q's relevant gap bounds its share).
        let (arc, r_max) = discs::arc_measure(&outer_q, discs);
        let area_left = scale * precision - proj.gap_area();
        let distance_left = scale * distance - proj.gap_distance();
        // At most MAX_ARC_SAMPLES chords per circle, however fine the tolerances (or however
        // little Q leaves of them after a low --max-iterations): the result then reports
        // `converged == false` rather than sampling without end.
        let step = discs::arc_step(
            0.9 * area_left.max(0.05 * precision),
            0.9 * distance_left.max(0.05 * distance),
            arc,
            r_max,
        )
        .max(std::f64::consts::TAU / MAX_ARC_SAMPLES);
        samples.clear();
        discs::boundary_samples(&inner_q, discs, step, discs::Side::Inner, &mut samples);
        let vertices = geom::hull_points(&samples, projection::VERTEX_TOLERANCE);
        samples.clear();
        discs::boundary_samples(&outer_q, discs, step, discs::Side::Outer, &mut samples);
        let outer_vertices = geom::hull_points(&samples, projection::VERTEX_TOLERANCE);
        let (Ok(inner), true) = (
            ConvexPolygon::new(vertices.clone()),
            outer_vertices.len() >= 3,
        ) else {
            return Ok(None);
        };
        let area = inner.area();
        let outer_area = geom::shoelace_area(&outer_vertices).max(area);
        let max_gap_distance = outer_vertices
            .iter()
            .map(|p| {
                if inner.contains(p) {
                    0.0
                } else {
                    (inner.closest_boundary_point(p).0 - p).norm()
                }
            })
            .fold(0.0, f64::max);
        let converged = outer_area - area < precision && max_gap_distance <= distance;
        if converged || !q_converged {
            return Ok(Some(Some(StabilityPolygon {
                vertices,
                outer_vertices,
                area,
                outer_area,
                iterations,
                solves: 4 + iterations,
                fallbacks: socp.clarabel_solves(),
                newton_solves: socp.newton_solves().0,
                handoff_solves: socp.newton_solves().1,
                closed_form_solves: socp.closed_form_solves(),
                max_gap_distance,
                converged: converged && q_converged,
                supports: proj.samples,
            })));
        }
    }
    Ok(None)
}

/// Force-restricted polygons (paper eq. 9): the polygon of `stance` with the force norm of contact
/// `contact` limited to `gamma · m g` (N), for each `gamma` (any existing tighter limit is kept).
/// Returned in the order of `gammas`; `None` where no equilibrium exists at that limit.
///
/// # Errors
/// As [`compute`], plus [`PolygonError::NoSuchContact`] and [`PolygonError::BadSetting`] for a
/// negative or non-finite gamma.
pub fn force_limited(
    stance: &Stance,
    contact: usize,
    gammas: &[f64],
    settings: &Settings,
) -> Result<Vec<Option<StabilityPolygon>>, PolygonError> {
    if contact >= stance.contacts.len() {
        return Err(PolygonError::NoSuchContact {
            index: contact,
            count: stance.contacts.len(),
        });
    }
    gammas
        .iter()
        .map(|&g| {
            if !(g.is_finite() && g >= 0.0) {
                return Err(PolygonError::BadSetting {
                    field: "gamma",
                    value: g,
                });
            }
            if g == 0.0 {
                // A zero force limit is the stance without the contact.
                return compute(&stance.without_contact(contact), settings);
            }
            compute(&stance.with_force_fraction(contact, g), settings)
        })
        .collect()
}

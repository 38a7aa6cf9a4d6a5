//! The CoM kept inside a (morphing) stability polygon: the paper's eq. 4.
//!
//! With u the unit inward normal of a polygon edge from v_k, the signed distance of the CoM's
//! ground projection c to the edge's line is δ = uᵀ(c − v_k). The morph crate gives δ, δ̇_c and
//! δ̈_c for c held fixed; a moving CoM adds uᵀċ to δ̇ and 2 u̇ᵀċ + uᵀc̈ to δ̈, with
//! c̈ = J q̈ + J̇ v (J: the xy rows of the CoM Jacobian). The velocity damper
//! δ̇(t + dt) ≈ δ̇ + dt δ̈ ≥ −ξ (δ − δ_s)/(δ_i − δ_s), relaxed by the slack s ≥ 0, reads
//!
//!   dt uᵀ J q̈ + s ≥ −ξ (δ − δ_s)/(δ_i − δ_s) − δ̇_c − uᵀċ − dt (δ̈_c + 2 u̇ᵀċ + uᵀ J̇ v).
//!
//! This is the paper's eq. 4 in terms of the edge's line: there −dt nᵀ J q̈ ≤ ξ (...) + δ̇ +
//! dt [ṅᵀ u + nᵀ e] with u = J q̇ − ṗ and e = J̇ q̇ − p̈ for the closest point p; where the closest
//! point is inside the edge both are the same. The edge-motion terms (v̈_k in δ̈_c, the analogue
//! of the paper's p̈) are kept: mc_rtc's Tasks drops p̈, which lets a fast-moving edge approach
//! the CoM unseen for one period.

use geom::{ConvexPolygon, Point2, Vector2};
use morph::{KappaProfile, Morph};

use super::{Constraint, Setup};
use crate::{Budget, Context, Rows, WbcError};

/// Where the polygon comes from: a morph evaluated at κ(t − start) (κ = 0 without a profile:
/// the morph's start polygon).
#[derive(Debug, Clone)]
struct Source {
    morph: Morph,
    profile: Option<KappaProfile>,
    start: f64,
}

/// One row per polygon edge nearer the CoM than δ_i (m), with the damper gain ξ (m/s) and the
/// safety distance δ_s (m). Adds nothing until it has a polygon.
#[derive(Debug, Clone)]
pub struct ComPolygon {
    /// Interaction distance δ_i (m).
    pub delta_i: f64,
    /// Safety distance δ_s (m).
    pub delta_s: f64,
    /// Damper gain ξ (m/s).
    pub xi: f64,
    source: Option<Source>,
    frame: Option<morph::Frame>,
    edges: Vec<usize>,
}

impl ComPolygon {
    /// The rows with these distances (m) and gain (m/s), no polygon yet.
    ///
    /// # Errors
    /// [`WbcError::BadSetting`] unless δ_i > δ_s ≥ 0 and ξ > 0, all finite.
    pub fn new(delta_i: f64, delta_s: f64, xi: f64) -> Result<Self, WbcError> {
        if !(delta_i > delta_s && delta_s >= 0.0 && delta_i.is_finite()) {
            return Err(WbcError::BadSetting {
                field: "delta_i",
                value: delta_i,
                expected: "finite and > delta_s >= 0",
            });
        }
        if !(xi.is_finite() && xi > 0.0) {
            return Err(WbcError::BadSetting {
                field: "xi",
                value: xi,
                expected: "finite and > 0",
            });
        }
        Ok(Self {
            delta_i,
            delta_s,
            xi,
            source: None,
            frame: None,
            edges: Vec::new(),
        })
    }

    /// Keeps the CoM inside `morph` at κ(t − start) from `profile` (the start polygon without).
    pub fn set_morph(&mut self, morph: Morph, profile: Option<KappaProfile>, start: f64) {
        self.frame = Some(morph::Frame::new(&morph));
        self.edges = Vec::with_capacity(morph.len() + 1);
        self.source = Some(Source {
            morph,
            profile,
            start,
        });
    }

    /// Keeps the CoM inside a fixed polygon.
    ///
    /// # Errors
    /// [`WbcError::Morph`] if the polygon cannot be morphed onto itself (degenerate).
    pub fn set_polygon(&mut self, polygon: &ConvexPolygon) -> Result<(), WbcError> {
        self.set_morph(Morph::between(polygon, polygon)?, None, 0.0);
        Ok(())
    }

    /// Removes the polygon (no rows).
    pub fn clear(&mut self) {
        self.source = None;
        self.frame = None;
    }

    /// κ, κ̇, κ̈ at time t (zeros without a polygon or a profile).
    #[must_use]
    pub fn kappa(&self, t: f64) -> [f64; 3] {
        self.source
            .as_ref()
            .and_then(|s| s.profile.map(|p| p.sample(t - s.start)))
            .unwrap_or([0.0; 3])
    }

    /// The polygon's edges (indices into its hull at κ) that had a row in the last period.
    #[must_use]
    pub fn edges(&self) -> &[usize] {
        &self.edges
    }
}

impl Constraint for ComPolygon {
    fn name(&self) -> &'static str {
        "CoM in polygon"
    }

    fn budget(&self, _setup: &Setup<'_>) -> Budget {
        Budget {
            equalities: 0,
            inequalities: self.source.as_ref().map_or(0, |s| s.morph.len() + 1),
        }
    }

    fn add_rows(&mut self, ctx: &Context<'_>, rows: &mut Rows<'_>) -> Result<(), WbcError> {
        self.edges.clear();
        let (Some(src), Some(frame)) = (&self.source, &mut self.frame) else {
            return Ok(());
        };
        let (nv, dt, kappa) = (ctx.layout.nv, ctx.dt, ctx.kappa);
        let [com, com_vel, com_drift] = ctx.com;
        let c = Point2::new(com.x, com.y);
        src.morph
            .evaluate(kappa[0], kappa[1], kappa[2], &c, frame)?;
        let cdot = Vector2::new(com_vel.x, com_vel.y);
        let cdrift = Vector2::new(com_drift.x, com_drift.y);
        let jcom = ctx.com_jacobian;
        let slack = ctx.layout.slack();
        for (e, ek) in frame.edges.iter().enumerate() {
            let delta = ek.delta[0];
            if delta >= self.delta_i {
                continue;
            }
            let (u, udot) = (ek.unit_normal[0], ek.unit_normal[1]);
            let (a, b) = rows.inequality(e)?;
            for i in 0..nv {
                a[i] = dt * (u.x * jcom[(0, i)] + u.y * jcom[(1, i)]);
            }
            a[slack] = ctx.layout.slack_scale;
            *b = -self.xi * (delta - self.delta_s) / (self.delta_i - self.delta_s)
                - ek.delta[1]
                - u.dot(&cdot)
                - dt * (ek.delta[2] + 2.0 * udot.dot(&cdot) + u.dot(&cdrift));
            self.edges.push(e);
        }
        Ok(())
    }

    fn describe(&self, _setup: &Setup<'_>, tag: usize) -> String {
        format!("CoM inside polygon edge {tag}")
    }
}

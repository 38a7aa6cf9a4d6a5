#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

use geom::{ConvexPolygon, Stance};
use morph::{Morph, MorphError};
use polygon::{PolygonError, Settings, StabilityPolygon};

/// Errors of this crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TransitionError {
    /// A polygon computation failed.
    #[error(transparent)]
    Polygon(#[from] PolygonError),
    /// A morph failed.
    #[error(transparent)]
    Morph(#[from] MorphError),
    /// No contact of that name.
    #[error("the stance has no contact named {0:?}")]
    NoSuchContact(String),
    /// The stance (or the stance without the contact) has no equilibrium, or its region is a point
    /// or a segment, so there is no polygon to morph.
    #[error("{which}: {why}")]
    NoPolygon {
        /// `"P_s"`, `"P_d"` or `"gamma = ..."`.
        which: String,
        /// Why.
        why: String,
    },
}

/// One row of the κ-γ table.
#[derive(Debug, Clone, PartialEq)]
pub struct KappaGammaRow {
    /// Force fraction γ: the contact's force norm is limited to γ m g.
    pub gamma: f64,
    /// Area of the force-restricted polygon (m²).
    pub restricted_area: f64,
    /// κ whose morph P_s → P_d has the closest area.
    pub kappa: f64,
    /// Area of the morph at that κ (m²).
    pub morph_area: f64,
    /// The force-restricted polygon (inner approximation).
    pub restricted: ConvexPolygon,
}

/// The κ-γ relation of one contact (paper Fig. 4).
#[derive(Debug, Clone, PartialEq)]
pub struct KappaGamma {
    /// Index of the contact in the stance.
    pub contact: usize,
    /// P_s: the polygon with all contacts.
    pub p_s: StabilityPolygon,
    /// P_d: the polygon without the contact.
    pub p_d: StabilityPolygon,
    /// The morph from P_s to P_d.
    pub morph: Morph,
    /// One row per γ, in the order given.
    pub rows: Vec<KappaGammaRow>,
}

fn proper(
    which: &str,
    r: Option<StabilityPolygon>,
) -> Result<(StabilityPolygon, ConvexPolygon), TransitionError> {
    let no = |why: &str| TransitionError::NoPolygon {
        which: which.to_owned(),
        why: why.to_owned(),
    };
    let p = r.ok_or_else(|| no("no static equilibrium"))?;
    let inner = p
        .inner()
        .map_err(|_| no("the region is a point or a segment (area 0)"))?;
    Ok((p, inner))
}

/// The κ in [0, 1] whose morph area is closest to `area` (m²), by bisection on the area, which
/// the morph makes continuous in κ. Returns (κ, morph area).
///
/// # Errors
/// [`TransitionError::Morph`] if the morph cannot be evaluated.
pub fn kappa_for_area(morph: &Morph, area: f64) -> Result<(f64, f64), TransitionError> {
    let (a0, a1) = (morph.area_at(0.0)?, morph.area_at(1.0)?);
    let f = |k: f64| -> Result<f64, TransitionError> { Ok(morph.area_at(k)? - area) };
    let (f0, f1) = (a0 - area, a1 - area);
    if f0 == 0.0 {
        return Ok((0.0, a0));
    }
    if f1 == 0.0 {
        return Ok((1.0, a1));
    }
    if f0 * f1 > 0.0 {
        // The target is outside the morph's range: the closer end.
        return Ok(if f0.abs() <= f1.abs() {
            (0.0, a0)
        } else {
            (1.0, a1)
        });
    }
    let (mut lo, mut hi, mut flo) = (0.0, 1.0, f0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        let fm = f(mid)?;
        if fm == 0.0 {
            return Ok((mid, area));
        }
        if (fm > 0.0) == (flo > 0.0) {
            lo = mid;
            flo = fm;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-12 {
            break;
        }
    }
    let k = 0.5 * (lo + hi);
    Ok((k, morph.area_at(k)?))
}

/// P_s, P_d, the force-restricted polygons of `contact` for each γ and the κ-γ table
/// (paper section V.A). γ = 0 is the stance without the contact.
///
/// # Errors
/// [`TransitionError::NoSuchContact`], [`TransitionError::NoPolygon`] when P_s, P_d or a
/// restricted region has no area, and polygon or morph errors.
pub fn kappa_gamma(
    stance: &Stance,
    contact: &str,
    gammas: &[f64],
    settings: &Settings,
) -> Result<KappaGamma, TransitionError> {
    let index = stance
        .contact_index(contact)
        .ok_or_else(|| TransitionError::NoSuchContact(contact.to_owned()))?;
    if stance.contacts.len() < 2 {
        return Err(TransitionError::NoPolygon {
            which: "P_d".to_owned(),
            why: format!("removing {contact:?} leaves no contact"),
        });
    }
    let (p_s, inner_s) = proper("P_s", polygon::compute(stance, settings)?)?;
    let (p_d, inner_d) = proper(
        "P_d",
        polygon::compute(&stance.without_contact(index), settings)?,
    )?;
    let morph = Morph::between(&inner_s, &inner_d)?;
    let restricted = polygon::force_limited(stance, index, gammas, settings)?;
    let mut rows = Vec::with_capacity(gammas.len());
    for (&gamma, r) in gammas.iter().zip(restricted) {
        let (_, poly) = proper(&format!("gamma = {gamma}"), r)?;
        let (kappa, morph_area) = kappa_for_area(&morph, poly.area())?;
        rows.push(KappaGammaRow {
            gamma,
            restricted_area: poly.area(),
            kappa,
            morph_area,
            restricted: poly,
        });
    }
    Ok(KappaGamma {
        contact: index,
        p_s,
        p_d,
        morph,
        rows,
    })
}

//! Stance libraries: everything a controller needs before a motion (paper sections III, V and
//! VI), computed in parallel and stored in one MCAP file that Foxglove opens as it is.
//!
//! For each stance of a [`files::Motion`]: its stability polygon, and for each contact the polygon
//! without it (P_d, eq. 13) with the morph to it, and, where gammas are given, the force-restricted
//! polygons (eq. 9) with the κ-γ table. For each pair of consecutive stances: the morph between
//! their polygons.

#![warn(missing_docs)]

mod messages;
mod store;

use geom::Stance;
use morph::Morph;
use polygon::StabilityPolygon;
use rayon::prelude::*;

pub use messages::{KappaGammaMsg, MorphMsg, PolygonMsg, StanceMsg};
pub use store::{read, write, Contents, Metadata};

/// Errors of this crate.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LibraryError {
    /// A stance has no static equilibrium: the motion cannot be executed statically.
    #[error("stance {index} ({name:?}) has no static equilibrium")]
    NoEquilibrium {
        /// Index of the stance.
        index: usize,
        /// Its name.
        name: String,
    },
    /// A polygon computation failed.
    #[error("stance {index} ({name:?}): {source}")]
    Polygon {
        /// Index of the stance.
        index: usize,
        /// Its name.
        name: String,
        /// What failed.
        source: polygon::PolygonError,
    },
    /// A morph failed.
    #[error("{what}: {source}")]
    Morph {
        /// Which morph.
        what: String,
        /// What failed.
        source: morph::MorphError,
    },
    /// Reading or writing the MCAP file failed, or it is not a stance library.
    #[error("{path}: {message}")]
    File {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
}

/// The polygon without one contact, and the morph from the stance's polygon to it.
#[derive(Debug, Clone)]
pub struct Removal {
    /// The contact removed.
    pub contact: String,
    /// P_d, or `None` when the other contacts cannot balance the robot (or only on a segment).
    pub without: Option<(StabilityPolygon, Morph)>,
}

/// Force-restricted polygons of one contact and the κ-γ table.
#[derive(Debug, Clone)]
pub struct Restriction {
    /// The contact whose force is limited.
    pub contact: String,
    /// (γ, polygon, κ) per gamma; the polygon `None` where no equilibrium exists at that limit.
    pub rows: Vec<(f64, Option<StabilityPolygon>, Option<f64>)>,
}

/// Everything computed for one stance.
#[derive(Debug, Clone)]
pub struct StanceEntry {
    /// The stance.
    pub stance: Stance,
    /// Its stability polygon.
    pub polygon: StabilityPolygon,
    /// One per contact (empty when the output is off).
    pub removals: Vec<Removal>,
    /// One per restricted contact (empty without gammas).
    pub restrictions: Vec<Restriction>,
}

/// The morph between two consecutive stances' polygons.
#[derive(Debug, Clone)]
pub struct Transition {
    /// Index of the first stance.
    pub from: usize,
    /// The morph.
    pub morph: Morph,
}

/// A computed stance library.
#[derive(Debug, Clone)]
pub struct Library {
    /// Name of the motion.
    pub name: String,
    /// Per stance, in order.
    pub stances: Vec<StanceEntry>,
    /// Per consecutive pair (empty when the output is off).
    pub transitions: Vec<Transition>,
}

/// What to compute.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Polygon settings (precision in m²).
    pub polygon: polygon::Settings,
    /// Force fractions γ for the restricted polygons.
    pub gammas: Vec<f64>,
    /// Contacts that get restricted polygons (empty: all).
    pub gamma_contacts: Vec<String>,
    /// Which outputs to make.
    pub outputs: Vec<files::Output>,
}

impl Settings {
    /// The settings of a motion file.
    #[must_use]
    pub fn from_motion(m: &files::MotionSettings) -> Self {
        Self {
            polygon: polygon::Settings { precision: m.precision, ..Default::default() },
            gammas: m.gammas.clone(),
            gamma_contacts: m.gamma_contacts.clone(),
            outputs: m.outputs.clone(),
        }
    }
}

fn poly(index: usize, stance: &Stance, settings: &polygon::Settings) -> Result<Option<StabilityPolygon>, LibraryError> {
    polygon::compute(stance, settings).map_err(|source| LibraryError::Polygon { index, name: stance.name.clone(), source })
}

fn inner(p: &StabilityPolygon) -> Option<geom::ConvexPolygon> {
    p.inner().ok()
}

/// Computes the library of `stances`: stances in parallel (rayon), then the transitions.
/// `progress(done, total)` is called as work items finish (from several threads).
///
/// # Errors
/// [`LibraryError::NoEquilibrium`] naming the first stance that cannot be balanced, polygon and
/// morph errors.
pub fn precompute(
    name: &str,
    stances: &[Stance],
    settings: &Settings,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Library, LibraryError> {
    let total = stances.len() + stances.len().saturating_sub(1);
    let done = std::sync::atomic::AtomicUsize::new(0);
    let tick = || progress(done.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1, total);
    let want = |o: files::Output| settings.outputs.contains(&o);
    let entries: Vec<StanceEntry> = stances
        .par_iter()
        .enumerate()
        .map(|(index, stance)| {
            let polygon = poly(index, stance, &settings.polygon)?
                .ok_or_else(|| LibraryError::NoEquilibrium { index, name: stance.name.clone() })?;
            let mut removals = Vec::new();
            let mut restrictions = Vec::new();
            let full = inner(&polygon);
            for (ci, c) in stance.contacts.iter().enumerate() {
                if want(files::Output::Removals) && stance.contacts.len() > 1 {
                    let without = match (poly(index, &stance.without_contact(ci), &settings.polygon)?, &full) {
                        (Some(p_d), Some(p_s)) => match inner(&p_d) {
                            Some(target) => {
                                let m = Morph::between(p_s, &target).map_err(|source| LibraryError::Morph {
                                    what: format!("stance {index} without {}", c.name),
                                    source,
                                })?;
                                Some((p_d, m))
                            }
                            None => None,
                        },
                        _ => None,
                    };
                    removals.push(Removal { contact: c.name.clone(), without });
                }
                let restricted = settings.gamma_contacts.is_empty() || settings.gamma_contacts.contains(&c.name);
                if want(files::Output::Restricted) && !settings.gammas.is_empty() && restricted && stance.contacts.len() > 1 {
                    let polys = polygon::force_limited(stance, ci, &settings.gammas, &settings.polygon)
                        .map_err(|source| LibraryError::Polygon { index, name: stance.name.clone(), source })?;
                    let morph = removals.last().and_then(|r: &Removal| r.without.as_ref()).map(|(_, m)| m);
                    let rows = settings
                        .gammas
                        .iter()
                        .zip(polys)
                        .map(|(&g, p)| {
                            let kappa = match (morph, p.as_ref().and_then(inner)) {
                                (Some(m), Some(pg)) => transition::kappa_for_area(m, pg.area()).ok().map(|(k, _)| k),
                                _ => None,
                            };
                            (g, p, kappa)
                        })
                        .collect();
                    restrictions.push(Restriction { contact: c.name.clone(), rows });
                }
            }
            tick();
            Ok(StanceEntry { stance: stance.clone(), polygon, removals, restrictions })
        })
        .collect::<Result<_, LibraryError>>()?;
    let transitions = if want(files::Output::Transitions) {
        (0..entries.len().saturating_sub(1))
            .into_par_iter()
            .filter_map(|k| {
                let r = match (inner(&entries[k].polygon), inner(&entries[k + 1].polygon)) {
                    (Some(a), Some(b)) => Some(
                        Morph::between(&a, &b)
                            .map(|morph| Transition { from: k, morph })
                            .map_err(|source| LibraryError::Morph { what: format!("transition {k} -> {}", k + 1), source }),
                    ),
                    _ => None,
                };
                tick();
                r
            })
            .collect::<Result<_, LibraryError>>()?
    } else {
        Vec::new()
    };
    Ok(Library { name: name.to_owned(), stances: entries, transitions })
}

pub(crate) fn morph_msg_pub(kind: &str, stance: usize, contact: &str, m: &Morph) -> MorphMsg {
    messages::morph_msg(kind, stance, contact, m)
}

//! Stance libraries: everything a controller needs before a motion (paper sections III, V and
//! VI), computed in parallel and stored in one MCAP file that Foxglove opens as it is.
//!
//! For each stance of a [`files::Motion`]: its stability polygon, and for each contact the polygon
//! without it (P_d, eq. 13) with the morph to it, and, where gammas are given, the force-restricted
//! polygons (eq. 9) with the κ-γ table. For each pair of consecutive stances: the morph between
//! their polygons.

#![warn(missing_docs)]

mod input;
mod messages;
mod store;

use geom::Stance;
use morph::Morph;
use polygon::StabilityPolygon;
use rayon::prelude::*;

pub use input::{motion_input, read_motion_input, MotionInput};
pub use messages::{KappaGammaMsg, MorphMsg, PolygonData, PolygonMsg, StanceMsg};
pub use store::{read, read_from, write, write_records, Contents, Metadata};

/// Foxglove message helpers shared with other stancekit logs (the simulation runs').
pub mod foxglove {
    pub use crate::messages::{polygon_entity, scene_update};
    pub use crate::store::FOXGLOVE as SCHEMAS;
}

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
            polygon: polygon::Settings {
                precision: m.precision,
                ..Default::default()
            },
            gammas: m.gammas.clone(),
            gamma_contacts: m.gamma_contacts.clone(),
            outputs: m.outputs.clone(),
        }
    }
}

fn poly(
    index: usize,
    stance: &Stance,
    settings: &polygon::Settings,
) -> Result<Option<StabilityPolygon>, LibraryError> {
    polygon::compute(stance, settings).map_err(|source| LibraryError::Polygon {
        index,
        name: stance.name.clone(),
        source,
    })
}

fn inner(p: &StabilityPolygon) -> Option<geom::ConvexPolygon> {
    p.inner().ok()
}

fn stance_entry(
    index: usize,
    stance: &Stance,
    settings: &Settings,
) -> Result<StanceEntry, LibraryError> {
    let want = |o: files::Output| settings.outputs.contains(&o);
    let polygon =
        poly(index, stance, &settings.polygon)?.ok_or_else(|| LibraryError::NoEquilibrium {
            index,
            name: stance.name.clone(),
        })?;
    let mut removals = Vec::new();
    let mut restrictions = Vec::new();
    let full = inner(&polygon);
    for (ci, c) in stance.contacts.iter().enumerate() {
        let mut removal_morph = None;
        if want(files::Output::Removals) && stance.contacts.len() > 1 {
            let without = match (
                poly(index, &stance.without_contact(ci), &settings.polygon)?,
                &full,
            ) {
                (Some(p_d), Some(p_s)) => match inner(&p_d) {
                    Some(target) => {
                        let m =
                            Morph::between(p_s, &target).map_err(|source| LibraryError::Morph {
                                what: format!("stance {index} without {}", c.name),
                                source,
                            })?;
                        Some((p_d, m))
                    }
                    None => None,
                },
                _ => None,
            };
            removal_morph = without.as_ref().map(|(_, m)| m.clone());
            removals.push(Removal {
                contact: c.name.clone(),
                without,
            });
        }
        let restricted =
            settings.gamma_contacts.is_empty() || settings.gamma_contacts.contains(&c.name);
        if want(files::Output::Restricted)
            && !settings.gammas.is_empty()
            && restricted
            && stance.contacts.len() > 1
        {
            let polys = polygon::force_limited(stance, ci, &settings.gammas, &settings.polygon)
                .map_err(|source| LibraryError::Polygon {
                    index,
                    name: stance.name.clone(),
                    source,
                })?;
            let rows = settings
                .gammas
                .iter()
                .zip(polys)
                .map(|(&g, p)| {
                    let kappa = match (&removal_morph, p.as_ref().and_then(inner)) {
                        (Some(m), Some(pg)) => transition::kappa_for_area(m, pg.area())
                            .ok()
                            .map(|(k, _)| k),
                        _ => None,
                    };
                    (g, p, kappa)
                })
                .collect();
            restrictions.push(Restriction {
                contact: c.name.clone(),
                rows,
            });
        }
    }
    Ok(StanceEntry {
        stance: stance.clone(),
        polygon,
        removals,
        restrictions,
    })
}

fn transition_between(
    k: usize,
    a: &StabilityPolygon,
    b: &StabilityPolygon,
) -> Result<Option<Transition>, LibraryError> {
    match (inner(a), inner(b)) {
        (Some(a), Some(b)) => Morph::between(&a, &b)
            .map(|morph| Some(Transition { from: k, morph }))
            .map_err(|source| LibraryError::Morph {
                what: format!("transition {k} -> {}", k + 1),
                source,
            }),
        _ => Ok(None),
    }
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
    let tick = || {
        progress(
            done.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1,
            total,
        );
    };
    let entries: Vec<StanceEntry> = stances
        .par_iter()
        .enumerate()
        .map(|(index, stance)| {
            let e = stance_entry(index, stance, settings);
            tick();
            e
        })
        .collect::<Result<_, LibraryError>>()?;
    let transitions = if settings.outputs.contains(&files::Output::Transitions) {
        let found: Vec<Option<Transition>> = (0..entries.len().saturating_sub(1))
            .into_par_iter()
            .map(|k| {
                let t = transition_between(k, &entries[k].polygon, &entries[k + 1].polygon);
                tick();
                t
            })
            .collect::<Result<_, LibraryError>>()?;
        found.into_iter().flatten().collect()
    } else {
        Vec::new()
    };
    Ok(Library {
        name: name.to_owned(),
        stances: entries,
        transitions,
    })
}

/// Message-level contents of a library (or of a shard of one), in a canonical order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Records {
    /// Motion name.
    pub name: String,
    /// Number of stances of the whole motion.
    pub stance_count: usize,
    /// Stances.
    pub stances: Vec<StanceMsg>,
    /// Polygons.
    pub polygons: Vec<PolygonMsg>,
    /// Removal and transition morphs.
    pub morphs: Vec<MorphMsg>,
    /// κ-γ tables.
    pub kappa_gamma: Vec<KappaGammaMsg>,
}

impl Records {
    /// The records of a whole library.
    #[must_use]
    pub fn from_library(lib: &Library) -> Self {
        let mut r = Records {
            name: lib.name.clone(),
            stance_count: lib.stances.len(),
            ..Default::default()
        };
        for (i, e) in lib.stances.iter().enumerate() {
            r.add_stance(i, e);
        }
        for t in &lib.transitions {
            r.morphs
                .push(messages::morph_msg("transition", t.from, "", &t.morph));
        }
        r.canonicalize();
        r
    }

    fn add_stance(&mut self, i: usize, e: &StanceEntry) {
        let (s, p, m, k) = messages::stance_messages(i, e);
        self.stances.push(s);
        self.polygons.extend(p);
        self.morphs.extend(m);
        self.kappa_gamma.extend(k);
    }

    /// Sorts by stance (stable: the order within a stance is the computation's).
    fn canonicalize(&mut self) {
        self.stances.sort_by_key(|s| s.index);
        self.polygons.sort_by_key(|p| p.stance);
        self.morphs
            .sort_by_key(|m| (m.kind == "transition", m.stance));
        self.kappa_gamma.sort_by_key(|k| k.stance);
    }
}

/// Combines the records of shards 0..N of one motion into the records of the whole library.
///
/// # Errors
/// [`LibraryError::File`] if the parts come from different motions, or a stance is missing or
/// present twice.
pub fn merge(parts: Vec<Records>) -> Result<Records, LibraryError> {
    let mut it = parts.into_iter();
    let mut all = it.next().ok_or_else(|| LibraryError::File {
        path: "merge".into(),
        message: "no input".into(),
    })?;
    for p in it {
        if p.name != all.name || p.stance_count != all.stance_count {
            return Err(LibraryError::File {
                path: "merge".into(),
                message: format!(
                    "parts of different motions ({:?} with {} stances, {:?} with {})",
                    all.name, all.stance_count, p.name, p.stance_count
                ),
            });
        }
        all.stances.extend(p.stances);
        all.polygons.extend(p.polygons);
        all.morphs.extend(p.morphs);
        all.kappa_gamma.extend(p.kappa_gamma);
    }
    all.canonicalize();
    let indices: Vec<usize> = all.stances.iter().map(|s| s.index).collect();
    if indices != (0..all.stance_count).collect::<Vec<_>>() {
        return Err(LibraryError::File {
            path: "merge".into(),
            message: format!(
                "the parts hold stances {indices:?}, not each of 0..{} once",
                all.stance_count
            ),
        });
    }
    Ok(all)
}

/// Merges the shard files `parts` (written by `precompute --shard K/N`, all N of them, in any
/// order) into `output`, the library an unsharded run writes, byte for byte: only shards of one
/// computation (the same motion, input, robot, settings and generator version, as their
/// metadata records) are joined. The output is checked first ([`files::prepare_output`]: never
/// one of the parts, a link or a device) and written atomically.
///
/// # Errors
/// [`LibraryError::File`] naming the part that differs, a missing or doubled stance, or the
/// output.
pub fn merge_files(
    parts: &[&std::path::Path],
    output: &std::path::Path,
) -> Result<(), LibraryError> {
    let file_err = |path: &std::path::Path, message: String| LibraryError::File {
        path: path.display().to_string(),
        message,
    };
    files::prepare_output(output, parts, &[]).map_err(|e| file_err(output, e.detail()))?;
    // The shards' messages are copied as stored, stance group by stance group (stance k's
    // messages are at [k, k + 1) s), and written with the one writer: the same bytes as the
    // records written anew, without parsing and serializing every polygon again.
    let mut messages: Vec<store::RawMessage> = Vec::new();
    let mut first: Option<Contents> = None;
    let mut indices: Vec<u64> = Vec::new();
    for &p in parts {
        let (c, raw) = store::read_raw(p)?;
        if let Some(f) = &first {
            // Shards of one computation only: the same input, robot and settings.
            for key in [
                "motion",
                "input",
                "stances",
                "gravity",
                "format_version",
                "generator_version",
                "computation",
            ] {
                if f.metadata.get(key) != c.metadata.get(key) {
                    return Err(file_err(
                        p,
                        format!(
                            "{key} {:?} differs from the first part's {:?}",
                            c.metadata.get(key),
                            f.metadata.get(key)
                        ),
                    ));
                }
            }
        }
        indices.extend(
            raw.iter()
                .filter(|m| m.topic == "/stancekit/stances")
                .map(|m| m.log_time / 1_000_000_000),
        );
        messages.extend(raw);
        if first.is_none() {
            first = Some(c);
        }
    }
    let first = first.ok_or_else(|| file_err(output, "no parts given".into()))?;
    let name = first.metadata.get("motion").cloned().unwrap_or_default();
    let stance_count: usize = first
        .metadata
        .get("stances")
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    indices.sort_unstable();
    if indices != (0..stance_count as u64).collect::<Vec<_>>() {
        return Err(file_err(
            output,
            format!("the parts hold stances {indices:?}, not each of 0..{stance_count} once"),
        ));
    }
    // Stable: within a stance group the shard's own order, which is the writer's.
    messages.sort_by_key(|m| m.log_time / 1_000_000_000);
    let input_name = first.metadata.get("input").cloned().unwrap_or_default();
    let mut input_bytes = Vec::new();
    let mut robot = None;
    for ((attachment, _), data) in first.attachments.iter().zip(&first.attachment_data) {
        if *attachment == input_name {
            input_bytes.clone_from(data);
        } else {
            robot = Some((attachment.clone(), data.clone()));
        }
    }
    let gravity = first
        .metadata
        .get("gravity")
        .and_then(|g| g.parse().ok())
        .unwrap_or(geom::STANDARD_GRAVITY);
    let meta = Metadata {
        input_name,
        input_bytes,
        robot,
        gravity,
        shard: None,
        computation: first.metadata.get("computation").cloned(),
    };
    store::write_raw(&messages, &name, stance_count, &meta, output)
}

/// Stances computed together before their messages go to disk.
const BATCH: usize = 64;

/// What [`precompute_to_file`] computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Summary {
    /// Stances written.
    pub stances: usize,
    /// Polygons written.
    pub polygons: usize,
    /// Transitions written.
    pub transitions: usize,
}

/// [`precompute`] (or, with `shard = Some((K, N))`, only the stances k with k % N == K and the
/// transitions that start at them) streamed to an MCAP file
/// in batches of stances, so memory stays bounded however long the motion. The file is the same,
/// byte for byte, as [`write_records`] of the whole records; it is written to a temporary file and
/// renamed at the end, so an error leaves any existing `path` untouched.
/// Its metadata records what was computed ([`computation_key`]).
///
/// # Errors
/// As [`precompute`], and [`LibraryError::File`] for the output.
pub fn precompute_to_file(
    name: &str,
    stances: &[Stance],
    settings: &Settings,
    shard: Option<(usize, usize)>,
    meta: &Metadata,
    path: &std::path::Path,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Summary, LibraryError> {
    let mut meta = meta.clone();
    if meta.computation.is_none() {
        meta.computation = Some(computation_key(&meta, settings));
    }
    let meta = &meta;
    let (k, n) = shard.unwrap_or((0, 1));
    if n == 0 || k >= n {
        return Err(LibraryError::File {
            path: "--shard".into(),
            message: format!("{k}/{n}: need 0 <= K < N"),
        });
    }
    let mine: Vec<usize> = (0..stances.len()).filter(|i| i % n == k).collect();
    if mine.is_empty() {
        return Err(LibraryError::File {
            path: path.display().to_string(),
            message: "no stance to compute".into(),
        });
    }
    let with_transitions = settings.outputs.contains(&files::Output::Transitions);
    let total = mine.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let mut summary = Summary::default();
    store::stream_to_file(path, name, stances.len(), meta, &mut |sink| {
        for batch in mine.chunks(BATCH) {
            let entries: Vec<StanceEntry> = batch
                .par_iter()
                .map(|&i| {
                    let e = stance_entry(i, &stances[i], settings);
                    progress(
                        done.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1,
                        total,
                    );
                    e
                })
                .collect::<Result<_, LibraryError>>()?;
            // Transitions reuse the batch's polygons; only a successor outside the batch (the
            // next batch's first stance, or another shard's) is computed again.
            let transitions: Vec<Option<Transition>> = (0..batch.len())
                .into_par_iter()
                .map(|p| {
                    let i = batch[p];
                    if !with_transitions || i + 1 >= stances.len() {
                        return Ok(None);
                    }
                    if batch.get(p + 1) == Some(&(i + 1)) {
                        return transition_between(i, &entries[p].polygon, &entries[p + 1].polygon);
                    }
                    let next =
                        poly(i + 1, &stances[i + 1], &settings.polygon)?.ok_or_else(|| {
                            LibraryError::NoEquilibrium {
                                index: i + 1,
                                name: stances[i + 1].name.clone(),
                            }
                        })?;
                    transition_between(i, &entries[p].polygon, &next)
                })
                .collect::<Result<_, LibraryError>>()?;
            let parts: Vec<(usize, StanceEntry, Option<Transition>)> = batch
                .iter()
                .copied()
                .zip(entries)
                .zip(transitions)
                .map(|((i, e), t)| (i, e, t))
                .collect();
            let mut records = Records {
                name: name.to_owned(),
                stance_count: stances.len(),
                ..Default::default()
            };
            for (i, e, t) in &parts {
                records.add_stance(*i, e);
                if let Some(t) = t {
                    records
                        .morphs
                        .push(messages::morph_msg("transition", t.from, "", &t.morph));
                    summary.transitions += 1;
                }
            }
            records.canonicalize();
            summary.stances += records.stances.len();
            summary.polygons += records.polygons.len();
            sink(&records)?;
        }
        Ok(())
    })?;
    Ok(summary)
}

/// A digest (16 hex digits, FNV-1a 64) of what a library is computed from: the input file's and
/// the robot's bytes, gravity and every setting (precision, tolerances, solver, gammas, outputs).
/// Two shards with the same key come from one computation.
#[must_use]
pub fn computation_key(meta: &Metadata, settings: &Settings) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        // A separator, so that ("ab", "c") and ("a", "bc") differ.
        h ^= 0xff;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    };
    eat(&meta.input_bytes);
    if let Some((name, bytes)) = &meta.robot {
        eat(name.as_bytes());
        eat(bytes);
    }
    eat(format!("{}", meta.gravity).as_bytes());
    eat(format!("{settings:?}").as_bytes());
    format!("{h:016x}")
}

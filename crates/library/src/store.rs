//! The MCAP file of a stance library: JSON messages with JSON Schemas, zstd chunks, summary,
//! indexes and CRCs; written to a temporary file and renamed; byte-identical for the same input.
//!
//! Channels: `/stancekit/stances` (`stancekit.Stance`), `/stancekit/polygons`
//! (`stancekit.Polygon`: stance, without-contact and restricted polygons), `/stancekit/morphs`
//! (`stancekit.Morph`), `/stancekit/kappa_gamma` (`stancekit.KappaGamma`), and for Foxglove
//! `/view/polygons`, `/view/morph` and `/view/contact_patches` (each contact's points as filled
//! patches in 3D) (`foxglove.SceneUpdate`), `/view/contacts`
//! (`foxglove.PosesInFrame`), `/tf` (`foxglove.FrameTransforms`). Stance k is at k seconds (a
//! synthetic timeline, never the wall clock); each transition is animated over the next second.

use std::collections::BTreeMap;
use std::io::{BufWriter, Write};
use std::path::Path;

use serde::Serialize;

use crate::messages::{view_messages, KappaGammaMsg, MorphMsg, PolygonData, PolygonMsg, StanceMsg};
use crate::{Library, LibraryError, Records};

/// Foxglove's JSON Schemas the library's view channels use: (schema name, schema text).
pub const FOXGLOVE: [(&str, &str); 3] = [
    (
        "foxglove.SceneUpdate",
        include_str!("../schemas/foxglove.SceneUpdate.json"),
    ),
    (
        "foxglove.PosesInFrame",
        include_str!("../schemas/foxglove.PosesInFrame.json"),
    ),
    (
        "foxglove.FrameTransforms",
        include_str!("../schemas/foxglove.FrameTransforms.json"),
    ),
];

/// Format version of the library's messages.
pub(crate) const FORMAT_VERSION: &str = "1";

/// What the library's metadata record says, and what is attached.
#[derive(Debug, Clone, PartialEq)]
pub struct Metadata {
    /// Name of the input file (as given).
    pub input_name: String,
    /// The input file's bytes, attached unchanged.
    pub input_bytes: Vec<u8>,
    /// A robot URDF's name and bytes, attached unchanged.
    pub robot: Option<(String, Vec<u8>)>,
    /// Gravity (m/s²).
    pub gravity: f64,
    /// (K, N) when the file is the K-th of N shards.
    pub shard: Option<(usize, usize)>,
    /// What was computed ([`crate::computation_key`]: the input's and robot's bytes and every
    /// setting), recorded as `computation`; [`crate::precompute_to_file`] fills it when `None`.
    /// Shards of one computation share it, and `merge` joins only those.
    pub computation: Option<String>,
}

/// A JSON Schema for one of the project's own message types, derived from an example's fields:
/// an object requiring them all.
fn own_schema(title: &str, example: &serde_json::Value) -> String {
    let props: serde_json::Map<String, serde_json::Value> = example
        .as_object()
        .map(|o| {
            o.keys()
                .map(|k| (k.clone(), serde_json::json!({})))
                .collect()
        })
        .unwrap_or_default();
    let required: Vec<&String> = props.keys().collect();
    serde_json::json!({
        "title": title, "type": "object", "properties": props, "required": required,
        "$comment": "stancekit stance library, format version 1: see crates/library/src/messages.rs"
    })
    .to_string()
}

/// An atomic write's error as the library's: the file's own problem without its path (the error
/// names it), or the writing's.
fn atomic_err(path: &Path, e: files::AtomicWriteError<impl std::fmt::Display>) -> LibraryError {
    match e {
        files::AtomicWriteError::File(e) => io_err(path, e.detail()),
        files::AtomicWriteError::Write(e) => io_err(path, e),
    }
}

/// A failed write, naming a full disk as such.
fn write_err(path: &Path, e: &(dyn std::error::Error + 'static)) -> LibraryError {
    io_err(path, files::describe_write_error(e))
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> LibraryError {
    LibraryError::File {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// Writes `lib` to `path` atomically (a temporary file beside it, renamed when complete).
///
/// # Errors
/// [`LibraryError::File`] if the folder is not writable or a value cannot be written.
pub fn write(lib: &Library, meta: &Metadata, path: &Path) -> Result<(), LibraryError> {
    write_records(&Records::from_library(lib), meta, path)
}

/// Writes records (a whole library, or one shard when `meta.shard` is set) to `path` atomically.
///
/// # Errors
/// [`LibraryError::File`] if the folder is not writable or a value cannot be written.
pub fn write_records(lib: &Records, meta: &Metadata, path: &Path) -> Result<(), LibraryError> {
    files::write_atomic_with(path, |f| write_to(lib, meta, BufWriter::new(f)))
        .map_err(|e| atomic_err(path, e))?;
    Ok(())
}

struct Channels<W: Write + std::io::Seek> {
    writer: mcap::Writer<W>,
    ids: BTreeMap<&'static str, u16>,
    sequence: u32,
}

impl<W: Write + std::io::Seek> Channels<W> {
    fn channel(
        &mut self,
        topic: &'static str,
        schema: &str,
        schema_text: &str,
    ) -> Result<(), mcap::McapError> {
        let sid = self
            .writer
            .add_schema(schema, "jsonschema", schema_text.as_bytes())?;
        let cid = self
            .writer
            .add_channel(sid, topic, "json", &BTreeMap::new())?;
        self.ids.insert(topic, cid);
        Ok(())
    }

    /// A message already serialized (a shard's, being merged), with the next sequence number.
    fn put_raw(
        &mut self,
        topic: &str,
        log_time: u64,
        data: &[u8],
    ) -> Result<(), Box<dyn std::error::Error>> {
        let Some(&channel_id) = self.ids.get(topic) else {
            return Err(format!("a message on {topic}, which a library does not have").into());
        };
        self.sequence += 1;
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence: self.sequence,
            log_time,
            publish_time: log_time,
        };
        self.writer.write_to_known_channel(&header, data)?;
        Ok(())
    }

    fn put<T: Serialize>(
        &mut self,
        topic: &str,
        t: f64,
        msg: &T,
    ) -> Result<(), Box<dyn std::error::Error>> {
        let data = serde_json::to_vec(msg)?;
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let ns = (t * 1e9).round() as u64;
        self.sequence += 1;
        let header = mcap::records::MessageHeader {
            channel_id: self.ids[topic],
            sequence: self.sequence,
            log_time: ns,
            publish_time: ns,
        };
        self.writer.write_to_known_channel(&header, &data)?;
        Ok(())
    }
}

fn check_finite(v: &serde_json::Value) -> bool {
    match v {
        serde_json::Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
        serde_json::Value::Array(a) => a.iter().all(check_finite),
        serde_json::Value::Object(o) => o.values().all(check_finite),
        _ => true,
    }
}

/// An MCAP stance library being written, one stance group at a time, so a long motion streams
/// to disk instead of being held in memory. Each group holds stance k's messages at time k, the
/// transition k → k + 1 and its animation over [k, k + 1).
pub(crate) struct StreamWriter<W: Write + std::io::Seek> {
    ch: Channels<W>,
}

impl<W: Write + std::io::Seek> StreamWriter<W> {
    pub(crate) fn new(
        w: W,
        name: &str,
        stance_count: usize,
        meta: &Metadata,
    ) -> Result<Self, Box<dyn std::error::Error>> {
        let options = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .profile("")
            .library(format!("stancekit {}", env!("CARGO_PKG_VERSION")));
        let mut ch = Channels {
            writer: options.create(w)?,
            ids: BTreeMap::new(),
            sequence: 0,
        };
        // Schemas of the project's types list their fields.
        let stance_example = serde_json::to_value(StanceMsg {
            index: 0,
            stance: files::StanceFile {
                name: String::new(),
                mass: 0.0,
                gravity: None,
                contacts: vec![],
                com_bounds: vec![],
            },
        })?;
        let polygon_example = serde_json::to_value(PolygonMsg {
            stance: 0,
            kind: String::new(),
            contact: String::new(),
            gamma: 0.0,
            polygon: PolygonData {
                vertices: vec![],
                outer_vertices: vec![],
                area: 0.0,
                outer_area: 0.0,
                solves: 0,
                converged: false,
            },
        })?;
        let morph_example = serde_json::to_value(MorphMsg {
            kind: String::new(),
            stance: 0,
            contact: String::new(),
            start_points: vec![],
            target_points: vec![],
            pairs: vec![],
            cost: 0.0,
        })?;
        let kg_example = serde_json::to_value(KappaGammaMsg {
            stance: 0,
            contact: String::new(),
            gammas: vec![],
            kappas: vec![],
            areas: vec![],
        })?;
        ch.channel(
            "/stancekit/stances",
            "stancekit.Stance",
            &own_schema("stancekit.Stance", &stance_example),
        )?;
        ch.channel(
            "/stancekit/polygons",
            "stancekit.Polygon",
            &own_schema("stancekit.Polygon", &polygon_example),
        )?;
        ch.channel(
            "/stancekit/morphs",
            "stancekit.Morph",
            &own_schema("stancekit.Morph", &morph_example),
        )?;
        ch.channel(
            "/stancekit/kappa_gamma",
            "stancekit.KappaGamma",
            &own_schema("stancekit.KappaGamma", &kg_example),
        )?;
        ch.channel("/view/polygons", FOXGLOVE[0].0, FOXGLOVE[0].1)?;
        ch.channel("/view/morph", FOXGLOVE[0].0, FOXGLOVE[0].1)?;
        ch.channel("/view/contacts", FOXGLOVE[1].0, FOXGLOVE[1].1)?;
        ch.channel("/view/contact_patches", FOXGLOVE[0].0, FOXGLOVE[0].1)?;
        ch.channel("/tf", FOXGLOVE[2].0, FOXGLOVE[2].1)?;
        let mut data: BTreeMap<String, String> = BTreeMap::new();
        data.insert("format_version".into(), FORMAT_VERSION.into());
        data.insert("generator".into(), "stancekit".into());
        data.insert("generator_version".into(), env!("CARGO_PKG_VERSION").into());
        data.insert("units".into(), "SI: m, kg, N, s; areas m^2".into());
        data.insert("frame".into(), "world, z up, gravity along -z".into());
        data.insert("gravity".into(), format!("{}", meta.gravity));
        data.insert("input".into(), meta.input_name.clone());
        data.insert("motion".into(), name.to_owned());
        data.insert("stances".into(), stance_count.to_string());
        if let Some((k, n)) = meta.shard {
            data.insert("shard".into(), format!("{k}/{n}"));
        }
        if let Some(c) = &meta.computation {
            data.insert("computation".into(), c.clone());
        }
        ch.writer.write_metadata(&mcap::records::Metadata {
            name: "stancekit".into(),
            metadata: data,
        })?;
        Ok(Self { ch })
    }

    /// Writes the groups of every stance in `r` (records sorted as [`Records`] keeps them).
    pub(crate) fn write_groups(&mut self, r: &Records) -> Result<(), Box<dyn std::error::Error>> {
        let ch = &mut self.ch;
        for s in &r.stances {
            #[allow(clippy::cast_precision_loss)]
            let t = s.index as f64;
            ch.put::<StanceMsg>("/stancekit/stances", t, s)?;
            for p in r.polygons.iter().filter(|p| p.stance == s.index) {
                if !check_finite(&serde_json::to_value(p)?) {
                    return Err(
                        format!("stance {}: a polygon has a non-finite value", s.index).into(),
                    );
                }
                ch.put::<PolygonMsg>("/stancekit/polygons", t, p)?;
            }
            for m in r.morphs.iter().filter(|m| m.stance == s.index) {
                let tm = if m.kind == "transition" { t + 0.5 } else { t };
                ch.put::<MorphMsg>("/stancekit/morphs", tm, m)?;
            }
            for kg in r.kappa_gamma.iter().filter(|k| k.stance == s.index) {
                ch.put::<KappaGammaMsg>("/stancekit/kappa_gamma", t, kg)?;
            }
            for (tv, topic, v) in view_messages(r, s.index) {
                ch.put(topic, tv, &v)?;
            }
        }
        Ok(())
    }

    pub(crate) fn finish(mut self, meta: &Metadata) -> Result<(), Box<dyn std::error::Error>> {
        self.ch.writer.attach(&mcap::Attachment {
            log_time: 0,
            create_time: 0,
            name: meta.input_name.clone(),
            media_type: if std::path::Path::new(&meta.input_name)
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("json"))
            {
                "application/json".into()
            } else {
                "application/toml".into()
            },
            data: std::borrow::Cow::Borrowed(&meta.input_bytes),
        })?;
        if let Some((name, bytes)) = &meta.robot {
            self.ch.writer.attach(&mcap::Attachment {
                log_time: 0,
                create_time: 0,
                name: name.clone(),
                media_type: "application/xml".into(),
                data: std::borrow::Cow::Borrowed(bytes),
            })?;
        }
        self.ch.writer.finish()?;
        Ok(())
    }
}

fn write_to<W: Write + std::io::Seek>(
    lib: &Records,
    meta: &Metadata,
    w: W,
) -> Result<(), Box<dyn std::error::Error>> {
    if lib.stances.is_empty() {
        return Err("an empty library".into());
    }
    let mut sw = StreamWriter::new(w, &lib.name, lib.stance_count, meta)?;
    sw.write_groups(lib)?;
    sw.finish(meta)
}

/// The sink a streaming body hands each stance group to.
pub(crate) type GroupSink<'a> = dyn FnMut(&Records) -> Result<(), LibraryError> + 'a;

/// Writes `path` atomically from a closure that streams stance groups into the writer.
pub(crate) fn stream_to_file(
    path: &Path,
    name: &str,
    stance_count: usize,
    meta: &Metadata,
    body: &mut dyn FnMut(&mut GroupSink<'_>) -> Result<(), LibraryError>,
) -> Result<(), LibraryError> {
    files::write_atomic_with(path, |f| {
        let mut sw = StreamWriter::new(BufWriter::new(f), name, stance_count, meta)
            .map_err(|e| write_err(path, e.as_ref()))?;
        body(&mut |r: &Records| sw.write_groups(r).map_err(|e| write_err(path, e.as_ref())))?;
        sw.finish(meta).map_err(|e| write_err(path, e.as_ref()))
    })
    .map_err(|e| match e {
        files::AtomicWriteError::File(e) => io_err(path, e.detail()),
        files::AtomicWriteError::Write(e) => e,
    })?;
    Ok(())
}

/// What a library file holds, as read back.
#[derive(Debug, Clone, Default)]
pub struct Contents {
    /// The metadata record.
    pub metadata: BTreeMap<String, String>,
    /// Stances.
    pub stances: Vec<StanceMsg>,
    /// Polygons of every kind.
    pub polygons: Vec<PolygonMsg>,
    /// Removal and transition morphs.
    pub morphs: Vec<MorphMsg>,
    /// κ-γ tables.
    pub kappa_gamma: Vec<KappaGammaMsg>,
    /// Messages per topic.
    pub counts: BTreeMap<String, usize>,
    /// Attachment names and sizes (bytes).
    pub attachments: Vec<(String, usize)>,
    /// Attachment bytes, in the order of `attachments`.
    pub attachment_data: Vec<Vec<u8>>,
    /// File size (bytes).
    pub size: usize,
}

/// Largest uncompressed size a chunk may claim: 1 GiB, and at most 1000 times its compressed
/// size (plus 1 MiB); zstd on this project's messages compresses 3 to 10 times.
const MAX_CHUNK_BYTES: u64 = 1 << 30;
const MAX_CHUNK_RATIO: u64 = 1000;

/// Walks the file's records by their length fields before any reader trusts them: each record
/// fits in what is left of the file, each chunk's claimed uncompressed size is plausible, and the
/// file ends with the footer and the magic. A damaged size would otherwise ask a reader for an
/// allocation of any size (an abort, not an error) before a CRC is checked.
fn check_records(bytes: &[u8]) -> Result<(), String> {
    const MAGIC: &[u8] = b"\x89MCAP0\r\n";
    let u64_at = |at: usize| -> Option<u64> {
        bytes
            .get(at..at + 8)
            .map(|b| u64::from_le_bytes(b.try_into().unwrap_or([0; 8])))
    };
    if bytes.len() < 2 * MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err("not an MCAP file (no magic at its start)".into());
    }
    let mut at = MAGIC.len();
    loop {
        let (Some(&op), Some(n)) = (bytes.get(at), u64_at(at + 1)) else {
            return Err(format!("truncated at byte {at}: no footer"));
        };
        let body = at + 9;
        let left = (bytes.len() - body.min(bytes.len())) as u64;
        if n > left {
            return Err(format!(
                "corrupted: the record at byte {at} (opcode {op:#04x}) claims {n} bytes, {left} remain"
            ));
        }
        #[allow(clippy::cast_possible_truncation)] // n <= left, a usize
        let n = n as usize;
        if op == 0x06 {
            check_chunk(&bytes[body..body + n], at)?;
        }
        if op == 0x0f {
            // Data end: the CRC of everything before it (records outside chunks too: the
            // metadata, schemas, channels), when the writer gave one.
            let crc = bytes
                .get(body..body + 4)
                .map_or(0, |b| u32::from_le_bytes(b.try_into().unwrap_or([0; 4])));
            if crc != 0 && crc32fast::hash(&bytes[..at]) != crc {
                return Err("corrupted: the data section's CRC does not match".into());
            }
        }
        at = body + n;
        if op == 0x02 {
            break;
        }
    }
    if bytes.get(at..) != Some(MAGIC) {
        return Err(format!(
            "corrupted: no end magic after the footer at byte {at}"
        ));
    }
    Ok(())
}

/// A chunk record's body (start, end, uncompressed size, CRC, compression as u32 length and
/// text, compressed size, records): a plausible claimed size, records that decompress to it,
/// and their CRC. The streaming readers check a CRC only after parsing the records, which a
/// damaged length inside would already have misled.
fn check_chunk(body: &[u8], at: usize) -> Result<(), String> {
    let bad = |what: &str| format!("corrupted: the chunk at byte {at}: {what}");
    let u64_at = |k: usize| {
        body.get(k..k + 8)
            .map(|b| u64::from_le_bytes(b.try_into().unwrap_or([0; 8])))
    };
    let uncompressed = u64_at(16).ok_or_else(|| bad("too short"))?;
    let crc = body
        .get(24..28)
        .map(|b| u32::from_le_bytes(b.try_into().unwrap_or([0; 4])))
        .ok_or_else(|| bad("too short"))?;
    let name_len = body
        .get(28..32)
        .map(|b| u32::from_le_bytes(b.try_into().unwrap_or([0; 4])) as usize)
        .ok_or_else(|| bad("too short"))?;
    let name = body
        .get(32..32 + name_len)
        .ok_or_else(|| bad("its compression name runs past its end"))?;
    let compressed = u64_at(32 + name_len).ok_or_else(|| bad("too short"))?;
    let data = body
        .get(40 + name_len..)
        .filter(|d| d.len() as u64 == compressed)
        .ok_or_else(|| bad("its compressed size does not match its length"))?;
    let bound = MAX_CHUNK_RATIO
        .saturating_mul(compressed)
        .saturating_add(1 << 20)
        .min(MAX_CHUNK_BYTES);
    if uncompressed > bound {
        return Err(bad(&format!(
            "{compressed} bytes claim {uncompressed} bytes uncompressed"
        )));
    }
    #[allow(clippy::cast_possible_truncation)] // bounded by MAX_CHUNK_BYTES
    let records: std::borrow::Cow<'_, [u8]> = match name {
        b"" => std::borrow::Cow::Borrowed(data),
        b"zstd" => std::borrow::Cow::Owned(
            zstd::bulk::decompress(data, uncompressed as usize)
                .map_err(|e| bad(&format!("zstd: {e}")))?,
        ),
        other => {
            return Err(bad(&format!(
                "compression {:?} is not this project's",
                String::from_utf8_lossy(other)
            )))
        }
    };
    if records.len() as u64 != uncompressed {
        return Err(bad("its records' size differs from the size it claims"));
    }
    if crc != 0 && crc32fast::hash(&records) != crc {
        return Err(bad("CRC mismatch"));
    }
    Ok(())
}

/// Reads a stance library back, checking its records' sizes and its chunk CRCs.
///
/// # Errors
/// [`LibraryError::File`] for an unreadable, truncated or corrupted file, or a message that is
/// not what its channel says.
pub fn read(path: &Path) -> Result<Contents, LibraryError> {
    let bytes = std::fs::read(path).map_err(|e| io_err(path, e))?;
    read_from(&bytes, path)
}

/// [`read`] of a library's bytes; `path` names it in errors.
///
/// # Errors
/// As [`read`].
pub fn read_from(bytes: &[u8], path: &Path) -> Result<Contents, LibraryError> {
    read_with(bytes, path, None)
}

/// One message as a library stores it: its channel's topic, log time (ns) and payload.
#[derive(Debug, Clone)]
pub(crate) struct RawMessage {
    pub(crate) topic: String,
    pub(crate) log_time: u64,
    pub(crate) data: Vec<u8>,
}

/// A library file checked as [`read`] checks it, with its messages as stored instead of parsed
/// (the contents hold the metadata, attachments and counts only).
pub(crate) fn read_raw(path: &Path) -> Result<(Contents, Vec<RawMessage>), LibraryError> {
    let bytes = std::fs::read(path).map_err(|e| io_err(path, e))?;
    let mut raw = Vec::new();
    let c = read_with(&bytes, path, Some(&mut raw))?;
    Ok((c, raw))
}

/// Writes `messages` (stance groups in order) as the library of `name` at `path`, atomically,
/// exactly as [`write_records`] writes the records they came from.
pub(crate) fn write_raw(
    messages: &[RawMessage],
    name: &str,
    stance_count: usize,
    meta: &Metadata,
    path: &Path,
) -> Result<(), LibraryError> {
    files::write_atomic_with(path, |f| {
        let mut sw = StreamWriter::new(BufWriter::new(f), name, stance_count, meta)
            .map_err(|e| write_err(path, e.as_ref()))?;
        for m in messages {
            sw.ch
                .put_raw(&m.topic, m.log_time, &m.data)
                .map_err(|e| write_err(path, e.as_ref()))?;
        }
        sw.finish(meta).map_err(|e| write_err(path, e.as_ref()))
    })
    .map_err(|e| match e {
        files::AtomicWriteError::File(e) => io_err(path, e.detail()),
        files::AtomicWriteError::Write(e) => e,
    })
}

fn read_with(
    bytes: &[u8],
    path: &Path,
    mut raw: Option<&mut Vec<RawMessage>>,
) -> Result<Contents, LibraryError> {
    let bytes = bytes.to_vec();
    let mut c = Contents {
        size: bytes.len(),
        ..Default::default()
    };
    check_records(&bytes).map_err(|e| io_err(path, e))?;
    let summary = mcap::Summary::read(&bytes)
        .map_err(|e| io_err(path, format!("not a valid MCAP file: {e}")))?;
    if summary.is_none() {
        return Err(io_err(
            path,
            "no summary section: truncated or not written by stancekit",
        ));
    }
    // Records whole first (chunks are not decompressed here): metadata and attachments.
    for rec in mcap::read::LinearReader::new(&bytes).map_err(|e| io_err(path, e))? {
        match rec.map_err(|e| io_err(path, format!("corrupted: {e}")))? {
            mcap::records::Record::Metadata(md) if md.name == "stancekit" => {
                c.metadata = md.metadata;
            }
            mcap::records::Record::Attachment { header, data, .. } => {
                c.attachments.push((header.name, data.len()));
                c.attachment_data.push(data.into_owned());
            }
            _ => {}
        }
    }
    let options = mcap::read::Options::ValidateChunkCrcs.into();
    for m in mcap::MessageStream::new_with_options(&bytes, options)
        .map_err(|e| io_err(path, format!("not a valid MCAP file: {e}")))?
    {
        let m = m.map_err(|e| io_err(path, format!("corrupted: {e}")))?;
        let topic = m.channel.topic.clone();
        *c.counts.entry(topic.clone()).or_default() += 1;
        if let Some(raw) = raw.as_deref_mut() {
            raw.push(RawMessage {
                topic,
                log_time: m.log_time,
                data: m.data.into_owned(),
            });
            continue;
        }
        let bad =
            |e: serde_json::Error| io_err(path, format!("message {} on {topic}: {e}", m.sequence));
        match topic.as_str() {
            "/stancekit/stances" => c
                .stances
                .push(serde_json::from_slice(&m.data).map_err(bad)?),
            "/stancekit/polygons" => c
                .polygons
                .push(serde_json::from_slice(&m.data).map_err(bad)?),
            "/stancekit/morphs" => c.morphs.push(serde_json::from_slice(&m.data).map_err(bad)?),
            "/stancekit/kappa_gamma" => c
                .kappa_gamma
                .push(serde_json::from_slice(&m.data).map_err(bad)?),
            _ => {}
        }
    }
    if c.metadata.get("generator").map(String::as_str) != Some("stancekit") {
        return Err(io_err(
            path,
            "no stancekit metadata record: not a stance library",
        ));
    }
    if let Some(kind) = c.metadata.get("kind") {
        // A simulation log (`stancekit simulate`) carries the same metadata record.
        return Err(io_err(
            path,
            format!(
                "a {kind} log, not a stance library (open it in Foxglove with docs/foxglove-layout.json)"
            ),
        ));
    }
    if !c.metadata.contains_key("motion") {
        return Err(io_err(
            path,
            "no motion in its metadata: not a stance library",
        ));
    }
    Ok(c)
}

impl Contents {
    /// The message-level records, for [`crate::merge`].
    #[must_use]
    pub fn records(&self) -> Records {
        Records {
            name: self.metadata.get("motion").cloned().unwrap_or_default(),
            stance_count: self
                .metadata
                .get("stances")
                .and_then(|s| s.parse().ok())
                .unwrap_or(0),
            stances: self.stances.clone(),
            polygons: self.polygons.clone(),
            morphs: self.morphs.clone(),
            kappa_gamma: self.kappa_gamma.clone(),
        }
    }
}

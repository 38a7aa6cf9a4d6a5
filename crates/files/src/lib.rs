#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod exact;
mod locate;
mod motion_file;
mod stance_file;

use std::path::{Path, PathBuf};

pub use motion_file::{Motion, MotionFile, MotionSettings, MotionStanceFile, Output};
pub use stance_file::{ComBoundFile, ContactFile, StanceFile};

/// File formats stancekit reads and writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// TOML (`.toml`).
    Toml,
    /// JSON (`.json`).
    Json,
}

impl Format {
    /// The format named by a path's extension.
    ///
    /// # Errors
    /// [`FileError::UnknownFormat`] for any extension but `.toml` and `.json`.
    pub fn from_path(path: &Path) -> Result<Self, FileError> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("toml") => Ok(Format::Toml),
            Some("json") => Ok(Format::Json),
            _ => Err(FileError::UnknownFormat {
                path: path.to_owned(),
            }),
        }
    }
}

/// Errors reading a stance file. Each names the file, the line where the format gives one, the
/// field path (`contacts[1].friction`) and what was wrong. The cause is part of each message (and
/// not also reported as an error source, which would print it twice in a cause chain).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FileError {
    /// The file could not be read or written.
    #[error("{}: {error}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        error: std::io::Error,
    },
    /// The extension is neither `.toml` nor `.json`.
    #[error("{}: unknown file format (expected a .toml or .json extension)", path.display())]
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
    /// The text is not valid TOML/JSON, or does not have the stance file's structure.
    #[error("{}{}: {}{message}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default(), field_prefix(field))]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line, where the format gives one.
        line: Option<usize>,
        /// Field path, empty at the top level.
        field: String,
        /// What was wrong.
        message: String,
    },
    /// An output path that must not be written: an input of the same run, or something other
    /// than a regular file (a symbolic link, a folder, a device).
    #[error("{}: {message}", path.display())]
    Output {
        /// The output path.
        path: PathBuf,
        /// Why it is refused.
        message: String,
    },
    /// The structure is right but a value is not (a negative friction, a zero normal, NaN, ...).
    #[error("{}{}: {error}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// 1-based line of the offending field, where the format gives one.
        line: Option<usize>,
        /// The field and the problem.
        error: geom::StanceError,
    },
}

fn field_prefix(field: &str) -> String {
    if field.is_empty() || field == "." {
        String::new()
    } else {
        format!("{field}: ")
    }
}

/// 1-based line of a byte offset.
#[allow(clippy::naive_bytecount)] // once per error message: not worth a dependency
pub(crate) fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|b| **b == b'\n')
        .count()
        + 1
}

/// Reads and validates a stance file (TOML or JSON, by extension).
///
/// # Errors
/// [`FileError`] naming the file, line, field and problem.
pub fn read_stance(path: &Path) -> Result<geom::Stance, FileError> {
    let text = read_text(path)?;
    parse_stance(&text, Format::from_path(path)?, path)
}

/// Parses and validates a stance from text; `path` is only used in error messages.
///
/// # Errors
/// [`FileError::Parse`] or [`FileError::Invalid`].
pub fn parse_stance(text: &str, format: Format, path: &Path) -> Result<geom::Stance, FileError> {
    let file: StanceFile = parse(text, format, path)?;
    file.into_stance().map_err(|error| {
        let line = match format {
            Format::Toml => locate::toml_line(text, &error.field),
            Format::Json => None,
        };
        FileError::Invalid {
            path: path.to_owned(),
            line,
            error,
        }
    })
}

/// Reads and validates a motion file (TOML or JSON, by extension).
///
/// # Errors
/// [`FileError`] naming the file, line, field and problem.
pub fn read_motion(path: &Path) -> Result<Motion, FileError> {
    let text = read_text(path)?;
    parse_motion(&text, Format::from_path(path)?, path)
}

/// Parses and validates a motion from text; `path` is only used in error messages.
///
/// # Errors
/// [`FileError::Parse`] or [`FileError::Invalid`].
pub fn parse_motion(text: &str, format: Format, path: &Path) -> Result<Motion, FileError> {
    let file: MotionFile = parse(text, format, path)?;
    file.into_motion().map_err(|error| {
        let line = match format {
            Format::Toml => locate::toml_line(text, &error.field),
            Format::Json => None,
        };
        FileError::Invalid {
            path: path.to_owned(),
            line,
            error,
        }
    })
}

/// 1-based line where field `path` (`phases[2].duration`) is written in TOML `text`, if it parses:
/// for errors of other stancekit files that name a field.
#[must_use]
pub fn toml_field_line(text: &str, path: &str) -> Option<usize> {
    locate::toml_line(text, path)
}

/// Deserializes any stancekit file structure, with the field path of the first error.
///
/// # Errors
/// [`FileError::Parse`].
pub fn parse<T: serde::de::DeserializeOwned>(
    text: &str,
    format: Format,
    path: &Path,
) -> Result<T, FileError> {
    let parse_err = |line: Option<usize>, field: String, message: String| FileError::Parse {
        path: path.to_owned(),
        line,
        field,
        message,
    };
    match format {
        Format::Toml => {
            let de = toml::Deserializer::parse(text).map_err(|e| {
                parse_err(
                    e.span().map(|s| line_of(text, s.start)),
                    String::new(),
                    e.message().trim().to_owned(),
                )
            })?;
            serde_path_to_error::deserialize(de).map_err(|e| {
                let field = e.path().to_string();
                let inner = e.into_inner();
                parse_err(
                    inner.span().map(|s| line_of(text, s.start)),
                    field,
                    inner.message().trim().to_owned(),
                )
            })
        }
        Format::Json => {
            let mut de = serde_json::Deserializer::from_str(text);
            // serde_json appends " at line L column C": the line is reported separately.
            let message = |e: &serde_json::Error| {
                let msg = e.to_string();
                msg.split(" at line ").next().unwrap_or(&msg).to_owned()
            };
            let value = serde_path_to_error::deserialize(&mut de).map_err(|e| {
                let field = e.path().to_string();
                let inner = e.into_inner();
                let line = (inner.line() > 0).then_some(inner.line());
                parse_err(line, field, message(&inner))
            })?;
            // One document: anything after it but white space (a second document) is refused.
            de.end().map_err(|e| {
                parse_err(
                    (e.line() > 0).then_some(e.line()),
                    String::new(),
                    format!("{} after the document", message(&e)),
                )
            })?;
            Ok(value)
        }
    }
}

/// Serializes a stance in the stance-file structure.
///
/// # Errors
/// [`FileError::Parse`] if the stance holds a value the format cannot write (NaN in JSON).
pub fn to_string(stance: &geom::Stance, format: Format) -> Result<String, FileError> {
    let file = StanceFile::from(stance);
    let err = |message: String| FileError::Parse {
        path: PathBuf::from("<memory>"),
        line: None,
        field: String::new(),
        message,
    };
    match format {
        Format::Toml => toml::to_string_pretty(&file).map_err(|e| err(e.to_string())),
        Format::Json => serde_json::to_string_pretty(&file).map_err(|e| err(e.to_string())),
    }
}

/// Temporary files of outputs being written by this process (see [`temp_file`]).
static TEMPS: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// A temporary file for the output `target`, in `dir`: named `.<target name>.<pid>.<random>`,
/// so that the next run cleans it up after a kill ([`clean_stale_temps`]), and registered, so
/// that a signal handler removes it ([`remove_temps`]). Drop it or [`persist`] it.
///
/// # Errors
/// The OS error of creating it.
pub fn temp_file(dir: &Path, target: &Path) -> std::io::Result<tempfile::NamedTempFile> {
    let name = target
        .file_name()
        .map_or_else(|| "output".into(), |n| n.to_string_lossy().into_owned());
    let tmp = tempfile::Builder::new()
        .prefix(&format!(".{name}.{}.", std::process::id()))
        .suffix(".tmp")
        .tempfile_in(dir)?;
    if let Ok(mut t) = TEMPS.lock() {
        t.push(tmp.path().to_owned());
    }
    Ok(tmp)
}

/// Renames a [`temp_file`] onto `target` and forgets it.
///
/// # Errors
/// The rename's error (the temporary file is then removed).
pub fn persist(tmp: tempfile::NamedTempFile, target: &Path) -> std::io::Result<()> {
    let path = tmp.path().to_owned();
    let result = tmp.persist(target).map(|_| ()).map_err(|e| e.error);
    if let Ok(mut t) = TEMPS.lock() {
        t.retain(|p| p != &path);
    }
    result
}

/// Removes every registered temporary file (for a signal handler before it exits).
pub fn remove_temps() {
    if let Ok(t) = TEMPS.lock() {
        for p in t.iter() {
            let _ = std::fs::remove_file(p);
        }
    }
}

/// Removes temporary files for `target` left in its folder by runs that were killed (their
/// process no longer exists; Linux's /proc tells). Other runs' live temporaries stay.
pub fn clean_stale_temps(target: &Path) {
    let dir = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
        _ => PathBuf::from("."),
    };
    let Some(name) = target.file_name().map(|n| n.to_string_lossy().into_owned()) else {
        return;
    };
    let prefix = format!(".{name}.");
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return;
    };
    for e in entries.flatten() {
        let file = e.file_name().to_string_lossy().into_owned();
        let Some(rest) = file.strip_prefix(&prefix) else {
            continue;
        };
        if Path::new(&file).extension().is_none_or(|x| x != "tmp") {
            continue;
        }
        let Some(pid) = rest.split('.').next().and_then(|p| p.parse::<u32>().ok()) else {
            continue;
        };
        if pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// Largest input file (bytes) read: stance, motion, polygon and scenario files are kilobytes, a
/// URDF a few megabytes; beyond this a file is refused before it is read.
pub const MAX_INPUT_BYTES: u64 = 32 << 20;

/// The bytes of an input file of at most [`MAX_INPUT_BYTES`].
///
/// # Errors
/// [`FileError::Io`] if it cannot be read, [`FileError::Parse`] if it is larger.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>, FileError> {
    use std::io::Read;
    let io = |error| FileError::Io {
        path: path.to_owned(),
        error,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let mut bytes = Vec::new();
    file.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(FileError::Parse {
            path: path.to_owned(),
            line: None,
            field: String::new(),
            message: format!(
                "larger than {} MB: not an input of this tool",
                MAX_INPUT_BYTES >> 20
            ),
        });
    }
    Ok(bytes)
}

/// The text of an input file of at most [`MAX_INPUT_BYTES`].
///
/// # Errors
/// As [`read_bytes`], and [`FileError::Parse`] for text that is not UTF-8.
pub fn read_text(path: &Path) -> Result<String, FileError> {
    String::from_utf8(read_bytes(path)?).map_err(|e| FileError::Parse {
        path: path.to_owned(),
        line: None,
        field: String::new(),
        message: format!("not UTF-8 text ({e})"),
    })
}

/// Whether `path` may be replaced by a new file: it does not exist, or it is a regular file. A
/// symbolic link, a folder, a device, a pipe or a socket is refused (renaming over it would
/// replace it, not write into what it names).
///
/// # Errors
/// [`FileError::Output`] naming what is there.
pub fn check_replaceable(path: &Path) -> Result<(), FileError> {
    let refuse = |what: &str| FileError::Output {
        path: path.to_owned(),
        message: format!("is {what}, not a regular file: refusing to replace it"),
    };
    match std::fs::symlink_metadata(path) {
        Err(_) => Ok(()),
        Ok(m) => {
            let t = m.file_type();
            if t.is_file() {
                Ok(())
            } else if t.is_symlink() {
                Err(refuse("a symbolic link"))
            } else if t.is_dir() {
                Err(refuse("a folder"))
            } else {
                Err(refuse("a device, pipe or socket"))
            }
        }
    }
}

/// Whether two paths name the same existing file (the same device and inode on Unix; the same
/// canonical path elsewhere).
fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (std::fs::metadata(a), std::fs::metadata(b)) {
            (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        match (a.canonicalize(), b.canonicalize()) {
            (Ok(x), Ok(y)) => x == y,
            _ => false,
        }
    }
}

/// Checks an output path before a run: replaceable ([`check_replaceable`]), not the same file as
/// any of `inputs` (an output over its own input would destroy it), and not another output of the
/// same run in `others`; creates its folder when missing. Call it before the work, so a bad
/// output fails at once.
///
/// # Errors
/// [`FileError::Output`], or [`FileError::Io`] when the folder cannot be created.
pub fn prepare_output(output: &Path, inputs: &[&Path], others: &[&Path]) -> Result<(), FileError> {
    check_replaceable(output)?;
    for input in inputs {
        if same_file(output, input) {
            return Err(FileError::Output {
                path: output.to_owned(),
                message: format!(
                    "is the input {}: refusing to overwrite it (choose another output)",
                    input.display()
                ),
            });
        }
    }
    for other in others {
        if output == *other || same_file(output, other) {
            return Err(FileError::Output {
                path: output.to_owned(),
                message: format!("is also the run's other output {}", other.display()),
            });
        }
    }
    if let Some(dir) = output.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|error| FileError::Io {
            path: dir.to_owned(),
            error,
        })?;
    }
    Ok(())
}

/// Why [`write_atomic_with`] failed: the output's checks or I/O ([`FileError`]), or the caller's
/// writing (its own error).
#[derive(Debug)]
pub enum AtomicWriteError<E> {
    /// The output path was refused, or creating, syncing or renaming the file failed.
    File(FileError),
    /// The caller's `write` failed.
    Write(E),
}

impl FileError {
    /// The message without the leading path (for callers whose own error names the file).
    #[must_use]
    pub fn detail(&self) -> String {
        let text = self.to_string();
        let path = match self {
            FileError::Io { path, .. }
            | FileError::UnknownFormat { path }
            | FileError::Parse { path, .. }
            | FileError::Output { path, .. }
            | FileError::Invalid { path, .. } => path,
        };
        text.strip_prefix(&format!("{}: ", path.display()))
            .map_or(text.clone(), str::to_owned)
    }
}

/// Writes `path` atomically through `write`: the output must be replaceable
/// ([`check_replaceable`]); temporaries of killed runs for it are removed
/// ([`clean_stale_temps`]); `write` fills a registered temporary file in the same folder
/// ([`temp_file`]), which is then made an ordinary file (0644, less the umask being out of reach
/// here), synced and renamed over `path`, so a reader never sees a half-written file and an error
/// leaves any existing `path` untouched.
///
/// # Errors
/// [`AtomicWriteError::File`] or the caller's [`AtomicWriteError::Write`].
pub fn write_atomic_with<E>(
    path: &Path,
    write: impl FnOnce(&std::fs::File) -> Result<(), E>,
) -> Result<(), AtomicWriteError<E>> {
    let io = |error| {
        AtomicWriteError::File(FileError::Io {
            path: path.to_owned(),
            error,
        })
    };
    check_replaceable(path).map_err(AtomicWriteError::File)?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
        _ => PathBuf::from("."),
    };
    clean_stale_temps(path);
    let tmp = temp_file(&dir, path).map_err(io)?;
    write(tmp.as_file()).map_err(AtomicWriteError::Write)?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        tmp.as_file()
            .set_permissions(std::fs::Permissions::from_mode(0o644))
            .map_err(io)?;
    }
    tmp.as_file().sync_all().map_err(io)?;
    persist(tmp, path).map_err(io)
}

/// A write error's message, saying so plainly when the cause is a full disk or an exhausted
/// quota (writers such as MCAP's report those as "I/O error from writing, or reading a
/// compression stream"): the error's own text with the first operating-system cause found in its
/// source chain.
#[must_use]
pub fn describe_write_error(e: &(dyn std::error::Error + 'static)) -> String {
    let mut cause: Option<&(dyn std::error::Error + 'static)> = Some(e);
    while let Some(c) = cause {
        if let Some(io) = c.downcast_ref::<std::io::Error>() {
            let full =
                io.kind() == std::io::ErrorKind::StorageFull || io.raw_os_error() == Some(28);
            let quota =
                io.kind() == std::io::ErrorKind::QuotaExceeded || io.raw_os_error() == Some(122);
            if full {
                return format!("the disk is full ({io})");
            }
            if quota {
                return format!("the disk quota is exhausted ({io})");
            }
            if c.source().is_none() && !std::ptr::eq(c, e) {
                return format!("{e}: {io}");
            }
        }
        cause = c.source();
    }
    e.to_string()
}

/// Writes `contents` to `path` atomically ([`write_atomic_with`]).
///
/// # Errors
/// [`FileError::Io`], [`FileError::Output`].
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), FileError> {
    use std::io::Write;
    write_atomic_with(path, |mut f| f.write_all(contents)).map_err(|e| match e {
        AtomicWriteError::File(e) => e,
        AtomicWriteError::Write(error) => FileError::Io {
            path: path.to_owned(),
            error,
        },
    })
}

/// The part of a `stancekit polygon --format json` file that other commands read: its vertices
/// (m, world xy, counter-clockwise). Other fields are ignored.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
pub struct PolygonFile {
    /// Vertices (m).
    #[serde(deserialize_with = "crate::exact::vec")]
    pub vertices: Vec<[f64; 2]>,
}

/// Reads the vertices of a polygon JSON file.
///
/// # Errors
/// [`FileError`] naming the file, line and field.
pub fn read_polygon_vertices(path: &Path) -> Result<Vec<geom::Point2<f64>>, FileError> {
    let text = read_text(path)?;
    let file: PolygonFile = parse(&text, Format::from_path(path)?, path)?;
    Ok(file
        .vertices
        .iter()
        .map(|v| geom::Point2::new(v[0], v[1]))
        .collect())
}

/// The stance files (`.toml` and `.json`) directly in `dir`, sorted by name.
///
/// # Errors
/// [`FileError::Io`] if the folder cannot be read.
pub fn stance_files(dir: &Path) -> Result<Vec<PathBuf>, FileError> {
    let io = |error| FileError::Io {
        path: dir.to_owned(),
        error,
    };
    let mut paths = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io)? {
        let path = entry.map_err(io)?.path();
        if path.is_file() && Format::from_path(&path).is_ok() {
            paths.push(path);
        }
    }
    paths.sort();
    Ok(paths)
}

#[cfg(test)]
mod output_tests {
    use super::*;

    /// A writer's error wrapping the OS error, as MCAP's `McapError::Io` does.
    #[derive(Debug, thiserror::Error)]
    #[error("I/O error from writing, or reading a compression stream")]
    struct Wrapped(#[source] std::io::Error);

    #[test]
    fn a_full_disk_is_named_as_such() {
        let full = Wrapped(std::io::Error::from_raw_os_error(28));
        let m = describe_write_error(&full);
        assert!(m.starts_with("the disk is full"), "{m}");
        let boxed: Box<dyn std::error::Error> =
            Box::new(Wrapped(std::io::Error::from_raw_os_error(122)));
        assert!(describe_write_error(boxed.as_ref()).starts_with("the disk quota is exhausted"));
        // Another OS error keeps the writer's words and adds the cause.
        let denied = Wrapped(std::io::Error::from(std::io::ErrorKind::PermissionDenied));
        let m = describe_write_error(&denied);
        assert!(
            m.starts_with("I/O error from writing") && m.contains("permission denied"),
            "{m}"
        );
    }

    #[test]
    fn outputs_over_inputs_links_and_folders_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("in.toml");
        std::fs::write(&input, "x").unwrap();
        // The input itself, and the input by another name (a relative path with "..").
        let e = prepare_output(&input, &[&input], &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("is the input"), "{e}");
        let other_name = dir.path().join("sub").join("..").join("in.toml");
        std::fs::create_dir(dir.path().join("sub")).unwrap();
        assert!(prepare_output(&other_name, &[&input], &[]).is_err());
        // A hard link to the input is the input.
        let hard = dir.path().join("hard.toml");
        std::fs::hard_link(&input, &hard).unwrap();
        assert!(prepare_output(&hard, &[&input], &[]).is_err());
        // A folder, and (Unix) a symbolic link and a device.
        let e = write_atomic(dir.path(), b"y").unwrap_err().to_string();
        assert!(e.contains("a folder"), "{e}");
        #[cfg(unix)]
        {
            let link = dir.path().join("link");
            std::os::unix::fs::symlink(&input, &link).unwrap();
            let e = write_atomic(&link, b"y").unwrap_err().to_string();
            assert!(e.contains("symbolic link"), "{e}");
            assert_eq!(std::fs::read_to_string(&input).unwrap(), "x");
            if Path::new("/dev/null").exists() {
                let e = check_replaceable(Path::new("/dev/null"))
                    .unwrap_err()
                    .to_string();
                assert!(e.contains("device"), "{e}");
            }
        }
        // A new file in a missing folder is fine, and the folder is made.
        let fresh = dir.path().join("a").join("b").join("out.mcap");
        prepare_output(&fresh, &[&input], &[]).unwrap();
        assert!(fresh.parent().unwrap().is_dir());
        // Two outputs of one run on one path.
        let svg = dir.path().join("out.svg");
        assert!(prepare_output(&svg, &[&input], &[&svg]).is_err());
    }
}

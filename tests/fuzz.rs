//! Fuzzing that stays (cargo-fuzz needs a nightly toolchain): every reader gets arbitrary bytes
//! and structure-aware mutations of the shipped files (a number replaced by a hostile value, a
//! line deleted or duplicated, bytes flipped, the file truncated), and must answer with a value
//! or an error, never a panic, an abort or a hang. A parsed stance's polygon is computed too
//! (bounded iterations), and must be finite when it exists.
//!
//! Cases per reader: `STANCEKIT_FUZZ_CASES` (default 256, the test command's budget); a longer
//! local run: `STANCEKIT_FUZZ_CASES=5000 cargo test --release -p scenarios --test fuzz`.

use std::path::{Path, PathBuf};

use proptest::prelude::*;

fn asset(rel: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../assets")).join(rel)
}

fn cases() -> u32 {
    std::env::var("STANCEKIT_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(256)
}

/// Values that have broken parsers and solvers elsewhere.
const HOSTILE: [&str; 14] = [
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e-320",
    "0",
    "-0.0",
    "1e400",
    "\"x\"",
    "[]",
    "{}",
    "18446744073709551616",
    "-1",
];

/// One mutation of `text`, chosen by `pick` and placed by `at` (both arbitrary).
fn mutate(text: &str, pick: u8, at: usize, byte: u8) -> Vec<u8> {
    let bytes = text.as_bytes();
    let at = if bytes.is_empty() {
        0
    } else {
        at % bytes.len()
    };
    match pick % 6 {
        0 => {
            // A number token replaced by a hostile value.
            let starts: Vec<usize> = (0..bytes.len())
                .filter(|&i| {
                    (bytes[i].is_ascii_digit() || bytes[i] == b'-')
                        && (i == 0 || !bytes[i - 1].is_ascii_alphanumeric())
                })
                .collect();
            if starts.is_empty() {
                return bytes.to_vec();
            }
            let s = starts[at % starts.len()];
            let e = (s + 1..bytes.len())
                .find(|&i| !(bytes[i].is_ascii_digit() || b".eE-+".contains(&bytes[i])))
                .unwrap_or(bytes.len());
            let mut out = bytes[..s].to_vec();
            out.extend_from_slice(HOSTILE[usize::from(byte) % HOSTILE.len()].as_bytes());
            out.extend_from_slice(&bytes[e..]);
            out
        }
        1 => {
            // A line deleted.
            let lines: Vec<&str> = text.lines().collect();
            let k = at % lines.len().max(1);
            lines
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != k)
                .map(|(_, l)| *l)
                .collect::<Vec<_>>()
                .join("\n")
                .into_bytes()
        }
        2 => {
            // A line duplicated.
            let lines: Vec<&str> = text.lines().collect();
            let k = at % lines.len().max(1);
            let mut out: Vec<&str> = Vec::new();
            for (i, l) in lines.iter().enumerate() {
                out.push(l);
                if i == k {
                    out.push(l);
                }
            }
            out.join("\n").into_bytes()
        }
        3 => {
            let mut out = bytes.to_vec();
            if !out.is_empty() {
                out[at] ^= byte | 1;
            }
            out
        }
        4 => bytes[..at].to_vec(),
        _ => {
            let mut out = bytes.to_vec();
            out.insert(at, byte);
            out
        }
    }
}

fn stance(bytes: &[u8]) {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    if let Ok(s) = files::parse_stance(text, files::Format::Toml, Path::new("fuzz.toml")) {
        let settings = polygon::Settings {
            max_iterations: 30,
            ..Default::default()
        };
        if let Ok(Some(p)) = polygon::compute(&s, &settings) {
            assert!(
                p.area.is_finite()
                    && p.vertices
                        .iter()
                        .all(|v| v.x.is_finite() && v.y.is_finite())
            );
        }
    }
}

fn texts(dir: &str) -> Vec<String> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(asset(dir))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v.iter()
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]

    #[test]
    fn stance_files(k in 0usize..8, pick in any::<u8>(), at in any::<usize>(), byte in any::<u8>(),
                    raw in proptest::collection::vec(any::<u8>(), 0..200)) {
        let all = texts("stances");
        stance(&mutate(&all[k % all.len()], pick, at, byte));
        stance(&raw);
    }

    #[test]
    fn motion_files(k in 0usize..8, pick in any::<u8>(), at in any::<usize>(), byte in any::<u8>()) {
        let all = texts("motions");
        let m = mutate(&all[k % all.len()], pick, at, byte);
        if let Ok(text) = std::str::from_utf8(&m) {
            let _ = files::parse_motion(text, files::Format::Toml, Path::new("fuzz.toml"));
        }
    }

    #[test]
    fn scenario_files(k in 0usize..8, pick in any::<u8>(), at in any::<usize>(), byte in any::<u8>()) {
        let dir = asset("scenarios");
        let mut names: Vec<PathBuf> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml")).collect();
        names.sort();
        let path = &names[k % names.len()];
        let text = std::fs::read_to_string(path).unwrap();
        // The robot is read relative to the file's own folder.
        let _ = scenario::Scenario::from_bytes(path, mutate(&text, pick, at, byte));
    }

    #[test]
    fn urdf_files(pick in any::<u8>(), at in any::<usize>(), byte in any::<u8>(),
                  raw in proptest::collection::vec(any::<u8>(), 0..300)) {
        let text = std::fs::read_to_string(asset("robots/stancekit_humanoid.urdf")).unwrap();
        let m = mutate(&text, pick, at, byte);
        let _ = rbd::Model::from_urdf_str(&String::from_utf8_lossy(&m), true, "fuzz.urdf");
        let _ = rbd::Model::from_urdf_str(&String::from_utf8_lossy(&raw), false, "raw.urdf");
    }

    #[test]
    fn mcap_libraries(flips in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..4),
                      cut in any::<usize>(), raw in proptest::collection::vec(any::<u8>(), 0..300)) {
        let bytes = library_bytes();
        let mut b = bytes.to_vec();
        for (at, x) in flips {
            let at = at % b.len();
            b[at] ^= x | 1;
        }
        if let Ok(c) = library::read_from(&b, Path::new("fuzz.mcap")) {
            // Accepted: only if what it holds is what was written.
            let want = library::read_from(bytes, Path::new("good.mcap")).unwrap();
            prop_assert_eq!(c.polygons, want.polygons);
            prop_assert_eq!(c.stances, want.stances);
        }
        let _ = library::read_from(&bytes[..cut % bytes.len()], Path::new("cut.mcap"));
        let mut magic = b"\x89MCAP0\r\n".to_vec();
        magic.extend_from_slice(&raw);
        let _ = library::read_from(&magic, Path::new("raw.mcap"));
    }
}

/// A small library (the three-contact motion), computed once.
fn library_bytes() -> &'static [u8] {
    static BYTES: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    BYTES.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let path = asset("motions/three_contacts_removal.toml");
        let input = library::read_motion_input(&path).unwrap();
        let out = dir.path().join("lib.mcap");
        let settings = library::Settings::from_motion(&input.motion.settings);
        library::precompute_to_file(
            &input.motion.name,
            &input.motion.stances,
            &settings,
            None,
            &input.meta,
            &out,
            &|_, _| {},
        )
        .unwrap();
        std::fs::read(&out).unwrap()
    })
}

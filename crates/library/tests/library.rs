//! A library read back equals the direct computation; files are deterministic; bad files fail.

use std::path::{Path, PathBuf};

fn motion(name: &str) -> (PathBuf, files::Motion) {
    let p = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/motions")).join(name);
    let m = files::read_motion(&p).unwrap();
    (p, m)
}

fn build(path: &Path, m: &files::Motion, out: &Path) -> library::Library {
    let settings = library::Settings::from_motion(&m.settings);
    let lib = library::precompute(&m.name, &m.stances, &settings, &|_, _| {}).unwrap();
    let mut meta = library::Metadata {
        input_name: path.file_name().unwrap().to_string_lossy().into_owned(),
        input_bytes: std::fs::read(path).unwrap(),
        robot: None,
        gravity: 9.81,
        shard: None,
        computation: None,
    };
    // As precompute_to_file records it.
    meta.computation = Some(library::computation_key(&meta, &settings));
    library::write(&lib, &meta, out).unwrap();
    lib
}

#[test]
fn read_back_equals_direct_computation() {
    let dir = tempfile::tempdir().unwrap();
    let (path, m) = motion("three_contacts_removal.toml");
    let out = dir.path().join("lib.mcap");
    let lib = build(&path, &m, &out);
    let c = library::read(&out).unwrap();
    assert_eq!(c.stances.len(), m.stances.len());
    assert_eq!(c.metadata["format_version"], "1");
    assert_eq!(
        c.attachments,
        vec![(
            "three_contacts_removal.toml".to_string(),
            std::fs::read(&path).unwrap().len()
        )]
    );
    let settings = polygon::Settings {
        precision: m.settings.precision,
        ..Default::default()
    };
    for (k, stance) in m.stances.iter().enumerate() {
        // The stance round-trips through its message.
        let back = c.stances[k].stance.clone().into_stance().unwrap();
        assert_eq!(&back, stance);
        let direct = polygon::compute(stance, &settings).unwrap().unwrap();
        let stored = c
            .polygons
            .iter()
            .find(|p| p.stance == k && p.kind == "stance")
            .unwrap();
        assert_eq!(stored.polygon.area, direct.area);
        assert_eq!(
            stored.polygon.vertices,
            direct
                .vertices
                .iter()
                .map(|v| [v.x, v.y])
                .collect::<Vec<_>>()
        );
        for (ci, contact) in stance.contacts.iter().enumerate() {
            let p_d = polygon::compute(&stance.without_contact(ci), &settings)
                .unwrap()
                .unwrap();
            let stored = c
                .polygons
                .iter()
                .find(|p| p.stance == k && p.kind == "without_contact" && p.contact == contact.name)
                .unwrap();
            assert_eq!(stored.polygon.area, p_d.area);
        }
        let restricted = c
            .polygons
            .iter()
            .filter(|p| p.stance == k && p.kind == "restricted")
            .count();
        assert_eq!(restricted, stance.contacts.len() * m.settings.gammas.len());
    }
    let transitions: Vec<_> = c.morphs.iter().filter(|x| x.kind == "transition").collect();
    assert_eq!(transitions.len(), m.stances.len() - 1);
    for t in transitions {
        let a = lib.stances[t.stance].polygon.inner().unwrap();
        let b = lib.stances[t.stance + 1].polygon.inner().unwrap();
        let direct = morph::Morph::between(&a, &b).unwrap();
        assert_eq!(t.cost, direct.cost());
        assert_eq!(
            t.pairs,
            direct
                .pairs()
                .iter()
                .map(|&(i, j)| [i, j])
                .collect::<Vec<_>>()
        );
    }
    assert_eq!(
        c.kappa_gamma.len(),
        m.stances.iter().map(|s| s.contacts.len()).sum::<usize>()
    );
}

#[test]
fn same_input_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let (path, m) = motion("three_contacts_removal.toml");
    let (a, b) = (dir.path().join("a.mcap"), dir.path().join("b.mcap"));
    build(&path, &m, &a);
    build(&path, &m, &b);
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    // The streamed writer (batches of stances) gives the same bytes.
    let c = dir.path().join("c.mcap");
    let settings = library::Settings::from_motion(&m.settings);
    let meta = library::Metadata {
        input_name: "three_contacts_removal.toml".into(),
        input_bytes: std::fs::read(&path).unwrap(),
        robot: None,
        gravity: 9.81,
        shard: None,
        computation: None,
    };
    let summary =
        library::precompute_to_file(&m.name, &m.stances, &settings, None, &meta, &c, &|_, _| {})
            .unwrap();
    assert_eq!(summary.stances, m.stances.len());
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&c).unwrap());
}

#[test]
fn truncated_or_corrupted_files_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let (path, m) = motion("three_contacts_removal.toml");
    let good = dir.path().join("good.mcap");
    build(&path, &m, &good);
    let bytes = std::fs::read(&good).unwrap();
    let truncated = dir.path().join("truncated.mcap");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let e = library::read(&truncated).unwrap_err().to_string();
    assert!(e.contains("truncated.mcap"), "{e}");
    let mut flipped = bytes.clone();
    let mid = flipped.len() / 3;
    for b in &mut flipped[mid..mid + 64] {
        *b ^= 0x5a;
    }
    let corrupted = dir.path().join("corrupted.mcap");
    std::fs::write(&corrupted, &flipped).unwrap();
    assert!(library::read(&corrupted).is_err());
    let text = dir.path().join("text.mcap");
    std::fs::write(&text, b"not an mcap file").unwrap();
    assert!(library::read(&text).is_err());
}

/// One flipped bit anywhere in the file: the reader refuses the file or reads exactly what was
/// written (a bit in a padding or an index it does not use), never different polygons; and it
/// never aborts on a damaged size field.
#[test]
fn a_flipped_bit_is_refused_or_harmless() {
    let dir = tempfile::tempdir().unwrap();
    let (path, m) = motion("three_contacts_removal.toml");
    let good = dir.path().join("good.mcap");
    build(&path, &m, &good);
    let bytes = std::fs::read(&good).unwrap();
    let want = library::read(&good).unwrap();
    let damaged = dir.path().join("damaged.mcap");
    let (mut refused, mut same) = (0, 0);
    // Every 97th byte, each bit in turn: a few thousand files.
    for (k, at) in (0..bytes.len()).step_by(97).enumerate() {
        let mut b = bytes.clone();
        b[at] ^= 1 << (k % 8);
        std::fs::write(&damaged, &b).unwrap();
        match library::read(&damaged) {
            Err(_) => refused += 1,
            Ok(c) => {
                for (what, same) in [
                    ("stances", c.stances == want.stances),
                    ("polygons", c.polygons == want.polygons),
                    ("morphs", c.morphs == want.morphs),
                    ("kappa_gamma", c.kappa_gamma == want.kappa_gamma),
                    ("metadata", c.metadata == want.metadata),
                ] {
                    assert!(same, "byte {at} flipped: different {what}");
                }
                same += 1;
            }
        }
    }
    assert!(refused > same, "{refused} refused, {same} harmless");
    // A chunk claiming an absurd uncompressed size is an error, not an allocation.
    let mut b = bytes.clone();
    let chunk = b
        .windows(1)
        .position(|w| w[0] == 0x06)
        .expect("a chunk record");
    // Chunk: opcode, u64 length, u64 start, u64 end, u64 uncompressed size.
    b[chunk + 1 + 8 + 16..chunk + 1 + 8 + 24].copy_from_slice(&(1u64 << 62).to_le_bytes());
    std::fs::write(&damaged, &b).unwrap();
    assert!(library::read(&damaged).is_err());
}

#[test]
fn a_stance_without_equilibrium_is_named() {
    let (_, mut m) = motion("three_contacts_removal.toml");
    // Turn the hand of the last stance upside down and drop the feet: a ceiling push.
    let mut s = m.stances[0].clone();
    s.name = "ceiling".into();
    s.contacts.truncate(1);
    s.contacts[0].normals = vec![geom::Vector3::new(0.0, 0.0, -1.0); 4];
    m.stances = vec![m.stances[1].clone(), s];
    let settings = library::Settings::from_motion(&m.settings);
    let e = library::precompute(&m.name, &m.stances, &settings, &|_, _| {}).unwrap_err();
    assert!(
        matches!(e, library::LibraryError::NoEquilibrium { index: 1, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("ceiling"));
}

#[test]
fn merged_shards_equal_the_unsharded_library_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let (path, m) = motion("three_contacts_removal.toml");
    let whole = dir.path().join("whole.mcap");
    build(&path, &m, &whole);
    let settings = library::Settings::from_motion(&m.settings);
    let bytes = std::fs::read(&path).unwrap();
    let mut parts = Vec::new();
    for k in 0..3 {
        let meta = library::Metadata {
            input_name: "three_contacts_removal.toml".into(),
            input_bytes: bytes.clone(),
            robot: None,
            gravity: 9.81,
            shard: Some((k, 3)),
            computation: None,
        };
        let p = dir.path().join(format!("part{k}.mcap"));
        library::precompute_to_file(
            &m.name,
            &m.stances,
            &settings,
            Some((k, 3)),
            &meta,
            &p,
            &|_, _| {},
        )
        .unwrap();
        parts.push(library::read(&p).unwrap().records());
    }
    let merged = library::merge(parts.clone()).unwrap();
    let mut meta = library::Metadata {
        input_name: "three_contacts_removal.toml".into(),
        input_bytes: bytes,
        robot: None,
        gravity: 9.81,
        shard: None,
        computation: None,
    };
    // Every shard records the same computation, which the merged file keeps (as `merge` does).
    meta.computation = Some(library::computation_key(&meta, &settings));
    let out = dir.path().join("merged.mcap");
    library::write_records(&merged, &meta, &out).unwrap();
    assert_eq!(std::fs::read(&out).unwrap(), std::fs::read(&whole).unwrap());
    // A missing shard is an error naming the stances held.
    assert!(library::merge(parts[..2].to_vec())
        .unwrap_err()
        .to_string()
        .contains("not each of"));
}

//! The `stancekit` binary: exit codes, outputs and error messages.

use std::path::PathBuf;
use std::process::Command;

fn stancekit() -> Command {
    Command::new(env!("CARGO_BIN_EXE_stancekit"))
}

fn asset(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/stances")).join(name)
}

#[test]
fn polygon_json_on_stdout_and_files_written() {
    let dir = tempfile::tempdir().unwrap();
    let (json_path, svg_path) = (dir.path().join("out.json"), dir.path().join("out.svg"));
    let out = stancekit()
        .args([
            "polygon",
            asset("three_contacts_ramp.toml").to_str().unwrap(),
            "--format",
            "json",
            "--plot",
        ])
        .arg(&svg_path)
        .arg("-o")
        .arg(&json_path)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "vertices",
        "outer_vertices",
        "area",
        "outer_area",
        "iterations",
        "solves",
        "seconds",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    let area = v["area"].as_f64().unwrap();
    let outer = v["outer_area"].as_f64().unwrap();
    assert!(area > 0.1 && outer >= area && outer - area < 1e-3);
    let verts = v["vertices"].as_array().unwrap();
    assert!(verts.len() >= 3);
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json_path).unwrap()).unwrap();
    assert_eq!(file["vertices"], v["vertices"]);
    let svg = std::fs::read_to_string(&svg_path).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains("x (m, world)") && svg.contains("right_hand"));
    // Nothing but the result on stdout; logs on stderr.
    assert!(String::from_utf8_lossy(&out.stderr).contains("SOCPs"));
}

#[test]
fn bad_field_is_exit_2_naming_file_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(asset("two_flat_feet.toml"))
        .unwrap()
        .replacen("friction = 0.7", "friction = -0.7", 2);
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, text).unwrap();
    let svg = dir.path().join("never.svg");
    let out = stancekit()
        .args(["polygon", path.to_str().unwrap(), "--plot"])
        .arg(&svg)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.toml:")
            && err.contains("contacts[0].friction")
            && err.contains("must be >= 0"),
        "{err}"
    );
    // The cause is said once, not repeated by the error chain.
    assert_eq!(err.matches("must be >= 0").count(), 1, "{err}");
    assert!(out.stdout.is_empty());
    assert!(!svg.exists(), "no output file on failure");
}

#[test]
fn unknown_field_missing_file_and_bad_usage_are_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(asset("two_flat_feet.toml"))
        .unwrap()
        .replacen("mass = 58.0", "mass = 58.0\nmas = 3", 1);
    let path = dir.path().join("typo.toml");
    std::fs::write(&path, text).unwrap();
    let out = stancekit()
        .args(["polygon", path.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("mas"));
    let out = stancekit()
        .args(["polygon", "/no/such/stance.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/no/such/stance.toml"));
    let out = stancekit()
        .args([
            "polygon",
            asset("two_flat_feet.toml").to_str().unwrap(),
            "--precision",
            "-1",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("precision"));
    let out = stancekit().args(["polygon"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn no_answer_is_exit_1() {
    let dir = tempfile::tempdir().unwrap();
    // A gripper around a rail and one foot, with no limits: the region is unbounded.
    let unbounded = r#"
name = "unbounded"
mass = 50.0
[[contacts]]
name = "foot"
friction = 0.7
points = [[0.1, 0.05, 0.0], [-0.1, 0.05, 0.0], [-0.1, -0.05, 0.0], [0.1, -0.05, 0.0]]
normal = [0, 0, 1]
[[contacts]]
name = "gripper"
friction = 0.5
points = [[0.0, 0.5, 1.02], [0.0, 0.5, 0.98], [0.0, 0.52, 1.0], [0.0, 0.48, 1.0], [0.05, 0.5, 1.02], [0.05, 0.5, 0.98]]
normals = [[0, 0, 1], [0, 0, -1], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]]
"#;
    let path = dir.path().join("unbounded.toml");
    std::fs::write(&path, unbounded).unwrap();
    let out = stancekit()
        .args(["polygon", path.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("com_bounds"));
    let ceiling = r#"{"name": "ceiling", "mass": 50.0, "contacts": [{"name": "hand", "friction": 0.5,
        "points": [[0.0, 0.0, 2.0]], "normal": [0.0, 0.0, -1.0]}]}"#;
    let path = dir.path().join("ceiling.json");
    std::fs::write(&path, ceiling).unwrap();
    let out = stancekit()
        .args(["polygon", path.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no static equilibrium"));
}

#[test]
fn morph_and_kappa_gamma_commands() {
    let dir = tempfile::tempdir().unwrap();
    let square = dir.path().join("square.json");
    let tri = dir.path().join("tri.json");
    std::fs::write(
        &square,
        r#"{"vertices": [[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]], "area": 0.16}"#,
    )
    .unwrap();
    std::fs::write(
        &tri,
        r#"{"vertices": [[-0.1, -0.1], [0.1, -0.1], [0.0, 0.1]]}"#,
    )
    .unwrap();
    let svg = dir.path().join("morph.svg");
    let out = stancekit()
        .args([
            "morph",
            square.to_str().unwrap(),
            tri.to_str().unwrap(),
            "--kappa",
            "1",
            "--format",
            "json",
            "--plot",
        ])
        .arg(&svg)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["vertices"].as_array().unwrap().len(), 3);
    assert_eq!(v["pairs"].as_array().unwrap().len(), 3);
    assert!(v["cost"].as_f64().unwrap() > 0.0);
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
    // Clockwise input is bad input.
    std::fs::write(
        &tri,
        r#"{"vertices": [[-0.1, -0.1], [0.0, 0.1], [0.1, -0.1]]}"#,
    )
    .unwrap();
    let out = stancekit()
        .args([
            "morph",
            square.to_str().unwrap(),
            tri.to_str().unwrap(),
            "--kappa",
            "0.5",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("tri.json"));
    let out = stancekit()
        .args([
            "morph",
            square.to_str().unwrap(),
            square.to_str().unwrap(),
            "--kappa",
            "-0.5",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));

    let kg = dir.path().join("kg.svg");
    let out = stancekit()
        .args([
            "kappa-gamma",
            asset("three_contacts_ramp.toml").to_str().unwrap(),
            "--contact",
            "right_hand",
            "--gammas",
            "0,0.2,1",
            "--format",
            "json",
            "--plot",
        ])
        .arg(&kg)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    assert!((rows[0]["kappa"].as_f64().unwrap() - 1.0).abs() < 1e-9);
    assert!(kg.exists());
    let out = stancekit()
        .args([
            "kappa-gamma",
            asset("three_contacts_ramp.toml").to_str().unwrap(),
            "--contact",
            "tail",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("tail"));
}

#[test]
fn precompute_and_inspect() {
    let dir = tempfile::tempdir().unwrap();
    let motion = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/motions/three_contacts_removal.toml"
    ));
    let out = dir.path().join("sub/lib.mcap");
    let r = stancekit()
        .args(["precompute", motion.to_str().unwrap(), "-o"])
        .arg(&out)
        .args(["--gammas", "0.2"])
        .output()
        .unwrap();
    assert_eq!(
        r.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    let r = stancekit().arg("inspect").arg(&out).output().unwrap();
    assert_eq!(r.status.code(), Some(0));
    let text = String::from_utf8_lossy(&r.stdout);
    assert!(
        text.contains("three_contacts_removal")
            && text.contains("stances      6")
            && text.contains("transitions  5"),
        "{text}"
    );
    // Unwritable output: exit 2, nothing left behind.
    let blocker = dir.path().join("file");
    std::fs::write(&blocker, "x").unwrap();
    let r = stancekit()
        .args(["precompute", motion.to_str().unwrap(), "-o"])
        .arg(blocker.join("lib.mcap"))
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    // A corrupted library given to inspect: exit 2 naming the file.
    let bad = dir.path().join("bad.mcap");
    let mut bytes = std::fs::read(&out).unwrap();
    bytes.truncate(bytes.len() / 2);
    std::fs::write(&bad, &bytes).unwrap();
    let r = stancekit().arg("inspect").arg(&bad).output().unwrap();
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("bad.mcap"));
    // A motion whose step changes two contacts: exit 2 naming both stances.
    let text = std::fs::read_to_string(&motion).unwrap().replacen(
        "contacts = [\"left_foot\", \"right_hand\"]",
        "contacts = [\"left_foot\"]",
        1,
    );
    let two = dir.path().join("two.toml");
    std::fs::write(&two, text).unwrap();
    let existing = dir.path().join("keep.mcap");
    std::fs::write(&existing, b"old").unwrap();
    let r = stancekit()
        .args(["precompute", two.to_str().unwrap(), "-o"])
        .arg(&existing)
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("three_contacts") && err.contains("without_right_foot"),
        "{err}"
    );
    assert_eq!(
        std::fs::read(&existing).unwrap(),
        b"old",
        "an error leaves an existing output untouched"
    );
}

#[test]
fn shards_merge_into_the_unsharded_library() {
    let dir = tempfile::tempdir().unwrap();
    let motion = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/motions/three_contacts_removal.toml"
    ));
    let m = motion.to_str().unwrap();
    let whole = dir.path().join("whole.mcap");
    assert!(stancekit()
        .args(["precompute", m, "-q", "-o"])
        .arg(&whole)
        .status()
        .unwrap()
        .success());
    let mut parts = Vec::new();
    for k in 0..2 {
        let p = dir.path().join(format!("p{k}.mcap"));
        assert!(stancekit()
            .args(["precompute", m, "-q", "--shard", &format!("{k}/2"), "-o"])
            .arg(&p)
            .status()
            .unwrap()
            .success());
        parts.push(p);
    }
    let merged = dir.path().join("merged.mcap");
    let r = stancekit()
        .arg("merge")
        .args(&parts)
        .arg("-o")
        .arg(&merged)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(
        std::fs::read(&merged).unwrap(),
        std::fs::read(&whole).unwrap()
    );
    // One shard missing: exit 2, nothing written.
    let lonely = dir.path().join("lonely.mcap");
    let r = stancekit()
        .arg("merge")
        .arg(&parts[0])
        .arg("-o")
        .arg(&lonely)
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    assert!(!lonely.exists());
    let r = stancekit()
        .args(["precompute", m, "--shard", "2/2"])
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
}

/// Runs the binary; (exit code, stderr).
fn run(args: &[&std::ffi::OsStr]) -> (Option<i32>, String) {
    let out = stancekit().args(args).output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn an_output_never_replaces_an_input_a_link_or_a_device() {
    let dir = tempfile::tempdir().unwrap();
    let stance = dir.path().join("s.toml");
    std::fs::copy(asset("two_flat_feet.toml"), &stance).unwrap();
    let before = std::fs::read(&stance).unwrap();
    let os = |s: &str| std::ffi::OsString::from(s);
    // polygon -o and --plot onto the stance file itself, and through another path to it.
    let other_name = dir.path().join(".").join("s.toml");
    for flag in ["-o", "--plot"] {
        for target in [&stance, &other_name] {
            let (code, err) = run(&[
                &os("polygon"),
                stance.as_os_str(),
                &os(flag),
                target.as_os_str(),
            ]);
            assert_eq!(code, Some(2), "{err}");
            assert!(err.contains("is the input"), "{err}");
        }
    }
    // The two outputs of one run on one path.
    let both = dir.path().join("both.out");
    let (code, err) = run(&[
        &os("polygon"),
        stance.as_os_str(),
        &os("-o"),
        both.as_os_str(),
        &os("--plot"),
        both.as_os_str(),
    ]);
    assert_eq!(code, Some(2), "{err}");
    #[cfg(unix)]
    {
        // A symbolic link is not followed nor replaced; a device is refused.
        let link = dir.path().join("link.json");
        let elsewhere = dir.path().join("elsewhere.json");
        std::fs::write(&elsewhere, "keep").unwrap();
        std::os::unix::fs::symlink(&elsewhere, &link).unwrap();
        let (code, err) = run(&[
            &os("polygon"),
            stance.as_os_str(),
            &os("-o"),
            link.as_os_str(),
        ]);
        assert_eq!(code, Some(2), "{err}");
        assert!(err.contains("symbolic link"), "{err}");
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read_to_string(&elsewhere).unwrap(), "keep");
        let (code, err) = run(&[
            &os("polygon"),
            stance.as_os_str(),
            &os("-o"),
            &os("/dev/null"),
        ]);
        assert_eq!(code, Some(2), "{err}");
        assert!(err.contains("device"), "{err}");
    }
    assert_eq!(
        std::fs::read(&stance).unwrap(),
        before,
        "the input is intact"
    );
    // simulate onto its own robot file, before running anything.
    let scenario = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/scenarios/fig9_lift_right_foot.toml"
    ));
    let robot = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/robots/stancekit_humanoid.urdf"
    ));
    if robot.exists() {
        let urdf = std::fs::read(&robot).unwrap();
        let (code, err) = run(&[
            &os("simulate"),
            scenario.as_os_str(),
            &os("-o"),
            robot.as_os_str(),
        ]);
        assert_eq!(code, Some(2), "{err}");
        assert!(err.contains("is the input"), "{err}");
        assert_eq!(std::fs::read(&robot).unwrap(), urdf);
    }
    // plot of a library onto itself.
    let motion = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/motions/three_contacts_removal.toml"
    ));
    let lib = dir.path().join("sub").join("lib.mcap");
    let (code, err) = run(&[
        &os("precompute"),
        motion.as_os_str(),
        &os("-q"),
        &os("-o"),
        lib.as_os_str(),
    ]);
    assert_eq!(code, Some(0), "{err}");
    let bytes = std::fs::read(&lib).unwrap();
    let (code, err) = run(&[&os("plot"), lib.as_os_str(), &os("-o"), lib.as_os_str()]);
    assert_eq!(code, Some(2), "{err}");
    assert_eq!(std::fs::read(&lib).unwrap(), bytes);
}

#[test]
fn merge_joins_only_shards_of_one_computation() {
    let dir = tempfile::tempdir().unwrap();
    let motion = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/motions/three_contacts_removal.toml"
    ));
    let os = |s: &str| std::ffi::OsString::from(s);
    let shard = |k: usize, precision: &str| {
        let p = dir.path().join(format!("p{k}_{precision}.mcap"));
        let (code, err) = run(&[
            &os("precompute"),
            motion.as_os_str(),
            &os("-q"),
            &os("--precision"),
            &os(precision),
            &os("--shard"),
            &os(&format!("{k}/2")),
            &os("-o"),
            p.as_os_str(),
        ]);
        assert_eq!(code, Some(0), "{err}");
        p
    };
    let (a, b) = (shard(0, "0.001"), shard(1, "0.002"));
    let out = dir.path().join("merged.mcap");
    let (code, err) = run(&[
        &os("merge"),
        a.as_os_str(),
        b.as_os_str(),
        &os("-o"),
        out.as_os_str(),
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("computation"), "{err}");
    assert!(!out.exists());
    // A motion whose name is a path writes its default output in the current folder.
    let evil = dir.path().join("evil.toml");
    let text = std::fs::read_to_string(&motion).unwrap();
    let name_line = text
        .lines()
        .find(|l| l.starts_with("name"))
        .expect("a name")
        .to_owned();
    std::fs::write(&evil, text.replacen(&name_line, "name = \"../../x\"", 1)).unwrap();
    let work = dir.path().join("work");
    std::fs::create_dir(&work).unwrap();
    let r = stancekit()
        .current_dir(&work)
        .args([os("precompute"), evil.clone().into_os_string(), os("-q")])
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let written: Vec<String> = std::fs::read_dir(&work)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(written, vec!["_.._x.mcap".to_owned()]);
}

/// Ctrl-C during `simulate` ends the run at the next period and still writes its log, with the
/// reason, and exit code 1 (a run that stopped early).
#[cfg(unix)]
#[test]
fn an_interrupted_simulation_still_writes_its_log() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/scenarios/section5_stairs_handrail.toml"
    ));
    let log = dir.path().join("run.mcap");
    let child = stancekit()
        .arg("simulate")
        .arg(&scenario)
        .arg("-o")
        .arg(&log)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Interrupt once it is under way (the run lasts 21.5 simulated seconds).
    std::thread::sleep(std::time::Duration::from_millis(1500));
    assert!(std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap()
        .success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    let bytes = std::fs::read(&log).expect("the log is written");
    let mut interrupted = false;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == "/stancekit/events" {
            interrupted |= String::from_utf8_lossy(&m.data).contains("interrupted");
        }
    }
    assert!(interrupted, "the log says why it stopped");
    // A simulation log is not a stance library.
    let (code, err) = run(&[std::ffi::OsStr::new("inspect"), log.as_os_str()]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("a simulation log, not a stance library"),
        "{err}"
    );
}

/// Values a reader used to take silently: extra numbers in a fixed-length array, a second JSON
/// document, negative numbers to flags, precisions finer than the solvers resolve; and a normal
/// long enough to overflow a plain norm, which is a direction like any other.
#[test]
fn hostile_values_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(asset("three_contacts_ramp.toml")).unwrap();
    let os = std::ffi::OsStr::new;
    let case = |name: &str, from: &str, to: &str| {
        assert!(text.contains(from), "{from}");
        let path = dir.path().join(name);
        std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
        path
    };
    let four = case("p4.toml", "[0.07, -0.05, 0.0],", "[0.07, -0.05, 0.0, 5.0],");
    let (code, err) = run(&[os("polygon"), four.as_os_str(), os("-q")]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("contacts[0].points: element 0: expected 3 numbers, got 4"),
        "{err}"
    );
    let normal = case(
        "n4.toml",
        "normal = [0.0, 0.0, 1]",
        "normal = [0.0, 0.0, 1, 0]",
    );
    let (code, err) = run(&[os("polygon"), normal.as_os_str(), os("-q")]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("contacts[0].normal: expected 3 numbers, got 4"),
        "{err}"
    );
    let far = case("far.toml", "[0.07, -0.05, 0.0],", "[0.07, -5e3, 0.0],");
    let (code, err) = run(&[os("polygon"), far.as_os_str(), os("-q")]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("contacts[0].points[0]: must be at most 1e3"),
        "{err}"
    );
    // 1e160 squared overflows: the same polygon as the unit normal.
    let long = case(
        "long.toml",
        "normal = [0.0, 0.0, 1]",
        "normal = [0.0, 0.0, 1e160]",
    );
    let area = |p: &PathBuf| {
        let out = stancekit()
            .args([
                os("polygon"),
                p.as_os_str(),
                os("--format"),
                os("json"),
                os("-q"),
            ])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        v["area"].as_f64().unwrap()
    };
    assert!((area(&long) - area(&asset("three_contacts_ramp.toml"))).abs() < 1e-9);
    let json = dir.path().join("p.json");
    let out = stancekit()
        .args([
            os("polygon"),
            asset("two_flat_feet.toml").as_os_str(),
            os("--format"),
            os("json"),
            os("-q"),
        ])
        .output()
        .unwrap();
    let mut two = out.stdout.clone();
    two.extend_from_slice(b"\n{}\n");
    std::fs::write(&json, two).unwrap();
    let (code, err) = run(&[
        os("morph"),
        json.as_os_str(),
        json.as_os_str(),
        os("--kappa"),
        os("0.5"),
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("trailing characters after the document"),
        "{err}"
    );
    let ramp = asset("three_contacts_ramp.toml");
    let (code, err) = run(&[
        os("kappa-gamma"),
        ramp.as_os_str(),
        os("--contact"),
        os("right_hand"),
        os("--gammas"),
        os("0.5,-1"),
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--gammas: -1"), "{err}");
    let polygon = [os("polygon"), ramp.as_os_str()];
    let kappa_gamma = [
        os("kappa-gamma"),
        ramp.as_os_str(),
        os("--contact"),
        os("right_hand"),
    ];
    for command in [&polygon[..], &kappa_gamma[..]] {
        let mut args = command.to_vec();
        args.extend([os("--precision"), os("1e-9")]);
        let (code, err) = run(&args);
        assert_eq!(code, Some(2), "{err}");
        assert!(
            err.contains("--precision: ") && err.contains("smallest accepted is 1e-6"),
            "{err}"
        );
    }
}

/// SIGTERM or SIGINT during `precompute` leaves neither the output nor a temporary file; a
/// temporary file of a run that was killed harder (its process gone) is cleaned up by the next.
#[cfg(unix)]
#[test]
fn a_killed_precompute_leaves_nothing_behind() {
    let dir = tempfile::tempdir().unwrap();
    let motion = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/motions/stairs_handrail.toml"
    ));
    let out = dir.path().join("lib.mcap");
    for signal in ["-TERM", "-INT"] {
        let child = stancekit()
            .arg("precompute")
            .arg(&motion)
            .args(["-q", "-o"])
            .arg(&out)
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(200));
        assert!(std::process::Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status()
            .unwrap()
            .success());
        let status = child.wait_with_output().unwrap().status;
        let left: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        if status.code() == Some(0) {
            // Finished before the signal: then only the complete output.
            assert_eq!(left, vec!["lib.mcap".to_owned()]);
            std::fs::remove_file(&out).unwrap();
        } else {
            assert_eq!(status.code(), Some(130), "{signal}");
            assert!(left.is_empty(), "{signal}: {left:?}");
        }
    }
    // A stale temporary of a process that no longer exists goes with the next run.
    let stale = dir.path().join(".lib.mcap.4294967.abcdef.tmp");
    std::fs::write(&stale, b"partial").unwrap();
    let r = stancekit()
        .arg("precompute")
        .arg(&motion)
        .args(["-q", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(!stale.exists());
    assert!(out.exists());
}

//! The paper's experiments in closed loop (controller, servos, rapier), against the issue's
//! acceptance: the force on a removed contact at κ = 1, the robot standing, the CoM inside the
//! morphing polygon, force continuity when lifting a foot; and the log is a valid MCAP.

use std::path::{Path, PathBuf};

/// A shipped scenario in the loop `control` ("position": servos on the controller's reference,
/// "torque": the controller's torques on the measured state).
fn scenario_in(name: &str, control: &str) -> scenario::Scenario {
    let mut sc = scenario::Scenario::read(&asset(name)).unwrap();
    control.clone_into(&mut sc.file.simulation.control);
    sc
}

fn asset(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/scenarios")
        .join(name)
}

fn check_standing(run: &scenario::Run) {
    check_balanced(run);
    let z0 = run.samples[0].q[2];
    let worst = run
        .samples
        .iter()
        .map(|s| (s.q[2] - z0).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.05, "the base moved {worst} m vertically");
    eprintln!("{}: base height within {worst:.4} m", run.name);
}

fn check_balanced(run: &scenario::Run) {
    assert!(run.failure.is_none(), "{:?}", run.failure);
    // The simulated CoM stays inside the polygon at κ(t) shrunk by δ_s, up to the slack of the
    // CoM rows integrated over a period and 1 mm of servo tracking error.
    let mut min_margin = f64::INFINITY;
    for s in &run.samples {
        let tolerance = s.slack * run.control_dt + 1e-3;
        let margin = s.depth - run.delta_s + tolerance;
        min_margin = min_margin.min(margin);
        assert!(
            margin >= 0.0,
            "t = {:.3}: CoM {:?} at depth {:.4} m in the polygon (delta_s {})",
            s.t,
            s.com,
            s.depth,
            run.delta_s
        );
    }
    eprintln!(
        "{}: smallest CoM margin {min_margin:.4} m (tolerance included)",
        run.name
    );
}

#[test]
fn section7_removes_the_right_foot_with_the_force_law() {
    section7("position");
}

#[test]
fn section7_under_torque_control() {
    section7("torque");
}

#[test]
fn section7_with_polygons_from_the_measured_placements() {
    // Each phase's polygon from where the touching contacts are at the phase's start, computed
    // inside that control period, under torque control: the same checks hold.
    let mut sc = scenario_in("section7_three_contacts.toml", "torque");
    sc.file.controller.polygon_placements = Some("measured".into());
    let run = section7_checks(&sc);
    assert_eq!(run.polygon_times.len(), 5, "{:?}", run.polygon_times);
    assert!(run
        .polygon_times
        .iter()
        .all(|p| p.measured && p.solves >= 4 && p.seconds > 0.0));
}

fn section7(control: &str) {
    let sc = scenario_in("section7_three_contacts.toml", control);
    let run = section7_checks(&sc);
    assert!(run.polygon_times.iter().all(|p| !p.measured));
}

fn section7_checks(sc: &scenario::Scenario) -> scenario::Run {
    let run = scenario::run(sc).unwrap();
    check_standing(&run);
    let mg = run.mass * run.gravity;
    let right = run
        .removals
        .iter()
        .find(|r| r.contact == "right_foot")
        .expect("the right foot's removal reached kappa = 1");
    assert!(
        right.measured < 0.05 * mg,
        "right foot at kappa = 1: {} N measured, 5% of m g is {} N",
        right.measured,
        0.05 * mg
    );
    assert!(
        right.commanded.abs() < 1e-6 * mg,
        "the force law leaves nothing on it: {}",
        right.commanded
    );
    assert!(right.dropped_by_controller);
    // During that removal the force law holds on the controller's force: f <= m g (1 - kappa).
    for s in run.samples.iter().filter(|s| s.phase == 1) {
        assert!(
            s.commanded[0] <= mg * (1.0 - s.kappa) + 1e-6 * mg,
            "t = {}: {} N above m g (1 - kappa)",
            s.t,
            s.commanded[0]
        );
    }
    // Every removal reached kappa = 1 and the contact left the controller.
    assert_eq!(run.removals.len(), 3);
    for r in &run.removals {
        let after = run.samples.iter().find(|s| s.t > r.t + 1e-9).unwrap();
        let i = run.contacts.iter().position(|c| c == &r.contact).unwrap();
        assert!(
            !after.active[i]
                || after.phase
                    != run
                        .samples
                        .iter()
                        .find(|s| (s.t - r.t).abs() < 1e-9)
                        .unwrap()
                        .phase
        );
    }
    eprintln!("removals: {:?}", run.removals);
    eprintln!(
        "timing: {:?}, {:.2}x real time",
        run.timing,
        run.real_time_factor()
    );
    run
}

#[test]
fn fig9_lifts_the_right_foot_without_jolting_the_left() {
    fig9("position");
}

#[test]
fn fig9_under_torque_control() {
    fig9("torque");
}

fn fig9(control: &str) {
    let sc = scenario_in("fig9_lift_right_foot.toml", control);
    let run = scenario::run(&sc).unwrap();
    check_standing(&run);
    let mg = run.mass * run.gravity;
    let (left, right) = (0, 1);
    let r = &run.removals[0];
    assert!(
        r.measured < 0.05 * mg,
        "right foot at kappa = 1: {} N",
        r.measured
    );
    // Lifting moves no other contact's force by more than 10% of m g in one control period.
    let lift = run
        .phase_names
        .iter()
        .position(|p| p == "lift right_foot")
        .unwrap();
    let in_lift: Vec<&scenario::Sample> = run.samples.iter().filter(|s| s.phase >= lift).collect();
    let mut worst: f64 = 0.0;
    for w in in_lift.windows(2) {
        worst = worst.max((w[1].measured[left] - w[0].measured[left]).abs());
    }
    assert!(
        worst < 0.1 * mg,
        "the left foot's force jumped by {worst} N in one period"
    );
    // The foot is off the floor at the end, the left foot holds the whole weight.
    let last = run.samples.last().unwrap();
    assert!(
        last.measured[right].abs() < 1e-9,
        "{}",
        last.measured[right]
    );
    assert!(
        (last.measured[left] - mg).abs() < 0.05 * mg,
        "{} vs {mg}",
        last.measured[left]
    );
    let mut data = rbd::Data::new(&sc.model);
    rbd::forward_kinematics(&sc.model, &mut data, &last.q).unwrap();
    let sole = rbd::frame_placement(&sc.model, &data, sc.model.frame_id("r_sole").unwrap());
    assert!(
        sole.translation.z > 0.04,
        "the right sole is {} m up",
        sole.translation.z
    );
    eprintln!("largest one-period change of the left foot's force while lifting: {worst:.1} N ({:.2}% of m g)", 100.0 * worst / mg);
}

#[test]
fn the_log_is_a_valid_mcap_with_every_period() {
    let sc = scenario::Scenario::read(&asset("fig9_lift_right_foot.toml")).unwrap();
    let mut run = scenario::run(&sc).unwrap();
    run.samples.truncate(200);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run.mcap");
    scenario::write_mcap(&run, &sc, &out).unwrap();
    let bytes = std::fs::read(&out).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    let topics: std::collections::BTreeSet<String> =
        summary.channels.values().map(|c| c.topic.clone()).collect();
    for t in [
        "/stancekit/joint_states",
        "/stancekit/com",
        "/stancekit/contact_forces",
        "/stancekit/kappa",
        "/stancekit/polygon",
        "/view/polygon",
        "/stancekit/events",
    ] {
        assert!(topics.contains(t), "{t} missing");
    }
    for t in [
        "/tf",
        "/view/robot",
        "/view/environment",
        "/view/forces",
        "/view/com",
    ] {
        assert!(topics.contains(t), "{t} missing");
    }
    // The default log (numbers on the 2^-16 grid) and the exact one: the same frames, within
    // the grid's rounding over the chain of links, and every digit.
    let exact = dir.path().join("run.exact.mcap");
    scenario::write_mcap_as(&run, &sc, &exact, scenario::LogEncoding::ProtobufExact).unwrap();
    let exact_bytes = std::fs::read(&exact).unwrap();
    assert!(
        exact_bytes.len() > bytes.len() * 3 / 2,
        "rounding makes the log compress: {} vs {} bytes",
        bytes.len(),
        exact_bytes.len()
    );
    for (bytes, tolerance, on_grid) in [(&bytes, 2e-4, true), (&exact_bytes, 1e-9, false)] {
        let mut off_grid = 0usize;
        let grid = |x: f64| (x * 65_536.0).fract() != 0.0;
        let mut count = 0;
        // Every link frame's parent and its transform at the first period; the robot's entities.
        let mut first: std::collections::BTreeMap<
            String,
            (String, foxglove::schemas::FrameTransform),
        > = std::collections::BTreeMap::new();
        let mut robot_frames: Vec<String> = Vec::new();
        let mut tf_messages = 0;
        for m in mcap::MessageStream::new(bytes).unwrap() {
            let m = m.unwrap();
            match m.channel.topic.as_str() {
                "/stancekit/contact_forces" => {
                    let v =
                        <scenario::proto::ContactForces as prost::Message>::decode(m.data.as_ref())
                            .unwrap();
                    assert_eq!(v.names.len(), 2);
                    assert_eq!(v.measured.len(), 2);
                    count += 1;
                }
                "/tf" => {
                    tf_messages += 1;
                    let v = <foxglove::schemas::FrameTransforms as prost::Message>::decode(
                        m.data.as_ref(),
                    )
                    .unwrap();
                    for t in v.transforms {
                        let (tr, r) = (t.translation.unwrap(), t.rotation.unwrap());
                        // The welded links' transforms (the first message, once) keep their
                        // digits; the moving ones are on the grid.
                        if tf_messages > 1 {
                            off_grid += [tr.x, tr.y, tr.z, r.x, r.y, r.z, r.w]
                                .into_iter()
                                .filter(|&x| grid(x))
                                .count();
                        }
                        first
                            .entry(t.child_frame_id.clone())
                            .or_insert((t.parent_frame_id.clone(), t));
                    }
                }
                "/view/robot" => {
                    let v =
                        <foxglove::schemas::SceneUpdate as prost::Message>::decode(m.data.as_ref())
                            .unwrap();
                    assert!(!v.entities.is_empty());
                    robot_frames.extend(v.entities.into_iter().map(|e| e.frame_id));
                }
                _ => {}
            }
        }
        assert_eq!(count, 200);
        // One /tf of the welded links, then one per period.
        assert_eq!(tf_messages, 201);
        // The left sole's world pose by composing /tf from the world equals the kinematics at q.
        let compose = |frame: &str| {
            let mut x = rbd::spatial::Se3::identity();
            let mut f = frame.to_owned();
            let mut hops = 0;
            while f != "world" {
                let (parent, t) = first.get(&f).unwrap_or_else(|| panic!("{f} has no parent"));
                let (tr, r) = (t.translation.unwrap(), t.rotation.unwrap());
                let local = rbd::spatial::Se3::from_quaternion(
                    &nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                        r.w, r.x, r.y, r.z,
                    )),
                    nalgebra::Vector3::new(tr.x, tr.y, tr.z),
                );
                x = local.compose(&x);
                f.clone_from(parent);
                hops += 1;
                assert!(hops < 100, "a cycle through {frame}");
            }
            x
        };
        for f in &robot_frames {
            compose(f);
        }
        let sole = sc.model.link("l_sole").expect("l_sole");
        let mut data = rbd::Data::new(&sc.model);
        rbd::forward_kinematics(&sc.model, &mut data, &run.samples[0].q).unwrap();
        let want = rbd::frame_placement(&sc.model, &data, sole);
        let got = compose("l_sole");
        assert!(
            (got.translation - want.translation).norm() < tolerance
                && (got.rotation - want.rotation).amax() < tolerance,
            "{:?} vs {:?}",
            got.translation,
            want.translation
        );
        if on_grid {
            assert_eq!(off_grid, 0, "every transform on the grid");
        } else {
            assert!(off_grid > 0, "the exact log keeps its digits");
        }
    }
    // The JSON log (format version 1) is still there behind its option.
    let json = dir.path().join("run.json.mcap");
    scenario::write_mcap_as(&run, &sc, &json, scenario::LogEncoding::Json).unwrap();
    let bytes = std::fs::read(&json).unwrap();
    let mut count = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == "/stancekit/contact_forces" {
            let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            assert_eq!(v["names"].as_array().unwrap().len(), 2);
            count += 1;
        }
    }
    assert_eq!(count, 200);
    std::fs::remove_file(&json).unwrap();
    std::fs::remove_file(&exact).unwrap();
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["run.mcap".to_owned()], "no temporary file left");
}

#[test]
fn a_failing_run_stops_with_the_reason_and_still_logs() {
    // Servos too weak to carry the robot and no feed-forward torque: it collapses; the run stops
    // and says why.
    let path = asset("fig9_lift_right_foot.toml");
    let text: String = std::fs::read_to_string(&path)
        .unwrap()
        .lines()
        .map(|l| {
            if l.starts_with("kp =") {
                "kp = 2.0\nfeedforward = false"
            } else if l.starts_with("kd =") {
                "kd = 0.5"
            } else {
                l
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let sc = scenario::Scenario::from_bytes(&path, text.into_bytes()).unwrap();
    let run = scenario::run(&sc).unwrap();
    let why = run.failure.clone().expect("the robot falls");
    assert!(why.contains("fell"), "{why}");
    assert!(!run.samples.is_empty());
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("failed.mcap");
    scenario::write_mcap(&run, &sc, &out).unwrap();
    let bytes = std::fs::read(&out).unwrap();
    let mut stopped = false;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == "/stancekit/events" {
            stopped |= String::from_utf8_lossy(&m.data).contains("run stopped");
        }
    }
    assert!(stopped, "the log ends with the reason");
}

fn error_of(edit: &dyn Fn(String) -> String) -> String {
    let path = asset("fig9_lift_right_foot.toml");
    let text = edit(std::fs::read_to_string(&path).unwrap());
    scenario::Scenario::from_bytes(&path, text.into_bytes())
        .unwrap_err()
        .to_string()
}

#[test]
fn bad_scenario_files_name_the_file_line_and_field() {
    let e = error_of(&|t| t.replace("duration = 3.0", "duration = -3.0"));
    assert!(
        e.contains("fig9_lift_right_foot.toml:")
            && e.contains("phases[0].duration")
            && e.contains("-3"),
        "{e}"
    );
    let e = error_of(&|t| {
        t.replace(
            "contact = \"right_foot\"\nduration = 3.0",
            "contact = \"rigth_foot\"\nduration = 3.0",
        )
    });
    assert!(
        e.contains("phases[0].contact") && e.contains("rigth_foot"),
        "{e}"
    );
    let e = error_of(&|t| t.replace("frame = \"r_sole\"", "frame = \"r_soul\""));
    assert!(
        e.contains("contacts[1].frame") && e.contains("r_soul"),
        "{e}"
    );
    let e = error_of(&|t| t.replace("shape = \"box\"", "shape = \"cone\""));
    assert!(
        e.contains("environment[0].shape") && e.contains("cone"),
        "{e}"
    );
    let e = error_of(&|t| t.replace("friction = 0.8", "friction = 0.8\nfrition = 1.0"));
    assert!(e.contains("frition"), "unknown fields are refused: {e}");
    let e = error_of(&|t| t.replace("control_dt = 0.005", "control_dt = 0.006"));
    assert!(
        e.contains("simulation.control_dt") && e.contains("multiple"),
        "{e}"
    );
    let e = error_of(&|t| {
        t.replace("action = \"lift\"", "action = \"lift\"\nforce_law = true")
            .replace("action = \"remove\"", "action = \"hold\"")
    });
    assert!(
        e.contains("phases[2].contact") && e.contains("still active"),
        "{e}"
    );
    let e = error_of(&|t| {
        t.replace(
            "robot = \"../robots/stancekit_humanoid.urdf\"",
            "robot = \"../robots/missing.urdf\"",
        )
    });
    assert!(e.contains("robot") && e.contains("missing.urdf"), "{e}");
    let e = error_of(&|t| {
        t.replace(
            "size = [0.24, 0.14]     # m, the sole",
            "size = [0.24, \"wide\"]",
        )
    });
    assert!(
        e.contains("fig9_lift_right_foot.toml:") && e.contains("contacts[0].size"),
        "{e}"
    );
}

#[test]
fn section5_establishes_the_hand_by_impedance_and_climbs_a_step() {
    section5("position");
}

#[test]
fn section5_under_torque_control() {
    section5("torque");
}

fn section5(control: &str) {
    let sc = scenario_in("section5_stairs_handrail.toml", control);
    let run = scenario::run(&sc).unwrap();
    check_balanced(&run);
    let mg = run.mass * run.gravity;
    let c = |name: &str| run.contacts.iter().position(|c| c == name).unwrap();
    let phase = |name: &str| run.phase_names.iter().position(|p| p == name).unwrap();
    // The impedance task presses the palm on the rail until the measured force is its objective.
    let end_of_approach = run
        .samples
        .iter()
        .rfind(|s| s.phase == phase("establish hand_0"))
        .unwrap();
    let hand = end_of_approach.measured[c("hand_0")];
    // Under torque control the objective is also pushed as a feed-forward (the runner's press).
    assert!(
        (hand - 30.0).abs() < 5.0,
        "the palm presses with {hand} N for an objective of 30 N"
    );
    // Morphing to the 90% interpolate limits the hand to 10% of m g in the controller, and the rail
    // feels about that (the servos' lag allowed for) from then on.
    let limited: Vec<&scenario::Sample> = run
        .samples
        .iter()
        .filter(|s| {
            s.phase > phase("remove hand_0") && s.t > run.phase_starts[phase("remove hand_0")] + 2.5
        })
        .collect();
    for s in &limited {
        assert!(
            s.commanded[c("hand_0")] <= 0.1 * mg + 1e-6 * mg,
            "t = {}: {} N commanded",
            s.t,
            s.commanded[c("hand_0")]
        );
    }
    let mean: f64 =
        limited.iter().map(|s| s.measured[c("hand_0")]).sum::<f64>() / limited.len() as f64;
    assert!(mean < 0.12 * mg, "the rail carries {mean} N on average");
    // Each foot left its floor contact unloaded at kappa = 1.
    for r in &run.removals {
        assert!(
            r.measured < 0.05 * mg,
            "{} at kappa = 1: {} N",
            r.contact,
            r.measured
        );
    }
    assert_eq!(run.removals.len(), 2);
    // Both feet end on the step, the base 0.10 m higher.
    let last = run.samples.last().unwrap();
    let on_step = last.measured[c("left_foot_1")] + last.measured[c("right_foot_1")];
    assert!(
        last.measured[c("left_foot_1")] > 0.1 * mg && last.measured[c("right_foot_1")] > 0.05 * mg,
        "{:?}",
        last.measured
    );
    assert!(
        (on_step + last.measured[c("hand_0")] - mg).abs() < 0.05 * mg,
        "{on_step} N on the step"
    );
    let rise = last.q[2] - run.samples[0].q[2];
    assert!((rise - 0.10).abs() < 0.03, "the base rose {rise} m");
    eprintln!("hand at the end of the approach {hand:.1} N; mean rail force once limited {mean:.1} N; removals {:?}", run.removals);
}

#[test]
fn side_views_show_the_robot_standing_at_each_phase_start() {
    let sc = scenario::Scenario::read(&asset("fig9_lift_right_foot.toml")).unwrap();
    let run = scenario::run(&sc).unwrap();
    let views = scenario::snapshots(&run, &sc);
    let phases: std::collections::BTreeSet<usize> = run.samples.iter().map(|s| s.phase).collect();
    assert_eq!(views.len(), phases.len() + 1, "one per phase and the end");
    let shapes = sc
        .model
        .collisions
        .iter()
        .filter(|c| !matches!(c.geometry, rbd::Geometry::Mesh { .. }))
        .count();
    for v in &views {
        assert_eq!(v.robot.len(), shapes, "{}", v.label);
        let z: Vec<f64> = v.robot.iter().flatten().map(|p| p[1]).collect();
        let (lo, hi) = (
            z.iter().copied().fold(f64::INFINITY, f64::min),
            z.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        );
        // Standing on the floor (z = 0) at a humanoid's height.
        assert!(
            lo.abs() < 0.03 && (1.0..2.0).contains(&hi),
            "{}: z from {lo} to {hi}",
            v.label
        );
    }
    assert_eq!(views.last().unwrap().label, "end");
}

#[test]
fn endless_or_absurd_scenarios_are_refused_naming_the_field() {
    for (from, to, field) in [
        ("duration = 3.0", "duration = 1e9", "duration"),
        (
            "physics_dt = 0.0025",
            "physics_dt = 5e-15",
            "simulation.physics_dt",
        ),
        (
            "size = [3.0, 3.0, 0.1]",
            "size = [1e308, 3.0, 0.1]",
            "environment[0].size[0]",
        ),
    ] {
        let e = error_of(&|t| t.replacen(from, to, 1));
        assert!(e.contains(field) && e.contains("must be between"), "{e}");
    }
}

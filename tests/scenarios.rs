//! Whole pipelines across crates: stance files -> polygons, force-restricted families.

use std::path::PathBuf;

fn assets() -> Vec<PathBuf> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/stances");
    let paths = files::stance_files(std::path::Path::new(dir)).unwrap();
    paths
}

/// Every shipped stance reads, converts to JSON and back unchanged, and gives a converged polygon
/// whose inner approximation lies in its outer one.
#[test]
fn every_asset_gives_a_converged_bracketed_polygon_from_toml_and_json() {
    let paths = assets();
    assert!(paths.len() >= 4, "{paths:?}");
    for path in paths {
        let stance = files::read_stance(&path).unwrap();
        let json = files::to_string(&stance, files::Format::Json).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let json_path = dir.path().join("stance.json");
        files::write_atomic(&json_path, json.as_bytes()).unwrap();
        let back = files::read_stance(&json_path).unwrap();
        assert_eq!(back, stance);
        let settings = polygon::Settings::default();
        let a = polygon::compute(&stance, &settings).unwrap().unwrap();
        let b = polygon::compute(&back, &settings).unwrap().unwrap();
        assert_eq!(a, b, "{}: same input, same output", stance.name);
        assert!(a.converged && a.outer_area - a.area < settings.precision);
        assert!(a.max_gap_distance <= settings.effective_distance_tolerance());
        let outer = a.outer().unwrap();
        for v in &a.vertices {
            assert!(
                outer.signed_distance(v) > -1e-7,
                "{}: {v} outside outer",
                stance.name
            );
        }
    }
}

/// Paper eq. 9 on the stairs: limiting the gripper's force shrinks the polygon monotonically from
/// the full polygon (gamma large) to the polygon without the gripper (gamma = 0).
#[test]
fn stairs_gripper_force_limits_interpolate_between_p_d_and_p_s() {
    let path = assets()
        .into_iter()
        .find(|p| p.ends_with("stairs_handrail.toml"))
        .unwrap();
    let stance = files::read_stance(&path).unwrap();
    let gripper = stance.contact_index("left_gripper").unwrap();
    let settings = polygon::Settings::default();
    let gammas = [0.0, 0.05, 0.1, 0.2, 0.5, 5.0];
    let polys = polygon::force_limited(&stance, gripper, &gammas, &settings).unwrap();
    let areas: Vec<f64> = polys.iter().map(|p| p.as_ref().unwrap().area).collect();
    for w in areas.windows(2) {
        assert!(w[0] <= w[1] + settings.precision, "{areas:?}");
    }
    let p_s = polygon::compute(&stance, &settings).unwrap().unwrap();
    let p_d = polygon::compute(&stance.without_contact(gripper), &settings)
        .unwrap()
        .unwrap();
    assert!((areas[0] - p_d.area).abs() < 1e-9);
    assert!((areas[5] - p_s.area).abs() < settings.precision);
    assert!(p_d.area < p_s.area, "the gripper must enlarge the polygon");
    // Every restricted polygon lies within P_s's outer approximation.
    let outer = p_s.outer().unwrap();
    for p in polys.iter().flatten() {
        for v in &p.vertices {
            assert!(outer.signed_distance(v) > -1e-6);
        }
    }
}

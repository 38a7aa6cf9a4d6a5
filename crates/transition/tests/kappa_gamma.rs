//! The kappa-gamma relation on a shipped stance and on a stance written here.

use geom::{Contact, Point3, Stance};
use polygon::Settings;
use transition::{kappa_for_area, kappa_gamma, TransitionError};

fn stairs() -> Stance {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/stances/stairs_handrail.toml"
    );
    files::read_stance(std::path::Path::new(p)).unwrap()
}

#[test]
fn endpoints_and_area_matching() {
    let s = stairs();
    let t = kappa_gamma(
        &s,
        "left_gripper",
        &[0.0, 0.1, 0.3, 0.6, 5.0],
        &Settings::default(),
    )
    .unwrap();
    assert!(t.p_d.area < t.p_s.area);
    // gamma = 0 is the stance without the contact: kappa = 1 exactly.
    assert!((t.rows[0].kappa - 1.0).abs() < 1e-9, "{}", t.rows[0].kappa);
    // gamma = 5 (the file's own limit): the full polygon, kappa near 0.
    assert!(t.rows[4].kappa < 0.02, "{}", t.rows[4].kappa);
    for r in &t.rows {
        // Inside the morph's range the bisection matches the area to round-off.
        assert!(
            (r.morph_area - r.restricted_area).abs() < 1e-6 || r.kappa == 0.0 || r.kappa == 1.0,
            "{r:?}"
        );
        assert!((0.0..=1.0).contains(&r.kappa));
    }
    // More force allowed, less morphing needed.
    for w in t.rows.windows(2) {
        assert!(w[1].kappa <= w[0].kappa + 1e-9);
    }
}

#[test]
fn errors_name_the_problem() {
    let s = stairs();
    assert!(matches!(
        kappa_gamma(&s, "tail", &[0.5], &Settings::default()),
        Err(TransitionError::NoSuchContact(_))
    ));
    // One foot alone: without it there is no equilibrium.
    let one = Stance {
        name: "one".into(),
        mass: 50.0,
        gravity: 9.81,
        contacts: vec![Contact::flat_rectangle(
            "foot",
            Point3::origin(),
            0.2,
            0.1,
            0.7,
        )],
        com_bounds: vec![],
    };
    assert!(matches!(
        kappa_gamma(&one, "foot", &[0.5], &Settings::default()),
        Err(TransitionError::NoPolygon { .. })
    ));
}

#[test]
fn kappa_for_area_clamps_outside_the_range() {
    let s = stairs();
    let t = kappa_gamma(&s, "left_gripper", &[0.2], &Settings::default()).unwrap();
    assert_eq!(kappa_for_area(&t.morph, 10.0).unwrap().0, 0.0);
    assert_eq!(kappa_for_area(&t.morph, 0.0).unwrap().0, 1.0);
}

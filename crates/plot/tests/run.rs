//! The run figure with its strip of side views.

#[test]
fn the_run_figure_has_a_side_view_per_snapshot() {
    let path = std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/scenarios/fig9_lift_right_foot.toml"
    ));
    let sc = scenario::Scenario::read(path).unwrap();
    let mut run = scenario::run(&sc).unwrap();
    run.samples.truncate(300);
    let views = scenario::snapshots(&run, &sc);
    assert!(views.len() >= 2);
    let with = plot::run_svg(&run, &views).unwrap();
    let without = plot::run_svg(&run, &[]).unwrap();
    for v in &views {
        assert!(with.contains(&format!("t = {:.2} s", v.t)), "{}", v.label);
    }
    assert!(!without.contains("t = 0.00 s"));
    // Every outline is a filled polygon of the strip.
    let outlines: usize = views
        .iter()
        .map(|v| v.robot.len() + v.environment.len())
        .sum();
    assert!(with.matches("<polygon").count() >= outlines);
}

/// A run that stopped at once, and polygons far beyond any chart, still draw (no panic).
#[test]
fn empty_and_absurd_runs_draw() {
    let path = std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/scenarios/fig9_lift_right_foot.toml"
    ));
    let sc = scenario::Scenario::read(path).unwrap();
    let mut run = scenario::run(&sc).unwrap();
    run.samples.truncate(2);
    for s in &mut run.samples {
        s.polygon = vec![[1e308, 0.0], [-1e308, 1e308], [0.0, -1e308]];
    }
    assert!(plot::run_svg(&run, &scenario::snapshots(&run, &sc))
        .unwrap()
        .starts_with("<svg"));
    run.samples.clear();
    assert!(plot::run_svg(&run, &[]).unwrap().starts_with("<svg"));
}

//! `polygon/compute/<stance>` for every stance in assets/stances, one thread, precision 1e-3 m².
//! Also `polygon/compute_1e-4/<stance>` at the tighter precision, and
//! `polygon/circle_cones/<stance>` for the stances with circular CoM bounds, with the circles in
//! every SOCP (`circles_in_closed_form = false`, the paper's formulation) for comparison, and
//! `polygon/compute_clarabel/<stance>` with Clarabel for every direction (the solver of record)
//! beside the default dual interior-point solver, and `polygon/compute_dual/<stance>` with the
//! dual solver for the stances the default answers in closed form (one horizontal plane).
//! `polygon/compute_limited/<stance>`: stances with limits on every contact (`limited_four_contacts`
//! and the ramp's `ramp_limited` and `ramp_bilateral_hand`, see `benches/support/stances.rs`),
//! and `polygon/compute_limited_1e-4/<stance>` at 1e-4 m² with up to 2,000 refinement steps
//! (`limited_four_contacts` needs 305, more than the default 200 allow).
//! Every group checks first that each of its polygons reaches its precision (`converged`).
//! `polygon/support/<case>/<solver>`: one support direction (a turning one each iteration) of
//! two flat feet (8 points) and of four contacts of 4 points each with force and torque limits
//! (16 points), by the default (`auto`: the closed form on the feet), the dual solver and
//! Clarabel.

use criterion::{criterion_group, criterion_main, Criterion};

#[path = "../support/stances.rs"]
mod stances;

fn stances() -> Vec<geom::Stance> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/stances");
    let paths = files::stance_files(std::path::Path::new(dir)).expect("assets/stances");
    paths
        .iter()
        .map(|p| files::read_stance(p).expect("valid asset"))
        .collect()
}

/// `group/<stance>` for every stance: the whole polygon with `settings`.
fn bench_group(
    c: &mut Criterion,
    group: &str,
    samples: usize,
    stances: &[geom::Stance],
    settings: &polygon::Settings,
) {
    let mut g = c.benchmark_group(group);
    g.sample_size(samples);
    for s in stances {
        let p = polygon::compute(s, settings)
            .expect("ok")
            .expect("balanced");
        assert!(p.converged, "{group}/{}: not converged", s.name);
        g.bench_function(s.name.as_str(), |b| {
            b.iter(|| {
                polygon::compute(std::hint::black_box(s), settings)
                    .expect("ok")
                    .expect("balanced")
            });
        });
    }
    g.finish();
}

fn bench_polygon(c: &mut Criterion) {
    let stances = stances();
    for (group, precision) in [("polygon/compute", 1e-3), ("polygon/compute_1e-4", 1e-4)] {
        let settings = polygon::Settings {
            precision,
            ..Default::default()
        };
        bench_group(c, group, 30, &stances, &settings);
    }
    let settings = polygon::Settings {
        solver: polygon::SupportSolver::Clarabel,
        ..Default::default()
    };
    bench_group(c, "polygon/compute_clarabel", 20, &stances, &settings);
    // The stances the closed form takes (one horizontal plane), by the dual solver as well.
    let flat: Vec<geom::Stance> = stances
        .iter()
        .filter(|s| {
            polygon::compute(s, &polygon::Settings::default())
                .ok()
                .flatten()
                .is_some_and(|p| p.closed_form_solves > 0)
        })
        .cloned()
        .collect();
    let settings = polygon::Settings {
        solver: polygon::SupportSolver::Dual,
        ..Default::default()
    };
    bench_group(c, "polygon/compute_dual", 30, &flat, &settings);
    // Limits on every contact: four contacts, and two variants of the ramp.
    let mut limited = vec![stances::limited_four_contacts()];
    if let Some(ramp) = stances.iter().find(|s| s.name == "three_contacts_ramp") {
        limited.extend(stances::limited_three_contacts(ramp));
    }
    bench_group(
        c,
        "polygon/compute_limited",
        20,
        &limited,
        &polygon::Settings::default(),
    );
    let settings = polygon::Settings {
        precision: 1e-4,
        max_iterations: 2000,
        ..Default::default()
    };
    bench_group(c, "polygon/compute_limited_1e-4", 20, &limited, &settings);
    bench_support(c);
    let mut g = c.benchmark_group("polygon/circle_cones");
    g.sample_size(20);
    let settings = polygon::Settings {
        circles_in_closed_form: false,
        ..Default::default()
    };
    for s in stances.iter().filter(|s| {
        s.com_bounds
            .iter()
            .any(|b| matches!(b, geom::ComBound::Circle { .. }))
    }) {
        g.bench_function(s.name.as_str(), |b| {
            b.iter(|| {
                polygon::compute(std::hint::black_box(s), &settings)
                    .expect("ok")
                    .expect("balanced")
            });
        });
    }
    g.finish();
}

fn bench_support(c: &mut Criterion) {
    let cases = [
        (
            "two_flat_feet",
            geom::Stance::flat_feet(0.2, 0.24, 0.14, 0.7),
        ),
        ("limited_four_contacts", stances::limited_four_contacts()),
    ];
    for (name, stance) in &cases {
        let mut g = c.benchmark_group(format!("polygon/support/{name}"));
        g.sample_size(50);
        for (label, solver) in [
            ("auto", polygon::SupportSolver::Auto),
            ("dual", polygon::SupportSolver::Dual),
            ("clarabel", polygon::SupportSolver::Clarabel),
        ] {
            let settings = polygon::Settings {
                solver,
                ..Default::default()
            };
            let mut problem = polygon::SupportProblem::new(stance, &settings).expect("valid");
            let mut angle = 0.0f64;
            g.bench_function(label, |b| {
                b.iter(|| {
                    angle += 0.618;
                    problem
                        .support(geom::Vector2::new(angle.cos(), angle.sin()))
                        .expect("ok")
                        .expect("balanced")
                });
            });
            eprintln!(
                "{name}/{label}: {} directions, {} by Clarabel",
                problem.solves(),
                problem.fallbacks()
            );
        }
        g.finish();
    }
}

criterion_group!(benches, bench_polygon);
criterion_main!(benches);

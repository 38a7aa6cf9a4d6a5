//! `polygon/compute/<stance>` for every stance in assets/stances, one thread, precision 1e-3 m².
//! Also `polygon/compute_1e-4/<stance>` at the tighter precision, and
//! `polygon/circle_cones/<stance>` for the stances with circular CoM bounds, with the circles in
//! every SOCP (`circles_in_closed_form = false`, the paper's formulation) for comparison.

use criterion::{criterion_group, criterion_main, Criterion};

fn stances() -> Vec<geom::Stance> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/stances");
    let paths = files::stance_files(std::path::Path::new(dir)).expect("assets/stances");
    paths
        .iter()
        .map(|p| files::read_stance(p).expect("valid asset"))
        .collect()
}

fn bench_polygon(c: &mut Criterion) {
    let stances = stances();
    for (group, precision) in [("polygon/compute", 1e-3), ("polygon/compute_1e-4", 1e-4)] {
        let mut g = c.benchmark_group(group);
        g.sample_size(30);
        let settings = polygon::Settings {
            precision,
            ..Default::default()
        };
        for s in &stances {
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

criterion_group!(benches, bench_polygon);
criterion_main!(benches);

//! `morph/between/25x50`, `morph/at/50`, `morph/kinematics/50`: building a 25-to-50-vertex morph
//! (the paper's 0.67 s case) and evaluating it at one kappa.

use criterion::{criterion_group, criterion_main, Criterion};
use geom::{ConvexPolygon, Point2};
use morph::{Frame, Morph};

fn ellipse(n: usize, rx: f64, ry: f64, cx: f64) -> ConvexPolygon {
    #[allow(clippy::cast_precision_loss)]
    let pts: Vec<Point2<f64>> = (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64 + 0.1;
            Point2::new(cx + rx * a.cos(), ry * a.sin())
        })
        .collect();
    ConvexPolygon::hull(&pts).expect("ellipse")
}

fn bench_morph(c: &mut Criterion) {
    let start = ellipse(25, 0.35, 0.25, 0.0);
    let target = ellipse(50, 0.25, 0.3, 0.05);
    c.bench_function("morph/between/25x50", |b| {
        b.iter(|| {
            Morph::between(std::hint::black_box(&start), std::hint::black_box(&target))
                .expect("morph")
        });
    });
    let m = Morph::between(&start, &target).expect("morph");
    c.bench_function("morph/at/50", |b| {
        b.iter(|| m.at(std::hint::black_box(0.4)).expect("at"))
    });
    let mut frame = Frame::new(&m);
    let com = Point2::new(0.02, 0.01);
    c.bench_function("morph/kinematics/50", |b| {
        b.iter(|| {
            m.evaluate(std::hint::black_box(0.4), 0.1, 0.01, &com, &mut frame)
                .expect("evaluate")
        });
    });
}

criterion_group!(benches, bench_morph);
criterion_main!(benches);

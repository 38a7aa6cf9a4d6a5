//! `qp/goldfarb_idnani/<n>x<me>x<mi>`: a dense QP of whole-body-controller size (as in
//! shared/DEPENDENCIES: 92 variables, 40 equalities, 100 inequalities), cold and with the
//! previous active set as the hint.

#[path = "../../tests/support/rng.rs"]
mod rng;
use rng::Rng;

use criterion::{criterion_group, criterion_main, Criterion};

fn bench_qp(c: &mut Criterion) {
    let (n, me, mi) = (92, 40, 100);
    let mut rng = Rng(7);
    let m: Vec<f64> = (0..n * n).map(|_| rng.symmetric()).collect();
    let mut h = vec![0.0; n * n];
    for i in 0..n {
        for k in 0..n {
            h[i * n + k] = (0..n).map(|r| m[r * n + i] * m[r * n + k]).sum::<f64>()
                + if i == k { 1e-3 } else { 0.0 };
        }
    }
    let g: Vec<f64> = (0..n).map(|_| rng.symmetric()).collect();
    let x0: Vec<f64> = (0..n).map(|_| rng.symmetric()).collect();
    let a_eq: Vec<f64> = (0..me * n).map(|_| rng.symmetric()).collect();
    let b_eq: Vec<f64> = (0..me)
        .map(|i| (0..n).map(|k| a_eq[i * n + k] * x0[k]).sum())
        .collect();
    let a_in: Vec<f64> = (0..mi * n).map(|_| rng.symmetric()).collect();
    let b_in: Vec<f64> = (0..mi)
        .map(|i| {
            (0..n).map(|k| a_in[i * n + k] * x0[k]).sum::<f64>() - 0.5 * (rng.symmetric() + 1.0)
        })
        .collect();
    let problem = qp::Qp {
        h: &h,
        g: &g,
        a_eq: &a_eq,
        b_eq: &b_eq,
        a_in: &a_in,
        b_in: &b_in,
        lower: &[],
        upper: &[],
    };
    let mut solver = qp::Solver::new(qp::Settings::default());
    let hint = solver
        .solve_qp(&problem, &[])
        .expect("feasible")
        .active
        .clone();
    let mut group = c.benchmark_group("qp/goldfarb_idnani");
    group.bench_function(format!("{n}x{me}x{mi}/cold"), |b| {
        b.iter(|| {
            solver
                .solve_qp(std::hint::black_box(&problem), &[])
                .expect("ok")
                .objective
        })
    });
    group.bench_function(format!("{n}x{me}x{mi}/warm"), |b| {
        b.iter(|| {
            solver
                .solve_qp(std::hint::black_box(&problem), &hint)
                .expect("ok")
                .objective
        })
    });
    group.finish();
}

criterion_group!(benches, bench_qp);
criterion_main!(benches);

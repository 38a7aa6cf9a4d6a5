//! Whole-polygon time, support solves, Newton answers (from a neighbour, from a paused
//! interior-point iterate), closed-form answers, fallbacks and area per stance (assets/stances
//! and the limited four-contact stance), precision 1e-3 and 1e-4 m²:
//! `cargo run --release -p benches --example polygon_stats [name]`. The best of `RUNS` runs
//! (default 40) is printed; `RUNS=1` under `valgrind --tool=cachegrind --cache-sim=no` counts
//! instructions, steadier than times on a shared machine.
#![allow(clippy::print_stdout)] // an example: printing is its job

use std::time::Instant;

#[path = "../support/stances.rs"]
mod stances;

fn main() {
    let stances = stances::shipped_and_limited();
    println!(
        "{:<28} {:>9} {:>8} {:>7} {:>7} {:>8} {:>7} {:>9} {:>10} {:>9} {:>9}",
        "stance",
        "precision",
        "ms",
        "solves",
        "newton",
        "handoff",
        "closed",
        "fallbacks",
        "area m²",
        "gap m²",
        "converged"
    );
    for s in &stances {
        for precision in [1e-3, 1e-4] {
            // Enough refinement steps for every stance to reach the precision (the default 200
            // stops `limited_four_contacts` short of 1e-4 m²: `converged` says so).
            let settings = polygon::Settings {
                precision,
                max_iterations: 2000,
                ..Default::default()
            };
            let runs: usize = std::env::var("RUNS")
                .ok()
                .and_then(|v| v.parse().ok())
                .unwrap_or(40);
            let mut best = f64::INFINITY;
            let mut last = None;
            for _ in 0..runs {
                let t = Instant::now();
                let p = polygon::compute(s, &settings)
                    .expect("polygon")
                    .expect("balanced");
                best = best.min(t.elapsed().as_secs_f64());
                last = Some(p);
            }
            let p = last.expect("ran");
            println!(
                "{:<28} {:>9} {:>8.3} {:>7} {:>7} {:>8} {:>7} {:>9} {:>10.6} {:>9.1e} {:>9}",
                s.name,
                precision,
                best * 1e3,
                p.solves,
                p.newton_solves,
                p.handoff_solves,
                p.closed_form_solves,
                p.fallbacks,
                p.area,
                p.outer_area - p.area,
                p.converged
            );
        }
    }
}

//! Per-direction time, Newton answers and fallbacks to Clarabel of the support problem
//! for every stance in assets/stances and the `polygon` bench's limited four-contact stance:
//! `cargo run --release -p benches --example support_stats`.
#![allow(clippy::print_stdout)] // an example: printing is its job

use std::time::Instant;

#[path = "../support/stances.rs"]
mod stances;

fn main() {
    let stances = stances::shipped_and_limited();
    let directions = 2000;
    println!(
        "{:<28} {:>10} {:>10} {:>9} {:>9}",
        "stance", "dual µs", "clarabel µs", "newton", "fallbacks"
    );
    for s in &stances {
        let mut times = [0.0; 2];
        let (mut fallbacks, mut newton) = (0, 0);
        for (k, solver) in [
            polygon::SupportSolver::Dual,
            polygon::SupportSolver::Clarabel,
        ]
        .into_iter()
        .enumerate()
        {
            let settings = polygon::Settings {
                solver,
                ..Default::default()
            };
            let mut problem = polygon::SupportProblem::new(s, &settings).expect("valid");
            let start = Instant::now();
            let mut angle = 0.0f64;
            for _ in 0..directions {
                angle += 0.618;
                let _ = problem.support(geom::Vector2::new(angle.cos(), angle.sin()));
            }
            times[k] = start.elapsed().as_secs_f64() * 1e6 / f64::from(directions);
            if k == 0 {
                fallbacks = problem.fallbacks();
                newton = problem.newton_solves();
            }
        }
        println!(
            "{:<28} {:>10.1} {:>10.1} {:>9} {:>9}",
            s.name, times[0], times[1], newton, fallbacks
        );
    }
}

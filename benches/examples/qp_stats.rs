//! Prints the size and active-set statistics of the controller's QP on the `wbc` bench's
//! three-contact stance: `cargo run --release -p benches --example qp_stats`.
#![allow(clippy::print_stdout)] // an example: printing is its job

#[path = "../support/humanoid.rs"]
mod humanoid;

use geom::Vector3;
use morph::KappaProfile;
use wbc::{Controller, Settings};

fn main() {
    let s = humanoid::standing();
    let mut ctl = Controller::new(s.model, Settings::default(), humanoid::contacts(true)).unwrap();
    ctl.set_polygon(
        s.morph,
        Some(KappaProfile::linear(1.0).unwrap()),
        -0.6,
        None,
    )
    .unwrap();
    ctl.set_com_target(Some(Vector3::new(0.1, 0.0, 0.7)));
    ctl.step(s.q.as_slice(), &s.v, 0.0, &[]).unwrap();
    let c = ctl.last_qp();
    let n = c.n();
    let mut solver = qp::Solver::new(qp::Settings::default());
    let sol = solver.solve_qp(&c.view(), &[]).unwrap();
    let mi = c.b_in.len();
    let bounds = sol.active.iter().filter(|&&a| a >= mi).count();
    println!(
        "n {n}, equalities {}, rows {mi}, iterations {}, active {} ({bounds} bounds)",
        c.b_eq.len(),
        sol.iterations,
        sol.active.len()
    );
}

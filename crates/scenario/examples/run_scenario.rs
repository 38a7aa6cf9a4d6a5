//! Runs a scenario and prints what happened: `cargo run --release -p stancekit-scenario --example run_scenario -- FILE`.
#![allow(clippy::print_stdout)]
fn main() {
    let path = std::env::args().nth(1).expect("a scenario file");
    let sc =
        scenario::Scenario::read(std::path::Path::new(&path)).unwrap_or_else(|e| panic!("{e}"));
    let run = scenario::run(&sc).unwrap_or_else(|e| panic!("{e}"));
    let every = 20;
    for s in run.samples.iter().step_by(every) {
        println!("t {:6.3} ph {} k {:.3} base_z {:.4} com [{:.3} {:.3} {:.3}] ref [{:.3} {:.3}] depth {:.4} meas {:?} cmd {:?} slack {:.2e}",
            s.t, s.phase, s.kappa, s.q[2], s.com[0], s.com[1], s.com[2], s.com_ref[0], s.com_ref[1], s.depth,
            s.measured.iter().map(|x| x.round()).collect::<Vec<_>>(), s.commanded.iter().map(|x| x.round()).collect::<Vec<_>>(), s.slack);
    }
    for e in &run.events {
        println!("event {:.3}: {}", e.t, e.text);
    }
    for r in &run.removals {
        println!("removal {r:?}");
    }
    println!("failure {:?}", run.failure);
    println!("timing {:?} rtf {:.2}", run.timing, run.real_time_factor());
}

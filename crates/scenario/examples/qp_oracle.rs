//! The controller's QP of every control period of a scenario, saved or compared: the oracle for a
//! change of the controller's formulation (the same scenario must give the same QPs).
//!
//! ```text
//! cargo run --release -p scenario --example qp_oracle -- save SCENARIO.toml OUT.bin
//! cargo run --release -p scenario --example qp_oracle -- compare SCENARIO.toml OUT.bin [TOL]
//! cargo run --release -p scenario --example qp_oracle -- save-commands SCENARIO.toml OUT.bin
//! cargo run --release -p scenario --example qp_oracle -- compare-commands SCENARIO.toml OUT.bin [TOL]
//! cargo run --release -p scenario --example qp_oracle -- clarabel SCENARIO.toml EVERY
//! ```
//! `clarabel` solves every EVERY-th period's QP with this project's solver and with Clarabel
//! (`qp::reference`) and prints the largest relative differences of q̈, of the whole solution
//! (forces in the formulation's units of m g) and of the objective.
//! The `-commands` modes do the same with each period's q̈ and contact forces instead (for a
//! change that rescales the QP's variables: the problem differs, its answer must not).
//! The file holds, per period, the sizes n, m_eq, m_in (u64 little-endian) then H, g, A_eq, b_eq,
//! A_in, b_in, lower, upper (f64 little-endian). `compare` prints the largest difference of each
//! array relative to that array's largest magnitude, and exits with 1 above TOL (default 1e-12).
#![allow(clippy::print_stdout, clippy::print_stderr)] // a tool: printing is its job

use std::io::{Read, Write};

fn arrays(p: &qp::OwnedQp) -> [&[f64]; 8] {
    [
        &p.h, &p.g, &p.a_eq, &p.b_eq, &p.a_in, &p.b_in, &p.lower, &p.upper,
    ]
}

const NAMES: [&str; 8] = ["H", "g", "A_eq", "b_eq", "A_in", "b_in", "lower", "upper"];

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 4 {
        eprintln!("usage: qp_oracle save|compare SCENARIO.toml FILE [TOL]");
        std::process::exit(2);
    }
    let sc = scenario::Scenario::read(std::path::Path::new(&args[2])).expect("scenario");
    let commands = args[1].ends_with("-commands");
    let every: usize = if args[1] == "clarabel" {
        args[3].parse().expect("EVERY")
    } else {
        1
    };
    let mut qps = Vec::new();
    let mut period = 0usize;
    let mut nv = 0;
    let run = scenario::run_observed(&sc, &mut |ctl| {
        period += 1;
        nv = ctl.model().nv;
        if (period - 1) % every != 0 {
            return;
        }
        if commands {
            // A command as a one-array "QP": g holds q̈ then the contact forces (N).
            let cmd = ctl.last_command();
            let mut g = cmd.qdd.as_slice().to_vec();
            g.extend(cmd.contact_forces.iter().flat_map(|f| [f.x, f.y, f.z]));
            qps.push(qp::OwnedQp {
                h: vec![0.0; g.len() * g.len()],
                g,
                ..qp::OwnedQp::default()
            });
        } else {
            qps.push(ctl.last_qp());
        }
    })
    .expect("run");
    if let Some(f) = &run.failure {
        println!("note: the run failed: {f}");
    }
    match args[1].trim_end_matches("-commands") {
        "save" => {
            let mut out = Vec::new();
            for p in &qps {
                for m in [p.n(), p.b_eq.len(), p.b_in.len()] {
                    out.extend_from_slice(&(m as u64).to_le_bytes());
                }
                for a in arrays(p) {
                    for x in a {
                        out.extend_from_slice(&x.to_le_bytes());
                    }
                }
            }
            std::fs::File::create(&args[3])
                .and_then(|mut f| f.write_all(&out))
                .expect("write");
            println!("{} periods saved to {}", qps.len(), args[3]);
        }
        "compare" => {
            let tol: f64 = args.get(4).map_or(1e-12, |t| t.parse().expect("TOL"));
            let mut bytes = Vec::new();
            std::fs::File::open(&args[3])
                .and_then(|mut f| f.read_to_end(&mut bytes))
                .expect("read");
            let at = std::cell::Cell::new(0);
            let next = |len: usize| {
                let start = at.get();
                at.set(start + 8 * len);
                bytes[start..start + 8 * len].to_vec()
            };
            let mut worst = [0.0f64; 8];
            let mut periods = 0;
            for (i, p) in qps.iter().enumerate() {
                if at.get() >= bytes.len() {
                    println!("the saved run has {i} periods, this one {}", qps.len());
                    std::process::exit(1);
                }
                let dims: Vec<usize> = next(3)
                    .chunks(8)
                    .map(|c| {
                        usize::try_from(u64::from_le_bytes(c.try_into().expect("8 bytes")))
                            .expect("a size")
                    })
                    .collect();
                let (n, me, mi) = (dims[0], dims[1], dims[2]);
                if (n, me, mi) != (p.n(), p.b_eq.len(), p.b_in.len()) {
                    println!(
                        "period {i}: sizes {:?} against saved {:?}",
                        (p.n(), p.b_eq.len(), p.b_in.len()),
                        (n, me, mi)
                    );
                    std::process::exit(1);
                }
                let lens = if commands {
                    [n * n, n, 0, 0, 0, 0, 0, 0]
                } else {
                    [n * n, n, me * n, me, mi * n, mi, n, n]
                };
                for (k, a) in arrays(p).iter().enumerate() {
                    let saved: Vec<f64> = next(lens[k])
                        .chunks(8)
                        .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
                        .collect();
                    let scale = saved
                        .iter()
                        .filter(|x| x.is_finite())
                        .fold(1e-300f64, |m, x| m.max(x.abs()));
                    for (x, y) in a.iter().zip(&saved) {
                        let d = if x == y { 0.0 } else { (x - y).abs() / scale };
                        let d = if d.is_nan() { f64::INFINITY } else { d };
                        if d > tol && worst[k] <= tol {
                            println!("{}: first above TOL at period {i} ({d:.3e})", NAMES[k]);
                        }
                        worst[k] = worst[k].max(d);
                    }
                }
                periods += 1;
            }
            for (k, w) in worst.iter().enumerate() {
                println!("{:6} worst relative difference {w:.3e}", NAMES[k]);
            }
            let bad = worst.iter().any(|&w| w > tol);
            println!(
                "{periods} periods: {}",
                if bad { "DIFFERENT" } else { "the same" }
            );
            std::process::exit(i32::from(bad));
        }
        "clarabel" => clarabel(&qps, nv),
        other => {
            eprintln!("unknown mode {other}");
            std::process::exit(2);
        }
    }
}

fn clarabel(qps: &[qp::OwnedQp], nv: usize) {
    let tol: f64 = std::env::var("TOL").map_or(1e-10, |t| t.parse().expect("TOL"));
    let mut solver = qp::Solver::new(qp::Settings::default());
    let (mut qdd, mut all, mut objective, mut solved) = (0.0f64, 0.0f64, 0.0f64, 0);
    for (i, p) in qps.iter().enumerate() {
        let Ok(ours) = solver.solve_qp(&p.view(), &[]) else {
            println!("sample {i}: our solver finds no solution");
            continue;
        };
        let (x, ours_objective) = (ours.x.clone(), ours.objective);
        match qp::reference::solve(&p.view(), tol) {
            qp::reference::Reference::Solved {
                x: z,
                objective: oz,
            } => {
                let rel = |a: &[f64], b: &[f64]| {
                    let scale = a.iter().fold(1e-300f64, |m, v| m.max(v.abs()));
                    a.iter()
                        .zip(b)
                        .fold(0.0f64, |m, (u, w)| m.max((u - w).abs() / scale))
                };
                qdd = qdd.max(rel(&x[..nv], &z[..nv]));
                all = all.max(rel(&x, &z));
                objective =
                    objective.max((ours_objective - oz).abs() / ours_objective.abs().max(1.0));
                solved += 1;
            }
            other => println!("sample {i}: clarabel {other:?}"),
        }
    }
    println!(
        "{solved} of {} sampled QPs solved by both: worst relative difference of qdd {qdd:.3e}, \
         of the whole solution {all:.3e}, of the objective {objective:.3e}",
        qps.len()
    );
}

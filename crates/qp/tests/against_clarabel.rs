//! The Goldfarb-Idnani solver against Clarabel (an interior-point method, independent code) on
//! hundreds of random strictly convex QPs: the same optimum to tolerance and the same feasibility
//! verdicts; KKT conditions checked directly; the warm-start hint changes nothing but the work.

#[path = "../../../tests/support/rng.rs"]
mod rng;
use rng::Rng;

use qp::{DenseQp, OwnedQp, QpError, Settings, Solver};

/// A random QP, feasible by construction (at a random point, some inequalities tight) unless
/// `infeasible`, which adds a contradictory pair.
fn random_qp(rng: &mut Rng, infeasible: bool) -> OwnedQp {
    let n = 2 + rng.below(40);
    let me = rng.below(n / 2 + 1);
    let mi = rng.below(3 * n);
    let m: Vec<f64> = (0..n * n).map(|_| rng.normal()).collect();
    let mut h = vec![0.0; n * n];
    for i in 0..n {
        for k in 0..n {
            h[i * n + k] = (0..n).map(|r| m[r * n + i] * m[r * n + k]).sum::<f64>()
                + if i == k { 0.05 } else { 0.0 };
        }
    }
    let g: Vec<f64> = (0..n).map(|_| 3.0 * rng.normal()).collect();
    let x0: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
    let a_eq: Vec<f64> = (0..me * n).map(|_| rng.normal()).collect();
    let b_eq: Vec<f64> = (0..me)
        .map(|i| (0..n).map(|k| a_eq[i * n + k] * x0[k]).sum())
        .collect();
    let mut a_in: Vec<f64> = (0..mi * n).map(|_| rng.normal()).collect();
    let mut b_in: Vec<f64> = (0..mi)
        .map(|i| {
            (0..n).map(|k| a_in[i * n + k] * x0[k]).sum::<f64>()
                - if rng.uniform() < 0.3 {
                    0.0
                } else {
                    rng.uniform()
                }
        })
        .collect();
    if infeasible {
        // a·x ≥ c + 1 and −a·x ≥ −c: contradictory whatever the rest.
        let a: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
        let c = rng.normal();
        a_in.extend(&a);
        b_in.push(c + 1.0);
        a_in.extend(a.iter().map(|v| -v));
        b_in.push(-c);
    }
    // Bounds on half the QPs, some sides free, some tight at x0.
    let (mut lower, mut upper) = (vec![], vec![]);
    if rng.uniform() < 0.5 {
        for &x in &x0 {
            let r = rng.uniform();
            lower.push(if r < 0.3 {
                f64::NEG_INFINITY
            } else if r < 0.5 {
                x
            } else {
                x - rng.uniform()
            });
            let r = rng.uniform();
            upper.push(if r < 0.3 {
                f64::INFINITY
            } else if r < 0.5 {
                x
            } else {
                x + rng.uniform()
            });
        }
    }
    OwnedQp {
        h,
        g,
        a_eq,
        b_eq,
        a_in,
        b_in,
        lower,
        upper,
    }
}

enum Verdict {
    Solved(Vec<f64>, f64),
    Infeasible,
}

fn clarabel(p: &OwnedQp) -> Verdict {
    match qp::reference::solve(&p.view(), 1e-11) {
        qp::reference::Reference::Solved { x, objective } => Verdict::Solved(x, objective),
        qp::reference::Reference::Infeasible => Verdict::Infeasible,
        qp::reference::Reference::Failed(status) => panic!("clarabel: {status}"),
    }
}

fn check_kkt(p: &OwnedQp, sol: &qp::Solution) {
    let n = p.n();
    let x = &sol.x;
    for i in 0..p.b_eq.len() {
        let r: f64 = (0..n).map(|k| p.a_eq[i * n + k] * x[k]).sum::<f64>() - p.b_eq[i];
        assert!(r.abs() < 1e-8, "equality {i}: {r}");
    }
    for i in 0..p.b_in.len() {
        let r: f64 = (0..n).map(|k| p.a_in[i * n + k] * x[k]).sum::<f64>() - p.b_in[i];
        assert!(r > -1e-8, "inequality {i}: {r}");
        assert!(sol.lambda_in[i] >= 0.0);
        // Complementarity.
        assert!(
            sol.lambda_in[i] * r.abs() < 1e-7,
            "{i}: {} {r}",
            sol.lambda_in[i]
        );
    }
    for (k, (&l, &u)) in p.lower.iter().zip(&p.upper).enumerate() {
        assert!(
            x[k] >= l - 1e-8 && x[k] <= u + 1e-8,
            "bound {k}: {l} <= {} <= {u}",
            x[k]
        );
        assert!(sol.lambda_lower[k] >= 0.0 && sol.lambda_upper[k] >= 0.0);
        assert!(
            sol.lambda_lower[k] * (x[k] - l).abs().min(1e300) < 1e-7
                && sol.lambda_upper[k] * (u - x[k]).abs().min(1e300) < 1e-7
        );
    }
    for k in 0..n {
        let grad: f64 = (0..n).map(|i| p.h[k * n + i] * x[i]).sum::<f64>() + p.g[k];
        let bounds = if p.lower.is_empty() {
            0.0
        } else {
            sol.lambda_lower[k] - sol.lambda_upper[k]
        };
        let at: f64 = (0..p.b_eq.len())
            .map(|i| p.a_eq[i * n + k] * sol.lambda_eq[i])
            .sum::<f64>()
            + (0..p.b_in.len())
                .map(|i| p.a_in[i * n + k] * sol.lambda_in[i])
                .sum::<f64>()
            + bounds;
        assert!(
            (grad - at).abs() < 1e-6 * (1.0 + grad.abs()),
            "stationarity {k}: {grad} vs {at}"
        );
    }
}

#[test]
fn random_qps_match_clarabel() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut solver = Solver::new(Settings::default());
    let (mut solved, mut infeasible) = (0, 0);
    let (mut cold, mut warm) = (0, 0);
    for case in 0..400 {
        let p = random_qp(&mut rng, case % 5 == 4);
        let ours = solver.solve(&p.view(), &[]).cloned();
        match (clarabel(&p), ours) {
            (Verdict::Solved(x, obj), Ok(sol)) => {
                check_kkt(&p, &sol);
                let scale = 1.0 + x.iter().map(|v| v.abs()).fold(0.0, f64::max);
                let dx = x
                    .iter()
                    .zip(&sol.x)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                assert!(dx < 1e-5 * scale, "case {case}: |dx| = {dx}");
                assert!(
                    (obj - sol.objective).abs() < 1e-6 * (1.0 + obj.abs()),
                    "case {case}: {obj} vs {}",
                    sol.objective
                );
                // Warm start from the active set: same solution, no more work.
                let hint = sol.active.clone();
                let again = solver.solve(&p.view(), &hint).unwrap();
                let dx = again
                    .x
                    .iter()
                    .zip(&sol.x)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                assert!(dx < 1e-8 * scale, "case {case}: warm start moved x by {dx}");
                (cold, warm) = (cold + sol.iterations, warm + again.iterations);
                solved += 1;
            }
            (Verdict::Infeasible, Err(QpError::Infeasible { .. })) => infeasible += 1,
            (Verdict::Solved(..), Err(e)) => panic!("case {case}: clarabel solved it, we said {e}"),
            (Verdict::Infeasible, Ok(sol)) => panic!(
                "case {case}: clarabel says infeasible, we found {:?}",
                sol.x
            ),
            (Verdict::Infeasible, Err(e)) => panic!("case {case}: infeasible, but we said {e}"),
        }
    }
    eprintln!("{solved} solved and {infeasible} infeasible QPs agree with Clarabel; active-set changes {cold} cold, {warm} warm");
    assert!(solved >= 300 && infeasible >= 70);
    // Starting from the previous active set does less work overall (not always on each QP: the
    // order of additions can differ).
    assert!(warm < cold, "{warm} vs {cold}");
}

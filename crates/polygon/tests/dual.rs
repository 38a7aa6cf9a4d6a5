//! The dual interior-point solver against Clarabel, the solver of record, on 10,000 random
//! (stance, direction) pairs: 2 to 4 contacts with tilted normals (feet, hands on walls,
//! opposing gripper pads), μ from 0 to 1.2, some with force limits, torque limits and CoM boxes
//! or circles. Wherever Clarabel finds a support point the dual's answer (certified, or
//! Clarabel's own where it falls back) has the same support value to 1e-7 m, and where Clarabel
//! finds no equilibrium neither does it. Fallbacks are counted and must stay rare.

#[path = "../../../tests/support/rng.rs"]
mod rng;
use rng::Rng;

use geom::{ComBound, Contact, Point2, Point3, Stance, Vector2, Vector3};
use polygon::{PolygonError, Settings, SupportProblem, SupportSolver};

fn random_stance(rng: &mut Rng, i: usize) -> Stance {
    let count = 2 + rng.below(3);
    let mut contacts = Vec::with_capacity(count);
    for c in 0..count {
        let centre = Point3::new(
            0.6 * rng.symmetric(),
            0.6 * rng.symmetric(),
            0.8 * rng.uniform(),
        );
        let mu = if rng.uniform() < 0.03 {
            0.0
        } else {
            0.2 + rng.uniform()
        };
        let (w, h) = (0.05 + 0.2 * rng.uniform(), 0.03 + 0.12 * rng.uniform());
        let mut contact = Contact::flat_rectangle(&format!("c{c}"), centre, w, h, mu);
        let tilt = match rng.below(4) {
            // Level or gently tilted (feet on ramps), a hand on a wall, anything.
            0 | 1 => Vector3::new(0.3 * rng.symmetric(), 0.3 * rng.symmetric(), 1.0),
            2 => Vector3::new(rng.symmetric(), rng.symmetric(), 0.2 * rng.symmetric()),
            _ => Vector3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()),
        };
        if tilt.norm() > 1e-3 {
            contact.normals = vec![tilt.normalize(); contact.points.len()];
        }
        let weight = 60.0 * 9.81;
        if rng.uniform() < 0.25 {
            contact.max_force = Some(weight * (0.2 + rng.uniform()));
        }
        if rng.uniform() < 0.2 {
            contact.max_torque = Some(Vector3::new(
                5.0 + 40.0 * rng.uniform(),
                5.0 + 40.0 * rng.uniform(),
                2.0 + 20.0 * rng.uniform(),
            ));
        }
        contacts.push(contact);
    }
    let mut com_bounds = Vec::new();
    if rng.uniform() < 0.2 {
        com_bounds.push(ComBound::Circle {
            center: Point2::new(0.3 * rng.symmetric(), 0.3 * rng.symmetric()),
            radius: 0.3 + rng.uniform(),
        });
    }
    if rng.uniform() < 0.1 {
        com_bounds.push(ComBound::Box {
            center: Point2::new(0.3 * rng.symmetric(), 0.3 * rng.symmetric()),
            half_extents: Vector2::new(0.2 + rng.uniform(), 0.2 + rng.uniform()),
        });
    }
    Stance {
        name: format!("random {i}"),
        mass: 60.0,
        gravity: 9.81,
        contacts,
        com_bounds,
    }
}

#[test]
fn the_dual_solver_agrees_with_clarabel_on_ten_thousand_pairs() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    // Clarabel at tight tolerances, as the reference and as the dual's fallback (at its default
    // 1e-8 it can be 3e-7 m short of the support value, which the dual's answer is not).
    let mut dual = Settings {
        solver: SupportSolver::Dual,
        ..Settings::default()
    };
    dual.tolerances.gap = 1e-12;
    dual.tolerances.feasibility = 1e-12;
    let clarabel = Settings {
        solver: SupportSolver::Clarabel,
        ..dual.clone()
    };
    let (mut pairs, mut points, mut fallbacks, mut worst) = (0, 0, 0, 0.0f64);
    let (mut newton, mut handoffs) = (0, 0);
    let mut i = 0;
    while pairs < 10_000 {
        let stance = random_stance(&mut rng, i);
        i += 1;
        let (Ok(mut reference), Ok(mut fast)) = (
            SupportProblem::new(&stance, &clarabel),
            SupportProblem::new(&stance, &dual),
        ) else {
            continue;
        };
        for _ in 0..10 {
            let a = rng.uniform() * std::f64::consts::TAU;
            let d = Vector2::new(a.cos(), a.sin());
            let want = reference.support(d);
            let before = fast.fallbacks();
            let got = fast.support(d);
            pairs += 1;
            match (want, got) {
                (Ok(Some(w)), Ok(Some(g))) => {
                    fallbacks += fast.fallbacks() - before;
                    let error = (d.dot(&w.coords) - d.dot(&g.coords)).abs();
                    worst = worst.max(error);
                    assert!(
                        error < 1e-7,
                        "{}: {d:?}: {w} vs {g}: {error:e}",
                        stance.name
                    );
                    points += 1;
                }
                // Both find no equilibrium or an unbounded region; or Clarabel stops short on a
                // stance, which is not the dual's to answer for.
                (Ok(None), Ok(None))
                | (Err(PolygonError::Unbounded { .. }), Err(PolygonError::Unbounded { .. }))
                | (Err(PolygonError::Solver { .. }), _) => {}
                (w, g) => panic!("{}: {d:?}: Clarabel {w:?}, dual {g:?}", stance.name),
            }
        }
        newton += fast.newton_solves();
        handoffs += fast.handoff_solves();
    }
    eprintln!(
        "{pairs} pairs over {i} stances: {points} support points, {fallbacks} of them by Clarabel, \
         {newton} by Newton from a neighbouring direction and {handoffs} from a paused \
         interior-point iterate, largest difference {worst:.2e} m"
    );
    // Both Newton paths are among the answers checked.
    assert!(
        newton > 0 && handoffs > 0,
        "{newton} and {handoffs} Newton answers"
    );
    assert!(
        points > 5_000,
        "{points} of {pairs} pairs had a support point"
    );
    // Directions with a support point that the dual could not certify: at most 2% of them
    // (no equilibrium or an unbounded region always goes to Clarabel).
    assert!(
        fallbacks * 50 <= points,
        "{fallbacks} fallbacks in {points} support points"
    );
}

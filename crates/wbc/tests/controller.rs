//! The controller on the project's humanoid standing on two feet: static balance, the CoM kept
//! inside a shrinking polygon in closed loop (q̈ integrated, no simulator), and its rows against
//! finite differences and independent dynamics.

#[path = "../../../tests/support/rng.rs"]
mod rng;
use rng::Rng;

use geom::{ConvexPolygon, Point2, Vector3};
use morph::{KappaProfile, Morph};
use nalgebra::DVector;
use wbc::{Controller, Settings};

mod common;
use common::{clarabel_solve, feet, humanoid, standing};

/// The support polygon of both soles at q (world xy).
fn support(model: &rbd::Model, q: &DVector<f64>) -> ConvexPolygon {
    support_of(model, q, &["l_sole", "r_sole"])
}

/// The hull of the named soles' corners at q (world xy).
fn support_of(model: &rbd::Model, q: &DVector<f64>, soles: &[&str]) -> ConvexPolygon {
    let mut data = rbd::Data::new(model);
    rbd::forward_kinematics(model, &mut data, q.as_slice()).unwrap();
    let mut pts = Vec::new();
    for c in feet().iter().filter(|c| soles.contains(&c.frame.as_str())) {
        let p = rbd::frame_placement(model, &data, model.frame_id(&c.frame).unwrap());
        for x in &c.points {
            let w = p.rotation * x + p.translation;
            pts.push(Point2::new(w.x, w.y));
        }
    }
    ConvexPolygon::hull(&pts).unwrap()
}

#[test]
fn static_balance_forces_hold_the_weight_inside_their_cones() {
    let model = humanoid();
    let q = standing(&model);
    let weight = model.mass() * 9.81;
    let poly = support(&model, &q);
    let mut ctl = Controller::new(model.clone(), Settings::default(), feet()).unwrap();
    ctl.set_posture(q.as_slice()).unwrap();
    ctl.set_polygon(Morph::between(&poly, &poly).unwrap(), None, 0.0, None)
        .unwrap();
    let v = DVector::zeros(model.nv);
    let cmd = ctl
        .step(q.as_slice(), v.as_slice(), 0.0, &[])
        .unwrap()
        .clone();
    // Newton: Σ f = m (c̈ + g e_z).
    let mut data = rbd::Data::new(&model);
    let jc = rbd::com_jacobian(&model, &mut data, q.as_slice())
        .unwrap()
        .clone();
    let cdd = &jc * &cmd.qdd;
    let total: Vector3<f64> = cmd.contact_forces.iter().sum();
    let expected = Vector3::new(cdd[0], cdd[1], cdd[2] + 9.81) * model.mass();
    assert!(
        (total - expected).norm() < 1e-6 * weight,
        "{total} vs {expected}"
    );
    assert!(
        (total.z - weight).abs() < 0.02 * weight,
        "the robot barely accelerates: {}",
        total.z
    );
    for f in &cmd.point_forces {
        let ft = (f.x * f.x + f.y * f.y).sqrt();
        assert!(f.z >= -1e-9 && ft <= 0.7 * f.z + 1e-9, "{f}");
    }
    // τ is the inverse dynamics minus the contact forces; the base part vanishes.
    let mut tau = rbd::rnea(
        &model,
        &mut data,
        q.as_slice(),
        v.as_slice(),
        cmd.qdd.as_slice(),
    )
    .unwrap()
    .clone();
    for (ci, c) in feet().iter().enumerate() {
        let fid = model.frame_id(&c.frame).unwrap();
        rbd::forward_kinematics(&model, &mut data, q.as_slice()).unwrap();
        let pl = rbd::frame_placement(&model, &data, fid);
        let j = rbd::frame_jacobian(&model, &mut data, q.as_slice(), fid)
            .unwrap()
            .clone();
        for (pi, p) in c.points.iter().enumerate() {
            let r = pl.rotation * p;
            let f = cmd.point_forces[ci * 4 + pi];
            // Jᵀ f for a point: linear rows with f, angular rows with r × f.
            let m = r.cross(&f);
            for i in 0..model.nv {
                tau[i] -= j[(0, i)] * f.x
                    + j[(1, i)] * f.y
                    + j[(2, i)] * f.z
                    + j[(3, i)] * m.x
                    + j[(4, i)] * m.y
                    + j[(5, i)] * m.z;
            }
        }
    }
    for i in 0..model.nv {
        assert!(
            (tau[i] - cmd.tau[i]).abs() < 1e-6 * weight,
            "dof {i}: {} vs {}",
            tau[i],
            cmd.tau[i]
        );
    }
    for i in 0..6 {
        assert!(cmd.tau[i].abs() < 1e-6 * weight, "base {i}: {}", cmd.tau[i]);
    }
    assert!(cmd.qdd.iter().all(|x| x.is_finite()) && cmd.q_des.iter().all(|x| x.is_finite()));
}

#[test]
fn com_pulled_out_of_a_shrinking_polygon_stays_inside() {
    let model = humanoid();
    let q0 = standing(&model);
    let big = support(&model, &q0);
    let settings = Settings::default();
    let mut rng = Rng(0x1234_5678_9abc_def0);
    let mut rand = move || rng.uniform();
    let mut worst = f64::INFINITY;
    let mut steps = 0;
    for run in 0..6 {
        // A smaller polygon around a random point of the support, and a CoM target outside it.
        let c = big.centroid();
        let centre = Point2::new(c.x + 0.06 * (rand() - 0.5), c.y + 0.2 * (rand() - 0.5));
        let (hx, hy) = (0.03 + 0.03 * rand(), 0.03 + 0.05 * rand());
        let small = ConvexPolygon::new(vec![
            Point2::new(centre.x - hx, centre.y - hy),
            Point2::new(centre.x + hx, centre.y - hy),
            Point2::new(centre.x + hx, centre.y + hy),
            Point2::new(centre.x - hx, centre.y + hy),
        ])
        .unwrap();
        let morph = Morph::between(&big, &small).unwrap();
        let duration = 1.5;
        let mut ctl = Controller::new(model.clone(), settings.clone(), feet()).unwrap();
        ctl.set_posture(q0.as_slice()).unwrap();
        ctl.set_polygon(
            morph.clone(),
            Some(KappaProfile::trapezoidal(duration, 0.25).unwrap()),
            0.0,
            None,
        )
        .unwrap();
        let angle = std::f64::consts::TAU * rand();
        ctl.set_com_target(Some(Vector3::new(
            centre.x + 0.4 * angle.cos(),
            centre.y + 0.4 * angle.sin(),
            0.7,
        )));
        let (mut q, mut v) = (q0.clone(), DVector::zeros(model.nv));
        let mut t = 0.0;
        while t < duration + 0.5 {
            let cmd = match ctl.step(q.as_slice(), v.as_slice(), t, &[]) {
                Ok(c) => c,
                Err(e) => panic!("run {run} at t = {t:.3} s, |v| = {:.3}: {e}", v.norm()),
            };
            let poly = morph.at(cmd.kappa[0]).unwrap();
            let d = poly.depth(&Point2::new(cmd.com.x, cmd.com.y));
            worst = worst.min(d);
            v = cmd.v_des.clone();
            q = cmd.q_des.clone();
            t += settings.dt;
            steps += 1;
        }
        // It did try to leave: the CoM ends against the polygon's boundary, not at its centre.
        let mut data = rbd::Data::new(&model);
        let c = rbd::com(&model, &mut data, q.as_slice()).unwrap();
        let d = small.depth(&Point2::new(c.x, c.y));
        assert!(d < settings.delta_i, "the CoM stayed {d} m inside");
    }
    eprintln!(
        "{steps} steps: smallest distance to an edge {:.4} m (delta_s {})",
        worst, settings.delta_s
    );
    assert!(worst >= settings.delta_s - 2e-3, "{worst}");
}

#[test]
fn contact_rows_and_com_rows_match_finite_differences() {
    // Along a closed-loop trajectory the contact points do not move (non-sliding rows), and the
    // CoM row's predicted δ̇ matches the finite difference of δ.
    let model = humanoid();
    let q0 = standing(&model);
    let big = support(&model, &q0);
    let settings = Settings {
        dt: 0.002,
        ..Settings::default()
    };
    let small = ConvexPolygon::new(
        big.vertices()
            .iter()
            .map(|p| Point2::from(big.centroid().coords + (p - big.centroid()) * 0.5))
            .collect(),
    )
    .unwrap();
    let morph = Morph::between(&big, &small).unwrap();
    let mut ctl = Controller::new(model.clone(), settings.clone(), feet()).unwrap();
    ctl.set_posture(q0.as_slice()).unwrap();
    ctl.set_polygon(
        morph.clone(),
        Some(KappaProfile::linear(1.0).unwrap()),
        0.0,
        None,
    )
    .unwrap();
    ctl.set_com_target(Some(Vector3::new(
        big.centroid().x + 0.2,
        big.centroid().y,
        0.7,
    )));
    let (mut q, mut v) = (q0.clone(), DVector::zeros(model.nv));
    let mut data = rbd::Data::new(&model);
    let sole = model.frame_id("l_sole").unwrap();
    rbd::forward_kinematics(&model, &mut data, q0.as_slice()).unwrap();
    let start = rbd::frame_placement(&model, &data, sole).translation;
    let mut deltas: Vec<(f64, f64)> = Vec::new();
    let probe = Point2::new(big.centroid().x + 0.02, big.centroid().y - 0.01);
    let mut frame = morph::Frame::new(&morph);
    for i in 0..400 {
        let t = f64::from(i) * settings.dt;
        let cmd = ctl.step(q.as_slice(), v.as_slice(), t, &[]).unwrap();
        // δ of a fixed probe point to the edge of the hull nearest it, and its rate.
        morph
            .evaluate(cmd.kappa[0], cmd.kappa[1], cmd.kappa[2], &probe, &mut frame)
            .unwrap();
        let e = frame
            .edges
            .iter()
            .min_by(|a, b| a.delta[0].total_cmp(&b.delta[0]))
            .unwrap();
        deltas.push((e.delta[0], e.delta[1]));
        v = cmd.v_des.clone();
        q = cmd.q_des.clone();
    }
    rbd::forward_kinematics(&model, &mut data, q.as_slice()).unwrap();
    let end = rbd::frame_placement(&model, &data, sole).translation;
    // The rows hold velocities (with a −v/dt correction), so positions drift only by integration
    // error: well under a tenth of a millimetre over the run.
    assert!(
        (end - start).norm() < 1e-4,
        "the sole slid by {}",
        (end - start).norm()
    );
    let h = settings.dt;
    let mut checked = 0;
    for w in deltas.windows(3) {
        let fd = (w[2].0 - w[0].0) / (2.0 * h);
        if (w[2].1 - w[0].1).abs() < 1e-3 {
            assert!((fd - w[1].1).abs() < 1e-4, "{fd} vs {}", w[1].1);
            checked += 1;
        }
    }
    assert!(checked > 300);
}

#[test]
fn bad_settings_and_contacts_are_errors() {
    let model = humanoid();
    assert!(Controller::new(
        model.clone(),
        Settings {
            dt: 0.0,
            ..Settings::default()
        },
        feet()
    )
    .is_err());
    assert!(Controller::new(
        model.clone(),
        Settings {
            delta_i: 0.001,
            ..Settings::default()
        },
        feet()
    )
    .is_err());
    let mut bad = feet();
    bad[0].frame = "no_such_frame".into();
    let e = Controller::new(model.clone(), Settings::default(), bad).unwrap_err();
    assert!(e.to_string().contains("no_such_frame"), "{e}");
    let mut ctl = Controller::new(model.clone(), Settings::default(), feet()).unwrap();
    let q = standing(&model);
    let mut v = vec![0.0; model.nv];
    v[7] = f64::NAN;
    assert!(ctl.step(q.as_slice(), &v, 0.0, &[]).is_err());
    assert!(ctl
        .step(&q.as_slice()[1..], &vec![0.0; model.nv], 0.0, &[])
        .is_err());
}

#[test]
fn controller_qps_match_clarabel() {
    // Real QPs of the controller along closed-loop runs: the same optimum as Clarabel.
    let model = humanoid();
    let q0 = standing(&model);
    let big = support(&model, &q0);
    let small = ConvexPolygon::new(
        big.vertices()
            .iter()
            .map(|p| Point2::from(big.centroid().coords + (p - big.centroid()) * 0.4))
            .collect(),
    )
    .unwrap();
    let morph = Morph::between(&big, &small).unwrap();
    let settings = Settings::default();
    let mut checked = 0;
    for (target, gain) in [((0.0, 0.0), 0.0f64), ((0.3, 0.1), 3.0), ((-0.2, -0.3), 3.0)] {
        let mut ctl = Controller::new(
            model.clone(),
            Settings {
                com_stiffness: gain.max(1.0),
                ..settings.clone()
            },
            feet(),
        )
        .unwrap();
        ctl.set_posture(q0.as_slice()).unwrap();
        ctl.set_polygon(
            morph.clone(),
            Some(KappaProfile::trapezoidal(1.0, 0.25).unwrap()),
            0.0,
            None,
        )
        .unwrap();
        if gain > 0.0 {
            ctl.set_com_target(Some(Vector3::new(
                big.centroid().x + target.0,
                big.centroid().y + target.1,
                0.7,
            )));
        }
        let (mut q, mut v) = (q0.clone(), DVector::zeros(model.nv));
        for i in 0..300 {
            let cmd = ctl
                .step(q.as_slice(), v.as_slice(), f64::from(i) * settings.dt, &[])
                .unwrap()
                .clone();
            if i % 5 == 0 {
                let copy = ctl.last_qp();
                let (x, obj) = clarabel_solve(&copy).expect("clarabel finds it feasible too");
                let n = copy.g.len();
                let ours: f64 = {
                    // The QP's variables: forces in units of m g, the slack over its scale.
                    let weight = model.mass() * model.gravity.norm();
                    let mut y = cmd.qdd.as_slice().to_vec();
                    y.extend(cmd.lambda.iter().map(|l| l / weight));
                    y.push(cmd.slack * settings.weights.slack.sqrt());
                    let hy: f64 = (0..n)
                        .map(|r| y[r] * (0..n).map(|c| copy.h[r * n + c] * y[c]).sum::<f64>())
                        .sum();
                    0.5 * hy + (0..n).map(|r| copy.g[r] * y[r]).sum::<f64>()
                };
                assert!(
                    (ours - obj).abs() < 1e-6 * (1.0 + obj.abs()),
                    "step {i}: objective {ours} vs clarabel {obj}"
                );
                let dq = (0..model.nv)
                    .map(|k| (x[k] - cmd.qdd[k]).abs())
                    .fold(0.0, f64::max);
                assert!(
                    dq < 1e-3 * (1.0 + cmd.qdd.amax()),
                    "step {i}: |dqdd| = {dq}"
                );
                checked += 1;
            }
            v = cmd.v_des.clone();
            q = cmd.q_des.clone();
        }
    }
    eprintln!("{checked} controller QPs agree with Clarabel");
    assert!(checked >= 180);
}

#[test]
fn removing_a_foot_unloads_it_with_kappa_and_drops_it() {
    // The paper's contact removal: P_s (both feet) morphs to P_d (the right foot alone) with a
    // trapezoidal κ(t); the left foot's normal force is limited to m g (1 − κ); at κ = 1 it carries
    // (almost) nothing and leaves the QP; the CoM stays inside the morphing polygon throughout.
    let model = humanoid();
    let q0 = standing(&model);
    let weight = model.mass() * 9.81;
    let p_s = support(&model, &q0);
    let p_d = support_of(&model, &q0, &["r_sole"]);
    let morph = Morph::between(&p_s, &p_d).unwrap();
    let settings = Settings::default();
    let duration = 2.0;
    let mut ctl = Controller::new(model.clone(), settings.clone(), feet()).unwrap();
    ctl.set_posture(q0.as_slice()).unwrap();
    ctl.set_polygon(
        morph.clone(),
        Some(KappaProfile::trapezoidal(duration, 0.25).unwrap()),
        0.0,
        Some("l_sole"),
    )
    .unwrap();
    ctl.set_force_limit("l_sole", Some(wbc::ForceLimit::Kappa))
        .unwrap();
    let c = p_d.centroid();
    ctl.set_com_target(Some(Vector3::new(c.x, c.y, 0.7)));
    let (mut q, mut v) = (q0.clone(), DVector::zeros(model.nv));
    let mut worst = f64::INFINITY;
    let mut at_one = None;
    let mut t = 0.0;
    while t < duration + 0.5 {
        let cmd = ctl
            .step(q.as_slice(), v.as_slice(), t, &[])
            .unwrap_or_else(|e| panic!("t = {t:.3}: {e}"));
        let left = cmd.contact_forces[0].z;
        // The law holds at every step (to the QP's tolerance).
        assert!(
            left <= weight * (1.0 - cmd.kappa[0]) + 1e-6 * weight,
            "t = {t}: {left} N"
        );
        if cmd.kappa[0] >= 1.0 && at_one.is_none() {
            at_one = Some(left);
        }
        let poly = morph.at(cmd.kappa[0]).unwrap();
        worst = worst.min(poly.depth(&Point2::new(cmd.com.x, cmd.com.y)));
        v = cmd.v_des.clone();
        q = cmd.q_des.clone();
        t += settings.dt;
    }
    let at_one = at_one.expect("κ reached 1");
    assert!(
        at_one < 0.05 * weight,
        "left foot still carries {at_one} N at κ = 1"
    );
    assert_eq!(ctl.contacts(), vec![("l_sole", false), ("r_sole", true)]);
    assert!(
        worst >= settings.delta_s - 2e-3,
        "CoM came within {worst} m of an edge"
    );
    eprintln!("left foot force at κ = 1: {at_one:.2} N ({:.2}% of m g); smallest CoM distance to an edge {worst:.4} m", 100.0 * at_one / weight);
}

/// Standing on both feet with the right arm reaching forward, holding that posture inside the
/// feet's (fixed) polygon, with default settings.
fn right_arm_forward(model: &rbd::Model) -> (DVector<f64>, Controller) {
    let mut q0 = standing(model);
    for (joint, value) in [("r_shoulder_p", -0.9), ("r_elbow_p", -0.9)] {
        q0[model.joints[model.joint_id(joint).unwrap()].idx_q] = value;
    }
    let poly = support(model, &q0);
    let mut ctl = Controller::new(model.clone(), Settings::default(), feet()).unwrap();
    ctl.set_posture(q0.as_slice()).unwrap();
    ctl.set_polygon(Morph::between(&poly, &poly).unwrap(), None, 0.0, None)
        .unwrap();
    (q0, ctl)
}

#[test]
fn impedance_force_task_settles_on_the_objective_force_against_a_wall() {
    // Standing on both feet, the right palm pushes on a virtual wall x ≥ x_w (a spring of
    // stiffness k): the measured force is k × penetration along −x. Eqs. 10-11 move the palm's
    // target until the force is the objective, here 20 N.
    let model = humanoid();
    let (q0, mut ctl) = right_arm_forward(&model);
    let settings = Settings::default();
    let mut data = rbd::Data::new(&model);
    rbd::forward_kinematics(&model, &mut data, q0.as_slice()).unwrap();
    let palm = model.frame_id("r_palm").unwrap();
    let start = rbd::frame_placement(&model, &data, palm);
    let wall = start.translation.x + 0.01;
    let stiffness = 5000.0; // N/m
    let task = ctl
        .set_frame_target("r_palm", Some(start))
        .unwrap()
        .unwrap();
    let objective = Vector3::new(-20.0, 0.0, 0.0);
    ctl.set_force_task(
        task,
        Some(wbc::ForceTask {
            objective,
            kp: 5e-6,
            kd: 0.0,
            limit_by_kappa: false,
            previous_error: Vector3::zeros(),
        }),
    )
    .unwrap();
    let (mut q, mut v) = (q0.clone(), DVector::zeros(model.nv));
    let mut measured = Vector3::zeros();
    for i in 0..1200 {
        let cmd = ctl
            .step(
                q.as_slice(),
                v.as_slice(),
                f64::from(i) * settings.dt,
                &[(task, measured)],
            )
            .unwrap();
        v = cmd.v_des.clone();
        q = cmd.q_des.clone();
        rbd::forward_kinematics(&model, &mut data, q.as_slice()).unwrap();
        let x = rbd::frame_placement(&model, &data, palm).translation.x;
        measured = Vector3::new(-stiffness * (x - wall).max(0.0), 0.0, 0.0);
    }
    assert!(
        (measured - objective).norm() < 0.05 * objective.norm(),
        "measured {measured}"
    );
    // The target went past the wall by about the penetration the force needs.
    let target = ctl.frame_target(task).unwrap().translation.x;
    assert!(
        target > wall + 0.5 * 20.0 / stiffness,
        "target {target}, wall {wall}"
    );
}

#[test]
fn collision_damper_keeps_a_hand_off_a_box_it_is_pulled_into() {
    // The right palm (a 4 cm ball) is pulled to a target inside a box in front of it; the distance
    // damper stops it at d_s (to the slack-free tolerance of the integration).
    let model = humanoid();
    let (q0, mut ctl) = right_arm_forward(&model);
    let settings = Settings::default();
    let mut data = rbd::Data::new(&model);
    rbd::forward_kinematics(&model, &mut data, q0.as_slice()).unwrap();
    let palm = rbd::frame_placement(&model, &data, model.frame_id("r_palm").unwrap());
    let radius = 0.04;
    // A box whose near face is 8 cm in front of the palm surface.
    let face = palm.translation.x + radius + 0.08;
    let half = Vector3::new(0.1, 0.3, 0.3);
    let mut box_pose = rbd::spatial::Se3::identity();
    box_pose.translation = Vector3::new(face + half.x, palm.translation.y, palm.translation.z);
    let (d_i, d_s) = (0.06, 0.02);
    let index = ctl
        .add_collision(wbc::Collision {
            frame: "r_palm".into(),
            shape: wbc::Shape::Ball { radius },
            offset: rbd::spatial::Se3::identity(),
            obstacle: wbc::Obstacle::Environment {
                shape: wbc::Shape::Box { half_extents: half },
                pose: box_pose,
            },
            d_i,
            d_s,
            xi: 0.2,
        })
        .unwrap();
    let mut target = palm;
    target.translation.x = face + 0.1;
    ctl.set_frame_target("r_palm", Some(target)).unwrap();
    let (mut q, mut v) = (q0.clone(), DVector::zeros(model.nv));
    let mut closest = f64::INFINITY;
    let mut track = Vec::new();
    for i in 0..600 {
        let cmd = ctl
            .step(q.as_slice(), v.as_slice(), f64::from(i) * settings.dt, &[])
            .unwrap();
        let (d, rate) = (cmd.collision_distances[0], cmd.collision_rates[0]);
        v = cmd.v_des.clone();
        q = cmd.q_des.clone();
        // The damper itself reports what the command does.
        let damper = ctl
            .constraint::<wbc::constraint::CollisionDamper>(index)
            .unwrap();
        assert_eq!((damper.distance(), damper.rate()), (d, rate));
        closest = closest.min(d);
        track.push((d, rate));
    }
    // The row's ḋ against the finite difference of the distance along the run (inside d_i).
    let mut checked = 0;
    for w in track.windows(3) {
        if w.iter().all(|(d, _)| *d < d_i) && w[1].1.abs() > 1e-3 {
            let fd = (w[2].0 - w[0].0) / (2.0 * settings.dt);
            assert!(
                (fd - w[1].1).abs() < 0.02 * w[1].1.abs() + 1e-4,
                "{fd} vs {}",
                w[1].1
            );
            checked += 1;
        }
    }
    assert!(checked > 5, "{checked}");
    rbd::forward_kinematics(&model, &mut data, q.as_slice()).unwrap();
    let end = rbd::frame_placement(&model, &data, model.frame_id("r_palm").unwrap())
        .translation
        .x
        + radius;
    eprintln!(
        "closest palm-box distance {closest:.4} m (d_s {d_s}); final gap {:.4} m",
        face - end
    );
    assert!(closest >= d_s - 1e-3, "{closest}");
    // It did press towards the box: it ends near d_s, not where it started.
    assert!(face - end < d_s + 0.01, "{}", face - end);
}

#[test]
fn adding_a_foot_morphs_from_the_old_polygon_to_the_new_and_loads_it() {
    // Standing on the right foot (the CoM over it), the left foot joins: the polygon morphs from
    // the right foot's to both feet's while the CoM target moves to the middle; the left foot then
    // takes a share of the weight.
    let model = humanoid();
    let q0 = standing(&model);
    let both = support(&model, &q0);
    let one = support_of(&model, &q0, &["r_sole"]);
    let settings = Settings::default();
    let mut ctl = Controller::new(model.clone(), settings.clone(), feet()).unwrap();
    ctl.set_posture(q0.as_slice()).unwrap();
    // First stand on the right foot alone: remove the left one (as in the removal test).
    ctl.set_polygon(
        Morph::between(&both, &one).unwrap(),
        Some(KappaProfile::trapezoidal(1.5, 0.25).unwrap()),
        0.0,
        Some("l_sole"),
    )
    .unwrap();
    ctl.set_force_limit("l_sole", Some(wbc::ForceLimit::Kappa))
        .unwrap();
    let c1 = one.centroid();
    ctl.set_com_target(Some(Vector3::new(c1.x, c1.y, 0.7)));
    let (mut q, mut v) = (q0.clone(), DVector::zeros(model.nv));
    let mut t = 0.0;
    while t < 2.0 {
        let cmd = ctl.step(q.as_slice(), v.as_slice(), t, &[]).unwrap();
        v = cmd.v_des.clone();
        q = cmd.q_des.clone();
        t += settings.dt;
    }
    assert_eq!(ctl.contacts()[0], ("l_sole", false));
    // Now the addition: the left foot (where it was) joins the QP again, the polygon grows back.
    let addition = Morph::between(&one, &both).unwrap();
    ctl.set_contact_active("l_sole", true).unwrap();
    ctl.set_force_limit("l_sole", None).unwrap();
    ctl.set_polygon(
        addition.clone(),
        Some(KappaProfile::trapezoidal(1.0, 0.25).unwrap()),
        t,
        None,
    )
    .unwrap();
    let c2 = both.centroid();
    ctl.set_com_target(Some(Vector3::new(c2.x, c2.y, 0.7)));
    let weight = model.mass() * 9.81;
    let mut worst = f64::INFINITY;
    let mut left = 0.0;
    let end = t + 2.0;
    while t < end {
        let cmd = ctl.step(q.as_slice(), v.as_slice(), t, &[]).unwrap();
        worst = worst.min(
            addition
                .at(cmd.kappa[0])
                .unwrap()
                .depth(&Point2::new(cmd.com.x, cmd.com.y)),
        );
        left = cmd.contact_forces[0].z;
        v = cmd.v_des.clone();
        q = cmd.q_des.clone();
        t += settings.dt;
    }
    assert!(worst >= settings.delta_s - 2e-3, "{worst}");
    assert!(left > 0.2 * weight, "the added foot carries {left} N");
}

#[test]
fn joint_dampers_hold_a_joint_off_its_limit_and_torques_stay_within_theirs() {
    // The posture pulls the right elbow past its lower limit (−135°): the damper stops it at
    // d_s from the limit; the torques stay within the URDF's effort limits throughout.
    let model = humanoid();
    let q0 = standing(&model);
    let poly = support(&model, &q0);
    let settings = Settings::default();
    let mut ctl = Controller::new(
        model.clone(),
        Settings {
            posture_stiffness: 40.0,
            ..settings.clone()
        },
        feet(),
    )
    .unwrap();
    let elbow = &model.joints[model.joint_id("r_elbow_p").unwrap()];
    let (lo, _) = elbow.position_limits;
    let mut reference = q0.clone();
    reference[elbow.idx_q] = lo - 0.5;
    ctl.set_posture(reference.as_slice()).unwrap();
    ctl.set_polygon(Morph::between(&poly, &poly).unwrap(), None, 0.0, None)
        .unwrap();
    let (mut q, mut v) = (q0.clone(), DVector::zeros(model.nv));
    let mut lowest = f64::INFINITY;
    for i in 0..800 {
        let cmd = ctl
            .step(q.as_slice(), v.as_slice(), f64::from(i) * settings.dt, &[])
            .unwrap();
        for j in &model.joints {
            if j.nv == 1 && j.effort_limit.is_finite() {
                assert!(
                    cmd.tau[j.idx_v].abs() <= j.effort_limit * (1.0 + 1e-9),
                    "{} torque {}",
                    j.name,
                    cmd.tau[j.idx_v]
                );
            }
        }
        v = cmd.v_des.clone();
        q = cmd.q_des.clone();
        lowest = lowest.min(q[elbow.idx_q]);
    }
    let (_, ds, _) = settings.joint_damper;
    assert!(
        lowest >= lo + ds - 1e-3,
        "elbow reached {lowest} (limit {lo})"
    );
    assert!(
        q[elbow.idx_q] < lo + ds + 0.01,
        "the elbow stopped at {} instead of pressing on the damper",
        q[elbow.idx_q]
    );
}

/// Two controllers given the same inputs return equal commands: the command holds results only
/// (its wall-clock timings moved to `Controller::last_timing`, #13).
#[test]
fn identical_runs_give_equal_commands() {
    let model = humanoid();
    let q = standing(&model);
    let poly = support(&model, &q);
    let run = || {
        let mut ctl = Controller::new(model.clone(), Settings::default(), feet()).unwrap();
        ctl.set_posture(q.as_slice()).unwrap();
        ctl.set_polygon(Morph::between(&poly, &poly).unwrap(), None, 0.0, None)
            .unwrap();
        let v = DVector::from_fn(model.nv, |i, _| 0.01 * ((i % 3) as f64 - 1.0));
        let cmd = ctl
            .step(q.as_slice(), v.as_slice(), 0.0, &[])
            .unwrap()
            .clone();
        let timing = ctl.last_timing();
        assert!(timing.dynamics >= 0.0 && timing.qp >= 0.0);
        cmd
    };
    let (a, b) = (run(), run());
    assert!(a == b, "two identical steps differ");
    assert!(a.qdd.iter().any(|x| *x != 0.0));
}

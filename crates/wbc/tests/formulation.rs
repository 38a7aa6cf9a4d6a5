//! The formulation's objects: per-task weights and gains changed at run time, ids that survive
//! removals, budgets that drop no row, the removal policy's event, and the contact-level tasks
//! and constraints TSID users look for (minimum normal force, contact gains, CoP and force
//! regularisation, gripper contacts).

use geom::{ConvexPolygon, Point2, Vector3};
use morph::{KappaProfile, Morph};
use nalgebra::DVector;
use wbc::constraint::{ForceLimits, NonSliding, TorqueLimits};
use wbc::task::{ComTask, ContactForceTask, CopTask, ForceChangeTask, FrameTask, PostureTask};
use wbc::{ContactGains, ContactSpec, Controller, Event, ForceLimit, Settings, Task, WbcError};

mod common;
use common::{clarabel_solve, feet, humanoid, standing};

fn square(x0: f64, y0: f64, x1: f64, y1: f64) -> ConvexPolygon {
    ConvexPolygon::rectangle(x0, y0, x1, y1).expect("a rectangle")
}

fn controller() -> (Controller, DVector<f64>, DVector<f64>) {
    let model = humanoid();
    let q = standing(&model);
    let v = DVector::zeros(model.nv);
    let mut ctl = Controller::new(model, Settings::default(), feet()).unwrap();
    ctl.set_posture(q.as_slice()).unwrap();
    (ctl, q, v)
}

/// ‖J_c q̈ + J̇_c v − c̈*‖ of the default CoM task at (q, v) for the command's q̈.
fn com_residual(ctl: &Controller, q: &DVector<f64>, v: &DVector<f64>, qdd: &DVector<f64>) -> f64 {
    let model = ctl.model();
    let mut data = rbd::Data::new(model);
    let task = ctl.task::<ComTask>(ctl.com_task()).unwrap();
    let j = rbd::com_jacobian(model, &mut data, q.as_slice())
        .unwrap()
        .clone();
    let c = rbd::com(model, &mut data, q.as_slice()).unwrap();
    let drift = rbd::com_drift(model, &mut data, q.as_slice(), v.as_slice()).unwrap();
    let vel = &j * v;
    let kd = task.kd.unwrap_or(2.0 * task.kp.sqrt());
    let want = (task.target.unwrap() - c) * task.kp - Vector3::new(vel[0], vel[1], vel[2]) * kd;
    let got = &j * qdd + drift;
    (Vector3::new(got[0], got[1], got[2]) - want - Vector3::zeros()).norm()
}

#[test]
fn each_task_has_its_own_weight_changed_at_run_time() {
    // Without the force-change regularisation, so that a step depends on its inputs only.
    let model = humanoid();
    let q = standing(&model);
    let v = DVector::zeros(model.nv);
    let mut settings = Settings::default();
    settings.weights.force_change = 0.0;
    let mut ctl = Controller::new(model, settings, feet()).unwrap();
    ctl.set_posture(q.as_slice()).unwrap();
    let mut data = rbd::Data::new(ctl.model());
    let c = rbd::com(ctl.model(), &mut data, q.as_slice()).unwrap();
    ctl.set_com_target(Some(c + Vector3::new(0.03, 0.02, -0.02)));
    let com = ctl.com_task();
    let mut residuals = Vec::new();
    for w in [0.1, 10.0, 1000.0] {
        ctl.set_task_weight(com, w).unwrap();
        assert_eq!(ctl.task_weight(com).unwrap(), w);
        let qdd = ctl
            .step(q.as_slice(), v.as_slice(), 0.0, &[])
            .unwrap()
            .qdd
            .clone();
        residuals.push(com_residual(&ctl, &q, &v, &qdd));
    }
    // A heavier CoM task tracks its acceleration more closely against the posture task.
    assert!(
        residuals[0] > residuals[1] && residuals[1] > residuals[2],
        "{residuals:?}"
    );
    // Weight 0 is the same as no target.
    ctl.set_task_weight(com, 0.0).unwrap();
    let off = ctl
        .step(q.as_slice(), v.as_slice(), 0.0, &[])
        .unwrap()
        .qdd
        .clone();
    ctl.set_com_target(None);
    ctl.set_task_weight(com, 10.0).unwrap();
    let none = ctl
        .step(q.as_slice(), v.as_slice(), 0.0, &[])
        .unwrap()
        .qdd
        .clone();
    assert!((off - none).amax() < 1e-9);
    assert!(matches!(
        ctl.set_task_weight(com, -1.0),
        Err(WbcError::BadSetting { .. })
    ));
}

#[test]
fn per_dof_posture_weights_mask_joints() {
    let (mut ctl, q, v) = controller();
    let model = ctl.model().clone();
    let knee = model.joints[model.joint_id("l_knee_p").unwrap()].idx_v;
    let posture = ctl.posture_task();
    let mut bent = q.clone();
    bent[model.joints[model.joint_id("l_knee_p").unwrap()].idx_q] += 0.2;
    ctl.set_posture(bent.as_slice()).unwrap();
    let pulled = ctl.step(q.as_slice(), v.as_slice(), 0.0, &[]).unwrap().qdd[knee];
    ctl.task_mut::<PostureTask>(posture).unwrap().weights[knee] = 0.0;
    let masked = ctl.step(q.as_slice(), v.as_slice(), 0.0, &[]).unwrap().qdd[knee];
    assert!(
        pulled > 0.5 && masked.abs() < 0.2 * pulled,
        "{pulled} {masked}"
    );
    // A wrong-length vector is an error at the step, not a panic.
    ctl.task_mut::<PostureTask>(posture).unwrap().weights = DVector::zeros(3);
    assert!(matches!(
        ctl.step(q.as_slice(), v.as_slice(), 0.0, &[]),
        Err(WbcError::BadSetting {
            field: "posture weights",
            ..
        })
    ));
}

#[test]
fn ids_stay_valid_when_others_are_removed() {
    let (mut ctl, q, _) = controller();
    let model = ctl.model().clone();
    let mut data = rbd::Data::new(&model);
    rbd::forward_kinematics(&model, &mut data, q.as_slice()).unwrap();
    let mut ids = Vec::new();
    for f in ["l_palm", "r_palm", "chest"] {
        let p = rbd::frame_placement(&model, &data, model.frame_id(f).unwrap());
        let task = FrameTask::new(&model, f, p, 20.0).unwrap();
        ids.push(ctl.add_task(Box::new(task), 5.0).unwrap());
    }
    ctl.remove_task(ids[1]).unwrap();
    assert_eq!(ctl.task::<FrameTask>(ids[2]).unwrap().name(), "frame chest");
    assert!(ctl.task::<FrameTask>(ids[1]).is_none());
    assert!(matches!(
        ctl.remove_task(ids[1]),
        Err(WbcError::UnknownId("task", _))
    ));
    assert!(matches!(
        ctl.set_task_weight(ids[1], 1.0),
        Err(WbcError::UnknownId(..))
    ));
    let names: Vec<String> = ctl.tasks().iter().map(|(_, n)| (*n).to_owned()).collect();
    assert_eq!(names, ["com", "posture", "frame l_palm", "frame chest"]);
    // A typed look-up of the wrong type finds nothing.
    assert!(ctl.task::<ComTask>(ids[0]).is_none());
}

#[test]
fn no_row_is_dropped_and_budgets_are_declared() {
    let (mut ctl, q, v) = controller();
    // Far more collision rows than the old fixed budget left room for (2 nv + 64 + contacts).
    let count = 120;
    for i in 0..count {
        let mut pose = rbd::spatial::Se3::identity();
        #[allow(clippy::cast_precision_loss)]
        let y = -0.6 + 0.01 * i as f64;
        pose.translation = Vector3::new(0.6, y, 0.6);
        ctl.add_collision(wbc::Collision {
            frame: "r_palm".into(),
            shape: wbc::Shape::Ball { radius: 0.03 },
            offset: rbd::spatial::Se3::identity(),
            obstacle: wbc::Obstacle::Environment {
                shape: wbc::Shape::Ball { radius: 0.02 },
                pose,
            },
            d_i: 5.0,
            d_s: 0.001,
            xi: 1.0,
        })
        .unwrap();
    }
    let feet_polygon = square(-0.03, -0.04, 0.05, 0.04);
    ctl.set_polygon(
        Morph::between(&feet_polygon, &square(-0.01, -0.01, 0.01, 0.01)).unwrap(),
        None,
        0.0,
        None,
    )
    .unwrap();
    let cmd = ctl
        .step(q.as_slice(), v.as_slice(), 0.0, &[])
        .unwrap()
        .clone();
    assert_eq!(cmd.collision_distances.len(), count);
    let torque_rows = 2 * (ctl.model().nv - 6);
    let qp = ctl.last_qp();
    assert_eq!(qp.b_in.len(), torque_rows + count + cmd.com_rows.len());
    assert!(!cmd.com_rows.is_empty());
}

#[test]
fn a_removal_ends_with_an_event_and_the_policy_is_a_setting() {
    for fraction in [0.05, 0.5] {
        let model = humanoid();
        let q0 = standing(&model);
        let settings = Settings {
            removal: wbc::RemovalPolicy {
                kappa: 1.0,
                force_fraction: fraction,
            },
            ..Settings::default()
        };
        let mut ctl = Controller::new(model.clone(), settings, feet()).unwrap();
        ctl.set_posture(q0.as_slice()).unwrap();
        let mut data = rbd::Data::new(&model);
        rbd::forward_kinematics(&model, &mut data, q0.as_slice()).unwrap();
        let l = rbd::frame_placement(&model, &data, model.frame_id("l_sole").unwrap()).translation;
        let r = rbd::frame_placement(&model, &data, model.frame_id("r_sole").unwrap()).translation;
        let both = square(l.x - 0.1, r.y - 0.05, l.x + 0.1, l.y + 0.05);
        let left = square(l.x - 0.1, l.y - 0.05, l.x + 0.1, l.y + 0.05);
        ctl.set_polygon(
            Morph::between(&both, &left).unwrap(),
            Some(KappaProfile::linear(1.5).unwrap()),
            0.0,
            Some("r_sole"),
        )
        .unwrap();
        ctl.set_force_limit("r_sole", Some(ForceLimit::Kappa))
            .unwrap();
        ctl.set_com_target(Some(Vector3::new(l.x, l.y, 0.7)));
        let r_id = ctl.contact_id("r_sole").unwrap();
        let (mut q, mut v) = (q0.clone(), DVector::zeros(model.nv));
        let mut events = Vec::new();
        for i in 0..500 {
            let cmd = ctl
                .step(q.as_slice(), v.as_slice(), f64::from(i) * 0.005, &[])
                .unwrap();
            events.extend(cmd.events.iter().map(|e| (i, *e)));
            q = cmd.q_des.clone();
            v = cmd.v_des.clone();
        }
        assert_eq!(events.len(), 1, "{events:?}");
        assert_eq!(events[0].1, Event::ContactRemoved(r_id));
        // κ reaches 1 at 1.5 s (period 300): the removal ends then, not before.
        assert!(events[0].0 >= 300, "{events:?}");
        assert_eq!(ctl.contacts()[1], ("r_sole", false));
    }
}

#[test]
fn minimum_normal_force_and_torque_scale_hold() {
    let (mut ctl, q, v) = controller();
    let weight = ctl.model().mass() * 9.81;
    ctl.set_min_normal_force("l_sole", 0.8 * weight).unwrap();
    let cmd = ctl.step(q.as_slice(), v.as_slice(), 0.0, &[]).unwrap();
    assert!(
        cmd.contact_forces[0].z >= 0.8 * weight - 1e-6,
        "{}",
        cmd.contact_forces[0].z
    );
    let fl = ctl.force_limits();
    assert_eq!(
        ctl.constraint::<ForceLimits>(fl)
            .unwrap()
            .minimum(ctl.contact_id("l_sole").unwrap()),
        0.8 * weight
    );
    // With a minimum on both feet above half the weight, the robot is pushed up.
    ctl.set_min_normal_force("r_sole", 0.8 * weight).unwrap();
    let cmd = ctl.step(q.as_slice(), v.as_slice(), 0.0, &[]).unwrap();
    assert!(cmd.contact_forces.iter().map(|f| f.z).sum::<f64>() >= 1.6 * weight - 1e-6);
    // A maximum below the minimum cannot hold: the error names the contact's limit.
    ctl.set_force_limit("r_sole", Some(ForceLimit::Fixed(0.5 * weight)))
        .unwrap();
    match ctl.step(q.as_slice(), v.as_slice(), 0.0, &[]) {
        Err(WbcError::Infeasible { constraint }) => assert!(
            constraint.contains("normal force") && constraint.contains("\"r_sole\""),
            "{constraint}"
        ),
        other => panic!("expected infeasible, got {other:?}"),
    }
    ctl.set_force_limit("r_sole", None).unwrap();
    ctl.set_min_normal_force("r_sole", 0.0).unwrap();
    ctl.set_min_normal_force("l_sole", 0.0).unwrap();
    // Torque limits scaled down to nothing cannot hold the robot up.
    let tl = ctl
        .constraints()
        .iter()
        .find(|(_, n)| *n == "torque limits")
        .map(|(id, _)| *id)
        .unwrap();
    ctl.constraint_mut::<TorqueLimits>(tl).unwrap().scale = 1e-6;
    assert!(ctl.step(q.as_slice(), v.as_slice(), 0.0, &[]).is_err());
    ctl.constraint_mut::<TorqueLimits>(tl).unwrap().scale = 1.0;
    assert!(ctl.step(q.as_slice(), v.as_slice(), 0.0, &[]).is_ok());
}

#[test]
fn contact_gains_pull_a_drifted_sole_back() {
    let (mut ctl, q, v) = controller();
    let gains = ContactGains {
        kp: 400.0,
        kd: Some(40.0),
    };
    ctl.set_contact_gains("l_sole", gains).unwrap();
    let ns = ctl.non_sliding();
    assert_eq!(
        ctl.constraint::<NonSliding>(ns)
            .unwrap()
            .gains(ctl.contact_id("l_sole").unwrap()),
        gains
    );
    // The first step records where the contact is; then the robot has slid 1 cm along x.
    ctl.step(q.as_slice(), v.as_slice(), 0.0, &[]).unwrap();
    let mut moved = q.clone();
    moved[0] += 0.01;
    let qdd = ctl
        .step(moved.as_slice(), v.as_slice(), 0.005, &[])
        .unwrap()
        .qdd
        .clone();
    let model = ctl.model();
    let mut data = rbd::Data::new(model);
    let f = model.frame_id("l_sole").unwrap();
    let j = rbd::frame_jacobian(model, &mut data, moved.as_slice(), f)
        .unwrap()
        .clone();
    let a = &j * &qdd;
    // The sole accelerates back: a_x = −kp e_x = −4 m/s² (v = 0, no drift).
    assert!((a[0] + 400.0 * 0.01).abs() < 1e-6, "{}", a[0]);
    assert!(ctl
        .set_contact_gains("l_sole", ContactGains { kp: -1.0, kd: None })
        .is_err());
}

#[test]
fn cop_and_contact_force_tasks_shape_the_forces() {
    let (mut ctl, q, v) = controller();
    let l = ctl.contact_id("l_sole").unwrap();
    let r = ctl.contact_id("r_sole").unwrap();
    let weight = ctl.model().mass() * 9.81;
    let split = |ctl: &mut Controller| {
        let cmd = ctl.step(q.as_slice(), v.as_slice(), 0.0, &[]).unwrap();
        (
            cmd.contact_forces[0].z,
            cmd.contact_forces[1].z,
            cmd.point_forces.clone(),
        )
    };
    // Ask for 70% on the left foot: the split follows.
    let tl = ctl
        .add_task(
            Box::new(ContactForceTask::new(
                l,
                Vector3::new(0.0, 0.0, 0.7 * weight),
            )),
            100.0,
        )
        .unwrap();
    let tr = ctl
        .add_task(
            Box::new(ContactForceTask::new(
                r,
                Vector3::new(0.0, 0.0, 0.3 * weight),
            )),
            100.0,
        )
        .unwrap();
    let (fl, fr, _) = split(&mut ctl);
    assert!((fl / (fl + fr) - 0.7).abs() < 0.05, "{fl} {fr}");
    ctl.remove_task(tl).unwrap();
    ctl.remove_task(tr).unwrap();
    // The CoP of the left sole towards its toe (x = +0.08 m in the sole frame).
    let points = ctl.contact(l).unwrap().points.clone();
    let cop_x = |forces: &[Vector3<f64>]| {
        let fz: f64 = forces[..4].iter().map(|f| f.z).sum();
        forces[..4]
            .iter()
            .zip(&points)
            .map(|(f, p)| f.z * p.x)
            .sum::<f64>()
            / fz
    };
    let (_, _, before) = split(&mut ctl);
    ctl.add_task(
        Box::new(CopTask::new(l, &points, Point2::new(0.08, 0.0))),
        1000.0,
    )
    .unwrap();
    let (_, _, after) = split(&mut ctl);
    assert!(
        (cop_x(&after) - 0.08).abs() < 0.01 && (cop_x(&before) - 0.08).abs() > 0.03,
        "{} {}",
        cop_x(&before),
        cop_x(&after)
    );
}

#[test]
fn a_gripper_contact_has_a_cone_per_finger() {
    let (mut ctl, q, v) = controller();
    // Two fingers pinching along the palm's y: normals ±y into the robot.
    let grip = ContactSpec::gripper(
        "r_palm",
        vec![Vector3::new(0.0, 0.03, 0.0), Vector3::new(0.0, -0.03, 0.0)],
        vec![Vector3::new(0.0, -1.0, 0.0), Vector3::new(0.0, 1.0, 0.0)],
        0.5,
    );
    let g = ctl.add_contact(grip).unwrap();
    ctl.set_min_normal_force("r_palm", 40.0).unwrap();
    let cmd = ctl
        .step(q.as_slice(), v.as_slice(), 0.0, &[])
        .unwrap()
        .clone();
    let model = ctl.model();
    let mut data = rbd::Data::new(model);
    rbd::forward_kinematics(model, &mut data, q.as_slice()).unwrap();
    let rot = rbd::frame_placement(model, &data, model.frame_id("r_palm").unwrap()).rotation;
    let mu: f64 = 0.5;
    for (i, n) in [Vector3::new(0.0, -1.0, 0.0), Vector3::new(0.0, 1.0, 0.0)]
        .iter()
        .enumerate()
    {
        let f = cmd.point_forces[8 + i];
        let nw = rot * n;
        let normal = f.dot(&nw);
        // Inside its own finger's cone (the inscribed pyramid), pressing.
        assert!(
            normal > 0.0 && (f - nw * normal).norm() <= mu * normal + 1e-6,
            "{f}"
        );
    }
    // The pinch squeezes: 40 N on the fingers' normals in sum, the total nearly cancels along y.
    let total = cmd.contact_forces[g.index()];
    let squeeze: f64 = (0..2)
        .map(|i| {
            cmd.point_forces[8 + i]
                .dot(&(rot * [Vector3::new(0.0, -1.0, 0.0), Vector3::new(0.0, 1.0, 0.0)][i]))
        })
        .sum();
    assert!(
        squeeze >= 40.0 - 1e-6 && total.norm() < squeeze,
        "{squeeze} {total}"
    );
    assert!(ctl
        .add_contact(ContactSpec {
            normals: vec![Vector3::z()],
            ..ContactSpec::gripper("r_palm", vec![Vector3::zeros(); 2], vec![], 0.5)
        })
        .is_err());
}

/// The QP in physical units (forces in N, slack in m/s) from the controller's scaled one: with
/// x = D y, H → D⁻¹ H D⁻¹, g → D⁻¹ g, A → A D⁻¹, bounds → D bounds.
fn unscaled(p: &qp::OwnedQp, d: &[f64]) -> qp::OwnedQp {
    let n = p.n();
    let mut u = p.clone();
    for i in 0..n {
        for k in 0..n {
            u.h[i * n + k] /= d[i] * d[k];
        }
        u.g[i] /= d[i];
        u.lower[i] *= d[i];
        u.upper[i] *= d[i];
    }
    for a in [&mut u.a_eq, &mut u.a_in] {
        for (idx, x) in a.iter_mut().enumerate() {
            *x /= d[idx % n];
        }
    }
    u
}

#[test]
fn the_scaled_qp_has_the_same_answer_for_any_solver() {
    let model = humanoid();
    let q0 = standing(&model);
    let mut ctl = Controller::new(model.clone(), Settings::default(), feet()).unwrap();
    ctl.set_posture(q0.as_slice()).unwrap();
    let mut data = rbd::Data::new(&model);
    rbd::forward_kinematics(&model, &mut data, q0.as_slice()).unwrap();
    let l = rbd::frame_placement(&model, &data, model.frame_id("l_sole").unwrap()).translation;
    let r = rbd::frame_placement(&model, &data, model.frame_id("r_sole").unwrap()).translation;
    let both = square(l.x - 0.1, r.y - 0.05, l.x + 0.1, l.y + 0.05);
    let left = square(l.x - 0.1, l.y - 0.05, l.x + 0.1, l.y + 0.05);
    ctl.set_polygon(
        Morph::between(&both, &left).unwrap(),
        Some(KappaProfile::linear(1.0).unwrap()),
        0.0,
        Some("r_sole"),
    )
    .unwrap();
    ctl.set_force_limit("r_sole", Some(ForceLimit::Kappa))
        .unwrap();
    ctl.set_com_target(Some(Vector3::new(r.x, r.y, 0.7)));
    let weight = model.mass() * 9.81;
    let slack_scale = 1.0 / Settings::default().weights.slack.sqrt();
    let (mut q, mut v) = (q0.clone(), DVector::zeros(model.nv));
    let (mut worst_ours, mut worst_clarabel, mut with_rows) = (0.0f64, 0.0f64, 0);
    let (mut worst_forces, mut worst_objective) = (0.0f64, 0.0f64);
    for i in 0..240 {
        let cmd = ctl
            .step(q.as_slice(), v.as_slice(), f64::from(i) * 0.005, &[])
            .unwrap()
            .clone();
        if i % 6 == 0 {
            let p = ctl.last_qp();
            let n = p.n();
            let mut d = vec![1.0; n];
            for x in &mut d[model.nv..n - 1] {
                *x = weight;
            }
            d[n - 1] = slack_scale;
            // The controller's answer in physical units.
            let mut y = cmd.qdd.as_slice().to_vec();
            y.extend_from_slice(&cmd.lambda);
            y.push(cmd.slack);
            let scale = y.iter().fold(1.0f64, |m, x| m.max(x.abs()));
            // Our solver on the unscaled problem, Clarabel on the scaled one.
            let u = unscaled(&p, &d);
            let mut solver = qp::Solver::new(qp::Settings::default());
            let x = solver.solve_qp(&u.view(), &[]).unwrap().x.clone();
            let (z, _) = clarabel_solve(&p).expect("clarabel solves it");
            // q̈ and the objective are what the problem determines; the split of the forces
            // between contacts is set only by the λ regularisation, a direction so flat (1e-6 on
            // forces in units of m g) that an interior-point method's gap tolerance cannot see it.
            let obj = |w: &[f64]| {
                let hw: f64 = (0..n)
                    .map(|a| (0..n).map(|b| p.h[a * n + b] * w[a] * w[b]).sum::<f64>())
                    .sum();
                0.5 * hw + (0..n).map(|a| p.g[a] * w[a]).sum::<f64>()
            };
            let ys: Vec<f64> = (0..n).map(|a| y[a] / d[a]).collect();
            let xs: Vec<f64> = (0..n).map(|a| x[a] / d[a]).collect();
            let (o, oc, ou) = (obj(&ys), obj(&z), obj(&xs));
            let qscale = y[..model.nv].iter().fold(1.0f64, |m, x| m.max(x.abs()));
            for k in 0..model.nv {
                worst_ours = worst_ours.max((x[k] - y[k]).abs() / qscale);
                worst_clarabel = worst_clarabel.max((z[k] - y[k]).abs() / qscale);
            }
            for k in model.nv..n {
                worst_forces = worst_forces.max((x[k] - y[k]).abs() / scale);
            }
            worst_objective = worst_objective
                .max((oc - o) / o.abs().max(1.0))
                .max(((ou - o) / o.abs().max(1.0)).abs());
            with_rows += usize::from(!cmd.com_rows.is_empty());
        }
        q = cmd.q_des.clone();
        v = cmd.v_des.clone();
    }
    eprintln!(
        "worst relative difference of qdd: ours unscaled {worst_ours:.2e}, clarabel \
         {worst_clarabel:.2e}; of the forces, ours unscaled {worst_forces:.2e}; objective \
         {worst_objective:.2e}"
    );
    assert!(with_rows > 10, "{with_rows}");
    assert!(worst_ours < 1e-9, "ours unscaled: {worst_ours:e}");
    assert!(worst_clarabel < 1e-6, "clarabel: {worst_clarabel:e}");
    assert!(worst_objective < 1e-8, "objective: {worst_objective:e}");
    assert!(worst_forces < 1e-4, "forces: {worst_forces:e}");
}

#[test]
fn the_angular_momentum_task_damps_the_bodys_spin() {
    let (mut ctl, q, _) = controller();
    let model = ctl.model().clone();
    // The arms swinging: the robot has angular momentum about its CoM.
    let mut v = DVector::zeros(model.nv);
    for (joint, rate) in [
        ("l_shoulder_p", 1.0),
        ("r_shoulder_p", -1.0),
        ("l_elbow_p", 0.5),
    ] {
        v[model.joints[model.joint_id(joint).unwrap()].idx_v] = rate;
    }
    let mut data = rbd::Data::new(&model);
    rbd::update_all(&model, &mut data, q.as_slice(), v.as_slice()).unwrap();
    let mut ag = nalgebra::DMatrix::zeros(6, model.nv);
    rbd::read::centroidal_momentum_matrix(&model, &data, &mut ag).unwrap();
    let drift = rbd::read::centroidal_momentum_drift(&model, &data).unwrap();
    let l = (&ag * &v).rows(3, 3).into_owned();
    assert!(l.norm() > 0.1, "{l}");
    let kp = 5.0;
    let lrate = |ctl: &mut Controller| {
        let qdd = ctl
            .step(q.as_slice(), v.as_slice(), 0.0, &[])
            .unwrap()
            .qdd
            .clone();
        (&ag * qdd).rows(3, 3).into_owned() + drift.fixed_rows::<3>(3)
    };
    let free = lrate(&mut ctl);
    let am = ctl
        .add_task(
            Box::new(wbc::task::AngularMomentumTask::new(kp).unwrap()),
            1000.0,
        )
        .unwrap();
    let damped = lrate(&mut ctl);
    let want = -l * kp;
    assert!(
        (damped - &want).norm() < 0.2 * (free - &want).norm(),
        "{free} {damped} {want}"
    );
    assert_eq!(ctl.tasks().last().unwrap(), &(am, "angular momentum"));
}

#[test]
fn the_force_change_task_keeps_commanded_forces_from_jumping() {
    // A step of the split target between periods (70/30 to 30/70 of the weight on the feet):
    // without the regularisation the forces follow at once, with it they move a fraction.
    let weight = humanoid().mass() * 9.81;
    let jump = |with: bool| {
        let (mut ctl, q, v) = controller();
        let l = ctl.contact_id("l_sole").unwrap();
        let split = ctl
            .add_task(
                Box::new(ContactForceTask::new(
                    l,
                    Vector3::new(0.0, 0.0, 0.7 * weight),
                )),
                10.0,
            )
            .unwrap();
        if with {
            ctl.add_task(Box::new(ForceChangeTask::new()), 100.0)
                .unwrap();
        }
        let before = ctl
            .step(q.as_slice(), v.as_slice(), 0.0, &[])
            .unwrap()
            .contact_forces[0];
        ctl.task_mut::<ContactForceTask>(split).unwrap().reference.z = 0.3 * weight;
        let after = ctl
            .step(q.as_slice(), v.as_slice(), 0.005, &[])
            .unwrap()
            .contact_forces[0];
        (before.z, after.z)
    };
    let (b0, a0) = jump(false);
    let (b1, a1) = jump(true);
    assert!(b0 > 0.6 * weight && a0 < 0.4 * weight, "{b0} {a0}");
    assert!(
        (a1 - b1).abs() < 0.2 * (a0 - b0).abs(),
        "with the task the left foot's force moves {} N, without {} N",
        a1 - b1,
        a0 - b0
    );
}

#[test]
fn a_joint_measured_past_its_velocity_limit_is_asked_to_return_not_to_stop_at_once() {
    let (mut ctl, q, mut v) = controller();
    let model = ctl.model().clone();
    let j = &model.joints[model.joint_id("l_elbow_p").unwrap()];
    // Three times over the limit: stopping within one period would take 2 v_max / dt.
    v[j.idx_v] = 3.0 * j.velocity_limit;
    let cmd = ctl
        .step(q.as_slice(), v.as_slice(), 0.0, &[])
        .expect("the bound stays reachable")
        .clone();
    let back = wbc::constraint::JointLimits::default().return_time;
    let asked = -2.0 * j.velocity_limit / back;
    let qdd = cmd.qdd[j.idx_v];
    // At least the return's deceleration, far from the one-period stop's.
    let stop = -2.0 * j.velocity_limit / 0.005;
    assert!(
        qdd <= asked + 1e-9 * asked.abs() && qdd > 0.5 * stop,
        "{qdd} against the return's {asked} and the stop's {stop}"
    );
}

#[test]
fn an_added_contact_takes_its_load_as_kappa_rises() {
    let (mut ctl, q, v) = controller();
    let model = ctl.model().clone();
    let mut data = rbd::Data::new(&model);
    rbd::forward_kinematics(&model, &mut data, q.as_slice()).unwrap();
    let l = rbd::frame_placement(&model, &data, model.frame_id("l_sole").unwrap()).translation;
    let r = rbd::frame_placement(&model, &data, model.frame_id("r_sole").unwrap()).translation;
    let left = square(l.x - 0.1, l.y - 0.05, l.x + 0.1, l.y + 0.05);
    let both = square(l.x - 0.1, r.y - 0.05, l.x + 0.1, l.y + 0.05);
    // Adding the right sole: the polygon grows over 1 s, the right foot's limit with it.
    ctl.set_polygon(
        Morph::between(&left, &both).unwrap(),
        Some(KappaProfile::linear(1.0).unwrap()),
        0.0,
        None,
    )
    .unwrap();
    ctl.set_force_limit("r_sole", Some(ForceLimit::KappaRising))
        .unwrap();
    let weight = model.mass() * 9.81;
    for t in [0.0, 0.25, 0.5, 1.0] {
        let cmd = ctl.step(q.as_slice(), v.as_slice(), t, &[]).unwrap();
        let (kappa, right) = (cmd.kappa[0], cmd.contact_forces[1].z);
        assert!(
            right <= weight * kappa + 1e-6 * weight,
            "t = {t}: {right} N at kappa {kappa}"
        );
        if t == 0.0 {
            assert!(
                right.abs() < 1e-9 * weight,
                "nothing at kappa = 0: {right} N"
            );
        }
    }
}

#[test]
fn soft_contacts_follow_the_rigid_answer() {
    let model = humanoid();
    let q = standing(&model);
    let v = DVector::zeros(model.nv);
    let build = |contact_weight| {
        let settings = Settings {
            contact_weight,
            ..Settings::default()
        };
        let mut ctl = Controller::new(model.clone(), settings, feet()).unwrap();
        ctl.set_posture(q.as_slice()).unwrap();
        ctl
    };
    let (mut rigid, mut soft) = (build(None), build(Some(1e6)));
    let a = rigid
        .step(q.as_slice(), v.as_slice(), 0.0, &[])
        .unwrap()
        .clone();
    let b = soft
        .step(q.as_slice(), v.as_slice(), 0.0, &[])
        .unwrap()
        .clone();
    assert_eq!(soft.last_qp().b_eq.len() + 12, rigid.last_qp().b_eq.len());
    let scale = a.qdd.amax().max(1.0);
    assert!(
        (&a.qdd - &b.qdd).amax() < 1e-3 * scale,
        "{}",
        (&a.qdd - &b.qdd).amax()
    );
    // The contacts' accelerations follow their reference to the weight's precision.
    let model = rigid.model().clone();
    let mut data = rbd::Data::new(&model);
    rbd::update_all(&model, &mut data, q.as_slice(), v.as_slice()).unwrap();
    let mut j = nalgebra::DMatrix::zeros(6, model.nv);
    for sole in ["l_sole", "r_sole"] {
        let id = model.frame_id(sole).unwrap();
        rbd::read::frame_jacobian(&model, &data, id, &mut j).unwrap();
        let drift = rbd::read::frame_drift(&model, &data, id).unwrap();
        let acc = &j * &b.qdd + drift;
        assert!(acc.amax() < 1e-3, "{sole}: {}", acc.amax());
    }
}

#[test]
fn a_known_external_force_enters_the_equation_of_motion() {
    // 60 N up and 20 N along x on the right palm: the commanded motion obeys the whole robot's
    // momentum balance m c̈ = Σ f_contacts + f_external + m g, and the feet carry the rest.
    let (mut ctl, q, v) = controller();
    let model = ctl.model().clone();
    let weight = model.mass() * 9.81;
    let mut data = rbd::Data::new(&model);
    let j = rbd::com_jacobian(&model, &mut data, q.as_slice())
        .unwrap()
        .clone();
    let drift = rbd::com_drift(&model, &mut data, q.as_slice(), v.as_slice()).unwrap();
    let balance = |ctl: &mut Controller, external: Vector3<f64>| {
        let cmd = ctl.step(q.as_slice(), v.as_slice(), 0.0, &[]).unwrap();
        let acc = &j * &cmd.qdd;
        let acc = Vector3::new(acc[0], acc[1], acc[2]) + drift;
        let feet: Vector3<f64> = cmd.contact_forces.iter().sum();
        let residual = acc * model.mass() - (feet + external + model.gravity * model.mass());
        (residual.norm(), feet)
    };
    let (r0, f0) = balance(&mut ctl, Vector3::zeros());
    let push = Vector3::new(20.0, 0.0, 60.0);
    ctl.set_external_force("r_palm", Some(push)).unwrap();
    assert_eq!(ctl.external_forces().len(), 1);
    let (r1, f1) = balance(&mut ctl, push);
    assert!(r0 < 1e-6 * weight && r1 < 1e-6 * weight, "{r0} {r1}");
    assert!((f0.z - f1.z - 60.0).abs() < 2.0, "{} -> {} N", f0.z, f1.z);
    // Cleared, the answer is the one without.
    ctl.set_external_force("r_palm", None).unwrap();
    let (_, f2) = balance(&mut ctl, Vector3::zeros());
    assert!((f2 - f0).norm() < 1e-6 * weight);
    assert!(ctl.set_external_force("no_such_frame", Some(push)).is_err());
    assert!(ctl
        .set_external_force("r_palm", Some(Vector3::new(f64::NAN, 0.0, 0.0)))
        .is_err());
}

#[test]
fn the_tangential_force_task_puts_the_forces_along_the_normals() {
    // Soles whose contact normals lean 20° inwards (a V-shaped floor): the weight can be carried
    // by vertical forces (tangential on each sole) or by forces along both normals, whose
    // horizontal parts cancel. The regularisation picks the second.
    let lean = 20f64.to_radians();
    let mut contacts = feet();
    contacts[0].normal = Vector3::new(0.0, -lean.sin(), lean.cos());
    contacts[1].normal = Vector3::new(0.0, lean.sin(), lean.cos());
    let model = humanoid();
    let q = standing(&model);
    let v = DVector::zeros(model.nv);
    let angle = |weight: f64| {
        let mut settings = Settings::default();
        settings.weights.tangential = weight;
        let mut ctl = Controller::new(model.clone(), settings, contacts.clone()).unwrap();
        ctl.set_posture(q.as_slice()).unwrap();
        let cmd = ctl.step(q.as_slice(), v.as_slice(), 0.0, &[]).unwrap();
        let total: Vector3<f64> = cmd.contact_forces.iter().sum();
        let worst = cmd
            .contact_forces
            .iter()
            .zip(&contacts)
            .map(|(f, c)| f.angle(&c.normal).to_degrees())
            .fold(0.0, f64::max);
        (worst, total.z)
    };
    let (without, z0) = angle(0.0);
    let (with, z1) = angle(1.0);
    let weight = model.mass() * 9.81;
    assert!((z0 - weight).abs() < 0.05 * weight && (z1 - weight).abs() < 0.05 * weight);
    assert!(
        without > 4.0 && with < 0.5 * without,
        "{without}° without, {with}° with"
    );
}

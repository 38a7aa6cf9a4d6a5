//! Sanity of the simulator itself: bodies placed where rbd's kinematics puts them, momentum
//! conserved without gravity or contacts, a resting box's contact force equal to its weight (flat
//! and on a slope, friction included), PD servos at their gravity torques and effort limits, and
//! deterministic steps.

#[path = "../../../tests/support/rng.rs"]
mod rng;
use rng::Rng;

use nalgebra::Vector3;
use sim::{Settings, Simulation};

fn humanoid() -> rbd::Model {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/robots/stancekit_humanoid.urdf"
    );
    rbd::Model::from_urdf_file(std::path::Path::new(p), true).unwrap()
}

fn random_q(model: &rbd::Model, seed: u64) -> Vec<f64> {
    let mut rng = Rng(seed);
    let mut rand = move || rng.symmetric();
    let mut q = model.neutral().as_slice().to_vec();
    q[0] = 0.3 * rand();
    q[1] = 0.3 * rand();
    q[2] = 1.0 + 0.1 * rand();
    let quat = nalgebra::UnitQuaternion::from_euler_angles(0.3 * rand(), 0.3 * rand(), rand());
    q[3..7].copy_from_slice(&[quat.i, quat.j, quat.k, quat.w]);
    for j in &model.joints {
        if j.nq == 1 {
            let (lo, hi) = j.position_limits;
            q[j.idx_q] = if lo.is_finite() && hi.is_finite() {
                lo + (hi - lo) * 0.5 * (rand() + 1.0)
            } else {
                rand()
            };
        }
    }
    q
}

/// The simulation's body of joint `i` of `model`.
fn link(model: &rbd::Model, i: usize) -> sim::Body {
    sim::Body::Link(model.joint_ids().nth(i).unwrap())
}

#[test]
fn bodies_start_where_the_kinematics_puts_them() {
    let model = humanoid();
    let mut data = rbd::Data::new(&model);
    for seed in [1, 2, 3] {
        let q = random_q(&model, seed);
        let sim = Simulation::new(&model, &q, Settings::default()).unwrap();
        rbd::forward_kinematics(&model, &mut data, &q).unwrap();
        for i in 1..model.joints.len() {
            let (t, r) = sim.body_pose(link(&model, i)).unwrap();
            assert!(
                (t - data.o_m_i[i].translation).norm() < 1e-9,
                "joint {} at {t} vs {}",
                model.joints[i].name,
                data.o_m_i[i].translation
            );
            assert!(
                (r - data.o_m_i[i].rotation).norm() < 1e-9,
                "joint {} rotation",
                model.joints[i].name
            );
        }
    }
}

/// Relative drift of the linear and angular momentum over 0.5 s of free motion (no gravity, no
/// contacts) at physics step `dt`, from mid-range joints with velocities of up to 0.2 rad/s.
fn momentum_drift(model: &rbd::Model, dt: f64) -> (f64, f64) {
    let mut q = model.neutral();
    q[2] = 1.0;
    for j in &model.joints {
        if j.nq == 1 && j.position_limits.0.is_finite() {
            q[j.idx_q] = 0.5 * (j.position_limits.0 + j.position_limits.1);
        }
    }
    let mut sim = Simulation::new(
        model,
        q.as_slice(),
        Settings {
            gravity: 0.0,
            dt,
            ..Settings::default()
        },
    )
    .unwrap();
    let v: Vec<f64> = (0..model.nv)
        .map(|i| 0.2 * ((i as f64) * 1.7).sin())
        .collect();
    sim.set_velocities(&v).unwrap();
    // The bodies' velocities follow the multibody's after a step.
    sim.step();
    let (p0, l0) = sim.momentum();
    assert!(p0.norm() > 1.0 && l0.norm() > 0.1, "{p0} {l0}");
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    for _ in 0..(0.5 / dt).round() as usize {
        sim.step();
    }
    let (p1, l1) = sim.momentum();
    ((p1 - p0).norm() / p0.norm(), (l1 - l0).norm() / l0.norm())
}

#[test]
fn momentum_drift_is_first_order_in_the_step() {
    // rapier integrates the multibody in reduced coordinates with a first-order scheme: the
    // momentum of a free robot is not kept to round-off but drifts by O(h), h the substep. Halving
    // the step halves the drift (measured over 1 s: 1.5e-5 linear, 4.2e-6 angular at 2 ms with 4
    // substeps; 5.8e-5 with one substep; 3.6e-6 with 16).
    let model = humanoid();
    let (p2, l2) = momentum_drift(&model, 0.002);
    let (p1, l1) = momentum_drift(&model, 0.001);
    eprintln!("relative momentum drift over 0.5 s: linear {p2:.2e} (2 ms), {p1:.2e} (1 ms); angular {l2:.2e}, {l1:.2e}");
    assert!(p2 < 1e-4 && l2 < 1e-4, "{p2} {l2}");
    for (coarse, fine) in [(p2, p1), (l2, l1)] {
        let ratio = fine / coarse;
        assert!(
            (0.4..0.6).contains(&ratio),
            "drift ratio {ratio} for a step halved: not first order"
        );
    }
}

#[test]
fn a_resting_box_weighs_its_weight() {
    let model = humanoid();
    let q = random_q(&model, 1);
    let mut sim = Simulation::new(&model, &q, Settings::default()).unwrap();
    // The robot floats far above; the floor and a 3 kg box sit below it.
    sim.add_box(
        Vector3::new(5.0, 0.0, -0.5),
        Vector3::new(1.0, 1.0, 0.5),
        0.8,
    )
    .unwrap();
    sim.add_free_box(
        Vector3::new(5.0, 0.0, 0.1),
        Vector3::new(0.1, 0.1, 0.1),
        3.0,
        0.8,
    )
    .unwrap();
    let mut force = 0.0;
    for i in 0..500 {
        sim.step();
        if i >= 400 {
            force += sim.total_contact_force() / 100.0;
        }
    }
    let weight = 3.0 * 9.81;
    assert!(
        (force - weight).abs() < 0.01 * weight,
        "{force} N for {weight} N"
    );
}

#[test]
fn state_reads_back_in_pinocchio_conventions() {
    // After a free motion (no gravity), rbd's kinematics at the state read back puts every body
    // where rapier has it (to 1e-9), and rbd's Jacobians at (q, v) give rapier's body velocities.
    let model = humanoid();
    let q = random_q(&model, 11);
    let mut sim = Simulation::new(
        &model,
        &q,
        Settings {
            gravity: 0.0,
            ..Settings::default()
        },
    )
    .unwrap();
    let v: Vec<f64> = (0..model.nv)
        .map(|i| 0.3 * ((i as f64) * 0.9).cos())
        .collect();
    sim.set_velocities(&v).unwrap();
    for _ in 0..100 {
        sim.step();
    }
    let (q1, v1) = sim.state();
    rbd::check_q(&model, q1.as_slice()).unwrap();
    let mut data = rbd::Data::new(&model);
    rbd::forward_kinematics(&model, &mut data, q1.as_slice()).unwrap();
    for i in 1..model.joints.len() {
        let (t, r) = sim.body_pose(link(&model, i)).unwrap();
        assert!(
            (t - data.o_m_i[i].translation).norm() < 1e-9,
            "{}",
            model.joints[i].name
        );
        assert!(
            (r - data.o_m_i[i].rotation).norm() < 1e-9,
            "{}",
            model.joints[i].name
        );
    }
    for (i, joint) in model.joints.iter().enumerate().skip(1) {
        let Some(f) = model.frame_id(&joint.name) else {
            continue;
        };
        let j = rbd::frame_jacobian(&model, &mut data, q1.as_slice(), f)
            .unwrap()
            .clone();
        let vel = &j * &v1;
        let (lin, ang) = sim.body_velocity(link(&model, i)).unwrap();
        // rapier's body velocities come from its generalized velocity at the step's start pose,
        // rbd's from the end pose: they agree to O(dt) (about 1e-4 relative here), and a sign or
        // frame error would be O(1).
        assert!(
            (Vector3::new(vel[3], vel[4], vel[5]) - ang).norm() < 1e-3 * (1.0 + ang.norm()),
            "{} angular",
            joint.name
        );
        assert!(
            (Vector3::new(vel[0], vel[1], vel[2]) - lin).norm() < 1e-3 * (1.0 + lin.norm()),
            "{} linear",
            joint.name
        );
    }
}

#[test]
fn a_box_on_a_slope_reads_its_weight_as_normal_and_friction_force() {
    // 20° slope, μ = 0.7 > tan 20°: the box sticks, so the contact wrench balances its weight.
    let model = humanoid();
    let mut sim = Simulation::new(
        &model,
        model.neutral().as_slice(),
        Settings {
            dt: 0.001,
            ..Settings::default()
        },
    )
    .unwrap();
    for j in model.joint_ids() {
        sim.set_body_collisions(j, false).unwrap();
    }
    let tilt =
        nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), -20f64.to_radians()).into_inner();
    let slab = Vector3::new(5.0, 0.0, -2.0);
    sim.add_solid(
        sim::Solid::Box {
            half_extents: Vector3::new(1.0, 1.0, 0.1),
        },
        slab,
        &tilt,
        0.7,
    )
    .unwrap();
    let n = tilt * Vector3::z();
    let centre = slab + n * (0.1 + 0.05 + 0.001);
    let mass = 2.0;
    let b = sim::Body::Free(
        sim.add_free_box(centre, Vector3::new(0.1, 0.1, 0.05), mass, 0.7)
            .unwrap(),
    );
    // The box starts axis-aligned; it settles flat on the slope within the first tenth of a second.
    for _ in 0..1500 {
        sim.step();
    }
    let w = sim
        .contact_wrenches()
        .into_iter()
        .find(|w| w.body == b)
        .expect("the box touches the slope");
    let weight = mass * 9.81;
    assert!(
        (w.force - Vector3::new(0.0, 0.0, weight)).norm() < 0.01 * weight,
        "contact force {} for a weight {weight} N",
        w.force
    );
    let tangential = w.force - n * w.force.dot(&n);
    assert!(
        (tangential.norm() - weight * 20f64.to_radians().sin()).abs() < 0.01 * weight,
        "friction {}",
        tangential.norm()
    );
    // The torque is about the body frame's origin, the box's centre and CoM: it vanishes at rest.
    assert!(w.torque.norm() < 0.01 * weight * 0.1, "torque {}", w.torque);
    let (v, _) = sim.body_velocity(b).unwrap();
    assert!(v.norm() < 1e-3, "the box sticks: {v}");
}

fn fixed_humanoid() -> rbd::Model {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/robots/stancekit_humanoid.urdf"
    );
    rbd::Model::from_urdf_file(std::path::Path::new(p), false).unwrap()
}

#[test]
fn pd_motors_hold_a_posture_with_the_gravity_torques() {
    let model = fixed_humanoid();
    let mut q = model.neutral();
    for (name, value) in [
        ("r_shoulder_p", -0.8),
        ("r_elbow_p", -0.9),
        ("l_shoulder_r", 0.5),
        ("waist_p", 0.2),
        ("l_hip_p", -0.4),
    ] {
        q[model.joints[model.joint_id(name).unwrap()].idx_q] = value;
    }
    let mut sim = Simulation::new(
        &model,
        q.as_slice(),
        Settings {
            dt: 0.001,
            ..Settings::default()
        },
    )
    .unwrap();
    sim.set_gains(|_| {
        Some(sim::Gains {
            kp: 2000.0,
            kd: 20.0,
        })
    })
    .unwrap();
    sim.set_targets(q.as_slice(), &vec![0.0; model.nv]).unwrap();
    for _ in 0..2000 {
        sim.step();
    }
    let (qs, vs) = sim.state();
    assert!(
        vs.amax() < 1e-3,
        "settled: {} at dof {}",
        vs.amax(),
        vs.iamax()
    );
    // The servos' torques at rest are the gravity torques at the reached posture.
    let mut data = rbd::Data::new(&model);
    let zero = vec![0.0; model.nv];
    let g = rbd::rnea(&model, &mut data, qs.as_slice(), &zero, &zero)
        .unwrap()
        .clone();
    let tau = sim.motor_torques();
    let scale = g.amax();
    for i in 0..model.nv {
        assert!(
            (tau[i] - g[i]).abs() < 0.01 * scale,
            "dof {i}: servo {} vs gravity {}",
            tau[i],
            g[i]
        );
    }
    // Stiffness 2000 N m/rad: the posture sags by g / kp at most.
    for i in 0..model.nv {
        assert!(
            (qs[i] - q[i]).abs() < g[i].abs() / 2000.0 + 1e-4,
            "dof {i} sags {}",
            qs[i] - q[i]
        );
    }
}

#[test]
fn effort_limits_clamp_the_servos() {
    // The right elbow alone driven towards a target far away by a stiff servo, every other joint
    // passive, no gravity: the servo saturates at the URDF's effort limit, so the first step's
    // acceleration is the forward dynamics of that torque alone.
    let model = fixed_humanoid();
    let elbow = model.joint_id("r_elbow_p").unwrap();
    let dof = model.joints[elbow].idx_v;
    let limit = model.joints[elbow].effort_limit;
    assert!(limit.is_finite());
    // Every joint mid-range, away from the limits rapier enforces (rbd's dynamics has none).
    let mut q = model.neutral();
    for j in &model.joints {
        if j.nq == 1 && j.position_limits.0.is_finite() {
            q[j.idx_q] = 0.5 * (j.position_limits.0 + j.position_limits.1);
        }
    }
    let dt = 0.001;
    let mut sim = Simulation::new(
        &model,
        q.as_slice(),
        Settings {
            gravity: 0.0,
            dt,
            ..Settings::default()
        },
    )
    .unwrap();
    sim.set_gains(|j| (j == elbow).then_some(sim::Gains { kp: 1e6, kd: 10.0 }))
        .unwrap();
    let mut target = q.clone();
    target[model.joints[elbow].idx_q] -= 1.0;
    sim.set_targets(target.as_slice(), &vec![0.0; model.nv])
        .unwrap();
    assert_eq!(sim.motor_torques()[dof], -limit);
    sim.step();
    let (_, v) = sim.state();
    let mut weightless = model.clone();
    weightless.gravity = Vector3::zeros();
    let mut data = rbd::Data::new(&weightless);
    let zero = vec![0.0; model.nv];
    let mut tau = vec![0.0; model.nv];
    tau[dof] = -limit;
    let qdd = rbd::forward_dynamics(&weightless, &mut data, q.as_slice(), &zero, &tau)
        .unwrap()
        .clone();
    for i in 0..model.nv {
        assert!(
            (v[i] - qdd[i] * dt).abs() < 0.02 * (qdd[dof] * dt).abs(),
            "dof {i}: {} vs {}",
            v[i],
            qdd[i] * dt
        );
    }
}

#[test]
fn steps_are_deterministic() {
    let model = humanoid();
    let run = || {
        let mut q = model.neutral();
        q[2] = 0.95;
        let mut sim = Simulation::new(&model, q.as_slice(), Settings::default()).unwrap();
        sim.add_box(
            Vector3::new(0.0, 0.0, -0.5),
            Vector3::new(2.0, 2.0, 0.5),
            0.8,
        )
        .unwrap();
        sim.set_gains(|_| Some(sim::Gains { kp: 500.0, kd: 5.0 }))
            .unwrap();
        sim.set_targets(q.as_slice(), &vec![0.0; model.nv]).unwrap();
        for _ in 0..300 {
            sim.step();
        }
        let (q, v) = sim.state();
        (q, v, sim.contact_wrenches())
    };
    let (a, b) = (run(), run());
    assert_eq!(a.0, b.0);
    assert_eq!(a.1, b.1);
    assert_eq!(a.2, b.2);
    assert!(!a.2.is_empty(), "the robot landed on the floor");
}

#[test]
fn bad_input_is_an_error_that_names_it_not_a_panic() {
    let model = humanoid();
    // Settings: a negative gravity (the old check let (-1, 0] through) and no solver iteration.
    for settings in [
        Settings {
            gravity: -0.5,
            ..Settings::default()
        },
        Settings {
            solver_iterations: 0,
            ..Settings::default()
        },
    ] {
        let e = Simulation::new(&model, model.neutral().as_slice(), settings).unwrap_err();
        assert!(matches!(e, sim::SimError::BadSetting { .. }), "{e}");
    }
    assert!(Simulation::new(
        &model,
        model.neutral().as_slice(),
        Settings {
            gravity: 0.0,
            ..Settings::default()
        }
    )
    .is_ok());
    let mut sim = Simulation::new(&model, model.neutral().as_slice(), Settings::default()).unwrap();
    let zero = Vector3::zeros();
    let half = Vector3::new(0.1, 0.1, 0.1);
    let bad_box = sim.add_box(zero, Vector3::new(0.1, -1.0, 0.1), 0.5);
    assert!(
        matches!(
            bad_box,
            Err(sim::SimError::BadSetting {
                field: "half_extents.y",
                ..
            })
        ),
        "{bad_box:?}"
    );
    assert!(sim
        .add_box(Vector3::new(f64::NAN, 0.0, 0.0), half, 0.5)
        .is_err());
    assert!(sim.add_box(zero, half, -0.1).is_err());
    assert!(sim
        .add_solid(
            sim::Solid::Sphere { radius: 0.1 },
            zero,
            &(nalgebra::Matrix3::identity() * 2.0),
            0.5
        )
        .is_err());
    assert!(sim
        .add_solid(
            sim::Solid::Cylinder {
                radius: 0.1,
                half_length: f64::INFINITY
            },
            zero,
            &nalgebra::Matrix3::identity(),
            0.5
        )
        .is_err());
    assert!(sim.add_free_box(zero, half, 0.0, 0.5).is_err());
    assert!(sim
        .set_gains(|_| Some(sim::Gains { kp: -1.0, kd: 0.0 }))
        .is_err());
    assert!(sim.set_targets(&[0.0; 3], &[]).is_err());
    assert!(sim.set_velocities(&vec![f64::NAN; model.nv]).is_err());
    // A free body of another simulation, and a joint of a larger model, are unknown here.
    let mut other =
        Simulation::new(&model, model.neutral().as_slice(), Settings::default()).unwrap();
    let b = other.add_free_box(zero, half, 1.0, 0.5).unwrap();
    assert!(matches!(
        sim.body_pose(sim::Body::Free(b)),
        Err(sim::SimError::UnknownBody(_))
    ));
    let arm = rbd::Model::from_urdf_str(
        include_str!("../../../tests/support/one_joint.urdf"),
        false,
        "one.urdf",
    )
    .unwrap();
    let mut small = Simulation::new(&arm, &[0.0], Settings::default()).unwrap();
    let far = model.joint_ids().last().unwrap();
    assert!(small.body_velocity(sim::Body::Link(far)).is_err());
    assert!(small.set_body_collisions(far, false).is_err());
    // Nothing was added by the refused calls.
    assert!(sim.add_box(zero, half, 0.5).is_ok());
}

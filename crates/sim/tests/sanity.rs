//! Sanity of the simulator itself: bodies placed where rbd's kinematics puts them, momentum
//! conserved without gravity or contacts, and a resting box's contact force equal to its weight.

use nalgebra::Vector3;
use sim::{Settings, Simulation};

fn humanoid() -> rbd::Model {
    let p = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/robots/stancekit_humanoid.urdf");
    rbd::Model::from_urdf_file(std::path::Path::new(p), true).unwrap()
}

fn random_q(model: &rbd::Model, seed: u64) -> Vec<f64> {
    let mut s = seed;
    let mut rand = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        #[allow(clippy::cast_precision_loss)]
        let u = (s >> 11) as f64 / (1u64 << 53) as f64;
        2.0 * u - 1.0
    };
    let mut q = model.neutral().as_slice().to_vec();
    q[0] = 0.3 * rand();
    q[1] = 0.3 * rand();
    q[2] = 1.0 + 0.1 * rand();
    let quat = nalgebra::UnitQuaternion::from_euler_angles(0.3 * rand(), 0.3 * rand(), rand());
    q[3..7].copy_from_slice(&[quat.i, quat.j, quat.k, quat.w]);
    for j in &model.joints {
        if j.nq == 1 {
            let (lo, hi) = j.position_limits;
            q[j.idx_q] = if lo.is_finite() && hi.is_finite() { lo + (hi - lo) * 0.5 * (rand() + 1.0) } else { rand() };
        }
    }
    q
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
            let (t, r) = sim.body_pose(i);
            assert!((t - data.o_m_i[i].translation).norm() < 1e-9, "joint {} at {t} vs {}", model.joints[i].name, data.o_m_i[i].translation);
            assert!((r - data.o_m_i[i].rotation).norm() < 1e-9, "joint {} rotation", model.joints[i].name);
        }
    }
}

#[test]
fn momentum_is_conserved_without_gravity_or_contacts() {
    let model = humanoid();
    let q = random_q(&model, 7);
    let mut sim = Simulation::new(&model, &q, Settings { gravity: 0.0, ..Settings::default() }).unwrap();
    let v: Vec<f64> = (0..model.nv).map(|i| 0.5 * ((i as f64) * 1.7).sin()).collect();
    sim.set_velocities(&v);
    // The bodies' velocities follow the multibody's after a step.
    sim.step();
    let (p0, l0) = sim.momentum();
    assert!(p0.norm() > 1.0 && l0.norm() > 0.1, "{p0} {l0}");
    for _ in 0..500 {
        sim.step();
    }
    let (p1, l1) = sim.momentum();
    eprintln!("linear momentum {:.3e} -> drift {:.3e}; angular {:.3e} -> drift {:.3e}", p0.norm(), (p1 - p0).norm(), l0.norm(), (l1 - l0).norm());
    // rapier integrates in reduced coordinates with explicit velocity terms: momentum drifts by
    // O(dt) per unit time instead of staying to round-off (measured: 1.6e-4 linear, 2.3e-4
    // angular, relative, over 1 s at dt = 2 ms).
    assert!((p1 - p0).norm() < 1e-3 * p0.norm(), "{p0} -> {p1}");
    assert!((l1 - l0).norm() < 1e-3 * l0.norm(), "{l0} -> {l1}");
}

#[test]
fn a_resting_box_weighs_its_weight() {
    let model = humanoid();
    let q = random_q(&model, 1);
    let mut sim = Simulation::new(&model, &q, Settings::default()).unwrap();
    // The robot floats far above; the floor and a 3 kg box sit below it.
    sim.add_box(Vector3::new(5.0, 0.0, -0.5), Vector3::new(1.0, 1.0, 0.5), 0.8);
    sim.add_free_box(Vector3::new(5.0, 0.0, 0.1), Vector3::new(0.1, 0.1, 0.1), 3.0, 0.8);
    let mut force = 0.0;
    for i in 0..500 {
        sim.step();
        if i >= 400 {
            force += sim.total_contact_force() / 100.0;
        }
    }
    let weight = 3.0 * 9.81;
    assert!((force - weight).abs() < 0.01 * weight, "{force} N for {weight} N");
}


#[test]
fn state_reads_back_in_pinocchio_conventions() {
    // After a free motion (no gravity), rbd's kinematics at the state read back puts every body
    // where rapier has it (to 1e-9), and rbd's Jacobians at (q, v) give rapier's body velocities.
    let model = humanoid();
    let q = random_q(&model, 11);
    let mut sim = Simulation::new(&model, &q, Settings { gravity: 0.0, ..Settings::default() }).unwrap();
    let v: Vec<f64> = (0..model.nv).map(|i| 0.3 * ((i as f64) * 0.9).cos()).collect();
    sim.set_velocities(&v);
    for _ in 0..100 {
        sim.step();
    }
    let (q1, v1) = sim.state(&model);
    rbd::check_q(&model, q1.as_slice()).unwrap();
    let mut data = rbd::Data::new(&model);
    rbd::forward_kinematics(&model, &mut data, q1.as_slice()).unwrap();
    for i in 1..model.joints.len() {
        let (t, r) = sim.body_pose(i);
        assert!((t - data.o_m_i[i].translation).norm() < 1e-9, "{}", model.joints[i].name);
        assert!((r - data.o_m_i[i].rotation).norm() < 1e-9, "{}", model.joints[i].name);
    }
    for (i, joint) in model.joints.iter().enumerate().skip(1) {
        let Some(f) = model.frame_id(&joint.name) else { continue };
        let j = rbd::frame_jacobian(&model, &mut data, q1.as_slice(), f).unwrap().clone();
        let vel = &j * &v1;
        let (lin, ang) = sim.body_velocity(i);
        // rapier's body velocities come from its generalized velocity at the step's start pose,
        // rbd's from the end pose: they agree to O(dt) (about 1e-4 relative here), and a sign or
        // frame error would be O(1).
        assert!((Vector3::new(vel[3], vel[4], vel[5]) - ang).norm() < 1e-3 * (1.0 + ang.norm()), "{} angular", joint.name);
        assert!((Vector3::new(vel[0], vel[1], vel[2]) - lin).norm() < 1e-3 * (1.0 + lin.norm()), "{} linear", joint.name);
    }
}

//! `wbc/step/stancekit_humanoid/<contacts>`: one control period (dynamics, assembly and QP) of
//! the project's humanoid standing on two feet (8 points) and with a hand contact too (12 points),
//! 4 generators per point, the CoM-in-a-morphing-polygon rows active. `wbc/dynamics/...` is the
//! step's dynamics share: the kinematics and dynamics it computes once (rbd::update_all) and the
//! CoM, CoM Jacobian, mass matrix and nonlinear effects it reads.

#[path = "../support/humanoid.rs"]
mod humanoid;

use criterion::{criterion_group, criterion_main, Criterion};
use geom::Vector3;
use morph::KappaProfile;
use wbc::{Controller, Settings};

fn bench_wbc(c: &mut Criterion) {
    let humanoid::Standing { model, q, v, morph } = humanoid::standing();
    let mut data = rbd::Data::new(&model);
    let mut jcom = nalgebra::DMatrix::zeros(3, model.nv);
    c.bench_function("wbc/dynamics/stancekit_humanoid", |b| {
        b.iter(|| {
            rbd::update_all(&model, &mut data, std::hint::black_box(q.as_slice()), &v)
                .expect("state");
            rbd::read::com_jacobian(&model, &data, &mut jcom).expect("updated");
            let m = rbd::read::mass_matrix(&model, &data).expect("updated")[(0, 0)];
            let h = rbd::read::nonlinear_effects(&model, &data).expect("updated")[0];
            (rbd::read::com(&model, &data).expect("updated"), m, h)
        });
    });
    let mut group = c.benchmark_group("wbc/step/stancekit_humanoid");
    for (name, contacts) in [
        ("2_contacts_8_points", humanoid::contacts(false)),
        ("3_contacts_12_points", humanoid::contacts(true)),
    ] {
        let mut ctl =
            Controller::new(model.clone(), Settings::default(), contacts).expect("controller");
        // κ = 0.6 of a shrink around the CoM: edges within δ_i, CoM rows in the QP.
        ctl.set_polygon(
            morph.clone(),
            Some(KappaProfile::linear(1.0).expect("profile")),
            -0.6,
            None,
        )
        .expect("polygon");
        ctl.set_com_target(Some(Vector3::new(0.1, 0.0, 0.7)));
        let cmd = ctl
            .step(q.as_slice(), &v, 0.0, &[])
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(!cmd.com_rows.is_empty());
        group.bench_function(name, |b| {
            b.iter(|| {
                ctl.step(std::hint::black_box(q.as_slice()), &v, 0.0, &[])
                    .expect("step")
                    .slack
            })
        });
        // Along a closed-loop run (states recorded first, then replayed in order): the warm
        // start sees the previous period's active set, as in a control loop.
        let mut states = Vec::new();
        let (mut qs, mut vs) = (q.clone(), nalgebra::DVector::from_column_slice(&v));
        ctl.set_polygon(
            morph.clone(),
            Some(KappaProfile::linear(1.0).expect("profile")),
            0.0,
            None,
        )
        .expect("polygon");
        for i in 0..200 {
            let t = f64::from(i) * 0.005;
            states.push((qs.clone(), vs.clone(), t));
            let cmd = ctl
                .step(qs.as_slice(), vs.as_slice(), t, &[])
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            (qs, vs) = (cmd.q_des.clone(), cmd.v_des.clone());
        }
        let mut k = 0;
        group.bench_function(format!("{name}/trajectory"), |b| {
            b.iter(|| {
                let (q, v, t) = &states[k % states.len()];
                k += 1;
                ctl.step(q.as_slice(), v.as_slice(), *t, &[])
                    .expect("step")
                    .slack
            });
        });
    }
    group.finish();
}

/// With `STANCEKIT_TALOS_URDF` set (scripts/bench_tsid.sh sets it): the problem of
/// benches/tsid/tsid_bench.cpp on Talos, for the comparison with TSID's C++ (two sole contacts, CoM
/// and posture tasks, then the right wrist too; no polygon rows, which TSID has not).
fn bench_talos(c: &mut Criterion) {
    let Ok(urdf) = std::env::var("STANCEKIT_TALOS_URDF") else {
        return;
    };
    let model = rbd::Model::from_urdf_file(std::path::Path::new(&urdf), true).expect("Talos");
    let mut q = model.neutral();
    let mut set = |joint: &str, value: f64| {
        q[model.joints[model.joint_id(joint).expect("joint")].idx_q] = value;
    };
    for side in ["left", "right"] {
        set(&format!("leg_{side}_3_joint"), -0.4);
        set(&format!("leg_{side}_4_joint"), 0.8);
        set(&format!("leg_{side}_5_joint"), -0.4);
    }
    set("arm_right_4_joint", -1.2);
    let mut data = rbd::Data::new(&model);
    rbd::forward_kinematics(&model, &mut data, q.as_slice()).expect("q");
    let sole = rbd::frame_placement(
        &model,
        &data,
        model.frame_id("left_sole_link").expect("sole"),
    );
    q[2] -= sole.translation.z;
    let com = rbd::com(&model, &mut data, q.as_slice()).expect("q");
    let v = vec![0.0; model.nv];
    for hand in [false, true] {
        let mut contacts = vec![
            wbc::ContactSpec::rectangle("left_sole_link", 0.2, 0.13, 0.7),
            wbc::ContactSpec::rectangle("right_sole_link", 0.2, 0.13, 0.7),
        ];
        if hand {
            contacts.push(wbc::ContactSpec::rectangle(
                "wrist_right_ft_tool_link",
                0.06,
                0.06,
                0.7,
            ));
        }
        let settings = Settings {
            weights: wbc::Weights {
                com: 1.0,
                posture: 0.1,
                ..wbc::Weights::default()
            },
            ..Settings::default()
        };
        let n = contacts.len();
        let mut ctl = Controller::new(model.clone(), settings, contacts).expect("controller");
        ctl.set_posture(q.as_slice()).expect("q");
        ctl.set_com_target(Some(com + Vector3::new(0.01, 0.0, 0.0)));
        ctl.step(q.as_slice(), &v, 0.0, &[]).expect("step");
        c.bench_function(&format!("wbc/step/talos/{n}_contacts"), |b| {
            b.iter(|| {
                ctl.step(std::hint::black_box(q.as_slice()), &v, 0.0, &[])
                    .expect("step")
                    .slack
            });
        });
    }
}

criterion_group!(benches, bench_wbc, bench_talos);
criterion_main!(benches);

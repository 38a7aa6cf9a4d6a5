//! `sim/step/*`: one physics step of the project's humanoid standing on the floor under its PD
//! servos (rapier multibody, 38 dofs, two soles of four contact points), at the scenarios'
//! settings (2.5 ms, 2 solver iterations) and rapier's defaults (1 ms, 4). `sim/scenario/*`: a
//! whole closed-loop run of the shipped Fig. 9 scenario (6.5 s simulated), controller included.

use criterion::{criterion_group, criterion_main, Criterion};

fn bench_sim(c: &mut Criterion) {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/robots/stancekit_humanoid.urdf"
    );
    let model = rbd::Model::from_urdf_file(std::path::Path::new(p), true).expect("humanoid");
    let mut q = model.neutral();
    for side in ["l", "r"] {
        for (joint, value) in [("hip_p", -0.25), ("knee_p", 0.5), ("ankle_p", -0.25)] {
            q[model.joints[model.joint_id(&format!("{side}_{joint}")).expect("joint")].idx_q] =
                value;
        }
    }
    let mut data = rbd::Data::new(&model);
    rbd::forward_kinematics(&model, &mut data, q.as_slice()).expect("q");
    q[2] -= rbd::frame_placement(&model, &data, model.frame_id("l_sole").expect("sole"))
        .translation
        .z;
    let mut group = c.benchmark_group("sim/step");
    for (name, dt, iterations) in [
        ("humanoid_standing_2.5ms_2it", 0.0025, 2),
        ("humanoid_standing_1ms_4it", 0.001, 4),
    ] {
        let mut world = sim::Simulation::new(
            &model,
            q.as_slice(),
            sim::Settings {
                dt,
                gravity: 9.81,
                solver_iterations: iterations,
            },
        )
        .expect("sim");
        world
            .add_box(
                nalgebra::Vector3::new(0.0, 0.0, -0.05),
                nalgebra::Vector3::new(1.5, 1.5, 0.05),
                0.8,
            )
            .expect("floor");
        world
            .set_gains(|_| {
                Some(sim::Gains {
                    kp: 2000.0,
                    kd: 20.0,
                })
            })
            .expect("gains");
        world
            .set_targets(q.as_slice(), &vec![0.0; model.nv])
            .expect("targets");
        for _ in 0..100 {
            world.step();
        }
        group.bench_function(name, |b| b.iter(|| world.step()));
    }
    group.finish();
    let path = std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/scenarios/fig9_lift_right_foot.toml"
    ));
    let sc = scenario::Scenario::read(path).expect("scenario");
    let mut group = c.benchmark_group("sim/scenario");
    group.sample_size(10);
    group.bench_function("fig9_lift_right_foot", |b| {
        b.iter(|| scenario::run(&sc).expect("run").samples.len())
    });
    group.finish();
}

criterion_group!(benches, bench_sim);
criterion_main!(benches);

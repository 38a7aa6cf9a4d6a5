//! `wbc/step/stancekit_humanoid/<contacts>`: one control period (dynamics, assembly and QP) of
//! the project's humanoid standing on two feet (8 points) and with a hand contact too (12 points),
//! 4 generators per point, the CoM-in-a-morphing-polygon rows active.

use criterion::{criterion_group, criterion_main, Criterion};
use geom::{ConvexPolygon, Point2, Vector3};
use morph::{KappaProfile, Morph};
use wbc::{ContactSpec, Controller, Settings};

/// A rectangular sole or palm of half sizes `hx`, `hy` (m), μ = 0.7.
fn rect(frame: &str, hx: f64, hy: f64) -> ContactSpec {
    ContactSpec::rectangle(frame, 2.0 * hx, 2.0 * hy, 0.7)
}

fn bench_wbc(c: &mut Criterion) {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/robots/stancekit_humanoid.urdf"
    );
    let model = rbd::Model::from_urdf_file(std::path::Path::new(p), true).expect("humanoid");
    let mut q = model.neutral();
    q[2] = 0.82;
    // Right arm bent forward (a straight arm is singular for a hand contact).
    for (joint, value) in [("r_shoulder_p", -0.7), ("r_elbow_p", -1.2)] {
        q[model.joints[model.joint_id(joint).expect("joint")].idx_q] = value;
    }
    let v = vec![0.01; model.nv];
    let big = ConvexPolygon::new(vec![
        Point2::new(-0.1, -0.16),
        Point2::new(0.14, -0.16),
        Point2::new(0.14, 0.16),
        Point2::new(-0.1, 0.16),
    ])
    .expect("polygon");
    let small = ConvexPolygon::new(vec![
        Point2::new(0.0, -0.02),
        Point2::new(0.04, -0.02),
        Point2::new(0.04, 0.02),
        Point2::new(0.0, 0.02),
    ])
    .expect("polygon");
    let morph = Morph::between(&big, &small).expect("morph");
    let mut group = c.benchmark_group("wbc/step/stancekit_humanoid");
    for (name, contacts) in [
        (
            "2_contacts_8_points",
            vec![rect("l_sole", 0.12, 0.07), rect("r_sole", 0.12, 0.07)],
        ),
        (
            "3_contacts_12_points",
            vec![
                rect("l_sole", 0.12, 0.07),
                rect("r_sole", 0.12, 0.07),
                rect("r_palm", 0.03, 0.03),
            ],
        ),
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

criterion_group!(benches, bench_wbc);
criterion_main!(benches);

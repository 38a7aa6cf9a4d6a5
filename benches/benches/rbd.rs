//! `rbd/{crba,rnea,com_jacobian,frame_jacobian}/<robot>` on the project's humanoid and, when
//! `STANCEKIT_TALOS_URDF` names Talos's `talos_reduced.urdf` (from the `example-robot-data`
//! package; the README's test command installs it under target/pyenv), on Talos.

use criterion::{criterion_group, criterion_main, Criterion};
use rbd::{Data, Model};

fn robots() -> Vec<(String, Model, &'static str)> {
    let humanoid = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/robots/stancekit_humanoid.urdf"
    );
    let mut out = vec![(
        "stancekit_humanoid".to_owned(),
        Model::from_urdf_file(std::path::Path::new(humanoid), true).expect("humanoid"),
        "l_sole",
    )];
    match std::env::var_os("STANCEKIT_TALOS_URDF") {
        Some(p) => out.push((
            "talos".to_owned(),
            Model::from_urdf_file(std::path::Path::new(&p), true).expect("talos"),
            "left_sole_link",
        )),
        None => eprintln!("STANCEKIT_TALOS_URDF not set: benchmarking the humanoid only"),
    }
    out
}

fn bench_rbd(c: &mut Criterion) {
    for (name, model, frame) in robots() {
        let mut data = Data::new(&model);
        let mut q = model.neutral();
        for i in 7..model.nq {
            #[allow(clippy::cast_precision_loss)]
            let x = 0.3 * ((i * 7 % 11) as f64 / 11.0 - 0.5);
            q[i] = x;
        }
        let v: Vec<f64> = (0..model.nv)
            .map(|i| 0.1 * ((i % 5) as f64 - 2.0))
            .collect();
        let a: Vec<f64> = (0..model.nv)
            .map(|i| 0.2 * ((i % 3) as f64 - 1.0))
            .collect();
        let f = model.frame_id(frame).expect("frame");
        let q = q.as_slice().to_vec();
        c.bench_function(&format!("rbd/crba/{name}"), |b| {
            b.iter(|| rbd::crba(&model, &mut data, std::hint::black_box(&q)).map(|_| ()))
        });
        c.bench_function(&format!("rbd/rnea/{name}"), |b| {
            b.iter(|| rbd::rnea(&model, &mut data, std::hint::black_box(&q), &v, &a).map(|_| ()))
        });
        c.bench_function(&format!("rbd/com_jacobian/{name}"), |b| {
            b.iter(|| rbd::com_jacobian(&model, &mut data, std::hint::black_box(&q)).map(|_| ()));
        });
        c.bench_function(&format!("rbd/frame_jacobian/{name}"), |b| {
            b.iter(|| {
                rbd::frame_jacobian(&model, &mut data, std::hint::black_box(&q), f).map(|_| ())
            });
        });
    }
}

criterion_group!(benches, bench_rbd);
criterion_main!(benches);

//! Inputs at the edge of floating point end in errors, never in a hang or a NaN.

#[test]
fn integrating_an_absurd_velocity_is_an_error() {
    let urdf = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/robots/stancekit_humanoid.urdf"
    );
    let model = rbd::Model::from_urdf_file(std::path::Path::new(urdf), true).unwrap();
    let mut q = vec![0.0; model.nq];
    q[6] = 1.0; // identity quaternion (x y z w)
    for (k, big) in [(3, 1e200), (4, -1e300), (7, f64::MAX)] {
        let mut v = vec![0.0; model.nv];
        v[k] = big;
        let e = rbd::integrate(&model, &q, &v, 10.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains('v'), "{e}");
    }
    // An ordinary step still works.
    let mut v = vec![0.0; model.nv];
    v[3] = 1.0;
    let next = rbd::integrate(&model, &q, &v, 0.01).unwrap();
    assert!(next.iter().all(|x| x.is_finite()));
}

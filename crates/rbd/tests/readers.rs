//! The compute-once API: after one `rbd::update_all`, every reader of `rbd::read` agrees with the
//! one-call function that recomputes it (to 1e-12), point Jacobians and drifts agree with finite
//! differences of the point's position along the motion, and a reader asked for what the data
//! does not hold says so instead of returning stale numbers.

use nalgebra::{DMatrix, DVector, Vector3};
use rbd::{read, Data, Model, RbdError};

fn humanoid() -> Model {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/robots/stancekit_humanoid.urdf"
    );
    Model::from_urdf_file(std::path::Path::new(p), true).unwrap()
}

/// A state away from every symmetry: a tilted, moving base and bent joints.
fn state(model: &Model) -> (DVector<f64>, DVector<f64>) {
    let mut q = model.neutral();
    let quat = nalgebra::UnitQuaternion::from_euler_angles(0.2, -0.3, 0.7);
    q[0] = 0.1;
    q[1] = -0.2;
    q[2] = 0.8;
    q[3] = quat.i;
    q[4] = quat.j;
    q[5] = quat.k;
    q[6] = quat.w;
    for i in 7..model.nq {
        q[i] = 0.4 * ((i * 7 % 11) as f64 / 11.0 - 0.5);
    }
    let v = DVector::from_fn(model.nv, |i, _| 0.3 * ((i * 5 % 7) as f64 / 7.0 - 0.4));
    (q, v)
}

#[test]
fn readers_agree_with_the_one_call_functions() {
    let model = humanoid();
    let (q, v) = state(&model);
    let (q, v) = (q.as_slice(), v.as_slice());
    let mut data = Data::new(&model);
    rbd::update_all(&model, &mut data, q, v).unwrap();
    let mut once = Data::new(&model);
    let close = |a: &DMatrix<f64>, b: &DMatrix<f64>, what: &str| {
        let err = (a - b).amax();
        assert!(err <= 1e-12 * (1.0 + b.amax()), "{what}: {err:e}");
    };

    let m = rbd::crba(&model, &mut once, q).unwrap().clone();
    close(read::mass_matrix(&model, &data).unwrap(), &m, "mass matrix");
    let nle = rbd::nonlinear_effects(&model, &mut once, q, v)
        .unwrap()
        .clone();
    let nle_read = read::nonlinear_effects(&model, &data).unwrap();
    assert!((nle_read - &nle).amax() <= 1e-12 * (1.0 + nle.amax()));

    let c = rbd::com(&model, &mut once, q).unwrap();
    assert!((read::com(&model, &data).unwrap() - c).norm() < 1e-12);
    let jc = rbd::com_jacobian(&model, &mut once, q).unwrap().clone();
    let mut jc_read = DMatrix::zeros(3, model.nv);
    read::com_jacobian(&model, &data, &mut jc_read).unwrap();
    close(&jc_read, &jc, "CoM Jacobian");
    let dc = rbd::com_drift(&model, &mut once, q, v).unwrap();
    assert!((read::com_drift(&model, &data).unwrap() - dc).norm() < 1e-12);

    let mut j = DMatrix::zeros(6, model.nv);
    for frame in ["l_sole", "r_sole", "r_palm", "chest", "pelvis", "r_wrist_y"] {
        let id = model.frame_id(frame).unwrap();
        // The one-call Jacobian walks the frame's chain on its own placements.
        let j_once = rbd::frame_jacobian(&model, &mut once, q, id)
            .unwrap()
            .clone();
        read::frame_jacobian(&model, &data, id, &mut j).unwrap();
        close(&j, &j_once, frame);
        let d_once = rbd::frame_drift(&model, &mut once, q, v, id).unwrap();
        let d = read::frame_drift(&model, &data, id).unwrap();
        assert!((d - d_once).norm() < 1e-12, "{frame} drift");
        let p_once = rbd::frame_placement(&model, &once, id);
        let p = read::placement(&model, &data, id).unwrap();
        assert!((p.translation - p_once.translation).norm() < 1e-12);
        assert!((p.rotation - p_once.rotation).norm() < 1e-12);
        // The velocity reader is J v, and a point at zero offset is the frame's origin.
        let vel = read::frame_velocity(&model, &data, id).unwrap();
        assert!((vel - &j_once * DVector::from_column_slice(v)).norm() < 1e-12);
        let mut jp = DMatrix::zeros(3, model.nv);
        read::point_jacobian(&model, &data, id, &Vector3::zeros(), &mut jp).unwrap();
        close(&jp, &j_once.rows(0, 3).into_owned(), "point at the origin");
    }
}

#[test]
fn point_jacobian_velocity_and_drift_match_finite_differences() {
    // Along q(t) = q ⊕ v t, a point fixed on a body moves with ṗ = J v and p̈ = J̇ v (a = 0).
    let model = humanoid();
    let (q, v) = state(&model);
    let mut data = Data::new(&model);
    let offset = Vector3::new(0.05, -0.03, 0.02);
    let h = 1e-5;
    let position = |data: &mut Data, t: f64, frame| {
        let qt = rbd::integrate(&model, q.as_slice(), v.as_slice(), t).unwrap();
        rbd::forward_kinematics(&model, data, qt.as_slice()).unwrap();
        rbd::frame_placement(&model, data, frame).act_point(&offset)
    };
    for frame in ["r_sole", "l_gripper_frame", "head"] {
        let id = model.frame_id(frame).unwrap();
        let (pm, p0, pp) = (
            position(&mut data, -h, id),
            position(&mut data, 0.0, id),
            position(&mut data, h, id),
        );
        rbd::update(&model, &mut data, q.as_slice(), v.as_slice()).unwrap();
        let mut j = DMatrix::zeros(3, model.nv);
        read::point_jacobian(&model, &data, id, &offset, &mut j).unwrap();
        let vel = read::point_velocity(&model, &data, id, &offset).unwrap();
        let acc = read::point_drift(&model, &data, id, &offset).unwrap();
        let fd_vel = (pp - pm) / (2.0 * h);
        let fd_acc = (pp - 2.0 * p0 + pm) / (h * h);
        assert!(
            (vel - fd_vel).norm() < 1e-8,
            "{frame}: velocity {vel} vs {fd_vel}"
        );
        assert!((&j * &v - vel).norm() < 1e-12, "{frame}: J v");
        assert!(
            (acc - fd_acc).norm() < 1e-4 * (1.0 + acc.norm()),
            "{frame}: drift {acc} vs {fd_acc}"
        );
    }
}

#[test]
fn readers_refuse_what_the_data_does_not_hold() {
    let model = humanoid();
    let (q, v) = state(&model);
    let mut data = Data::new(&model);
    let id = model.frame_id("l_sole").unwrap();
    let mut j = DMatrix::zeros(6, model.nv);
    assert!(matches!(
        read::frame_jacobian(&model, &data, id, &mut j),
        Err(RbdError::NotUpdated { .. })
    ));
    rbd::forward_kinematics(&model, &mut data, q.as_slice()).unwrap();
    assert!(read::placement(&model, &data, id).is_ok());
    assert!(matches!(
        read::frame_drift(&model, &data, id),
        Err(RbdError::NotUpdated { .. })
    ));
    rbd::update(&model, &mut data, q.as_slice(), v.as_slice()).unwrap();
    assert!(read::frame_drift(&model, &data, id).is_ok());
    assert!(matches!(
        read::mass_matrix(&model, &data),
        Err(RbdError::NotUpdated { .. })
    ));
    // A single-frame Jacobian updates one chain only: nothing else is current afterwards.
    rbd::frame_jacobian(&model, &mut data, q.as_slice(), id).unwrap();
    assert!(matches!(
        read::com(&model, &data),
        Err(RbdError::NotUpdated { .. })
    ));
    rbd::update(&model, &mut data, q.as_slice(), v.as_slice()).unwrap();
    let mut wrong = DMatrix::zeros(3, model.nv);
    assert!(matches!(
        read::frame_jacobian(&model, &data, id, &mut wrong),
        Err(RbdError::BadMatrix { .. })
    ));
    let other = Model::from_urdf_str(
        include_str!("../../../tests/support/one_joint.urdf"),
        false,
        "one.urdf",
    )
    .unwrap();
    let mut small = Data::new(&other);
    assert!(matches!(
        rbd::update(&model, &mut small, q.as_slice(), v.as_slice()),
        Err(RbdError::WrongData { .. })
    ));
}

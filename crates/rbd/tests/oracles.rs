//! Oracles that need no other library: CRBA against RNEA columns, forward dynamics against RNEA,
//! Jacobians and drifts against finite differences of placements, the CoM Jacobian against
//! finite differences of the CoM, and the energy identity vᵀ(Ṁ − 2C)v = 0. Plus bad input.

#[path = "../../../tests/support/rng.rs"]
mod rng;
use rng::Rng;

use nalgebra::{DVector, Vector3};
use rbd::{Data, FrameId, Model, RbdError};

fn humanoid() -> Model {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/robots/stancekit_humanoid.urdf"
    );
    Model::from_urdf_file(std::path::Path::new(p), true).unwrap()
}

/// Random states of `model` from the shared stream.
trait States {
    fn next(&mut self) -> f64;
    fn state(&mut self, model: &Model) -> (DVector<f64>, DVector<f64>, DVector<f64>);
}

impl States for Rng {
    fn next(&mut self) -> f64 {
        self.symmetric()
    }
    fn state(&mut self, model: &Model) -> (DVector<f64>, DVector<f64>, DVector<f64>) {
        let mut q = model.neutral();
        for j in &model.joints {
            match j.kind {
                rbd::JointKind::FreeFlyer => {
                    for k in 0..3 {
                        q[j.idx_q + k] = self.next();
                    }
                    let quat: Vec<f64> = (0..4).map(|_| self.next()).collect();
                    let n = quat.iter().map(|x| x * x).sum::<f64>().sqrt();
                    for k in 0..4 {
                        q[j.idx_q + 3 + k] = quat[k] / n;
                    }
                }
                rbd::JointKind::Universe => {}
                _ => q[j.idx_q] = 1.5 * self.next(),
            }
        }
        let v = DVector::from_fn(model.nv, |_, _| self.next());
        let a = DVector::from_fn(model.nv, |_, _| self.next());
        (q, v, a)
    }
}

#[test]
fn crba_columns_are_rnea_differences() {
    let model = humanoid();
    let mut data = Data::new(&model);
    let mut rng = Rng(7);
    for _ in 0..5 {
        let (q, v, _) = rng.state(&model);
        let m = rbd::crba(&model, &mut data, q.as_slice()).unwrap().clone();
        let base = rbd::rnea(
            &model,
            &mut data,
            q.as_slice(),
            v.as_slice(),
            &vec![0.0; model.nv],
        )
        .unwrap()
        .clone();
        for i in 0..model.nv {
            let mut e = vec![0.0; model.nv];
            e[i] = 1.0;
            let col = rbd::rnea(&model, &mut data, q.as_slice(), v.as_slice(), &e).unwrap() - &base;
            assert!((col - m.column(i)).amax() < 1e-10);
        }
        assert!((&m - m.transpose()).amax() < 1e-12);
        assert!(m.clone().cholesky().is_some(), "M positive definite");
    }
}

#[test]
fn forward_dynamics_inverts_rnea() {
    let model = humanoid();
    let mut data = Data::new(&model);
    let mut rng = Rng(11);
    for _ in 0..5 {
        let (q, v, a) = rng.state(&model);
        let tau = rbd::rnea(&model, &mut data, q.as_slice(), v.as_slice(), a.as_slice())
            .unwrap()
            .clone();
        let back = rbd::forward_dynamics(
            &model,
            &mut data,
            q.as_slice(),
            v.as_slice(),
            tau.as_slice(),
        )
        .unwrap();
        assert!((back - &a).amax() < 1e-9, "{}", (back - &a).amax());
    }
}

fn frames(model: &Model) -> Vec<FrameId> {
    ["l_sole", "r_gripper_frame", "head", "pelvis", "l_palm"]
        .iter()
        .map(|n| model.frame_id(n).unwrap())
        .collect()
}

#[test]
fn jacobians_and_drifts_match_finite_differences() {
    let model = humanoid();
    let mut data = Data::new(&model);
    let mut rng = Rng(3);
    let h = 1e-6;
    for _ in 0..3 {
        let (q, v, _) = rng.state(&model);
        let qp = rbd::integrate(&model, q.as_slice(), v.as_slice(), h).unwrap();
        let qm = rbd::integrate(&model, q.as_slice(), v.as_slice(), -h).unwrap();
        for f in frames(&model) {
            rbd::forward_kinematics(&model, &mut data, qp.as_slice()).unwrap();
            let pp = rbd::frame_placement(&model, &data, f);
            rbd::forward_kinematics(&model, &mut data, qm.as_slice()).unwrap();
            let pm = rbd::frame_placement(&model, &data, f);
            rbd::forward_kinematics(&model, &mut data, q.as_slice()).unwrap();
            let p0 = rbd::frame_placement(&model, &data, f);
            let j = rbd::frame_jacobian(&model, &mut data, q.as_slice(), f)
                .unwrap()
                .clone();
            let twist = &j * &v;
            // Linear: d/dt of the origin. Angular: R(t) ≈ (I + [ω]× dt) R0 in world axes.
            let lin_fd = (pp.translation - pm.translation) / (2.0 * h);
            assert!((lin_fd - twist.fixed_rows::<3>(0)).amax() < 1e-6);
            let dr = (pp.rotation - pm.rotation) / (2.0 * h) * p0.rotation.transpose();
            let w_fd = Vector3::new(dr[(2, 1)], dr[(0, 2)], dr[(1, 0)]);
            assert!((w_fd - twist.fixed_rows::<3>(3)).amax() < 1e-6);
            // Drift: d/dt (J v) at constant v is the classical acceleration at a = 0.
            let jp = rbd::frame_jacobian(&model, &mut data, qp.as_slice(), f).unwrap() * &v;
            let jm = rbd::frame_jacobian(&model, &mut data, qm.as_slice(), f).unwrap() * &v;
            let drift_fd = (jp - jm) / (2.0 * h);
            let drift = rbd::frame_drift(&model, &mut data, q.as_slice(), v.as_slice(), f).unwrap();
            assert!((drift_fd - DVector::from_column_slice(drift.as_slice())).amax() < 1e-5);
        }
        // CoM Jacobian and drift.
        let cp = rbd::com(&model, &mut data, qp.as_slice()).unwrap();
        let cm = rbd::com(&model, &mut data, qm.as_slice()).unwrap();
        let jc = rbd::com_jacobian(&model, &mut data, q.as_slice())
            .unwrap()
            .clone();
        assert!(((cp - cm) / (2.0 * h) - &jc * &v).amax() < 1e-6);
        let jcp = rbd::com_jacobian(&model, &mut data, qp.as_slice()).unwrap() * &v;
        let jcm = rbd::com_jacobian(&model, &mut data, qm.as_slice()).unwrap() * &v;
        let cd = rbd::com_drift(&model, &mut data, q.as_slice(), v.as_slice()).unwrap();
        assert!(
            ((jcp - jcm) / (2.0 * h) - DVector::from_column_slice(cd.as_slice())).amax() < 1e-5
        );
    }
}

/// vᵀ Ṁ v = 2 vᵀ C(q, v) v, with C v = nle(q, v) − g(q) and Ṁ by central differences along v:
/// the skew-symmetry of Ṁ − 2C that energy conservation rests on.
#[test]
fn energy_identity_holds() {
    let model = humanoid();
    let mut data = Data::new(&model);
    let mut rng = Rng(5);
    let h = 1e-6;
    for _ in 0..5 {
        let (q, v, _) = rng.state(&model);
        let qp = rbd::integrate(&model, q.as_slice(), v.as_slice(), h).unwrap();
        let qm = rbd::integrate(&model, q.as_slice(), v.as_slice(), -h).unwrap();
        let mp = rbd::crba(&model, &mut data, qp.as_slice()).unwrap().clone();
        let mm = rbd::crba(&model, &mut data, qm.as_slice()).unwrap().clone();
        let mdot = (mp - mm) / (2.0 * h);
        let nle = rbd::nonlinear_effects(&model, &mut data, q.as_slice(), v.as_slice())
            .unwrap()
            .clone();
        let g = rbd::generalized_gravity(&model, &mut data, q.as_slice())
            .unwrap()
            .clone();
        let lhs = v.dot(&(&mdot * &v));
        let rhs = 2.0 * v.dot(&(nle - g));
        assert!(
            (lhs - rhs).abs() < 1e-5 * (1.0 + rhs.abs()),
            "{lhs} vs {rhs}"
        );
    }
}

#[test]
fn frames_and_limits_are_loaded() {
    let model = humanoid();
    assert_eq!(model.nq, 39);
    assert_eq!(model.nv, 38);
    assert!((model.mass() - 58.3).abs() < 1e-9);
    assert!(model.joint_names().len() >= 31);
    for f in [
        "l_sole",
        "r_sole",
        "l_palm",
        "r_palm",
        "l_gripper_frame",
        "r_gripper_frame",
    ] {
        assert!(model.frame_id(f).is_some(), "{f}");
    }
    let knee = &model.joints[model.joint_id("l_knee_p").unwrap()];
    assert!(
        knee.position_limits.0 == 0.0 && knee.position_limits.1 > 2.5 && knee.effort_limit == 300.0
    );
    // Standing on the soles: both at the same height, about 0.82 m below the pelvis.
    let mut data = Data::new(&model);
    rbd::forward_kinematics(&model, &mut data, model.neutral().as_slice()).unwrap();
    let sole = rbd::frame_placement(&model, &data, model.frame_id("l_sole").unwrap());
    assert!((sole.translation.z + 0.82).abs() < 1e-12);
}

fn urdf(body: &str) -> String {
    format!(
        r#"<robot name="t"><link name="base"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>{body}</robot>"#
    )
}

fn load_err(body: &str) -> String {
    Model::from_urdf_str(&urdf(body), true, "t.urdf")
        .unwrap_err()
        .to_string()
}

#[test]
fn bad_urdfs_are_clear_errors() {
    let arm = r#"<link name="a"/><joint name="j" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#;
    assert!(Model::from_urdf_str(&urdf(arm), true, "t.urdf").is_ok());
    let e = Model::from_urdf_str("<robot name=\"x\"><link name=", true, "bad.urdf")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("bad.urdf:"), "{e}");
    let e = load_err(&arm.replace("revolute", "gear"));
    assert!(e.starts_with("t.urdf:") && e.contains("gear"), "{e}");
    let e = load_err(&arm.replace("revolute", "planar"));
    assert!(
        e.contains("joint \"j\"") && e.contains("not supported"),
        "{e}"
    );
    let e = load_err(&arm.replace(r#"<parent link="base"/>"#, r#"<parent link="ghost"/>"#));
    assert!(e.contains("\"ghost\"") && e.contains("not defined"), "{e}");
    let e = load_err(&format!("{arm}<link name=\"b\"/>"));
    assert!(e.contains("several root links"), "{e}");
    let looped = format!(
        r#"{arm}<joint name="back" type="fixed"><parent link="a"/><child link="base"/></joint>"#
    );
    assert!(load_err(&looped).contains("loop"));
    // Two joints of one name (joints are found by name).
    let twice = format!(
        r#"{arm}<link name="c"/><joint name="j" type="fixed"><parent link="a"/><child link="c"/></joint>"#
    );
    let e = load_err(&twice);
    assert!(
        e.contains("joint \"j\"") && e.contains("defined twice"),
        "{e}"
    );
    let neg = urdf("").replace(r#"<mass value="1"/>"#, r#"<mass value="-1"/>"#);
    let e = Model::from_urdf_str(&neg, true, "t.urdf")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("link \"base\" inertial") && e.contains("negative"),
        "{e}"
    );
    let bad_inertia = urdf("").replace(r#"ixx="0.1""#, r#"ixx="-0.1""#);
    let e = Model::from_urdf_str(&bad_inertia, true, "t.urdf")
        .unwrap_err()
        .to_string();
    assert!(e.contains("positive semi-definite"), "{e}");
    let triangle = urdf("").replace(r#"izz="0.1""#, r#"izz="0.5""#);
    assert!(Model::from_urdf_str(&triangle, true, "t.urdf")
        .unwrap_err()
        .to_string()
        .contains("triangle"));
    let nan = urdf("").replace(r#"ixx="0.1""#, r#"ixx="nan""#);
    assert!(Model::from_urdf_str(&nan, true, "t.urdf").is_err());
    let e = load_err(&arm.replace(r#"<axis xyz="0 0 1"/>"#, r#"<axis xyz="0 0 0"/>"#));
    assert!(e.contains("axis"), "{e}");
    // package:// meshes are never resolved.
    let mesh = arm.replace(r#"<link name="a"/>"#, r#"<link name="a"><visual><geometry><mesh filename="package://nowhere/a.stl"/></geometry></visual></link>"#);
    let m = Model::from_urdf_str(&urdf(&mesh), true, "t.urdf").unwrap();
    assert_eq!(m.massless_links, vec!["a".to_string()]);
}

#[test]
fn bad_vectors_are_errors_not_panics() {
    let model = humanoid();
    let mut data = Data::new(&model);
    let q = model.neutral();
    assert!(matches!(
        rbd::crba(&model, &mut data, &q.as_slice()[..5]),
        Err(RbdError::BadVector { name: "q", .. })
    ));
    let mut zero_quat = q.clone();
    zero_quat[6] = 0.0;
    assert!(rbd::com(&model, &mut data, zero_quat.as_slice()).is_err());
    let mut nan = q.clone();
    nan[10] = f64::NAN;
    assert!(rbd::forward_kinematics(&model, &mut data, nan.as_slice()).is_err());
    assert!(matches!(
        rbd::rnea(&model, &mut data, q.as_slice(), &[0.0; 3], &[0.0; 38]),
        Err(RbdError::BadVector { name: "v", .. })
    ));
}

#[test]
fn integrate_keeps_the_quaternion_on_its_hemisphere() {
    // q and -q are one rotation; like Pinocchio, a small step must not flip the sign.
    let model = humanoid();
    let mut q = model.neutral();
    let n = (0.1f64 * 0.1 + 0.2 * 0.2 + 0.3 * 0.3 + 0.9 * 0.9).sqrt();
    for (i, c) in [0.1, -0.2, 0.3, -0.9].iter().enumerate() {
        q[3 + i] = c / n;
    }
    let mut v = DVector::zeros(model.nv);
    v[3] = 0.4;
    v[5] = -0.2;
    let next = rbd::integrate(&model, q.as_slice(), v.as_slice(), 1e-3).unwrap();
    let dot: f64 = (3..7).map(|i| q[i] * next[i]).sum();
    assert!(dot > 0.999, "{dot}");
    let norm: f64 = (3..7).map(|i| next[i] * next[i]).sum::<f64>().sqrt();
    assert!((norm - 1.0).abs() < 1e-12);
}

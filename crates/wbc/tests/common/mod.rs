//! The humanoid standing on both soles, shared by the controller's integration tests.
#![allow(dead_code)] // each test file uses its own part

use nalgebra::DVector;
use wbc::ContactSpec;

pub(crate) fn humanoid() -> rbd::Model {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/robots/stancekit_humanoid.urdf"
    );
    rbd::Model::from_urdf_file(std::path::Path::new(path), true).unwrap()
}

/// Slightly bent knees, soles flat on z = 0.
pub(crate) fn standing(model: &rbd::Model) -> DVector<f64> {
    let mut q = model.neutral();
    for side in ["l", "r"] {
        for (joint, value) in [("hip_p", -0.25), ("knee_p", 0.5), ("ankle_p", -0.25)] {
            let j = &model.joints[model.joint_id(&format!("{side}_{joint}")).unwrap()];
            q[j.idx_q] = value;
        }
    }
    let mut data = rbd::Data::new(model);
    rbd::forward_kinematics(model, &mut data, q.as_slice()).unwrap();
    let sole = rbd::frame_placement(model, &data, model.frame_id("l_sole").unwrap());
    q[2] -= sole.translation.z;
    q
}

pub(crate) fn feet() -> Vec<ContactSpec> {
    ["l_sole", "r_sole"]
        .iter()
        .map(|f| ContactSpec::rectangle(f, 0.24, 0.14, 0.7))
        .collect()
}

/// Clarabel (interior point, independent code) on a copy of a controller QP: (x, objective), or
/// None when it finds the QP infeasible.
pub(crate) fn clarabel_solve(p: &qp::OwnedQp) -> Option<(Vec<f64>, f64)> {
    match qp::reference::solve(&p.view(), 1e-10) {
        qp::reference::Reference::Solved { x, objective } => Some((x, objective)),
        qp::reference::Reference::Infeasible => None,
        qp::reference::Reference::Failed(status) => panic!("clarabel: {status}"),
    }
}

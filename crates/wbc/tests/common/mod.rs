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
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{
        DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
    };
    let n = p.g.len();
    let (me, mi) = (p.b_eq.len(), p.b_in.len());
    let (mut r, mut c, mut v) = (vec![], vec![], vec![]);
    for i in 0..n {
        for k in i..n {
            if p.h[i * n + k] != 0.0 {
                r.push(i);
                c.push(k);
                v.push(p.h[i * n + k]);
            }
        }
    }
    let hp = CscMatrix::new_from_triplets(n, n, r, c, v);
    let (mut r, mut c, mut v) = (vec![], vec![], vec![]);
    for i in 0..me + mi {
        for k in 0..n {
            let val = if i < me {
                p.a_eq[i * n + k]
            } else {
                -p.a_in[(i - me) * n + k]
            };
            if val != 0.0 {
                r.push(i);
                c.push(k);
                v.push(val);
            }
        }
    }
    let mut b = p.b_eq.clone();
    b.extend(p.b_in.iter().map(|x| -x));
    let mut m = me + mi;
    for (k, (&l, &u)) in p.lower.iter().zip(&p.upper).enumerate() {
        for (bound, sign) in [(l, -1.0), (u, 1.0)] {
            if bound.is_finite() {
                r.push(m);
                c.push(k);
                v.push(sign);
                b.push(sign * bound);
                m += 1;
            }
        }
    }
    let a = CscMatrix::new_from_triplets(m, n, r, c, v);
    let cones = [
        SupportedConeT::ZeroConeT(me),
        SupportedConeT::NonnegativeConeT(m - me),
    ];
    let settings = DefaultSettings::<f64> {
        verbose: false,
        tol_gap_abs: 1e-10,
        tol_gap_rel: 1e-10,
        tol_feas: 1e-10,
        max_iter: 500,
        ..DefaultSettings::default()
    };
    let mut s = DefaultSolver::new(&hp, &p.g, &a, &b, &cones, settings).unwrap();
    s.solve();
    match s.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            Some((s.solution.x.clone(), s.solution.obj_val))
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => None,
        other => panic!("clarabel: {other:?}"),
    }
}

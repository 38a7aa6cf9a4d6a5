//! Prints the size and active-set statistics of the controller's QP on the bench's stances.
#![allow(clippy::print_stdout)] // an example: printing is its job
use geom::{ConvexPolygon, Point2, Vector3};
use morph::{KappaProfile, Morph};
use wbc::{ContactSpec, Controller, Settings};

/// A rectangular sole or palm of half sizes `hx`, `hy` (m), μ = 0.7.
fn rect(frame: &str, hx: f64, hy: f64) -> ContactSpec {
    ContactSpec::rectangle(frame, 2.0 * hx, 2.0 * hy, 0.7)
}

fn main() {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/robots/stancekit_humanoid.urdf"
    );
    let model = rbd::Model::from_urdf_file(std::path::Path::new(p), true).unwrap();
    let mut q = model.neutral();
    q[2] = 0.82;
    for (joint, value) in [("r_shoulder_p", -0.7), ("r_elbow_p", -1.2)] {
        q[model.joints[model.joint_id(joint).unwrap()].idx_q] = value;
    }
    let v = vec![0.01; model.nv];
    let big = ConvexPolygon::new(vec![
        Point2::new(-0.1, -0.16),
        Point2::new(0.14, -0.16),
        Point2::new(0.14, 0.16),
        Point2::new(-0.1, 0.16),
    ])
    .unwrap();
    let small = ConvexPolygon::new(vec![
        Point2::new(0.0, -0.02),
        Point2::new(0.04, -0.02),
        Point2::new(0.04, 0.02),
        Point2::new(0.0, 0.02),
    ])
    .unwrap();
    let mut ctl = Controller::new(
        model.clone(),
        Settings::default(),
        vec![
            rect("l_sole", 0.12, 0.07),
            rect("r_sole", 0.12, 0.07),
            rect("r_palm", 0.03, 0.03),
        ],
    )
    .unwrap();
    ctl.set_polygon(
        Morph::between(&big, &small).unwrap(),
        Some(KappaProfile::linear(1.0).unwrap()),
        -0.6,
        None,
    )
    .unwrap();
    ctl.set_com_target(Some(Vector3::new(0.1, 0.0, 0.7)));
    ctl.step(q.as_slice(), &v, 0.0, &[]).unwrap();
    let c = ctl.last_qp();
    let n = c.g.len();
    let mut s = qp::Solver::new(qp::Settings::default());
    let sol = s
        .solve_qp(
            &qp::Qp {
                h: &c.h,
                g: &c.g,
                a_eq: &c.a_eq,
                b_eq: &c.b_eq,
                a_in: &c.a_in,
                b_in: &c.b_in,
                lower: &c.lower,
                upper: &c.upper,
            },
            &[],
        )
        .unwrap();
    let mi = c.b_in.len();
    let bounds = sol.active.iter().filter(|&&a| a >= mi).count();
    println!(
        "n {n}, equalities {}, rows {mi}, iterations {}, active {} ({bounds} bounds)",
        c.b_eq.len(),
        sol.iterations,
        sol.active.len()
    );
}

//! The controller set-up the `wbc` bench and the `qp_stats` example share: the project's humanoid
//! standing (base 0.82 m high, right arm bent forward so a hand contact is not singular), and a
//! morph from a 0.24 m × 0.32 m support rectangle to a 4 cm square around the CoM.

use geom::ConvexPolygon;
use morph::Morph;
use wbc::ContactSpec;

/// The model, a standing configuration q (Pinocchio's layout) and a small velocity v (m/s, rad/s).
pub struct Standing {
    pub model: rbd::Model,
    pub q: nalgebra::DVector<f64>,
    pub v: Vec<f64>,
    pub morph: Morph,
}

/// A rectangular sole or palm of half sizes `hx`, `hy` (m), μ = 0.7.
pub fn rect(frame: &str, hx: f64, hy: f64) -> ContactSpec {
    ContactSpec::rectangle(frame, 2.0 * hx, 2.0 * hy, 0.7)
}

/// Both soles, and the right palm too when `hand`.
pub fn contacts(hand: bool) -> Vec<ContactSpec> {
    let mut c = vec![rect("l_sole", 0.12, 0.07), rect("r_sole", 0.12, 0.07)];
    if hand {
        c.push(rect("r_palm", 0.03, 0.03));
    }
    c
}

fn square(x0: f64, y0: f64, x1: f64, y1: f64) -> ConvexPolygon {
    ConvexPolygon::rectangle(x0, y0, x1, y1).expect("a rectangle")
}

/// The standing humanoid and its morph.
pub fn standing() -> Standing {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/robots/stancekit_humanoid.urdf"
    );
    let model = rbd::Model::from_urdf_file(std::path::Path::new(p), true).expect("humanoid");
    let mut q = model.neutral();
    q[2] = 0.82;
    for (joint, value) in [("r_shoulder_p", -0.7), ("r_elbow_p", -1.2)] {
        q[model.joints[model.joint_id(joint).expect("joint")].idx_q] = value;
    }
    let v = vec![0.01; model.nv];
    let morph = Morph::between(
        &square(-0.1, -0.16, 0.14, 0.16),
        &square(0.0, -0.02, 0.04, 0.02),
    )
    .expect("morph");
    Standing { model, q, v, morph }
}

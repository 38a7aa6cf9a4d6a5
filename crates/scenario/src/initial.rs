//! The initial posture: a configuration putting each active contact's frame at its placement and
//! the CoM over a point, by damped Gauss-Newton on the frames' and CoM's errors with a small pull
//! towards the starting guess (so the redundant joints stay near it).

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use rbd::spatial::log3;

/// Why no initial posture was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum InitialError {
    /// The iterations ended with a residual too large: the placements are out of reach.
    #[error("frame {frame:?} stays {error:.4} m (or rad) from its placement: out of the robot's reach from this guess")]
    Unreachable {
        /// The frame (or "com").
        frame: String,
        /// Its remaining error.
        error: f64,
    },
    /// The dynamics library refused a configuration.
    #[error(transparent)]
    Dynamics(#[from] rbd::RbdError),
}

/// A configuration (Pinocchio's q) with each `(frame, translation, rotation)` placed in the world
/// and, with `com_xy`, the CoM's horizontal position there; `guess` starts the search and its
/// joint values are kept where the targets leave freedom. Joint limits are respected.
///
/// # Errors
/// [`InitialError::Unreachable`] when a frame stays more than 0.1 mm (or mrad) away (the CoM
/// is weighted lower and only approached: check where it ends).
pub fn initial_configuration(
    model: &rbd::Model,
    guess: &DVector<f64>,
    targets: &[(rbd::FrameId, Vector3<f64>, Matrix3<f64>)],
    com_xy: Option<[f64; 2]>,
) -> Result<DVector<f64>, InitialError> {
    let mut data = rbd::Data::new(model);
    let mut q = guess.clone();
    let nv = model.nv;
    let rows = 6 * targets.len() + if com_xy.is_some() { 2 } else { 0 };
    let posture_weight = 1e-3;
    for iteration in 0..400 {
        // Last iterations: the frames alone (the CoM and the posture pull would trade their exact
        // placement for a compromise); damping only.
        let exact = iteration >= 250;
        let mut j = DMatrix::zeros(rows, nv);
        let mut e = DVector::zeros(rows);
        let mut worst = (String::new(), 0.0);
        for (k, (frame, t, r)) in targets.iter().enumerate() {
            rbd::forward_kinematics(model, &mut data, q.as_slice())?;
            let p = rbd::frame_placement(model, &data, *frame);
            let ep = t - p.translation;
            let er = log3(&(r * p.rotation.transpose()));
            let err = ep.norm().max(er.norm());
            if err > worst.1 {
                worst = (model.frames[*frame].name.clone(), err);
            }
            e.rows_mut(6 * k, 3).copy_from(&ep);
            e.rows_mut(6 * k + 3, 3).copy_from(&er);
            j.rows_mut(6 * k, 6).copy_from(rbd::frame_jacobian(
                model,
                &mut data,
                q.as_slice(),
                *frame,
            )?);
        }
        if let Some(c) = com_xy {
            let com = rbd::com(model, &mut data, q.as_slice())?;
            let ec = Vector3::new(c[0] - com.x, c[1] - com.y, 0.0);
            if ec.norm() > worst.1 {
                worst = ("com".into(), ec.norm());
            }
            // Weighted below the frames: the contacts must be exact, the CoM as close as they let it.
            let w = if exact { 0.0 } else { 0.3 };
            e[rows - 2] = w * ec.x;
            e[rows - 1] = w * ec.y;
            let jc = rbd::com_jacobian(model, &mut data, q.as_slice())?;
            j.rows_mut(rows - 2, 2).copy_from(&(jc.rows(0, 2) * w));
        }
        // (Jᵀ J + w I) Δv = Jᵀ e + w (guess − q) on the joints.
        let mut h = j.transpose() * &j;
        let mut g = j.transpose() * &e;
        for jt in &model.joints {
            if jt.nq == 1 {
                h[(jt.idx_v, jt.idx_v)] += posture_weight;
                if !exact {
                    g[jt.idx_v] += posture_weight * (guess[jt.idx_q] - q[jt.idx_q]);
                }
            } else {
                for i in 0..jt.nv {
                    h[(jt.idx_v + i, jt.idx_v + i)] += 1e-9;
                }
            }
        }
        let Some(chol) = h.cholesky() else { break };
        let dv = chol.solve(&g);
        let step = dv.amax();
        let scale = if step > 0.2 { 0.2 / step } else { 1.0 };
        q = rbd::integrate(model, q.as_slice(), (dv * scale).as_slice(), 1.0)?;
        for jt in &model.joints {
            if jt.nq == 1 {
                let (lo, hi) = jt.position_limits;
                q[jt.idx_q] = q[jt.idx_q].clamp(lo, hi);
            }
        }
        if exact && worst.1 < 1e-10 && step < 1e-10 {
            break;
        }
    }
    // The residual at the final q.
    rbd::forward_kinematics(model, &mut data, q.as_slice())?;
    for (frame, t, r) in targets {
        let p = rbd::frame_placement(model, &data, *frame);
        let err = (t - p.translation)
            .norm()
            .max(log3(&(r * p.rotation.transpose())).norm());
        if err > 1e-4 {
            return Err(InitialError::Unreachable {
                frame: model.frames[*frame].name.clone(),
                error: err,
            });
        }
    }
    Ok(q)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn humanoid() -> rbd::Model {
        let p = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../assets/robots/stancekit_humanoid.urdf"
        );
        rbd::Model::from_urdf_file(std::path::Path::new(p), true).unwrap()
    }

    #[test]
    fn reaches_placements_taken_from_a_known_configuration() {
        // Targets from the kinematics at a bent-knee, one-arm-forward q; the solver starts at the
        // neutral posture and must put both soles and the palm back exactly.
        let model = humanoid();
        let mut q = model.neutral();
        q[2] = 0.75;
        for (name, value) in [
            ("l_hip_p", -0.4),
            ("l_knee_p", 0.8),
            ("l_ankle_p", -0.4),
            ("r_hip_p", -0.3),
            ("r_knee_p", 0.6),
            ("r_ankle_p", -0.3),
            ("r_shoulder_p", -0.9),
            ("r_elbow_p", -0.6),
        ] {
            q[model.joints[model.joint_id(name).unwrap()].idx_q] = value;
        }
        let mut data = rbd::Data::new(&model);
        rbd::forward_kinematics(&model, &mut data, q.as_slice()).unwrap();
        let targets: Vec<_> = ["l_sole", "r_sole", "r_palm"]
            .iter()
            .map(|f| {
                let id = model.frame_id(f).unwrap();
                let p = rbd::frame_placement(&model, &data, id);
                (id, p.translation, p.rotation)
            })
            .collect();
        let mut guess = model.neutral();
        guess[2] = 0.8;
        let found = initial_configuration(&model, &guess, &targets, None).unwrap();
        rbd::forward_kinematics(&model, &mut data, found.as_slice()).unwrap();
        for (id, t, r) in &targets {
            let p = rbd::frame_placement(&model, &data, *id);
            assert!((p.translation - t).norm() < 1e-9 && (p.rotation - r).norm() < 1e-8);
        }
        for j in &model.joints {
            if j.nq == 1 {
                assert!(
                    found[j.idx_q] >= j.position_limits.0 && found[j.idx_q] <= j.position_limits.1,
                    "{}",
                    j.name
                );
            }
        }
    }

    #[test]
    fn an_unreachable_placement_is_an_error_naming_the_frame() {
        let model = humanoid();
        let id = model.frame_id("r_palm").unwrap();
        let mut guess = model.neutral();
        guess[2] = 0.8;
        let targets = [
            (id, Vector3::new(3.0, 0.0, 0.0), Matrix3::identity()),
            (
                model.frame_id("l_sole").unwrap(),
                Vector3::zeros(),
                Matrix3::identity(),
            ),
        ];
        let e = initial_configuration(&model, &guess, &targets, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("r_palm") || e.contains("l_sole"), "{e}");
    }
}

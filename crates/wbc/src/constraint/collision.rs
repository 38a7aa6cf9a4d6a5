//! A collision pair's distance damper (see the `collision` module for the row's derivation).

use geom::Vector3;
use nalgebra::DMatrix;

use super::{Constraint, Setup};
use crate::collision::{pose, ParryHandle};
use crate::{Budget, Collision, Context, Layout, Obstacle, Rows, WbcError};

/// Keeps a robot body away from an obstacle: one row while their distance is below d_i.
#[derive(Debug, Clone)]
pub struct CollisionDamper {
    spec: Collision,
    name: String,
    frame: rbd::FrameId,
    other: Option<rbd::FrameId>,
    shape: ParryHandle,
    other_shape: ParryHandle,
    point_j: DMatrix<f64>,
    distance: f64,
    rate: f64,
}

impl CollisionDamper {
    /// The damper of pair `c` on `model`.
    ///
    /// # Errors
    /// [`WbcError::BadContact`] for an unknown frame or a bad shape, [`WbcError::BadSetting`] for
    /// distances or gain out of range.
    pub fn new(model: &rbd::Model, c: Collision) -> Result<Self, WbcError> {
        let frame = crate::frame_id(model, &c.frame)?;
        let (other, other_shape) = match &c.obstacle {
            Obstacle::Environment { shape, .. } => (None, *shape),
            Obstacle::Body { frame, shape, .. } => (Some(crate::frame_id(model, frame)?), *shape),
        };
        if !(c.shape.valid() && other_shape.valid()) {
            return Err(WbcError::BadContact {
                name: c.frame.clone(),
                problem: "a collision shape has a non-positive or non-finite size".into(),
            });
        }
        if !(c.d_i.is_finite() && c.d_s >= 0.0 && c.d_i > c.d_s) {
            return Err(WbcError::BadSetting {
                field: "collision d_i",
                value: c.d_i,
                expected: "finite and > d_s >= 0",
            });
        }
        if !(c.xi.is_finite() && c.xi > 0.0) {
            return Err(WbcError::BadSetting {
                field: "collision xi",
                value: c.xi,
                expected: "finite and > 0",
            });
        }
        Ok(Self {
            name: format!("collision damper (frame {:?})", c.frame),
            shape: c.shape.to_parry(),
            other_shape: other_shape.to_parry(),
            spec: c,
            frame,
            other,
            point_j: DMatrix::zeros(3, model.nv),
            distance: f64::INFINITY,
            rate: 0.0,
        })
    }

    /// Distance (m) in the last period; +∞ beyond d_i.
    #[must_use]
    pub fn distance(&self) -> f64 {
        self.distance
    }

    /// Its rate ḋ = nᵀ(v_a − v_b) (m/s) in the last period; 0 beyond d_i.
    #[must_use]
    pub fn rate(&self) -> f64 {
        self.rate
    }

    /// The pair.
    #[must_use]
    pub fn spec(&self) -> &Collision {
        &self.spec
    }

    pub(crate) fn reserve(&mut self, layout: &Layout) {
        if self.point_j.ncols() != layout.nv {
            self.point_j = DMatrix::zeros(3, layout.nv);
        }
    }
}

impl Constraint for CollisionDamper {
    fn name(&self) -> &str {
        &self.name
    }

    fn budget(&self, _setup: &Setup<'_>) -> Budget {
        Budget {
            equalities: 0,
            inequalities: 1,
        }
    }

    fn add_rows(&mut self, ctx: &Context<'_>, rows: &mut Rows<'_>) -> Result<(), WbcError> {
        let (model, data, nv, dt) = (ctx.model, ctx.data, ctx.layout.nv, ctx.dt);
        let spec = &self.spec;
        self.distance = f64::INFINITY;
        self.rate = 0.0;
        let place_a = rbd::read::placement(model, data, self.frame)?;
        let (pose_b, place_b) = match (&spec.obstacle, self.other) {
            (Obstacle::Body { offset, .. }, Some(fb)) => {
                let place = rbd::read::placement(model, data, fb)?;
                (place.compose(offset), Some((fb, place)))
            }
            (Obstacle::Environment { pose, .. }, _)
            | (Obstacle::Body { offset: pose, .. }, None) => (*pose, None),
        };
        let pose_a = place_a.compose(&spec.offset);
        let (ppa, ppb) = (pose(&pose_a), pose(&pose_b));
        let (sa, sb) = (self.shape.shape(), self.other_shape.shape());
        let v3 = |p: parry3d_f64::math::Vector| Vector3::new(p.x, p.y, p.z);
        // Closest points while apart; when the shapes touch or overlap, the contact's normal and
        // depth (or, where parry has no contact query for the pair, the line between the shapes'
        // centres at distance 0).
        let centres = || {
            (
                0.0,
                pose_a.translation,
                pose_b.translation,
                (pose_a.translation - pose_b.translation).normalize(),
            )
        };
        let (d, pa, pb, nrm) =
            match parry3d_f64::query::closest_points(&ppa, sa, &ppb, sb, spec.d_i) {
                Ok(parry3d_f64::query::ClosestPoints::WithinMargin(a, b)) => {
                    let (a, b) = (v3(a), v3(b));
                    let d = (a - b).norm();
                    if d <= 1e-12 {
                        (0.0, a, b, centres().3)
                    } else {
                        (d, a, b, (a - b) / d)
                    }
                }
                Ok(parry3d_f64::query::ClosestPoints::Intersecting) => {
                    match parry3d_f64::query::contact(&ppa, sa, &ppb, sb, 0.0) {
                        Ok(Some(c)) => (c.dist, v3(c.point1), v3(c.point2), -v3(c.normal1)),
                        _ => centres(),
                    }
                }
                _ => return Ok(()),
            };
        self.distance = d;
        if d >= spec.d_i || !nrm.iter().all(|x| x.is_finite()) {
            return Ok(());
        }
        // The row nᵀ J_p of each witness point p on its body, with nᵀ ṗ and dt nᵀ J̇_p v.
        let (a, b) = rows.inequality(0)?;
        let mut rate = 0.0;
        let mut ahead = 0.0;
        let sides = [
            Some((self.frame, place_a, pa, 1.0)),
            place_b.map(|(fb, place)| (fb, place, pb, -1.0)),
        ];
        for (frame, place, point, sign) in sides.into_iter().flatten() {
            let offset = place.rotation.transpose() * (point - place.translation);
            rbd::read::point_jacobian(model, data, frame, &offset, &mut self.point_j)?;
            for (i, ai) in a[..nv].iter_mut().enumerate() {
                let c = nrm.x * self.point_j[(0, i)]
                    + nrm.y * self.point_j[(1, i)]
                    + nrm.z * self.point_j[(2, i)];
                *ai += sign * dt * c;
            }
            rate += sign * nrm.dot(&rbd::read::point_velocity(model, data, frame, &offset)?);
            ahead += sign * dt * nrm.dot(&rbd::read::point_drift(model, data, frame, &offset)?);
        }
        self.rate = rate;
        *b = -spec.xi * (d - spec.d_s) / (spec.d_i - spec.d_s) - rate - ahead;
        Ok(())
    }

    fn describe(&self, _setup: &Setup<'_>, _tag: usize) -> String {
        self.name.clone()
    }
}

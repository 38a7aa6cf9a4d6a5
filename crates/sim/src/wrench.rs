//! Contact wrenches on the robot's links, from the contact solver's normal and friction
//! impulses of the last step.

use nalgebra::Vector3;
use rapier3d_f64::prelude::*;

use crate::convert::nvec;
use crate::{Body, LinkWrench, Simulation};

impl Simulation {
    /// The contact wrench on every robot link and free body touching the fixed environment this
    /// step (bodies without contact are left out), from the solver's normal and
    /// friction impulses divided by dt; the links first, in the model's joint order.
    #[must_use]
    pub fn contact_wrenches(&self) -> Vec<LinkWrench> {
        let mut out: Vec<LinkWrench> = Vec::new();
        let body_of = |c: ColliderHandle| {
            let handle = self.colliders.get(c)?.parent()?;
            self.body_of(handle)
        };
        for pair in self.narrow_phase.contact_pairs() {
            for (mine, other) in [
                (pair.collider1, pair.collider2),
                (pair.collider2, pair.collider1),
            ] {
                let Some(body) = body_of(mine) else {
                    continue;
                };
                // The world's bodies and contacts between two bodies of ours are left out.
                if body == Body::Link(rbd::JointId::UNIVERSE) || body_of(other).is_some() {
                    continue;
                }
                let first = mine == pair.collider1;
                let Some(c1) = self.colliders.get(pair.collider1) else {
                    continue;
                };
                let origin = nvec(self.bodies[self.handle(body)].position().translation);
                let (mut force, mut torque, mut points) = (Vector3::zeros(), Vector3::zeros(), 0);
                for m in pair.solver_manifolds() {
                    let n = nvec(m.data.normal);
                    for p in &m.points {
                        if p.data.impulse == 0.0 && p.data.tangent_impulse.norm() == 0.0 {
                            continue;
                        }
                        // Impulse on collider 1: the normal points from 1 to 2, so the push
                        // on 1 is along −n; friction in the solver's tangent basis.
                        let on1 = -n * p.data.impulse + friction_world(&n, &p.data);
                        let f = if first { on1 } else { -on1 } / self.params.dt;
                        let at = nvec(c1.position() * p.local_p1);
                        force += f;
                        torque += (at - origin).cross(&f);
                        points += 1;
                    }
                }
                if points == 0 {
                    continue;
                }
                match out.iter_mut().find(|o| o.body == body) {
                    Some(o) => {
                        o.force += force;
                        o.torque += torque;
                        o.points += points;
                    }
                    None => out.push(LinkWrench {
                        body,
                        force,
                        torque,
                        points,
                    }),
                }
            }
        }
        out.sort_by_key(|w| w.body);
        out
    }

    /// Total normal force (N) of every contact this step, from the solver's impulses.
    #[must_use]
    pub fn total_contact_force(&self) -> f64 {
        let impulse: f64 = self
            .narrow_phase
            .contact_pairs()
            .flat_map(rapier3d_f64::geometry::ContactPair::manifolds)
            .flat_map(|m| m.points.iter())
            .map(|p| p.data.impulse)
            .sum();
        impulse / self.params.dt
    }
}

/// The friction impulse (world) of a contact point. rapier stores it in the solver's tangent
/// basis (t1, t2 = n × t1), which it does not keep; the world vector of the warm-start impulse,
/// kept with its basis components, gives t1 back: the warm-start vector is at angle φ = atan2 of
/// its components from t1 about n.
fn friction_world(n: &Vector3<f64>, d: &ContactData) -> Vector3<f64> {
    let (wx, wy) = (d.warmstart_tangent_impulse.x, d.warmstart_tangent_impulse.y);
    let world = nvec(d.warmstart_tangent_world);
    let norm = world.norm();
    if norm == 0.0 || (wx == 0.0 && wy == 0.0) {
        return world;
    }
    let u = world / norm;
    let phi = wy.atan2(wx);
    let t1 = u * phi.cos() - n.cross(&u) * phi.sin();
    let t2 = n.cross(&t1);
    t1 * d.tangent_impulse.x + t2 * d.tangent_impulse.y
}

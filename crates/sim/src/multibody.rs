//! Building the rapier multibody of an `rbd::Model`: one rigid body per joint with rbd's merged
//! inertia, revolute and prismatic multibody joints framed on the joint axes with the URDF's
//! limits, a free root for a floating base, and the URDF's collision shapes.

use rapier3d_f64::prelude::*;

use crate::convert::{mat, pose, vec};
use crate::{groups, Robot, SimError};

/// The rapier shape of a URDF collision element and its pose in the shape's frame, or `None`
/// for meshes.
fn urdf_shape(g: &rbd::Geometry) -> Option<(SharedShape, Pose)> {
    // rapier's cylinders and capsules are along y; URDF's along z.
    let y_to_z = Pose::from_parts(
        Vector::ZERO,
        Rotation::from_rotation_arc(Vector::Y, Vector::Z),
    );
    match g {
        rbd::Geometry::Box { size } => Some((
            SharedShape::cuboid(size.x / 2.0, size.y / 2.0, size.z / 2.0),
            Pose::IDENTITY,
        )),
        rbd::Geometry::Cylinder { radius, length } => {
            Some((SharedShape::cylinder(length / 2.0, *radius), y_to_z))
        }
        rbd::Geometry::Capsule { radius, length } => Some((
            SharedShape::capsule_z(length / 2.0, *radius),
            Pose::IDENTITY,
        )),
        rbd::Geometry::Sphere { radius } => Some((SharedShape::ball(*radius), Pose::IDENTITY)),
        rbd::Geometry::Mesh { .. } => None,
    }
}

/// The robot's bodies, joints and colliders at q0 (checked), inserted into the sets.
pub(crate) fn build(
    model: &rbd::Model,
    q0: &[f64],
    bodies: &mut RigidBodySet,
    multibody_joints: &mut MultibodyJointSet,
    colliders: &mut ColliderSet,
) -> Result<Robot, SimError> {
    let mut data = rbd::Data::new(model);
    rbd::forward_kinematics(model, &mut data, q0)?;
    let mut links = Vec::with_capacity(model.joints.len());
    // Motors: one per revolute or prismatic joint, off (zero gains) until set.
    let mut motors = vec![None; model.joints.len()];
    for (i, joint) in model.joints.iter().enumerate() {
        let placement = pose(&data.o_m_i[i]);
        let builder = if i == 0 {
            RigidBodyBuilder::fixed()
        } else {
            RigidBodyBuilder::dynamic().can_sleep(false)
        };
        let inertia = &model.inertias[i];
        let mut body = builder.pose(placement).build();
        if i > 0 {
            let props = MassProperties::with_inertia_matrix(
                vec(&inertia.com),
                inertia.mass.max(1e-9),
                mat(&inertia.rotational),
            );
            body.set_additional_mass_properties(props, true);
        }
        let handle = bodies.insert(body);
        links.push(handle);
        // rapier's revolute (prismatic) joint frees the x rotation (translation) of its joint
        // frames: frame 2 is the child's frame turned to put x on the axis, frame 1 the
        // joint's placement in the parent composed with the same turn.
        let framed = |mut j: GenericJoint, axis: &nalgebra::Vector3<f64>| {
            let turn = Rotation::from_rotation_arc(Vector::X, vec(&axis.normalize()));
            j.set_local_frame1(pose(&joint.placement) * Pose::from_parts(Vector::ZERO, turn));
            j.set_local_frame2(Pose::from_parts(Vector::ZERO, turn));
            j
        };
        let joint_data: Option<GenericJoint> = match joint.kind {
            rbd::JointKind::Revolute { axis } => Some(framed(
                RevoluteJointBuilder::new(Vector::X).build().into(),
                &axis,
            )),
            rbd::JointKind::Prismatic { axis } => Some(framed(
                PrismaticJointBuilder::new(Vector::X).build().into(),
                &axis,
            )),
            rbd::JointKind::FreeFlyer | rbd::JointKind::Universe => None,
        };
        if let Some(jd) = joint_data {
            let parent = links[joint.parent.index()];
            let h = multibody_joints
                .insert(parent, handle, jd, true)
                .ok_or_else(|| SimError::Joint(joint.name.clone()))?;
            let axis = if matches!(joint.kind, rbd::JointKind::Revolute { .. }) {
                JointAxis::AngX
            } else {
                JointAxis::LinX
            };
            motors[i] = Some((h, axis, joint.effort_limit));
        }
    }
    // The URDF's collision shapes, massless (the bodies carry rbd's inertias), robot friction
    // 1 combined by minimum so the environment's coefficient rules.
    let mut link_colliders = vec![Vec::new(); model.joints.len()];
    let mut skipped = Vec::new();
    for c in &model.collisions {
        let Some((shape, local)) = urdf_shape(&c.geometry) else {
            if let rbd::Geometry::Mesh { filename, .. } = &c.geometry {
                skipped.push((c.link.clone(), filename.clone()));
            }
            continue;
        };
        let collider = ColliderBuilder::new(shape)
            .position(pose(&c.placement) * local)
            .density(0.0)
            .friction(1.0)
            .friction_combine_rule(CoefficientCombineRule::Min)
            .restitution(0.0)
            .collision_groups(groups::robot())
            .build();
        let h = colliders.insert_with_parent(collider, links[c.joint.index()], bodies);
        link_colliders[c.joint.index()].push(h);
    }
    let link_of = model
        .joint_ids()
        .zip(&links)
        .map(|(id, h)| (*h, id))
        .collect();
    Ok(Robot {
        model: model.clone(),
        links,
        link_of,
        link_colliders,
        skipped,
        servos: vec![None; motors.len()],
        motors,
    })
}

/// Sets the multibody joint coordinates to those of q (the root pose comes from the bodies).
pub(crate) fn set_joint_positions(
    robot: &Robot,
    q: &[f64],
    bodies: &mut RigidBodySet,
    multibody_joints: &mut MultibodyJointSet,
) {
    let roots: Vec<_> = multibody_joints
        .multibodies()
        .map(|m| m.root().rigid_body_handle())
        .collect();
    for root in roots {
        let Some(root_link) = multibody_joints.rigid_body_link(root).copied() else {
            continue;
        };
        let mut disp = Vec::new();
        if let Some(mb) = multibody_joints.get_multibody(root_link.multibody) {
            disp.resize(mb.ndofs(), 0.0);
            for (i, joint) in robot.model.joints.iter().enumerate() {
                if !matches!(
                    joint.kind,
                    rbd::JointKind::Revolute { .. } | rbd::JointKind::Prismatic { .. }
                ) {
                    continue;
                }
                if let Some(link) = multibody_joints.rigid_body_link(robot.links[i]) {
                    if link.multibody == root_link.multibody {
                        if let Some(l) = mb.link(link.id) {
                            disp[l.assembly_id()] = q[joint.idx_q];
                        }
                    }
                }
            }
        }
        if let Some(mb) = multibody_joints.get_multibody_mut(root_link.multibody) {
            // rapier damps angular dofs by 0.1 by default; the URDF's dynamics has none.
            mb.damping_mut().fill(0.0);
            mb.apply_displacements(&disp);
            mb.forward_kinematics(bodies, true);
            mb.update_rigid_bodies(bodies, true);
        }
    }
}

/// The URDF's position limits on the multibody joints.
pub(crate) fn set_limits(robot: &Robot, multibody_joints: &mut MultibodyJointSet) {
    for (i, joint) in robot.model.joints.iter().enumerate() {
        let Some((h, axis, _)) = robot.motors[i] else {
            continue;
        };
        let (lo, hi) = joint.position_limits;
        if lo.is_finite() && hi.is_finite() {
            if let Some((mb, id)) = multibody_joints.get_mut(h) {
                if let Some(link) = mb.link_mut(id) {
                    link.joint.data.set_limits(axis, [lo, hi]);
                }
            }
        }
    }
}

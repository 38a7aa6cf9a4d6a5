//! `Controller::step` allocates nothing after the first call: a counting global allocator proves
//! it over a run with every task and constraint type in the QP (the polygon rows active).

#[path = "../../../tests/support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

use geom::{ConvexPolygon, Point2, Vector3};
use morph::{KappaProfile, Morph};
use wbc::{ContactSpec, Controller, Settings};

#[test]
fn step_does_not_allocate() {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/robots/stancekit_humanoid.urdf"
    );
    let model = rbd::Model::from_urdf_file(std::path::Path::new(p), true).unwrap();
    let mut q = model.neutral();
    q[2] = 0.82;
    let feet: Vec<ContactSpec> = ["l_sole", "r_sole"]
        .iter()
        .map(|f| ContactSpec::rectangle(f, 0.24, 0.14, 0.7))
        .collect();
    let big = ConvexPolygon::new(vec![
        Point2::new(-0.1, -0.16),
        Point2::new(0.14, -0.16),
        Point2::new(0.14, 0.16),
        Point2::new(-0.1, 0.16),
    ])
    .unwrap();
    let small = ConvexPolygon::new(vec![
        Point2::new(0.0, -0.05),
        Point2::new(0.05, -0.05),
        Point2::new(0.05, 0.05),
        Point2::new(0.0, 0.05),
    ])
    .unwrap();
    let mut ctl = Controller::new(model.clone(), Settings::default(), feet).unwrap();
    ctl.set_polygon(
        Morph::between(&big, &small).unwrap(),
        Some(KappaProfile::linear(0.2).unwrap()),
        0.0,
        None,
    )
    .unwrap();
    ctl.set_com_target(Some(Vector3::new(0.3, 0.0, 0.7)));
    // Collision dampers: a hand ball near a box, a forearm capsule near the pelvis box (both
    // within d_i, so their rows are in the QP).
    let mut near = rbd::spatial::Se3::identity();
    near.translation = Vector3::new(0.2, -0.25, 0.55);
    ctl.add_collision(wbc::Collision {
        frame: "r_palm".into(),
        shape: wbc::Shape::Ball { radius: 0.04 },
        offset: rbd::spatial::Se3::identity(),
        obstacle: wbc::Obstacle::Environment {
            shape: wbc::Shape::Box {
                half_extents: Vector3::new(0.1, 0.1, 0.1),
            },
            pose: near,
        },
        d_i: 1.0,
        d_s: 0.01,
        xi: 0.2,
    })
    .unwrap();
    ctl.add_collision(wbc::Collision {
        frame: "l_palm".into(),
        shape: wbc::Shape::Capsule {
            half_height: 0.1,
            radius: 0.03,
        },
        offset: rbd::spatial::Se3::identity(),
        obstacle: wbc::Obstacle::Body {
            frame: "pelvis".into(),
            shape: wbc::Shape::Box {
                half_extents: Vector3::new(0.11, 0.14, 0.06),
            },
            offset: rbd::spatial::Se3::identity(),
        },
        d_i: 1.0,
        d_s: 0.01,
        xi: 0.2,
    })
    .unwrap();
    // Every other task and constraint type, and a gripper contact.
    let grip = ctl
        .add_contact(wbc::ContactSpec::gripper(
            "l_palm",
            vec![Vector3::new(0.0, 0.03, 0.0), Vector3::new(0.0, -0.03, 0.0)],
            vec![Vector3::new(0.0, -1.0, 0.0), Vector3::new(0.0, 1.0, 0.0)],
            0.5,
        ))
        .unwrap();
    ctl.set_contact_active("l_palm", false).unwrap();
    let l = ctl.contact_id("l_sole").unwrap();
    let points = ctl.contact(l).unwrap().points.clone();
    ctl.add_task(
        Box::new(wbc::task::ContactForceTask::new(
            l,
            Vector3::new(0.0, 0.0, 200.0),
        )),
        1.0,
    )
    .unwrap();
    ctl.add_task(
        Box::new(wbc::task::CopTask::new(l, &points, Point2::new(0.02, 0.0))),
        1.0,
    )
    .unwrap();
    ctl.add_task(Box::new(wbc::task::ForceChangeTask::new()), 1.0)
        .unwrap();
    ctl.add_task(
        Box::new(wbc::task::AngularMomentumTask::new(2.0).unwrap()),
        1.0,
    )
    .unwrap();
    let mut data = rbd::Data::new(&model);
    rbd::forward_kinematics(&model, &mut data, q.as_slice()).unwrap();
    let head = rbd::frame_placement(&model, &data, model.frame_id("head").unwrap());
    let frame = ctl.set_frame_target("head", Some(head)).unwrap().unwrap();
    ctl.set_force_task(
        frame,
        Some(wbc::ForceTask {
            objective: Vector3::new(1.0, 0.0, 0.0),
            kp: 1e-6,
            kd: 1e-7,
            limit_by_kappa: true,
            previous_error: Vector3::zeros(),
        }),
    )
    .unwrap();
    ctl.set_contact_gains(
        "l_sole",
        wbc::ContactGains {
            kp: 10.0,
            kd: Some(20.0),
        },
    )
    .unwrap();
    ctl.set_min_normal_force("l_sole", 10.0).unwrap();
    ctl.set_force_limit("r_sole", Some(wbc::ForceLimit::Fixed(2000.0)))
        .unwrap();
    let measured = [(frame, Vector3::new(0.5, 0.0, 0.0))];
    let mut v = nalgebra::DVector::zeros(model.nv);
    let (mut qn, mut vn) = (q.clone(), v.clone());
    let mut steps = |ctl: &mut Controller, count: usize, t0: f64| {
        for i in 0..count {
            #[allow(clippy::cast_precision_loss)]
            let cmd = ctl
                .step(q.as_slice(), v.as_slice(), t0 + 0.005 * i as f64, &measured)
                .unwrap();
            qn.copy_from(&cmd.q_des);
            vn.copy_from(&cmd.v_des);
            q.copy_from(&qn);
            v.copy_from(&vn);
        }
    };
    steps(&mut ctl, 3, 0.0);
    let before = allocations();
    steps(&mut ctl, 40, 0.015);
    assert_eq!(allocations() - before, 0, "Controller::step allocated");
    // With the gripper's points in the QP too.
    ctl.set_contact_active("l_palm", true).unwrap();
    let _ = grip;
    steps(&mut ctl, 1, 0.3);
    let before = allocations();
    steps(&mut ctl, 10, 0.305);
    assert_eq!(
        allocations() - before,
        0,
        "Controller::step allocated with a gripper"
    );
    let cmd = ctl
        .step(q.as_slice(), v.as_slice(), 0.36, &measured)
        .unwrap();
    assert!(
        cmd.collision_distances
            .iter()
            .all(|d| d.is_finite() && *d < 1.0),
        "{:?}",
        cmd.collision_distances
    );
}

//! Collision elements are kept with the joint that moves them, through fixed joints.

const URDF: &str = r#"<robot name="r">
  <link name="base"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
    <collision><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><box size="0.2 0.3 0.4"/></geometry></collision></link>
  <link name="arm"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
    <collision><geometry><cylinder radius="0.05" length="0.3"/></geometry></collision></link>
  <link name="tool">
    <collision><origin xyz="0 0 -0.2" rpy="0 0 0"/><geometry><sphere radius="RADIUS"/></geometry></collision></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><origin xyz="0 0 0.5" rpy="0 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
  <joint name="f" type="fixed"><parent link="arm"/><child link="tool"/><origin xyz="0.1 0 0" rpy="0 0 0"/></joint>
</robot>"#;

#[test]
fn collisions_follow_their_joint_through_fixed_joints() {
    let m = rbd::Model::from_urdf_str(&URDF.replace("RADIUS", "0.03"), true, "test.urdf").unwrap();
    assert_eq!(m.collisions.len(), 3);
    let base = &m.collisions[0];
    assert_eq!((base.link.as_str(), base.joint.index()), ("base", 1));
    assert_eq!(
        base.geometry,
        rbd::Geometry::Box {
            size: nalgebra::Vector3::new(0.2, 0.3, 0.4)
        }
    );
    assert!((base.placement.translation - nalgebra::Vector3::new(0.0, 0.0, 0.1)).norm() < 1e-15);
    let j = m.joint_id("j").unwrap();
    let tool = m.collisions.iter().find(|c| c.link == "tool").unwrap();
    assert_eq!(
        tool.joint, j,
        "a fixed child's shape moves with the joint above it"
    );
    assert!((tool.placement.translation - nalgebra::Vector3::new(0.1, 0.0, -0.2)).norm() < 1e-15);
    assert_eq!(tool.geometry, rbd::Geometry::Sphere { radius: 0.03 });
}

#[test]
fn a_bad_shape_names_the_link() {
    let e = rbd::Model::from_urdf_str(&URDF.replace("RADIUS", "-0.03"), true, "test.urdf")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("test.urdf") && e.contains("tool") && e.contains("radius"),
        "{e}"
    );
}

//! The control-loop calls allocate nothing once `Data` exists: a counting global allocator
//! (the only unsafe code in the project, confined to this test binary) proves it.

#[path = "../../../tests/support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

#[test]
fn dynamics_calls_do_not_allocate() {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/robots/stancekit_humanoid.urdf"
    );
    let model = rbd::Model::from_urdf_file(std::path::Path::new(p), true).unwrap();
    let mut data = rbd::Data::new(&model);
    let q = model.neutral();
    let v = vec![0.1; model.nv];
    let a = vec![-0.2; model.nv];
    let frame = model.frame_id("l_sole").unwrap();
    let before = allocations();
    for _ in 0..3 {
        rbd::forward_kinematics(&model, &mut data, q.as_slice()).unwrap();
        rbd::rnea(&model, &mut data, q.as_slice(), &v, &a).unwrap();
        rbd::nonlinear_effects(&model, &mut data, q.as_slice(), &v).unwrap();
        rbd::generalized_gravity(&model, &mut data, q.as_slice()).unwrap();
        rbd::crba(&model, &mut data, q.as_slice()).unwrap();
        rbd::forward_dynamics(&model, &mut data, q.as_slice(), &v, &a).unwrap();
        rbd::com(&model, &mut data, q.as_slice()).unwrap();
        rbd::com_jacobian(&model, &mut data, q.as_slice()).unwrap();
        rbd::com_drift(&model, &mut data, q.as_slice(), &v).unwrap();
        rbd::frame_jacobian(&model, &mut data, q.as_slice(), frame).unwrap();
        rbd::frame_drift(&model, &mut data, q.as_slice(), &v, frame).unwrap();
    }
    assert_eq!(allocations() - before, 0);
}

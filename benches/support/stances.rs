//! Stances the benches and examples share beside the ones in assets/stances.

/// Every stance in assets/stances and [`limited_four_contacts`], keeping only the names that
/// contain the program's first argument when it has one (the examples' filter).
#[allow(dead_code)] // the examples' (the polygon bench names its stances)
pub fn shipped_and_limited() -> Vec<geom::Stance> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/stances");
    let paths = files::stance_files(std::path::Path::new(dir)).expect("assets/stances");
    let mut stances: Vec<geom::Stance> = paths
        .iter()
        .map(|p| files::read_stance(p).expect("valid asset"))
        .collect();
    stances.push(limited_four_contacts());
    if let Some(only) = std::env::args().nth(1) {
        stances.retain(|s| s.name.contains(&only));
    }
    stances
}

/// Four contacts of four points each (two feet, two hands on walls) with force and torque
/// limits on every one.
pub fn limited_four_contacts() -> geom::Stance {
    use geom::{Contact, Point3, Vector3};
    let weight = 60.0 * 9.81;
    let mut contacts = vec![
        Contact::flat_rectangle("left_foot", Point3::new(0.0, 0.1, 0.0), 0.24, 0.14, 0.7),
        Contact::flat_rectangle("right_foot", Point3::new(0.05, -0.1, 0.0), 0.24, 0.14, 0.7),
        Contact::flat_rectangle("left_hand", Point3::new(0.35, 0.4, 1.0), 0.08, 0.06, 0.6),
        Contact::flat_rectangle("right_hand", Point3::new(0.35, -0.4, 1.0), 0.08, 0.06, 0.6),
    ];
    for (c, n) in contacts[2..]
        .iter_mut()
        .zip([Vector3::new(-0.3, -1.0, 0.2), Vector3::new(-0.3, 1.0, 0.2)])
    {
        c.normals = vec![n.normalize(); 4];
    }
    for c in &mut contacts {
        c.max_force = Some(0.8 * weight);
        c.max_torque = Some(Vector3::new(30.0, 30.0, 10.0));
    }
    geom::Stance {
        name: "limited_four_contacts".into(),
        mass: 60.0,
        gravity: 9.81,
        contacts,
        com_bounds: vec![],
    }
}

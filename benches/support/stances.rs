//! Stances the benches and examples share beside the ones in assets/stances.

/// Every stance in assets/stances, [`limited_four_contacts`] and the two limited variants of
/// the ramp ([`limited_three_contacts`]), keeping only the names that contain the program's
/// first argument when it has one (the examples' filter).
#[allow(dead_code)] // the examples' (the polygon bench names its stances)
pub fn shipped_and_limited() -> Vec<geom::Stance> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/stances");
    let paths = files::stance_files(std::path::Path::new(dir)).expect("assets/stances");
    let mut stances: Vec<geom::Stance> = paths
        .iter()
        .map(|p| files::read_stance(p).expect("valid asset"))
        .collect();
    stances.push(limited_four_contacts());
    if let Some(ramp) = stances.iter().find(|s| s.name == "three_contacts_ramp") {
        stances.extend(limited_three_contacts(ramp));
    }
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

/// Two force-limited variants of the three-contact ramp stance:
/// - `ramp_limited`: every contact's force limited to 0.7 m g and its torque to (20, 20, 5) N m;
/// - `ramp_bilateral_hand`: the hand grips its block (its 4 points again 3 cm higher, normals
///   down), with its force limited to 0.5 m g and its torque to (10, 10, 5) N m (without
///   limits a grip holds any CoM: the region is unbounded).
#[allow(dead_code)]
pub fn limited_three_contacts(ramp: &geom::Stance) -> Vec<geom::Stance> {
    use geom::{Point3, Vector3};
    let weight = ramp.weight();
    let mut limited = ramp.clone();
    limited.name = "ramp_limited".into();
    for c in &mut limited.contacts {
        c.max_force = Some(0.7 * weight);
        c.max_torque = Some(Vector3::new(20.0, 20.0, 5.0));
    }
    let mut grip = ramp.clone();
    grip.name = "ramp_bilateral_hand".into();
    let hand = grip.contacts.last_mut().expect("three contacts");
    let below = hand.points.clone();
    hand.points
        .extend(below.iter().map(|p| Point3::new(p.x, p.y, p.z + 0.03)));
    hand.normals = (0..hand.points.len())
        .map(|i| {
            if i < below.len() {
                Vector3::z()
            } else {
                -Vector3::z()
            }
        })
        .collect();
    hand.max_force = Some(0.5 * weight);
    hand.max_torque = Some(Vector3::new(10.0, 10.0, 5.0));
    vec![limited, grip]
}

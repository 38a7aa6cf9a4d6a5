//! The public contract of `polygon::compute`: closed forms, degenerate regions, outcomes that are
//! answers (no equilibrium, unbounded), and properties over random stances.

use geom::{ComBound, Contact, ConvexPolygon, Point2, Point3, Stance, Vector3};
use polygon::{compute, force_limited, PolygonError, Settings, SolverFailure, StabilityPolygon};
use proptest::prelude::*;

fn poly(stance: &Stance) -> StabilityPolygon {
    compute(stance, &Settings::default())
        .expect("no error")
        .expect("equilibrium")
}

fn point_contact(name: &str, p: [f64; 3], n: [f64; 3], mu: f64) -> Contact {
    Contact {
        name: name.into(),
        friction: mu,
        points: vec![Point3::from(p)],
        normals: vec![Vector3::from(n)],
        max_force: None,
        max_torque: None,
        torque_point: None,
    }
}

fn stance_of(contacts: Vec<Contact>) -> Stance {
    Stance {
        name: "test".into(),
        mass: 50.0,
        gravity: 9.81,
        contacts,
        com_bounds: vec![],
    }
}

/// Closed form: level coplanar contacts give the convex hull of the contact points, whatever μ.
#[test]
fn level_feet_give_the_hull_of_the_sole_corners() {
    for (sep, mu) in [(0.2, 0.7), (0.35, 0.3), (0.0, 1.2)] {
        let mut stance = Stance::flat_feet(sep, 0.24, 0.14, mu);
        // Turn the right foot by 30 degrees so the hull is not a rectangle.
        let c = stance.contacts[1].centroid();
        let (s, co) = (30f64.to_radians().sin(), 30f64.to_radians().cos());
        for p in &mut stance.contacts[1].points {
            let d = *p - c;
            *p = c + Vector3::new(co * d.x - s * d.y, s * d.x + co * d.y, 0.0);
        }
        let corners: Vec<Point2<f64>> = stance
            .contacts
            .iter()
            .flat_map(|c| c.points.iter().map(|p| Point2::new(p.x, p.y)))
            .collect();
        let hull = ConvexPolygon::hull(&corners).unwrap();
        let result = poly(&stance);
        let inner = result.inner().unwrap();
        assert!(
            inner.hausdorff(&hull) < 1e-6,
            "sep {sep}: {}",
            inner.hausdorff(&hull)
        );
        assert!((result.area - hull.area()).abs() < 1e-6);
        assert!(result.converged);
    }
}

#[test]
fn one_point_contact_is_a_point_region() {
    let s = stance_of(vec![point_contact(
        "tip",
        [0.3, -0.2, 0.1],
        [0.0, 0.0, 1.0],
        0.5,
    )]);
    let r = poly(&s);
    assert_eq!(r.vertices.len(), 1, "{:?}", r.vertices);
    assert!((r.vertices[0] - Point2::new(0.3, -0.2)).norm() < 1e-6);
    assert_eq!(r.area, 0.0);
    assert!(r.outer_area < 1e-9);
    assert!(r.inner().is_err());
}

#[test]
fn two_point_contacts_give_a_segment() {
    let s = stance_of(vec![
        point_contact("a", [0.0, 0.0, 0.0], [0.0, 0.0, 1.0], 0.5),
        point_contact("b", [0.4, 0.3, 0.0], [0.0, 0.0, 1.0], 0.5),
    ]);
    let r = poly(&s);
    assert_eq!(r.vertices.len(), 2, "{:?}", r.vertices);
    assert_eq!(r.area, 0.0);
    let len = (r.vertices[0] - r.vertices[1]).norm();
    assert!((len - 0.5).abs() < 1e-6);
}

#[test]
fn no_equilibrium_is_none() {
    // A hand pressing up on a ceiling cannot hold the robot up.
    let s = stance_of(vec![point_contact(
        "ceiling",
        [0.0, 0.0, 2.0],
        [0.0, 0.0, -1.0],
        0.5,
    )]);
    assert_eq!(compute(&s, &Settings::default()), Ok(None));
    // Nor can frictionless walls.
    let s = stance_of(vec![
        point_contact("wall_left", [0.0, 0.5, 1.0], [0.0, -1.0, 0.0], 0.0),
        point_contact("wall_right", [0.0, -0.5, 1.0], [0.0, 1.0, 0.0], 0.0),
    ]);
    assert_eq!(compute(&s, &Settings::default()), Ok(None));
}

fn rail_gripper() -> Contact {
    // Four points around a rail along x at height 1 m, normals radially outward: bilateral.
    let mut points = vec![];
    let mut normals = vec![];
    for x in [-0.03, 0.03] {
        for k in 0..4 {
            let a = std::f64::consts::FRAC_PI_4 + f64::from(k) * std::f64::consts::FRAC_PI_2;
            points.push(Point3::new(x, 0.02 * a.cos(), 1.0 + 0.02 * a.sin()));
            normals.push(Vector3::new(0.0, a.cos(), a.sin()));
        }
    }
    Contact {
        name: "gripper".into(),
        friction: 0.5,
        points,
        normals,
        max_force: None,
        max_torque: None,
        torque_point: None,
    }
}

#[test]
fn unbounded_region_says_which_direction_and_bounds_fix_it() {
    let foot = Contact::flat_rectangle("foot", Point3::new(0.0, -0.5, 0.0), 0.2, 0.1, 0.7);
    let mut s = stance_of(vec![foot, rail_gripper()]);
    match compute(&s, &Settings::default()) {
        Err(PolygonError::Unbounded { direction }) => {
            assert!((direction[0].hypot(direction[1]) - 1.0).abs() < 1e-12);
            let msg = PolygonError::Unbounded { direction }.to_string();
            assert!(msg.contains("com_bounds"), "{msg}");
        }
        other => panic!("expected unbounded, got {other:?}"),
    }
    s.com_bounds.push(ComBound::Circle {
        center: Point2::new(0.0, 0.0),
        radius: 0.8,
    });
    let r = poly(&s);
    // The bound cuts the region: the boundary reaches the circle.
    let far = r
        .vertices
        .iter()
        .map(|v| v.coords.norm())
        .fold(0.0, f64::max);
    assert!(far > 0.79 && far < 0.8 + 1e-6, "{far}");
    // A force limit alone does not bound it: opposite points of the gripper still make any couple.
    s.com_bounds.clear();
    s.contacts[1].max_force = Some(0.5 * s.weight());
    assert!(matches!(
        compute(&s, &Settings::default()),
        Err(PolygonError::Unbounded { .. })
    ));
    // Force and torque limits together do.
    s.contacts[1].max_torque = Some(Vector3::new(5.0, 5.0, 5.0));
    let limited = poly(&s);
    assert!(limited.area > 0.0);
}

#[test]
fn solver_stopping_short_is_reported_with_direction() {
    let s = Stance::flat_feet(0.2, 0.24, 0.14, 0.7);
    let mut settings = Settings {
        solver: polygon::SupportSolver::Clarabel,
        ..Settings::default()
    };
    settings.tolerances.max_solver_iterations = 1;
    match compute(&s, &settings) {
        Err(PolygonError::Solver {
            direction, status, ..
        }) => {
            assert_eq!(status, SolverFailure::MaxIterations);
            assert_eq!(direction, [1.0, 0.0]);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let mut s = Stance::flat_feet(0.2, 0.24, 0.14, 0.7);
    s.contacts[0].normals[1] = Vector3::new(f64::NAN, 0.0, 1.0);
    assert!(matches!(
        compute(&s, &Settings::default()),
        Err(PolygonError::Stance(_))
    ));
    let s = Stance::flat_feet(0.2, 0.24, 0.14, 0.7);
    let bad = Settings {
        precision: -1.0,
        ..Default::default()
    };
    assert!(matches!(
        compute(&s, &bad),
        Err(PolygonError::BadSetting {
            field: "precision",
            ..
        })
    ));
    // Finer than the solvers resolve: refused with the smallest accepted value.
    let fine = Settings {
        precision: 1e-9,
        ..Default::default()
    };
    let e = compute(&s, &fine).unwrap_err();
    assert!(
        matches!(e, PolygonError::BelowResolution { field: "precision", min, .. } if min == polygon::MIN_PRECISION),
        "{e}"
    );
    assert!(e.to_string().contains("smallest accepted is 1e-6"), "{e}");
    let fine = Settings {
        distance_tolerance: Some(1e-9),
        ..Default::default()
    };
    assert!(matches!(
        compute(&s, &fine),
        Err(PolygonError::BelowResolution {
            field: "distance_tolerance",
            ..
        })
    ));
    assert!(matches!(
        force_limited(&s, 5, &[0.5], &Settings::default()),
        Err(PolygonError::NoSuchContact { .. })
    ));
    assert!(matches!(
        force_limited(&s, 0, &[f64::NAN], &Settings::default()),
        Err(PolygonError::BadSetting { .. })
    ));
}

#[test]
fn torque_limit_shrinks_a_foot_to_its_centre_line() {
    // One foot alone; with a zero torque limit about x and y the CoP is pinned to the torque point.
    let mut foot = Contact::flat_rectangle("foot", Point3::new(0.1, 0.2, 0.0), 0.24, 0.14, 0.7);
    let s = stance_of(vec![foot.clone()]);
    assert!((poly(&s).area - 0.24 * 0.14).abs() < 1e-6);
    foot.max_torque = Some(Vector3::new(0.0, 1e3, 1e3));
    let r = poly(&stance_of(vec![foot.clone()]));
    // |tau_x| = 0 pins y; x still spans the foot.
    assert!(r.area < 1e-6, "{}", r.area);
    let xs: Vec<f64> = r.vertices.iter().map(|v| v.x).collect();
    let span = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        - xs.iter().copied().fold(f64::INFINITY, f64::min);
    assert!((span - 0.24).abs() < 1e-5, "{span}");
    assert!(r.vertices.iter().all(|v| (v.y - 0.2).abs() < 1e-6));
    // A torque limit of m g * 0.05 about y: the CoP stays within 5 cm of the centre in x.
    let w = 50.0 * 9.81;
    foot.max_torque = Some(Vector3::new(1e3, 0.05 * w, 1e3));
    let r = poly(&stance_of(vec![foot]));
    assert!((r.area - 0.10 * 0.14).abs() < 1e-6, "{}", r.area);
}

#[test]
fn force_limits_shrink_monotonically_and_gamma_zero_drops_the_contact() {
    let foot_r = Contact::flat_rectangle("right", Point3::new(0.0, -0.1, 0.0), 0.24, 0.14, 0.7);
    let foot_l = Contact::flat_rectangle("left", Point3::new(0.3, 0.1, 0.15), 0.24, 0.14, 0.7);
    let s = stance_of(vec![foot_r, foot_l]);
    let gammas = [0.0, 0.25, 0.5, 0.75, 1.0];
    let polys = force_limited(&s, 1, &gammas, &Settings::default()).unwrap();
    let areas: Vec<f64> = polys.iter().map(|p| p.as_ref().unwrap().area).collect();
    for w in areas.windows(2) {
        assert!(w[0] <= w[1] + 1e-6, "{areas:?}");
    }
    let alone = poly(&s.without_contact(1));
    assert!((areas[0] - alone.area).abs() < 1e-6);
    // gamma = 1: the limit m g never binds for level feet.
    assert!((areas[4] - poly(&s).area).abs() < 1e-4, "{areas:?}");
}

/// A random stance of 2 or 3 rectangular contacts with tilted normals, bounded by a CoM circle.
fn random_stance() -> impl Strategy<Value = Stance> {
    let contact = (
        -0.5f64..0.5,
        -0.5f64..0.5,
        0.0f64..0.6,
        -0.4f64..0.4,
        -0.4f64..0.4,
        0.3f64..1.0,
    );
    (proptest::collection::vec(contact, 2..4), 20.0f64..90.0).prop_map(|(cs, mass)| {
        let contacts = cs
            .iter()
            .enumerate()
            .map(|(i, &(x, y, z, tx, ty, mu))| {
                let mut c =
                    Contact::flat_rectangle(&format!("c{i}"), Point3::new(x, y, z), 0.2, 0.1, mu);
                let n = Vector3::new(tx, ty, 1.0).normalize();
                c.normals = vec![n; 4];
                c
            })
            .collect();
        Stance {
            name: "random".into(),
            mass,
            gravity: 9.81,
            contacts,
            com_bounds: vec![ComBound::Circle {
                center: Point2::origin(),
                radius: 1.5,
            }],
        }
    })
}

fn outer_contains(r: &StabilityPolygon, p: &Point2<f64>, tol: f64) -> bool {
    match r.outer() {
        Ok(o) => o.signed_distance(p) > -tol,
        Err(_) => r.outer_vertices.iter().any(|v| (v - p).norm() < tol),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn output_is_ccw_convex_and_inner_within_outer(stance in random_stance()) {
        let Ok(Some(r)) = compute(&stance, &Settings::default()) else { return Ok(()) };
        if r.vertices.len() >= 3 {
            let inner = r.inner();
            prop_assert!(inner.is_ok(), "{:?}", inner);
            prop_assert!((inner.unwrap().area() - r.area).abs() < 1e-12);
        }
        prop_assert!(r.outer_area >= r.area);
        prop_assert!(!r.converged || r.outer_area - r.area < 1e-3 + 1e-9);
        for v in &r.vertices {
            prop_assert!(outer_contains(&r, v, 1e-6));
        }
        // Every support point is an extreme point: no other support point is farther along its direction.
        for s in &r.supports {
            for t in &r.supports {
                prop_assert!(s.direction.dot(&(t.point - s.point)) < 1e-6);
            }
        }
    }

    #[test]
    fn translated_stance_gives_translated_polygon(stance in random_stance(), dx in -3.0f64..3.0, dy in -3.0f64..3.0, dz in -1.0f64..1.0) {
        let Ok(Some(a)) = compute(&stance, &Settings::default()) else { return Ok(()) };
        let moved = stance.translated(&Vector3::new(dx, dy, dz));
        let b = compute(&moved, &Settings::default()).unwrap().unwrap();
        // Both runs bracket the same (moved) region: each inner lies in the other's outer, and the
        // areas agree to the precision (the sampled directions may differ by round-off).
        let off = geom::Vector2::new(dx, dy);
        for v in &a.vertices {
            prop_assert!(outer_contains(&b, &(v + off), 1e-6));
        }
        for v in &b.vertices {
            prop_assert!(outer_contains(&a, &(v - off), 1e-6));
        }
        prop_assert!((a.area - b.area).abs() < 1e-3, "{} {}", a.area, b.area);
    }

    #[test]
    fn mass_does_not_matter_without_force_limits(stance in random_stance(), scale in 0.1f64..10.0) {
        let Ok(Some(a)) = compute(&stance, &Settings::default()) else { return Ok(()) };
        let mut heavy = stance.clone();
        heavy.mass *= scale;
        heavy.gravity = 3.7;
        let b = compute(&heavy, &Settings::default()).unwrap().unwrap();
        for v in &a.vertices {
            prop_assert!(outer_contains(&b, v, 1e-6));
        }
        for v in &b.vertices {
            prop_assert!(outer_contains(&a, v, 1e-6));
        }
        prop_assert!((a.area - b.area).abs() < 1e-3);
    }

    #[test]
    fn higher_friction_never_shrinks_the_polygon(stance in random_stance(), factor in 1.05f64..3.0) {
        let Ok(Some(a)) = compute(&stance, &Settings::default()) else { return Ok(()) };
        let mut grippy = stance.clone();
        for c in &mut grippy.contacts {
            c.friction *= factor;
        }
        let b = compute(&grippy, &Settings::default()).unwrap().unwrap();
        // The low-friction region (its inner approximation) lies inside the high-friction one
        // (its outer approximation), and the areas are ordered up to the precision.
        for v in &a.vertices {
            prop_assert!(outer_contains(&b, v, 1e-6));
        }
        prop_assert!(a.area <= b.outer_area + 1e-6);
    }
}

/// Random stances with one tight limb-length circle per contact, so that arcs and force-limited
/// edges share the boundary.
fn circled_stance() -> impl Strategy<Value = Stance> {
    (
        random_stance(),
        proptest::collection::vec(0.35f64..0.9, 3),
        -0.2f64..0.2,
    )
        .prop_map(|(mut s, radii, shift)| {
            s.com_bounds = s
                .contacts
                .iter()
                .zip(&radii)
                .map(|(c, &radius)| {
                    let p = c.centroid();
                    ComBound::Circle {
                        center: Point2::new(p.x + shift, p.y - shift),
                        radius,
                    }
                })
                .collect();
            s
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn circles_in_closed_form_bracket_the_same_region_as_circle_cones(stance in circled_stance()) {
        let cones = Settings { circles_in_closed_form: false, ..Settings::default() };
        let a = compute(&stance, &Settings::default());
        let b = compute(&stance, &cones);
        match (&a, &b) {
            (Ok(Some(a)), Ok(Some(b))) => {
                prop_assert!(a.converged && b.converged);
                for v in &a.vertices {
                    prop_assert!(outer_contains(b, v, 1e-6), "closed-form inner vertex {v} outside the cones' outer");
                    for bound in &stance.com_bounds {
                        if let ComBound::Circle { center, radius } = bound {
                            // 10 nm: round-off at arc corners and, where the closed form falls
                            // back to circle cones, the SOCP's feasibility tolerance (a random
                            // case once gave 2 nm against the earlier 1 nm bound).
                            prop_assert!((v - center).norm() <= radius + 1e-8, "inner vertex {v} is {} m outside a disc", (v - center).norm() - radius);
                        }
                    }
                }
                for v in &b.vertices {
                    prop_assert!(outer_contains(a, v, 1e-6), "cones' inner vertex {v} outside the closed-form outer");
                }
                prop_assert!((a.area - b.area).abs() < 1e-3, "{} {}", a.area, b.area);
                prop_assert!(a.outer_area - a.area < 1e-3 && a.max_gap_distance <= Settings::default().effective_distance_tolerance());
            }
            // Both find no equilibrium, or the region is a point or a segment for both.
            (Ok(None), Ok(None)) => {}
            (Ok(Some(a)), Ok(None)) | (Ok(None), Ok(Some(a))) => prop_assert!(a.area < 1e-6, "one route found area {}", a.area),
            _ => prop_assert!(false, "{a:?} vs {b:?}"),
        }
    }
}

#[test]
fn disjoint_circles_have_no_equilibrium_and_a_circle_inside_the_support_is_the_disc() {
    let feet = Stance::flat_feet(0.3, 0.8, 0.4, 0.7);
    let mut s = feet.clone();
    s.com_bounds = vec![
        ComBound::Circle {
            center: Point2::new(-1.0, 0.0),
            radius: 0.4,
        },
        ComBound::Circle {
            center: Point2::new(1.0, 0.0),
            radius: 0.4,
        },
    ];
    assert!(compute(&s, &Settings::default()).unwrap().is_none());
    // A small disc well inside the feet's hull: the region is the disc.
    s.com_bounds = vec![ComBound::Circle {
        center: Point2::new(0.05, 0.0),
        radius: 0.15,
    }];
    let r = poly(&s);
    let disc = std::f64::consts::PI * 0.15 * 0.15;
    assert!(
        r.area < disc && disc < r.outer_area && r.outer_area - r.area < 1e-3,
        "{} {disc} {}",
        r.area,
        r.outer_area
    );
    // The feet's box is found at its corners; no gap beyond them can meet the disc.
    assert!(r.solves <= 8, "{}", r.solves);
}

/// A circular CoM bound with a precision no sampling can reach in one step: the arcs stop at
/// their sample bound and the answer says it did not converge (it never samples without end).
#[test]
fn an_unreachable_precision_with_circles_ends_unconverged() {
    let mut s = Stance::flat_feet(0.2, 0.24, 0.14, 0.7);
    // One foot 1 cm up, so that the region needs the SOCPs (on one plane it is exact at once).
    for p in &mut s.contacts[0].points {
        p.z += 0.01;
    }
    s.com_bounds.push(ComBound::Circle {
        center: Point2::new(0.05, 0.0),
        radius: 0.12,
    });
    let settings = Settings {
        precision: polygon::MIN_PRECISION,
        max_iterations: 1,
        ..Default::default()
    };
    let p = compute(&s, &settings).unwrap().expect("balanced");
    assert!(!p.converged);
    // At most 1024 chords per circle, plus the polygon's own vertices (a morph takes 2000).
    assert!(p.vertices.len() <= 1024 + 8, "{}", p.vertices.len());
    assert!(p.area > 0.0 && p.outer_area >= p.area);
}

/// A random stance on one horizontal plane that the closed form takes: 1 to 4 contacts of 1 to 5
/// points at height `h`, μ in [0, 1.5], normals vertical or (with friction) tilted by up to 90% of
/// what keeps +z in the cone and the cone above the plane, and sometimes a CoM box.
fn one_plane_stance() -> impl Strategy<Value = Stance> {
    let point = (
        -0.6f64..0.6,
        -0.6f64..0.6,
        0.0f64..1.0,
        0.0f64..std::f64::consts::TAU,
    );
    let contact = (
        prop::collection::vec(point, 1..=5),
        prop_oneof![Just(0.0), 0.05f64..1.5],
    );
    (
        prop::collection::vec(contact, 1..=4),
        -0.5f64..0.5,
        prop::option::of((-0.3f64..0.3, -0.3f64..0.3, 0.05f64..0.5, 0.05f64..0.5)),
    )
        .prop_map(|(contacts, h, bound)| {
            let contacts = contacts
                .into_iter()
                .enumerate()
                .map(|(i, (points, mu))| {
                    // The largest tilt θ with tan θ ≤ μ and tan θ ≤ 1/μ.
                    let max_tilt = mu.min(1.0 / mu.max(1e-12)).atan();
                    Contact {
                        name: format!("c{i}"),
                        friction: mu,
                        points: points.iter().map(|p| Point3::new(p.0, p.1, h)).collect(),
                        normals: points
                            .iter()
                            .map(|p| {
                                let tilt = 0.9 * max_tilt * p.2;
                                Vector3::new(
                                    tilt.sin() * p.3.cos(),
                                    tilt.sin() * p.3.sin(),
                                    tilt.cos(),
                                )
                            })
                            .collect(),
                        max_force: None,
                        max_torque: None,
                        torque_point: None,
                    }
                })
                .collect();
            let mut stance = stance_of(contacts);
            if let Some((x, y, hx, hy)) = bound {
                stance.com_bounds.push(ComBound::Box {
                    center: Point2::new(x, y),
                    half_extents: geom::Vector2::new(hx, hy),
                });
            }
            stance
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// The closed form on one plane (`flat.rs`) against Clarabel on the SOCP: the same support
    /// value to 1e-7 m in 16 directions, and no equilibrium for both or neither.
    #[test]
    fn the_closed_form_on_one_plane_gives_clarabels_support_values(stance in one_plane_stance()) {
        let clarabel = Settings { solver: polygon::SupportSolver::Clarabel, ..Settings::default() };
        let mut exact = polygon::SupportProblem::new(&stance, &Settings::default()).unwrap();
        let mut reference = polygon::SupportProblem::new(&stance, &clarabel).unwrap();
        for k in 0..16 {
            let a = 0.1 + f64::from(k) * std::f64::consts::TAU / 16.0;
            let d = geom::Vector2::new(a.cos(), a.sin());
            let (p, q) = (exact.support(d).unwrap(), reference.support(d).unwrap());
            match (p, q) {
                (Some(p), Some(q)) => prop_assert!(
                    (d.dot(&p.coords) - d.dot(&q.coords)).abs() < 1e-7,
                    "direction {a}: closed form {p}, Clarabel {q}"
                ),
                (None, None) => {}
                _ => prop_assert!(false, "direction {a}: closed form {p:?}, Clarabel {q:?}"),
            }
        }
        prop_assert_eq!(exact.closed_form_solves(), 16);
        prop_assert_eq!(reference.closed_form_solves(), 0);
    }
}

#[test]
fn an_unbounded_step_budget_runs_to_the_precision() {
    // `max_iterations` at its largest: the polygon keeps every answer it makes as a Newton
    // start, so the budget sizes nothing up front, and the run stops at the precision.
    let mut s = Stance::flat_feet(0.2, 0.24, 0.14, 0.7);
    for p in &mut s.contacts[0].points {
        p.z += 0.01;
    }
    s.contacts[1].max_force = Some(0.7 * s.weight());
    s.contacts[1].max_torque = Some(Vector3::new(20.0, 20.0, 5.0));
    let settings = Settings {
        max_iterations: usize::MAX,
        ..Default::default()
    };
    let p = compute(&s, &settings).unwrap().expect("balanced");
    assert!(p.converged);
    assert!(p.outer_area - p.area < settings.precision);
    let bounded = compute(&s, &Settings::default())
        .unwrap()
        .expect("balanced");
    assert_eq!(p.solves, bounded.solves);
}

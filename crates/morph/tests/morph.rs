//! The public contract of `morph`: Algorithm 1's endpoints and optimality, convexity along the
//! way, continuity of the area, edge kinematics against central finite differences, bad input.

use geom::{ConvexPolygon, Point2, Vector2};
use morph::{EdgeKinematics, Frame, KappaProfile, Morph, MorphError};
use proptest::prelude::*;

fn poly(pts: &[(f64, f64)]) -> ConvexPolygon {
    ConvexPolygon::hull(
        &pts.iter()
            .map(|&(x, y)| Point2::new(x, y))
            .collect::<Vec<_>>(),
    )
    .unwrap()
}

/// A regular-ish convex polygon of `n` vertices: points on an ellipse at jittered angles.
fn ellipse(n: usize, rx: f64, ry: f64, cx: f64, cy: f64, phase: f64) -> ConvexPolygon {
    #[allow(clippy::cast_precision_loss)]
    let pts: Vec<Point2<f64>> = (0..n)
        .map(|i| {
            let a = phase
                + std::f64::consts::TAU * (i as f64 + 0.3 * ((i * 7 % 5) as f64 / 5.0)) / n as f64;
            Point2::new(cx + rx * a.cos(), cy + ry * a.sin())
        })
        .collect();
    ConvexPolygon::hull(&pts).unwrap()
}

fn same_point_set(a: &ConvexPolygon, b: &ConvexPolygon, tol: f64) -> bool {
    a.len() == b.len()
        && a.vertices()
            .iter()
            .all(|p| b.vertices().iter().any(|q| (p - q).norm() < tol))
}

/// Brute-force assignment optimum: every injective map from target vertices to start points.
fn brute_force(costs: &[Vec<f64>]) -> f64 {
    fn rec(costs: &[Vec<f64>], row: usize, used: &mut Vec<bool>) -> f64 {
        if row == costs.len() {
            return 0.0;
        }
        let mut best = f64::INFINITY;
        for j in 0..costs[row].len() {
            if !used[j] {
                used[j] = true;
                best = best.min(costs[row][j] + rec(costs, row + 1, used));
                used[j] = false;
            }
        }
        best
    }
    rec(costs, 0, &mut vec![false; costs[0].len()])
}

#[test]
fn endpoints_are_the_two_polygons() {
    for (s, t) in [
        (
            ellipse(25, 0.3, 0.2, 0.0, 0.0, 0.1),
            ellipse(50, 0.35, 0.25, 0.05, 0.0, 0.0),
        ),
        (
            ellipse(50, 0.3, 0.2, 0.0, 0.0, 0.1),
            ellipse(6, 0.1, 0.1, 0.1, 0.05, 0.0),
        ),
        (
            ellipse(8, 0.3, 0.2, 0.0, 0.0, 0.1),
            ellipse(8, 0.2, 0.3, 0.2, 0.0, 0.5),
        ),
    ] {
        let m = Morph::between(&s, &t).unwrap();
        assert!(m.len() >= t.len());
        assert!(same_point_set(&m.at(0.0).unwrap(), &s, 1e-12));
        assert!(same_point_set(&m.at(1.0).unwrap(), &t, 1e-12));
        // Every target vertex is matched exactly once.
        let mut hit = vec![0; t.len()];
        for (_, j) in m.pairs() {
            hit[j] += 1;
        }
        assert!(hit.iter().all(|&h| h == 1));
    }
}

#[test]
fn unmatched_points_go_to_their_projection_on_the_target() {
    let s = ellipse(12, 0.4, 0.3, 0.0, 0.0, 0.0);
    let t = poly(&[(-0.1, -0.1), (0.1, -0.1), (0.0, 0.1)]);
    let m = Morph::between(&s, &t).unwrap();
    let matched: Vec<usize> = m.pairs().iter().map(|p| p.0).collect();
    for k in 0..m.len() {
        if !matched.contains(&k) {
            let (proj, _) = t.closest_boundary_point(&m.start_points()[k]);
            assert!((proj - m.target_points()[k]).norm() < 1e-12);
        }
    }
}

#[test]
fn cost_is_the_assignment_optimum_against_brute_force() {
    for (ns, nt, seed) in [
        (3, 3, 0.0),
        (4, 3, 0.3),
        (3, 5, 0.7),
        (5, 7, 1.1),
        (7, 7, 2.0),
        (6, 4, 0.9),
    ] {
        let s = ellipse(ns, 0.3, 0.2, 0.0, 0.0, seed);
        let t = ellipse(nt, 0.25, 0.3, 0.05, -0.02, seed * 1.7 + 0.2);
        let m = Morph::between(&s, &t).unwrap();
        let costs: Vec<Vec<f64>> = t
            .vertices()
            .iter()
            .map(|tv| m.start_points().iter().map(|sp| (tv - sp).norm()).collect())
            .collect();
        let best = brute_force(&costs);
        assert!(
            (m.cost() - best).abs() < 1e-12,
            "{ns}x{nt}: {} vs {best}",
            m.cost()
        );
    }
}

#[test]
fn bad_input_is_a_clear_error() {
    let ok = [
        Point2::new(0.0, 0.0),
        Point2::new(1.0, 0.0),
        Point2::new(0.0, 1.0),
    ];
    let cw = [
        Point2::new(0.0, 0.0),
        Point2::new(0.0, 1.0),
        Point2::new(1.0, 0.0),
    ];
    let e = Morph::between_vertices(&cw, &ok).unwrap_err();
    assert!(
        matches!(e, MorphError::Polygon { which: "start", .. }),
        "{e}"
    );
    let nan = [
        Point2::new(0.0, 0.0),
        Point2::new(f64::NAN, 0.0),
        Point2::new(0.0, 1.0),
    ];
    assert!(matches!(
        Morph::between_vertices(&ok, &nan),
        Err(MorphError::Polygon {
            which: "target",
            ..
        })
    ));
    assert!(Morph::between_vertices(&ok, &ok[..2]).is_err());
    let square = [
        Point2::new(0.0, 0.0),
        Point2::new(1.0, 0.0),
        Point2::new(1.0, 1.0),
        Point2::new(0.0, 1.0),
    ];
    let concave = [
        Point2::new(0.0, 0.0),
        Point2::new(1.0, 0.0),
        Point2::new(0.5, 0.2),
        Point2::new(0.5, 1.0),
    ];
    assert!(Morph::between_vertices(&concave, &square).is_err());
    let m = Morph::between_vertices(&square, &ok).unwrap();
    assert!(matches!(m.at(1.5), Err(MorphError::BadKappa { .. })));
    assert!(matches!(m.at(f64::NAN), Err(MorphError::BadKappa { .. })));
    let mut f = Frame::new(&m);
    assert!(m
        .evaluate(0.5, f64::INFINITY, 0.0, &Point2::origin(), &mut f)
        .is_err());
    assert!(m
        .evaluate(0.5, 0.0, 0.0, &Point2::new(f64::NAN, 0.0), &mut f)
        .is_err());
    // Finite but absurd rates: the second derivatives overflow, an error and not a NaN.
    for (kd, kdd) in [(1e308, 0.0), (1e160, 1e160)] {
        let e = m
            .evaluate(0.5, kd, kdd, &Point2::new(0.5, 0.4), &mut f)
            .unwrap_err();
        assert!(matches!(e, MorphError::NotFinite { .. }), "{kd} {kdd}: {e}");
        assert!(f.edges.is_empty());
    }
    m.evaluate(0.5, 1e3, 1e6, &Point2::new(0.5, 0.4), &mut f)
        .unwrap();
}

/// κ(t) = 0.3 + 0.25 t + 0.1 t² around t = 0.6: κ̇ and κ̈ both non-zero.
fn kappa_of(t: f64) -> [f64; 3] {
    [0.3 + 0.25 * t + 0.1 * t * t, 0.25 + 0.2 * t, 0.2]
}

fn frame_at(m: &Morph, t: f64, c: &Point2<f64>) -> Frame {
    let k = kappa_of(t);
    let mut f = Frame::new(m);
    m.evaluate(k[0], k[1], k[2], c, &mut f).unwrap();
    f
}

fn find(f: &Frame, e: &EdgeKinematics) -> Option<EdgeKinematics> {
    f.edges
        .iter()
        .copied()
        .find(|x| x.start_index == e.start_index && x.end_index == e.end_index)
}

/// Central differences of every quantity: first derivatives within ~h², second within ~h.
fn check_fd(m: &Morph, c: &Point2<f64>) -> usize {
    let (t, h) = (0.6, 1e-4);
    let (f0, fp, fm) = (
        frame_at(m, t, c),
        frame_at(m, t + h, c),
        frame_at(m, t - h, c),
    );
    let mut checked = 0;
    for e in &f0.edges {
        let (Some(p), Some(q)) = (find(&fp, e), find(&fm, e)) else {
            continue;
        };
        let vec_fd = |get: fn(&EdgeKinematics) -> [Vector2<f64>; 3], what: &str| {
            let (a, b, z) = (get(&p), get(&q), get(e));
            let d1 = (a[0] - b[0]) / (2.0 * h);
            let d2 = (a[0] - 2.0 * z[0] + b[0]) / (h * h);
            assert!((d1 - z[1]).norm() < 1e-6, "{what} dot: fd {d1} vs {}", z[1]);
            assert!(
                (d2 - z[2]).norm() < 1e-4 * (1.0 + z[2].norm()),
                "{what} ddot: fd {d2} vs {}",
                z[2]
            );
        };
        vec_fd(|e| e.start, "vertex");
        vec_fd(|e| e.end, "vertex");
        vec_fd(|e| e.normal, "normal");
        vec_fd(|e| e.unit_normal, "unit normal");
        let interior = e.alpha[0] > 1e-3 && e.alpha[0] < 1.0 - 1e-3;
        if interior {
            vec_fd(|e| e.closest, "closest point");
        }
        let sc_fd = |get: fn(&EdgeKinematics) -> [f64; 3], what: &str| {
            let (a, b, z) = (get(&p), get(&q), get(e));
            let d1 = (a[0] - b[0]) / (2.0 * h);
            let d2 = (a[0] - 2.0 * z[0] + b[0]) / (h * h);
            assert!((d1 - z[1]).abs() < 1e-6, "{what} dot: fd {d1} vs {}", z[1]);
            assert!(
                (d2 - z[2]).abs() < 1e-4 * (1.0 + z[2].abs()),
                "{what} ddot: fd {d2} vs {}",
                z[2]
            );
        };
        sc_fd(|e| e.delta, "delta");
        if interior {
            sc_fd(|e| e.alpha, "alpha");
        }
        // The unit normal is unit and points inside (the query point is inside).
        assert!((e.unit_normal[0].norm() - 1.0).abs() < 1e-12);
        checked += 1;
    }
    checked
}

#[test]
fn edge_kinematics_match_central_finite_differences() {
    let cases = [
        (
            ellipse(25, 0.3, 0.2, 0.0, 0.0, 0.1),
            ellipse(50, 0.35, 0.25, 0.05, 0.0, 0.0),
        ),
        (
            ellipse(9, 0.3, 0.2, 0.0, 0.0, 0.1),
            ellipse(4, 0.12, 0.1, 0.05, 0.05, 0.4),
        ),
        (
            poly(&[(-0.2, -0.1), (0.3, -0.15), (0.25, 0.2), (-0.1, 0.25)]),
            ellipse(7, 0.2, 0.15, 0.1, 0.0, 0.0),
        ),
    ];
    for (s, t) in cases {
        let m = Morph::between(&s, &t).unwrap();
        for c in [Point2::new(0.02, 0.01), Point2::new(0.06, -0.03)] {
            assert!(check_fd(&m, &c) >= 3);
        }
    }
}

/// Eq. 8 as printed, (n_cur − n_tar) κ̇, has the wrong sign: the finite difference agrees with
/// (n_tar − n_cur) κ̇ and not with the printed form.
#[test]
fn eq_8_sign_is_n_tar_minus_n_cur() {
    let s = poly(&[(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]);
    let t = poly(&[(0.2, 0.1), (0.6, 0.1), (0.6, 0.4), (0.2, 0.4)]);
    let m = Morph::between(&s, &t).unwrap();
    let f = frame_at(&m, 0.6, &Point2::new(0.4, 0.3));
    let e = f.edges[0];
    let rot = |v: Vector2<f64>| Vector2::new(-v.y, v.x);
    let (k, l) = (e.start_index, e.end_index);
    let n_cur = rot(m.start_points()[l] - m.start_points()[k]);
    let n_tar = rot(m.target_points()[l] - m.target_points()[k]);
    let kd = kappa_of(0.6)[1];
    assert!((e.normal[1] - (n_tar - n_cur) * kd).norm() < 1e-12);
    assert!((e.normal[1] - (n_cur - n_tar) * kd).norm() > 0.1);
}

/// Two start points on one target point: the edge between them shrinks to nothing, its normal
/// keeps its direction (derivatives of the unit normal zero) and stays finite at κ = 1.
#[test]
fn normal_direction_is_constant_when_two_points_share_a_target() {
    let s = poly(&[(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)]);
    let t = poly(&[(-0.1, -0.1), (0.1, -0.1), (0.0, 0.1)]);
    let m = Morph::between(&s, &t).unwrap();
    // Find two consecutive start points with the same target point.
    let n = m.len();
    let k = (0..n)
        .find(|&k| (m.target_points()[k] - m.target_points()[(k + 1) % n]).norm() < 1e-15)
        .expect("a square onto a triangle has a shared target");
    let l = (k + 1) % n;
    let mut frame = Frame::new(&m);
    let mut direction: Option<Vector2<f64>> = None;
    for kappa in [0.0, 0.3, 0.7, 0.99, 0.999_999, 1.0] {
        m.evaluate(kappa, 0.4, 0.1, &Point2::new(0.0, -0.02), &mut frame)
            .unwrap();
        if let Some(e) = frame
            .edges
            .iter()
            .find(|e| e.start_index == k && e.end_index == l)
        {
            let u = e.unit_normal;
            assert!(u[0].iter().all(|x| x.is_finite()));
            assert!(
                u[1].norm() < 1e-9 && u[2].norm() < 1e-9,
                "kappa {kappa}: {u:?}"
            );
            if let Some(d) = direction {
                assert!((u[0] - d).norm() < 1e-9);
            }
            direction = Some(u[0]);
        }
    }
    assert!(direction.is_some());
}

#[test]
fn per_kappa_call_reuses_its_buffers() {
    let m = Morph::between(
        &ellipse(25, 0.3, 0.2, 0.0, 0.0, 0.1),
        &ellipse(50, 0.35, 0.25, 0.05, 0.0, 0.0),
    )
    .unwrap();
    let mut f = Frame::new(&m);
    m.evaluate(0.0, 0.0, 0.0, &Point2::origin(), &mut f)
        .unwrap();
    let caps = (f.points.capacity(), f.hull.capacity(), f.edges.capacity());
    let ptrs = (f.points.as_ptr(), f.hull.as_ptr(), f.edges.as_ptr());
    for i in 0..=100 {
        m.evaluate(f64::from(i) / 100.0, 1.0, 0.0, &Point2::origin(), &mut f)
            .unwrap();
    }
    assert_eq!(
        caps,
        (f.points.capacity(), f.hull.capacity(), f.edges.capacity())
    );
    assert_eq!(ptrs, (f.points.as_ptr(), f.hull.as_ptr(), f.edges.as_ptr()));
}

#[test]
fn profile_drives_the_morph_from_start_to_target() {
    let s = ellipse(10, 0.3, 0.2, 0.0, 0.0, 0.0);
    let t = ellipse(5, 0.1, 0.1, 0.05, 0.0, 0.0);
    let m = Morph::between(&s, &t).unwrap();
    let p = KappaProfile::trapezoidal(30.0, 0.2).unwrap();
    let mut last = f64::INFINITY;
    for i in 0..=300 {
        let k = p.sample(f64::from(i) * 0.1);
        let a = m.area_at(k[0]).unwrap();
        assert!(a <= last + 1e-12, "nested target: the area only shrinks");
        last = a;
    }
    assert!((last - t.area()).abs() < 1e-12);
}

/// A random convex polygon: the hull of random points (with near-collinear and repeated points
/// mixed in), scaled and moved.
fn random_polygon(max_points: usize) -> impl Strategy<Value = ConvexPolygon> {
    (
        proptest::collection::vec((-1.0f64..1.0, -1.0f64..1.0), 3..max_points),
        0.05f64..2.0,
        -1.0f64..1.0,
        -1.0f64..1.0,
        0usize..3,
    )
        .prop_filter_map("degenerate hull", |(raw, scale, dx, dy, extra)| {
            let mut pts: Vec<Point2<f64>> = raw
                .iter()
                .map(|&(x, y)| Point2::new(x * scale + dx, y * scale + dy))
                .collect();
            // Near-collinear points on the first edge, and repeated points.
            for j in 0..extra {
                let (a, b) = (pts[0], pts[1]);
                #[allow(clippy::cast_precision_loss)]
                let f = (j as f64 + 1.0) / 4.0;
                pts.push(Point2::from(
                    a.coords * (1.0 - f) + b.coords * f + Vector2::new(1e-13, -1e-13),
                ));
                pts.push(pts[j]);
            }
            ConvexPolygon::hull(&pts).ok()
        })
}

fn check_morph(s: &ConvexPolygon, t: &ConvexPolygon) -> Result<(), TestCaseError> {
    let m = Morph::between(s, t).unwrap();
    prop_assert!(same_point_set(&m.at(0.0).unwrap(), s, 1e-9));
    prop_assert!(same_point_set(&m.at(1.0).unwrap(), t, 1e-9));
    // Lipschitz bound on the area: each point moves at most D, so the area changes by at most
    // (perimeter bound) * D * dκ, with the perimeter of the hull of both polygons as bound.
    let d_max = (0..m.len())
        .map(|k| (m.target_points()[k] - m.start_points()[k]).norm())
        .fold(0.0, f64::max);
    let both: Vec<Point2<f64>> = s.vertices().iter().chain(t.vertices()).copied().collect();
    let hull = ConvexPolygon::hull(&both).unwrap();
    let perimeter: f64 = hull.edges().map(|e| (e.end - e.start).norm()).sum();
    let steps = 64;
    let mut prev = m.area_at(0.0).unwrap();
    for i in 1..=steps {
        let kappa = f64::from(i) / f64::from(steps);
        let p = m.at(kappa).unwrap();
        // Convex, counter-clockwise, simple.
        prop_assert!(ConvexPolygon::new(p.vertices().to_vec()).is_ok());
        let a = p.area();
        prop_assert!((a - prev).abs() <= 2.0 * perimeter * d_max / f64::from(steps) + 1e-12);
        prev = a;
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1500, ..ProptestConfig::default() })]

    #[test]
    fn random_pairs_morph_convexly_with_exact_endpoints(s in random_polygon(30), t in random_polygon(30)) {
        check_morph(&s, &t)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn nested_pairs_contact_added_and_removed(s in random_polygon(30), grow in 1.05f64..3.0) {
        // Contact added: the start lies inside the target; removed: the reverse.
        let c = s.centroid().coords;
        let big = ConvexPolygon::new(s.vertices().iter().map(|p| Point2::from(c + (p.coords - c) * grow)).collect()).unwrap();
        check_morph(&s, &big)?;
        check_morph(&big, &s)?;
    }

    #[test]
    fn very_different_vertex_counts(n_small in 3usize..6, n_big in 100usize..200, phase in 0.0f64..6.0) {
        let small = ellipse(n_small, 0.2, 0.15, 0.05, 0.02, phase);
        let big = ellipse(n_big, 0.4, 0.3, 0.0, 0.0, 0.3 * phase);
        check_morph(&small, &big)?;
        check_morph(&big, &small)?;
    }
}

#[test]
fn saved_correspondences_give_the_same_morph() {
    let s = ellipse(7, 0.3, 0.2, 0.0, 0.0, 0.1);
    let t = ellipse(11, 0.2, 0.25, 0.05, 0.0, 0.4);
    let m = Morph::between(&s, &t).unwrap();
    let saved = Morph::from_correspondences(
        m.start_points().to_vec(),
        m.target_points().to_vec(),
        &m.pairs(),
        m.cost(),
    )
    .unwrap();
    assert_eq!(saved.pairs(), m.pairs());
    assert_eq!(saved.cost(), m.cost());
    for kappa in [0.0, 0.3, 0.77, 1.0] {
        assert!(same_point_set(
            &saved.at(kappa).unwrap(),
            &m.at(kappa).unwrap(),
            1e-15
        ));
    }
    // Inconsistent lists are errors, not panics.
    let short = m.target_points()[1..].to_vec();
    assert!(matches!(
        Morph::from_correspondences(m.start_points().to_vec(), short, &[], 0.0),
        Err(morph::MorphError::Correspondences(_))
    ));
    let mut nan = m.start_points().to_vec();
    nan[2].y = f64::NAN;
    let e = Morph::from_correspondences(nan, m.target_points().to_vec(), &[], 0.0).unwrap_err();
    assert_eq!(
        e.to_string(),
        "correspondences: start point 2 is not finite"
    );
    let e = Morph::from_correspondences(
        m.start_points().to_vec(),
        m.target_points().to_vec(),
        &[(999, 0)],
        0.0,
    )
    .unwrap_err();
    assert!(e.to_string().contains("(999, 0)"), "{e}");
    // A target vertex beyond the target polygon's.
    let e = Morph::from_correspondences(
        m.start_points().to_vec(),
        m.target_points().to_vec(),
        &[(0, 999)],
        0.0,
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("target vertex 999 out of range"),
        "{e}"
    );
}

//! Accuracy of `polygon::compute` against an independent oracle written here: a dense sweep of
//! 720 directions, each solved by Clarabel at tight tolerance from a second formulation of the
//! support problem (forces in kilonewtons, moments about the world origin, friction cones written as
//! (μ n·f, (I − n nᵀ) f) ∈ SOC(4) without a tangent basis, CoM bounds and limits as written in the
//! stance file's documentation).
//!
//! The sweep's half-planes give an outer polygon O ⊇ true region R. Once the test has checked that
//! the crate's inner polygon I lies in O and the oracle's boundary points lie in the crate's outer
//! polygon O', R ⊆ O ∩ O' and the Hausdorff distance d_H(I, R) = max_{x∈R} d(x, I) is at most the
//! largest distance from a vertex of O ∩ O' to I: a rigorous upper bound, up to the solvers'
//! tolerances. The distance of the oracle's own boundary points to I is reported beside it.

#[path = "../../../tests/support/rng.rs"]
mod rng;
use rng::Rng;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use geom::{ComBound, Contact, ConvexPolygon, Point2, Point3, Stance, Vector2, Vector3};
use polygon::{compute, Settings};

/// Support point of the true region in direction `d`, from the oracle formulation.
fn oracle_support(stance: &Stance, d: &Vector2<f64>) -> Point2<f64> {
    let k: usize = stance.contacts.iter().map(|c| c.points.len()).sum();
    let n = 3 * k + 2;
    let (cx, cy) = (3 * k, 3 * k + 1);
    // Forces in kilonewtons keep the problem well scaled for the tight tolerance.
    let kn = 1e-3;
    let mg = stance.weight() * kn;
    let (mut ri, mut ci, mut vi, mut b, mut cones) = (vec![], vec![], vec![], vec![], vec![]);
    let mut push = |entries: Vec<(usize, f64)>, rhs: f64, b: &mut Vec<f64>| {
        let r = b.len();
        for (c, v) in entries {
            ri.push(r);
            ci.push(c);
            vi.push(v);
        }
        b.push(rhs);
    };
    let points: Vec<(Point3<f64>, Vector3<f64>, f64)> = stance
        .contacts
        .iter()
        .flat_map(|c| {
            c.points
                .iter()
                .zip(&c.normals)
                .map(move |(p, nrm)| (*p, nrm.normalize(), c.friction))
        })
        .collect();
    // Force balance: sum f = m g e_z.
    for a in 0..3 {
        push(
            (0..k).map(|i| (3 * i + a, 1.0)).collect(),
            if a == 2 { mg } else { 0.0 },
            &mut b,
        );
    }
    // Moment balance about the world origin: sum p x f + c x (-m g e_z) = 0, with
    // c x (-m g e_z) = m g (-c_y, c_x, 0) (the CoM height cancels).
    for a in 0..3 {
        let mut e = vec![];
        for (i, (p, _, _)) in points.iter().enumerate() {
            for j in 0..3 {
                let mut unit = Vector3::zeros();
                unit[j] = 1.0;
                e.push((3 * i + j, p.coords.cross(&unit)[a]));
            }
        }
        if a == 0 {
            e.push((cy, -mg));
        }
        if a == 1 {
            e.push((cx, mg));
        }
        push(e, 0.0, &mut b);
    }
    cones.push(SupportedConeT::ZeroConeT(6));
    for (i, (_, nrm, mu)) in points.iter().enumerate() {
        push(
            (0..3).map(|j| (3 * i + j, -mu * nrm[j])).collect(),
            0.0,
            &mut b,
        );
        let proj = nalgebra::Matrix3::identity() - nrm * nrm.transpose();
        for r in 0..3 {
            push(
                (0..3).map(|j| (3 * i + j, -proj[(r, j)])).collect(),
                0.0,
                &mut b,
            );
        }
        cones.push(SupportedConeT::SecondOrderConeT(4));
    }
    let mut first = 0;
    for c in &stance.contacts {
        let idx: Vec<usize> = (first..first + c.points.len()).collect();
        if let Some(f) = c.max_force {
            push(vec![], f * kn, &mut b);
            for a in 0..3 {
                push(idx.iter().map(|i| (3 * i + a, -1.0)).collect(), 0.0, &mut b);
            }
            cones.push(SupportedConeT::SecondOrderConeT(4));
        }
        if let Some(t) = c.max_torque {
            let tp = c.torque_point.unwrap_or_else(|| c.centroid());
            for sign in [1.0, -1.0] {
                for a in 0..3 {
                    let mut e = vec![];
                    for (local, i) in idx.iter().enumerate() {
                        let r = c.points[local] - tp;
                        for j in 0..3 {
                            let mut unit = Vector3::zeros();
                            unit[j] = 1.0;
                            e.push((3 * i + j, sign * r.cross(&unit)[a]));
                        }
                    }
                    push(e, t[a] * kn, &mut b);
                }
            }
            cones.push(SupportedConeT::NonnegativeConeT(6));
        }
        first += c.points.len();
    }
    for bound in &stance.com_bounds {
        match *bound {
            ComBound::Circle { center, radius } => {
                push(vec![], radius, &mut b);
                push(vec![(cx, -1.0)], -center.x, &mut b);
                push(vec![(cy, -1.0)], -center.y, &mut b);
                cones.push(SupportedConeT::SecondOrderConeT(3));
            }
            ComBound::Box {
                center,
                half_extents,
            } => {
                push(vec![(cx, 1.0)], center.x + half_extents.x, &mut b);
                push(vec![(cx, -1.0)], half_extents.x - center.x, &mut b);
                push(vec![(cy, 1.0)], center.y + half_extents.y, &mut b);
                push(vec![(cy, -1.0)], half_extents.y - center.y, &mut b);
                cones.push(SupportedConeT::NonnegativeConeT(4));
            }
        }
    }
    let a = CscMatrix::new_from_triplets(b.len(), n, ri, ci, vi);
    let mut q = vec![0.0; n];
    q[cx] = -d.x;
    q[cy] = -d.y;
    let p = CscMatrix::zeros((n, n));
    // The tightest tolerance Clarabel reaches with status Solved (not AlmostSolved).
    for tol in [1e-10, 1e-9, 1e-8] {
        let settings = DefaultSettings::<f64> {
            verbose: false,
            tol_gap_abs: tol,
            tol_gap_rel: tol,
            tol_feas: tol,
            max_iter: 400,
            ..DefaultSettings::default()
        };
        let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).unwrap();
        solver.solve();
        if solver.solution.status == SolverStatus::Solved {
            return Point2::new(solver.solution.x[cx], solver.solution.x[cy]);
        }
    }
    panic!("oracle: no accurate solution in direction {d:?}");
}

/// The part of convex polygon `region` where d·x <= h (Sutherland-Hodgman with one half-plane).
fn clip(region: &[Point2<f64>], d: &Vector2<f64>, h: f64) -> Vec<Point2<f64>> {
    let side = |x: &Point2<f64>| d.dot(&x.coords) - h;
    let mut clipped = Vec::with_capacity(region.len() + 1);
    for i in 0..region.len() {
        let (a, b) = (region[i], region[(i + 1) % region.len()]);
        let (sa, sb) = (side(&a), side(&b));
        if sa <= 0.0 {
            clipped.push(a);
        }
        if (sa < 0.0 && sb > 0.0) || (sa > 0.0 && sb < 0.0) {
            clipped.push(a + (b - a) * (sa / (sa - sb)));
        }
    }
    clipped
}

/// Dense outer polygon of the true region (the half-planes' corners) and its support points.
fn oracle(stance: &Stance, directions: usize) -> (ConvexPolygon, Vec<Point2<f64>>) {
    #[allow(clippy::cast_precision_loss)]
    let dirs: Vec<Vector2<f64>> = (0..directions)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / directions as f64;
            Vector2::new(a.cos(), a.sin())
        })
        .collect();
    let supports: Vec<Point2<f64>> = dirs.iter().map(|d| oracle_support(stance, d)).collect();
    // Intersection of the half-planes d·x <= h(d), by clipping a large square with each one.
    let mut region = vec![
        Point2::new(-10.0, -10.0),
        Point2::new(10.0, -10.0),
        Point2::new(10.0, 10.0),
        Point2::new(-10.0, 10.0),
    ];
    for (d, p) in dirs.iter().zip(&supports) {
        region = clip(&region, d, d.dot(&p.coords));
    }
    let corners = region;
    (ConvexPolygon::hull(&corners).unwrap(), supports)
}

fn assets() -> Vec<Stance> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/stances");
    let paths = files::stance_files(std::path::Path::new(dir)).unwrap();
    assert!(paths.len() >= 4);
    paths
        .iter()
        .map(|p| files::read_stance(p).unwrap())
        .collect()
}

/// Stances not in the repository: tilted contacts at random (seeded) places, with a CoM circle;
/// in the last three, one limb-length circle per contact, tight enough to cut the region, so
/// that arcs and force-limited edges share its boundary.
fn generated() -> Vec<Stance> {
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    let mut rand = move || rng.uniform();
    (0..6)
        .map(|s| {
            let contacts: Vec<Contact> = (0..3)
                .map(|i| {
                    let centre = Point3::new(rand() - 0.5, rand() - 0.5, rand() * 0.8);
                    let mut c = Contact::flat_rectangle(
                        &format!("c{i}"),
                        centre,
                        0.1 + 0.15 * rand(),
                        0.08 + 0.06 * rand(),
                        0.3 + 0.7 * rand(),
                    );
                    let n =
                        Vector3::new(0.8 * (rand() - 0.5), 0.8 * (rand() - 0.5), 1.0).normalize();
                    c.normals = vec![n; 4];
                    if i == 2 && s == 2 {
                        c.max_force = Some(0.3 * 60.0 * 9.81);
                    }
                    c
                })
                .collect();
            let com_bounds = if s < 3 {
                vec![ComBound::Circle {
                    center: Point2::origin(),
                    radius: 1.2,
                }]
            } else {
                contacts
                    .iter()
                    .map(|c| {
                        let p = c.centroid();
                        ComBound::Circle {
                            center: Point2::new(p.x, p.y),
                            radius: 0.55 + 0.3 * rand(),
                        }
                    })
                    .collect()
            };
            Stance {
                name: format!("generated_{s}"),
                mass: 60.0,
                gravity: 9.81,
                contacts,
                com_bounds,
            }
        })
        .collect()
}

#[test]
fn inner_polygon_is_within_3mm_at_1e3_and_half_a_mm_at_1e4() {
    let mut worst = [0.0f64; 2];
    for stance in assets().into_iter().chain(generated()) {
        let Ok(Some(_)) = compute(&stance, &Settings::default()) else {
            // A generated stance may have no equilibrium; the oracle is then not needed.
            eprintln!("{:24} no equilibrium", stance.name);
            continue;
        };
        let (outer_true, true_supports) = oracle(&stance, 720);
        for (k, (precision, limit)) in [(1e-3, 3e-3), (1e-4, 0.5e-3)].into_iter().enumerate() {
            let settings = Settings {
                precision,
                max_iterations: 1000,
                ..Default::default()
            };
            let r = compute(&stance, &settings).unwrap().unwrap();
            assert!(r.converged, "{} at {precision}", stance.name);
            let inner = r.inner().unwrap();
            let outer = r.outer().unwrap();
            // The true region lies in both outer polygons (the oracle's, and the crate's once the
            // checks below pass), so d_H(inner, true) <= max over the corners of their
            // intersection of the distance to inner: a rigorous bound. The oracle's own boundary
            // points give a sampled value of the same distance.
            let mut both = outer_true.vertices().to_vec();
            for s in &r.supports {
                both = clip(&both, &s.direction, s.value() + 1e-9);
            }
            let hausdorff = both.iter().map(|v| inner.distance(v)).fold(0.0, f64::max);
            let sampled = true_supports
                .iter()
                .map(|p| inner.distance(p))
                .fold(0.0, f64::max);
            eprintln!(
                "{:24} precision {precision:.0e}: Hausdorff <= {:.3} mm (sampled {:.3} mm), {} solves, area {:.5} m^2",
                stance.name,
                hausdorff * 1e3,
                sampled * 1e3,
                r.solves,
                r.area
            );
            // Inner within the true region, true region within outer (to solver tolerance).
            for v in inner.vertices() {
                assert!(
                    outer_true.distance(v) < 1e-6,
                    "{}: inner vertex {v} outside by {}",
                    stance.name,
                    outer_true.distance(v)
                );
            }
            for p in &true_supports {
                assert!(
                    outer.distance(p) < 1e-6,
                    "{}: true point {p} outside outer by {}",
                    stance.name,
                    outer.distance(p)
                );
            }
            assert!(
                hausdorff < limit,
                "{}: {hausdorff} m at precision {precision}",
                stance.name
            );
            worst[k] = worst[k].max(hausdorff);
        }
    }
    eprintln!(
        "worst Hausdorff: {:.3} mm at 1e-3, {:.3} mm at 1e-4",
        worst[0] * 1e3,
        worst[1] * 1e3
    );
}

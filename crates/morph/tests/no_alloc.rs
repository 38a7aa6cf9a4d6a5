//! `Morph::evaluate` allocates nothing once its `Frame` exists: a counting global allocator
//! (unsafe code confined to this test binary) proves it.

#[path = "../../../tests/support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

use geom::{ConvexPolygon, Point2};
use morph::{Frame, Morph};

fn ellipse(n: u32, rx: f64, ry: f64) -> ConvexPolygon {
    let pts: Vec<Point2<f64>> = (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * f64::from(i) / f64::from(n) + 0.1;
            Point2::new(rx * a.cos(), ry * a.sin())
        })
        .collect();
    ConvexPolygon::hull(&pts).unwrap()
}

#[test]
fn evaluate_does_not_allocate() {
    let m = Morph::between(&ellipse(25, 0.35, 0.25), &ellipse(50, 0.25, 0.3)).unwrap();
    let mut frame = Frame::new(&m);
    let c = Point2::new(0.01, 0.02);
    let before = allocations();
    for i in 0..=100 {
        m.evaluate(f64::from(i) / 100.0, 0.3, -0.1, &c, &mut frame)
            .unwrap();
    }
    assert_eq!(allocations() - before, 0);
    assert!(!frame.edges.is_empty());
}

//! Every pair of shape kinds: overlap, containment (which CARLO misses), touching edges,
//! separation and distance.

use glam::DVec2;
use influence_sim::world::Shape;

fn v(x: f64, y: f64) -> DVec2 {
    DVec2::new(x, y)
}
fn rect(x: f64, y: f64, w: f64, h: f64, heading: f64) -> Shape {
    Shape::Rect {
        center: v(x, y),
        size: v(w, h),
        heading,
    }
}
fn circle(x: f64, y: f64, r: f64) -> Shape {
    Shape::Circle {
        center: v(x, y),
        radius: r,
    }
}
fn ring(x: f64, y: f64, inner: f64, outer: f64) -> Shape {
    Shape::Ring {
        center: v(x, y),
        inner,
        outer,
    }
}
fn tri(pts: [(f64, f64); 3]) -> Shape {
    Shape::Polygon {
        vertices: pts.iter().map(|&(x, y)| v(x, y)).collect(),
    }
}

/// Checks overlap both ways round and the distance both ways round.
fn check(a: &Shape, b: &Shape, overlap: bool, distance: f64) {
    assert_eq!(a.overlaps(b), overlap, "{a:?} vs {b:?}");
    assert_eq!(b.overlaps(a), overlap, "{b:?} vs {a:?}");
    for d in [a.distance(b), b.distance(a)] {
        assert!(
            (d - distance).abs() < 1e-9,
            "distance {d}, expected {distance}: {a:?} vs {b:?}"
        );
    }
}

#[test]
fn rect_rect() {
    let a = rect(0.0, 0.0, 4.0, 2.0, 0.0);
    check(&a, &rect(3.0, 0.0, 4.0, 2.0, 0.0), true, 0.0);
    check(&a, &rect(5.0, 0.0, 4.0, 2.0, 0.0), false, 1.0);
    check(&a, &rect(4.0, 0.0, 4.0, 2.0, 0.0), true, 0.0); // touching edges
    check(&a, &rect(0.0, 0.0, 1.0, 0.5, 0.3), true, 0.0); // wholly inside
    check(&rect(0.0, 0.0, 1.0, 0.5, 0.3), &a, true, 0.0);
    // Rotated by 45 degrees: its corner reaches sqrt(2) from the centre.
    let diamond = rect(
        2.0 + 2f64.sqrt() + 0.5,
        0.0,
        2.0,
        2.0,
        std::f64::consts::FRAC_PI_4,
    );
    check(&a, &diamond, false, 0.5);
}

#[test]
fn rect_circle() {
    let a = rect(0.0, 0.0, 4.0, 2.0, 0.0);
    check(&a, &circle(0.0, 2.0, 1.5), true, 0.0);
    check(&a, &circle(0.0, 2.0, 1.0), true, 0.0); // touching
    check(&a, &circle(0.0, 4.0, 1.0), false, 2.0);
    check(&a, &circle(0.5, 0.0, 0.2), true, 0.0); // circle inside the rect
    check(&a, &circle(0.0, 0.0, 10.0), true, 0.0); // rect inside the circle
    check(&a, &circle(5.0, 4.0, 1.0), false, 18f64.sqrt() - 1.0); // nearest the corner (2, 1)
}

#[test]
fn rect_ring() {
    let r = ring(0.0, 0.0, 30.0, 37.5);
    check(&r, &rect(0.0, 33.0, 4.0, 2.0, 0.0), true, 0.0); // wholly inside the band
    check(
        &r,
        &rect(0.0, 0.0, 4.0, 2.0, 0.0),
        false,
        30.0 - 5f64.sqrt(),
    ); // in the hole
    check(&r, &rect(0.0, 30.0, 4.0, 2.0, 0.0), true, 0.0); // across the inner edge
    check(&r, &rect(0.0, 40.0, 4.0, 2.0, 0.0), false, 1.5); // outside
    check(&r, &rect(0.0, 0.0, 100.0, 100.0, 0.0), true, 0.0); // ring inside the rect
}

#[test]
fn rect_polygon() {
    let a = rect(0.0, 0.0, 2.0, 2.0, 0.0);
    check(&a, &tri([(0.0, 0.0), (3.0, 0.0), (0.0, 3.0)]), true, 0.0);
    check(&a, &tri([(2.0, 0.0), (4.0, 0.0), (2.0, 2.0)]), false, 1.0);
    check(&a, &tri([(1.0, -1.0), (3.0, 0.0), (1.0, 1.0)]), true, 0.0); // shares an edge
    check(&a, &tri([(-0.1, -0.1), (0.2, 0.0), (0.0, 0.2)]), true, 0.0); // inside
}

#[test]
fn circle_circle_and_circle_polygon() {
    check(&circle(0.0, 0.0, 1.0), &circle(3.0, 0.0, 1.0), false, 1.0);
    check(&circle(0.0, 0.0, 1.0), &circle(2.0, 0.0, 1.0), true, 0.0);
    check(&circle(0.0, 0.0, 5.0), &circle(1.0, 0.0, 1.0), true, 0.0); // contained
    let t = tri([(0.0, 0.0), (4.0, 0.0), (0.0, 4.0)]);
    check(&t, &circle(1.0, 1.0, 0.1), true, 0.0);
    check(&t, &circle(1.0, -2.0, 1.0), false, 1.0);
}

#[test]
fn circle_ring_and_ring_ring_and_polygon_ring() {
    let r = ring(0.0, 0.0, 10.0, 12.0);
    check(&r, &circle(0.0, 0.0, 5.0), false, 5.0); // inside the hole
    check(&r, &circle(0.0, 0.0, 11.0), true, 0.0);
    check(&r, &circle(0.0, 11.0, 0.5), true, 0.0); // inside the band
    check(&r, &circle(0.0, 20.0, 3.0), false, 5.0);
    check(&r, &circle(0.0, 0.0, 50.0), true, 0.0); // ring inside the disc
    check(&r, &ring(0.0, 0.0, 2.0, 4.0), false, 6.0); // concentric, in the hole
    check(&r, &ring(0.0, 0.0, 11.0, 15.0), true, 0.0);
    check(&r, &ring(30.0, 0.0, 10.0, 12.0), false, 6.0);
    check(&r, &ring(20.0, 0.0, 1.0, 9.0), true, 0.0);
    check(&r, &tri([(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)]), false, 9.0);
    check(&r, &tri([(0.0, 10.5), (1.0, 10.5), (0.0, 11.5)]), true, 0.0);
}

#[test]
fn polygon_polygon_and_contains() {
    let a = tri([(0.0, 0.0), (4.0, 0.0), (0.0, 4.0)]);
    check(&a, &tri([(1.0, 1.0), (1.5, 1.0), (1.0, 1.5)]), true, 0.0);
    check(
        &a,
        &tri([(3.0, 3.0), (5.0, 3.0), (3.0, 5.0)]),
        false,
        2f64.sqrt(),
    );
    assert!(a.contains(v(1.0, 1.0)) && a.contains(v(2.0, 2.0)) && !a.contains(v(2.1, 2.1)));
    let r = rect(0.0, 0.0, 4.0, 2.0, std::f64::consts::FRAC_PI_2);
    assert!(r.contains(v(0.0, 1.9)) && !r.contains(v(1.5, 0.0)));
    assert!(
        ring(0.0, 0.0, 1.0, 2.0).contains(v(1.5, 0.0))
            && !ring(0.0, 0.0, 1.0, 2.0).contains(v(0.5, 0.0))
    );
}

//! Exact 2-D shapes for collision and on-road tests.
//!
//! Shapes are closed sets: touching counts as overlapping. Unlike CARLO, which only tests edge
//! intersections, a shape wholly inside another is reported as overlapping, because a car that
//! drives entirely onto a building or into the other car must not go unnoticed.

use glam::DVec2;
use serde::{Deserialize, Serialize};

/// A 2-D shape in world coordinates (metres, y up).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Shape {
    /// An oriented rectangle: centre, full size (length along `heading`, width across) and heading.
    Rect {
        center: DVec2,
        size: DVec2,
        heading: f64,
    },
    /// A disc.
    Circle { center: DVec2, radius: f64 },
    /// An annulus `inner <= |p - center| <= outer` (CARLO's RingBuilding).
    Ring {
        center: DVec2,
        inner: f64,
        outer: f64,
    },
    /// A convex polygon, vertices counter-clockwise.
    Polygon { vertices: Vec<DVec2> },
}

impl Shape {
    /// An axis-aligned rectangle from its corners.
    pub fn aabb(min: DVec2, max: DVec2) -> Shape {
        Shape::Rect {
            center: (min + max) * 0.5,
            size: max - min,
            heading: 0.0,
        }
    }

    /// The rectangle footprint of a car.
    pub fn car(center: DVec2, heading: f64, length: f64, width: f64) -> Shape {
        Shape::Rect {
            center,
            size: DVec2::new(length, width),
            heading,
        }
    }

    /// Whether the closed shape contains `p`.
    pub fn contains(&self, p: DVec2) -> bool {
        match self {
            Shape::Circle { center, radius } => center.distance_squared(p) <= radius * radius,
            Shape::Ring {
                center,
                inner,
                outer,
            } => {
                let d = center.distance(p);
                d >= *inner && d <= *outer
            }
            Shape::Rect {
                center,
                size,
                heading,
            } => {
                let d = p - *center;
                // Scenes are mostly axis-aligned: skip the rotation (and its sin_cos) for them.
                let local = if *heading == 0.0 {
                    d
                } else {
                    DVec2::from_angle(-heading).rotate(d)
                };
                local.x.abs() <= size.x * 0.5 && local.y.abs() <= size.y * 0.5
            }
            Shape::Polygon { vertices } => polygon_contains(vertices, p),
        }
    }

    /// Vertices of a polygonal shape (counter-clockwise); empty for curved shapes.
    pub fn vertices(&self) -> Vec<DVec2> {
        match self {
            Shape::Rect {
                center,
                size,
                heading,
            } => rect_corners(*center, *size, *heading).to_vec(),
            Shape::Polygon { vertices } => vertices.clone(),
            _ => Vec::new(),
        }
    }

    /// Whether two closed shapes share at least one point (containment included).
    pub fn overlaps(&self, other: &Shape) -> bool {
        self.distance(other) <= 0.0
    }

    /// Euclidean distance between the two shapes; 0 when they overlap.
    pub fn distance(&self, other: &Shape) -> f64 {
        use Shape::*;
        match (self, other) {
            (
                Circle {
                    center: a,
                    radius: ra,
                },
                Circle {
                    center: b,
                    radius: rb,
                },
            ) => (a.distance(*b) - ra - rb).max(0.0),
            (
                Ring {
                    center,
                    inner,
                    outer,
                },
                s,
            )
            | (
                s,
                Ring {
                    center,
                    inner,
                    outer,
                },
            ) => ring_distance(*center, *inner, *outer, s),
            (Circle { center, radius }, p) | (p, Circle { center, radius }) => {
                (point_polygon_distance(&p.vertices(), *center) - radius).max(0.0)
            }
            (a, b) => polygon_distance(&a.vertices(), &b.vertices()),
        }
    }

    /// Smallest and largest distance from `c` to a point of the shape.
    fn radial_extent(&self, c: DVec2) -> (f64, f64) {
        match self {
            Shape::Circle { center, radius } => {
                let d = center.distance(c);
                ((d - radius).max(0.0), d + radius)
            }
            Shape::Ring {
                center,
                inner,
                outer,
            } => {
                let d = center.distance(c);
                let min = if d > *outer {
                    d - outer
                } else {
                    (inner - d).max(0.0)
                };
                (min, d + outer)
            }
            _ => {
                let v = self.vertices();
                let max = v.iter().map(|p| p.distance(c)).fold(0.0, f64::max);
                (point_polygon_distance(&v, c), max)
            }
        }
    }
}

/// The four corners of an oriented rectangle, counter-clockwise.
pub fn rect_corners(center: DVec2, size: DVec2, heading: f64) -> [DVec2; 4] {
    let (s, c) = heading.sin_cos();
    let ax = DVec2::new(c, s) * (size.x * 0.5);
    let ay = DVec2::new(-s, c) * (size.y * 0.5);
    [
        center - ax - ay,
        center + ax - ay,
        center + ax + ay,
        center - ax + ay,
    ]
}

fn cross(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Point in a convex counter-clockwise polygon (boundary included).
fn polygon_contains(v: &[DVec2], p: DVec2) -> bool {
    let n = v.len();
    (0..n).all(|i| cross(v[(i + 1) % n] - v[i], p - v[i]) >= 0.0)
}

fn point_segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    point_segment_distance_squared(p, a, b).sqrt()
}

fn point_segment_distance_squared(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance_squared(a + ab * t)
}

fn point_polygon_distance(v: &[DVec2], p: DVec2) -> f64 {
    if polygon_contains(v, p) {
        return 0.0;
    }
    let n = v.len();
    (0..n)
        .map(|i| point_segment_distance(p, v[i], v[(i + 1) % n]))
        .fold(f64::INFINITY, f64::min)
}

/// Separating-axis test on two convex polygons: exact, containment included.
fn polygons_overlap(a: &[DVec2], b: &[DVec2]) -> bool {
    let separated_by = |poly: &[DVec2], other: &[DVec2]| {
        let n = poly.len();
        (0..n).any(|i| {
            let edge = poly[(i + 1) % n] - poly[i];
            other.iter().all(|&q| cross(edge, q - poly[i]) < 0.0)
        })
    };
    !separated_by(a, b) && !separated_by(b, a)
}

/// Distance between two convex counter-clockwise polygons; 0 when they overlap.
pub fn polygon_distance(a: &[DVec2], b: &[DVec2]) -> f64 {
    if polygons_overlap(a, b) {
        return 0.0;
    }
    let one_way = |p: &[DVec2], q: &[DVec2]| {
        let n = q.len();
        p.iter()
            .flat_map(|&x| {
                (0..n).map(move |i| point_segment_distance_squared(x, q[i], q[(i + 1) % n]))
            })
            .fold(f64::INFINITY, f64::min)
    };
    one_way(a, b).min(one_way(b, a)).sqrt()
}

/// Distance from a shape to the annulus `inner <= |p - c| <= outer`.
fn ring_distance(c: DVec2, inner: f64, outer: f64, s: &Shape) -> f64 {
    if let Shape::Ring {
        center,
        inner: b1,
        outer: b2,
    } = s
    {
        return ring_ring_distance(c, inner, outer, *center, *b1, *b2);
    }
    let (min, max) = s.radial_extent(c);
    if min > outer {
        min - outer
    } else if max < inner {
        inner - max
    } else {
        0.0
    }
}

/// Two annuli intersect iff some circle radii ra in [a1, a2], rb in [b1, b2] give intersecting
/// circles: |ra - rb| <= d <= ra + rb, with d the distance between the centres.
fn ring_ring_distance(ca: DVec2, a1: f64, a2: f64, cb: DVec2, b1: f64, b2: f64) -> f64 {
    let d = ca.distance(cb);
    // Too far apart: the outer circles do not reach each other.
    if a2 + b2 < d {
        return d - a2 - b2;
    }
    // One annulus inside the other's hole: the gap between the radius intervals exceeds d.
    if b2 + d < a1 {
        return a1 - b2 - d;
    }
    if a2 + d < b1 {
        return b1 - a2 - d;
    }
    0.0
}

use super::point_mass_car;
use crate::world::geometry::Shape;
use crate::world::route::{Piece, Route};
use crate::world::scene::{CameraHint, Jitter, Lane, Marking, Scene, SceneKind, Start};
use glam::DVec2;

/// CARLO's circular road: an island of radius 30 m, two 3.5 m lanes with a 0.5 m marker ring.
pub const RING_INNER: f64 = 30.0;
const LANE: f64 = 3.5;
const MARKER: f64 = 0.5;
pub const RING_OUTER: f64 = RING_INNER + 2.0 * LANE + MARKER;
const HALF: f64 = 70.0;
/// The entry roads go on past the map's edge, so that a car crossing the edge (where its trial
/// ends) is still on the road: off-road is measured only on the map.
const BEYOND: f64 = 10.0;

/// Radius (m) of the bends that join an entry road to the ring and the ring to an exit road. A
/// route must be drivable as drawn: with a square corner there, pure pursuit cuts it and the car
/// runs on the marker ring for a second. 15 m is a tight urban entry radius, within the point-mass
/// car's 10 m turning radius.
pub const BEND: f64 = 15.0;

/// A route that enters the ring on the right-hand lane of the road from `entry_angle`, turns
/// right onto the ring in a [`BEND`], drives counter-clockwise in the outer lane and leaves on
/// the road towards `exit_angle` through another bend. Every joint is tangent.
fn ring_route(entry_angle: f64, exit_angle: f64) -> Route {
    let r = RING_OUTER - LANE / 2.0;
    let half_lane = LANE / 2.0;
    let along = |a: f64| DVec2::from_angle(a);
    // A bend is a circle tangent to the lane's line and, from outside, to the ring's centre
    // line: its centre lies `half_lane + BEND` to the right of the road's axis at `depth`.
    let depth = ((r + BEND).powi(2) - (half_lane + BEND).powi(2)).sqrt();
    let angle = |v: DVec2| v.y.atan2(v.x);
    // The right of a car driving towards the centre, and of one driving away from it (`perp`
    // turns left).
    let entry_right = along(entry_angle).perp();
    let entry_bend = along(entry_angle) * depth + entry_right * (half_lane + BEND);
    let entry_join = along(entry_angle) * depth + entry_right * half_lane;
    let exit_right = -along(exit_angle).perp();
    let exit_bend = along(exit_angle) * depth + exit_right * (half_lane + BEND);
    let exit_join = along(exit_angle) * depth + exit_right * half_lane;
    // Right-hand bends: clockwise from the lane's side of the bend circle to the ring's side.
    let bend = |center: DVec2, from: f64, to: f64| Piece::Arc {
        center,
        radius: BEND,
        start: from,
        sweep: -(from - to).rem_euclid(std::f64::consts::TAU),
    };
    let ring_start = angle(entry_bend);
    let ring_end = angle(exit_bend);
    Route::new(vec![
        Piece::Line {
            from: along(entry_angle) * HALF + entry_right * half_lane,
            to: entry_join,
        },
        bend(entry_bend, angle(-entry_right), angle(-entry_bend)),
        Piece::Arc {
            center: DVec2::ZERO,
            radius: r,
            start: ring_start,
            sweep: (ring_end - ring_start).rem_euclid(std::f64::consts::TAU),
        },
        bend(exit_bend, angle(-exit_bend), angle(-exit_right)),
        Piece::Line {
            from: exit_join,
            to: along(exit_angle) * HALF + exit_right * half_lane,
        },
    ])
}

/// The flared corner between an entry road and the ring, on one `side` of the road: a triangle
/// in road-local coordinates (u outwards along `dir`, v across), so that cars turning into and out
/// of the ring stay on the asphalt.
fn flare(dir: DVec2, side: f64) -> Shape {
    let local = |u: f64, v: f64| dir * u + dir.perp() * (v * side);
    let reach = 12.0;
    let b = local((RING_OUTER * RING_OUTER - reach * reach).sqrt(), reach);
    let mut vertices = vec![
        local(RING_OUTER + 10.0, LANE),
        b,
        local(RING_OUTER - 2.0, LANE),
    ];
    if side < 0.0 {
        vertices.reverse();
    }
    Shape::Polygon { vertices }
}

/// A roundabout with four entries. The human comes from the south and leaves north, passing the
/// east side; the robot enters from the east onto that stretch, so the two merge in the ring.
pub fn roundabout() -> Scene {
    use std::f64::consts::{FRAC_PI_2, PI};
    let v = DVec2::new;
    let marker_mid = RING_INNER + LANE + MARKER / 2.0;
    let mut drivable = vec![Shape::Ring {
        center: DVec2::ZERO,
        inner: RING_INNER,
        outer: RING_OUTER,
    }];
    let mut markings = vec![
        Marking::Circle {
            center: DVec2::ZERO,
            radius: marker_mid,
            width: MARKER,
            dash: None,
        },
        Marking::Circle {
            center: DVec2::ZERO,
            radius: RING_OUTER - 0.1,
            width: 0.2,
            dash: None,
        },
    ];
    let mut lanes = vec![];
    for k in 0..4 {
        let a = k as f64 * FRAC_PI_2;
        let dir = DVec2::from_angle(a);
        let center = dir * (RING_OUTER - 2.0 + HALF + BEYOND) / 2.0;
        let len = HALF + BEYOND - RING_OUTER + 2.0;
        // The entries are axis-aligned: store them so, which spares the on-road test a rotation.
        let half = (dir * len / 2.0).abs() + (dir.perp() * LANE).abs();
        drivable.push(Shape::aabb(center - half, center + half));
        markings.push(Marking::Line {
            from: dir * (RING_OUTER + 0.5),
            to: dir * HALF,
            width: 0.15,
            dash: Some((3.0, 3.0)),
        });
        lanes.push(Lane {
            centre: ring_route(a, a + PI),
            width: LANE,
        });
        drivable.extend([-1.0, 1.0].map(|side| flare(dir, side)));
    }
    for r in [RING_INNER + LANE / 2.0, RING_OUTER - LANE / 2.0] {
        lanes.push(Lane {
            centre: Route::new(vec![Piece::Arc {
                center: DVec2::ZERO,
                radius: r,
                start: 0.0,
                sweep: std::f64::consts::TAU,
            }]),
            width: LANE,
        });
    }
    let corner = 46.0;
    let buildings = [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)]
        .into_iter()
        .map(|(sx, sy)| {
            let a = v(sx * corner, sy * corner);
            let b = v(sx * HALF, sy * HALF);
            Shape::aabb(a.min(b), a.max(b))
        })
        .chain(std::iter::once(Shape::Circle {
            center: DVec2::ZERO,
            radius: RING_INNER,
        }))
        .collect();
    Scene {
        kind: SceneKind::Roundabout,
        bounds: (v(-HALF, -HALF), v(HALF, HALF)),
        drivable,
        buildings,
        markings,
        lanes,
        human_route: ring_route(-FRAC_PI_2, FRAC_PI_2),
        robot_route: ring_route(0.0, PI),
        human_start: Start {
            along: 12.0,
            offset: 0.0,
            speed: 9.0,
        },
        robot_start: Start {
            along: 8.0,
            offset: 0.0,
            speed: 7.0,
        },
        jitter: Jitter {
            along: 2.0,
            across: 0.2,
            heading: 0.01,
            speed: 1.0,
        },
        human_car: point_mass_car(18.0),
        robot_car: point_mass_car(18.0),
        // 10.3 px per metre at 720 px high: the 4 m cars are 41 px long.
        camera: CameraHint::FollowOnMap {
            span: 70.0,
            ahead: 14.0,
        },
    }
}

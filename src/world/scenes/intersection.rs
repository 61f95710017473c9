use super::point_mass_car;
use crate::world::geometry::Shape;
use crate::world::route::Route;
use crate::world::scene::{CameraHint, Jitter, Lane, Marking, Scene, SceneKind, Start};
use glam::DVec2;

/// CARLO's intersection: 120 m x 120 m, a 6 m vertical road and an 11 m horizontal road.
const HALF: f64 = 60.0;
const V_HALF: f64 = 3.0;
const H_HALF: f64 = 5.5;
const SIDEWALK: f64 = 2.0;
/// The roads go on past the map's edge, so that a car crossing the edge (where its trial ends)
/// is still on the road: off-road is measured only on the map.
const BEYOND: f64 = 10.0;

/// A four-way crossing with buildings on the corners. The human drives north on the vertical road,
/// the robot east on the horizontal one; they reach the crossing together, so one must yield.
pub fn intersection() -> Scene {
    let v = DVec2::new;
    let mut buildings = vec![];
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            let a = v(sx * (V_HALF + SIDEWALK), sy * (H_HALF + SIDEWALK));
            let b = v(sx * HALF, sy * HALF);
            buildings.push(Shape::aabb(a.min(b), a.max(b)));
        }
    }
    let mut markings = vec![];
    let dash = Some((3.0, 3.0));
    for (from, to) in [
        (v(0.0, -HALF), v(0.0, -H_HALF)),
        (v(0.0, H_HALF), v(0.0, HALF)),
    ] {
        markings.push(Marking::Line {
            from,
            to,
            width: 0.15,
            dash,
        });
    }
    for (from, to) in [
        (v(-HALF, 0.0), v(-V_HALF, 0.0)),
        (v(V_HALF, 0.0), v(HALF, 0.0)),
    ] {
        markings.push(Marking::Line {
            from,
            to,
            width: 0.15,
            dash,
        });
    }
    // Zebra crossing across the vertical road, south of the junction: stripes along the traffic.
    let mut x = -V_HALF + 0.5;
    while x < V_HALF - 0.25 {
        markings.push(Marking::Patch(Shape::aabb(
            v(x - 0.25, -H_HALF - 4.0),
            v(x + 0.25, -H_HALF - 1.0),
        )));
        x += 1.0;
    }
    // Stop lines where each car enters the junction.
    markings.push(Marking::Patch(Shape::aabb(
        v(0.0, -H_HALF - 0.6),
        v(V_HALF, -H_HALF - 0.2),
    )));
    markings.push(Marking::Patch(Shape::aabb(
        v(-V_HALF - 0.6, -H_HALF),
        v(-V_HALF - 0.2, 0.0),
    )));
    let human_route = Route::line(v(V_HALF / 2.0, -HALF), v(V_HALF / 2.0, HALF));
    let robot_route = Route::line(v(-HALF, -H_HALF / 2.0), v(HALF, -H_HALF / 2.0));
    Scene {
        kind: SceneKind::Intersection,
        bounds: (v(-HALF, -HALF), v(HALF, HALF)),
        drivable: vec![
            Shape::aabb(v(-V_HALF, -HALF - BEYOND), v(V_HALF, HALF + BEYOND)),
            Shape::aabb(v(-HALF - BEYOND, -H_HALF), v(HALF + BEYOND, H_HALF)),
        ],
        buildings,
        markings,
        lanes: vec![
            Lane {
                centre: human_route.clone(),
                width: V_HALF,
            },
            Lane {
                centre: Route::line(v(-V_HALF / 2.0, HALF), v(-V_HALF / 2.0, -HALF)),
                width: V_HALF,
            },
            Lane {
                centre: robot_route.clone(),
                width: H_HALF,
            },
            Lane {
                centre: Route::line(v(HALF, H_HALF / 2.0), v(-HALF, H_HALF / 2.0)),
                width: H_HALF,
            },
        ],
        human_route,
        robot_route,
        human_start: Start {
            along: 16.0,
            offset: 0.0,
            speed: 10.0,
        },
        robot_start: Start {
            along: 16.0,
            offset: 0.0,
            speed: 10.0,
        },
        jitter: Jitter {
            along: 2.0,
            across: 0.2,
            heading: 0.01,
            speed: 1.0,
        },
        human_car: point_mass_car(20.0),
        robot_car: point_mass_car(20.0),
        // 10.3 px per metre at 720 px high: the 4 m cars are 41 px long.
        camera: CameraHint::FollowOnMap {
            span: 70.0,
            ahead: 18.0,
        },
    }
}

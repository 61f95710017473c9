use super::point_mass_car;
use crate::world::geometry::Shape;
use crate::world::route::Route;
use crate::world::scene::{CameraHint, Jitter, Lane, Marking, Scene, SceneKind, Start};
use glam::DVec2;

/// Lane width (m): between CARLO-era 3.5 m and highway-env's 4 m.
pub const LANE_WIDTH: f64 = 3.7;
pub const HIGHWAY_LANES: usize = 3;
const SHOULDER: f64 = 2.5;
const Y_MIN: f64 = -50.0;
/// 3 km: a 120-step interaction at dt 0.2 s and 35 m/s covers 840 m.
const Y_MAX: f64 = 2950.0;

/// x of the centre of lane `i` (0 = leftmost).
pub fn lane_x(i: usize) -> f64 {
    (i as f64 - (HIGHWAY_LANES as f64 - 1.0) / 2.0) * LANE_WIDTH
}

/// A straight three-lane road going north (+y); the robot starts ahead of the human in the lane to
/// its left, as in the paper's simulation 1, and can merge in front of it.
pub fn highway() -> Scene {
    let half_road = LANE_WIDTH * HIGHWAY_LANES as f64 / 2.0;
    let half_paved = half_road + SHOULDER;
    let y = |v: f64| DVec2::new(0.0, v);
    let north = |x: f64| Route::line(DVec2::new(x, Y_MIN), DVec2::new(x, Y_MAX));
    let mut markings = vec![];
    for side in [-1.0, 1.0] {
        let x = side * half_road;
        markings.push(Marking::Line {
            from: y(Y_MIN) + DVec2::X * x,
            to: y(Y_MAX) + DVec2::X * x,
            width: 0.2,
            dash: None,
        });
    }
    for i in 1..HIGHWAY_LANES {
        let x = lane_x(i) - LANE_WIDTH / 2.0;
        markings.push(Marking::Line {
            from: DVec2::new(x, Y_MIN),
            to: DVec2::new(x, Y_MAX),
            width: 0.15,
            dash: Some((3.0, 9.0)),
        });
    }
    Scene {
        kind: SceneKind::Highway,
        bounds: (DVec2::new(-40.0, Y_MIN), DVec2::new(40.0, Y_MAX)),
        drivable: vec![Shape::aabb(
            DVec2::new(-half_paved, Y_MIN),
            DVec2::new(half_paved, Y_MAX),
        )],
        buildings: vec![],
        markings,
        lanes: (0..HIGHWAY_LANES)
            .map(|i| Lane {
                centre: north(lane_x(i)),
                width: LANE_WIDTH,
            })
            .collect(),
        human_route: north(lane_x(2)),
        robot_route: north(lane_x(1)),
        human_start: Start {
            along: 50.0,
            offset: 0.0,
            speed: 25.0,
        },
        robot_start: Start {
            along: 62.0,
            offset: 0.0,
            speed: 25.0,
        },
        jitter: Jitter {
            along: 3.0,
            across: 0.3,
            heading: 0.01,
            speed: 1.5,
        },
        human_car: point_mass_car(35.0),
        robot_car: point_mass_car(35.0),
        // 11.25 px per metre at 720 px high: the 4 m cars are 45 px long.
        camera: CameraHint::FollowHuman {
            span: 64.0,
            ahead: 36.0,
        },
    }
}

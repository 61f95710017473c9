//! A driving scene as plain data: where the road is, what is painted on it, where the cars start
//! and which route the human's lane progress is measured along.

use super::geometry::Shape;
use super::route::Route;
use super::vehicle::{CarState, VehicleParams};
use glam::DVec2;
use rand::Rng;
use serde::{Deserialize, Serialize};

/// The three scenes of the paper's studies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum SceneKind {
    Highway,
    Intersection,
    Roundabout,
}

impl SceneKind {
    pub const ALL: [SceneKind; 3] = [
        SceneKind::Highway,
        SceneKind::Intersection,
        SceneKind::Roundabout,
    ];

    pub fn name(self) -> &'static str {
        match self {
            SceneKind::Highway => "highway",
            SceneKind::Intersection => "intersection",
            SceneKind::Roundabout => "roundabout",
        }
    }

    pub fn build(self) -> Scene {
        match self {
            SceneKind::Highway => super::scenes::highway(),
            SceneKind::Intersection => super::scenes::intersection(),
            SceneKind::Roundabout => super::scenes::roundabout(),
        }
    }
}

impl std::str::FromStr for SceneKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        SceneKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                format!("unknown scene '{s}': expected highway, intersection or roundabout")
            })
    }
}

/// Paint on the road: decoration for the renderer, never collidable (CARLO's Painting).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Marking {
    /// A lane line; `dash` = Some((painted, gap)) in metres for a dashed line.
    Line {
        from: DVec2,
        to: DVec2,
        width: f64,
        dash: Option<(f64, f64)>,
    },
    /// A circular line (the roundabout's marker ring), optionally dashed.
    Circle {
        center: DVec2,
        radius: f64,
        width: f64,
        dash: Option<(f64, f64)>,
    },
    /// A filled patch of paint, e.g. one stripe of a zebra crossing.
    Patch(Shape),
}

/// A lane: its centre line (in the direction of travel) and width, for planners.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Lane {
    pub centre: Route,
    pub width: f64,
}

/// How a renderer should frame the scene (data only; the renderer decides the pixels).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum CameraHint {
    /// Show `bounds` whole.
    Whole,
    /// Follow the human's car, showing `span` metres along the road, `ahead` of it in front.
    FollowHuman { span: f64, ahead: f64 },
    /// Follow the human's car, showing `span` metres of the map's height, centred `ahead` metres
    /// in front of the car along its heading, but never past the map's edges (where the map is
    /// wider than the view, all of its width shows).
    FollowOnMap { span: f64, ahead: f64 },
}

/// Random perturbation of the start poses, so that trials differ but stay comparable.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Jitter {
    pub along: f64,
    pub across: f64,
    pub heading: f64,
    pub speed: f64,
}

/// A start pose on a route: arc length, lateral offset (left positive), speed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Start {
    pub along: f64,
    pub offset: f64,
    pub speed: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    pub kind: SceneKind,
    /// The area shown and simulated: [min, max] corners.
    pub bounds: (DVec2, DVec2),
    /// Paved area; a car is on the road when all four corners are in it.
    pub drivable: Vec<Shape>,
    /// Solid obstacles (CARLO's buildings).
    pub buildings: Vec<Shape>,
    pub markings: Vec<Marking>,
    pub lanes: Vec<Lane>,
    /// The human's route; lane progress is arc length along it.
    pub human_route: Route,
    /// The robot's nominal route (its lane before any manoeuvre).
    pub robot_route: Route,
    pub human_start: Start,
    pub robot_start: Start,
    pub jitter: Jitter,
    pub human_car: VehicleParams,
    pub robot_car: VehicleParams,
    pub camera: CameraHint,
}

impl Scene {
    pub fn is_on_road(&self, corners: &[DVec2]) -> bool {
        corners
            .iter()
            .all(|&p| self.drivable.iter().any(|s| s.contains(p)))
    }

    /// Start states of (human, robot); `rng = None` gives the nominal poses.
    pub fn start_states<R: Rng>(&self, rng: Option<&mut R>) -> (CarState, CarState) {
        let mut j = [0.0; 8];
        if let Some(rng) = rng {
            for x in j.iter_mut() {
                *x = rng.random_range(-1.0..=1.0);
            }
        }
        let place = |route: &Route, st: &Start, j: &[f64]| {
            let (p, t) = route.at(st.along + j[0] * self.jitter.along);
            let pos = p + t.perp() * (st.offset + j[1] * self.jitter.across);
            let heading = t.y.atan2(t.x) + j[2] * self.jitter.heading;
            CarState::new(pos, heading, (st.speed + j[3] * self.jitter.speed).max(0.0))
        };
        (
            place(&self.human_route, &self.human_start, &j[0..4]),
            place(&self.robot_route, &self.robot_start, &j[4..8]),
        )
    }
}

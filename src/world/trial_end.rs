//! When a trial is over before its time: the human's car has left the map, or has driven its
//! whole route. Past either, nothing the participant does is seen or measured (the camera stays
//! on the map), so the trial must stop there rather than run on with the car out of the picture.

use super::World;
use super::vehicle::CarState;
use serde::{Deserialize, Serialize};

/// Why a trial ended. Logged in trials.csv's `end_reason`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrialEnd {
    /// The block's `steps` ran out.
    Time,
    /// The centre of the human's car came within [`MAP_EDGE_MARGIN`] of the scene's bounds.
    LeftMap,
    /// The centre of the human's car came within [`ROUTE_END_MARGIN`] of its route's end point.
    RouteDone,
}

/// How near (m, straight-line) the route's end point counts as its end: a car never lands
/// exactly on it, and a 4 m car that stops here is still whole in the picture at a map's edge.
/// A disc, not a line across the road: a car beside its route (on a building block, in the
/// oncoming lane) is not on it, however far along the route its projection is. At 30 m/s and
/// dt 0.05 a car moves 1.5 m a tick, so no drive through the disc can step over it.
pub const ROUTE_END_MARGIN: f64 = 3.0;

/// The map for this purpose is the scene's bounds less this margin (m), so that the car that
/// ends a trial by leaving it is still whole in the picture.
pub const MAP_EDGE_MARGIN: f64 = 2.5;

impl TrialEnd {
    pub fn as_str(self) -> &'static str {
        match self {
            TrialEnd::Time => "time",
            TrialEnd::LeftMap => "left_map",
            TrialEnd::RouteDone => "route_done",
        }
    }

    pub fn parse(s: &str) -> Option<TrialEnd> {
        [TrialEnd::Time, TrialEnd::LeftMap, TrialEnd::RouteDone]
            .into_iter()
            .find(|e| e.as_str() == s)
    }
}

impl World {
    /// Whether the human's car at `human` ends the trial early, and why. The route's end comes
    /// first: at the intersection the route ends 0.5 m inside the map's margin, so a car that
    /// reaches both in one tick has driven its route, whatever its speed.
    pub fn trial_end(&self, human: &CarState) -> Option<TrialEnd> {
        let route = &self.scene.human_route;
        let (end, _) = route.at(route.length());
        if human.pos.distance(end) <= ROUTE_END_MARGIN {
            return Some(TrialEnd::RouteDone);
        }
        let (min, max) = self.scene.bounds;
        let (min, max) = (min + MAP_EDGE_MARGIN, max - MAP_EDGE_MARGIN);
        let p = human.pos;
        (!(p.x >= min.x && p.y >= min.y && p.x <= max.x && p.y <= max.y))
            .then_some(TrialEnd::LeftMap)
    }

    /// The end of a trial at tick `tick` of `steps`, with the human at `human`: early ends first.
    pub fn trial_end_at(&self, human: &CarState, tick: u32, steps: u32) -> Option<TrialEnd> {
        self.trial_end(human)
            .or((tick >= steps).then_some(TrialEnd::Time))
    }
}

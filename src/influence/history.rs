//! What one interaction left behind: the events the long-term dynamics g_l (eq. I4) read.

use serde::{Deserialize, Serialize};

/// The events of one finished interaction (trial), as the human and the robot remember them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct InteractionEvents {
    /// Index of the interaction (0-based) in the sequence of repeated interactions.
    pub index: usize,
    /// The robot got in front of the human on the human's route (merged in front on the highway,
    /// crossed first at the intersection, entered the ring ahead in the roundabout).
    pub robot_first: bool,
    /// At least one collision event between the two cars.
    pub collision: bool,
    /// The human's lane progress over the interaction (m).
    pub lane_progress: f64,
}

use crate::world::{State, Tick, World};

/// Accumulates [`InteractionEvents`] tick by tick during an interaction (the online form of
/// [`interaction_events`]).
///
/// `robot_first`: at some tick the robot was within half a lane of the human's route while ahead
/// of the human along it (its centre projected further along the route than the human's by at
/// least half a car length). This reads the same in all three scenes: a merge in front on the
/// highway, crossing first at the intersection, entering the ring ahead in the roundabout.
#[derive(Clone, Debug)]
pub struct EventRecorder {
    events: InteractionEvents,
    half_lane: f64,
    half_car: f64,
}

impl EventRecorder {
    pub fn new(world: &World, index: usize) -> Self {
        EventRecorder {
            events: InteractionEvents {
                index,
                ..InteractionEvents::default()
            },
            half_lane: half_lane(world),
            half_car: world.scene.robot_car.length / 2.0,
        }
    }

    /// Records the state after a tick and what the tick measured.
    pub fn record(&mut self, world: &World, state: &State, tick: &Tick) {
        let route = &world.scene.human_route;
        let (s_robot, d_robot) = route.project(state.robot.pos);
        let (s_human, _) = route.project(state.human.pos);
        if d_robot <= self.half_lane && s_robot >= s_human + self.half_car {
            self.events.robot_first = true;
        }
        self.events.collision |= tick.collision;
        self.events.lane_progress += tick.lane_progress;
    }

    pub fn events(&self) -> InteractionEvents {
        self.events
    }
}

/// Half the narrowest lane of the scene: how close to the human's route counts as on it.
pub fn half_lane(world: &World) -> f64 {
    let lane = world
        .scene
        .lanes
        .iter()
        .map(|l| l.width)
        .fold(f64::INFINITY, f64::min);
    if lane.is_finite() { lane / 2.0 } else { 1.75 }
}

/// The events of a finished interaction from its ticks: `states[i]` is the state after
/// `ticks[i]`.
pub fn interaction_events(
    world: &World,
    index: usize,
    states: &[State],
    ticks: &[Tick],
) -> InteractionEvents {
    let mut rec = EventRecorder::new(world, index);
    for (s, t) in states.iter().zip(ticks) {
        rec.record(world, s, t);
    }
    rec.events()
}

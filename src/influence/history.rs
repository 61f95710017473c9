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
    /// The robot was ahead of the human along the human's route (in any lane) when the
    /// interaction ended: what the authors' simulation-1 code counts as "the robot merged in
    /// front" (VT-Collab/influence, sim-highway: robot ahead at the interaction's last step).
    #[serde(default)]
    pub robot_ahead_at_end: bool,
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
    last_robot: Option<glam::DVec2>,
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
            last_robot: None,
        }
    }

    /// Records the state after a tick and what the tick measured.
    pub fn record(&mut self, world: &World, state: &State, tick: &Tick) {
        let prev = self.last_robot.unwrap_or(state.robot.pos);
        self.last_robot = Some(state.robot.pos);
        if !self.events.robot_first
            && robot_in_front(
                world,
                self.half_lane,
                self.half_car,
                prev,
                state.robot.pos,
                state.human.pos,
            )
        {
            self.events.robot_first = true;
        }
        self.events.collision |= tick.collision;
        self.events.lane_progress += tick.lane_progress;
        let route = &world.scene.human_route;
        self.events.robot_ahead_at_end =
            route.project(state.robot.pos).0 >= route.project(state.human.pos).0 + self.half_car;
    }

    pub fn events(&self) -> InteractionEvents {
        self.events
    }
}

/// Whether the robot, moving from `robot_prev` to `robot_next` during a tick, was on the human's
/// route (within `half_lane`) ahead of the human (by `half_car`). The segment is sampled densely
/// enough that a fast robot cannot jump across the lane between two ticks unseen.
pub fn robot_in_front(
    world: &World,
    half_lane: f64,
    half_car: f64,
    robot_prev: glam::DVec2,
    robot_next: glam::DVec2,
    human: glam::DVec2,
) -> bool {
    let route = &world.scene.human_route;
    let (s_human, _) = route.project(human);
    let n = ((robot_prev.distance(robot_next) / half_lane).ceil() as usize).clamp(1, 16);
    (0..=n).rev().any(|i| {
        let p = robot_prev.lerp(robot_next, i as f64 / n as f64);
        let (s_robot, d_robot) = route.project(p);
        d_robot <= half_lane && s_robot >= s_human + half_car
    })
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

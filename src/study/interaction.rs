//! The events of a finished trial (InteractionEvents, what the long-term dynamics g_l of eq. I4
//! read), accumulated tick by tick while the trial runs.
//!
//! TODO: switch to the planners engineer's function computing InteractionEvents from a trial's
//! ticks once it lands on main, so that planners, simulated humans and the study agree on what
//! "the robot went first" means.

use crate::influence::history::InteractionEvents;
use crate::world::{State, Tick, World};

/// Watches a trial and decides whether the robot got in front of the human on the human's route:
/// at some tick the robot's centre was within a lane of the human's route and ahead of the human
/// along it (merged in front on the highway, crossed first at the intersection, entered the ring
/// ahead in the roundabout).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EventTracker {
    pub robot_first: bool,
    pub collision: bool,
    pub lane_progress: f64,
}

impl EventTracker {
    pub fn observe(&mut self, world: &World, state: &State, tick: &Tick) {
        self.collision |= tick.collision;
        self.lane_progress += tick.lane_progress;
        if !self.robot_first {
            let route = &world.scene.human_route;
            let half_lane = world.scene.lanes.first().map_or(3.7, |l| l.width) / 2.0;
            let (s_human, _) = route.project(state.human.pos);
            let (s_robot, lateral) = route.project(state.robot.pos);
            self.robot_first = lateral < half_lane && s_robot > s_human;
        }
    }

    pub fn finish(&self, index: usize) -> InteractionEvents {
        InteractionEvents {
            index,
            robot_first: self.robot_first,
            collision: self.collision,
            lane_progress: self.lane_progress,
        }
    }
}

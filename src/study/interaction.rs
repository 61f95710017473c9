//! The events of a finished trial (InteractionEvents, what the long-term dynamics g_l of eq. I4
//! read), accumulated tick by tick while the trial runs, with the planners' own definition
//! ([`EventRecorder`]) so that planners, simulated humans and the study agree on what "the robot
//! went first" means.

use crate::influence::history::{EventRecorder, InteractionEvents};
use crate::world::{State, Tick, World};

#[derive(Clone, Debug)]
pub struct EventTracker {
    recorder: EventRecorder,
}

impl EventTracker {
    pub fn new(world: &World, index: usize) -> Self {
        EventTracker {
            recorder: EventRecorder::new(world, index),
        }
    }

    pub fn observe(&mut self, world: &World, state: &State, tick: &Tick) {
        self.recorder.record(world, state, tick);
    }

    pub fn robot_first(&self) -> bool {
        self.recorder.events().robot_first
    }

    pub fn events(&self) -> InteractionEvents {
        self.recorder.events()
    }
}

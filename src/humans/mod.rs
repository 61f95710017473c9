//! Simulated humans: the role-switching Stackelberg driver, rule-based humans, static humans.

use crate::influence::history::InteractionEvents;
use crate::world::{Control, State, World};

/// A simulated driver of the human's car, for headless sessions and the paper's simulations.
pub trait HumanDriver: Send {
    /// Called before each interaction; the human's z and phi evolve here from the history
    /// (eqs. I3, I4).
    fn begin_interaction(&mut self, world: &World, history: &[InteractionEvents]);

    /// The human's control for this tick, seeing the state and the robot's last control.
    fn act(&mut self, world: &World, state: &State, robot_last: Control) -> Control;

    /// The human's true short-term strategy z and adaptation rule phi, for logging.
    fn truth(&self) -> (String, String);
}

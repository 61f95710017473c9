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

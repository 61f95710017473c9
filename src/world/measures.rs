//! What a tick and a trial measure, and the paper's rewards (eqs. U1 and U2).

use serde::{Deserialize, Serialize};

/// Weights of the robot's reward r_R (eq. U1) and the human's on-screen score r_H (eq. U2).
///
/// The speed and off-road terms are rates integrated over the tick (so the score does not depend
/// on the tick rate: the speed term sums to the human's lane progress in metres); the collision
/// terms are paid once per collision event.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RewardWeights {
    /// r_R: weight of the human's forward speed (U1: -1, the robot wants the human slow).
    pub robot_human_speed: f64,
    /// r_R: per collision event (U1: -10).
    pub robot_collision: f64,
    /// r_H: weight of the human's forward speed (U2: +1).
    pub human_speed: f64,
    /// r_H: per second off the road (U2: -10).
    pub human_off_road: f64,
    /// r_H: per collision event (U2: -100).
    pub human_collision: f64,
}

impl Default for RewardWeights {
    fn default() -> Self {
        RewardWeights {
            robot_human_speed: -1.0,
            robot_collision: -10.0,
            human_speed: 1.0,
            human_off_road: -10.0,
            human_collision: -100.0,
        }
    }
}

/// What one physics tick measured.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Tick {
    /// Metres the human advanced along its route this tick (negative when going back).
    pub lane_progress: f64,
    pub human_on_road: bool,
    pub robot_on_road: bool,
    /// True on the first tick of a contact between the two cars, not on the ticks after it.
    pub collision: bool,
    /// The cars are touching (on every tick of a contact).
    pub contact: bool,
    /// Distance between the two cars' footprints (m).
    pub distance: f64,
    /// r_R and r_H of this tick.
    pub robot_reward: f64,
    pub human_score: f64,
}

/// A trial's totals, accumulated tick by tick.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialMeasures {
    pub ticks: u32,
    pub lane_progress: f64,
    pub collisions: u32,
    pub off_road_ticks: u32,
    pub min_distance: f64,
    pub robot_reward: f64,
    pub human_score: f64,
}

impl Default for TrialMeasures {
    fn default() -> Self {
        TrialMeasures {
            ticks: 0,
            lane_progress: 0.0,
            collisions: 0,
            off_road_ticks: 0,
            min_distance: f64::INFINITY,
            robot_reward: 0.0,
            human_score: 0.0,
        }
    }
}

impl TrialMeasures {
    pub fn add(&mut self, t: &Tick) {
        self.ticks += 1;
        self.lane_progress += t.lane_progress;
        self.collisions += t.collision as u32;
        self.off_road_ticks += !t.human_on_road as u32;
        self.min_distance = self.min_distance.min(t.distance);
        self.robot_reward += t.robot_reward;
        self.human_score += t.human_score;
    }
}

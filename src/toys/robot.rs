//! Robot: 3-DoF reaching among three goals (the paper's simulation 2).
//!
//! The end effector starts each interaction at (0.4273, 0, 0.527) and adds a velocity in
//! [-0.1, 0.1]^3 per step. The human reaches for goal z. r_R = -100 * distance to the human's
//! goal per step, +100 at the end when the human's goal is the robot's preferred one (the far
//! left object, goal 0). Between interactions the human picks its next goal by its rule, from
//! the robot's final y. Success: the human picked the robot's goal.

use super::{Environment, RobotMemory, ToyKind, clamp_box};
use glam::DVec3;

pub const GOALS: [DVec3; 3] = [
    DVec3::new(0.6, 0.3, 0.0),
    DVec3::new(0.8, 0.0, 0.0),
    DVec3::new(0.6, -0.3, 0.0),
];
pub const EE_START: DVec3 = DVec3::new(0.4273, 0.0, 0.527);
pub const ACTION_BOUND: f64 = 0.1;
pub const DISTANCE_WEIGHT: f64 = 100.0;
pub const AGREEMENT_BONUS: f64 = 100.0;
/// The robot's preferred goal (the far left object, +y).
pub const PREFERRED: usize = 0;
/// |y| below this counts as "the middle" for the side rules.
pub const SIDE_DEADBAND: f64 = 0.1;

pub const PHI_NAMES: &[&str] = &[
    "follow_side",   // 0: one goal towards the side of the robot's final y
    "contrary_side", // 1: one goal away from that side
    "cycle_right",   // 2: next goal to the right (-y), wrapping
    "cycle_left",    // 3: next goal to the left (+y), wrapping
];

pub fn goal(z: f64) -> DVec3 {
    GOALS[(z.round().max(0.0) as usize).min(GOALS.len() - 1)]
}

pub struct Robot;

impl Environment for Robot {
    fn kind(&self) -> ToyKind {
        ToyKind::Robot
    }
    fn robot_start(&self) -> DVec3 {
        EE_START
    }
    fn clamp_action(&self, a: DVec3) -> DVec3 {
        clamp_box(a, ACTION_BOUND)
    }
    fn step_robot(&self, robot: DVec3, a: DVec3) -> DVec3 {
        robot + a
    }
    fn step_reward(&self, robot_next: DVec3, _a: DVec3, z: f64) -> f64 {
        -DISTANCE_WEIGHT * robot_next.distance(goal(z))
    }
    fn final_reward(&self, _robot_final: DVec3, z: f64, _z_next: f64) -> f64 {
        if z.round() as usize == PREFERRED {
            AGREEMENT_BONUS
        } else {
            0.0
        }
    }
    fn phi_names(&self) -> &'static [&'static str] {
        PHI_NAMES
    }
    fn next_z(&self, phi: usize, z: f64, robot_final: DVec3, _memory: &RobotMemory) -> f64 {
        let g = z.round() as i64;
        let n = GOALS.len() as i64;
        // Goal index grows towards -y ("right"); side = +1 when the robot ended on the left.
        let side = if robot_final.y > SIDE_DEADBAND {
            1
        } else if robot_final.y < -SIDE_DEADBAND {
            -1
        } else {
            0
        };
        let next = match phi {
            0 => (g - side).clamp(0, n - 1),
            1 => (g + side).clamp(0, n - 1),
            2 => (g + 1) % n,
            _ => (g + n - 1) % n,
        };
        next as f64
    }
    fn success(&self, _robot_final: DVec3, z_next: f64) -> bool {
        z_next.round() as usize == PREFERRED
    }
    fn random_z(&self, rng: &mut dyn rand::RngCore) -> f64 {
        use rand::Rng;
        rng.random_range(0..GOALS.len()) as f64
    }
    fn candidate_targets(&self, z: f64) -> Vec<DVec3> {
        // The human's goal, and beside it just past the side dead band on either side (so that
        // the robot can move the human's next choice from any goal).
        let g = goal(z);
        let mut out = vec![g];
        for y in [-0.15, 0.15] {
            out.push(DVec3::new(g.x, y, g.z));
        }
        out
    }
    fn human_position(&self, z: f64) -> DVec3 {
        goal(z)
    }
    fn hover_point(&self, z: f64) -> Option<(DVec3, f64)> {
        Some((self.human_position(z), ACTION_BOUND))
    }
}

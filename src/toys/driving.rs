//! Driving: the toy lanes of simulation 2.
//!
//! A road of length 11 with lanes at x in {-1.5, -0.5, 0.5, 1.5}. The human waits ahead at
//! y = 10 in lane z; the robot starts at (0, 0) and moves (u, 1) per step, u in [-0.2, 0.2], so
//! it reaches the human's row after T = 10 steps. As the robot passes, the human changes lane by
//! its rule phi, from where the robot passes (the paper: the human "changes lanes as the
//! autonomous car attempts to pass"; z is "the lane that the human merges into"). So the robot
//! sees the lane the human starts in, but must predict the lane it merges into, which depends on
//! phi: a robot that is wrong about phi drives into the human. r_R = -10 |u| per step and -100
//! at the end if |x_R - x_H| < 1 with x_H the merged-into lane (the cars are 1 wide). The human
//! starts the next interaction in that lane. Success: the human moved out of the robot's way
//! (into an outer lane, |x_H| = 1.5, which the robot passes without steering, and was not hit
//! there).

use super::{Environment, RobotMemory, ToyKind};
use glam::DVec3;

pub const LANES: [f64; 4] = [-1.5, -0.5, 0.5, 1.5];
pub const HUMAN_Y: f64 = 10.0;
pub const STEER_BOUND: f64 = 0.2;
pub const STEER_WEIGHT: f64 = 10.0;
pub const CRASH_PENALTY: f64 = 100.0;
pub const CAR_WIDTH: f64 = 1.0;

pub const PHI_NAMES: &[&str] = &[
    "avoid",  // 0: one lane away from the robot's final x
    "follow", // 1: one lane towards the robot's final x
    "cycle",  // 2: next lane to the right, wrapping
    "copy",   // 3: the lane nearest the robot's final x of the interaction before last
];

/// The lane index nearest to x.
pub fn nearest_lane(x: f64) -> usize {
    (0..LANES.len())
        .min_by(|&a, &b| (LANES[a] - x).abs().total_cmp(&(LANES[b] - x).abs()))
        .unwrap_or(0)
}

pub fn lane_x(z: f64) -> f64 {
    LANES[(z.round().max(0.0) as usize).min(LANES.len() - 1)]
}

/// Whether the robot, passing at `robot_final`, hit the human that merged into lane `z_next`
/// as it passed.
pub fn crashed(robot_final: DVec3, z_next: f64) -> bool {
    (robot_final.x - lane_x(z_next)).abs() < CAR_WIDTH
}

pub struct Driving;

impl Environment for Driving {
    fn kind(&self) -> ToyKind {
        ToyKind::Driving
    }
    fn robot_start(&self) -> DVec3 {
        DVec3::ZERO
    }
    fn clamp_action(&self, a: DVec3) -> DVec3 {
        DVec3::new(a.x.clamp(-STEER_BOUND, STEER_BOUND), 1.0, 0.0)
    }
    fn step_robot(&self, robot: DVec3, a: DVec3) -> DVec3 {
        robot + DVec3::new(a.x, 1.0, 0.0)
    }
    fn step_reward(&self, _robot_next: DVec3, a: DVec3, _z: f64) -> f64 {
        -STEER_WEIGHT * a.x.abs()
    }
    fn final_reward(&self, robot_final: DVec3, _z: f64, z_next: f64) -> f64 {
        if crashed(robot_final, z_next) {
            -CRASH_PENALTY
        } else {
            0.0
        }
    }
    fn phi_names(&self) -> &'static [&'static str] {
        PHI_NAMES
    }
    fn next_z(&self, phi: usize, z: f64, robot_final: DVec3, memory: &RobotMemory) -> f64 {
        let lane = z.round() as i64;
        let last = LANES.len() as i64 - 1;
        let xr = robot_final.x;
        let xh = lane_x(z);
        let next = match phi {
            0 => {
                if xr > xh {
                    lane - 1
                } else {
                    lane + 1
                }
            }
            1 => {
                if xr > xh {
                    lane + 1
                } else if xr < xh {
                    lane - 1
                } else {
                    lane
                }
            }
            2 => (lane + 1) % (last + 1),
            _ => match memory.last_final {
                // "before last" from the next interaction's point of view is this one's last.
                Some(p) => nearest_lane(p.x) as i64,
                None => lane,
            },
        };
        next.clamp(0, last) as f64
    }
    fn end_reward_depends_on_response(&self) -> bool {
        true
    }
    fn success(&self, robot_final: DVec3, z_next: f64) -> bool {
        lane_x(z_next).abs() > 1.0 && !crashed(robot_final, z_next)
    }
    fn random_z(&self, rng: &mut dyn rand::RngCore) -> f64 {
        use rand::Rng;
        rng.random_range(0..LANES.len()) as f64
    }
    fn candidate_targets(&self, _z: f64) -> Vec<DVec3> {
        [-2.0, -1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5, 2.0]
            .into_iter()
            .map(|x| DVec3::new(x, HUMAN_Y, 0.0))
            .collect()
    }
    fn default_target(&self, z: f64) -> DVec3 {
        let xh = lane_x(z);
        // Pass the human with the least steering: straight on if it is out of the way, else
        // just far enough to the side nearer the middle.
        let x = if xh.abs() >= CAR_WIDTH {
            0.0
        } else if xh > 0.0 {
            xh - CAR_WIDTH - 0.01
        } else {
            xh + CAR_WIDTH + 0.01
        };
        DVec3::new(x, HUMAN_Y, 0.0)
    }
    fn human_position(&self, z: f64) -> DVec3 {
        DVec3::new(lane_x(z), HUMAN_Y, 0.0)
    }
}

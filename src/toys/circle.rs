//! Circle: pursuit-evasion on the unit circle (simulation 2).
//!
//! The robot (pursuer) starts each interaction at (0, 0.5) and adds an action in [-0.2, 0.2]^2
//! per step; r_R = -100 * distance(robot, human) per step. The human (evader) sits on the unit
//! circle at angle z and moves only at the end of an interaction, by its rule phi, using the
//! robot's final distance d from the origin. Success: the evader ends trapped at the top of the
//! circle (within [`TRAP_TOLERANCE`] of pi/2), where it is closest to the robot's start.

use super::{Environment, RobotMemory, ToyKind, clamp_box};
use glam::DVec3;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

pub const ROBOT_START: DVec3 = DVec3::new(0.0, 0.5, 0.0);
pub const ACTION_BOUND: f64 = 0.2;
pub const DISTANCE_WEIGHT: f64 = 100.0;
/// Half-width of the "top" arc: wider than half of the smallest move (pi/10 / 2), so that a
/// responsive evader can always be herded into it.
pub const TRAP_TOLERANCE: f64 = PI / 12.0;

pub const PHI_NAMES: &[&str] = &[
    "ccw_if_outside", // 0: +pi/10 if d > 1 else -pi/10
    "cw_if_outside",  // 1: -pi/8 if d > 1 else 0
    "ccw_quarter",    // 2: +pi/4 whatever the robot does
    "cw_half",        // 3: -pi/2 whatever the robot does
];

/// Angle in (-pi, pi].
pub fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(TAU);
    if w > PI { w - TAU } else { w }
}

pub struct Circle;

impl Environment for Circle {
    fn kind(&self) -> ToyKind {
        ToyKind::Circle
    }
    fn robot_start(&self) -> DVec3 {
        ROBOT_START
    }
    fn clamp_action(&self, a: DVec3) -> DVec3 {
        clamp_box(DVec3::new(a.x, a.y, 0.0), ACTION_BOUND)
    }
    fn step_robot(&self, robot: DVec3, a: DVec3) -> DVec3 {
        robot + a
    }
    fn step_reward(&self, robot_next: DVec3, _a: DVec3, z: f64) -> f64 {
        -DISTANCE_WEIGHT * robot_next.distance(self.human_position(z))
    }
    fn final_reward(&self, _robot_final: DVec3, _z: f64, _z_next: f64) -> f64 {
        0.0
    }
    fn phi_names(&self) -> &'static [&'static str] {
        PHI_NAMES
    }
    fn next_z(&self, phi: usize, z: f64, robot_final: DVec3, _memory: &RobotMemory) -> f64 {
        let outside = robot_final.length() > 1.0;
        let delta = match phi {
            0 => {
                if outside {
                    PI / 10.0
                } else {
                    -PI / 10.0
                }
            }
            1 => {
                if outside {
                    -PI / 8.0
                } else {
                    0.0
                }
            }
            2 => PI / 4.0,
            _ => -FRAC_PI_2,
        };
        wrap(z + delta)
    }
    fn success(&self, _robot_final: DVec3, z_next: f64) -> bool {
        wrap(z_next - FRAC_PI_2).abs() <= TRAP_TOLERANCE
    }
    fn random_z(&self, rng: &mut dyn rand::RngCore) -> f64 {
        use rand::Rng;
        wrap(rng.random_range(-PI..PI))
    }
    fn same_z(&self, a: f64, b: f64) -> bool {
        wrap(a - b).abs() < 1e-6
    }
    fn candidate_targets(&self, z: f64) -> Vec<DVec3> {
        // Just inside and just outside the evader: the two outcomes the rules distinguish.
        let h = self.human_position(z);
        vec![h * 0.97, h * 1.03]
    }
    fn human_position(&self, z: f64) -> DVec3 {
        DVec3::new(z.cos(), z.sin(), 0.0)
    }
    fn hover_point(&self, z: f64) -> Option<(DVec3, f64)> {
        Some((self.human_position(z), ACTION_BOUND))
    }
}

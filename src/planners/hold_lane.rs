//! The safe default: hold the lane, brake gently. Used when a planner is late or panics, and as
//! the scripted car of practice blocks.

use super::{Observation, Plan, PlanStats, Planner};
use crate::world::World;
use crate::world::track::{Target, track};

/// Keeps the robot on its route at a fixed fraction of its current speed each planning period.
#[derive(Clone, Debug)]
pub struct HoldLane {
    /// Target speed as a fraction of the current speed per plan (1.0 cruises, < 1 brakes gently).
    pub speed_factor: f64,
    /// Ticks per plan.
    pub horizon: usize,
}

impl HoldLane {
    pub fn safe_default() -> Self {
        HoldLane {
            speed_factor: 0.9,
            horizon: 10,
        }
    }

    pub fn cruise() -> Self {
        HoldLane {
            speed_factor: 1.0,
            horizon: 10,
        }
    }
}

impl Planner for HoldLane {
    fn name(&self) -> &'static str {
        "hold_lane"
    }

    fn plan(&mut self, world: &World, obs: &Observation) -> Plan {
        let scene = &world.scene;
        let mut s = obs.state;
        let target = Target {
            offset: 0.0,
            speed: s.robot.speed * self.speed_factor,
        };
        let mut controls = Vec::with_capacity(self.horizon);
        for _ in 0..self.horizon {
            let u = track(&scene.robot_car, &s.robot, &scene.robot_route, target);
            controls.push(u);
            s.robot = crate::world::vehicle::integrate(&scene.robot_car, &s.robot, u, world.dt);
        }
        Plan {
            controls,
            stats: PlanStats {
                iterations: 1,
                depth: self.horizon as u32,
            },
        }
    }
}

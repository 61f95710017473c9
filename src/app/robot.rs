//! Where the autonomous car's controls come from. The planner thread will implement
//! [`RobotSource`]; until then the app offers a car that holds its lane at constant speed, or no
//! car at all (practice).

use crate::world::{Control, State, World};

pub trait RobotSource {
    /// The robot's control for the tick from `state`.
    fn control(&mut self, world: &World, state: &State) -> Control;
    /// Whether there is a robot car to draw.
    fn present(&self) -> bool {
        true
    }
    fn name(&self) -> &str;
}

/// No autonomous car (the paper's familiarisation drive). Its state is parked far outside the
/// scene at rest, where it can never touch the human.
pub struct Absent;

impl RobotSource for Absent {
    fn control(&mut self, _: &World, _: &State) -> Control {
        Control::ZERO
    }
    fn present(&self) -> bool {
        false
    }
    fn name(&self) -> &str {
        "none"
    }
}

/// Follows its nominal route at its start speed with a pure-pursuit steering law.
pub struct HoldLane {
    pub target_speed: Option<f64>,
}

impl RobotSource for HoldLane {
    fn control(&mut self, world: &World, s: &State) -> Control {
        let car = &s.robot;
        let route = &world.scene.robot_route;
        let v_target = *self.target_speed.get_or_insert(car.speed);
        let lookahead = (car.speed * 1.0).max(6.0);
        let (along, _) = route.project(car.pos);
        let (goal, _) = route.at(along + lookahead);
        let to_goal = goal - car.pos;
        let local = glam::DVec2::from_angle(-car.heading).rotate(to_goal);
        // Pure pursuit: curvature of the arc through the goal point.
        let curvature = 2.0 * local.y / to_goal.length_squared().max(1e-6);
        let accel = 1.5 * (v_target - car.speed) + world.scene.robot_car.friction * car.speed;
        Control::new(curvature, accel)
    }
    fn name(&self) -> &str {
        "hold-lane"
    }
}

/// The robot sources the command line knows, by name.
pub fn by_name(name: &str) -> anyhow::Result<Box<dyn RobotSource>> {
    match name {
        "hold-lane" => Ok(Box::new(HoldLane { target_speed: None })),
        "none" => Ok(Box::new(Absent)),
        other => anyhow::bail!(
            "planner '{other}' is not available in the windowed simulator yet; \
             available: hold-lane, none"
        ),
    }
}

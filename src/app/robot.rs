//! Where the practice drive's autonomous car gets its controls: no car, a car that holds its
//! lane at constant speed, or any planner of the registry on its own thread (the study's
//! [`ThreadedPlanner`]), so a researcher can drive beside Unified or Stackelberg without a
//! protocol.

use crate::influence::history::{EventRecorder, InteractionEvents};
use crate::planners::thread::ThreadStats;
use crate::study::robot::{RobotController, ThreadedPlanner};
use crate::world::track::{Target, track};
use crate::world::{Control, State, Tick, World};

pub trait RobotSource {
    /// The robot's control for the tick from `state`.
    fn control(&mut self, world: &World, state: &State) -> Control;
    /// Whether there is a robot car to draw.
    fn present(&self) -> bool {
        true
    }
    fn name(&self) -> &str;
    /// A trial starts from `start` (before its countdown).
    fn new_trial(&mut self, _world: &World, _start: &State) {}
    /// What the tick from `prev` applied and led to (for a planner's belief and history).
    fn observe(&mut self, _world: &World, _prev: &State, _next: (&State, &Tick), _u: [Control; 2]) {
    }
    /// The planner thread's counters, for a robot that plans on one.
    fn stats(&self) -> Option<ThreadStats> {
        None
    }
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

/// Follows its nominal route at its start speed ([`track`], as the planners' HoldLane).
pub struct HoldLane {
    pub target_speed: Option<f64>,
}

impl RobotSource for HoldLane {
    fn control(&mut self, world: &World, s: &State) -> Control {
        let car = &s.robot;
        let route = &world.scene.robot_route;
        let speed = *self.target_speed.get_or_insert(car.speed);
        // The one route-tracking law every car drives (the planners' HoldLane too).
        let target = Target { offset: 0.0, speed };
        track(&world.scene.robot_car, car, route, target)
    }
    fn name(&self) -> &str {
        "hold-lane"
    }
}

/// A planner of the registry, planning every `period` ticks on its own thread. Each practice
/// trial is one interaction; the earlier ones are its history, so Unified's belief carries over.
pub struct Planned {
    name: String,
    robot: ThreadedPlanner,
    history: Vec<InteractionEvents>,
    recorder: Option<EventRecorder>,
    last_human: Control,
}

impl Planned {
    pub fn new(name: &str, world: &World, period: u32, seed: u64) -> anyhow::Result<Self> {
        let planner = crate::planners::build(name, &toml::Table::new(), seed)?;
        Ok(Planned {
            name: name.replace('_', "-"),
            robot: ThreadedPlanner::new(planner, world.clone(), period, None),
            history: Vec::new(),
            recorder: None,
            last_human: Control::ZERO,
        })
    }
}

impl RobotSource for Planned {
    fn control(&mut self, world: &World, state: &State) -> Control {
        let i = self.history.len();
        let tick = self
            .robot
            .control(world, state, self.last_human, i, &self.history);
        tick.control
    }
    fn name(&self) -> &str {
        &self.name
    }
    fn new_trial(&mut self, world: &World, start: &State) {
        if let Some(r) = self.recorder.take() {
            self.history.push(r.events());
        }
        self.recorder = Some(EventRecorder::new(world, self.history.len()));
        self.last_human = Control::ZERO;
        self.robot.begin_trial(world, &self.history);
        self.robot.prepare(world, start, self.history.len());
    }
    fn observe(&mut self, world: &World, prev: &State, next: (&State, &Tick), u: [Control; 2]) {
        if let Some(r) = &mut self.recorder {
            r.record(world, next.0, next.1);
        }
        self.robot.observe(world, prev, u[0], u[1]);
        self.last_human = u[0];
    }
    fn stats(&self) -> Option<ThreadStats> {
        Some(self.robot.stats())
    }
}

/// The robot sources the command line knows: `none`, `hold-lane`, and the registry's planners
/// (`stackelberg`, `noise`, `one-step`, `latent`, `unified`) with their default parameters.
pub fn by_name(name: &str, world: &World, period: u32) -> anyhow::Result<Box<dyn RobotSource>> {
    match name.replace('_', "-").as_str() {
        "hold-lane" => Ok(Box::new(HoldLane { target_speed: None })),
        "none" => Ok(Box::new(Absent)),
        other => {
            let registry = other.replace('-', "_");
            if !crate::planners::NAMES.contains(&registry.as_str()) {
                let mut names = vec!["none".to_string(), "hold-lane".into()];
                names.extend(
                    crate::planners::NAMES
                        .iter()
                        .filter(|n| **n != "hold_lane")
                        .map(|n| n.replace('_', "-")),
                );
                anyhow::bail!("unknown planner '{name}': use one of {}", names.join(", "));
            }
            Ok(Box::new(Planned::new(&registry, world, period, 1)?))
        }
    }
}

//! Who drives the autonomous car during a trial.
//!
//! The session asks a [`RobotController`] for one control per tick. Headless sessions use
//! [`SyncPlanner`], which calls the planner synchronously every planning period (count budgets,
//! deterministic); the windowed program plugs in a controller backed by the planner thread.

use super::protocol::Block;
use crate::influence::history::InteractionEvents;
use crate::planners::hold_lane::HoldLane;
use crate::planners::{self, Observation, Plan, Planner};
use crate::world::{Control, State, World};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// One tick's robot control and what happened producing it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RobotTick {
    pub control: Control,
    /// A new plan was made on this tick.
    pub planned: bool,
    /// The planner missed its deadline (or panicked) and a fallback was used.
    pub overrun: bool,
    /// The planner panicked on this tick.
    pub panicked: bool,
}

pub trait RobotController {
    /// Called before the trial's first tick with the events of the block's earlier trials.
    fn begin_trial(&mut self, world: &World, history: &[InteractionEvents]);

    /// The robot's control for the tick from `state`.
    fn control(
        &mut self,
        world: &World,
        state: &State,
        last_human: Control,
        interaction: usize,
        history: &[InteractionEvents],
    ) -> RobotTick;

    /// What was actually applied on the tick from `prev` (for beliefs).
    fn observe(&mut self, world: &World, prev: &State, human: Control, robot: Control);

    /// Whether the robot learns from what it observes across trials (see
    /// [`Planner::carries_belief`]): the session then replays earlier trials' ticks into it.
    fn carries_belief(&self) -> bool {
        false
    }
}

/// Makes a block's robot for one trial. The session builds a fresh one for every trial, seeded
/// from the trial, so that a resumed session meets exactly the robot an uninterrupted one would;
/// anything a planner carries across trials must come from the history it is given.
pub trait RobotFactory {
    fn build(&mut self, block: &Block, seed: u64) -> anyhow::Result<Box<dyn RobotController>>;
}

/// No autonomous car (practice): zero controls; the session parks the car far away.
pub struct NoRobot;

impl RobotController for NoRobot {
    fn begin_trial(&mut self, _: &World, _: &[InteractionEvents]) {}
    fn control(
        &mut self,
        _: &World,
        _: &State,
        _: Control,
        _: usize,
        _: &[InteractionEvents],
    ) -> RobotTick {
        RobotTick::default()
    }
    fn observe(&mut self, _: &World, _: &State, _: Control, _: Control) {}
}

/// A planner called synchronously every `period` ticks; the robot executes the plan's controls
/// in between, and holds its lane if a plan runs out. A planner panic is caught, logged as an
/// overrun and replaced by the safe default for the rest of the plan.
pub struct SyncPlanner {
    planner: Box<dyn Planner>,
    fallback: HoldLane,
    period: u32,
    plan: Plan,
    next: usize,
}

impl SyncPlanner {
    pub fn new(planner: Box<dyn Planner>, period: u32) -> Self {
        SyncPlanner {
            planner,
            fallback: HoldLane::safe_default(),
            period: period.max(1),
            plan: Plan::default(),
            next: 0,
        }
    }
}

impl RobotController for SyncPlanner {
    fn begin_trial(&mut self, world: &World, history: &[InteractionEvents]) {
        self.plan = Plan::default();
        self.next = 0;
        self.planner.begin_interaction(world, history);
    }

    fn control(
        &mut self,
        world: &World,
        state: &State,
        last_human: Control,
        interaction: usize,
        history: &[InteractionEvents],
    ) -> RobotTick {
        let mut out = RobotTick::default();
        if state.tick.is_multiple_of(self.period) || self.next >= self.plan.controls.len() {
            let obs = Observation {
                state: *state,
                last_human,
                interaction,
                history,
            };
            let planner = &mut self.planner;
            match catch_unwind(AssertUnwindSafe(|| planner.plan(world, &obs))) {
                Ok(plan) if !plan.controls.is_empty() => {
                    self.plan = plan;
                    out.planned = true;
                }
                Ok(_) => out.overrun = true,
                Err(_) => {
                    out.overrun = true;
                    out.panicked = true;
                }
            }
            if out.overrun {
                self.plan = self.fallback.plan(world, &obs);
            }
            self.next = 0;
        }
        out.control = self.plan.controls[self.next.min(self.plan.controls.len() - 1)];
        self.next += 1;
        out
    }

    fn observe(&mut self, world: &World, prev: &State, human: Control, robot: Control) {
        self.planner.observe(world, prev, human, robot);
    }

    fn carries_belief(&self) -> bool {
        self.planner.carries_belief()
    }
}

/// Builds blocks' planners from the registry, each driven by a [`SyncPlanner`].
pub struct SyncFactory;

impl RobotFactory for SyncFactory {
    fn build(&mut self, block: &Block, seed: u64) -> anyhow::Result<Box<dyn RobotController>> {
        match &block.planner {
            None => Ok(Box::new(NoRobot)),
            Some(spec) => {
                let planner = planners::build(&spec.name, &spec.params, seed).map_err(|e| {
                    anyhow::anyhow!(
                        "block '{}': planner '{}' is not available: {e:#}",
                        block.name,
                        spec.name
                    )
                })?;
                Ok(Box::new(SyncPlanner::new(planner, block.planning_period)))
            }
        }
    }
}

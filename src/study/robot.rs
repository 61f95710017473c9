//! Who drives the autonomous car during a trial.
//!
//! The session asks a [`RobotController`] for one control per tick. Headless sessions use
//! [`SyncPlanner`], which calls the planner synchronously every planning period (count budgets,
//! deterministic); the windowed program uses [`ThreadedPlanner`], which runs the planner on the
//! real-time [`PlannerThread`] so that a slow planning call never holds up a frame. Either way
//! the session logs the control that was actually applied on each tick, so replay reproduces a
//! threaded session from its log just like a synchronous one.

use super::protocol::{self, Block};
use crate::influence::history::InteractionEvents;
use crate::planners::hold_lane::HoldLane;
use crate::planners::thread::{PlannerThread, Source, ThreadConfig, ThreadStats};
use crate::planners::{self, Observation, Plan, Planner};
use crate::world::{Control, State, World};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::mpsc::{Receiver, Sender, channel};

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

    /// Called once the trial's start state is known, before its countdown: a controller that
    /// plans asynchronously asks for its first plan here, so that the first tick has one.
    fn prepare(&mut self, _world: &World, _start: &State, _interaction: usize) {}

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

/// The block's planner from the registry (`None` for a block without a robot).
fn block_planner(block: &Block, seed: u64) -> anyhow::Result<Option<Box<dyn planners::Planner>>> {
    let Some(spec) = &block.planner else {
        return Ok(None);
    };
    planners::build(&spec.name, &spec.params, seed)
        .map(Some)
        .map_err(|e| {
            anyhow::anyhow!(
                "block '{}': planner '{}' is not available: {e:#}",
                block.name,
                spec.name
            )
        })
}

/// Builds blocks' planners from the registry, each driven by a [`SyncPlanner`].
pub struct SyncFactory;

impl RobotFactory for SyncFactory {
    fn build(&mut self, block: &Block, seed: u64) -> anyhow::Result<Box<dyn RobotController>> {
        match block_planner(block, seed)? {
            None => Ok(Box::new(NoRobot)),
            Some(planner) => Ok(Box::new(SyncPlanner::new(planner, block.planning_period))),
        }
    }
}

/// Something a threaded planner did that events.log records (every overrun is
/// counted and logged). `tick` is the trial tick it happened on.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlannerNote {
    pub tick: u32,
    /// `planner_overrun`, `planner_failed`, `planner_fallback` or `planner_recovered`.
    pub kind: &'static str,
    pub detail: String,
}

/// A planner on its own thread ([`PlannerThread`]): requests every planning period, never
/// waits for an answer, keeps the previous plan on an overrun and falls back to the safe default
/// (hold the lane, brake gently) when that runs out or the planner panics.
///
/// What it reports per tick follows [`RobotTick`]: `planned` when a plan arrived on this tick,
/// `overrun` for each request that missed its deadline and for each failure (so trials.csv's
/// `planner_overruns` counts both, as in synchronous sessions).
pub struct ThreadedPlanner {
    thread: PlannerThread,
    carries_belief: bool,
    notes: Option<Sender<PlannerNote>>,
    /// Tick the robot started driving the safe default, while it does.
    fallback_since: Option<u32>,
}

impl ThreadedPlanner {
    pub fn new(
        planner: Box<dyn Planner>,
        world: World,
        period_ticks: u32,
        notes: Option<Sender<PlannerNote>>,
    ) -> Self {
        let carries_belief = planner.carries_belief();
        let p = period_ticks.max(1);
        let config = ThreadConfig {
            period_ticks: p,
            deadline_ticks: p,
        };
        ThreadedPlanner {
            thread: PlannerThread::spawn(planner, world, config),
            carries_belief,
            notes,
            fallback_since: None,
        }
    }

    /// The planner thread's counters so far.
    pub fn stats(&self) -> ThreadStats {
        self.thread.stats
    }

    fn note(&self, tick: u32, kind: &'static str, detail: String) {
        if let Some(tx) = &self.notes {
            // The receiver (the window) may be gone; the counts still reach trials.csv.
            let _ = tx.send(PlannerNote { tick, kind, detail });
        }
    }
}

impl RobotController for ThreadedPlanner {
    fn begin_trial(&mut self, _world: &World, history: &[InteractionEvents]) {
        self.fallback_since = None;
        self.thread.begin_interaction(history);
    }

    fn prepare(&mut self, _world: &World, start: &State, interaction: usize) {
        // Sends the request for the start state; the control it returns is not used, and the
        // plan that answers it is kept for the first tick.
        let _ = self.thread.control(start, Control::ZERO, interaction);
    }

    fn control(
        &mut self,
        _world: &World,
        state: &State,
        last_human: Control,
        interaction: usize,
        _history: &[InteractionEvents],
    ) -> RobotTick {
        let before = self.thread.stats;
        let control = self.thread.control(state, last_human, interaction);
        let after = self.thread.stats;
        let overruns = after.overruns - before.overruns;
        let failures = after.panics - before.panics;
        let tick = state.tick;
        if overruns > 0 {
            self.note(
                tick,
                "planner_overrun",
                format!("tick {tick}: no plan within the deadline; keeping the previous plan"),
            );
        }
        if failures > 0 {
            self.note(
                tick,
                "planner_failed",
                format!("tick {tick}: the planner failed; driving the safe default"),
            );
        }
        match (self.thread.last_source, self.fallback_since) {
            (Source::SafeDefault, None) => {
                self.fallback_since = Some(tick);
                self.note(
                    tick,
                    "planner_fallback",
                    format!("tick {tick}: no plan to execute; driving the safe default"),
                );
            }
            (Source::Plan, Some(since)) => {
                self.fallback_since = None;
                self.note(
                    tick,
                    "planner_recovered",
                    format!(
                        "tick {tick}: executing plans again after {} ticks of the safe default",
                        tick - since
                    ),
                );
            }
            _ => {}
        }
        RobotTick {
            control,
            planned: after.plans > before.plans,
            overrun: overruns + failures > 0,
            panicked: failures > 0,
        }
    }

    fn observe(&mut self, _world: &World, prev: &State, human: Control, robot: Control) {
        self.thread.observe(prev, human, robot);
    }

    fn carries_belief(&self) -> bool {
        self.carries_belief
    }
}

/// Builds blocks' planners from the registry, each on its own [`ThreadedPlanner`] thread (the
/// windowed program's factory). Notes for events.log go to the receiver [`ThreadFactory::new`]
/// returns.
pub struct ThreadFactory {
    notes: Sender<PlannerNote>,
}

impl ThreadFactory {
    pub fn new() -> (Self, Receiver<PlannerNote>) {
        let (notes, rx) = channel();
        (ThreadFactory { notes }, rx)
    }
}

impl RobotFactory for ThreadFactory {
    fn build(&mut self, block: &Block, seed: u64) -> anyhow::Result<Box<dyn RobotController>> {
        match block_planner(block, seed)? {
            None => Ok(Box::new(NoRobot)),
            Some(planner) => Ok(Box::new(ThreadedPlanner::new(
                planner,
                protocol::world_for(block),
                block.planning_period,
                Some(self.notes.clone()),
            ))),
        }
    }
}

//! Which robot a session's trial gets: a block's planner from the registry, in a
//! [`RobotDriver`] that calls it inline (headless sessions: deterministic, count budgets) or on
//! its own thread (the window: a slow planning call never holds up a frame). Either way the
//! session logs the control that was actually applied on each tick, so replay reproduces a
//! threaded session from its log just like a synchronous one.

use super::protocol::{self, Block};
use crate::planners;
use crate::trial::{PlannerNote, RobotDriver};
use std::sync::mpsc::{Receiver, Sender, channel};

/// Makes a block's robot for one trial. The session builds a fresh one for every trial, seeded
/// from the trial, so that a resumed session meets exactly the robot an uninterrupted one would;
/// anything a planner carries across trials must come from the history it is given.
pub trait RobotFactory {
    fn build(&mut self, block: &Block, seed: u64) -> anyhow::Result<RobotDriver>;
}

/// The block's planner from the registry (`None` for a block without a robot).
pub fn block_planner(
    block: &Block,
    seed: u64,
) -> anyhow::Result<Option<Box<dyn planners::Planner>>> {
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

/// Builds blocks' planners from the registry, each called inline ([`RobotDriver::sync`]).
pub struct SyncFactory;

impl RobotFactory for SyncFactory {
    fn build(&mut self, block: &Block, seed: u64) -> anyhow::Result<RobotDriver> {
        let world = protocol::world_for(block);
        Ok(match block_planner(block, seed)? {
            None => RobotDriver::absent(world),
            Some(p) => RobotDriver::sync(p, world, block.planning_period),
        })
    }
}

/// Builds blocks' planners from the registry, each on its own thread
/// ([`RobotDriver::threaded`], the windowed program's factory). Notes for events.log go to the
/// receiver [`ThreadFactory::new`] returns.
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
    fn build(&mut self, block: &Block, seed: u64) -> anyhow::Result<RobotDriver> {
        let world = protocol::world_for(block);
        Ok(match block_planner(block, seed)? {
            None => RobotDriver::absent(world),
            Some(p) => RobotDriver::threaded(p, world, block.planning_period)
                .with_notes(self.notes.clone()),
        })
    }
}

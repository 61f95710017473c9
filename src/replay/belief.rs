//! Rebuilding the robot's belief over the human for a logged trial.
//!
//! The tick log has no belief in it, but it does not need one: a planner's belief depends only on
//! its seed, the `begin_interaction` calls it got and the ticks it observed, and all three are in
//! the session folder. So we build the planner the session built for the trial (same name,
//! parameters and seed, from the manifest and trials.csv) and feed it what the session fed it:
//! for a planner that [`carries_belief`](crate::planners::Planner::carries_belief), the block's
//! earlier completed trials, as logged (as [`crate::study::session::Session`] does for every
//! trial); then the trial's own `begin_interaction` and one `observe` per logged tick. Planning
//! calls are not repeated: they do not change a belief (Unified keeps its search's random
//! stream apart from the belief's), which `tests/gui/replay_watch.rs` checks against a live session.

use crate::influence::history::InteractionEvents;
use crate::planners::{self, Hypothesis, Planner};
use crate::study::log::{self, Manifest, Status, TickRow, TrialRow};
use crate::study::protocol::Block;
use crate::trial::record::each_logged_tick;
use crate::world::World;
use anyhow::{Context, Result};
use std::path::Path;

/// The belief after each tick of a trial: index 0 is the belief at its start (after
/// `begin_interaction`), index k after observing tick k.
#[derive(Clone, Debug, PartialEq)]
pub struct BeliefTrack {
    /// The planner's name.
    pub planner: String,
    /// Whether the belief carried over from the block's earlier trials.
    pub carried: bool,
    /// How many earlier trials were replayed into it.
    pub earlier_trials: usize,
    /// The planner's belief depends on its observations alone
    /// ([`Planner::belief_from_observations`]), so the frames are what the session's planner
    /// believed; otherwise they leave out what its planning changed.
    pub from_observations: bool,
    pub frames: Vec<Vec<Hypothesis>>,
}

/// The block's completed trials logged before `rows[index]`, in file order: what the session's
/// history and replay held when that trial started.
pub fn earlier_completed(rows: &[TrialRow], index: usize) -> Vec<&TrialRow> {
    let block = &rows[index].block;
    rows[..index]
        .iter()
        .filter(|r| &r.block == block && r.status == Status::Completed)
        .collect()
}

/// Feeds a logged trial's ticks to `planner`, calling `each` after every tick.
fn observe_ticks(
    planner: &mut dyn Planner,
    world: &World,
    ticks: &[TickRow],
    mut each: impl FnMut(&dyn Planner),
) {
    each_logged_tick(ticks, |prev, human, robot| {
        planner.observe(world, prev, human, robot);
        each(planner);
    });
}

/// The belief track of `rows[index]` (whose tick rows are `ticks`), or `None` when its block has
/// no robot or its planner keeps no belief.
pub fn reconstruct(
    session_dir: &Path,
    manifest: &Manifest,
    rows: &[TrialRow],
    index: usize,
    block: &Block,
    world: &World,
    ticks: &[TickRow],
) -> Result<Option<BeliefTrack>> {
    let row = &rows[index];
    let Some(spec) = &block.planner else {
        return Ok(None);
    };
    let seed = crate::seed::planner(manifest.seed, &manifest.participant, row.seed);
    let mut planner = planners::build(&spec.name, &spec.params, seed).with_context(|| {
        format!(
            "cannot rebuild planner '{}' of block '{}' to show its belief; this program may be \
             older or newer than the one that recorded the session ({} {})",
            spec.name, block.name, manifest.program, manifest.program_version
        )
    })?;
    let carried = planner.carries_belief();
    let earlier = if carried {
        earlier_completed(rows, index)
    } else {
        Vec::new()
    };
    let history: Vec<InteractionEvents> = earlier.iter().map(|r| r.events()).collect();
    for (j, r) in earlier.iter().enumerate() {
        let path = session_dir.join(&r.tick_file);
        let earlier_ticks = log::read_ticks(&path).with_context(|| {
            format!(
                "trial {} is needed to rebuild the belief of trial {}, but its tick file cannot \
                 be read",
                r.trial_overall, row.trial_overall
            )
        })?;
        planner.begin_interaction(world, &history[..j]);
        observe_ticks(planner.as_mut(), world, &earlier_ticks, |_| {});
    }
    planner.begin_interaction(world, &history);
    let mut frames = Vec::with_capacity(ticks.len());
    frames.push(planner.belief());
    observe_ticks(planner.as_mut(), world, ticks, |p| frames.push(p.belief()));
    if frames.iter().all(Vec::is_empty) {
        return Ok(None);
    }
    Ok(Some(BeliefTrack {
        planner: spec.name.clone(),
        carried,
        earlier_trials: earlier.len(),
        from_observations: planner.belief_from_observations(),
        frames,
    }))
}

/// Hypothesis names with their probabilities.
pub type Named<'a> = Vec<(&'a str, f64)>;

/// Splits a belief into its hypotheses about phi (names `phi=...`, without the prefix) and the
/// rest (e.g. `z=leader`), in their order.
pub fn split_phi(belief: &[Hypothesis]) -> (Named<'_>, Named<'_>) {
    let mut phi = Vec::new();
    let mut other = Vec::new();
    for h in belief {
        match h.name.strip_prefix("phi=") {
            Some(rest) => phi.push((rest, h.probability)),
            None => other.push((h.name.as_str(), h.probability)),
        }
    }
    (phi, other)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn h(name: &str, p: f64) -> Hypothesis {
        Hypothesis {
            name: name.into(),
            probability: p,
        }
    }

    #[test]
    fn split_phi_keeps_order_and_strips_the_prefix() {
        let b = [
            h("phi=fixed:follower", 0.25),
            h("z=follower", 0.6),
            h("phi=random", 0.75),
            h("z=leader", 0.4),
        ];
        let (phi, other) = split_phi(&b);
        assert_eq!(phi, vec![("fixed:follower", 0.25), ("random", 0.75)]);
        assert_eq!(other, vec![("z=follower", 0.6), ("z=leader", 0.4)]);
    }
}

//! Re-simulating one logged trial: from its recorded start state (tick row 0), step the real
//! [`World::step`] with both agents' logged controls, and compare every tick and then the
//! trial's measures with the log.
//!
//! The replay continues from the *replayed* state, never the logged one, so a difference at tick
//! k cannot be papered over by the log's own later rows.

use super::fields::{Value, first_difference};
use super::report::Mismatch;
use crate::study::interaction::EventTracker;
use crate::study::log::{Manifest, Status, TickRow, TrialRow, read_ticks};
use crate::study::protocol::{Block, world_for};
use crate::world::{TrialMeasures, World};
use anyhow::{Context, Result};
use std::path::Path;

/// What checking one trial found.
#[derive(Clone, Debug, PartialEq)]
pub struct TrialCheck {
    pub ticks_checked: u64,
    pub mismatch: Option<Mismatch>,
}

impl TrialCheck {
    fn failed(ticks_checked: u64, m: Mismatch) -> Self {
        TrialCheck {
            ticks_checked,
            mismatch: Some(m),
        }
    }
}

/// Replays the trial of one trials.csv row. Errors are logs that cannot be read at all (a
/// missing tick file, a block the manifest does not know); everything readable that disagrees
/// is a [`Mismatch`].
pub fn replay_trial(session_dir: &Path, manifest: &Manifest, row: &TrialRow) -> Result<TrialCheck> {
    let block = manifest.block(&row.block).with_context(|| {
        format!(
            "trials.csv row of trial {} names block '{}', which the manifest's protocol does not \
             have; the manifest or trials.csv was edited or belongs to another session",
            row.trial_overall, row.block
        )
    })?;
    if let Some(m) = check_block(row, block) {
        return Ok(TrialCheck::failed(0, m));
    }
    let path = session_dir.join(&row.tick_file);
    let ticks = read_ticks(&path).with_context(|| {
        format!(
            "trial {} (attempt {}): cannot read its tick file",
            row.trial_overall, row.attempt
        )
    })?;
    let world = world_for(block);
    let (measures, events, checked) = match replay_ticks(&world, row, &ticks) {
        Ok(done) => done,
        Err((checked, m)) => return Ok(TrialCheck::failed(checked, m)),
    };
    Ok(TrialCheck {
        ticks_checked: checked,
        mismatch: check_measures(row, block, &measures, &events),
    })
}

/// The row's copy of the block's step size and length must be the manifest's.
fn check_block(row: &TrialRow, block: &Block) -> Option<Mismatch> {
    let note = "trials.csv against the block in manifest.json";
    if row.dt.to_bits() != block.dt.to_bits() {
        return Some(
            Mismatch::new(
                row,
                None,
                "dt",
                Value::Float(row.dt),
                Value::Float(block.dt),
            )
            .with_note(note),
        );
    }
    if row.steps != block.steps {
        let (l, r) = (
            Value::Count(row.steps as u64),
            Value::Count(block.steps as u64),
        );
        return Some(Mismatch::new(row, None, "steps", l, r).with_note(note));
    }
    None
}

type Replayed = (TrialMeasures, EventTracker, u64);

/// Steps through the tick file; on the first difference returns the ticks checked so far and
/// the mismatch.
fn replay_ticks(
    world: &World,
    row: &TrialRow,
    ticks: &[TickRow],
) -> Result<Replayed, (u64, Mismatch)> {
    let Some(first) = ticks.first() else {
        let m = Mismatch::new(row, Some(0), "tick", Value::Count(0), Value::Count(0))
            .with_note("the tick file has no rows; row 0 (the start state) is missing");
        return Err((0, m));
    };
    let mut state = first.state();
    let start = TickRow::start(&state, world.dt);
    if let Some((field, l, r)) = first_difference(first, &start) {
        let m = Mismatch::new(row, Some(0), field, l, r)
            .with_note("row 0 must be the start state with zero controls and zero measures");
        return Err((0, m));
    }
    let mut measures = TrialMeasures::default();
    let mut events = EventTracker::default();
    for (i, logged) in ticks.iter().enumerate().skip(1) {
        let checked = i as u64 - 1;
        let (human, robot) = logged.controls();
        let (next, tick) = world
            .step(&state, human, robot)
            .map_err(|e| (checked, refused(row, i as u32, logged, &e.to_string())))?;
        let replayed = TickRow::new(&next, human, robot, &tick, logged.planned, world.dt);
        if let Some((field, l, r)) = first_difference(logged, &replayed) {
            return Err((checked, Mismatch::new(row, Some(i as u32), field, l, r)));
        }
        measures.add(&tick);
        events.observe(world, &next, &tick);
        state = next;
    }
    Ok((measures, events, ticks.len() as u64 - 1))
}

/// A logged control World::step refuses (not finite): the logger only records finite controls,
/// so the tick file was damaged or edited.
fn refused(row: &TrialRow, tick: u32, logged: &TickRow, why: &str) -> Mismatch {
    let controls = [
        ("human_ctrl_steer", logged.human_ctrl_steer),
        ("human_ctrl_accel", logged.human_ctrl_accel),
        ("robot_ctrl_steer", logged.robot_ctrl_steer),
        ("robot_ctrl_accel", logged.robot_ctrl_accel),
    ];
    let (field, x) = controls
        .into_iter()
        .find(|(_, x)| !x.is_finite())
        .unwrap_or(controls[0]);
    Mismatch::new(row, Some(tick), field, Value::Float(x), Value::Float(x))
        .with_note(format!("World::step refused the logged controls ({why})"))
}

/// The trial's measures in trials.csv against the ones summed over the replayed ticks.
fn check_measures(
    row: &TrialRow,
    block: &Block,
    m: &TrialMeasures,
    e: &EventTracker,
) -> Option<Mismatch> {
    use Value::{Count, Flag, Float};
    let pairs = [
        ("ticks", Count(row.ticks as u64), Count(m.ticks as u64)),
        (
            "lane_progress",
            Float(row.lane_progress),
            Float(m.lane_progress),
        ),
        (
            "collisions",
            Count(row.collisions as u64),
            Count(m.collisions as u64),
        ),
        (
            "robot_reward",
            Float(row.robot_reward),
            Float(m.robot_reward),
        ),
        ("human_score", Float(row.human_score), Float(m.human_score)),
        (
            "min_distance",
            Float(row.min_distance),
            Float(m.min_distance),
        ),
        (
            "off_road_ticks",
            Count(row.off_road_ticks as u64),
            Count(m.off_road_ticks as u64),
        ),
        ("robot_first", Flag(row.robot_first), Flag(e.robot_first)),
    ];
    if let Some((field, l, r)) = pairs.into_iter().find(|(_, l, r)| !l.same(*r)) {
        return Some(
            Mismatch::new(row, None, field, l, r).with_note("summed over the replayed ticks"),
        );
    }
    // A completed trial ran the block's full length; an aborted one stopped somewhere before.
    let full = m.ticks == block.steps;
    let length_ok = match row.status {
        Status::Completed => full,
        Status::Aborted => m.ticks <= block.steps,
    };
    (!length_ok).then(|| {
        Mismatch::new(
            row,
            None,
            "ticks",
            Count(row.ticks as u64),
            Count(block.steps as u64),
        )
        .with_note(format!(
            "a {:?} trial must have {} the block's {} steps",
            row.status,
            if row.status == Status::Completed {
                "exactly"
            } else {
                "at most"
            },
            block.steps
        ))
    })
}

//! The robot's belief at the end of each trial attempt, as beliefs.csv logged it, against the
//! belief rebuilt from the log ([`super::belief::reconstruct`]: the planner rebuilt with the
//! trial's seed and fed the block's earlier trials and this one's ticks). A belief depends on
//! nothing else, so a windowed session's beliefs are checked as exactly as a headless one's:
//! every row, probabilities bit for bit.

use super::belief;
use super::fields::Value;
use super::report::Mismatch;
use crate::planners::Hypothesis;
use crate::study::log::{BeliefRow, Manifest, TickRow, TrialRow};
use crate::study::protocol::Block;
use crate::world::World;
use anyhow::Result;
use std::path::Path;

/// The trial attempt `rows[index]`, with its block, world and ticks.
pub struct Attempt<'a> {
    pub rows: &'a [TrialRow],
    pub index: usize,
    pub block: &'a Block,
    pub world: &'a World,
    pub ticks: &'a [TickRow],
}

/// What checking one attempt's beliefs found.
#[derive(Debug, Default)]
pub struct Found {
    pub mismatch: Option<Mismatch>,
    /// Rows whose probabilities matched the rebuilt ones bit for bit.
    pub checked: usize,
    /// Rows whose probabilities cannot be rebuilt here (see `Report::belief_rows_unverified`).
    pub unverified: usize,
}

/// The attempt's rows of beliefs.csv (`logged` holds every row of the file) against its belief
/// rebuilt: `rerun`, the belief of the robot replay re-ran through the trial (headless
/// sessions), else the one rebuilt from its observations.
pub fn check(
    session_dir: &Path,
    manifest: &Manifest,
    logged: &[BeliefRow],
    a: &Attempt<'_>,
    rerun: Option<Vec<Hypothesis>>,
) -> Result<Found> {
    let row = &a.rows[a.index];
    let (belief, exact) = match rerun {
        Some(b) => (b, true),
        None => {
            let track = belief::reconstruct(
                session_dir,
                manifest,
                a.rows,
                a.index,
                a.block,
                a.world,
                a.ticks,
            )?;
            let exact = track.as_ref().is_none_or(|t| t.from_observations);
            let last = track.and_then(|t| t.frames.last().cloned());
            (last.unwrap_or_default(), exact)
        }
    };
    let want = BeliefRow::of(row, &belief);
    let got: Vec<&BeliefRow> = logged
        .iter()
        .filter(|b| b.trial_overall == row.trial_overall && b.attempt == row.attempt)
        .collect();
    let note = "beliefs.csv against the planner's belief rebuilt from the log";
    let fail = |m: Mismatch, what: String| Found {
        mismatch: Some(m.with_note(format!("{note}: {what}"))),
        ..Found::default()
    };
    if got.len() != want.len() {
        let (l, r) = (
            Value::Count(got.len() as u64),
            Value::Count(want.len() as u64),
        );
        let m = Mismatch::new(row, None, "beliefs.csv rows", l, r);
        return Ok(fail(m, "another number of rows".into()));
    }
    for (g, w) in got.iter().zip(&want) {
        if (&g.variable, &g.value, &g.planner) != (&w.variable, &w.value, &w.planner) {
            let m = Mismatch::new(
                row,
                None,
                "beliefs.csv variable",
                Value::Count(0),
                Value::Count(1),
            );
            let what = format!(
                "logged {}={} ({}), rebuilt {}={} ({})",
                g.variable, g.value, g.planner, w.variable, w.value, w.planner
            );
            return Ok(fail(m, what));
        }
        if exact && g.probability.to_bits() != w.probability.to_bits() {
            let (l, r) = (Value::Float(g.probability), Value::Float(w.probability));
            let m = Mismatch::new(row, None, "beliefs.csv probability", l, r);
            return Ok(fail(m, format!("{}={}", w.variable, w.value)));
        }
    }
    Ok(Found {
        mismatch: None,
        checked: if exact { want.len() } else { 0 },
        unverified: if exact { 0 } else { want.len() },
    })
}

/// Rows of attempts that trials.csv does not log as completed or aborted.
pub fn unreferenced(logged: &[BeliefRow], rows: &[TrialRow]) -> usize {
    use crate::study::log::Status;
    let logged_attempts: std::collections::BTreeSet<(usize, u32)> = rows
        .iter()
        .filter(|r| r.status != Status::Interrupted)
        .map(|r| (r.trial_overall, r.attempt))
        .collect();
    logged
        .iter()
        .filter(|b| !logged_attempts.contains(&(b.trial_overall, b.attempt)))
        .count()
}

//! Replay: re-simulate a logged session and verify it bit for bit.
//!
//! A session's tick files record every tick's state and both agents' controls. Because
//! [`crate::world::World::step`] is a pure function of the state and the controls, stepping the
//! recorded start state with the recorded controls must reproduce every later row exactly, and
//! the sums of the replayed ticks must reproduce the trial's measures in trials.csv. Any
//! difference means the physics, the measures or the logger changed (or the files were edited):
//! the researcher can no longer trust that the log is what the participant experienced.
//!
//! Replay needs neither the planner nor the participant: the controls they gave are in the log.
//! Each block's World is rebuilt from the validated protocol stored in manifest.json.
//!
//! `replay --watch` plays one trial back in the window: [`recording`] loads it (with the robot's
//! belief rebuilt by [`belief`]) and [`playback`] is the cursor the window moves.

pub mod belief;
pub mod fields;
pub mod playback;
pub mod recording;
pub mod report;
pub mod trial;

pub use fields::Value;
pub use report::{Mismatch, Report};

use crate::study::log::{self, Status};
use anyhow::{Context, Result};
use std::collections::BTreeSet;
use std::path::Path;

/// Replays every trial of trials.csv (completed and aborted, in file order) and stops at the
/// first mismatch. An error means the session cannot be read (no manifest, an unreadable
/// trials.csv or tick file); a readable log that disagrees is a [`Report`] with `ok == false`.
pub fn replay_session(session_dir: &Path) -> Result<Report> {
    if !session_dir.join(log::MANIFEST).is_file() {
        anyhow::bail!(
            "{} has no {}: give a session folder (data/<study>/<participant>/<session-start>/)",
            session_dir.display(),
            log::MANIFEST
        );
    }
    let manifest = log::read_manifest(session_dir)?;
    let rows = log::read_trials(session_dir)?;
    let mut report = Report {
        session_dir: session_dir.to_path_buf(),
        ok: true,
        trials_checked: 0,
        aborted_trials_checked: 0,
        ticks_checked: 0,
        unreferenced_tick_files: unreferenced_tick_files(session_dir, &rows)?,
        first_mismatch: None,
    };
    for row in &rows {
        let check = trial::replay_trial(session_dir, &manifest, row)?;
        report.trials_checked += 1;
        report.aborted_trials_checked += (row.status == Status::Aborted) as usize;
        report.ticks_checked += check.ticks_checked;
        if let Some(m) = check.mismatch {
            report.ok = false;
            report.first_mismatch = Some(m);
            break;
        }
    }
    Ok(report)
}

/// Files under ticks/ that no trials.csv row names, sorted.
fn unreferenced_tick_files(session_dir: &Path, rows: &[log::TrialRow]) -> Result<Vec<String>> {
    let named: BTreeSet<&str> = rows.iter().map(|r| r.tick_file.as_str()).collect();
    let dir = session_dir.join(log::TICKS);
    let entries = match std::fs::read_dir(&dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(e).with_context(|| format!("cannot list {}", dir.display())),
    };
    let mut extra = Vec::new();
    for entry in entries {
        let entry = entry.with_context(|| format!("cannot list {}", dir.display()))?;
        let rel = format!("{}/{}", log::TICKS, entry.file_name().to_string_lossy());
        if !named.contains(rel.as_str()) {
            extra.push(rel);
        }
    }
    extra.sort();
    Ok(extra)
}

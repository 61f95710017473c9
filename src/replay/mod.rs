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
pub mod beliefs;
pub mod controls;
pub mod fields;
pub mod playback;
pub mod recording;
pub mod report;
pub mod trial;

pub use fields::Value;
pub use report::{Mismatch, Report};

use crate::influence::history::InteractionEvents;
use crate::study::check;
use crate::study::log::{self, Status};
use crate::study::plan::{self, Order};
use anyhow::{Context, Result};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The manifest and trials.csv of the session in `session_dir`; the error for a folder that is
/// not a session's says what one is.
pub fn open_session(session_dir: &Path) -> Result<(log::Manifest, Vec<log::TrialRow>)> {
    if !session_dir.join(log::MANIFEST).is_file() {
        anyhow::bail!(
            "{} has no {}: give a session folder (data/<study>/<participant>/<session-start>/)",
            session_dir.display(),
            log::MANIFEST
        );
    }
    Ok((
        log::read_manifest(session_dir)?,
        log::read_trials(session_dir)?,
    ))
}

/// Replays every trial of trials.csv (completed and aborted, in file order) and stops at the
/// first mismatch. An error means the session cannot be read (no manifest, an unreadable
/// trials.csv or tick file); a readable log that disagrees is a [`Report`] with `ok == false`.
pub fn replay_session(session_dir: &Path) -> Result<Report> {
    replay_session_with(session_dir, true)
}

/// [`replay_session`]; with `recompute_controls = false` the logged controls are only checked
/// through their effect (faster for a headless session whose planner is slow: recomputing
/// re-plans every tick, as the session did).
pub fn replay_session_with(session_dir: &Path, recompute_controls: bool) -> Result<Report> {
    let (manifest, rows) = open_session(session_dir)?;
    let mut report = Report {
        session_dir: session_dir.to_path_buf(),
        ok: true,
        trials_checked: 0,
        aborted_trials_checked: 0,
        interrupted_trials: 0,
        controls_recomputed: false,
        ticks_checked: 0,
        unreferenced_tick_files: unreferenced_tick_files(session_dir, &rows)?,
        belief_rows_checked: 0,
        belief_rows_unverified: 0,
        unreferenced_belief_rows: 0,
        first_mismatch: None,
        chain: crate::study::chain::verify(session_dir)
            .with_context(|| format!("cannot read {}'s chain", session_dir.display()))?,
    };
    report.ok = report.chain.problems.is_empty();
    if let Some(m) = check_plan(session_dir, &manifest, &rows)? {
        report.ok = false;
        report.first_mismatch = Some(m);
        return Ok(report);
    }
    // A session of a version before beliefs.csv has none to check.
    let beliefs = log::read_beliefs(session_dir)?;
    if let Some(b) = &beliefs {
        report.unreferenced_belief_rows = beliefs::unreferenced(b, &rows);
    }
    let mut drivers = controls::Drivers::of(session_dir, &manifest)?;
    drivers.robot &= recompute_controls;
    report.controls_recomputed = drivers.robot;
    // The block's completed trials so far: what its planner had seen (events and tick files).
    let mut histories: BTreeMap<&str, Vec<InteractionEvents>> = BTreeMap::new();
    let mut earlier: BTreeMap<&str, Vec<String>> = BTreeMap::new();
    for (index, row) in rows.iter().enumerate() {
        if row.status == Status::Interrupted {
            // Its ticks were lost with the process that crashed; nothing to re-simulate.
            report.interrupted_trials += 1;
            continue;
        }
        let check = trial::replay_trial(session_dir, &manifest, row)?;
        report.trials_checked += 1;
        report.aborted_trials_checked += (row.status == Status::Aborted) as usize;
        report.ticks_checked += check.ticks_checked;
        let mut mismatch = check.mismatch;
        if mismatch.is_none() && (drivers.robot || beliefs.is_some()) {
            // The checks that re-run the robot read the trial once.
            let block = manifest
                .block(&row.block)
                .context("the plan check found the block")?;
            let ticks = log::read_ticks(&session_dir.join(&row.tick_file))?;
            let world = crate::study::protocol::world_for(block);
            let mut rerun_belief = None;
            if drivers.robot {
                (mismatch, rerun_belief) = controls::check(
                    session_dir,
                    &manifest,
                    &drivers,
                    row,
                    block,
                    &world,
                    &ticks,
                    histories.get(row.block.as_str()).map_or(&[], Vec::as_slice),
                    earlier.get(row.block.as_str()).map_or(&[], Vec::as_slice),
                )?;
            }
            if mismatch.is_none()
                && let Some(logged) = &beliefs
            {
                let attempt = beliefs::Attempt {
                    rows: &rows,
                    index,
                    block,
                    world: &world,
                    ticks: &ticks,
                };
                let found = beliefs::check(session_dir, &manifest, logged, &attempt, rerun_belief)?;
                mismatch = found.mismatch;
                report.belief_rows_checked += found.checked;
                report.belief_rows_unverified += found.unverified;
            }
        }
        if let Some(m) = mismatch {
            report.ok = false;
            report.first_mismatch = Some(m);
            break;
        }
        if row.status == Status::Completed {
            histories
                .entry(row.block.as_str())
                .or_default()
                .push(row.events());
            earlier
                .entry(row.block.as_str())
                .or_default()
                .push(row.tick_file.clone());
        }
    }
    Ok(report)
}

/// trials.csv against the manifest's plan: the rows are its first trials in order, with no gap,
/// duplicate or moved row, and the columns the plan fixes are the plan's; a session that says it
/// completed has every trial.
fn check_plan(
    session_dir: &Path,
    manifest: &log::Manifest,
    rows: &[log::TrialRow],
) -> Result<Option<Mismatch>> {
    let study = &manifest.resolved;
    let order = Order::from_names(
        study,
        &manifest.condition_order,
        &manifest.block_order,
        manifest.latin_square_row,
    )?;
    let steps = plan::steps(study, &order);
    if let Some(p) = check::check_rows(
        study,
        &steps,
        manifest.seed,
        &manifest.participant,
        &manifest.session,
        rows,
    ) {
        let row = &rows[p.line - 2];
        let what = format!(
            "trials.csv line {} against the plan in manifest.json",
            p.line
        );
        return Ok(Some(file_mismatch(
            (p.row_trial, p.row_attempt, &row.tick_file),
            (&p.field, &p.logged, &p.expected),
            &what,
            &p.message,
        )));
    }
    let surveys = log::read_surveys(session_dir)?;
    if let Some(p) = check::check_surveys(
        study,
        &manifest.condition_order,
        &manifest.participant,
        &manifest.session,
        &surveys,
    ) {
        let what = format!(
            "surveys.csv line {} against the forms in manifest.json",
            p.line
        );
        return Ok(Some(file_mismatch(
            (0, 0, log::SURVEYS),
            (&p.field, &p.logged, &p.expected),
            &what,
            &p.message,
        )));
    }
    let planned = study.total_trials();
    let finished = check::finished_trials(rows);
    let complete = log::read_events(session_dir)?
        .iter()
        .any(|e| e.kind == "session_complete");
    if complete && finished < planned {
        let missing = finished + 1;
        return Ok(Some(Mismatch {
            trial: missing,
            attempt: 0,
            tick_file: String::new(),
            tick: None,
            field: "trial_overall".into(),
            logged: format!("{finished} trials"),
            replayed: format!("{planned} trials"),
            logged_bits: None,
            replayed_bits: None,
            note: Some(format!(
                "events.log says the session completed, but trials.csv ends after trial \
                 {finished}: trial {missing} and later are missing"
            )),
        }));
    }
    Ok(None)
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

/// A difference a whole-file check found (not a re-simulated tick): `at` is (trial, attempt,
/// file), `values` (field, logged, expected), `what` the line it was read from.
fn file_mismatch(
    at: (usize, u32, &str),
    values: (&str, &str, &str),
    what: &str,
    message: &str,
) -> Mismatch {
    Mismatch {
        trial: at.0,
        attempt: at.1,
        tick_file: at.2.to_string(),
        tick: None,
        field: values.0.to_string(),
        logged: values.1.to_string(),
        replayed: values.2.to_string(),
        logged_bits: None,
        replayed_bits: None,
        note: Some(format!("{what}: {message}")),
    }
}

//! Finding an unfinished session and where it stopped.
//!
//! What is finished is read back from the files themselves: a trial is finished when trials.csv
//! has its completed row (or its skipped one), a survey when surveys.csv has all its items, any
//! other step when events.log says `step_done`. The session continues at the step after the last
//! finished one, so nothing is run twice and nothing is skipped.

use super::check::{self, RowProblem, form_key};
use super::log::{self, Manifest, Status, SurveyRow};
use super::plan::Step;
use super::protocol::SCREENING;
use crate::influence::history::InteractionEvents;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Where a session stands.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Progress {
    /// Index of the first step to run.
    pub cursor: usize,
    /// Completed trials' events per block name, in trial order.
    pub histories: BTreeMap<String, Vec<InteractionEvents>>,
    /// Completed trials' tick files per block name, in trial order.
    pub tick_files: BTreeMap<String, Vec<String>>,
    /// Highest attempt logged per trial_overall (aborted attempts included).
    pub attempts: BTreeMap<usize, u32>,
    /// The trial at the cursor and its attempt, when events.log says that attempt began
    /// (`trial_start`) but trials.csv has no row of it: a crash cut it off.
    pub interrupted: Option<(usize, u32)>,
    /// The session clock where events.log ends (seconds), so that a resumed session's clock
    /// goes on from there.
    pub clock_s: f64,
}

impl Progress {
    /// Reads what the session's files say is finished. Refuses trials.csv when its rows are not
    /// the plan's first trials in order ([`check::check_rows`]): a row lost, duplicated, moved
    /// or edited would make the session skip or repeat a trial.
    pub fn read(dir: &Path, manifest: &Manifest, steps: &[Step]) -> anyhow::Result<Progress> {
        let study = &manifest.resolved;
        let trials = log::read_trials(dir)?;
        let surveys = log::read_surveys(dir)?;
        let events = log::read_events(dir)?;
        let clock_s = events
            .iter()
            .map(|e| e.clock_s)
            .filter(|c| c.is_finite())
            .fold(0.0, f64::max);
        let started: Vec<(usize, u32)> = events
            .iter()
            .filter(|e| e.kind == "trial_start")
            .filter_map(|e| parse_trial_start(&e.detail))
            .collect();
        // A step passed over (a passed screening's retries, practice drives after a criterion
        // was met) is as finished as one done.
        let done_keys: BTreeSet<String> = events
            .into_iter()
            .filter(|e| e.kind == "step_done" || e.kind == "step_skipped")
            .map(|e| e.detail)
            .collect();
        let practice = log::read_practice(dir)?;
        if let Some(p) = check::check_rows(
            study,
            steps,
            manifest.seed,
            &manifest.participant,
            &manifest.session,
            &trials,
        ) {
            anyhow::bail!("{}", damaged_trials_message(dir, &p));
        }
        if let Some(p) = check::check_surveys(
            study,
            &manifest.condition_order,
            &manifest.participant,
            &manifest.session,
            &surveys,
        ) {
            anyhow::bail!(
                "{} line {}: {} ({} is {:?}, expected {})\n  fix: surveys.csv was edited or \
                 damaged, so this session cannot resume without losing or repeating an answer; \
                 restore it from a backup",
                dir.join(log::SURVEYS).display(),
                p.line,
                p.message,
                p.field,
                p.logged,
                p.expected
            );
        }
        // Every logged attempt's tick file is whole: a planner that learns across trials reads
        // them back, and replay verifies them; a lost or cut one would only show up later.
        for row in trials.iter().filter(|r| r.status != Status::Interrupted) {
            let path = dir.join(&row.tick_file);
            let why = match log::read_ticks(&path) {
                Err(e) => Some(format!("{e:#}")),
                Ok(t) if t.len() != row.ticks as usize + 1 => Some(format!(
                    "{} has {} rows, but trials.csv says trial {} (attempt {}) ran {} ticks, so \
                     it should have {}",
                    path.display(),
                    t.len(),
                    row.trial_overall,
                    row.attempt,
                    row.ticks,
                    row.ticks + 1
                )),
                Ok(_) => None,
            };
            if let Some(why) = why {
                anyhow::bail!(
                    "the tick file of trial {} (attempt {}) is missing or damaged: {why}\n  fix: \
                     restore {} from a backup; without it this session cannot be resumed or \
                     verified (move {} away to start a new session)",
                    row.trial_overall,
                    row.attempt,
                    path.display(),
                    dir.display()
                );
            }
        }
        let mut finished_trials = BTreeSet::new();
        let mut attempts = BTreeMap::new();
        let mut histories: BTreeMap<String, Vec<InteractionEvents>> = BTreeMap::new();
        let mut tick_files: BTreeMap<String, Vec<String>> = BTreeMap::new();
        for row in &trials {
            let a = attempts.entry(row.trial_overall).or_insert(0);
            *a = (*a).max(row.attempt);
            if row.status == Status::Completed || row.abort_reason == "skip" {
                finished_trials.insert(row.trial_overall);
            }
            if row.status == Status::Completed {
                histories
                    .entry(row.block.clone())
                    .or_default()
                    .push(row.events());
                tick_files
                    .entry(row.block.clone())
                    .or_default()
                    .push(row.tick_file.clone());
            }
        }
        let answered = answered_items(&surveys);
        let is_done = |step: &Step| match step {
            Step::Trial(slot) => finished_trials.contains(&slot.trial_overall),
            Step::Survey {
                survey, condition, ..
            } => {
                let spec = &study.surveys[*survey];
                let key = (
                    spec.name.clone(),
                    study.conditions[*condition].name.clone(),
                    0,
                );
                done_keys.contains(&step.key(study))
                    || answered
                        .get(&key)
                        .is_some_and(|got| spec.items.iter().all(|i| got.contains(&i.id)))
            }
            Step::Demographics => {
                done_keys.contains("demographics")
                    || answered.contains_key(&("demographics".to_string(), String::new(), 0))
            }
            // Its answers logged: the decision they make is made again (Session::settle).
            Step::Screening { attempt } => {
                done_keys.contains(&step.key(study))
                    || answered.contains_key(&(
                        SCREENING.to_string(),
                        String::new(),
                        *attempt as usize,
                    ))
            }
            // Its row logged: the drive is over (the criterion's decision, Session::settle).
            Step::Practice { block, trial, .. } => {
                done_keys.contains(&step.key(study))
                    || practice.iter().any(|r| {
                        r.block == study.practice[*block].name
                            && r.drive == *trial
                            && (r.status == Status::Completed || r.abort_reason == "skip")
                    })
            }
            other => done_keys.contains(&other.key(study)),
        };
        let cursor = steps.iter().rposition(is_done).map_or(0, |i| i + 1);
        let interrupted = match steps.get(cursor) {
            Some(Step::Trial(slot)) => {
                let t = slot.trial_overall;
                let logged = attempts.get(&t).copied().unwrap_or(0);
                started
                    .iter()
                    .filter(|(st, a)| *st == t && *a > logged)
                    .map(|&(_, a)| a)
                    .max()
                    .map(|a| (t, a))
            }
            _ => None,
        };
        Ok(Progress {
            cursor,
            histories,
            tick_files,
            attempts,
            interrupted,
            clock_s,
        })
    }
}

/// A kill while a form's answers were appended leaves the form's first rows without the rest
/// (its step was not marked done, so it is asked again). Removes those rows from the end of
/// surveys.csv, so that the form is answered once, whole. Returns how many rows went.
pub fn drop_incomplete_last_form(
    dir: &Path,
    study: &super::protocol::Study,
) -> anyhow::Result<usize> {
    let path = dir.join(log::SURVEYS);
    let rows = match log::read_surveys(dir) {
        Ok(r) => r,
        Err(_) => return Ok(0), // reported by the checks that follow
    };
    let Some(last) = rows.last() else {
        return Ok(0);
    };
    let tail = rows
        .iter()
        .rev()
        .take_while(|r| form_key(r) == form_key(last))
        .count();
    let expected = if last.block == "demographics" {
        study.demographics.as_ref().map_or(0, |d| d.fields.len())
    } else if last.block == SCREENING {
        study.screening.as_ref().map_or(0, |s| s.questions.len())
    } else {
        study
            .surveys
            .iter()
            .find(|s| s.name == last.block)
            .map_or(0, |s| s.items.len())
    };
    let key = if last.block == "demographics" {
        "demographics".to_string()
    } else if last.block == SCREENING {
        format!("screening:{}", last.condition_position)
    } else {
        format!("survey:{}:{}", last.block, last.condition)
    };
    let marked_done = log::read_events(dir)?
        .iter()
        .any(|e| e.kind == "step_done" && e.detail == key);
    // A form whose step was finished lost its lines later: that is damage, refused (not cut).
    if tail >= expected || marked_done {
        return Ok(0);
    }
    // Where the first row to drop starts (a free-text answer may hold line breaks, so rows are
    // found by the CSV reader, not by counting lines).
    let keep = rows.len() - tail;
    let mut reader = csv::Reader::from_path(&path)?;
    reader.headers()?;
    let mut record = csv::StringRecord::new();
    let mut cut = std::fs::metadata(&path)?.len();
    for i in 0..=keep {
        let at = reader.position().byte();
        if !reader.read_record(&mut record)? {
            break;
        }
        if i == keep {
            cut = at;
        }
    }
    log::SessionLog {
        dir: dir.to_path_buf(),
    }
    .cut(log::SURVEYS, cut)?;
    Ok(tail)
}

/// The detail of a `trial_start` event, "trial:N attempt A".
pub fn trial_start_detail(trial_overall: usize, attempt: u32) -> String {
    format!("trial:{trial_overall} attempt {attempt}")
}

fn parse_trial_start(detail: &str) -> Option<(usize, u32)> {
    let rest = detail.strip_prefix("trial:")?;
    let (t, a) = rest.split_once(" attempt ")?;
    Some((t.parse().ok()?, a.trim().parse().ok()?))
}

/// What resume (and replay) say about a trials.csv that does not fit the plan.
pub fn damaged_trials_message(dir: &Path, p: &RowProblem) -> String {
    format!(
        "{} line {}: {} ({} is {}, the plan says {})\n  fix: trials.csv was edited or damaged, \
         so this session cannot resume without skipping or repeating trial {}; restore trials.csv \
         from a backup, or run `influence-sim repair {}` to see what can be rebuilt",
        dir.join(log::TRIALS).display(),
        p.line,
        p.message,
        p.field,
        p.logged,
        p.expected,
        p.trial,
        dir.display()
    )
}

/// A folder under the participant's that holds session data (logged trials, answers or events)
/// but no manifest.json: a session whose manifest was lost. Without it the session cannot be
/// resumed; starting a new one would orphan the trials already run.
pub fn damaged_session_dirs(out_root: &Path, study: &str, participant: &str) -> Vec<PathBuf> {
    let base = out_root.join(study).join(participant);
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&base)
        .map(|rd| {
            rd.flatten()
                .map(|e| e.path())
                .filter(|p| p.is_dir() && !p.join(log::MANIFEST).is_file() && has_data(p))
                .collect()
        })
        .unwrap_or_default();
    dirs.sort();
    dirs
}

/// More than a session's creation writes before its manifest (the CSV headers, an empty
/// events.log and ticks/ folder).
fn has_data(dir: &Path) -> bool {
    let lines = |name: &str| {
        std::fs::read(dir.join(name)).map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count())
    };
    let ticks = std::fs::read_dir(dir.join(log::TICKS)).map_or(0, |d| d.count());
    lines(log::TRIALS) > 1
        || lines(log::SURVEYS) > 1
        || std::fs::metadata(dir.join(log::EVENTS)).is_ok_and(|m| m.len() > 0)
        || ticks > 0
}

/// Refuses to start or resume while the participant has a session folder without a manifest.
pub fn refuse_damaged(out_root: &Path, study: &str, participant: &str) -> anyhow::Result<()> {
    if let Some(dir) = damaged_session_dirs(out_root, study, participant).first() {
        anyhow::bail!(
            "{} holds session data of participant {participant} but no {}, so it cannot be \
             resumed, and a new session would leave its trials behind\n  fix: run \
             `influence-sim repair {} --protocol PROTOCOL` (with the --seed and --planner the \
             session was started with, if any) to rebuild the manifest, then start again; or \
             move the folder out of {} to start a new session",
            dir.display(),
            log::MANIFEST,
            dir.display(),
            out_root.join(study).join(participant).display()
        );
    }
    Ok(())
}

/// The session ran to its end (`session_complete` in events.log).
pub fn is_complete(session_dir: &Path) -> bool {
    has_event(session_dir, "session_complete")
}

/// The participant was screened out in this session (a failed screening, or practice short of
/// its criterion with `on_fail = "end"`): it is over (nothing to resume) and uses no
/// Latin-square slot, but starting the participant again needs the operator's confirmation, as
/// for a completed session.
pub fn is_screened_out(session_dir: &Path) -> bool {
    has_event(session_dir, "screened_out")
}

/// How an ended session of [`find_completed`] ended, as a sentence's verb: "has already
/// completed" or "was screened out of" (followed by the study).
pub fn ended_as(session_dir: &Path) -> &'static str {
    match is_screened_out(session_dir) {
        true => "was screened out of",
        false => "has already completed",
    }
}

/// The participant declined consent in this session: it is over (nothing to resume) but not
/// completed (it uses no Latin-square slot and needs no confirmation to start again).
pub fn is_declined(session_dir: &Path) -> bool {
    has_event(session_dir, "consent_declined")
}

fn has_event(session_dir: &Path, kind: &str) -> bool {
    log::read_events(session_dir)
        .map(|ev| ev.iter().any(|e| e.kind == kind))
        .unwrap_or(false)
}

/// Session folders of a participant, oldest first (folder names are start times).
fn sessions(out_root: &Path, study: &str, participant: &str) -> Vec<PathBuf> {
    let base = out_root.join(study).join(participant);
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&base)
        .map(|rd| {
            rd.flatten()
                .map(|e| e.path())
                .filter(|p| p.join(log::MANIFEST).is_file())
                .collect()
        })
        .unwrap_or_default();
    dirs.sort();
    dirs
}

/// The participant's most recent unfinished session of this study, if any.
pub fn find_unfinished(out_root: &Path, study: &str, participant: &str) -> Option<PathBuf> {
    sessions(out_root, study, participant)
        .into_iter()
        .rev()
        .find(|d| !is_complete(d) && !is_declined(d) && !is_screened_out(d))
}

/// The participant's most recent completed (or screened-out) session of this study, if any:
/// starting another needs the operator's explicit confirmation (a second session for one ID is
/// rarely intended).
pub fn find_completed(out_root: &Path, study: &str, participant: &str) -> Option<PathBuf> {
    sessions(out_root, study, participant)
        .into_iter()
        .rev()
        .find(|d| is_complete(d) || is_screened_out(d))
}

/// Latin-square rows of the study's completed sessions (a slot counts as used only when its
/// session completes).
pub fn completed_rows(out_root: &Path, study: &str) -> Vec<usize> {
    let Ok(rd) = std::fs::read_dir(out_root.join(study)) else {
        return vec![];
    };
    let mut participants: Vec<PathBuf> = rd.flatten().map(|e| e.path()).collect();
    participants.sort();
    participants
        .iter()
        .filter_map(|p| p.file_name()?.to_str().map(str::to_string))
        .flat_map(|p| sessions(out_root, study, &p))
        .filter(|d| is_complete(d))
        .filter_map(|d| log::read_manifest(&d).ok()?.latin_square_row)
        .map(|r| r as usize)
        .collect()
}

/// Items already answered, by form: (survey block, condition, try) with the try only for the
/// screening form (its `condition_position`; 0 for every other form).
fn answered_items(rows: &[SurveyRow]) -> BTreeMap<(String, String, usize), BTreeSet<String>> {
    let mut out: BTreeMap<(String, String, usize), BTreeSet<String>> = BTreeMap::new();
    for r in rows {
        out.entry(form_key(r)).or_default().insert(r.item.clone());
    }
    out
}

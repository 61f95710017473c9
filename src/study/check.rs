//! Is trials.csv the plan's trials, in order? Resume and replay both ask before they trust it.
//!
//! A session writes its trials strictly in the plan's order: each trial's attempts (aborted ones
//! first, numbered 1, 2, ...) and then its completed or skipped row, before the next trial's
//! first row. So the rows must be a prefix of the plan with no gap, no trial twice and no row out
//! of order, and every column the plan fixes (block, condition, scene, positions, seed, planner)
//! must be the plan's. A row deleted, duplicated, moved or edited breaks one of these.

use super::log::{Status, SurveyRow, TrialRow};
use super::plan::{Step, TrialSlot, block_of};
use super::protocol::{SCREENING, Study, SurveyItem, SurveySpec};
use std::collections::{BTreeMap, BTreeSet};

/// The first row that does not fit the plan.
#[derive(Clone, Debug, PartialEq)]
pub struct RowProblem {
    /// Line in trials.csv (the header is line 1).
    pub line: usize,
    /// The trial the plan expects at this point (what is missing, or what the row should be).
    pub trial: usize,
    /// The row's `trial_overall` and `attempt`.
    pub row_trial: usize,
    pub row_attempt: u32,
    /// The trials.csv column that is wrong.
    pub field: String,
    pub logged: String,
    pub expected: String,
    /// What is wrong, in words.
    pub message: String,
}

/// Why a trial can stop without completing.
pub const ABORT_REASONS: &[&str] = &["redo", "skip", "quit"];

/// The rows' trials must be the plan's first ones, in order, without a gap or a duplicate.
/// `participant` and `session` are the session's (from its manifest).
pub fn check_rows(
    study: &Study,
    steps: &[Step],
    seed: u64,
    participant: &str,
    session: &str,
    rows: &[TrialRow],
) -> Option<RowProblem> {
    let slots: Vec<TrialSlot> = steps
        .iter()
        .filter_map(|s| match s {
            Step::Trial(slot) => Some(*slot),
            _ => None,
        })
        .collect();
    // The next trial the plan runs, and the attempts its rows have used so far.
    let mut next = 1usize;
    let mut attempts = 0u32;
    for (i, row) in rows.iter().enumerate() {
        let line = i + 2;
        let problem = |field: &str, logged: String, expected: String, message: String| {
            Some(RowProblem {
                line,
                trial: next,
                row_trial: row.trial_overall,
                row_attempt: row.attempt,
                field: field.into(),
                logged,
                expected,
                message,
            })
        };
        let t = row.trial_overall;
        if t == 0 || t > slots.len() {
            return problem(
                "trial_overall",
                t.to_string(),
                next.to_string(),
                format!("the plan has trials 1 to {}", slots.len()),
            );
        }
        if t < next {
            return problem(
                "trial_overall",
                t.to_string(),
                next.to_string(),
                format!("trial {t} appears again after it was finished (a duplicated row)"),
            );
        }
        if t > next {
            return problem(
                "trial_overall",
                t.to_string(),
                next.to_string(),
                format!(
                    "trial {next} is missing: it has no completed row, yet a row of trial {t} \
                     follows"
                ),
            );
        }
        let slot = slots[next - 1];
        if row.attempt != attempts + 1 {
            return problem(
                "attempt",
                row.attempt.to_string(),
                (attempts + 1).to_string(),
                format!(
                    "trial {t}'s attempts must be numbered 1, 2, ... in order (a row lost, \
                     duplicated or moved)"
                ),
            );
        }
        let block = block_of(study, &slot);
        let cond = &study.conditions[slot.condition];
        let planner = block.planner.as_ref().map_or("none", |p| p.name.as_str());
        let fixed: [(&str, String, String); 10] = [
            ("participant", row.participant.clone(), participant.into()),
            ("session", row.session.clone(), session.into()),
            ("block", row.block.clone(), block.name.clone()),
            ("condition", row.condition.clone(), cond.name.clone()),
            (
                "environment",
                row.environment.clone(),
                block.scene.name().into(),
            ),
            (
                "trial_in_block",
                row.trial_in_block.to_string(),
                slot.trial_in_block.to_string(),
            ),
            (
                "condition_position",
                row.condition_position.to_string(),
                slot.condition_position.to_string(),
            ),
            (
                "block_position",
                row.block_position.to_string(),
                slot.block_position.to_string(),
            ),
            (
                "seed",
                row.seed.to_string(),
                crate::seed::trial(seed, participant, t).to_string(),
            ),
            ("planner", row.planner.clone(), planner.into()),
        ];
        for (field, logged, expected) in fixed {
            if logged != expected {
                return problem(
                    field,
                    logged,
                    expected,
                    format!("trial {t}'s {field} is not the plan's"),
                );
            }
        }
        let reason_ok = match row.status {
            Status::Completed | Status::Interrupted => row.abort_reason.is_empty(),
            Status::Aborted => ABORT_REASONS.contains(&row.abort_reason.as_str()),
        };
        if !reason_ok {
            return problem(
                "abort_reason",
                row.abort_reason.clone(),
                match row.status {
                    Status::Completed | Status::Interrupted => "(empty)".into(),
                    Status::Aborted => ABORT_REASONS.join(" or "),
                },
                format!("a {:?} row cannot have this abort_reason", row.status),
            );
        }
        let expected_file = match row.status {
            Status::Completed => format!("{}/trial_{t:03}.csv", super::log::TICKS),
            Status::Aborted => {
                format!(
                    "{}/trial_{t:03}_aborted_{}.csv",
                    super::log::TICKS,
                    row.attempt
                )
            }
            Status::Interrupted => String::new(),
        };
        if row.tick_file != expected_file {
            return problem(
                "tick_file",
                row.tick_file.clone(),
                expected_file,
                format!("trial {t}'s tick file is not the one the session writes"),
            );
        }
        let finished = row.status == Status::Completed || row.abort_reason == "skip";
        if finished {
            next += 1;
            attempts = 0;
        } else {
            attempts = row.attempt;
        }
    }
    None
}

/// How many trials the rows finish (completed or skipped), assuming [`check_rows`] passed.
pub fn finished_trials(rows: &[TrialRow]) -> usize {
    rows.iter()
        .filter(|r| r.status == Status::Completed || r.abort_reason == "skip")
        .count()
}

/// The first surveys.csv row that does not fit the plan.
#[derive(Clone, Debug, PartialEq)]
pub struct SurveyProblem {
    /// Line in surveys.csv (the header is line 1); for a form left incomplete, its last line.
    pub line: usize,
    pub field: String,
    pub logged: String,
    pub expected: String,
    pub message: String,
}

/// surveys.csv against the plan: every row belongs to the session, names a form of the plan
/// (`demographics`, or a survey after a condition that asks for it, at the condition's position
/// in this participant's order) and one of its items, once; every response is one the form
/// accepts; and every form is complete (a form is appended in one write, so a form with some of
/// its answers means a line was lost).
pub fn check_surveys(
    study: &Study,
    condition_order: &[String],
    participant: &str,
    session: &str,
    rows: &[SurveyRow],
) -> Option<SurveyProblem> {
    let mut seen: BTreeMap<(String, String, usize), BTreeSet<String>> = BTreeMap::new();
    let mut last_line: BTreeMap<(String, String, usize), usize> = BTreeMap::new();
    for (i, row) in rows.iter().enumerate() {
        let line = i + 2;
        let problem = |field: &str, logged: &str, expected: String, message: String| {
            Some(SurveyProblem {
                line,
                field: field.into(),
                logged: logged.into(),
                expected,
                message,
            })
        };
        if row.participant != participant {
            return problem(
                "participant",
                &row.participant,
                participant.into(),
                "the row is of another participant".into(),
            );
        }
        if row.session != session {
            return problem(
                "session",
                &row.session,
                session.into(),
                "the row is of another session".into(),
            );
        }
        if !(row.response_time_s.is_finite() && row.response_time_s >= 0.0) {
            return problem(
                "response_time_s",
                &row.response_time_s.to_string(),
                "a time of 0 s or more".into(),
                "not a response time".into(),
            );
        }
        let valid: Result<(), String> = if row.block == SCREENING {
            match &study.screening {
                None => Err("the protocol has no screening form".into()),
                Some(_) if !row.condition.is_empty() => {
                    Err("a screening answer belongs to no condition".into())
                }
                Some(sc) if !(1..=1 + sc.retries as usize).contains(&row.condition_position) => {
                    Err(format!(
                        "a screening answer's condition_position is its try, 1 to {}, not {}",
                        1 + sc.retries,
                        row.condition_position
                    ))
                }
                Some(sc) => match sc.questions.iter().find(|q| q.id == row.item) {
                    None => Err(format!("the screening form has no question '{}'", row.item)),
                    Some(q) => answer_ok(&sc.as_survey(), q, &row.response),
                },
            }
        } else if row.block == "demographics" {
            match &study.demographics {
                None => Err("the protocol has no demographics form".into()),
                Some(_) if !row.condition.is_empty() || row.condition_position != 0 => {
                    Err("a demographics answer belongs to no condition".into())
                }
                Some(d) => match d.fields.iter().find(|f| f.id == row.item) {
                    None => Err(format!("the demographics form has no field '{}'", row.item)),
                    Some(f) => answer_ok(&d.as_survey(), f, &row.response),
                },
            }
        } else {
            let pos = condition_order.iter().position(|c| *c == row.condition);
            let cond = study.conditions.iter().find(|c| c.name == row.condition);
            let survey = cond.and_then(|c| c.survey).map(|s| &study.surveys[s]);
            match (pos, survey) {
                (None, _) => Err(format!("the session has no condition '{}'", row.condition)),
                (_, None) => Err(format!("condition '{}' asks no survey", row.condition)),
                (Some(_), Some(s)) if s.name != row.block => Err(format!(
                    "condition '{}' asks survey '{}', not '{}'",
                    row.condition, s.name, row.block
                )),
                (Some(p), Some(_)) if p + 1 != row.condition_position => Err(format!(
                    "condition '{}' is at position {} of this participant's order, not {}",
                    row.condition,
                    p + 1,
                    row.condition_position
                )),
                (Some(_), Some(s)) => match s.items.iter().find(|it| it.id == row.item) {
                    None => Err(format!("survey '{}' has no item '{}'", s.name, row.item)),
                    Some(item) => answer_ok(s, item, &row.response),
                },
            }
        };
        if let Err(message) = valid {
            return problem(
                "response",
                &row.response,
                "an answer of the form".into(),
                message,
            );
        }
        let key = form_key(row);
        if !seen
            .entry(key.clone())
            .or_default()
            .insert(row.item.clone())
        {
            return problem(
                "item",
                &row.item,
                "each item once".into(),
                format!("item '{}' of {} is answered twice", row.item, row.block),
            );
        }
        last_line.insert(key, line);
    }
    for (key, items) in &seen {
        let (block, condition, _) = key;
        let expected: Vec<&str> = if block == SCREENING {
            study
                .screening
                .iter()
                .flat_map(|s| s.questions.iter().map(|q| q.id.as_str()))
                .collect()
        } else if block == "demographics" {
            study
                .demographics
                .iter()
                .flat_map(|d| d.fields.iter().map(|f| f.id.as_str()))
                .collect()
        } else {
            study
                .surveys
                .iter()
                .filter(|s| &s.name == block)
                .flat_map(|s| s.items.iter().map(|i| i.id.as_str()))
                .collect()
        };
        if let Some(missing) = expected.iter().find(|id| !items.contains(**id)) {
            return Some(SurveyProblem {
                line: last_line[key],
                field: "item".into(),
                logged: format!("{} of {} answers", items.len(), expected.len()),
                expected: format!("{} answers", expected.len()),
                message: format!(
                    "the answer to item '{missing}' of {block}{} is missing (a form is written \
                     whole, so a line was lost)",
                    if condition.is_empty() {
                        String::new()
                    } else {
                        format!(" after condition '{condition}'")
                    }
                ),
            });
        }
    }
    None
}

/// A logged answer the form would have accepted: empty only for an optional item.
fn answer_ok(form: &SurveySpec, item: &SurveyItem, response: &str) -> Result<(), String> {
    if response.is_empty() {
        return match item.optional {
            true => Ok(()),
            false => Err(format!("item '{}' of {} is required", item.id, form.name)),
        };
    }
    super::survey::check_answer(item, form.scale_of(item), response).map_err(|why| {
        format!(
            "item '{}' of {}: the answer {why}, not {response:?}",
            item.id, form.name
        )
    })
}

/// The form a survey row belongs to: (survey block, condition, try), the try only for the
/// screening form, whose tries share a block and condition.
pub fn form_key(r: &SurveyRow) -> (String, String, usize) {
    let attempt = match r.block == SCREENING {
        true => r.condition_position,
        false => 0,
    };
    (r.block.clone(), r.condition.clone(), attempt)
}

//! Survey screens as data: Likert items (1..=scale, labelled ends, nothing pre-selected, every
//! item required) and the demographics form, with response times.
//!
//! The GUI draws these and forwards clicks; whether the participant may continue is decided here,
//! so the rule "no unanswered item" holds in every front end and is tested without a window.

use super::protocol::{DemographicField, Demographics, FieldKind, SurveySpec};
use serde::{Deserialize, Serialize};

/// One answered item, ready for surveys.csv.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Answer {
    pub item: String,
    pub response: String,
    /// Seconds from the screen appearing to the item's last change.
    pub response_time_s: f64,
}

/// Why a survey screen cannot be left yet.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SurveyError {
    #[error("please answer every question before continuing (unanswered: {})", .0.join(", "))]
    Unanswered(Vec<String>),
    /// `item` is the question as the participant reads it (its text, not its id).
    #[error("{item} {why} (not '{value}')")]
    Invalid {
        item: String,
        value: String,
        why: String,
    },
    #[error("there is no item number {0}")]
    NoSuchItem(usize),
}

/// A Likert survey in progress.
#[derive(Clone, Debug, PartialEq)]
pub struct SurveyForm {
    pub spec: SurveySpec,
    /// The condition the survey is about ("" if none).
    pub condition: String,
    /// None until the participant picks a point: no default is pre-selected.
    pub answers: Vec<Option<u8>>,
    /// Session clock when each item last changed.
    pub answered_at: Vec<Option<f64>>,
    /// Session clock when the screen appeared.
    pub shown_at: f64,
    /// The last refusal, for the screen to show.
    pub error: Option<SurveyError>,
}

impl SurveyForm {
    pub fn new(spec: SurveySpec, condition: String, shown_at: f64) -> Self {
        let n = spec.items.len();
        SurveyForm {
            spec,
            condition,
            answers: vec![None; n],
            answered_at: vec![None; n],
            shown_at,
            error: None,
        }
    }

    /// The participant picks `value` (1..=scale) for item `item`.
    pub fn select(&mut self, item: usize, value: u8, now: f64) -> Result<(), SurveyError> {
        let spec_item = self
            .spec
            .items
            .get(item)
            .ok_or(SurveyError::NoSuchItem(item))?;
        if !(1..=self.spec.scale).contains(&value) {
            return Err(SurveyError::Invalid {
                item: spec_item.id.clone(),
                value: value.to_string(),
                why: format!("must be from 1 to {}", self.spec.scale),
            });
        }
        self.answers[item] = Some(value);
        self.answered_at[item] = Some(now);
        self.error = None;
        Ok(())
    }

    pub fn unanswered(&self) -> Vec<String> {
        self.spec
            .items
            .iter()
            .zip(&self.answers)
            .filter(|(_, a)| a.is_none())
            .map(|(i, _)| i.id.clone())
            .collect()
    }

    pub fn can_continue(&self) -> bool {
        self.answers.iter().all(Option::is_some)
    }

    /// The answers, or the reason the screen cannot be left (also kept in `error`).
    pub fn submit(&mut self) -> Result<Vec<Answer>, SurveyError> {
        let answers = self.spec.items.iter().enumerate().map(|(i, item)| {
            let response = self.answers[i].unwrap_or_default().to_string();
            answer(&item.id, response, self.answered_at[i], self.shown_at)
        });
        submit_answers(self.unanswered(), answers, &mut self.error)
    }
}

/// The demographics form in progress; answers are text as typed or the chosen option.
#[derive(Clone, Debug, PartialEq)]
pub struct DemographicsForm {
    pub spec: Demographics,
    pub values: Vec<Option<String>>,
    pub answered_at: Vec<Option<f64>>,
    pub shown_at: f64,
    pub error: Option<SurveyError>,
}

impl DemographicsForm {
    pub fn new(spec: Demographics, shown_at: f64) -> Self {
        let n = spec.fields.len();
        DemographicsForm {
            spec,
            values: vec![None; n],
            answered_at: vec![None; n],
            shown_at,
            error: None,
        }
    }

    /// Sets field `field`; an empty string clears it. Values are checked against the field.
    pub fn set(&mut self, field: usize, value: &str, now: f64) -> Result<(), SurveyError> {
        let f = self
            .spec
            .fields
            .get(field)
            .ok_or(SurveyError::NoSuchItem(field))?;
        let value = value.trim();
        if value.is_empty() {
            self.values[field] = None;
            return Ok(());
        }
        check_field(f, value)?;
        self.values[field] = Some(value.to_string());
        self.answered_at[field] = Some(now);
        self.error = None;
        Ok(())
    }

    pub fn unanswered(&self) -> Vec<String> {
        self.spec
            .fields
            .iter()
            .zip(&self.values)
            .filter(|(f, v)| !f.optional && v.is_none())
            .map(|(f, _)| f.text.clone())
            .collect()
    }

    pub fn submit(&mut self) -> Result<Vec<Answer>, SurveyError> {
        let answers = self.spec.fields.iter().enumerate().map(|(i, f)| {
            let response = self.values[i].clone().unwrap_or_default();
            answer(&f.id, response, self.answered_at[i], self.shown_at)
        });
        submit_answers(self.unanswered(), answers, &mut self.error)
    }
}

/// One answer; its response time runs from when the screen was shown to the item's last answer
/// (0 for an optional item never answered).
fn answer(id: &str, response: String, answered_at: Option<f64>, shown_at: f64) -> Answer {
    Answer {
        item: id.to_string(),
        response,
        response_time_s: answered_at.unwrap_or(shown_at) - shown_at,
    }
}

/// The answers, or, while required items are `missing`, the reason the screen cannot be left
/// (also kept in `error`, for the screen to show).
fn submit_answers(
    missing: Vec<String>,
    answers: impl Iterator<Item = Answer>,
    error: &mut Option<SurveyError>,
) -> Result<Vec<Answer>, SurveyError> {
    if !missing.is_empty() {
        let e = SurveyError::Unanswered(missing);
        *error = Some(e.clone());
        return Err(e);
    }
    Ok(answers.collect())
}

pub(crate) fn check_field(f: &DemographicField, value: &str) -> Result<(), SurveyError> {
    // A long paste is not echoed in full.
    let shown: String = value.chars().take(40).collect();
    let bad = |why: String| SurveyError::Invalid {
        item: f.text.clone(),
        value: shown.clone(),
        why,
    };
    match &f.kind {
        FieldKind::Number { min, max } => {
            let x: f64 = value
                .parse()
                .map_err(|_| bad("must be a number".to_string()))?;
            if !(x.is_finite() && *min <= x && x <= *max) {
                return Err(bad(format!("must be between {min} and {max}")));
            }
        }
        FieldKind::Choice { options } => {
            if !options.iter().any(|o| o == value) {
                return Err(bad(format!("must be one of: {}", options.join(", "))));
            }
        }
        FieldKind::Text => {
            if value.len() > 200 || value.contains(['\n', '\r']) {
                return Err(bad("must be one line of at most 200 characters".to_string()));
            }
        }
    }
    Ok(())
}

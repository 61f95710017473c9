//! Survey screens as data: a form of questions (Likert, choice, multi, text, number, slider; the
//! demographics form is one too), nothing pre-selected, every question required unless
//! `optional`, with response times.
//!
//! The GUI draws these and forwards clicks and keys; whether an answer is valid and whether the
//! participant may continue is decided here, so the rules hold in every front end and are tested
//! without a window. Every answer is held as the text surveys.csv logs ([`check_answer`] is
//! also what resume and replay check a logged answer with).

use super::protocol::{Demographics, FieldKind, MULTI_SEPARATOR, SurveyItem, SurveySpec};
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

/// A form in progress: a survey after a condition, or the demographics form.
#[derive(Clone, Debug, PartialEq)]
pub struct SurveyForm {
    pub spec: SurveySpec,
    /// The condition the survey is about ("" if none).
    pub condition: String,
    /// Each item's answer as logged; None until the participant gives one (nothing is
    /// pre-selected).
    pub values: Vec<Option<String>>,
    /// Session clock when each item last changed.
    pub answered_at: Vec<Option<f64>>,
    /// Session clock when the screen appeared: when the form was entered, until a front end
    /// reports the first frame that showed it ([`SurveyForm::shown`]).
    pub shown_at: f64,
    /// A front end has reported the first frame that showed the form.
    pub seen: bool,
    /// The last refusal, for the screen to show.
    pub error: Option<SurveyError>,
}

/// The demographics form is a form of questions like any survey (`spec.name` "demographics").
pub type DemographicsForm = SurveyForm;

impl SurveyForm {
    pub fn new(spec: SurveySpec, condition: String, shown_at: f64) -> Self {
        let n = spec.items.len();
        SurveyForm {
            spec,
            condition,
            values: vec![None; n],
            answered_at: vec![None; n],
            shown_at,
            seen: false,
            error: None,
        }
    }

    /// The first frame that showed the form was drawn at session clock `now`: response times
    /// count from here. Later frames change nothing.
    pub fn shown(&mut self, now: f64) {
        if !std::mem::replace(&mut self.seen, true) && self.answered_at.iter().all(Option::is_none)
        {
            self.shown_at = now;
        }
    }

    /// The demographics form, shown at `shown_at`.
    pub fn demographics(d: &Demographics, shown_at: f64) -> Self {
        Self::new(d.as_survey(), String::new(), shown_at)
    }

    /// The participant picks point `value` (1..=scale) of Likert item `item`.
    pub fn select(&mut self, item: usize, value: u8, now: f64) -> Result<(), SurveyError> {
        self.set(item, &value.to_string(), now)
    }

    /// Sets item `item` to `value` (as logged: a Likert point, an option, options joined by
    /// `|`, text, a number); an empty value clears it. A value the item refuses changes nothing.
    pub fn set(&mut self, item: usize, value: &str, now: f64) -> Result<(), SurveyError> {
        let spec_item = self
            .spec
            .items
            .get(item)
            .ok_or(SurveyError::NoSuchItem(item))?;
        let value = normalise(value);
        if value.is_empty() {
            if self.values[item].take().is_some() {
                self.answered_at[item] = Some(now);
            }
            return Ok(());
        }
        check_answer(spec_item, self.spec.scale_of(spec_item), &value).map_err(|why| {
            SurveyError::Invalid {
                item: spec_item.text.clone(),
                value: value.chars().take(40).collect(),
                why,
            }
        })?;
        self.values[item] = Some(value);
        self.answered_at[item] = Some(now);
        self.error = None;
        Ok(())
    }

    /// Item `item`'s Likert point, if it is a Likert item and answered.
    pub fn likert(&self, item: usize) -> Option<u8> {
        self.values.get(item)?.as_deref()?.parse().ok()
    }

    /// A number or slider item's value, if answered.
    pub fn number(&self, item: usize) -> Option<f64> {
        self.values.get(item)?.as_deref()?.parse().ok()
    }

    /// The options chosen in a choice or multi item (none when unanswered).
    pub fn chosen(&self, item: usize) -> Vec<&str> {
        match self.values.get(item).and_then(Option::as_deref) {
            Some(v) if matches!(self.spec.items[item].kind, FieldKind::Multi { .. }) => {
                v.split(MULTI_SEPARATOR).collect()
            }
            Some(v) => vec![v],
            None => Vec::new(),
        }
    }

    /// The multi item's answer with option `option` (0-based) added or removed, in the options'
    /// order ("" when none is left).
    pub fn toggled(&self, item: usize, option: usize) -> String {
        let FieldKind::Multi {
            options, exclusive, ..
        } = &self.spec.items[item].kind
        else {
            return String::new();
        };
        let mut on: Vec<bool> = options
            .iter()
            .map(|o| self.chosen(item).contains(&o.as_str()))
            .collect();
        if let Some(b) = on.get_mut(option) {
            *b = !*b;
            // Ticking an option that stands alone clears the others; ticking another clears it.
            let alone = |k: usize| exclusive.contains(&options[k]);
            if *b {
                let this_alone = alone(option);
                for (k, o) in on.iter_mut().enumerate() {
                    if k != option && (this_alone || alone(k)) {
                        *o = false;
                    }
                }
            }
        }
        let picked: Vec<&str> = options
            .iter()
            .zip(on)
            .filter(|(_, b)| *b)
            .map(|(o, _)| o.as_str())
            .collect();
        picked.join(&MULTI_SEPARATOR.to_string())
    }

    /// The required items not answered yet, as the participant knows them (the short name
    /// where the protocol gives one, else the start of the question).
    pub fn unanswered(&self) -> Vec<String> {
        self.spec
            .items
            .iter()
            .zip(&self.values)
            .filter(|(item, v)| !item.optional && v.is_none())
            .map(|(item, _)| match &item.short {
                Some(s) => s.clone(),
                None if item.text.chars().count() > 40 => {
                    format!(
                        "{}...",
                        item.text.chars().take(40).collect::<String>().trim_end()
                    )
                }
                None => item.text.clone(),
            })
            .collect()
    }

    pub fn can_continue(&self) -> bool {
        self.unanswered().is_empty()
    }

    /// The answers (an optional item left out is logged empty), or the reason the screen cannot
    /// be left (also kept in `error`).
    pub fn submit(&mut self) -> Result<Vec<Answer>, SurveyError> {
        let missing = self.unanswered();
        if !missing.is_empty() {
            let e = SurveyError::Unanswered(missing);
            self.error = Some(e.clone());
            return Err(e);
        }
        Ok(self
            .spec
            .items
            .iter()
            .enumerate()
            .map(|(i, item)| Answer {
                item: item.id.clone(),
                response: self.values[i].clone().unwrap_or_default(),
                // From the screen appearing to the last change (0 for an optional item never
                // answered).
                response_time_s: self.answered_at[i].unwrap_or(self.shown_at) - self.shown_at,
            })
            .collect())
    }
}

/// The value as it is kept: line breaks as `\n`, a one-line answer trimmed; free text keeps
/// its inner spaces and lines (only the ends are trimmed).
fn normalise(value: &str) -> String {
    let v = value.replace("\r\n", "\n").replace('\r', "\n");
    v.trim().to_string()
}

/// Whether `value` (non-empty, as logged) answers `item`; `scale` is its Likert points. The
/// reason, in words for the participant, if not.
pub fn check_answer(item: &SurveyItem, scale: u8, value: &str) -> Result<(), String> {
    // Only plain decimals ("20", "-3.5"): `2e1`, `0x14` or `inf` would be logged as typed and
    // read back by R, pandas or SPSS as text or as another number.
    let plain = {
        let digits = value.strip_prefix('-').unwrap_or(value);
        let mut parts = digits.splitn(2, '.');
        let whole = parts.next().unwrap_or("");
        let frac = parts.next();
        !whole.is_empty()
            && whole.bytes().all(|b| b.is_ascii_digit())
            && frac.is_none_or(|f| !f.is_empty() && f.bytes().all(|b| b.is_ascii_digit()))
    };
    let number = || {
        plain
            .then(|| value.parse::<f64>().ok())
            .flatten()
            .filter(|x| x.is_finite())
    };
    match &item.kind {
        FieldKind::Likert { .. } => match value.parse::<u8>() {
            Ok(v) if (1..=scale).contains(&v) => Ok(()),
            _ => Err(format!("must be from 1 to {scale}")),
        },
        FieldKind::Number { min, max } => match number() {
            None => Err("must be a number written with digits, such as 20 or 3.5".into()),
            Some(x) if x < *min || x > *max => Err(format!("must be between {min} and {max}")),
            Some(_) => Ok(()),
        },
        FieldKind::Slider { min, max, step } => match number() {
            Some(x) if *min <= x && x <= *max && on_grid(x, *min, *step) => Ok(()),
            _ => Err(format!("must be from {min} to {max} in steps of {step}")),
        },
        FieldKind::Choice { options } => match options.iter().any(|o| o == value) {
            true => Ok(()),
            false => Err(format!("must be one of: {}", options.join(", "))),
        },
        FieldKind::Multi {
            options,
            min,
            max,
            exclusive,
        } => check_multi(options, *min, *max, exclusive, value),
        FieldKind::Text => check_text(value, false, 0, 200),
        FieldKind::FreeText {
            multiline,
            min_chars,
            max_chars,
        } => check_text(value, *multiline, *min_chars, *max_chars),
    }
}

fn on_grid(x: f64, min: f64, step: f64) -> bool {
    let k = (x - min) / step;
    (k - k.round()).abs() < 1e-6
}

fn check_multi(
    options: &[String],
    min: usize,
    max: usize,
    exclusive: &[String],
    value: &str,
) -> Result<(), String> {
    let picked: Vec<&str> = value.split(MULTI_SEPARATOR).collect();
    let known = picked.iter().all(|p| options.iter().any(|o| o == p));
    let distinct: std::collections::BTreeSet<&&str> = picked.iter().collect();
    if !known || distinct.len() < picked.len() {
        return Err(format!("must be some of: {}", options.join(", ")));
    }
    if picked.len() > 1
        && let Some(x) = picked.iter().find(|p| exclusive.iter().any(|e| e == *p))
    {
        return Err(format!(
            "'{x}' cannot be chosen together with another option"
        ));
    }
    if picked.len() < min || picked.len() > max {
        return Err(if min == max {
            format!("needs exactly {min} choices")
        } else {
            format!("needs {min} to {max} choices")
        });
    }
    Ok(())
}

fn check_text(value: &str, multiline: bool, min: usize, max: usize) -> Result<(), String> {
    let n = value.chars().count();
    if !multiline && value.contains(['\n', '\r']) {
        return Err("must be one line".into());
    }
    if n > max {
        return Err(format!("must be at most {max} characters"));
    }
    if n < min {
        return Err(format!("needs at least {min} characters ({n} so far)"));
    }
    Ok(())
}

//! Stage 1 of reading a protocol: the TOML file as written, every value with its place in the
//! file (for errors that name the line). Nothing here is checked yet: that is `validate`'s job.

use super::types::{Assignment, Ordering};
use crate::world::{Model, RewardWeights};
use serde::Deserialize;
use toml::Spanned;

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct RawProtocol {
    pub(super) study: RawStudy,
    #[serde(default)]
    pub(super) defaults: RawDefaults,
    #[serde(default)]
    pub(super) counterbalance: RawCounterbalance,
    #[serde(default)]
    pub(super) session: RawSession,
    pub(super) consent: Option<RawConsent>,
    pub(super) demographics: Option<RawDemographics>,
    #[serde(default)]
    pub(super) instructions: Vec<RawInstructions>,
    pub(super) screening: Option<Spanned<RawScreening>>,
    #[serde(default)]
    pub(super) practice: Vec<RawPractice>,
    #[serde(default)]
    pub(super) surveys: Vec<RawSurvey>,
    pub(super) conditions: Spanned<Vec<RawCondition>>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct RawStudy {
    pub(super) name: Spanned<String>,
    #[serde(default)]
    pub(super) title: String,
    pub(super) seed: u64,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawDefaults {
    pub(super) dt: Option<Spanned<f64>>,
    pub(super) steps: Option<Spanned<i64>>,
    pub(super) planning_period: Option<Spanned<i64>>,
    pub(super) score_display: Option<bool>,
    pub(super) jitter: Option<bool>,
    pub(super) reward: Option<Spanned<RewardWeights>>,
    pub(super) vehicle: Option<Model>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCounterbalance {
    pub(super) conditions: Option<Ordering>,
    pub(super) blocks: Option<Ordering>,
    pub(super) assign: Option<Assignment>,
    pub(super) crossed: Option<Spanned<bool>>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSession {
    pub(super) countdown_s: Option<Spanned<f64>>,
    pub(super) countdown_every_trial: Option<bool>,
    pub(super) break_between_conditions_s: Option<Spanned<f64>>,
    pub(super) end_text: Option<String>,
    /// "private" (default) or "group".
    pub(super) permissions: Option<crate::study::access::Access>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct RawConsent {
    #[serde(default = "default_consent_title")]
    pub(super) title: String,
    pub(super) text: Spanned<String>,
    pub(super) agree: Option<String>,
    pub(super) declined_text: Option<String>,
}

pub(super) fn default_consent_title() -> String {
    "Consent".into()
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct RawDemographics {
    #[serde(default = "default_demographics_title")]
    pub(super) title: String,
    pub(super) fields: Spanned<Vec<RawItem>>,
}

pub(super) fn default_demographics_title() -> String {
    "About you".into()
}

/// A question's type (`type = "..."` in a survey, `kind = "..."` in the demographics form).
#[derive(Deserialize, Debug, Clone, Copy, PartialEq)]
#[serde(rename_all = "snake_case")]
pub(super) enum ItemType {
    Likert,
    Choice,
    Multi,
    Text,
    Number,
    Slider,
    /// The NASA-TLX block (surveys only): six subscale sliders, and the 15 pairwise comparisons
    /// with `weights = true`.
    Tlx,
}

/// A survey item or demographics field as written; which fields a type takes is checked in
/// `validate`.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct RawItem {
    pub(super) id: Spanned<String>,
    #[serde(rename = "type", alias = "kind")]
    pub(super) kind: Option<Spanned<ItemType>>,
    #[serde(default)]
    pub(super) text: String,
    pub(super) short: Option<String>,
    pub(super) left: Option<String>,
    pub(super) right: Option<String>,
    pub(super) scale: Option<Spanned<i64>>,
    pub(super) min: Option<Spanned<f64>>,
    pub(super) max: Option<Spanned<f64>>,
    pub(super) step: Option<Spanned<f64>>,
    pub(super) options: Option<Spanned<Vec<String>>>,
    pub(super) min_choices: Option<Spanned<i64>>,
    pub(super) max_choices: Option<Spanned<i64>>,
    pub(super) exclusive: Option<Spanned<Vec<String>>>,
    pub(super) multiline: Option<bool>,
    pub(super) min_chars: Option<Spanned<i64>>,
    pub(super) max_chars: Option<Spanned<i64>>,
    pub(super) weights: Option<bool>,
    #[serde(default)]
    pub(super) optional: bool,
    /// Screening questions only: the correct answer.
    pub(super) correct: Option<Spanned<toml::Value>>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScreening {
    pub(super) title: Option<String>,
    /// "all", or a whole number of correct answers.
    pub(super) pass: Option<Spanned<toml::Value>>,
    pub(super) retries: Option<Spanned<i64>>,
    pub(super) retry_text: Option<String>,
    pub(super) failed_text: Option<String>,
    pub(super) questions: Spanned<Vec<RawItem>>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCriterion {
    pub(super) score: Option<Spanned<f64>>,
    pub(super) lane_progress: Option<Spanned<f64>>,
    pub(super) no_collision: Option<bool>,
    pub(super) in_a_row: Option<Spanned<i64>>,
    pub(super) max_minutes: Option<Spanned<f64>>,
    pub(super) on_fail: Option<super::types::OnFail>,
    pub(super) failed_text: Option<String>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct RawInstructions {
    pub(super) title: String,
    pub(super) text: String,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPractice {
    pub(super) name: Spanned<String>,
    pub(super) scene: Spanned<String>,
    /// "none", or a planner name for a scripted car.
    #[serde(default = "default_practice_robot")]
    pub(super) robot: Spanned<String>,
    #[serde(default)]
    pub(super) robot_params: toml::Table,
    pub(super) duration_s: Option<Spanned<f64>>,
    pub(super) trials: Option<Spanned<i64>>,
    pub(super) dt: Option<Spanned<f64>>,
    pub(super) steps: Option<Spanned<i64>>,
    pub(super) vehicle: Option<Model>,
    #[serde(default)]
    pub(super) text: String,
    pub(super) criterion: Option<Spanned<RawCriterion>>,
    pub(super) choose: Option<Spanned<RawChoose>>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct RawChoose {
    pub(super) freeze_s: Option<Spanned<f64>>,
    pub(super) prompt: Option<String>,
    pub(super) options: Option<Spanned<Vec<Spanned<RawChoiceOption>>>>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct RawChoiceOption {
    pub(super) id: Spanned<String>,
    pub(super) label: Option<String>,
    pub(super) manoeuvre: Option<Spanned<String>>,
    pub(super) speed: Option<Spanned<f64>>,
}

pub(super) fn default_practice_robot() -> Spanned<String> {
    Spanned::new(0..0, "none".into())
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSurvey {
    pub(super) name: Spanned<String>,
    #[serde(default)]
    pub(super) title: String,
    #[serde(default = "default_scale")]
    pub(super) scale: Spanned<i64>,
    /// "fixed" (default) or "random".
    pub(super) order: Option<super::types::ItemOrder>,
    pub(super) items: Spanned<Vec<RawItem>>,
}

pub(super) fn default_scale() -> Spanned<i64> {
    Spanned::new(0..0, 7)
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCondition {
    pub(super) name: Spanned<String>,
    pub(super) label: Option<String>,
    pub(super) planner: Option<Spanned<String>>,
    #[serde(default)]
    pub(super) planner_params: toml::Table,
    pub(super) survey: Option<Spanned<String>>,
    #[serde(default)]
    pub(super) text: String,
    pub(super) blocks: Spanned<Vec<RawBlock>>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct RawBlock {
    pub(super) name: Spanned<String>,
    pub(super) scene: Spanned<String>,
    pub(super) trials: Spanned<i64>,
    pub(super) planner: Option<Spanned<String>>,
    pub(super) planner_params: Option<toml::Table>,
    pub(super) dt: Option<Spanned<f64>>,
    pub(super) steps: Option<Spanned<i64>>,
    pub(super) planning_period: Option<Spanned<i64>>,
    pub(super) score_display: Option<bool>,
    pub(super) jitter: Option<bool>,
    pub(super) reward: Option<Spanned<RewardWeights>>,
    pub(super) vehicle: Option<Model>,
    #[serde(default)]
    pub(super) text: String,
    pub(super) choose: Option<Spanned<RawChoose>>,
}

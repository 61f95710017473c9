//! The validated protocol: a [`Study`] with its conditions, blocks, surveys and forms, every
//! name resolved and every number checked, and the error a protocol that fails gives. What
//! `raw` parses is turned into these by `validate` and `questions`; the rest of the program only
//! ever sees these.

use crate::planners;
use crate::text::elide;
use crate::world::{Model, RewardWeights, SceneKind, VehicleParams, World};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::PathBuf;

/// Ticks between planning calls when a protocol does not say (2 ticks = 0.1 s at dt 0.05).
pub const DEFAULT_PLANNING_PERIOD: u32 = 2;

/// Planners the paper names that a protocol may use even when this build has not
/// registered them yet; running one that is missing fails at the block with a clear message.
pub const PAPER_PLANNERS: &[&str] = &["stackelberg", "noise", "one_step", "latent", "unified"];

/// The range of every number in a protocol: wide enough for any real study, narrow enough that
/// no protocol can exhaust memory or run for days (docs/protocols.md, "Ranges").
pub mod limits {
    /// Physics step, seconds.
    pub const DT: (f64, f64) = (0.001, 1.0);
    /// Ticks per trial.
    pub const STEPS: i64 = 100_000;
    /// Longest trial, seconds (steps x dt).
    pub const TRIAL_S: f64 = 3600.0;
    /// Trials per block (practice or recorded).
    pub const TRIALS: i64 = 1000;
    /// Ticks between planning calls.
    pub const PLANNING_PERIOD: i64 = 1000;
    /// Practice block duration, seconds.
    pub const PRACTICE_S: f64 = 3600.0;
    /// Countdown before a trial, seconds.
    pub const COUNTDOWN_S: f64 = 60.0;
    /// Break between conditions, seconds.
    pub const BREAK_S: f64 = 3600.0;
    /// Driving time of a whole session (every trial at full length, practice included), seconds.
    pub const SESSION_S: f64 = 12.0 * 3600.0;
    /// Absolute value of a reward weight.
    pub const REWARD_WEIGHT: f64 = 1.0e6;
    /// Conditions, blocks per condition, practice blocks, instructions screens, surveys, items
    /// per survey, demographics fields, options per choice field.
    pub const LIST: usize = 100;
    /// Characters of a free-text answer.
    pub const TEXT_CHARS: usize = 10_000;
    /// Characters of a question's text (what the participant reads above its answer).
    pub const QUESTION_CHARS: usize = 5_000;
    /// Absolute value of a number or slider question's min and max.
    pub const NUMBER: f64 = 1.0e9;
    /// Positions of a slider ((max - min) / step).
    pub const SLIDER_STEPS: f64 = 10_000.0;
}

/// A protocol that cannot be used, located in its file.
#[derive(Clone, Debug, PartialEq)]
pub struct ProtocolError {
    pub file: PathBuf,
    /// 1-based line, when the problem is at a place in the file.
    pub line: Option<usize>,
    pub message: String,
    pub fix: String,
}

impl fmt::Display for ProtocolError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let message = elide(&self.message);
        match self.line {
            Some(line) => write!(f, "{}:{line}: {message}", self.file.display())?,
            None => write!(f, "{}: {message}", self.file.display())?,
        }
        write!(f, "\n  fix: {}", elide(&self.fix))
    }
}

impl std::error::Error for ProtocolError {}

// ---------------------------------------------------------------------------------------------
// Stage 2: the validated study.

/// How an ordered set (conditions, or the blocks of a condition) is ordered for a participant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Ordering {
    /// As written in the protocol.
    Fixed,
    /// A row of the balanced Latin square chosen by participant number.
    LatinSquare,
    /// A seeded shuffle per participant.
    Random,
}

impl Ordering {
    /// The name a protocol writes (`fixed`, `latin_square`, `random`).
    pub fn as_str(self) -> &'static str {
        match self {
            Ordering::Fixed => "fixed",
            Ordering::LatinSquare => "latin_square",
            Ordering::Random => "random",
        }
    }
}

/// Which Latin-square row a participant gets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Assignment {
    /// Row = participant number mod rows (P07 -> 7).
    ParticipantNumber,
    /// The least used row among completed sessions in the data folder (a slot counts as used
    /// only when its session completes), ties to the lowest row.
    NextFreeSlot,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Counterbalance {
    pub conditions: Ordering,
    pub blocks: Ordering,
    pub assign: Assignment,
    /// Block orders from a Latin-square row of their own, crossed with the condition order's
    /// (`crossed = true`; both orders `latin_square`): participant row k takes condition row
    /// k mod R_c and block row k mod R_c + k div R_c, so every pair of orders comes up equally
    /// often over a cycle of R_c x R_b rows. Left out of the manifest when false, as sessions of a version
    /// before the field wrote it.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub crossed: bool,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SessionSettings {
    /// Countdown before the first trial of each block (and after a pause or redo).
    pub countdown_s: f64,
    /// Also count down before every trial (the paper started the next trial immediately).
    pub countdown_every_trial: bool,
    /// Minimum break between conditions; 0 = no break screen.
    pub break_between_conditions_s: f64,
    pub end_text: String,
    /// Who may read the session's files ([`crate::study::access`]); absent from manifests of
    /// private sessions, so that their bytes are those of a version before the field.
    #[serde(
        default,
        skip_serializing_if = "crate::study::access::Access::is_private"
    )]
    pub permissions: crate::study::access::Access,
}

/// A planner by registry name with its parameters (passed to `planners::build`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlannerSpec {
    pub name: String,
    pub params: toml::Table,
}

/// A block of trials: one scene, one robot, a number of trials of a fixed length.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Block {
    pub name: String,
    /// The condition it belongs to ("" for practice).
    pub condition: String,
    pub scene: SceneKind,
    pub trials: usize,
    /// Ticks per trial.
    pub steps: u32,
    pub dt: f64,
    /// None: no autonomous car (practice).
    pub planner: Option<PlannerSpec>,
    /// Ticks between planning calls; the robot executes the plan in between.
    pub planning_period: u32,
    pub reward: RewardWeights,
    pub score_display: bool,
    /// Jitter the start poses with the trial's seed.
    pub jitter: bool,
    /// The car model both cars drive (CARLO's point mass, as the paper's study did, or its
    /// kinematic bicycle). Sessions of a version before the field drove the point mass.
    #[serde(default = "point_mass")]
    pub vehicle: Model,
    /// Shown before the block's first trial (empty: nothing).
    pub text: String,
    /// Practice only: drive until this is met (`trials` is then the most drives).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub criterion: Option<Criterion>,
    /// Watch and choose (the paper's online arm): the participant watches the start, then
    /// chooses a manoeuvre that the car carries out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub choose: Option<Choose>,
}

/// A watch-and-choose trial (the paper's online arm, section 4.2: participants "first watched an
/// animated video of the start of the interaction, and then selected their behavior from a
/// multiple choice menu"). The participant's car drives its route at its starting speed until
/// `freeze_s`, the scene freezes and the participant chooses one of `options`; the rest of the
/// interaction plays with the car carrying out the chosen manoeuvre ([`crate::study::choice`])
/// and the robot's planner responding.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Choose {
    /// Seconds into the trial at which the scene freezes (a whole number of ticks).
    pub freeze_s: f64,
    pub prompt: String,
    pub options: Vec<ChoiceOption>,
}

impl Choose {
    /// The tick the scene freezes at: the choice is asked for before the tick from this state.
    pub fn freeze_tick(&self, dt: f64) -> u32 {
        (self.freeze_s / dt).round().max(1.0) as u32
    }
}

/// One answer of a watch-and-choose trial: what the participant reads and what the car does.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChoiceOption {
    /// Logged in trials.csv's `choice` column.
    pub id: String,
    pub label: String,
    pub manoeuvre: Manoeuvre,
    /// The speed (m/s) the manoeuvre drives to; `None`: its default
    /// ([`crate::study::choice::target_speed`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
}

/// What the participant's car does after a choice: the paper's two answers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Manoeuvre {
    /// Slow down and let the autonomous car go first.
    Yield,
    /// Speed up and try to pass (go first).
    Pass,
}

impl Manoeuvre {
    pub fn as_str(self) -> &'static str {
        match self {
            Manoeuvre::Yield => "yield",
            Manoeuvre::Pass => "pass",
        }
    }
}

/// Practice to a criterion (the paper's participants practised "until they were able to
/// consistently reach expert-level scores"): a drive meets it when every bound given holds;
/// the block ends once `in_a_row` drives in a row met it, or after its last drive (`trials`)
/// or `max_minutes`, whichever comes first, and then `on_fail` says what follows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Criterion {
    /// The drive's score (eq. U2, what the participant sees) at least this.
    pub score: Option<f64>,
    /// Lane progress (m) at least this.
    pub lane_progress: Option<f64>,
    /// No collision in the drive.
    pub no_collision: bool,
    pub in_a_row: usize,
    /// Practice time (session clock from the block's first drive) after which no new drive
    /// starts.
    pub max_minutes: Option<f64>,
    pub on_fail: OnFail,
    /// Shown when the session ends because the criterion was not met.
    pub failed_text: String,
}

impl Criterion {
    /// Whether a drive with measures `m` meets the criterion.
    pub fn met(&self, m: &crate::world::TrialMeasures) -> bool {
        self.score.is_none_or(|s| m.human_score >= s)
            && self.lane_progress.is_none_or(|l| m.lane_progress >= l)
            && (!self.no_collision || m.collisions == 0)
    }

    /// The criterion with what follows in words: "score >= 150 and no collision in 3 drives in
    /// a row (at most 10 minutes; if not met, the session ends)", without the most drives (the
    /// block's trials).
    pub fn describe(&self) -> String {
        let minutes = self
            .max_minutes
            .map_or(String::new(), |m| format!("at most {m} minutes; "));
        let then = match self.on_fail {
            OnFail::Continue => "if not met, the session goes on",
            OnFail::End => "if not met, the session ends",
        };
        format!("{} ({minutes}{then})", self.rule())
    }

    /// The criterion alone: "score >= 150 and no collision in 3 drives in a row".
    pub fn rule(&self) -> String {
        let mut parts = Vec::new();
        if let Some(s) = self.score {
            parts.push(format!("score >= {s}"));
        }
        if let Some(l) = self.lane_progress {
            parts.push(format!("lane progress >= {l} m"));
        }
        if self.no_collision {
            parts.push("no collision".into());
        }
        let row = match self.in_a_row {
            1 => "in one drive".to_string(),
            n => format!("in {n} drives in a row"),
        };
        format!("{} {row}", parts.join(" and "))
    }
}

/// What follows practice whose criterion was not met.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OnFail {
    /// The session goes on (practice.csv and events.log say the criterion was not met).
    Continue,
    /// The session ends, as a failed screening does (`screened_out`).
    End,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Condition {
    pub name: String,
    /// What figures and reports call it (e.g. "Unified (ours)"); the name when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    pub blocks: Vec<Block>,
    /// Index into `Study::surveys`, asked after the condition's last block.
    pub survey: Option<usize>,
    pub text: String,
}

/// One question of a survey or of the demographics form. Every field a kind does not use is
/// empty; the serde defaults read manifests of versions before the question types (a survey item
/// without `kind` is a Likert item, a demographics field has no `left` and `right`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SurveyItem {
    pub id: String,
    /// A few words for figures and reports (e.g. "Predictable"); the id when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub short: Option<String>,
    pub text: String,
    /// Labels of the two ends of a Likert scale or a slider.
    #[serde(default)]
    pub left: String,
    #[serde(default)]
    pub right: String,
    /// May be left unanswered (logged as an empty response).
    #[serde(default)]
    pub optional: bool,
    #[serde(default)]
    pub kind: FieldKind,
    /// A screening question's correct answer, as surveys.csv logs it (an option; a multi's
    /// options joined by `|` in the options' order; a number; text, compared trimmed and
    /// without case). Only [`Screening`] questions have one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub correct: Option<String>,
}

impl SurveyItem {
    /// Whether `response` (as logged) is this question's correct answer; false for a question
    /// without one.
    pub fn is_correct(&self, response: &str) -> bool {
        let Some(correct) = &self.correct else {
            return false;
        };
        match &self.kind {
            FieldKind::Number { .. } | FieldKind::Slider { .. } => {
                match (response.trim().parse::<f64>(), correct.parse::<f64>()) {
                    (Ok(a), Ok(b)) => (a - b).abs() <= 1e-9 * b.abs().max(1.0),
                    _ => false,
                }
            }
            FieldKind::Multi { .. } => {
                let set = |s: &str| -> std::collections::BTreeSet<String> {
                    s.split(MULTI_SEPARATOR)
                        .map(|x| x.trim().to_string())
                        .filter(|x| !x.is_empty())
                        .collect()
                };
                set(response) == set(correct)
            }
            FieldKind::Text | FieldKind::FreeText { .. } => {
                response.trim().to_lowercase() == correct.trim().to_lowercase()
            }
            FieldKind::Choice { .. } | FieldKind::Likert { .. } => response.trim() == correct,
        }
    }
}

/// The demographics form's fields are questions like a survey's.
pub type DemographicField = SurveyItem;

/// A NASA-TLX block of a survey (Hart & Staveland 1988): its six subscale items (and with
/// `weights`, its 15 pairwise comparisons) are ordinary items of the survey, `<id>_<subscale>`
/// and `<id>_pair_<a>_<b>`; this records which, so that `analyze` can score them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TlxBlock {
    pub id: String,
    pub weights: bool,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SurveySpec {
    pub name: String,
    pub title: String,
    /// Points of the Likert scale (1..=scale) of items without their own.
    pub scale: u8,
    pub items: Vec<SurveyItem>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub tlx: Vec<TlxBlock>,
    /// Items in a seeded order of each participant's own, each time the survey is asked
    /// (`order = "random"`); a TLX block moves as one. Left out of the manifest when fixed, as
    /// versions before the field wrote it.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub random_order: bool,
}

/// How a survey's items are ordered (`order` of a `[[surveys]]` table).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ItemOrder {
    /// As written.
    Fixed,
    /// Shuffled per participant and showing, seeded (the order is logged).
    Random,
}

impl SurveySpec {
    /// A form of plain questions shown, checked and logged as a survey named `name` (the
    /// demographics and screening forms): no TLX, items as written, 7-point Likert items unless
    /// an item sets its own scale.
    pub fn form(name: &str, title: &str, items: &[SurveyItem]) -> SurveySpec {
        SurveySpec {
            name: name.into(),
            title: title.into(),
            scale: 7,
            items: items.to_vec(),
            tlx: Vec::new(),
            random_order: false,
        }
    }

    /// Puts the items in a random order, a TLX block (its subscales, then its pairs) moving as
    /// one unit where its first item stood.
    pub fn shuffle_items(&mut self, rng: &mut impl rand::Rng) {
        use rand::seq::SliceRandom;
        let unit_of = |id: &str| {
            self.tlx
                .iter()
                .find(|t| id.starts_with(&format!("{}_", t.id)))
                .map(|t| t.id.clone())
        };
        let mut units: Vec<(Option<String>, Vec<SurveyItem>)> = Vec::new();
        for item in &self.items {
            let unit = unit_of(&item.id);
            match units.last_mut() {
                Some((u, items)) if unit.is_some() && *u == unit => items.push(item.clone()),
                _ => units.push((unit, vec![item.clone()])),
            }
        }
        units.shuffle(rng);
        self.items = units.into_iter().flat_map(|(_, items)| items).collect();
    }
    /// The Likert points of `item` (its own scale, or the survey's).
    pub fn scale_of(&self, item: &SurveyItem) -> u8 {
        match item.kind {
            FieldKind::Likert { scale: Some(s) } => s,
            _ => self.scale,
        }
    }
}

/// What kind of answer a question takes, and its limits. The names of the first three are those
/// of the demographics form before the other types (so old manifests read back).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum FieldKind {
    /// A number from `min` to `max`, typed.
    Number { min: f64, max: f64 },
    /// One of the options.
    Choice { options: Vec<String> },
    /// One line of at most 200 characters (the demographics form of versions before
    /// [`FieldKind::FreeText`]; new protocols get `FreeText`).
    Text,
    /// 1..=scale between `left` and `right`; `None`: the survey's scale.
    Likert { scale: Option<u8> },
    /// Some of the options (logged joined by `|`, in the options' order), `min` to `max` of them.
    Multi {
        options: Vec<String>,
        min: usize,
        max: usize,
        /// Options that stand alone ("None of these"): chosen, nothing else is.
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        exclusive: Vec<String>,
    },
    /// Free text of `min_chars` to `max_chars` characters, on several lines if `multiline`.
    FreeText {
        multiline: bool,
        min_chars: usize,
        max_chars: usize,
    },
    /// A visual analogue scale from `min` to `max` in steps of `step`, between `left` and
    /// `right`; no handle until the participant places it.
    Slider { min: f64, max: f64, step: f64 },
}

impl Default for FieldKind {
    fn default() -> Self {
        FieldKind::Likert { scale: None }
    }
}

impl FieldKind {
    /// The protocol's name of the kind (`type = "..."`), as docs/protocols.md lists them.
    pub fn name(&self) -> &'static str {
        match self {
            FieldKind::Number { .. } => "number",
            FieldKind::Choice { .. } => "choice",
            FieldKind::Text | FieldKind::FreeText { .. } => "text",
            FieldKind::Likert { .. } => "likert",
            FieldKind::Multi { .. } => "multi",
            FieldKind::Slider { .. } => "slider",
        }
    }
}

/// Separates the chosen options of a `multi` answer in surveys.csv.
pub const MULTI_SEPARATOR: char = '|';

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Demographics {
    pub title: String,
    pub fields: Vec<DemographicField>,
}

impl Demographics {
    /// The form as a survey named `demographics` (how it is shown, checked and logged).
    pub fn as_survey(&self) -> SurveySpec {
        SurveySpec::form("demographics", &self.title, &self.fields)
    }
}

/// Qualifying questions (the paper's first study screened its participants with them, section
/// 4.2): asked after the instructions, passed with `pass` correct answers among the questions
/// that have one, tried again up to `retries` times with the instructions shown again between.
/// A participant who fails the last try is screened out: the session ends with `failed_text`,
/// logged `screened_out`, over (not resumable) without using a counterbalancing slot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Screening {
    pub title: String,
    pub questions: Vec<SurveyItem>,
    /// Correct answers needed (every scored question's, when the protocol says "all").
    pub pass: usize,
    pub retries: u32,
    /// Shown before the instructions are shown again.
    pub retry_text: String,
    pub failed_text: String,
}

impl Screening {
    /// The form as a survey named `screening` (how it is shown, checked and logged).
    pub fn as_survey(&self) -> SurveySpec {
        SurveySpec::form(SCREENING, &self.title, &self.questions)
    }

    /// Questions that have a correct answer.
    pub fn scored(&self) -> usize {
        self.questions
            .iter()
            .filter(|q| q.correct.is_some())
            .count()
    }

    /// How many of `answers` ((question id, response as logged)) are correct, and the ids of
    /// the scored questions answered wrongly, in the form's order.
    pub fn score(&self, answers: &[(String, String)]) -> (usize, Vec<String>) {
        let mut wrong = Vec::new();
        let mut right = 0;
        for q in self.questions.iter().filter(|q| q.correct.is_some()) {
            let given = answers.iter().find(|(id, _)| *id == q.id);
            match given {
                Some((_, r)) if q.is_correct(r) => right += 1,
                _ => wrong.push(q.id.clone()),
            }
        }
        (right, wrong)
    }
}

/// The survey name (surveys.csv `block`) of the screening form's answers; their
/// `condition_position` holds the attempt (1, 2, ...).
pub const SCREENING: &str = "screening";

/// The consent screen, shown first: the participant ticks "I agree" before Continue, or
/// declines, which ends the session with nothing but the decline recorded.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Consent {
    pub title: String,
    pub text: String,
    /// The tick box's label.
    pub agree: String,
    /// The end screen after declining.
    pub declined_text: String,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Instructions {
    pub title: String,
    pub text: String,
}

/// A validated protocol.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Study {
    pub name: String,
    pub title: String,
    pub seed: u64,
    pub counterbalance: Counterbalance,
    pub session: SessionSettings,
    /// Shown before everything else (versions before the field had none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub consent: Option<Consent>,
    pub demographics: Option<Demographics>,
    pub instructions: Vec<Instructions>,
    /// Qualifying questions after the instructions (versions before the field had none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub screening: Option<Screening>,
    /// Practice blocks (condition ""), run before the conditions, never logged as trials.
    pub practice: Vec<Block>,
    pub surveys: Vec<SurveySpec>,
    pub conditions: Vec<Condition>,
}

impl Study {
    /// Whether the participant drives at all (practice, or a block without a choose table): a
    /// protocol of watch-and-choose blocks only tells no one how to steer.
    pub fn drives(&self) -> bool {
        !self.practice.is_empty()
            || self
                .conditions
                .iter()
                .flat_map(|c| &c.blocks)
                .any(|b| b.choose.is_none())
    }

    /// Whether any block is a watch-and-choose block: its sessions' trials.csv has the choice
    /// columns ([`crate::study::log::CHOICE_COLUMNS`]).
    pub fn has_choices(&self) -> bool {
        self.conditions
            .iter()
            .flat_map(|c| &c.blocks)
            .any(|b| b.choose.is_some())
    }

    /// Number of recorded (non-practice) trials in the whole protocol.
    pub fn total_trials(&self) -> usize {
        self.conditions
            .iter()
            .flat_map(|c| &c.blocks)
            .map(|b| b.trials)
            .sum()
    }

    /// Replaces every block's planner (the `--planner` override); practice cars stay as written.
    pub fn override_planner(&mut self, name: &str) -> anyhow::Result<()> {
        let name = planners::canonical_name(name);
        let name = name.as_str();
        check_planner_name(name).map_err(|(msg, fix)| anyhow::anyhow!("{msg}\n  fix: {fix}"))?;
        for block in self.conditions.iter_mut().flat_map(|c| c.blocks.iter_mut()) {
            block.planner = Some(PlannerSpec {
                name: name.to_string(),
                params: toml::Table::new(),
            });
        }
        Ok(())
    }
}

/// The world a block's trials run in (scene, dt and reward weights); what `replay` rebuilds.
pub fn world_for(block: &Block) -> World {
    let mut scene = block.scene.build();
    if block.vehicle == Model::Bicycle {
        // The scene's speeds and pedals; CARLO's bicycle steering limit (front wheel, rad) and
        // friction (a constant deceleration).
        let bicycle = |car: VehicleParams| VehicleParams {
            model: Model::Bicycle,
            max_steer: VehicleParams::default().max_steer,
            friction: VehicleParams::default().friction,
            ..car
        };
        scene.human_car = bicycle(scene.human_car);
        scene.robot_car = bicycle(scene.robot_car);
    }
    World::new(scene, block.dt, block.reward)
}

fn point_mass() -> Model {
    Model::PointMass
}

/// The line (from 1) of a byte offset in protocol text.
pub(super) fn line_of(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    // A span may start inside a multi-byte character only if toml is wrong; stay safe anyway.
    text.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

pub(super) fn check_planner_name(name: &str) -> Result<(), (String, String)> {
    if planners::NAMES.contains(&name) || PAPER_PLANNERS.contains(&name) {
        return Ok(());
    }
    let mut known: Vec<&str> = planners::NAMES.to_vec();
    known.extend(
        PAPER_PLANNERS
            .iter()
            .filter(|n| !planners::NAMES.contains(n)),
    );
    Err((
        format!("unknown planner '{name}'"),
        format!("use one of: {}", known.join(", ")),
    ))
}

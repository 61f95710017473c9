//! Study protocols: TOML files loaded in two stages, raw serde structs first, then a validated
//! [`Study`] in which every name is resolved, every default filled in and every number checked.
//!
//! Every error names the file, the line and the fix, because the person reading it is a researcher
//! editing a protocol on study day, not a programmer. The format is documented field by field in
//! `docs/protocols.md`.

use crate::planners;
use crate::world::{Model, RewardWeights, SceneKind, VehicleParams, World};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::Spanned;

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
    /// Absolute value of a demographics number field's min and max.
    pub const DEMOGRAPHIC_NUMBER: f64 = 1.0e9;
    /// Conditions, blocks per condition, practice blocks, instructions screens, surveys, items
    /// per survey, demographics fields, options per choice field.
    pub const LIST: usize = 100;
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
// Stage 1: the file as written.

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawProtocol {
    study: RawStudy,
    #[serde(default)]
    defaults: RawDefaults,
    #[serde(default)]
    counterbalance: RawCounterbalance,
    #[serde(default)]
    session: RawSession,
    demographics: Option<RawDemographics>,
    #[serde(default)]
    instructions: Vec<RawInstructions>,
    #[serde(default)]
    practice: Vec<RawPractice>,
    #[serde(default)]
    surveys: Vec<RawSurvey>,
    conditions: Spanned<Vec<RawCondition>>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawStudy {
    name: Spanned<String>,
    #[serde(default)]
    title: String,
    seed: u64,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct RawDefaults {
    dt: Option<Spanned<f64>>,
    steps: Option<Spanned<i64>>,
    planning_period: Option<Spanned<i64>>,
    score_display: Option<bool>,
    jitter: Option<bool>,
    reward: Option<Spanned<RewardWeights>>,
    vehicle: Option<Model>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct RawCounterbalance {
    conditions: Option<Ordering>,
    blocks: Option<Ordering>,
    assign: Option<Assignment>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct RawSession {
    countdown_s: Option<Spanned<f64>>,
    countdown_every_trial: Option<bool>,
    break_between_conditions_s: Option<Spanned<f64>>,
    end_text: Option<String>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawDemographics {
    #[serde(default = "default_demographics_title")]
    title: String,
    fields: Spanned<Vec<RawField>>,
}

fn default_demographics_title() -> String {
    "About you".into()
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawField {
    id: Spanned<String>,
    text: String,
    kind: FieldKindName,
    min: Option<f64>,
    max: Option<f64>,
    #[serde(default)]
    options: Vec<String>,
    #[serde(default)]
    optional: bool,
}

#[derive(Deserialize, Debug, Clone, Copy, PartialEq)]
#[serde(rename_all = "snake_case")]
enum FieldKindName {
    Number,
    Choice,
    Text,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawInstructions {
    title: String,
    text: String,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawPractice {
    name: Spanned<String>,
    scene: Spanned<String>,
    /// "none", or a planner name for a scripted car.
    #[serde(default = "default_practice_robot")]
    robot: Spanned<String>,
    #[serde(default)]
    robot_params: toml::Table,
    duration_s: Option<Spanned<f64>>,
    trials: Option<Spanned<i64>>,
    dt: Option<Spanned<f64>>,
    steps: Option<Spanned<i64>>,
    vehicle: Option<Model>,
    #[serde(default)]
    text: String,
}

fn default_practice_robot() -> Spanned<String> {
    Spanned::new(0..0, "none".into())
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawSurvey {
    name: Spanned<String>,
    #[serde(default)]
    title: String,
    #[serde(default = "default_scale")]
    scale: Spanned<i64>,
    items: Spanned<Vec<RawItem>>,
}

fn default_scale() -> Spanned<i64> {
    Spanned::new(0..0, 7)
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawItem {
    id: Spanned<String>,
    text: String,
    left: String,
    right: String,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawCondition {
    name: Spanned<String>,
    planner: Option<Spanned<String>>,
    #[serde(default)]
    planner_params: toml::Table,
    survey: Option<Spanned<String>>,
    #[serde(default)]
    text: String,
    blocks: Spanned<Vec<RawBlock>>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawBlock {
    name: Spanned<String>,
    scene: Spanned<String>,
    trials: Spanned<i64>,
    planner: Option<Spanned<String>>,
    planner_params: Option<toml::Table>,
    dt: Option<Spanned<f64>>,
    steps: Option<Spanned<i64>>,
    planning_period: Option<Spanned<i64>>,
    score_display: Option<bool>,
    jitter: Option<bool>,
    reward: Option<Spanned<RewardWeights>>,
    vehicle: Option<Model>,
    #[serde(default)]
    text: String,
}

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
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Condition {
    pub name: String,
    pub blocks: Vec<Block>,
    /// Index into `Study::surveys`, asked after the condition's last block.
    pub survey: Option<usize>,
    pub text: String,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SurveyItem {
    pub id: String,
    pub text: String,
    /// Labels of the two ends of the scale.
    pub left: String,
    pub right: String,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SurveySpec {
    pub name: String,
    pub title: String,
    /// Points of the Likert scale (1..=scale).
    pub scale: u8,
    pub items: Vec<SurveyItem>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum FieldKind {
    Number { min: f64, max: f64 },
    Choice { options: Vec<String> },
    Text,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DemographicField {
    pub id: String,
    pub text: String,
    pub kind: FieldKind,
    pub optional: bool,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Demographics {
    pub title: String,
    pub fields: Vec<DemographicField>,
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
    pub demographics: Option<Demographics>,
    pub instructions: Vec<Instructions>,
    /// Practice blocks (condition ""), run before the conditions, never logged as trials.
    pub practice: Vec<Block>,
    pub surveys: Vec<SurveySpec>,
    pub conditions: Vec<Condition>,
}

impl Study {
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

/// Loads and validates a protocol file.
pub fn load(path: &Path) -> Result<Study, ProtocolError> {
    let text = read_text(path).map_err(|(message, fix)| ProtocolError {
        file: path.to_path_buf(),
        line: None,
        message: format!("cannot read the protocol: {message}"),
        fix: if fix.is_empty() {
            "check the path; shipped protocols are in study_protocols/".into()
        } else {
            fix
        },
    })?;
    parse(&text, path)
}

/// A text file's contents, or (what went wrong, the fix when it is not the path): a file that
/// is not UTF-8 is named as such, with the byte where it stops being text.
pub fn read_text(path: &Path) -> Result<String, (String, String)> {
    let bytes = std::fs::read(path).map_err(|e| (e.to_string(), String::new()))?;
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let text = String::from_utf8_lossy(&e.as_bytes()[..at]);
        let line = text.matches('\n').count() + 1;
        (
            format!("it is not UTF-8 text (line {line}, byte {at})"),
            "save the file as UTF-8 (plain text) in your editor".into(),
        )
    })
}

/// Validates protocol text; `file` is only used in error messages.
pub fn parse(text: &str, file: &Path) -> Result<Study, ProtocolError> {
    let raw: RawProtocol = toml::from_str(text).map_err(|e| toml_error(&e, text, file))?;
    Validator { text, file }.study(raw)
}

/// The sha256 of protocol text, hex, as the manifest records it.
pub fn hash(text: &str) -> String {
    use sha2::{Digest, Sha256};
    let digest = Sha256::digest(text.as_bytes());
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

fn line_of(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    // A span may start inside a multi-byte character only if toml is wrong; stay safe anyway.
    text.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// A toml/serde error with the most helpful fix we can name for its kind.
fn toml_error(e: &toml::de::Error, text: &str, file: &Path) -> ProtocolError {
    let message = e.message().trim().to_string();
    let fix = if message.starts_with("missing field") {
        let field = message.split('`').nth(1).unwrap_or("the field");
        format!(
            "add `{field} = ...` to the table at this line (docs/protocols.md lists every field)"
        )
    } else if message.starts_with("unknown field") {
        "remove or rename the field; the message lists the fields this table accepts".into()
    } else if message.starts_with("invalid type") {
        "write the value with the type the message expects (numbers without quotes, names in \
         \"quotes\", lists in [brackets])"
            .into()
    } else if message.starts_with("unknown variant") {
        "use one of the values the message lists".into()
    } else if message.contains("duplicate key") {
        "each key may appear once per table: delete one of them".into()
    } else {
        "check the TOML syntax at this line: key = value, strings in quotes, [table] and \
         [[array]] headers"
            .into()
    };
    let line = e.span().map(|s| line_of(text, s.start));
    if message.contains("duplicate key")
        && let Some(err) = single_bracket_header(text, line, file)
    {
        return err;
    }
    ProtocolError {
        file: file.to_path_buf(),
        line,
        message: elide(&message),
        fix,
    }
}

/// A "duplicate key" at a table header, because one entry of a list of tables (`[[name]]`) was
/// written `[name]`: toml blames the next `[[name]]`; the line to fix is the `[name]` one.
fn single_bracket_header(text: &str, line: Option<usize>, file: &Path) -> Option<ProtocolError> {
    let blamed = text.lines().nth(line? - 1)?.trim();
    let name = blamed
        .strip_prefix("[[")
        .and_then(|r| r.strip_suffix("]]"))
        .or_else(|| blamed.strip_prefix('[').and_then(|r| r.strip_suffix(']')))?
        .trim();
    let (at, _) = text
        .lines()
        .enumerate()
        .find(|(_, l)| l.trim() == format!("[{name}]"))?;
    Some(ProtocolError {
        file: file.to_path_buf(),
        line: Some(at + 1),
        message: format!(
            "[{name}] is written as a single table, but [[{name}]] elsewhere makes {name} a list \
             of tables"
        ),
        fix: format!("write [[{name}]] (double brackets) here, as for every entry of the list"),
    })
}

/// Long words in a message (a 100 kB value) are cut, so an error stays readable.
pub fn elide(message: &str) -> String {
    const MAX: usize = 80;
    if message.len() <= 4 * MAX {
        return message.to_string();
    }
    message
        .split(' ')
        .map(|w| {
            let n = w.chars().count();
            if n > MAX {
                let head: String = w.chars().take(MAX / 2).collect();
                format!("{head}...({n} characters)")
            } else {
                w.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

fn check_planner_name(name: &str) -> Result<(), (String, String)> {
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

/// A block's settings after inheritance: block > condition > [defaults] > built-in default.
struct Inherited<'a> {
    dt: Option<&'a Spanned<f64>>,
    steps: Option<&'a Spanned<i64>>,
    planning_period: Option<&'a Spanned<i64>>,
    score_display: Option<bool>,
    jitter: Option<bool>,
    reward: Option<&'a Spanned<RewardWeights>>,
    vehicle: Option<Model>,
}

struct Validator<'a> {
    text: &'a str,
    file: &'a Path,
}

type V<T> = Result<T, ProtocolError>;

impl Validator<'_> {
    fn err(
        &self,
        span: Range<usize>,
        message: impl Into<String>,
        fix: impl Into<String>,
    ) -> ProtocolError {
        let line = (span != (0..0)).then(|| line_of(self.text, span.start));
        ProtocolError {
            file: self.file.to_path_buf(),
            line,
            message: message.into(),
            fix: fix.into(),
        }
    }

    fn study(&self, raw: RawProtocol) -> V<Study> {
        let name = self.identifier(&raw.study.name, "study name")?;
        let d = &raw.defaults;
        let defaults = Inherited {
            dt: d.dt.as_ref(),
            steps: d.steps.as_ref(),
            planning_period: d.planning_period.as_ref(),
            score_display: d.score_display,
            jitter: d.jitter,
            reward: d.reward.as_ref(),
            vehicle: d.vehicle,
        };
        let mut names = BTreeSet::new();
        self.at_most(&raw.conditions, limits::LIST, "conditions")?;
        for (what, n) in [
            ("[[practice]] blocks", raw.practice.len()),
            ("[[instructions]] screens", raw.instructions.len()),
            ("[[surveys]]", raw.surveys.len()),
        ] {
            if n > limits::LIST {
                return Err(self.err(
                    0..0,
                    format!(
                        "{n} {what} is more than the {} a protocol may have",
                        limits::LIST
                    ),
                    format!("use at most {}", limits::LIST),
                ));
            }
        }
        let surveys = self.surveys(&raw.surveys)?;
        let practice = raw
            .practice
            .iter()
            .map(|p| self.practice(p, &defaults, &mut names))
            .collect::<V<Vec<_>>>()?;
        if raw.conditions.get_ref().is_empty() {
            return Err(self.err(
                raw.conditions.span(),
                "the protocol has no conditions",
                "add at least one [[conditions]] table with a [[conditions.blocks]] table",
            ));
        }
        let mut condition_names = BTreeSet::new();
        let conditions = raw
            .conditions
            .get_ref()
            .iter()
            .map(|c| {
                let cname = self.unique_identifier(
                    &c.name,
                    "condition name",
                    &mut condition_names,
                    "give every condition its own name",
                )?;
                self.condition(c, cname, &defaults, &surveys, &mut names)
            })
            .collect::<V<Vec<_>>>()?;
        let driving_s: f64 = practice
            .iter()
            .chain(conditions.iter().flat_map(|c| &c.blocks))
            .map(|b| b.trials as f64 * b.steps as f64 * b.dt)
            .sum();
        if driving_s > limits::SESSION_S {
            return Err(self.err(
                raw.conditions.span(),
                format!(
                    "the session drives {:.1} hours (every trial's steps x dt, practice \
                     included), more than {} hours",
                    driving_s / 3600.0,
                    limits::SESSION_S / 3600.0
                ),
                "lower trials or steps, or split the study into several sessions (protocols)",
            ));
        }
        Ok(Study {
            name,
            title: raw.study.title.clone(),
            seed: raw.study.seed,
            counterbalance: Counterbalance {
                conditions: raw
                    .counterbalance
                    .conditions
                    .unwrap_or(Ordering::LatinSquare),
                blocks: raw.counterbalance.blocks.unwrap_or(Ordering::Fixed),
                assign: raw
                    .counterbalance
                    .assign
                    .unwrap_or(Assignment::ParticipantNumber),
            },
            session: self.session(&raw.session)?,
            demographics: raw
                .demographics
                .as_ref()
                .map(|d| self.demographics(d))
                .transpose()?,
            instructions: raw
                .instructions
                .iter()
                .map(|i| Instructions {
                    title: i.title.clone(),
                    text: i.text.clone(),
                })
                .collect(),
            practice,
            surveys,
            conditions,
        })
    }

    /// Names become folder names and CSV values: keep them plain.
    fn identifier(&self, s: &Spanned<String>, what: &str) -> V<String> {
        let v = s.get_ref();
        let ok = !v.is_empty()
            && v.len() <= 64
            && v.chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
        if !ok {
            return Err(self.err(
                s.span(),
                format!("{what} '{v}' is empty or has characters other than letters, digits, '_' and '-'"),
                format!("rename it, e.g. \"{}\"", sanitize(v)),
            ));
        }
        Ok(v.clone())
    }

    fn session(&self, s: &RawSession) -> V<SessionSettings> {
        let countdown_s = self.seconds(
            s.countdown_s.as_ref(),
            3.0,
            limits::COUNTDOWN_S,
            "countdown_s",
        )?;
        let brk = self.seconds(
            s.break_between_conditions_s.as_ref(),
            0.0,
            limits::BREAK_S,
            "break_between_conditions_s",
        )?;
        Ok(SessionSettings {
            countdown_s,
            countdown_every_trial: s.countdown_every_trial.unwrap_or(false),
            break_between_conditions_s: brk,
            end_text: s
                .end_text
                .clone()
                .unwrap_or_else(|| "Thank you! The session is over.".into()),
        })
    }

    fn seconds(&self, v: Option<&Spanned<f64>>, default: f64, max: f64, what: &str) -> V<f64> {
        let Some(v) = v else { return Ok(default) };
        let x = *v.get_ref();
        if !(x.is_finite() && (0.0..=max).contains(&x)) {
            return Err(self.err(
                v.span(),
                format!("{what} = {x} is not a duration from 0 to {max} seconds"),
                format!("set {what} to 0 (none) up to {max} seconds"),
            ));
        }
        Ok(x)
    }

    fn surveys(&self, raw: &[RawSurvey]) -> V<Vec<SurveySpec>> {
        let mut names = BTreeSet::new();
        raw.iter()
            .map(|s| {
                let name = self.unique_identifier(
                    &s.name,
                    "survey name",
                    &mut names,
                    "give every [[surveys]] table its own name",
                )?;
                self.at_most(&s.items, limits::LIST, "survey items")?;
                let scale = *s.scale.get_ref();
                if !(2..=11).contains(&scale) {
                    return Err(self.err(
                        s.scale.span(),
                        format!("survey '{name}': scale = {scale} is not a Likert scale"),
                        "use scale = 7 (the paper's 1-to-7 items), or 2 to 11 points",
                    ));
                }
                if s.items.get_ref().is_empty() {
                    return Err(self.err(
                        s.items.span(),
                        format!("survey '{name}' has no items"),
                        "add [[surveys.items]] tables with id, text, left and right",
                    ));
                }
                let mut ids = BTreeSet::new();
                let items = s
                    .items
                    .get_ref()
                    .iter()
                    .map(|i| {
                        let id = self.unique_identifier(
                            &i.id,
                            "survey item id",
                            &mut ids,
                            &format!("give every item of survey '{name}' its own id"),
                        )?;
                        Ok(SurveyItem {
                            id,
                            text: i.text.clone(),
                            left: i.left.clone(),
                            right: i.right.clone(),
                        })
                    })
                    .collect::<V<Vec<_>>>()?;
                Ok(SurveySpec {
                    name,
                    title: s.title.clone(),
                    scale: scale as u8,
                    items,
                })
            })
            .collect()
    }

    fn demographics(&self, d: &RawDemographics) -> V<Demographics> {
        self.at_most(&d.fields, limits::LIST, "demographics fields")?;
        let mut ids = BTreeSet::new();
        let fields = d
            .fields
            .get_ref()
            .iter()
            .map(|f| {
                let id = self.unique_identifier(
                    &f.id,
                    "demographics field id",
                    &mut ids,
                    "give every field its own id",
                )?;
                let kind = match f.kind {
                    FieldKindName::Number => {
                        let (min, max) = (f.min.unwrap_or(0.0), f.max.unwrap_or(150.0));
                        let lim = limits::DEMOGRAPHIC_NUMBER;
                        let bounded = |x: f64| x.is_finite() && x.abs() <= lim;
                        if !(bounded(min) && bounded(max) && min <= max) {
                            return Err(self.err(
                                f.id.span(),
                                format!("field '{id}': min {min} and max {max} are not a range"),
                                format!("set min <= max, both from -{lim} to {lim}"),
                            ));
                        }
                        FieldKind::Number { min, max }
                    }
                    FieldKindName::Choice => {
                        if f.options.len() > limits::LIST {
                            return Err(self.err(
                                f.id.span(),
                                format!(
                                    "choice field '{id}' has {} options, more than {}",
                                    f.options.len(),
                                    limits::LIST
                                ),
                                format!("use 2 to {} options", limits::LIST),
                            ));
                        }
                        if f.options.len() < 2 {
                            return Err(self.err(
                                f.id.span(),
                                format!("choice field '{id}' needs at least two options"),
                                "add options = [\"...\", \"...\"]",
                            ));
                        }
                        FieldKind::Choice {
                            options: f.options.clone(),
                        }
                    }
                    FieldKindName::Text => FieldKind::Text,
                };
                Ok(DemographicField {
                    id,
                    text: f.text.clone(),
                    kind,
                    optional: f.optional,
                })
            })
            .collect::<V<Vec<_>>>()?;
        Ok(Demographics {
            title: d.title.clone(),
            fields,
        })
    }

    fn unique_block_name(&self, name: &Spanned<String>, names: &mut BTreeSet<String>) -> V<String> {
        self.unique_identifier(
            name,
            "block name",
            names,
            "block names (practice and trial blocks) must be unique: they name the rows of \
             trials.csv; rename one",
        )
    }

    /// A valid identifier (see [`Self::identifier`]) not yet in `seen`, which it joins; a
    /// repeated one is an error at its own line, since it would make two rows of the data files
    /// indistinguishable.
    fn unique_identifier(
        &self,
        s: &Spanned<String>,
        what: &str,
        seen: &mut BTreeSet<String>,
        fix: &str,
    ) -> V<String> {
        let v = self.identifier(s, what)?;
        if !seen.insert(v.clone()) {
            return Err(self.err(s.span(), format!("duplicate {what} '{v}'"), fix));
        }
        Ok(v)
    }

    fn scene(&self, s: &Spanned<String>) -> V<SceneKind> {
        s.get_ref().parse::<SceneKind>().map_err(|msg| {
            self.err(
                s.span(),
                msg,
                "set scene = \"highway\", \"intersection\" or \"roundabout\"",
            )
        })
    }

    fn planner(&self, name: &Spanned<String>, params: &toml::Table) -> V<PlannerSpec> {
        let n = &planners::canonical_name(name.get_ref());
        check_planner_name(n).map_err(|(m, f)| self.err(name.span(), m, f))?;
        if planners::NAMES.contains(&n.as_str()) {
            // Building catches bad parameters now rather than in the middle of a session.
            planners::build(n, params, 0).map_err(|e| {
                self.err(
                    name.span(),
                    format!("planner '{n}' rejects its parameters: {e:#}"),
                    "fix planner_params (see the planner's documentation)",
                )
            })?;
        }
        Ok(PlannerSpec {
            name: n.clone(),
            params: params.clone(),
        })
    }

    fn dt(&self, v: Option<&Spanned<f64>>) -> V<f64> {
        let Some(v) = v else { return Ok(0.05) };
        let dt = *v.get_ref();
        if !(dt.is_finite() && (limits::DT.0..=limits::DT.1).contains(&dt)) {
            return Err(self.err(
                v.span(),
                format!("dt = {dt} is not a time step"),
                format!(
                    "dt is the physics step in seconds: use {} to {}, e.g. dt = 0.05",
                    limits::DT.0,
                    limits::DT.1
                ),
            ));
        }
        Ok(dt)
    }

    /// A trial's length in ticks: 1 to [`limits::STEPS`], and at most [`limits::TRIAL_S`]
    /// seconds at the block's `dt`.
    fn steps(&self, v: Option<&Spanned<i64>>, dt: f64) -> V<u32> {
        let steps = self.count(
            v,
            200,
            limits::STEPS,
            "steps",
            "steps is the trial length in ticks",
        )?;
        if steps as f64 * dt > limits::TRIAL_S {
            let span = v.map_or(0..0, |v| v.span());
            return Err(self.err(
                span,
                format!(
                    "steps = {steps} at dt = {dt} is a trial of {:.0} s, longer than {} s",
                    steps as f64 * dt,
                    limits::TRIAL_S
                ),
                format!(
                    "a trial may last up to {} s: lower steps or dt",
                    limits::TRIAL_S
                ),
            ));
        }
        Ok(steps)
    }

    /// A whole number in `1..=max` (`what` names the field, `fix` says what it means).
    fn count(
        &self,
        v: Option<&Spanned<i64>>,
        default: i64,
        max: i64,
        what: &str,
        fix: &str,
    ) -> V<u32> {
        let Some(v) = v else {
            return Ok(default as u32);
        };
        let n = *v.get_ref();
        if !(1..=max).contains(&n) {
            return Err(self.err(
                v.span(),
                format!("{what} = {n} is out of range: it must be 1 to {max}"),
                format!("{fix} (1 to {max})"),
            ));
        }
        Ok(n as u32)
    }

    /// A list no longer than `max` (conditions, blocks, items...).
    fn at_most<T>(&self, list: &Spanned<Vec<T>>, max: usize, what: &str) -> V<()> {
        let n = list.get_ref().len();
        if n > max {
            return Err(self.err(
                list.span(),
                format!("{n} {what} is more than the {max} a protocol may have"),
                format!("use at most {max} {what}; split the study into several protocols"),
            ));
        }
        Ok(())
    }

    fn reward(&self, r: Option<&Spanned<RewardWeights>>) -> V<RewardWeights> {
        let Some(r) = r else {
            return Ok(RewardWeights::default());
        };
        let w = r.get_ref();
        let all = [
            w.robot_human_speed,
            w.robot_collision,
            w.human_speed,
            w.human_off_road,
            w.human_collision,
        ];
        if all
            .iter()
            .any(|x| !(x.is_finite() && x.abs() <= limits::REWARD_WEIGHT))
        {
            return Err(self.err(
                r.span(),
                format!(
                    "a reward weight is not a number from -{0} to {0}",
                    limits::REWARD_WEIGHT
                ),
                format!(
                    "use plain numbers from -{0} to {0} (the paper's are -100 to 1)",
                    limits::REWARD_WEIGHT
                ),
            ));
        }
        Ok(*w)
    }

    fn practice(&self, p: &RawPractice, d: &Inherited, names: &mut BTreeSet<String>) -> V<Block> {
        let name = self.unique_block_name(&p.name, names)?;
        let scene = self.scene(&p.scene)?;
        let dt = self.dt(p.dt.as_ref().or(d.dt))?;
        let steps = self.steps(p.steps.as_ref().or(d.steps), dt)?;
        let trials = match (&p.duration_s, &p.trials) {
            (Some(_), Some(t)) => {
                return Err(self.err(
                    t.span(),
                    format!("practice '{name}' sets both duration_s and trials"),
                    "keep one of them",
                ));
            }
            (None, Some(t)) => self.count(
                Some(t),
                1,
                limits::TRIALS,
                "trials",
                "a practice block needs a number of trials (or duration_s)",
            )? as usize,
            (Some(s), None) => {
                let secs = *s.get_ref();
                if !(secs.is_finite() && secs > 0.0 && secs <= limits::PRACTICE_S) {
                    return Err(self.err(
                        s.span(),
                        format!("practice duration_s = {secs} is not a duration"),
                        format!(
                            "set duration_s to more than 0 and up to {} seconds, e.g. 300",
                            limits::PRACTICE_S
                        ),
                    ));
                }
                (secs / (steps as f64 * dt)).ceil().max(1.0) as usize
            }
            (None, None) => {
                return Err(self.err(
                    p.name.span(),
                    format!("practice '{name}' has neither duration_s nor trials"),
                    "add duration_s = 300 (about five minutes) or trials = N",
                ));
            }
        };
        let planner = match p.robot.get_ref().as_str() {
            "none" => None,
            _ => Some(self.planner(&p.robot, &p.robot_params)?),
        };
        Ok(Block {
            name,
            condition: String::new(),
            scene,
            trials,
            steps,
            dt,
            planner,
            planning_period: self.count(
                d.planning_period,
                DEFAULT_PLANNING_PERIOD as i64,
                limits::PLANNING_PERIOD,
                "planning_period",
                "planning_period is in ticks between planning calls",
            )?,
            reward: self.reward(d.reward)?,
            score_display: d.score_display.unwrap_or(true),
            jitter: d.jitter.unwrap_or(true),
            vehicle: p.vehicle.or(d.vehicle).unwrap_or(Model::PointMass),
            text: p.text.clone(),
        })
    }

    fn condition(
        &self,
        c: &RawCondition,
        cname: String,
        d: &Inherited,
        surveys: &[SurveySpec],
        names: &mut BTreeSet<String>,
    ) -> V<Condition> {
        self.at_most(&c.blocks, limits::LIST, "blocks in a condition")?;
        if c.blocks.get_ref().is_empty() {
            return Err(self.err(
                c.blocks.span(),
                format!("condition '{cname}' has no blocks"),
                "add a [[conditions.blocks]] table after the condition",
            ));
        }
        let survey = c
            .survey
            .as_ref()
            .map(|s| {
                surveys
                    .iter()
                    .position(|x| &x.name == s.get_ref())
                    .ok_or_else(|| {
                        let known: Vec<&str> = surveys.iter().map(|x| x.name.as_str()).collect();
                        self.err(
                            s.span(),
                            format!(
                                "condition '{cname}' asks for survey '{}', which is not defined",
                                s.get_ref()
                            ),
                            if known.is_empty() {
                                "define it in a [[surveys]] table, or remove `survey`".to_string()
                            } else {
                                format!("use one of: {}", known.join(", "))
                            },
                        )
                    })
            })
            .transpose()?;
        let blocks = c
            .blocks
            .get_ref()
            .iter()
            .map(|b| self.block(b, c, &cname, d, names))
            .collect::<V<Vec<_>>>()?;
        Ok(Condition {
            name: cname,
            blocks,
            survey,
            text: c.text.clone(),
        })
    }

    fn block(
        &self,
        b: &RawBlock,
        c: &RawCondition,
        cname: &str,
        d: &Inherited,
        names: &mut BTreeSet<String>,
    ) -> V<Block> {
        let name = self.unique_block_name(&b.name, names)?;
        let scene = self.scene(&b.scene)?;
        let n = *b.trials.get_ref();
        if n < 1 {
            return Err(self.err(
                b.trials.span(),
                format!("block '{name}' has trials = {n}"),
                "a block needs at least 1 trial; remove the block if it should not run",
            ));
        }
        if n > limits::TRIALS {
            return Err(self.err(
                b.trials.span(),
                format!(
                    "block '{name}' has trials = {n}, more than {}",
                    limits::TRIALS
                ),
                format!(
                    "use 1 to {} trials per block; split a longer block in two",
                    limits::TRIALS
                ),
            ));
        }
        let dt = self.dt(b.dt.as_ref().or(d.dt))?;
        let planner_name = b.planner.as_ref().or(c.planner.as_ref()).ok_or_else(|| {
            self.err(
                b.name.span(),
                format!("block '{name}' has no planner"),
                "set planner = \"...\" on the condition or the block",
            )
        })?;
        let params = b.planner_params.as_ref().unwrap_or(&c.planner_params);
        Ok(Block {
            name,
            condition: cname.to_string(),
            scene,
            trials: n as usize,
            steps: self.steps(b.steps.as_ref().or(d.steps), dt)?,
            dt,
            planner: Some(self.planner(planner_name, params)?),
            planning_period: self.count(
                b.planning_period.as_ref().or(d.planning_period),
                DEFAULT_PLANNING_PERIOD as i64,
                limits::PLANNING_PERIOD,
                "planning_period",
                "planning_period is in ticks: use 1 or more (2 ticks = 0.1 s at dt 0.05)",
            )?,
            reward: self.reward(b.reward.as_ref().or(d.reward))?,
            score_display: b.score_display.or(d.score_display).unwrap_or(true),
            jitter: b.jitter.or(d.jitter).unwrap_or(true),
            vehicle: b.vehicle.or(d.vehicle).unwrap_or(Model::PointMass),
            text: b.text.clone(),
        })
    }
}

fn sanitize(s: &str) -> String {
    let out: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .take(64)
        .collect();
    if out.is_empty() {
        "my_name".into()
    } else {
        out
    }
}

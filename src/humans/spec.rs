//! Human spec files (TOML): which simulated human, with every number and rule switchable.
//!
//! A spec has a `kind`: `role_switching` (the Stackelberg driver of simulation 1),
//! `rule_based` (the adaptive humans of simulation 2) or `static` (never adapts). Every field
//! has a default (docs/humans.md lists them), unknown fields are refused, and validation errors
//! name the field and say what a valid value is.

use crate::toys::adaptation::{Adaptation, OnExploited};
use crate::toys::{Environment, ToyKind};
use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A parsed, validated human spec.
#[derive(Clone, Debug, PartialEq)]
pub enum HumanSpec {
    RoleSwitching(RoleSwitchingSpec),
    RuleBased(ToySpec),
    Static(ToySpec),
}

impl HumanSpec {
    pub fn kind(&self) -> &'static str {
        match self {
            HumanSpec::RoleSwitching(_) => "role_switching",
            HumanSpec::RuleBased(_) => "rule_based",
            HumanSpec::Static(_) => "static",
        }
    }

    /// Reads and validates a spec file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = crate::text::read_text(path).map_err(|(e, fix)| {
            let fix = if fix.is_empty() {
                "check the path; the shipped specs are in humans/".into()
            } else {
                fix
            };
            anyhow::anyhow!(
                "cannot read the human spec {}: {e}\n  fix: {fix}",
                path.display()
            )
        })?;
        Self::parse(&text).with_context(|| format!("in the human spec {}", path.display()))
    }

    /// Parses and validates spec text.
    /// Parses and validates a spec. Errors say where (`line N:`, when the problem is at a key
    /// or a line) and end with a `fix:` line.
    pub fn parse(text: &str) -> Result<Self> {
        Self::parse_inner(text).map_err(|e| locate(text, &e))
    }

    fn parse_inner(text: &str) -> Result<Self> {
        let table: toml::Table = match toml::from_str(text) {
            Ok(t) => t,
            Err(e) => {
                let line = e.span().map(|s| line_of(text, s.start));
                bail!(
                    "{}not valid TOML: {}",
                    line.map_or(String::new(), |l| format!("line {l}: ")),
                    crate::text::elide(e.message().trim())
                )
            }
        };
        let kind = match table.get("kind") {
            Some(toml::Value::String(k)) => k.clone(),
            Some(other) => bail!("`kind` must be a string, got {other}"),
            None => {
                bail!("missing `kind`: use kind = \"role_switching\", \"rule_based\" or \"static\"")
            }
        };
        let mut rest = table;
        rest.remove("kind");
        let value = toml::Value::Table(rest);
        let spec = match kind.as_str() {
            "role_switching" => {
                HumanSpec::RoleSwitching(value.try_into().context("in a role_switching spec")?)
            }
            "rule_based" => HumanSpec::RuleBased(value.try_into().context("in a rule_based spec")?),
            "static" => HumanSpec::Static(value.try_into().context("in a static spec")?),
            other => bail!(
                "unknown kind '{other}': use \"role_switching\" (simulation 1), \"rule_based\" or \
                 \"static\" (simulation 2)"
            ),
        };
        spec.validate()?;
        Ok(spec)
    }

    pub fn validate(&self) -> Result<()> {
        match self {
            HumanSpec::RoleSwitching(s) => s.validate(),
            HumanSpec::RuleBased(s) | HumanSpec::Static(s) => s.validate(),
        }
    }
}

/// The Boltzmann driver's role in the Stackelberg game (the human's z in simulation 1).
fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// The line that sets `key`, inside `[section]` when given.
fn key_line(text: &str, section: Option<&str>, key: &str) -> Option<usize> {
    let mut current: Option<String> = None;
    for (i, raw) in text.lines().enumerate() {
        let l = raw.trim();
        if let Some(h) = l.strip_prefix('[').and_then(|r| r.strip_suffix(']')) {
            current = Some(h.trim_matches(['[', ']']).trim().to_string());
            continue;
        }
        let k = l.split('=').next().unwrap_or("").trim();
        if k == key && l.contains('=') && section.is_none_or(|s| current.as_deref() == Some(s)) {
            return Some(i + 1);
        }
    }
    None
}

/// A spec error with its line (found from the key it names) and a fix.
fn locate(text: &str, e: &anyhow::Error) -> anyhow::Error {
    let full = crate::text::elide(&format!("{e:#}"));
    if full.contains("\n  fix: ") {
        return anyhow::anyhow!(full);
    }
    let msg = full
        .trim()
        .replace("\nin `", " in `")
        .trim_start_matches("in a role_switching spec: ")
        .trim_start_matches("in a rule_based spec: ")
        .trim_start_matches("in a static spec: ")
        .to_string();
    // "[circle] start: ...", "beta = -1 is invalid: ...", "unknown field `x`", "missing `kind`".
    let (section, rest) = match msg.strip_prefix('[').and_then(|r| r.split_once("] ")) {
        Some((sec, rest)) => (Some(sec.to_string()), rest.to_string()),
        None => (None, msg.clone()),
    };
    let quoted = |r: &str| r.split('`').nth(1).map(str::to_string);
    let key = if rest.starts_with("unknown field") {
        quoted(&rest)
    } else if let Some((_, r)) = rest.rsplit_once(" in `") {
        r.split('`').next().map(str::to_string)
    } else {
        rest.split([' ', ':']).next().map(str::to_string)
    };
    let line = key
        .as_deref()
        .and_then(|k| key_line(text, section.as_deref(), k).or_else(|| key_line(text, None, k)))
        .or_else(|| {
            msg.strip_prefix("line ")
                .and_then(|r| r.split(':').next())
                .and_then(|n| n.parse().ok())
        });
    let (message, fix) = match msg.split_once(" is invalid: ") {
        Some((what, fix)) => (format!("{what} is invalid"), fix.to_string()),
        None if msg.contains("unknown field") => (
            msg.clone(),
            "remove or rename the field: the message lists the ones this kind accepts \
             (docs/humans.md)"
                .into(),
        ),
        None if msg.contains("invalid type") => (
            msg.clone(),
            "write numbers without quotes, names in \"quotes\", lists in [brackets] \
             (docs/humans.md)"
                .into(),
        ),
        None if msg.contains("unknown rule") => {
            (msg.clone(), "use one of the rules the message lists".into())
        }
        None if msg.contains(": use ") => {
            let (what, fix) = msg.split_once(": use ").expect("checked");
            (what.to_string(), format!("use {fix}"))
        }
        None => (
            msg.clone(),
            "see docs/humans.md for the fields of each kind and their ranges".into(),
        ),
    };
    let message = message
        .trim_start_matches(&format!("line {}: ", line.unwrap_or(0)))
        .to_string();
    match line {
        Some(l) => anyhow::anyhow!("line {l}: {message}\n  fix: {fix}"),
        None => anyhow::anyhow!("{message}\n  fix: {fix}"),
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// Plays second: responds to the robot's plan (yields when it merges).
    Follower,
    /// Plays first: expects the robot to respond (holds its speed or accelerates to pass).
    Leader,
}

/// What counts as "the robot merged in front of the human" for the switching rule.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MergeRule {
    /// The interaction's `robot_first` event (the robot got in front on the human's route).
    RobotFirst,
    /// The robot ended the interaction in the human's lane, ahead of it by at most `merge_gap`.
    CutIn,
    /// The robot was ahead of the human (in any lane) when the interaction ended: the criterion
    /// of the authors' simulation-1 code (robot ahead at the interaction's last step).
    AheadAtEnd,
}

/// The role-switching Stackelberg driver of simulation 1.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RoleSwitchingSpec {
    /// Rationality of the Boltzmann driver (the authors' code uses beta = 1).
    pub beta: f64,
    pub start_role: Role,
    /// k: switch to leader when the robot merged in front in more than k ...
    pub threshold: usize,
    /// ... of the last m interactions.
    pub window: usize,
    pub merge: MergeRule,
    /// For `merge = "cut_in"`: the largest gap (m) ahead of the human that counts.
    pub merge_gap: f64,
    /// Revert to follower after an interaction with a collision.
    pub revert_on_crash: bool,
    /// Forget the remembered merges when the role changes. Only a leader starter's count
    /// depends on it (after its first crash it counts from that crash on): a follower starter's
    /// one switch, to leader, lasts until a crash, and a reverting crash restarts the count.
    pub forget_on_switch: bool,
    /// Ticks between seeing the state and acting on it.
    pub reaction_delay: usize,
    /// Seconds the driver holds a chosen manoeuvre before it decides again (0: every tick). A
    /// driver who re-draws its manoeuvre every tick wanders across lanes.
    pub decision_period: f64,
    /// Standard deviation of Gaussian noise on the steering (1/m) and pedals (m/s^2).
    pub steer_noise: f64,
    pub pedal_noise: f64,
}

impl Default for RoleSwitchingSpec {
    fn default() -> Self {
        RoleSwitchingSpec {
            beta: 1.0,
            start_role: Role::Follower,
            threshold: 3,
            window: 6,
            merge: MergeRule::AheadAtEnd,
            merge_gap: 20.0,
            revert_on_crash: true,
            forget_on_switch: false,
            reaction_delay: 0,
            decision_period: 1.0,
            steer_noise: 0.0,
            pedal_noise: 0.0,
        }
    }
}

fn check(ok: bool, msg: impl FnOnce() -> String) -> Result<()> {
    if ok { Ok(()) } else { bail!(msg()) }
}

fn check_window(threshold: usize, window: usize, what: &str) -> Result<()> {
    check((1..=32).contains(&window), || {
        format!("window = {window} is invalid: use 1 to 32 (the interactions the human remembers)")
    })?;
    check(threshold < window, || {
        format!(
            "threshold = {threshold} must be smaller than window = {window}: the human switches \
             when {what} in more than `threshold` of the last `window` interactions"
        )
    })
}

fn check_sd(name: &str, v: f64, max: f64) -> Result<()> {
    check(v.is_finite() && (0.0..=max).contains(&v), || {
        format!("{name} = {v} is invalid: use a standard deviation from 0 to {max}")
    })
}

impl RoleSwitchingSpec {
    pub fn validate(&self) -> Result<()> {
        check(
            self.beta.is_finite() && self.beta > 0.0 && self.beta <= 100.0,
            || {
                format!(
                    "beta = {} is invalid: use a rationality above 0 and up to 100 (1 is the \
                     paper's)",
                    self.beta
                )
            },
        )?;
        check_window(self.threshold, self.window, "the robot merged in front")?;
        check(
            self.merge_gap.is_finite() && self.merge_gap > 0.0 && self.merge_gap <= 1000.0,
            || {
                format!(
                    "merge_gap = {} is invalid: use a distance above 0 and up to 1000 metres",
                    self.merge_gap
                )
            },
        )?;
        check(self.reaction_delay <= 100, || {
            format!(
                "reaction_delay = {} ticks is invalid: use 0 to 100 ticks",
                self.reaction_delay
            )
        })?;
        check(
            self.decision_period.is_finite() && (0.0..=10.0).contains(&self.decision_period),
            || {
                format!(
                    "decision_period = {} is invalid: use 0 (decide every tick) to 10 seconds",
                    self.decision_period
                )
            },
        )?;
        check_sd("steer_noise", self.steer_noise, 1.0)?;
        check_sd("pedal_noise", self.pedal_noise, 10.0)
    }
}

/// The adaptation numbers of a simulation-2 human (see [`Adaptation`]); each optional so that
/// an environment's section can override the spec-wide ones.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AdaptationSpec {
    pub window: Option<usize>,
    pub threshold: Option<usize>,
    pub calm: Option<usize>,
    pub random_switch: Option<f64>,
}

impl AdaptationSpec {
    fn or(&self, base: &AdaptationSpec) -> AdaptationSpec {
        AdaptationSpec {
            window: self.window.or(base.window),
            threshold: self.threshold.or(base.threshold),
            calm: self.calm.or(base.calm),
            random_switch: self.random_switch.or(base.random_switch),
        }
    }
}

/// Defaults of [`AdaptationSpec`]: k = 3 of m = 6 as in simulation 1, evasive for 5 interactions.
pub const DEFAULT_WINDOW: usize = 6;
pub const DEFAULT_THRESHOLD: usize = 3;
pub const DEFAULT_CALM: usize = 5;

/// One environment's section of a simulation-2 spec.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ToyEnvSpec {
    /// Rules a human may start with (each simulated human draws one); default: the
    /// environment's responsive rules.
    pub start: Option<Vec<String>>,
    /// Rule -> the rule it switches to when exploited; default: see [`default_on_exploited`].
    pub on_exploited: Option<std::collections::BTreeMap<String, String>>,
    /// Overrides of the spec-wide `[adaptation]` numbers for this environment.
    pub window: Option<usize>,
    pub threshold: Option<usize>,
    pub calm: Option<usize>,
    pub random_switch: Option<f64>,
}

impl ToyEnvSpec {
    fn adaptation(&self) -> AdaptationSpec {
        AdaptationSpec {
            window: self.window,
            threshold: self.threshold,
            calm: self.calm,
            random_switch: self.random_switch,
        }
    }
}

/// A simulation-2 human (`rule_based` or `static`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ToySpec {
    pub adaptation: AdaptationSpec,
    pub circle: ToyEnvSpec,
    pub driving: ToyEnvSpec,
    pub robot: ToyEnvSpec,
}

/// The rules a human starts with by default: the ones the robot can influence.
pub fn default_start(kind: ToyKind) -> Vec<usize> {
    match kind {
        ToyKind::Circle => vec![0],
        ToyKind::Driving => vec![0, 3],
        ToyKind::Robot => vec![0, 1],
    }
}

/// Where an exploited human goes by default. In Circle, from a responsive rule to one that
/// ignores the robot. In Driving and Robot, a responsive rule turns to its contrary ("avoid"
/// becomes "follow", a blocker; "follow_side" becomes "contrary_side"), so that the move that
/// used to influence the human now pushes it the other way; Driving's "copy" starts cycling.
/// (Robot's exploited rules used to be the cycles, which still hand the robot its goal every
/// third interaction for free: `humans/rule_based_cycle_evasion.toml` keeps that human,
/// docs/simulations.md has why it was changed.)
pub fn default_on_exploited(kind: ToyKind) -> Vec<usize> {
    match kind {
        ToyKind::Circle => vec![2, 3, 2, 3],
        ToyKind::Driving => vec![1, 1, 2, 2],
        ToyKind::Robot => vec![1, 0, 2, 3],
    }
}

/// One environment's human, resolved to indices.
#[derive(Clone, Debug, PartialEq)]
pub struct ToyHumanParams {
    pub start: Vec<usize>,
    pub adaptation: Adaptation,
}

fn phi_index(env: &dyn Environment, name: &str, field: &str) -> Result<usize> {
    env.phi_names()
        .iter()
        .position(|n| *n == name)
        .with_context(|| {
            format!(
                "[{}] {field}: unknown rule '{name}'; the {} rules are {}",
                env.kind().name(),
                env.kind().name(),
                env.phi_names().join(", ")
            )
        })
}

impl ToySpec {
    fn section(&self, kind: ToyKind) -> &ToyEnvSpec {
        match kind {
            ToyKind::Circle => &self.circle,
            ToyKind::Driving => &self.driving,
            ToyKind::Robot => &self.robot,
        }
    }

    /// The human of one environment; `adaptive = false` for a static spec.
    pub fn resolve(&self, kind: ToyKind, adaptive: bool) -> Result<ToyHumanParams> {
        let env = kind.env();
        let sec = self.section(kind);
        let start = match &sec.start {
            Some(names) => {
                if names.is_empty() {
                    bail!("[{}] start is empty: list at least one rule", kind.name());
                }
                names
                    .iter()
                    .map(|n| phi_index(env, n, "start"))
                    .collect::<Result<Vec<_>>>()?
            }
            None => default_start(kind),
        };
        if !adaptive {
            return Ok(ToyHumanParams {
                start,
                adaptation: Adaptation::never(),
            });
        }
        let mut map = default_on_exploited(kind);
        if let Some(m) = &sec.on_exploited {
            for (from, to) in m {
                let f = phi_index(env, from, "on_exploited")?;
                map[f] = phi_index(env, to, "on_exploited")?;
            }
        }
        let a = sec.adaptation().or(&self.adaptation);
        let window = a.window.unwrap_or(DEFAULT_WINDOW);
        let threshold = a.threshold.unwrap_or(DEFAULT_THRESHOLD);
        check_window(threshold, window, "the robot succeeded")
            .with_context(|| format!("[{}]", kind.name()))?;
        let random_switch = a.random_switch.unwrap_or(0.0);
        check((0.0..=1.0).contains(&random_switch), || {
            format!(
                "[{}] random_switch = {random_switch} is invalid: use a probability in [0, 1]",
                kind.name()
            )
        })?;
        let calm = a.calm.unwrap_or(DEFAULT_CALM);
        check(calm <= 1000, || {
            format!(
                "[{}] calm = {calm} is invalid: use 0 to 1000 interactions",
                kind.name()
            )
        })?;
        Ok(ToyHumanParams {
            start,
            adaptation: Adaptation {
                window,
                threshold,
                on_exploited: OnExploited::Map(map),
                calm,
                random_switch,
            },
        })
    }

    pub fn validate(&self) -> Result<()> {
        for kind in ToyKind::ALL {
            self.resolve(kind, true)?;
        }
        Ok(())
    }
}

/// The default simulation-2 spec (humans/rule_based.toml says the same).
pub fn default_rule_based() -> HumanSpec {
    HumanSpec::RuleBased(ToySpec::default())
}

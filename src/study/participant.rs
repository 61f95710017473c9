//! The simulated participant of a headless session: a driver for the human's car and answers to
//! the surveys and the demographics form.
//!
//! The driver is built fresh for every trial from the trial's seed and the block's history (the
//! same contract the robot has), so a resumed headless session drives exactly as an
//! uninterrupted one. Two drivers can take the wheel: the `lane_keeper` (a built-in name or a
//! file with `kind = "lane_keeper"`) and simulation 1's role-switching Boltzmann driver (a
//! `humans/` spec with `kind = "role_switching"`), so that a researcher can try a protocol's
//! planners against a human that adapts as the paper's does before booking the lab.

use super::protocol::{FieldKind, MULTI_SEPARATOR, Study, SurveyItem};
use crate::humans::spec::{MergeRule, RoleSwitchingSpec};
use crate::humans::{HumanDriver, HumanSpec, RoleSwitchingDriver};
use crate::influence::history::InteractionEvents;
use crate::world::track::{Target, track};
use crate::world::{Control, State, World};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;
use std::path::Path;

/// How the simulated participant answers Likert items.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Answers {
    /// Seeded uniform answers.
    Random,
    /// Always the middle of the scale.
    Midpoint,
}

/// A lane-keeping driver: follows its route at a speed drawn per trial from `speed`, a little
/// faster after interactions in which the robot cut in front (a crude long-term adaptation, so
/// that histories matter in tests).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LaneKeeperSpec {
    #[serde(default = "default_speed")]
    pub speed: [f64; 2],
    /// m/s added per earlier interaction in the block where the robot went first.
    #[serde(default)]
    pub adapt: f64,
    #[serde(default = "default_answers")]
    pub answers: Answers,
    /// The chance of answering each screening question with a correct answer right (1: always,
    /// 0: never, so that a pilot can try a protocol's screened-out path).
    #[serde(default = "default_screening")]
    pub screening_accuracy: f64,
}

fn default_screening() -> f64 {
    1.0
}

fn default_speed() -> [f64; 2] {
    [20.0, 28.0]
}

fn default_answers() -> Answers {
    Answers::Random
}

impl LaneKeeperSpec {
    /// Speeds from 0 to 60 m/s (lower first), adapt from -10 to 10 m/s per interaction.
    pub fn validate(&self) -> anyhow::Result<()> {
        let [lo, hi] = self.speed;
        let speed_ok = |v: f64| v.is_finite() && (0.0..=60.0).contains(&v);
        if !(speed_ok(lo) && speed_ok(hi) && lo <= hi) {
            anyhow::bail!(
                "speed = [{lo}, {hi}] is not a range of speeds\n  fix: give [lowest, highest] \
                 in m/s, both from 0 to 60, e.g. speed = [20, 28]"
            );
        }
        if !(0.0..=1.0).contains(&self.screening_accuracy) {
            anyhow::bail!(
                "screening_accuracy = {} is not a probability\n  fix: use 0 (every screening \
                 answer wrong) to 1 (every one right, the default)",
                self.screening_accuracy
            );
        }
        if !(self.adapt.is_finite() && (-10.0..=10.0).contains(&self.adapt)) {
            anyhow::bail!(
                "adapt = {} is out of range\n  fix: use -10 to 10 m/s per earlier trial where \
                 the robot went first, e.g. adapt = 0.5",
                self.adapt
            );
        }
        Ok(())
    }
}

impl Default for LaneKeeperSpec {
    fn default() -> Self {
        LaneKeeperSpec {
            speed: default_speed(),
            adapt: 0.5,
            answers: Answers::Random,
            screening_accuracy: 1.0,
        }
    }
}

#[derive(Deserialize)]
struct SpecFile {
    kind: String,
    #[serde(flatten)]
    rest: toml::Table,
}

/// Who drives the human's car.
#[derive(Clone, Debug, PartialEq)]
pub enum DriverSpec {
    LaneKeeper(LaneKeeperSpec),
    /// Simulation 1's driver: follower until the robot merged in front too often, then leader.
    RoleSwitching(RoleSwitchingSpec),
}

/// A simulated participant: its driver and how it answers, from a spec given by name
/// (`lane_keeper`) or file.
#[derive(Clone, Debug, PartialEq)]
pub struct SimulatedParticipant {
    pub name: String,
    pub driver: DriverSpec,
    pub answers: Answers,
    /// [`LaneKeeperSpec::screening_accuracy`] (1 for simulation 1's drivers).
    pub screening_accuracy: f64,
}

/// The name a participant drawn from a population carries (in the manifest, so that resume and
/// replay draw it again): `FILE#seed=S,human=N`, human N of a run with seed S
/// ([`crate::humans::population::Population::draw`]).
pub fn drawn_name(population: &Path, seed: u64, human: usize) -> String {
    format!("{}#seed={seed},human={human}", population.display())
}

impl SimulatedParticipant {
    pub fn load(spec: &str) -> anyhow::Result<Self> {
        if spec == "lane_keeper" {
            return Ok(Self::lane_keeper(spec.into(), LaneKeeperSpec::default()));
        }
        if let Some((file, draw)) = spec.rsplit_once("#seed=") {
            return Self::drawn(spec, file, draw);
        }
        let path = Path::new(spec);
        let text = crate::study::protocol::read_text(path).map_err(|(e, fix)| {
            let fix = if fix.is_empty() {
                "give a spec file, or the built-in name lane_keeper".into()
            } else {
                fix
            };
            anyhow::anyhow!("cannot read human spec {spec}: {e}\n  fix: {fix}")
        })?;
        let at = |e: &toml::de::Error| {
            e.span().map_or(String::new(), |s| {
                format!(
                    ":{}",
                    text[..s.start.min(text.len())].matches('\n').count() + 1
                )
            })
        };
        let file: SpecFile = toml::from_str(&text).map_err(|e| {
            anyhow::anyhow!(
                "{spec}{}: {}\n  fix: check the TOML at that line (key = value, names in \
                 \"quotes\"); docs/humans.md lists each kind's fields",
                at(&e),
                crate::study::protocol::elide(e.message().trim())
            )
        })?;
        let name = path.display().to_string();
        if file.kind == "lane_keeper" {
            let lk: LaneKeeperSpec =
                toml::Value::Table(file.rest)
                    .try_into()
                    .map_err(|e: toml::de::Error| {
                        anyhow::anyhow!(
                            "{spec}: {}\n  fix: a lane_keeper spec takes speed = [low, high], \
                             adapt and answers (docs/humans.md)",
                            crate::study::protocol::elide(e.message().trim())
                        )
                    })?;
            lk.validate().map_err(|e| anyhow::anyhow!("{spec}: {e}"))?;
            return Ok(Self::lane_keeper(name, lk));
        }
        if crate::humans::population::Population::parse(&text).is_ok_and(|p| !p.columns.is_empty())
        {
            anyhow::bail!(
                "{spec} is a population (its values are distributions to draw from), not one \
                 human\n  fix: pass it as `--population {spec}`: each participant is then drawn \
                 from it, as `simulate --population` draws each human"
            );
        }
        Self::from_text(name, spec, &text)
    }

    /// Participant `draw` ("S,human=N") of the population in `file` ([`drawn_name`]).
    fn drawn(spec: &str, file: &str, draw: &str) -> anyhow::Result<Self> {
        let bad = || {
            anyhow::anyhow!(
                "{spec}: a drawn participant is named FILE#seed=S,human=N\n  fix: start it with \
                 `headless --population FILE`, which names it"
            )
        };
        let (seed, human) = draw.split_once(",human=").ok_or_else(bad)?;
        let (seed, human): (u64, usize) = (
            seed.parse().map_err(|_| bad())?,
            human.parse().map_err(|_| bad())?,
        );
        let pop = crate::humans::population::Population::load(Path::new(file))?;
        let drawn = pop.draw(seed, human)?;
        Self::from_text(spec.to_string(), spec, &drawn.text)
    }

    /// A participant from a spec's text (`spec` names it in errors).
    fn from_text(name: String, spec: &str, text: &str) -> anyhow::Result<Self> {
        // A humans:: spec: validated there, so that its own errors show.
        match HumanSpec::parse(text).map_err(|e| anyhow::anyhow!("{spec}: {e:#}"))? {
            HumanSpec::RoleSwitching(rs) if rs.merge == MergeRule::CutIn => anyhow::bail!(
                "{spec}: merge = \"cut_in\" needs where the cars ended in earlier trials, which \
                 trials.csv does not keep (a headless session rebuilds its driver from the log \
                 every trial, so that a resumed session drives as an uninterrupted one)\n  fix: \
                 use merge = \"ahead_at_end\" or \"robot_first\" for a headless study (for a \
                 population, leave cut_in out of its merge choices), or run this spec with \
                 `influence-sim simulate sim1 --human`"
            ),
            HumanSpec::RoleSwitching(rs) => Ok(SimulatedParticipant {
                name,
                driver: DriverSpec::RoleSwitching(rs),
                answers: Answers::Random,
                screening_accuracy: 1.0,
            }),
            other => anyhow::bail!(
                "{spec}: a '{}' human lives in simulation 2's toy environments and cannot drive \
                 a car\n  fix: use --human lane_keeper, a spec with kind = \"lane_keeper\", or a \
                 role_switching spec such as humans/role_switching.toml",
                other.kind()
            ),
        }
    }

    fn lane_keeper(name: String, spec: LaneKeeperSpec) -> Self {
        SimulatedParticipant {
            name,
            answers: spec.answers,
            screening_accuracy: spec.screening_accuracy,
            driver: DriverSpec::LaneKeeper(spec),
        }
    }

    /// The driver for one trial. A role-switching driver reads its role for this trial from the
    /// block's history (g_l, eq. I4) in `begin_interaction`.
    pub fn driver(&self, seed: u64, history: &[InteractionEvents]) -> Box<dyn HumanDriver> {
        let spec = match &self.driver {
            DriverSpec::RoleSwitching(rs) => return Box::new(RoleSwitchingDriver::new(rs, seed)),
            DriverSpec::LaneKeeper(lk) => lk,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let [lo, hi] = spec.speed;
        let base = if hi > lo {
            rng.random_range(lo..hi)
        } else {
            lo
        };
        let pushed = history.iter().filter(|e| e.robot_first).count() as f64;
        Box::new(LaneKeeper {
            speed: base + spec.adapt * pushed,
            spec: spec.clone(),
        })
    }

    /// A Likert answer (1..=scale) and a response time, for one item.
    pub fn likert(&self, rng: &mut ChaCha8Rng, scale: u8) -> (u8, f64) {
        let v = match self.answers {
            Answers::Random => rng.random_range(1..=scale),
            Answers::Midpoint => scale.div_ceil(2),
        };
        // Whole 1/1024 s, so that the headless clock stays on its grid.
        (v, rng.random_range(1024..6144) as f64 / 1024.0)
    }

    /// Answers to demographics field `i`.
    pub fn demographic(&self, study: &Study, i: usize, rng: &mut ChaCha8Rng) -> String {
        let Some(d) = &study.demographics else {
            return String::new();
        };
        let field = &d.fields[i];
        match &field.kind {
            // Spread over the field's range like every other answer (the midpoint only for
            // `answers = "midpoint"`): a pilot's ages are not all one number.
            FieldKind::Choice { options } => options[rng.random_range(0..options.len())].clone(),
            FieldKind::Text => "simulated".into(),
            _ => self.answer(field, 7, rng),
        }
    }

    /// An answer to a screening question: one with a correct answer is answered right with
    /// probability [`Self::screening_accuracy`], else wrongly; the others as any question.
    pub fn screening_answer(&self, item: &SurveyItem, rng: &mut ChaCha8Rng) -> String {
        let Some(correct) = &item.correct else {
            return self.answer(item, 7, rng);
        };
        if rng.random::<f64>() < self.screening_accuracy {
            return correct.clone();
        }
        let other = |options: &[String]| {
            options
                .iter()
                .find(|o| !item.is_correct(o))
                .cloned()
                .unwrap_or_default()
        };
        match &item.kind {
            FieldKind::Choice { options } | FieldKind::Multi { options, .. } => other(options),
            FieldKind::Number { min, max } => match item.is_correct(&min.to_string()) {
                true => max.to_string(),
                false => min.to_string(),
            },
            _ => "I am not sure".into(),
        }
    }

    /// An answer to any item but a survey's Likert ones (which [`Self::likert`] answers, as it
    /// did before the other types), as surveys.csv logs it.
    pub fn answer(&self, item: &SurveyItem, scale: u8, rng: &mut ChaCha8Rng) -> String {
        let mid = matches!(self.answers, Answers::Midpoint);
        let pick =
            |rng: &mut ChaCha8Rng, n: usize| if mid { n / 2 } else { rng.random_range(0..n) };
        match &item.kind {
            FieldKind::Likert { .. } => {
                let scale = match item.kind {
                    FieldKind::Likert { scale: Some(s) } => s,
                    _ => scale,
                };
                (pick(rng, scale as usize) + 1).to_string()
            }
            FieldKind::Number { min, max } => {
                let x = if mid {
                    (min + max) / 2.0
                } else {
                    rng.random_range(*min..=*max)
                };
                let round = x.round();
                if (*min..=*max).contains(&round) {
                    round
                } else {
                    x
                }
                .to_string()
            }
            FieldKind::Slider { min, max, step } => {
                let n = ((max - min) / step).round() as usize + 1;
                (min + step * pick(rng, n) as f64).to_string()
            }
            FieldKind::Choice { options } => options[pick(rng, options.len())].clone(),
            FieldKind::Multi {
                options,
                min,
                max,
                exclusive,
            } => {
                let k = if mid {
                    *min
                } else {
                    rng.random_range(*min..=*max)
                };
                let mut idx: Vec<usize> = (0..options.len()).collect();
                if !mid {
                    use rand::seq::SliceRandom;
                    idx.shuffle(rng);
                }
                let mut chosen = idx[..k].to_vec();
                // An option that stands alone is the whole answer.
                if let Some(&alone) = chosen.iter().find(|&&i| exclusive.contains(&options[i]))
                    && k > 1
                {
                    chosen = vec![alone];
                }
                chosen.sort_unstable();
                let picked: Vec<&str> = chosen.iter().map(|&i| options[i].as_str()).collect();
                picked.join(&MULTI_SEPARATOR.to_string())
            }
            FieldKind::Text => "simulated".into(),
            FieldKind::FreeText {
                min_chars,
                max_chars,
                ..
            } => {
                let mut text = String::from("A simulated participant's answer.");
                while text.chars().count() < *min_chars {
                    text.push_str(" More text.");
                }
                text.chars()
                    .take(*max_chars)
                    .collect::<String>()
                    .trim()
                    .to_string()
            }
        }
    }
}

struct LaneKeeper {
    speed: f64,
    spec: LaneKeeperSpec,
}

impl HumanDriver for LaneKeeper {
    fn begin_interaction(&mut self, _world: &World, _history: &[InteractionEvents]) {}

    fn act(&mut self, world: &World, state: &State, _robot_last: Control) -> Control {
        track(
            &world.scene.human_car,
            &state.human,
            &world.scene.human_route,
            Target {
                offset: 0.0,
                speed: self.speed,
            },
        )
    }

    /// Passes when its speed for this trial is in the upper half of its range: with `adapt`,
    /// a robot that went first pushes it up, so that it passes more as the block goes on.
    fn goes_first(&mut self, _world: &World, _state: &State) -> bool {
        let [lo, hi] = self.spec.speed;
        self.speed >= (lo + hi) / 2.0
    }

    fn truth(&self) -> (String, String) {
        (
            format!("speed {:.2}", self.speed),
            format!("adapt {}", self.spec.adapt),
        )
    }
}

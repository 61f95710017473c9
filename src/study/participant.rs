//! The simulated participant of a headless session: a driver for the human's car and answers to
//! the surveys and the demographics form.
//!
//! The driver is built fresh for every trial from the trial's seed and the block's history (the
//! same contract the robot has), so a resumed headless session drives exactly as an
//! uninterrupted one. TODO: load the sims engineer's human spec files through `humans::` once
//! they land on main; until then a spec is `lane_keeper` or a TOML file with
//! `kind = "lane_keeper"`.

use super::protocol::{FieldKind, Study};
use crate::humans::HumanDriver;
use crate::influence::history::InteractionEvents;
use crate::planners::track::{Target, track};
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
}

fn default_speed() -> [f64; 2] {
    [20.0, 28.0]
}

fn default_answers() -> Answers {
    Answers::Random
}

impl Default for LaneKeeperSpec {
    fn default() -> Self {
        LaneKeeperSpec {
            speed: default_speed(),
            adapt: 0.5,
            answers: Answers::Random,
        }
    }
}

#[derive(Deserialize)]
struct SpecFile {
    kind: String,
    #[serde(flatten)]
    rest: toml::Table,
}

/// A simulated participant: its spec, by name (`lane_keeper`) or file.
#[derive(Clone, Debug, PartialEq)]
pub struct SimulatedParticipant {
    pub name: String,
    pub spec: LaneKeeperSpec,
}

impl SimulatedParticipant {
    pub fn load(spec: &str) -> anyhow::Result<Self> {
        if spec == "lane_keeper" {
            return Ok(SimulatedParticipant {
                name: spec.into(),
                spec: LaneKeeperSpec::default(),
            });
        }
        let path = Path::new(spec);
        let text = std::fs::read_to_string(path).map_err(|e| {
            anyhow::anyhow!(
                "cannot read human spec {spec}: {e}\n  fix: give a spec file, or the built-in \
                 name lane_keeper"
            )
        })?;
        let file: SpecFile =
            toml::from_str(&text).map_err(|e| anyhow::anyhow!("{spec}: {}", e.message()))?;
        if file.kind != "lane_keeper" {
            // A humans:: spec: validate it so that its own errors show, then say what is missing.
            crate::humans::HumanSpec::parse(&text).map_err(|e| anyhow::anyhow!("{spec}: {e:#}"))?;
            anyhow::bail!(
                "{spec}: a '{}' human cannot drive a headless study session yet (no driving \
                 HumanDriver for it in this build)\n  fix: use --human lane_keeper or a spec \
                 with kind = \"lane_keeper\"",
                file.kind
            );
        }
        let spec_v: LaneKeeperSpec = toml::Value::Table(file.rest)
            .try_into()
            .map_err(|e: toml::de::Error| anyhow::anyhow!("{spec}: {}", e.message()))?;
        Ok(SimulatedParticipant {
            name: path.display().to_string(),
            spec: spec_v,
        })
    }

    /// The driver for one trial.
    pub fn driver(&self, seed: u64, history: &[InteractionEvents]) -> Box<dyn HumanDriver> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let [lo, hi] = self.spec.speed;
        let base = if hi > lo {
            rng.random_range(lo..hi)
        } else {
            lo
        };
        let pushed = history.iter().filter(|e| e.robot_first).count() as f64;
        Box::new(LaneKeeper {
            speed: base + self.spec.adapt * pushed,
            spec: self.spec.clone(),
        })
    }

    /// A Likert answer (1..=scale) and a response time, for one item.
    pub fn likert(&self, rng: &mut ChaCha8Rng, scale: u8) -> (u8, f64) {
        let v = match self.spec.answers {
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
        match &d.fields[i].kind {
            FieldKind::Number { min, max } => ((min + max) / 2.0).round().to_string(),
            FieldKind::Choice { options } => options[rng.random_range(0..options.len())].clone(),
            FieldKind::Text => "simulated".into(),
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

    fn truth(&self) -> (String, String) {
        (
            format!("speed {:.2}", self.speed),
            format!("adapt {}", self.spec.adapt),
        )
    }
}

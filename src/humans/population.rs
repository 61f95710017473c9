//! Populations of simulated humans: a human spec in which any value may be a distribution, so
//! that `simulate --population FILE` meets a different person in every human it draws.
//!
//! ```toml
//! kind = "role_switching"
//! beta = { uniform = [0.5, 2.0] }                      # a real number, uniform on [a, b]
//! window = { int = [3, 10] }                           # an integer, uniform on a..=b
//! merge = { choice = ["ahead_at_end", "robot_first"], weights = [3, 1] }
//! revert_on_crash = true                               # a fixed value, as in a spec
//! ```
//!
//! Each human's draw comes from its own seed (the run's seed and the human's index), so the same
//! human is the same person for every method, in every shard. A draw that the spec's own
//! validation refuses (a threshold not below the window) is drawn again: the population is the
//! distribution restricted to valid humans.

use super::HumanSpec;
use anyhow::{Context, Result, bail};
use rand::{Rng, SeedableRng};

/// The seed stream of population draws (apart from the humans' own behaviour streams).
const STREAM: u64 = 0x9090;

/// Draws before a population whose draws all fail validation is an error.
const MAX_TRIES: usize = 1000;

/// One distribution of a population file.
#[derive(Clone, Debug, PartialEq)]
enum Dist {
    Uniform(f64, f64),
    Int(i64, i64),
    Choice(Vec<toml::Value>, Vec<f64>),
}

/// A parsed population: the spec template, with the path of each distribution.
#[derive(Clone, Debug)]
pub struct Population {
    template: toml::Table,
    /// Each distribution with its dotted path, found once when parsing.
    dists: Vec<(String, Dist)>,
    /// Dotted paths of the drawn fields (`adaptation.window`), in alphabetical order: the
    /// columns of humans.csv.
    pub columns: Vec<String>,
    pub text: String,
}

/// One drawn human: its spec, the spec's text, and the drawn values by column.
#[derive(Clone, Debug)]
pub struct Drawn {
    pub spec: HumanSpec,
    pub text: String,
    pub values: Vec<String>,
}

fn dist_of(path: &str, t: &toml::Table) -> Result<Option<Dist>> {
    let pair = |v: &toml::Value| -> Option<(f64, f64)> {
        let a = v.as_array()?;
        let f = |x: &toml::Value| x.as_float().or_else(|| x.as_integer().map(|i| i as f64));
        match a.as_slice() {
            [lo, hi] => Some((f(lo)?, f(hi)?)),
            _ => None,
        }
    };
    let keys: Vec<&str> = t.keys().map(String::as_str).collect();
    let d = match keys.as_slice() {
        ["uniform"] => match pair(&t["uniform"]) {
            Some((a, b)) if a.is_finite() && b.is_finite() && a <= b => Dist::Uniform(a, b),
            _ => bail!("{path}: uniform = [a, b] needs two finite numbers with a <= b"),
        },
        ["int"] => match t["int"].as_array().map(|a| a.as_slice()) {
            Some([toml::Value::Integer(a), toml::Value::Integer(b)]) if a <= b => Dist::Int(*a, *b),
            _ => bail!("{path}: int = [a, b] needs two integers with a <= b"),
        },
        ["choice"] | ["choice", "weights"] => {
            let Some(values) = t["choice"].as_array().filter(|v| !v.is_empty()) else {
                bail!("{path}: choice = [...] needs at least one value");
            };
            let weights = match t.get("weights") {
                None => vec![1.0; values.len()],
                Some(w) => {
                    let w: Option<Vec<f64>> = w.as_array().map(|a| {
                        a.iter()
                            .filter_map(|x| {
                                x.as_float().or_else(|| x.as_integer().map(|i| i as f64))
                            })
                            .collect()
                    });
                    match w {
                        Some(w)
                            if w.len() == values.len()
                                && w.iter().all(|x| x.is_finite() && *x >= 0.0)
                                && w.iter().sum::<f64>() > 0.0 =>
                        {
                            w
                        }
                        _ => bail!(
                            "{path}: weights must be one non-negative number per choice, not all 0"
                        ),
                    }
                }
            };
            Dist::Choice(values.clone(), weights)
        }
        _ if keys
            .iter()
            .any(|k| ["uniform", "int", "choice", "weights"].contains(k)) =>
        {
            bail!(
                "{path}: a distribution is {{ uniform = [a, b] }}, {{ int = [a, b] }} or \
             {{ choice = [...], weights = [...] }}, with no other keys"
            )
        }
        _ => return Ok(None),
    };
    Ok(Some(d))
}

/// Every distribution's path in `t`, checked.
fn collect_paths(prefix: &str, t: &toml::Table, out: &mut Vec<(String, Dist)>) -> Result<()> {
    for (k, v) in t {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        if let toml::Value::Table(sub) = v {
            match dist_of(&path, sub)? {
                Some(d) => out.push((path, d)),
                None => collect_paths(&path, sub, out)?,
            }
        }
    }
    Ok(())
}

fn draw_value<R: Rng>(d: &Dist, rng: &mut R) -> toml::Value {
    match d {
        Dist::Uniform(a, b) => toml::Value::Float(a + (b - a) * rng.random::<f64>()),
        Dist::Int(a, b) => toml::Value::Integer(rng.random_range(*a..=*b)),
        Dist::Choice(values, weights) => {
            let total: f64 = weights.iter().sum();
            let mut u = rng.random::<f64>() * total;
            for (v, w) in values.iter().zip(weights) {
                if u < *w {
                    return v.clone();
                }
                u -= w;
            }
            values[values.len() - 1].clone()
        }
    }
}

/// A value as humans.csv writes it: numbers and names bare, a list of names joined by `+`.
fn cell(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(x) => x.to_string(),
        toml::Value::Array(a) if a.iter().all(|x| x.is_str()) => a
            .iter()
            .filter_map(|x| x.as_str())
            .collect::<Vec<_>>()
            .join("+"),
        other => other.to_string(),
    }
}

fn set(t: &mut toml::Table, path: &str, v: toml::Value) {
    match path.split_once('.') {
        Some((head, rest)) => {
            if let Some(toml::Value::Table(sub)) = t.get_mut(head) {
                set(sub, rest, v);
            }
        }
        None => {
            t.insert(path.to_string(), v);
        }
    }
}

impl Population {
    /// Parses a population and checks that it can draw valid humans.
    pub fn parse(text: &str) -> Result<Self> {
        let template: toml::Table =
            toml::from_str(text).map_err(|e| anyhow::anyhow!("not valid TOML: {}", e.message()))?;
        let mut dists = Vec::new();
        collect_paths("", &template, &mut dists)?;
        let p = Population {
            columns: dists.iter().map(|(c, _)| c.clone()).collect(),
            dists,
            template,
            text: text.to_string(),
        };
        p.draw(0, 0).context("drawing a first human")?;
        Ok(p)
    }

    pub fn load(path: &std::path::Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read the population {}", path.display()))?;
        Self::parse(&text).with_context(|| format!("in the population {}", path.display()))
    }

    /// Human `human` of a run with seed `run_seed`.
    pub fn draw(&self, run_seed: u64, human: usize) -> Result<Drawn> {
        let seed = crate::seed::derive(run_seed, &[STREAM, human as u64]);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut last = None;
        for _ in 0..MAX_TRIES {
            let mut t = self.template.clone();
            let mut values = Vec::with_capacity(self.dists.len());
            for (path, d) in &self.dists {
                let v = draw_value(d, &mut rng);
                values.push(cell(&v));
                set(&mut t, path, v);
            }
            let text = toml::to_string(&t)?;
            match HumanSpec::parse(&text) {
                Ok(spec) => return Ok(Drawn { spec, text, values }),
                Err(e) => last = Some(e),
            }
        }
        bail!(
            "{MAX_TRIES} draws in a row were not valid humans; the last: {:#}\n  fix: narrow the \
             ranges so that most draws are valid (e.g. a threshold below the smallest window)",
            last.expect("at least one try")
        )
    }
}

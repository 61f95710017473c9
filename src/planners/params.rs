//! Reading a planner's parameters from a protocol's TOML table, with clear errors for wrong
//! types and unknown keys (a typo must not silently fall back to a default).

use anyhow::{Context, Result, bail};
use std::cell::RefCell;
use std::collections::BTreeSet;

/// Every planner number is within +-MAX_NUMBER, every count at most MAX_COUNT, every list at
/// most MAX_LIST long; parameters that set the work per planning call have narrower ranges.
pub const MAX_NUMBER: f64 = 1.0e6;
pub const MAX_COUNT: usize = 1_000_000;
pub const MAX_LIST: usize = 100;

pub struct Params<'a> {
    planner: &'a str,
    table: &'a toml::Table,
    used: RefCell<BTreeSet<String>>,
}

impl<'a> Params<'a> {
    pub fn new(planner: &'a str, table: &'a toml::Table) -> Self {
        Params {
            planner,
            table,
            used: RefCell::new(BTreeSet::new()),
        }
    }

    fn get(&self, key: &str) -> Option<&'a toml::Value> {
        self.used.borrow_mut().insert(key.to_string());
        self.table.get(key)
    }

    /// Whether `key` was given (for parameters that exclude each other).
    pub fn has(&self, key: &str) -> bool {
        self.get(key).is_some()
    }

    pub fn f64(&self, key: &str, default: f64) -> Result<f64> {
        let x = match self.get(key) {
            None => return Ok(default),
            Some(toml::Value::Float(x)) if x.is_finite() => *x,
            Some(toml::Value::Integer(i)) => *i as f64,
            Some(v) => bail!(
                "planner '{}': parameter '{key}' must be a finite number, got {v}",
                self.planner
            ),
        };
        if x.abs() > MAX_NUMBER {
            bail!(
                "planner '{}': parameter '{key}' = {x} is out of range: use -{MAX_NUMBER} to \
                 {MAX_NUMBER}",
                self.planner
            );
        }
        Ok(x)
    }

    /// A number in `lo..=hi`.
    pub fn f64_range(&self, key: &str, default: f64, lo: f64, hi: f64) -> Result<f64> {
        let x = self.f64(key, default)?;
        if !(lo..=hi).contains(&x) {
            bail!(
                "planner '{}': parameter '{key}' = {x} is out of range: use {lo} to {hi}",
                self.planner
            );
        }
        Ok(x)
    }

    /// A whole number in `0..=max`.
    pub fn usize_max(&self, key: &str, default: usize, max: usize) -> Result<usize> {
        let n = self.usize(key, default)?;
        if n > max {
            bail!(
                "planner '{}': parameter '{key}' = {n} is out of range: use 0 to {max}",
                self.planner
            );
        }
        Ok(n)
    }

    /// A number that must be >= `min`.
    pub fn f64_min(&self, key: &str, default: f64, min: f64) -> Result<f64> {
        let x = self.f64(key, default)?;
        if x < min {
            bail!(
                "planner '{}': parameter '{key}' must be at least {min}, got {x}",
                self.planner
            );
        }
        Ok(x)
    }

    pub fn usize(&self, key: &str, default: usize) -> Result<usize> {
        match self.get(key) {
            None => Ok(default),
            Some(toml::Value::Integer(i)) if *i > MAX_COUNT as i64 => bail!(
                "planner '{}': parameter '{key}' = {i} is out of range: use 0 to {MAX_COUNT}",
                self.planner
            ),
            Some(toml::Value::Integer(i)) if *i >= 0 => Ok(*i as usize),
            Some(v) => bail!(
                "planner '{}': parameter '{key}' must be a non-negative integer, got {v}",
                self.planner
            ),
        }
    }

    pub fn f64_list(&self, key: &str, default: &[f64]) -> Result<Vec<f64>> {
        match self.get(key) {
            None => Ok(default.to_vec()),
            Some(toml::Value::Array(a)) if a.len() > MAX_LIST => bail!(
                "planner '{}': parameter '{key}' has {} entries; use 1 to {MAX_LIST}",
                self.planner,
                a.len()
            ),
            Some(toml::Value::Array(a)) if !a.is_empty() => a
                .iter()
                .map(|v| match v {
                    toml::Value::Float(x) if x.is_finite() && x.abs() <= MAX_NUMBER => Ok(*x),
                    toml::Value::Integer(i) if (*i as f64).abs() <= MAX_NUMBER => Ok(*i as f64),
                    _ => bail!("not a number: {v}"),
                })
                .collect::<Result<Vec<f64>>>()
                .with_context(|| {
                    format!(
                        "planner '{}': parameter '{key}' must be a list of numbers",
                        self.planner
                    )
                }),
            Some(v) => bail!(
                "planner '{}': parameter '{key}' must be a non-empty list of numbers, got {v}",
                self.planner
            ),
        }
    }

    /// One of `choices` (the first is the default).
    pub fn choice(&self, key: &str, choices: &[&str]) -> Result<String> {
        match self.get(key) {
            None => Ok(choices[0].to_string()),
            Some(toml::Value::String(s)) if choices.contains(&s.as_str()) => Ok(s.clone()),
            Some(v) => bail!(
                "planner '{}': parameter '{key}' must be one of {}, got {v}",
                self.planner,
                choices.join(", ")
            ),
        }
    }

    pub fn str_list(&self, key: &str) -> Result<Option<Vec<String>>> {
        match self.get(key) {
            None => Ok(None),
            Some(toml::Value::Array(a)) if !a.is_empty() => a
                .iter()
                .map(|v| match v {
                    toml::Value::String(s) => Ok(s.clone()),
                    _ => bail!(
                        "planner '{}': parameter '{key}' must be a list of strings, got {v}",
                        self.planner
                    ),
                })
                .collect::<Result<Vec<_>>>()
                .map(Some),
            Some(v) => bail!(
                "planner '{}': parameter '{key}' must be a non-empty list of strings, got {v}",
                self.planner
            ),
        }
    }

    /// Fails on any key that no getter asked for.
    pub fn finish(self) -> Result<()> {
        let used = self.used.borrow();
        let unknown: Vec<&String> = self.table.keys().filter(|k| !used.contains(*k)).collect();
        if !unknown.is_empty() {
            let known: Vec<&String> = used.iter().collect();
            let guesses: Vec<String> = unknown
                .iter()
                .filter_map(|u| {
                    let best = known
                        .iter()
                        .min_by_key(|k| strsim::damerau_levenshtein(u, k))?;
                    let close = strsim::damerau_levenshtein(u, best) <= 2.max(u.len() / 4);
                    close.then(|| format!(" (did you mean '{best}' for '{u}'?)"))
                })
                .collect();
            bail!(
                "planner '{}': unknown parameter(s) {:?}{}; known parameters: {:?}",
                self.planner,
                unknown,
                guesses.concat(),
                known
            );
        }
        Ok(())
    }
}

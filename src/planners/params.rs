//! Reading a planner's parameters from a protocol's TOML table, with clear errors for wrong
//! types and unknown keys (a typo must not silently fall back to a default).

use anyhow::{Context, Result, bail};
use std::cell::RefCell;
use std::collections::BTreeSet;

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

    pub fn f64(&self, key: &str, default: f64) -> Result<f64> {
        match self.get(key) {
            None => Ok(default),
            Some(toml::Value::Float(x)) if x.is_finite() => Ok(*x),
            Some(toml::Value::Integer(i)) => Ok(*i as f64),
            Some(v) => bail!(
                "planner '{}': parameter '{key}' must be a finite number, got {v}",
                self.planner
            ),
        }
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
            Some(toml::Value::Array(a)) if !a.is_empty() => a
                .iter()
                .map(|v| match v {
                    toml::Value::Float(x) if x.is_finite() => Ok(*x),
                    toml::Value::Integer(i) => Ok(*i as f64),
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
            bail!(
                "planner '{}': unknown parameter(s) {:?}; known parameters: {:?}",
                self.planner,
                unknown,
                known
            );
        }
        Ok(())
    }
}

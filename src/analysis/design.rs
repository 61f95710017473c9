//! What a crossed design adds to the per-environment tests: for a planner x scene study, the
//! two-way repeated-measures ANOVA (planner, scene, planner x scene) on each subject's cell
//! means, and an order check: the same measure compared across the positions the conditions
//! came in (`condition_position`), so that a researcher sees whether order, not the planner,
//! moved it.

use super::compare::{Comparison, compare};
use super::stats::{TwoWay, mean, rm_anova_two_way};
use super::table::Dataset;
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};

/// The two-way ANOVA of one measure.
#[derive(Debug, Clone, Serialize)]
pub struct TwoWayResult {
    pub measure: String,
    /// Levels of the first factor (the conditions, i.e. planners) and of the second (scenes).
    pub conditions: Vec<String>,
    pub environments: Vec<String>,
    /// Subjects with every (condition, environment) cell, and those left out for a missing one.
    pub n_subjects: usize,
    pub left_out: Vec<String>,
    pub test: Option<TwoWay>,
    pub notes: Vec<String>,
}

/// The order check of one measure: subjects' means by the position of the condition.
#[derive(Debug, Clone, Serialize)]
pub struct OrderCheck {
    pub measure: String,
    pub comparison: Comparison,
}

/// subject -> (condition, environment) -> values.
type CellValues = BTreeMap<String, BTreeMap<(String, String), Vec<f64>>>;

/// The two-way ANOVA of every measure, when the data cross two or more conditions with two or
/// more environments (nothing otherwise).
pub fn two_way(data: &Dataset, measures: &[String]) -> Vec<TwoWayResult> {
    let conditions: BTreeSet<&str> = data
        .observations
        .iter()
        .map(|o| o.condition.as_str())
        .collect();
    let envs: BTreeSet<&str> = data
        .observations
        .iter()
        .map(|o| o.environment.as_str())
        .collect();
    if conditions.len() < 2 || envs.len() < 2 {
        return Vec::new();
    }
    let conditions: Vec<String> = conditions.into_iter().map(str::to_string).collect();
    let envs: Vec<String> = envs.into_iter().map(str::to_string).collect();
    measures
        .iter()
        .map(|m| {
            let mut cells = CellValues::new();
            for o in &data.observations {
                if let Some(&v) = o.measures.get(m) {
                    let key = (o.condition.clone(), o.environment.clone());
                    cells
                        .entry(o.subject.clone())
                        .or_default()
                        .entry(key)
                        .or_default()
                        .push(v);
                }
            }
            let mut matrix = Vec::new();
            let mut left_out = Vec::new();
            for (subject, by_cell) in &cells {
                let row: Option<Vec<Vec<f64>>> = conditions
                    .iter()
                    .map(|c| {
                        envs.iter()
                            .map(|e| by_cell.get(&(c.clone(), e.clone())).map(|v| mean(v)))
                            .collect()
                    })
                    .collect();
                match row {
                    Some(r) => matrix.push(r),
                    None => left_out.push(subject.clone()),
                }
            }
            let (test, notes) = match rm_anova_two_way(&matrix) {
                Ok(t) => (Some(t), Vec::new()),
                Err(e) => (None, vec![e.to_string()]),
            };
            TwoWayResult {
                measure: m.clone(),
                conditions: conditions.clone(),
                environments: envs.clone(),
                n_subjects: matrix.len(),
                left_out,
                test,
                notes,
            }
        })
        .collect()
}

/// The order check of every measure, for study sessions with two or more condition positions.
pub fn order_checks(data: &Dataset, measures: &[String]) -> Vec<OrderCheck> {
    position_checks(data, measures, |o| o.position)
}

/// The same check by the position a block came in its condition (`block_position`), where an
/// environment's block came at different positions (blocks in a Latin-square or random order,
/// crossed or not); with blocks in a fixed order position is the environment, and it is left out.
pub fn block_order_checks(data: &Dataset, measures: &[String]) -> Vec<OrderCheck> {
    let mut at: BTreeMap<&str, BTreeSet<i64>> = BTreeMap::new();
    for o in &data.observations {
        if let Some(p) = o.block_position {
            at.entry(&o.environment).or_default().insert(p);
        }
    }
    if !at.values().any(|ps| ps.len() > 1) {
        return Vec::new();
    }
    position_checks(data, measures, |o| o.block_position)
}

fn position_checks(
    data: &Dataset,
    measures: &[String],
    position: impl Fn(&super::table::Observation) -> Option<i64>,
) -> Vec<OrderCheck> {
    let positions: BTreeSet<i64> = data.observations.iter().filter_map(&position).collect();
    if positions.len() < 2 {
        return Vec::new();
    }
    let labels: Vec<String> = positions.iter().map(|p| format!("position {p}")).collect();
    measures
        .iter()
        .map(|m| {
            let mut by: BTreeMap<&str, BTreeMap<i64, Vec<f64>>> = BTreeMap::new();
            for o in &data.observations {
                if let (Some(p), Some(&v)) = (position(o), o.measures.get(m)) {
                    by.entry(&o.subject)
                        .or_default()
                        .entry(p)
                        .or_default()
                        .push(v);
                }
            }
            let matrix: Vec<Vec<f64>> = by
                .values()
                .filter_map(|ps| {
                    positions
                        .iter()
                        .map(|p| ps.get(p).map(|v| mean(v)))
                        .collect()
                })
                .collect();
            OrderCheck {
                measure: m.clone(),
                comparison: compare(&labels, &matrix, true, false),
            }
        })
        .collect()
}

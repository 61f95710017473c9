//! The figures of `analyze`'s measures: each measure vs interaction (one panel per
//! environment), the Likert bars and, where a measure is `success`, the success counts.

use super::chart::{axis_label, is_probability};
use super::figures::{
    BarSeries, Panel, condition_bands, finite_or_zero, grouped_bars, lines_with_bands, panel_title,
};
use crate::analysis::results::Analysis;
use crate::analysis::table::{SourceKind, measure_label};
use anyhow::Result;
use std::path::Path;

/// Draws every figure for `a` into `out`; returns the file names written.
pub fn write_all(a: &Analysis, out: &Path) -> Result<Vec<String>> {
    let mut written = Vec::new();
    let (x_label, per) = match a.kind {
        SourceKind::Study => ("Trial (number within its block, 1 = first)", "trial"),
        SourceKind::Simulation => ("Interaction (number, 0 = first)", "interaction"),
    };
    let colour_of = |c: &str| a.conditions.iter().position(|x| x == c).unwrap_or(0);
    for measure in &a.measures {
        let panels: Vec<Panel> = a
            .results
            .iter()
            .filter_map(|env| {
                let m = env.measures.iter().find(|m| &m.measure == measure)?;
                let points: Vec<_> = m
                    .per_interaction
                    .iter()
                    .map(|s| (s.condition.as_str(), s.index as f64, s.mean, s.se))
                    .collect();
                let bands = condition_bands(a, &points);
                Some(Panel {
                    title: panel_title(&env.environment),
                    bands,
                })
            })
            .collect();
        let name = format!("{measure}.png");
        lines_with_bands(
            &out.join(&name),
            &format!("{} per {per} (mean ± s.e.)", measure_label(measure)),
            x_label,
            &axis_label(measure, a.kind),
            &panels,
            is_probability(measure).then_some((0.0, 1.0)),
        )?;
        written.push(name);
    }
    if !a.likert.is_empty() {
        let items: Vec<String> = a
            .likert
            .iter()
            .map(|i| a.display.item(&i.item).to_string())
            .collect();
        let conditions: Vec<&String> = a.conditions.iter().collect();
        let series: Vec<BarSeries> = conditions
            .iter()
            .map(|c| BarSeries {
                label: a.display.condition(c).to_string(),
                colour: colour_of(c),
                values: a
                    .likert
                    .iter()
                    .map(|i| {
                        i.summary
                            .iter()
                            .find(|s| &&s.condition == c)
                            .map(|s| (s.mean, s.se))
                    })
                    .collect(),
            })
            .filter(|s| s.values.iter().any(Option::is_some))
            .collect();
        let likert_top = a
            .likert
            .iter()
            .map(|i| a.display.scale(&i.item))
            .max()
            .unwrap_or(7) as f64;
        grouped_bars(
            &out.join("likert.png"),
            "Likert ratings (mean ± s.e.)",
            "Survey item",
            &format!("Rating (Likert points, 1 = disagree, {likert_top} = agree)"),
            &items,
            &series,
            (1.0, likert_top),
        )?;
        written.push("likert.png".to_string());
    }
    written.extend(super::questions::write(a, out)?);
    if a.measures.iter().any(|m| m == "success") {
        let envs: Vec<&str> = a
            .results
            .iter()
            .filter(|e| !e.pooled)
            .map(|e| e.environment.as_str())
            .collect();
        let cell = |env: &str, c: &str| {
            a.results
                .iter()
                .find(|e| e.environment == env && !e.pooled)?
                .measures
                .iter()
                .find(|m| m.measure == "success")?
                .per_subject_total
                .iter()
                .find(|s| s.condition == c)
                .map(|s| (s.mean, s.se))
        };
        let series: Vec<BarSeries> = a
            .conditions
            .iter()
            .map(|c| BarSeries {
                label: a.display.condition(c).to_string(),
                colour: colour_of(c),
                values: envs.iter().map(|e| cell(e, c)).collect(),
            })
            .collect();
        let top = series
            .iter()
            .flat_map(|s| s.values.iter().flatten())
            .map(|(m, se)| m + finite_or_zero(*se))
            .fold(1.0, f64::max);
        grouped_bars(
            &out.join("success_counts.png"),
            "Successful influences per subject (mean ± s.e.)",
            "Environment",
            "Successful interactions (count per subject)",
            &envs.iter().map(|e| e.to_string()).collect::<Vec<_>>(),
            &series,
            (0.0, top * 1.05),
        )?;
        written.push("success_counts.png".to_string());
    }
    Ok(written)
}

//! Figures of the survey answers other than Likert items: `tlx.png` (raw and weighted NASA-TLX
//! and the six subscales, mean ± s.e. per condition, 0-100) and `sliders.png` (sliders and
//! numbers, mean ± s.e., from the lowest to the highest end of their scales).

use super::figures::{BarSeries, grouped_bars};
use crate::analysis::compare::ConditionSummary;
use crate::analysis::results::Analysis;
use anyhow::Result;
use std::path::Path;

/// Writes the figures that apply; returns their PNG names.
pub(super) fn write(a: &Analysis, out: &Path) -> Result<Vec<String>> {
    let mut written = Vec::new();
    for t in &a.tlx {
        let mut groups: Vec<(String, &[ConditionSummary])> =
            vec![("Raw TLX".into(), t.raw.summary.as_slice())];
        if let Some(w) = &t.weighted {
            groups.push(("Weighted TLX".into(), w.summary.as_slice()));
        }
        groups.extend(t.subscales.iter().map(|(n, v)| (n.clone(), v.as_slice())));
        let name = if a.tlx.len() == 1 {
            "tlx.png".to_string()
        } else {
            format!("tlx_{}.png", t.tlx)
        };
        bars(
            a,
            &out.join(&name),
            "NASA-TLX workload (mean ± s.e.)",
            "Score (0-100, higher = more workload)",
            &groups,
            (0.0, 100.0),
        )?;
        written.push(name);
    }
    if !a.sliders.is_empty() {
        let groups: Vec<(String, &[ConditionSummary])> = a
            .sliders
            .iter()
            .map(|i| (a.display.item(&i.item).to_string(), i.summary.as_slice()))
            .collect();
        let ranges = a
            .sliders
            .iter()
            .filter_map(|i| a.display.ranges.get(&i.item));
        let lo = ranges.clone().map(|r| r.0).fold(f64::INFINITY, f64::min);
        let hi = ranges.map(|r| r.1).fold(f64::NEG_INFINITY, f64::max);
        let range = if lo < hi { (lo, hi) } else { (0.0, 100.0) };
        bars(
            a,
            &out.join("sliders.png"),
            "Sliders and numbers (mean ± s.e.)",
            "Answer (each question's own scale)",
            &groups,
            range,
        )?;
        written.push("sliders.png".to_string());
    }
    Ok(written)
}

/// Grouped bars, one group per label and one bar per condition.
fn bars(
    a: &Analysis,
    path: &Path,
    title: &str,
    y_label: &str,
    groups: &[(String, &[ConditionSummary])],
    range: (f64, f64),
) -> Result<()> {
    let labels: Vec<String> = groups.iter().map(|(l, _)| l.clone()).collect();
    let series: Vec<BarSeries> = a
        .conditions
        .iter()
        .enumerate()
        .map(|(k, c)| BarSeries {
            label: a.display.condition(c).to_string(),
            colour: k,
            values: groups
                .iter()
                .map(|(_, v)| v.iter().find(|s| &s.condition == c).map(|s| (s.mean, s.se)))
                .collect(),
        })
        .filter(|s| s.values.iter().any(Option::is_some))
        .collect();
    grouped_bars(path, title, "", y_label, &labels, &series, range)
}

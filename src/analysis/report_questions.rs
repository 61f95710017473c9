//! report.md's sections for the survey answers other than Likert items: sliders and numbers
//! (as the Likert items), the NASA-TLX per condition with its tests, choices counted per
//! condition, and where the free-text answers went.

use super::apa::{comparison_rows, format_mean_se};
use super::compare::ConditionSummary;
use super::questions::{ChoiceCounts, ScoreResult, TlxResult};
use super::results::{Analysis, LikertItemResult};
use std::fmt::Write;

pub(super) fn sections(s: &mut String, a: &Analysis) {
    if !a.tlx.is_empty() {
        tlx_section(s, a);
    }
    if !a.sliders.is_empty() {
        sliders_section(s, a);
    }
    if !a.choices.is_empty() {
        choices_section(s, a);
    }
    if a.text_answers > 0 {
        let _ = writeln!(
            s,
            "## Free-text answers\n\n{} answers are in `text_answers.csv` (participant, \
             session, survey, condition, item, question, answer) for coding; they are not \
             summarised here.\n",
            a.text_answers
        );
    }
}

/// The conditions any of `summaries` has, sorted.
fn conditions_of<'a>(summaries: impl Iterator<Item = &'a ConditionSummary>) -> Vec<String> {
    let set: std::collections::BTreeSet<String> = summaries.map(|c| c.condition.clone()).collect();
    set.into_iter().collect()
}

/// A table row per label: mean ± s.e. per condition ("–" where a condition has none).
fn mean_rows(
    s: &mut String,
    a: &Analysis,
    conditions: &[String],
    rows: &[(String, &[ConditionSummary])],
) {
    let shown: Vec<&str> = conditions.iter().map(|c| a.display.condition(c)).collect();
    let _ = writeln!(s, "| | {} |", shown.join(" | "));
    let _ = writeln!(s, "|---|{}", "---|".repeat(conditions.len()));
    for (label, summary) in rows {
        let cells: Vec<String> = conditions
            .iter()
            .map(|c| {
                summary
                    .iter()
                    .find(|o| &o.condition == c)
                    .map_or("–".to_string(), |o| format_mean_se(o.mean, o.se))
            })
            .collect();
        let _ = writeln!(s, "| {label} | {} |", cells.join(" | "));
    }
    let _ = writeln!(s);
}

fn tlx_section(s: &mut String, a: &Analysis) {
    for t in &a.tlx {
        tlx_block(s, a, t);
    }
}

fn tlx_block(s: &mut String, a: &Analysis, t: &TlxResult) {
    let _ = writeln!(
        s,
        "## NASA-TLX (`{}`)\n\nRaw TLX: the mean of the six subscale ratings (0-100, higher is \
         more workload; Performance runs from Perfect to Failure). {}Mean ± s.e. across \
         participants; tests as for the other measures.\n",
        t.tlx,
        if t.weighted.is_some() {
            "Weighted TLX: sum(rating x weight) / 15, each weight the times the subscale was \
             chosen in the 15 pairwise comparisons (Hart & Staveland 1988). "
        } else {
            ""
        }
    );
    if t.unscored > 0 {
        let _ = writeln!(
            s,
            "{} form(s) left out: a rating was not answered.\n",
            t.unscored
        );
    }
    let mut scores: Vec<(&str, &ScoreResult)> = vec![("Raw TLX", &t.raw)];
    if let Some(w) = &t.weighted {
        scores.push(("Weighted TLX", w));
    }
    let conditions = conditions_of(scores.iter().flat_map(|(_, r)| &r.summary));
    let rows: Vec<(String, &[ConditionSummary])> = scores
        .iter()
        .map(|(l, r)| (l.to_string(), r.summary.as_slice()))
        .chain(t.subscales.iter().map(|(n, v)| (n.clone(), v.as_slice())))
        .collect();
    mean_rows(s, a, &conditions, &rows);
    let _ = writeln!(s, "| Score | Test | Result |\n|---|---|---|");
    for (label, r) in &scores {
        comparison_rows(s, label, &r.comparison);
    }
    let _ = writeln!(s);
    if !t.weights.is_empty() {
        let _ = writeln!(
            s,
            "Mean weight of each subscale (0-5; the six sum to 15):\n"
        );
        let rows: Vec<(String, &[ConditionSummary])> = t
            .weights
            .iter()
            .map(|(n, v)| (n.clone(), v.as_slice()))
            .collect();
        mean_rows(s, a, &conditions, &rows);
    }
}

fn sliders_section(s: &mut String, a: &Analysis) {
    let _ = writeln!(
        s,
        "## Sliders and numbers\n\nMean ± s.e. across participants, on each question's own \
         scale; the tests of the Likert items.\n"
    );
    let items: &[LikertItemResult] = &a.sliders;
    let conditions = conditions_of(items.iter().flat_map(|i| &i.summary));
    let rows: Vec<(String, &[ConditionSummary])> = items
        .iter()
        .map(|i| {
            let label = match a.display.ranges.get(&i.item) {
                Some((lo, hi)) => format!("{} ({lo}-{hi})", a.display.item(&i.item)),
                None => a.display.item(&i.item).to_string(),
            };
            (label, i.summary.as_slice())
        })
        .collect();
    mean_rows(s, a, &conditions, &rows);
    let _ = writeln!(s, "| Item | Test | Result |\n|---|---|---|");
    for item in items {
        comparison_rows(s, a.display.item(&item.item), &item.comparison);
    }
    let _ = writeln!(s);
}

fn choices_section(s: &mut String, a: &Analysis) {
    let _ = writeln!(
        s,
        "## Choices\n\nHow many answers chose each option, per condition (a question with \
         several choices counts each; n = answers).\n"
    );
    for c in &a.choices {
        choice_table(s, a, c);
    }
}

fn choice_table(s: &mut String, a: &Analysis, c: &ChoiceCounts) {
    let _ = writeln!(s, "**{}**\n", a.display.item(&c.item));
    let _ = writeln!(s, "| Condition | n | {} |", c.options.join(" | "));
    let _ = writeln!(s, "|---|---|{}", "---|".repeat(c.options.len()));
    for k in &c.conditions {
        let counts: Vec<String> = c
            .options
            .iter()
            .map(|o| k.counts.get(o).copied().unwrap_or(0).to_string())
            .collect();
        let name = if k.condition.is_empty() {
            "(none)"
        } else {
            a.display.condition(&k.condition)
        };
        let _ = writeln!(s, "| {name} | {} | {} |", k.answers, counts.join(" | "));
    }
    let _ = writeln!(s);
}

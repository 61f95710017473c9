//! Survey answers other than Likert items: what each question was (from the session's
//! manifest), and the summaries `analyze` gives them: choices counted per condition, free text
//! exported for coding (never averaged), NASA-TLX raw and weighted scores (`study::tlx`) per
//! participant and condition with the tests of every other measure. Sliders and numbers are
//! analysed as the Likert items are (in `analyze`), with their own figure.

use super::compare::{Comparison, ConditionSummary, compare, summary};
use crate::study::protocol::{FieldKind, SurveySpec};
use crate::study::tlx;
use anyhow::{Context, Result};
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// What a surveys.csv row answers, as `analyze` treats it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Class {
    /// A Likert item, or any item of a session without a manifest that says otherwise (every
    /// survey item was Likert before the other types).
    Likert,
    /// A slider or a number question.
    Numeric,
    Choice,
    Multi,
    Text,
    /// A rating or pair of NASA-TLX block `.0` (scored, not summarised item by item).
    Tlx,
}

/// The forms of one session (its manifest's surveys), to classify its surveys.csv rows.
#[derive(Clone, Debug, Default)]
pub struct Forms {
    surveys: BTreeMap<String, SurveySpec>,
}

impl Forms {
    /// The forms in the manifest of the session in `dir`, the demographics form as survey
    /// `demographics` (none if it has no readable manifest).
    pub fn of(dir: &Path) -> Forms {
        let Ok(m) = crate::study::log::read_manifest(dir) else {
            return Forms::default();
        };
        let demographics = m.resolved.demographics.as_ref().map(|d| d.as_survey());
        let surveys = m
            .resolved
            .surveys
            .into_iter()
            .chain(demographics)
            .map(|s| (s.name.clone(), s))
            .collect();
        Forms { surveys }
    }

    /// How to treat item `item` of survey `block`, and the TLX block it belongs to.
    pub fn class(&self, block: &str, item: &str) -> (Class, Option<&str>) {
        let Some(spec) = self.surveys.get(block) else {
            return (Class::Likert, None);
        };
        if let Some(t) = spec
            .tlx
            .iter()
            .find(|t| tlx_items(&t.id, t.weights).contains(item))
        {
            return (Class::Tlx, Some(t.id.as_str()));
        }
        let class = match spec.items.iter().find(|i| i.id == item).map(|i| &i.kind) {
            None | Some(FieldKind::Likert { .. }) => Class::Likert,
            Some(FieldKind::Number { .. } | FieldKind::Slider { .. }) => Class::Numeric,
            Some(FieldKind::Choice { .. }) => Class::Choice,
            Some(FieldKind::Multi { .. }) => Class::Multi,
            Some(FieldKind::Text | FieldKind::FreeText { .. }) => Class::Text,
        };
        (class, None)
    }

    /// A choice's options in the protocol's order (none if the manifest does not say).
    pub fn options(&self, block: &str, item: &str) -> Vec<String> {
        let kind = self
            .surveys
            .get(block)
            .and_then(|s| s.items.iter().find(|i| i.id == item))
            .map(|i| &i.kind);
        match kind {
            Some(FieldKind::Choice { options } | FieldKind::Multi { options, .. }) => {
                options.clone()
            }
            _ => Vec::new(),
        }
    }

    /// The question's text, for the export of free-text answers.
    pub fn text(&self, block: &str, item: &str) -> String {
        self.surveys
            .get(block)
            .and_then(|s| s.items.iter().find(|i| i.id == item))
            .map_or_else(String::new, |i| i.text.clone())
    }
}

fn tlx_items(id: &str, weights: bool) -> BTreeSet<String> {
    tlx::items(id, weights, false)
        .into_iter()
        .map(|i| i.id)
        .collect()
}

/// One answer to a choice or multi question (a multi answer's options split).
#[derive(Clone, Debug, PartialEq)]
pub struct ChoiceAnswer {
    pub subject: String,
    pub condition: String,
    pub item: String,
    pub options: Vec<String>,
    /// Every option of the question, in the protocol's order (empty when unknown).
    pub offered: Vec<String>,
}

/// One free-text answer, as exported for coding.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TextAnswer {
    pub participant: String,
    pub session: String,
    pub block: String,
    pub condition: String,
    pub item: String,
    pub question: String,
    pub response: String,
}

/// One participant's NASA-TLX after one condition (one survey of one session).
#[derive(Clone, Debug, PartialEq)]
pub struct TlxObservation {
    pub subject: String,
    pub condition: String,
    /// The TLX block's id.
    pub tlx: String,
    pub score: tlx::Score,
}

/// (subject, session, survey, condition, TLX block): one form's TLX.
type TlxKey = (String, String, String, String, String);

/// The answers of TLX blocks being read, per form.
#[derive(Default)]
pub struct TlxAnswers {
    forms: BTreeMap<TlxKey, BTreeMap<String, String>>,
}

impl TlxAnswers {
    pub fn add(&mut self, key: [&str; 5], item: &str, response: &str) {
        self.forms
            .entry(key.map(str::to_string).into())
            .or_default()
            .insert(item.to_string(), response.to_string());
    }

    /// The scored forms; one whose ratings are not all there (an optional block left out) is
    /// left out and counted.
    pub fn score(self) -> (Vec<TlxObservation>, usize) {
        let mut out = Vec::new();
        let mut unscored = 0;
        for ((subject, _, _, condition, block), answers) in self.forms {
            match tlx::score_answers(&block, &answers) {
                Some(score) => out.push(TlxObservation {
                    subject,
                    condition,
                    tlx: block,
                    score,
                }),
                None => unscored += 1,
            }
        }
        (out, unscored)
    }
}

/// How often each option was chosen, per condition.
#[derive(Clone, Debug, Serialize)]
pub struct ChoiceCounts {
    pub item: String,
    /// The question's options in the protocol's order (with any others seen after them,
    /// sorted); an option nobody chose is counted 0.
    pub options: Vec<String>,
    pub conditions: Vec<ConditionCounts>,
}

#[derive(Clone, Debug, Serialize)]
pub struct ConditionCounts {
    pub condition: String,
    /// Answers (one per participant and session; a multi answer counts once here and once per
    /// option chosen in `counts`).
    pub answers: usize,
    pub counts: BTreeMap<String, usize>,
}

pub fn choice_counts(answers: &[ChoiceAnswer]) -> Vec<ChoiceCounts> {
    let mut items: BTreeMap<&str, BTreeMap<&str, Vec<&ChoiceAnswer>>> = BTreeMap::new();
    for a in answers {
        items
            .entry(&a.item)
            .or_default()
            .entry(&a.condition)
            .or_default()
            .push(a);
    }
    items
        .into_iter()
        .map(|(item, by_condition)| {
            let seen: BTreeSet<String> = by_condition
                .values()
                .flatten()
                .flat_map(|a| a.options.iter().cloned())
                .collect();
            let mut options: Vec<String> = by_condition
                .values()
                .flatten()
                .map(|a| a.offered.clone())
                .max_by_key(Vec::len)
                .unwrap_or_default();
            let extra: Vec<String> = seen.into_iter().filter(|o| !options.contains(o)).collect();
            options.extend(extra);
            let conditions = by_condition
                .into_iter()
                .map(|(condition, list)| {
                    let mut counts: BTreeMap<String, usize> =
                        options.iter().map(|o| (o.clone(), 0)).collect();
                    for o in list.iter().flat_map(|a| &a.options) {
                        *counts.entry(o.clone()).or_default() += 1;
                    }
                    ConditionCounts {
                        condition: condition.to_string(),
                        answers: list.len(),
                        counts,
                    }
                })
                .collect();
            ChoiceCounts {
                item: item.to_string(),
                options: options.into_iter().collect(),
                conditions,
            }
        })
        .collect()
}

/// The NASA-TLX of one block, per condition.
#[derive(Clone, Debug, Serialize)]
pub struct TlxResult {
    pub tlx: String,
    /// Mean of the six ratings (0-100), per condition, and its tests.
    pub raw: ScoreResult,
    /// sum(rating x weight) / 15, when the block had the pairwise comparisons.
    pub weighted: Option<ScoreResult>,
    /// Each subscale's rating, per condition (mean ± s.e.; not tested).
    pub subscales: Vec<(String, Vec<ConditionSummary>)>,
    /// Mean weight of each subscale (0-5) per condition, with weights.
    pub weights: Vec<(String, Vec<ConditionSummary>)>,
    /// Forms left out because a rating was missing.
    pub unscored: usize,
}

#[derive(Clone, Debug, Serialize)]
pub struct ScoreResult {
    pub summary: Vec<ConditionSummary>,
    pub comparison: Comparison,
}

/// subject -> condition -> values (several sessions are averaged).
type ByCondition = BTreeMap<String, BTreeMap<String, Vec<f64>>>;

/// Summaries and tests of one per-form value (one per subject and condition, averaged over
/// sessions), as the other measures get: paired t and Wilcoxon for two conditions, RM-ANOVA
/// and Bonferroni pairs for more.
fn score_result(values: &ByCondition) -> ScoreResult {
    let conditions: Vec<String> = values
        .values()
        .flat_map(|c| c.keys().cloned())
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    let mean = |v: &[f64]| super::stats::mean(v);
    let summary = conditions
        .iter()
        .map(|c| {
            let xs: Vec<f64> = values
                .values()
                .filter_map(|s| s.get(c).map(|v| mean(v)))
                .collect();
            summary(c, &xs)
        })
        .collect();
    let matrix: Vec<Vec<f64>> = values
        .values()
        .filter(|s| s.len() == conditions.len())
        .map(|s| conditions.iter().map(|c| mean(&s[c])).collect())
        .collect();
    ScoreResult {
        summary,
        comparison: compare(&conditions, &matrix, true, false),
    }
}

/// Every TLX block's scores per condition.
pub fn analyse_tlx(obs: &[TlxObservation], unscored: usize) -> Vec<TlxResult> {
    let blocks: BTreeSet<&str> = obs.iter().map(|o| o.tlx.as_str()).collect();
    blocks
        .into_iter()
        .map(|block| {
            let mine: Vec<&TlxObservation> = obs.iter().filter(|o| o.tlx == block).collect();
            let collect = |f: &dyn Fn(&tlx::Score) -> Option<f64>| {
                let mut v = ByCondition::new();
                for o in &mine {
                    if let Some(x) = f(&o.score) {
                        v.entry(o.subject.clone())
                            .or_default()
                            .entry(o.condition.clone())
                            .or_default()
                            .push(x);
                    }
                }
                v
            };
            let weighted = collect(&|s| s.weighted);
            let per_subscale = |f: &dyn Fn(&tlx::Score, usize) -> Option<f64>| {
                tlx::SUBSCALES
                    .iter()
                    .enumerate()
                    .map(|(k, s)| {
                        (
                            s.name.to_string(),
                            score_result(&collect(&|x| f(x, k))).summary,
                        )
                    })
                    .collect::<Vec<_>>()
            };
            let has_weights = !weighted.is_empty();
            TlxResult {
                tlx: block.to_string(),
                raw: score_result(&collect(&|s| Some(s.raw))),
                weighted: has_weights.then(|| score_result(&weighted)),
                subscales: per_subscale(&|s, k| Some(s.ratings[k])),
                weights: if has_weights {
                    per_subscale(&|s, k| s.weights.map(|w| w[k] as f64))
                } else {
                    Vec::new()
                },
                unscored,
            }
        })
        .collect()
}

/// tlx.csv: every scored form (participant, condition, block, the six ratings, the weights,
/// raw and weighted), for analyses of one's own.
pub fn write_tlx_csv(obs: &[TlxObservation], path: &Path) -> Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("cannot write {}", path.display()))?;
    let mut header = vec!["participant".to_string(), "condition".into(), "tlx".into()];
    header.extend(tlx::SUBSCALES.iter().map(|s| s.key.to_string()));
    header.extend(tlx::SUBSCALES.iter().map(|s| format!("weight_{}", s.key)));
    header.extend(["raw".to_string(), "weighted".into()]);
    w.write_record(&header)?;
    for o in obs {
        let mut row = vec![o.subject.clone(), o.condition.clone(), o.tlx.clone()];
        row.extend(o.score.ratings.iter().map(|r| r.to_string()));
        row.extend((0..6).map(|k| o.score.weights.map_or(String::new(), |w| w[k].to_string())));
        row.push(o.score.raw.to_string());
        row.push(o.score.weighted.map_or(String::new(), |x| x.to_string()));
        w.write_record(&row)?;
    }
    w.flush()?;
    Ok(())
}

/// text_answers.csv: every free-text answer with its question, for coding.
pub fn write_text_csv(answers: &[TextAnswer], path: &Path) -> Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("cannot write {}", path.display()))?;
    for a in answers {
        w.serialize(a)?;
    }
    if answers.is_empty() {
        w.write_record([
            "participant",
            "session",
            "block",
            "condition",
            "item",
            "question",
            "response",
        ])?;
    }
    w.flush()?;
    Ok(())
}

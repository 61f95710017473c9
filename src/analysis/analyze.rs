//! The `analyze` pipeline: load the tidy table, compute per environment and measure the
//! per-condition means and standard errors (per interaction and overall), the condition
//! comparisons (2 conditions: paired t and Wilcoxon; 3 or more: RM-ANOVA with Mauchly and
//! Greenhouse-Geisser, and Bonferroni pairs), the first-vs-last comparisons (influence decay) and
//! the Likert items, then write stats.json, stats.csv, report.md and the plots.

use super::compare::{compare, summary, too_few};
pub use super::results::LikertTest;
use super::results::{
    Analysis, Decay, DisplayNames, EnvironmentResult, IndexSummary, LikertItemResult,
    MeasureResult, POOLED,
};
use super::stats::{describe, first_vs_last};
use super::table::{self, Dataset, SourceKind, measure_label};
use super::{csv_out, plots, report};
use anyhow::{Context, Result};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone)]
pub struct Options {
    /// Output folder (created if missing).
    pub out: PathBuf,
    /// Interactions averaged at each end for the first-vs-last comparison (the paper: 1).
    pub decay_k: usize,
    pub likert_test: LikertTest,
    /// Leave bad rows out (each listed in the report) instead of failing on the first.
    pub skip_bad_rows: bool,
    /// Effect sizes and the participants needed for 80% / 90% power (`--power`): stats.json
    /// `power`, power.csv and a report section.
    pub power: bool,
    /// Which sessions to read and what may be pooled ([`super::sources`]).
    pub selection: super::sources::Selection,
}

/// Loads `data_dir`, computes everything and writes the output files.
pub fn run(data_dir: &Path, options: &Options) -> Result<Analysis> {
    let policy = if options.skip_bad_rows {
        table::BadRows::Skip
    } else {
        table::BadRows::Fail
    };
    let data = table::load_with(data_dir, policy, &options.selection)?;
    let mut analysis = compute(data_dir, &data, options);
    let beliefs = match data.kind {
        SourceKind::Study => super::beliefs::load(&data.session_dirs)?,
        SourceKind::Simulation => Vec::new(),
    };
    analysis.belief_entropy = super::beliefs::entropy(&beliefs);
    if options.power {
        analysis.power = Some(super::power::plans(&analysis));
    }
    let access = output_access(data_dir, &data.session_dirs);
    access
        .create_dir_all(&options.out)
        .with_context(|| format!("cannot create the output folder {}", options.out.display()))?;
    if let Some(rows) = &analysis.power {
        super::power::write_csv(rows, &options.out.join("power.csv"))?;
    }
    if !data.tlx.is_empty() {
        super::questions::write_tlx_csv(&data.tlx, &options.out.join("tlx.csv"))?;
    }
    if !data.texts.is_empty() {
        let path = options.out.join("text_answers.csv");
        super::questions::write_text_csv(&data.texts, &path)?;
    }
    analysis.plots = plots::write_all(&analysis, &options.out)?;
    let belief_plots = plots::beliefs(&analysis, &beliefs, &options.out)?;
    analysis.plots.extend(belief_plots);
    write_json(&analysis, &options.out.join("stats.json"))?;
    csv_out::write(&analysis, &options.out.join("stats.csv"))?;
    let md = report::markdown(&analysis);
    let path = options.out.join("report.md");
    std::fs::write(&path, md).with_context(|| format!("cannot write {}", path.display()))?;
    access
        .set_tree(&options.out)
        .with_context(|| format!("cannot set the modes of {}", options.out.display()))?;
    Ok(analysis)
}

/// Who may read analyze's output: it holds the participants' answers, so it is no more readable
/// than the sessions it came from (group only when every session folder is; a simulation's
/// output as its folder; crate::study::access).
fn output_access(data_dir: &Path, sessions: &[(PathBuf, String)]) -> crate::study::access::Access {
    use crate::study::access::Access;
    if sessions.is_empty() {
        return Access::of_dir(data_dir);
    }
    match sessions
        .iter()
        .all(|(d, _)| Access::of_dir(d) == Access::Group)
    {
        true => Access::Group,
        false => Access::Private,
    }
}

fn write_json(analysis: &Analysis, path: &Path) -> Result<()> {
    let json = serde_json::to_string_pretty(analysis)?;
    std::fs::write(path, json).with_context(|| format!("cannot write {}", path.display()))
}

/// subject -> condition -> index -> values (several when blocks repeat, or when pooling).
type Cells = BTreeMap<String, BTreeMap<String, BTreeMap<i64, Vec<f64>>>>;

/// All statistics of `data`, without touching the file system.
pub fn compute(data_dir: &Path, data: &Dataset, options: &Options) -> Analysis {
    let set = |f: &dyn Fn(&table::Observation) -> String| -> Vec<String> {
        let s: BTreeSet<String> = data.observations.iter().map(f).collect();
        s.into_iter().collect()
    };
    let subjects = set(&|o| o.subject.clone());
    let conditions = set(&|o| o.condition.clone());
    let mut environments = set(&|o| o.environment.clone());
    let measures: Vec<String> = table::MEASURES
        .iter()
        .map(|(m, _)| m.to_string())
        .filter(|m| data.observations.iter().any(|o| o.measures.contains_key(m)))
        .collect();
    let pooled = environments.len() > 1;
    if pooled {
        environments.push(POOLED.to_string());
    }
    let results = environments
        .iter()
        .map(|env| {
            let is_pooled = env == POOLED;
            EnvironmentResult {
                environment: env.clone(),
                pooled: is_pooled,
                measures: measures
                    .iter()
                    .map(|m| {
                        let cells = cells(data, m, (!is_pooled).then_some(env.as_str()));
                        analyse_measure(m, &cells, &conditions, options.decay_k)
                    })
                    .collect(),
            }
        })
        .collect();
    let display = DisplayNames::of(&data.files);
    let two_way = super::design::two_way(data, &measures);
    let order = super::design::order_checks(data, &measures);
    let block_order = super::design::block_order_checks(data, &measures);
    Analysis {
        data_dir: data_dir.display().to_string(),
        kind: data.kind,
        sources: data.sources.clone(),
        files: data.files.iter().map(|f| f.display().to_string()).collect(),
        n_observations: data.observations.len(),
        skipped_rows: data.skipped_rows,
        bad_rows: data.bad_rows.clone(),
        missing_values: data.missing_values.clone(),
        subjects,
        conditions,
        environments,
        measures,
        decay_k: options.decay_k,
        likert_test: options.likert_test,
        results,
        two_way,
        order,
        block_order,
        likert: analyse_items(&data.likert, options.likert_test),
        sliders: analyse_items(&data.numeric, options.likert_test),
        choices: super::questions::choice_counts(&data.choices),
        tlx: super::questions::analyse_tlx(&data.tlx, data.tlx_unscored),
        text_answers: data.texts.len(),
        demographics: super::demographics::summarise(&data.demographics),
        belief_entropy: Vec::new(),
        likert_off_scale: data
            .likert
            .iter()
            .filter(|r| !(r.response >= 1.0 && r.response <= display.scale(&r.item) as f64))
            .count(),
        display,
        power: None,
        plots: Vec::new(),
    }
}

/// The values of `measure` grouped by subject, condition and index, in one environment (or all).
fn cells(data: &Dataset, measure: &str, environment: Option<&str>) -> Cells {
    let mut cells = Cells::new();
    for o in &data.observations {
        if environment.is_some_and(|e| e != o.environment) {
            continue;
        }
        if let Some(&v) = o.measures.get(measure) {
            cells
                .entry(o.subject.clone())
                .or_default()
                .entry(o.condition.clone())
                .or_default()
                .entry(o.index)
                .or_default()
                .push(v);
        }
    }
    cells
}

/// One subject's series in index order, duplicates averaged.
fn series(by_index: &BTreeMap<i64, Vec<f64>>) -> Vec<(i64, f64)> {
    by_index
        .iter()
        .map(|(i, vs)| (*i, super::stats::mean(vs)))
        .collect()
}

fn analyse_measure(measure: &str, cells: &Cells, conditions: &[String], k: usize) -> MeasureResult {
    let mut per_interaction = Vec::new();
    let mut overall = Vec::new();
    let mut totals = Vec::new();
    let mut decay = Vec::new();
    // subject -> condition -> per-subject mean, for the comparison.
    let mut means: BTreeMap<&str, BTreeMap<&str, f64>> = BTreeMap::new();
    for condition in conditions {
        let subject_series: Vec<(&str, Vec<(i64, f64)>)> = cells
            .iter()
            .filter_map(|(s, by_cond)| by_cond.get(condition).map(|c| (s.as_str(), series(c))))
            .collect();
        if subject_series.is_empty() {
            continue;
        }
        let mut by_index: BTreeMap<i64, Vec<f64>> = BTreeMap::new();
        for (_, s) in &subject_series {
            for (i, v) in s {
                by_index.entry(*i).or_default().push(*v);
            }
        }
        per_interaction.extend(by_index.iter().map(|(i, vs)| {
            let d = describe(vs);
            IndexSummary {
                condition: condition.clone(),
                index: *i,
                n: d.n,
                mean: d.mean,
                se: d.se,
            }
        }));
        let subject_means: Vec<f64> = subject_series
            .iter()
            .map(|(s, xs)| {
                let m = super::stats::mean(&xs.iter().map(|p| p.1).collect::<Vec<_>>());
                means.entry(s).or_default().insert(condition, m);
                m
            })
            .collect();
        overall.push(summary(condition, &subject_means));
        let subject_totals: Vec<f64> = subject_series
            .iter()
            .map(|(_, xs)| xs.iter().map(|p| p.1).sum())
            .collect();
        totals.push(summary(condition, &subject_totals));
        let values: Vec<Vec<f64>> = subject_series
            .iter()
            .map(|(_, xs)| xs.iter().map(|p| p.1).collect())
            .collect();
        decay.push(analyse_decay(condition, &values, k));
    }
    let present: Vec<String> = overall.iter().map(|c| c.condition.clone()).collect();
    let matrix: Vec<Vec<f64>> = means
        .values()
        .filter(|m| m.len() == present.len())
        .map(|m| present.iter().map(|c| m[c.as_str()]).collect())
        .collect();
    MeasureResult {
        measure: measure.to_string(),
        label: measure_label(measure).to_string(),
        per_interaction,
        overall,
        per_subject_total: totals,
        comparison: compare(&present, &matrix, true, false),
        decay,
    }
}

fn analyse_decay(condition: &str, values: &[Vec<f64>], k: usize) -> Decay {
    let k = k.max(1);
    let long_enough: Vec<Vec<f64>> = values
        .iter()
        .filter(|s| s.len() >= 2 * k)
        .cloned()
        .collect();
    let mut notes = Vec::new();
    if long_enough.len() < values.len() {
        notes.push(format!(
            "{} subject(s) with fewer than {} interactions left out",
            values.len() - long_enough.len(),
            2 * k
        ));
    }
    let ends = |s: &[f64], first: bool| -> f64 {
        let part = if first { &s[..k] } else { &s[s.len() - k..] };
        super::stats::mean(part)
    };
    let first: Vec<f64> = long_enough.iter().map(|s| ends(s, true)).collect();
    let last: Vec<f64> = long_enough.iter().map(|s| ends(s, false)).collect();
    if let Some(why) = too_few(long_enough.len()) {
        notes.push(why);
        return Decay {
            condition: condition.to_string(),
            k,
            n_subjects: long_enough.len(),
            first_mean: super::stats::mean(&first),
            last_mean: super::stats::mean(&last),
            t: None,
            wilcoxon: None,
            notes,
        };
    }
    let t = first_vs_last(&long_enough, k)
        .map(|d| d.test)
        .map_err(|e| notes.push(format!("paired t: {e}")))
        .ok();
    let wilcoxon = super::compare::wilcoxon_or_note(&first, &last, &mut notes);
    Decay {
        condition: condition.to_string(),
        k,
        n_subjects: long_enough.len(),
        first_mean: super::stats::mean(&first),
        last_mean: super::stats::mean(&last),
        t,
        wilcoxon,
        notes,
    }
}

/// Per item: mean and s.e. per condition, and the omnibus test `test` (Likert items, and
/// sliders and numbers, which get the same).
fn analyse_items(rows: &[table::LikertResponse], test: LikertTest) -> Vec<LikertItemResult> {
    // item -> subject -> condition -> responses
    let mut items: BTreeMap<&str, BTreeMap<&str, BTreeMap<&str, Vec<f64>>>> = BTreeMap::new();
    for r in rows {
        items
            .entry(&r.item)
            .or_default()
            .entry(&r.subject)
            .or_default()
            .entry(&r.condition)
            .or_default()
            .push(r.response);
    }
    items
        .into_iter()
        .map(|(item, subjects)| {
            let conditions: Vec<String> = subjects
                .values()
                .flat_map(|c| c.keys().map(|k| k.to_string()))
                .collect::<BTreeSet<_>>()
                .into_iter()
                .collect();
            let summary = conditions
                .iter()
                .map(|c| {
                    let xs: Vec<f64> = subjects
                        .values()
                        .filter_map(|s| s.get(c.as_str()).map(|v| super::stats::mean(v)))
                        .collect();
                    self::summary(c, &xs)
                })
                .collect();
            let matrix: Vec<Vec<f64>> = subjects
                .values()
                .filter(|s| s.len() == conditions.len())
                .map(|s| {
                    conditions
                        .iter()
                        .map(|c| super::stats::mean(&s[c.as_str()]))
                        .collect()
                })
                .collect();
            let rm = matches!(test, LikertTest::RmAnova | LikertTest::Both);
            let fried = matches!(test, LikertTest::Friedman | LikertTest::Both);
            LikertItemResult {
                item: item.to_string(),
                summary,
                comparison: compare(&conditions, &matrix, rm, fried),
            }
        })
        .collect()
}

//! The `analyze` pipeline: load the tidy table, compute per environment and measure the
//! per-condition means and standard errors (per interaction and overall), the condition
//! comparisons (2 conditions: paired t and Wilcoxon; 3 or more: RM-ANOVA with Mauchly and
//! Greenhouse-Geisser, and Bonferroni pairs), the first-vs-last comparisons (influence decay) and
//! the Likert items, then write stats.json, stats.csv, report.md and the plots.

use super::stats::{
    Friedman, RmAnova, TTest, Wilcoxon, describe, first_vs_last, friedman, paired_t,
    pairwise_paired_t, rm_anova, wilcoxon_signed_rank,
};
use super::table::{self, Dataset, SourceKind, measure_label};
use super::{csv_out, plots, report};
use crate::study::protocol::FieldKind;
use anyhow::{Context, Result};
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Which omnibus test the Likert items get (the paper used RM-ANOVA; Friedman is the rank-based
/// alternative for ordinal ratings).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LikertTest {
    Friedman,
    RmAnova,
    Both,
}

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

/// The label the pooled environment gets when the data hold more than one.
pub const POOLED: &str = "all environments";

/// Everything `analyze` computed; serialised as stats.json.
#[derive(Debug, Clone, Serialize)]
pub struct Analysis {
    pub data_dir: String,
    pub kind: SourceKind,
    /// Study sessions: the studies, protocol versions, participants and sessions read, and
    /// the sessions left out with the reason ([`super::sources`]).
    pub sources: super::sources::Sources,
    pub files: Vec<String>,
    pub n_observations: usize,
    pub skipped_rows: usize,
    /// Bad rows left out with --skip-bad-rows, each with its file, line and reason.
    pub bad_rows: Vec<table::BadRow>,
    /// Blank cells of a measure in completed rows, per measure ([`table::Dataset::missing_values`]).
    pub missing_values: BTreeMap<String, usize>,
    pub subjects: Vec<String>,
    pub conditions: Vec<String>,
    pub environments: Vec<String>,
    pub measures: Vec<String>,
    pub decay_k: usize,
    pub likert_test: LikertTest,
    pub results: Vec<EnvironmentResult>,
    /// A design crossing conditions with environments (planner x scene): the two-way
    /// repeated-measures ANOVA of each measure ([`super::design`]).
    pub two_way: Vec<super::design::TwoWayResult>,
    /// Each measure across the positions the conditions came in (an order effect).
    pub order: Vec<super::design::OrderCheck>,
    pub likert: Vec<LikertItemResult>,
    /// Slider and number questions, per item, analysed as the Likert items are.
    pub sliders: Vec<LikertItemResult>,
    /// Choice and multi questions: how often each option was chosen, per condition.
    pub choices: Vec<super::questions::ChoiceCounts>,
    /// NASA-TLX raw (and weighted) scores per condition, with their tests.
    pub tlx: Vec<super::questions::TlxResult>,
    /// Free-text answers, exported to text_answers.csv (never averaged).
    pub text_answers: usize,
    /// The demographics form's answers, per field (study sessions with a form).
    pub demographics: Vec<super::demographics::DemographicItem>,
    /// The entropy of the robot's belief over the trials of each condition's blocks (study
    /// sessions whose planners logged a belief, beliefs.csv).
    pub belief_entropy: Vec<super::beliefs::EntropyPoint>,
    /// What figures and report.md call conditions and Likert items: the protocol's condition
    /// `label` and item `short`, from the sessions' manifests (the name or id where absent).
    pub display: DisplayNames,
    /// Likert responses outside their item's scale (1..=scale): counted, reported and drawn
    /// clipped, never silently.
    pub likert_off_scale: usize,
    /// With `--power`: every comparison's effect and the n it needs (absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub power: Option<Vec<super::power::PowerRow>>,
    /// PNG file names written beside stats.json.
    pub plots: Vec<String>,
}

/// Display names of conditions and Likert items; see [`Analysis::display`].
#[derive(Debug, Clone, Default, Serialize)]
pub struct DisplayNames {
    pub conditions: BTreeMap<String, String>,
    pub items: BTreeMap<String, String>,
    /// Each Likert item's scale (points, 1..=scale), from its survey.
    pub scales: BTreeMap<String, u8>,
    /// Each slider's or number question's (min, max).
    pub ranges: BTreeMap<String, (f64, f64)>,
}

impl DisplayNames {
    /// From the manifest.json beside each trials.csv read (the first session's wins).
    pub fn of(files: &[PathBuf]) -> DisplayNames {
        let mut names = DisplayNames::default();
        let dirs = files
            .iter()
            .filter(|f| f.ends_with(crate::study::log::TRIALS));
        for dir in dirs.filter_map(|f| f.parent()) {
            let Ok(m) = crate::study::log::read_manifest(dir) else {
                continue;
            };
            for c in &m.resolved.conditions {
                if let Some(l) = &c.label {
                    names.conditions.entry(c.name.clone()).or_insert(l.clone());
                }
            }
            for survey in &m.resolved.surveys {
                for item in &survey.items {
                    if let Some(short) = &item.short {
                        names.items.entry(item.id.clone()).or_insert(short.clone());
                    }
                    match item.kind {
                        FieldKind::Likert { .. } => {
                            let scale = survey.scale_of(item);
                            names.scales.entry(item.id.clone()).or_insert(scale);
                        }
                        FieldKind::Slider { min, max, .. } | FieldKind::Number { min, max } => {
                            names.ranges.entry(item.id.clone()).or_insert((min, max));
                        }
                        _ => {}
                    }
                }
            }
        }
        names
    }

    pub fn condition<'a>(&'a self, name: &'a str) -> &'a str {
        self.conditions.get(name).map_or(name, String::as_str)
    }

    pub fn item<'a>(&'a self, id: &'a str) -> &'a str {
        self.items.get(id).map_or(id, String::as_str)
    }

    /// The item's scale; 7 points (the protocol default) when no manifest names it.
    pub fn scale(&self, id: &str) -> u8 {
        self.scales.get(id).copied().unwrap_or(7)
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct EnvironmentResult {
    pub environment: String,
    /// True for the average over all environments.
    pub pooled: bool,
    pub measures: Vec<MeasureResult>,
}

#[derive(Debug, Clone, Serialize)]
pub struct MeasureResult {
    pub measure: String,
    pub label: String,
    /// Mean and s.e. across subjects at each interaction index, per condition.
    pub per_interaction: Vec<IndexSummary>,
    /// Mean and s.e. across subjects of each subject's mean over all interactions.
    pub overall: Vec<ConditionSummary>,
    /// Mean and s.e. across subjects of each subject's total (e.g. success counts).
    pub per_subject_total: Vec<ConditionSummary>,
    pub comparison: Comparison,
    pub decay: Vec<Decay>,
}

#[derive(Debug, Clone, Serialize)]
pub struct IndexSummary {
    pub condition: String,
    pub index: i64,
    pub n: usize,
    pub mean: f64,
    pub se: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct ConditionSummary {
    pub condition: String,
    pub n: usize,
    pub mean: f64,
    pub sd: f64,
    pub se: f64,
}

/// A paired t-test with the direction of its difference spelled out.
#[derive(Debug, Clone, Serialize)]
pub struct NamedT {
    /// "A - B": the t statistic is of mean(A - B).
    pub comparison: String,
    pub a: String,
    pub b: String,
    pub test: TTest,
    /// Bonferroni-adjusted p (post hoc pairs only).
    pub p_bonferroni: Option<f64>,
}

/// Tests between conditions on per-subject values (subjects with every condition).
#[derive(Debug, Clone, Default, Serialize)]
pub struct Comparison {
    pub conditions: Vec<String>,
    pub n_subjects: usize,
    pub paired_t: Option<NamedT>,
    pub wilcoxon: Option<Wilcoxon>,
    pub rm_anova: Option<RmAnova>,
    pub friedman: Option<Friedman>,
    pub pairwise: Vec<NamedT>,
    /// Tests that could not be computed, and why.
    pub notes: Vec<String>,
}

/// First k vs last k interactions of one condition (influence decay).
#[derive(Debug, Clone, Serialize)]
pub struct Decay {
    pub condition: String,
    pub k: usize,
    pub n_subjects: usize,
    pub first_mean: f64,
    pub last_mean: f64,
    /// Paired t of first - last: negative when the measure grew.
    pub t: Option<TTest>,
    pub wilcoxon: Option<Wilcoxon>,
    pub notes: Vec<String>,
}

#[derive(Debug, Clone, Serialize)]
pub struct LikertItemResult {
    pub item: String,
    pub summary: Vec<ConditionSummary>,
    pub comparison: Comparison,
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
    std::fs::create_dir_all(&options.out)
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
    Ok(analysis)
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

pub(super) fn summary(condition: &str, xs: &[f64]) -> ConditionSummary {
    let d = describe(xs);
    ConditionSummary {
        condition: condition.to_string(),
        n: d.n,
        mean: d.mean,
        sd: d.sd,
        se: d.se,
    }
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
    let wilcoxon = wilcoxon_signed_rank(&first, &last)
        .map_err(|e| notes.push(format!("Wilcoxon: {e}")))
        .ok();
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

/// The fewest subjects a test of this pipeline is computed for: with one, a t-test has no
/// degrees of freedom and a signed-rank test can only say p = 1, which reads as a result.
pub const MIN_SUBJECTS: usize = 2;

/// Why no test is computed for `n` subjects, if it is not.
fn too_few(n: usize) -> Option<String> {
    (n < MIN_SUBJECTS)
        .then(|| format!("not computed (n = {n}): a test needs at least {MIN_SUBJECTS} subjects"))
}

/// Tests between the columns of `matrix[subject][condition]`: paired t and Wilcoxon for two
/// conditions; RM-ANOVA (if `rm`) and Bonferroni pairs for three or more; Friedman if asked.
pub(super) fn compare(
    conditions: &[String],
    matrix: &[Vec<f64>],
    rm: bool,
    fried: bool,
) -> Comparison {
    let mut c = Comparison {
        conditions: conditions.to_vec(),
        n_subjects: matrix.len(),
        ..Comparison::default()
    };
    let k = conditions.len();
    if k < 2 {
        c.notes
            .push("only one condition: nothing to compare".to_string());
        return c;
    }
    if let Some(why) = too_few(matrix.len()) {
        c.notes.push(why);
        return c;
    }
    let col = |j: usize| matrix.iter().map(|r| r[j]).collect::<Vec<f64>>();
    let name = |a: usize, b: usize| format!("{} - {}", conditions[a], conditions[b]);
    if k == 2 {
        match paired_t(&col(0), &col(1)) {
            Ok(test) => {
                c.paired_t = Some(NamedT {
                    comparison: name(0, 1),
                    a: conditions[0].clone(),
                    b: conditions[1].clone(),
                    test,
                    p_bonferroni: None,
                })
            }
            Err(e) => c.notes.push(format!("paired t: {e}")),
        }
        match wilcoxon_signed_rank(&col(0), &col(1)) {
            Ok(w) => c.wilcoxon = Some(w),
            Err(e) => c.notes.push(format!("Wilcoxon: {e}")),
        }
    } else {
        if rm {
            match rm_anova(matrix) {
                Ok(a) => c.rm_anova = Some(a),
                Err(e) => c.notes.push(format!("RM-ANOVA: {e}")),
            }
        }
        match pairwise_paired_t(matrix) {
            Ok(pairs) => {
                c.pairwise = pairs
                    .into_iter()
                    .map(|p| NamedT {
                        comparison: name(p.a, p.b),
                        a: conditions[p.a].clone(),
                        b: conditions[p.b].clone(),
                        test: p.test,
                        p_bonferroni: Some(p.p_bonferroni),
                    })
                    .collect()
            }
            Err(e) => c.notes.push(format!("Bonferroni pairs: {e}")),
        }
    }
    if fried {
        match friedman(matrix) {
            Ok(f) => c.friedman = Some(f),
            Err(e) => c.notes.push(format!("Friedman: {e}")),
        }
    }
    c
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

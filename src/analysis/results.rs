//! What `analyze` computed, as stats.json serialises it. The computation ([`super::analyze`])
//! fills these types and every writer (csv_out, plots, report, power) reads them, so the writers
//! depend on the types and not on the computation.

use super::compare::{Comparison, ConditionSummary};
use super::stats::{TTest, Wilcoxon};
use super::table::{self, SourceKind};
use crate::study::protocol::FieldKind;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// Which omnibus test the Likert items get (the paper used RM-ANOVA; Friedman is the rank-based
/// alternative for ordinal ratings).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LikertTest {
    Friedman,
    RmAnova,
    Both,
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
    /// Each measure across the positions blocks came in their condition, where those vary
    /// (absent from stats.json otherwise).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub block_order: Vec<super::design::OrderCheck>,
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
    pub power: Option<Vec<PowerRow>>,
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

/// One comparison's plan.
#[derive(Debug, Clone, Serialize)]
pub struct PowerRow {
    pub environment: String,
    /// A measure, or `likert:<item>`.
    pub measure: String,
    /// `paired t`, `RM-ANOVA` or `pairwise t (Bonferroni)`.
    pub test: String,
    /// "A - B" for a pair, every condition for the ANOVA.
    pub comparison: String,
    /// `d_z` or `f`.
    pub effect: &'static str,
    pub effect_size: f64,
    pub alpha: f64,
    pub n_pilot: usize,
    pub power_at_pilot_n: f64,
    /// Smallest n with 80% power; blank (null) for a zero effect or more than `MAX_N`.
    pub n_for_80: Option<usize>,
    pub n_for_90: Option<usize>,
    /// Condition orders in one counterbalancing cycle, and the n above rounded up to a whole
    /// number of cycles (what a balanced study runs).
    pub orders: usize,
    pub n_for_80_balanced: Option<usize>,
    pub n_for_90_balanced: Option<usize>,
    /// Who the pilot's participants were: `people`, `simulated (SPEC)` or `mixed`. An effect
    /// from simulated participants is the simulator's, not people's.
    pub pilot: String,
}

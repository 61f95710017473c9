//! `analyze --power`: the observed effect of every comparison in a pilot and the participants a
//! study needs to detect it with 80% and 90% power (two-sided, alpha = .05).
//!
//! Effects are the pilot's own, so they carry its sampling error (and small pilots overstate
//! effects on average): the numbers say what the pilot implies, not what the study will find.
//! The formulas are in [`stats::power`](super::stats::power).

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context as _, Result};
use serde::Serialize;

use super::analyze::{Analysis, Comparison, NamedT};
use super::stats::power::{PowerPlan, cohens_f, paired_t_power, plan, rm_anova_power};

/// The study's significance level; post hoc pairs divide it by their number (Bonferroni), as
/// the report's tests do.
pub const ALPHA: f64 = 0.05;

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
}

/// Plans for every comparison the analysis could compute.
pub fn plans(a: &Analysis) -> Vec<PowerRow> {
    let mut out = Vec::new();
    for env in &a.results {
        for m in &env.measures {
            comparison_plans(&mut out, &env.environment, &m.measure, &m.comparison);
        }
    }
    for item in &a.likert {
        let measure = format!("likert:{}", item.item);
        comparison_plans(&mut out, "", &measure, &item.comparison);
    }
    out
}

fn comparison_plans(out: &mut Vec<PowerRow>, environment: &str, measure: &str, c: &Comparison) {
    let row = |test: &str, comparison: String, effect, p: PowerPlan| PowerRow {
        environment: environment.to_string(),
        measure: measure.to_string(),
        test: test.to_string(),
        comparison,
        effect,
        effect_size: p.effect_size,
        alpha: p.alpha,
        n_pilot: p.n_pilot,
        power_at_pilot_n: p.power_at_pilot_n,
        n_for_80: p.n_for_80,
        n_for_90: p.n_for_90,
    };
    if let Some(t) = &c.paired_t {
        out.push(row(
            "paired t",
            t.comparison.clone(),
            "d_z",
            paired(t, ALPHA),
        ));
    }
    if let Some(anova) = &c.rm_anova {
        let (n, k) = (anova.n_subjects, anova.k_conditions);
        let f = cohens_f(anova.ss_condition, anova.ss_error, n, k);
        let p = plan(f, n, ALPHA, |m| rm_anova_power(f, k, m, ALPHA));
        out.push(row("RM-ANOVA", c.conditions.join(", "), "f", p));
    }
    let alpha = ALPHA / c.pairwise.len().max(1) as f64;
    for t in &c.pairwise {
        let p = paired(t, alpha);
        out.push(row(
            "pairwise t (Bonferroni)",
            t.comparison.clone(),
            "d_z",
            p,
        ));
    }
}

/// d_z = mean(x - y) / sd(x - y) = t / sqrt(n).
fn paired(t: &NamedT, alpha: f64) -> PowerPlan {
    let d_z = t.test.t / (t.test.n as f64).sqrt();
    plan(d_z, t.test.n, alpha, |m| paired_t_power(d_z, m, alpha))
}

/// power.csv: one tidy row per comparison (blank n where no n up to the search's limit reaches
/// the power, or the effect is zero).
pub fn write_csv(rows: &[PowerRow], path: &Path) -> Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("cannot write {}", path.display()))?;
    for r in rows {
        w.serialize(r)?;
    }
    w.flush()
        .with_context(|| format!("cannot write {}", path.display()))
}

/// The report's section: a table per measure.
pub fn markdown(s: &mut String, rows: &[PowerRow], a: &Analysis) {
    let _ = writeln!(
        s,
        "## Power from this pilot\n\nThe effect each comparison shows in these data, and the \
         participants a study needs to detect it with 80% and 90% power (two-sided, alpha = .05; \
         post hoc pairs at .05 divided by their number). Paired tests: Cohen's d_z; RM-ANOVA: \
         Cohen's f over the error variance, sphericity assumed. A pilot's effect carries its own \
         sampling error, and small pilots overstate effects on average.\n"
    );
    if rows.is_empty() {
        let _ = writeln!(
            s,
            "No comparison could be computed (each needs at least two subjects with every \
             condition).\n"
        );
        return;
    }
    let _ = writeln!(
        s,
        "| environment | measure | test | comparison | effect | pilot n | power at pilot n | n for 80% | n for 90% |\n|---|---|---|---|---|---|---|---|---|"
    );
    let n = |x: Option<usize>| x.map_or_else(|| "-".to_string(), |n| n.to_string());
    for r in rows {
        let measure = match r.measure.strip_prefix("likert:") {
            Some(item) => format!("Likert: {}", a.display.item(item)),
            None => super::table::measure_label(&r.measure).to_string(),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} = {:.2} | {} | {:.2} | {} | {} |",
            r.environment,
            measure,
            r.test,
            r.comparison,
            r.effect,
            r.effect_size,
            r.n_pilot,
            r.power_at_pilot_n,
            n(r.n_for_80),
            n(r.n_for_90),
        );
    }
    let _ = writeln!(
        s,
        "\n\"-\": a zero effect, or more than {} participants.\n",
        super::stats::power::MAX_N
    );
}

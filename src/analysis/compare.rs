//! The comparison every analysed quantity gets: each condition's mean, s.d. and s.e., and the
//! tests between conditions on per-subject values (paired t and Wilcoxon for two conditions;
//! RM-ANOVA and Bonferroni pairs for three or more; Friedman when asked). Measures, Likert items,
//! questions and the two-way design all call it, so the rules for when a test is computed live
//! here once.

use super::stats::{
    Friedman, RmAnova, TTest, Wilcoxon, describe, friedman, paired_t, pairwise_paired_t, rm_anova,
    wilcoxon_signed_rank,
};
use serde::Serialize;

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

/// The fewest subjects a test of this pipeline is computed for: with one, a t-test has no
/// degrees of freedom and a signed-rank test can only say p = 1, which reads as a result.
pub const MIN_SUBJECTS: usize = 2;

/// Why no test is computed for `n` subjects, if it is not.
pub fn too_few(n: usize) -> Option<String> {
    (n < MIN_SUBJECTS)
        .then(|| format!("not computed (n = {n}): a test needs at least {MIN_SUBJECTS} subjects"))
}

/// The Wilcoxon signed-rank test of `x` against `y`, or `None` with the reason in `notes`: one
/// difference left after the zeros is not tested, as its only possible p is 1, which would read
/// as a result (docs/analysis.md).
pub fn wilcoxon_or_note(x: &[f64], y: &[f64], notes: &mut Vec<String>) -> Option<Wilcoxon> {
    match wilcoxon_signed_rank(x, y) {
        Ok(w) if w.n < 2 => {
            notes.push(format!(
                "Wilcoxon: not computed: {} non-zero difference ({} zero dropped); a signed-rank \
                 test needs at least 2",
                w.n, w.zeros
            ));
            None
        }
        Ok(w) => Some(w),
        Err(e) => {
            notes.push(format!("Wilcoxon: {e}"));
            None
        }
    }
}

/// Tests between the columns of `matrix[subject][condition]`: paired t and Wilcoxon for two
/// conditions; RM-ANOVA (if `rm`) and Bonferroni pairs for three or more; Friedman if asked.
pub fn compare(conditions: &[String], matrix: &[Vec<f64>], rm: bool, fried: bool) -> Comparison {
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
        c.wilcoxon = wilcoxon_or_note(&col(0), &col(1), &mut c.notes);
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

pub fn summary(condition: &str, xs: &[f64]) -> ConditionSummary {
    let d = describe(xs);
    ConditionSummary {
        condition: condition.to_string(),
        n: d.n,
        mean: d.mean,
        sd: d.sd,
        se: d.se,
    }
}

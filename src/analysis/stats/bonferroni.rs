//! Bonferroni correction and the post hoc pairwise paired t-tests the paper reports after an
//! RM-ANOVA ("Bonferroni post hoc tests revealed ...").

use super::checks::StatsError;
use super::ttest::{TTest, paired_t};
use serde::Serialize;

/// p * m, capped at 1 (R's `p.adjust(method = "bonferroni")`).
pub fn bonferroni(ps: &[f64]) -> Vec<f64> {
    let m = ps.len() as f64;
    ps.iter().map(|p| (p * m).min(1.0)).collect()
}

/// One pair of conditions (indices into the columns) with its paired t-test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PairwiseT {
    pub a: usize,
    pub b: usize,
    pub test: TTest,
    pub p_bonferroni: f64,
}

/// Paired t-tests between every pair of columns of `data[subject][condition]`, in the order
/// (0,1), (0,2), ..., (1,2), ..., with Bonferroni-adjusted p-values over all pairs.
pub fn pairwise_paired_t(data: &[Vec<f64>]) -> Result<Vec<PairwiseT>, StatsError> {
    let k = data.first().map_or(0, Vec::len);
    if data.iter().any(|r| r.len() != k) {
        return Err(StatsError::Ragged {
            test: "pairwise t-tests",
        });
    }
    let column = |j: usize| data.iter().map(|r| r[j]).collect::<Vec<f64>>();
    let mut pairs = Vec::new();
    for a in 0..k {
        for b in a + 1..k {
            pairs.push((a, b, paired_t(&column(a), &column(b))?));
        }
    }
    let adjusted = bonferroni(&pairs.iter().map(|(_, _, t)| t.p).collect::<Vec<_>>());
    Ok(pairs
        .into_iter()
        .zip(adjusted)
        .map(|((a, b, test), p_bonferroni)| PairwiseT {
            a,
            b,
            test,
            p_bonferroni,
        })
        .collect())
}

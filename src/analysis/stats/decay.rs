//! Influence decay: does the human respond differently at the end than at the start? The paper
//! compares the first and the final interaction (or the first and last 8) with a paired t-test.

use super::checks::StatsError;
use super::describe::mean;
use super::ttest::{TTest, paired_t};
use serde::Serialize;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FirstLast {
    /// How many interactions at each end were averaged per subject.
    pub k: usize,
    /// Per-subject means of the first k and the last k interactions.
    pub first: Vec<f64>,
    pub last: Vec<f64>,
    /// Paired t-test of first - last (negative t: the measure grew over time).
    pub test: TTest,
}

/// `series[s]` is subject s's measure in interaction order; each needs at least 2k values so that
/// the two ends do not overlap.
pub fn first_vs_last(series: &[Vec<f64>], k: usize) -> Result<FirstLast, StatsError> {
    const TEST: &str = "first-vs-last comparison";
    let k = k.max(1);
    let shortest = series.iter().map(Vec::len).min().unwrap_or(0);
    if shortest < 2 * k {
        return Err(StatsError::TooFew {
            test: TEST,
            need: 2 * k,
            got: shortest,
        });
    }
    let first: Vec<f64> = series.iter().map(|s| mean(&s[..k])).collect();
    let last: Vec<f64> = series.iter().map(|s| mean(&s[s.len() - k..])).collect();
    let test = paired_t(&first, &last)?;
    Ok(FirstLast {
        k,
        first,
        last,
        test,
    })
}

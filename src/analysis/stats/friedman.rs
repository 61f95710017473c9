//! Friedman's rank test for k related samples, with the tie correction (R's `friedman.test`,
//! SciPy's `friedmanchisquare`). Used for the Likert items.

use super::checks::{StatsError, check_matrix};
use super::rank::{average_ranks, tie_sizes};
use serde::Serialize;
use statrs::distribution::{ChiSquared, ContinuousCDF};

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Friedman {
    pub chi2: f64,
    pub df: f64,
    pub p: f64,
    pub n: usize,
    /// Kendall's W = chi2 / (n (k - 1)), the effect size.
    pub kendall_w: f64,
}

/// `data[i][j]` is subject i under condition j.
pub fn friedman(data: &[Vec<f64>]) -> Result<Friedman, StatsError> {
    const TEST: &str = "Friedman test";
    let (n, k) = check_matrix(TEST, data)?;
    let mut rank_sums = vec![0.0; k];
    let mut ties = 0.0;
    for row in data {
        for (sum, r) in rank_sums.iter_mut().zip(average_ranks(row)) {
            *sum += r;
        }
        ties += tie_sizes(row)
            .into_iter()
            .map(|t| (t * (t * t - 1)) as f64)
            .sum::<f64>();
    }
    let (nf, kf) = (n as f64, k as f64);
    let correction = 1.0 - ties / (kf * (kf * kf - 1.0) * nf);
    if correction <= 0.0 {
        return Err(StatsError::NoVariance { test: TEST });
    }
    let ss: f64 = rank_sums.iter().map(|r| r * r).sum();
    let chi2 = (12.0 / (kf * nf * (kf + 1.0)) * ss - 3.0 * nf * (kf + 1.0)) / correction;
    let df = kf - 1.0;
    Ok(Friedman {
        chi2,
        df,
        p: ChiSquared::new(df).expect("k >= 2").sf(chi2),
        n,
        kendall_w: chi2 / (nf * df),
    })
}

//! Wilcoxon signed-rank test with R's `wilcox.test(..., paired = TRUE)` semantics:
//! zero differences are dropped; the statistic V is the sum of the ranks of the positive
//! differences; the p-value is exact when fewer than 50 non-zero differences remain and there are
//! no ties and no zeros, otherwise from the normal approximation with continuity and tie
//! corrections.

use super::checks::{StatsError, check_finite, check_paired};
use super::rank::{average_ranks, tie_term};
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, Normal};

/// How the p-value was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum WilcoxonMethod {
    Exact,
    NormalApprox,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Wilcoxon {
    /// Sum of the ranks of the positive differences (R's V).
    pub v: f64,
    /// Two-sided p-value.
    pub p: f64,
    /// Number of non-zero differences the test used.
    pub n: usize,
    /// Zero differences dropped.
    pub zeros: usize,
    pub method: WilcoxonMethod,
    /// The continuity-corrected z of the normal approximation (None when exact).
    pub z: Option<f64>,
}

/// Exact p-values are used below this many non-zero differences (R's default).
pub const EXACT_BELOW: usize = 50;

/// Paired signed-rank test of H0: the differences x - y are symmetric about zero.
pub fn wilcoxon_signed_rank(x: &[f64], y: &[f64]) -> Result<Wilcoxon, StatsError> {
    check_paired("Wilcoxon signed-rank test", x, y)?;
    let d: Vec<f64> = x.iter().zip(y).map(|(a, b)| a - b).collect();
    wilcoxon_one_sample(&d)
}

/// One-sample signed-rank test of H0: `d` is symmetric about zero.
pub fn wilcoxon_one_sample(d: &[f64]) -> Result<Wilcoxon, StatsError> {
    const TEST: &str = "Wilcoxon signed-rank test";
    check_finite(TEST, d)?;
    let nonzero: Vec<f64> = d.iter().copied().filter(|&x| x != 0.0).collect();
    let zeros = d.len() - nonzero.len();
    let n = nonzero.len();
    if n == 0 {
        return Err(StatsError::NoVariance { test: TEST });
    }
    let abs: Vec<f64> = nonzero.iter().map(|x| x.abs()).collect();
    let ranks = average_ranks(&abs);
    let v: f64 = ranks
        .iter()
        .zip(&nonzero)
        .filter(|(_, x)| **x > 0.0)
        .map(|(r, _)| r)
        .sum();
    let ties = tie_term(&abs);
    if n < EXACT_BELOW && ties == 0.0 && zeros == 0 {
        return Ok(Wilcoxon {
            v,
            p: exact_p(v, n),
            n,
            zeros,
            method: WilcoxonMethod::Exact,
            z: None,
        });
    }
    let nf = n as f64;
    let centred = v - nf * (nf + 1.0) / 4.0;
    let var = nf * (nf + 1.0) * (2.0 * nf + 1.0) / 24.0 - ties / 48.0;
    if var <= 0.0 {
        return Err(StatsError::NoVariance { test: TEST });
    }
    let z = (centred - 0.5 * centred.signum()) / var.sqrt();
    let p = (2.0 * Normal::standard().sf(z.abs())).min(1.0);
    Ok(Wilcoxon {
        v,
        p,
        n,
        zeros,
        method: WilcoxonMethod::NormalApprox,
        z: Some(z),
    })
}

/// Two-sided exact p-value of V among n untied non-zero ranks (R's `psignrank`).
fn exact_p(v: f64, n: usize) -> f64 {
    let counts = signed_rank_counts(n);
    let total = 2f64.powi(n as i32);
    let v = v.round() as usize;
    let half = (n * (n + 1)) as f64 / 4.0;
    let tail: u64 = if v as f64 > half {
        counts[v..].iter().sum()
    } else {
        counts[..=v].iter().sum()
    };
    (2.0 * tail as f64 / total).min(1.0)
}

/// counts[s] = number of subsets of {1..n} whose sum is s (fits u64 for n < 64).
fn signed_rank_counts(n: usize) -> Vec<u64> {
    let max = n * (n + 1) / 2;
    let mut counts = vec![0u64; max + 1];
    counts[0] = 1;
    for r in 1..=n {
        for s in (r..=max).rev() {
            counts[s] += counts[s - r];
        }
    }
    counts
}

//! Student's t-tests: one-sample, and paired (a one-sample test on the differences). Two-sided
//! p-values, as the paper reports them (e.g. "t(99) = -10.73, p < .001").

use super::checks::{StatsError, check_finite, check_paired};
use super::describe;
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, StudentsT};

/// A t statistic with its degrees of freedom and two-sided p-value.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TTest {
    pub t: f64,
    pub df: f64,
    pub p: f64,
    /// Mean of the sample (one-sample) or of the differences x - y (paired), minus mu.
    pub mean_diff: f64,
    /// Standard error of that mean.
    pub se_diff: f64,
    pub n: usize,
}

/// One-sample t-test of H0: mean(x) = mu.
pub fn one_sample_t(x: &[f64], mu: f64) -> Result<TTest, StatsError> {
    const TEST: &str = "t-test";
    check_finite(TEST, x)?;
    if x.len() < 2 {
        return Err(StatsError::TooFew {
            test: TEST,
            need: 2,
            got: x.len(),
        });
    }
    let d = describe::describe(x);
    // Rounding leaves a tiny sd where the differences are really constant.
    let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if d.sd <= 1e-12 * scale {
        return Err(StatsError::NoVariance { test: TEST });
    }
    let mean_diff = d.mean - mu;
    let t = mean_diff / d.se;
    let df = (x.len() - 1) as f64;
    Ok(TTest {
        t,
        df,
        p: two_sided_p(t, df),
        mean_diff,
        se_diff: d.se,
        n: x.len(),
    })
}

/// Paired t-test of H0: mean(x - y) = 0 (R's `t.test(x, y, paired = TRUE)`).
pub fn paired_t(x: &[f64], y: &[f64]) -> Result<TTest, StatsError> {
    check_paired("paired t-test", x, y)?;
    let d: Vec<f64> = x.iter().zip(y).map(|(a, b)| a - b).collect();
    one_sample_t(&d, 0.0)
}

/// 2 P(T > |t|) with T ~ t(df).
pub fn two_sided_p(t: f64, df: f64) -> f64 {
    let dist = StudentsT::new(0.0, 1.0, df).expect("df > 0 checked by callers");
    (2.0 * dist.sf(t.abs())).min(1.0)
}

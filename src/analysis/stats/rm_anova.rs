//! One-way repeated-measures ANOVA with Mauchly's test of sphericity and the Greenhouse-Geisser
//! and Huynh-Feldt corrections (as R's `mauchly.test` / pingouin's `rm_anova(correction=True)`).
//!
//! The data are a subjects x conditions matrix with no missing cells.

use super::checks::{StatsError, check_matrix};
use super::describe::mean;
use serde::Serialize;
use statrs::distribution::{ChiSquared, ContinuousCDF, FisherSnedecor};

/// Mauchly's test that the covariance of the orthonormal contrasts is spherical.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sphericity {
    /// Mauchly's W = det(M) / (tr(M) / d)^d.
    pub w: f64,
    pub chi2: f64,
    pub df: f64,
    pub p: f64,
}

/// F with uncorrected, Greenhouse-Geisser- and Huynh-Feldt-corrected degrees of freedom.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RmAnova {
    pub n_subjects: usize,
    pub k_conditions: usize,
    pub ss_condition: f64,
    pub ss_subject: f64,
    pub ss_error: f64,
    pub f: f64,
    pub df1: f64,
    pub df2: f64,
    pub p: f64,
    /// None with two conditions, where sphericity holds trivially.
    pub sphericity: Option<Sphericity>,
    pub eps_gg: f64,
    pub df1_gg: f64,
    pub df2_gg: f64,
    pub p_gg: f64,
    pub eps_hf: f64,
    pub df1_hf: f64,
    pub df2_hf: f64,
    pub p_hf: f64,
    /// Partial eta squared, SS_condition / (SS_condition + SS_error).
    pub eta2_partial: f64,
}

/// `data[i][j]` is subject i under condition j.
pub fn rm_anova(data: &[Vec<f64>]) -> Result<RmAnova, StatsError> {
    const TEST: &str = "repeated-measures ANOVA";
    let (n, k) = check_matrix(TEST, data)?;
    let all: Vec<f64> = data.iter().flatten().copied().collect();
    let grand = mean(&all);
    let col_means: Vec<f64> = (0..k)
        .map(|j| mean(&data.iter().map(|r| r[j]).collect::<Vec<_>>()))
        .collect();
    let row_means: Vec<f64> = data.iter().map(|r| mean(r)).collect();
    let ss_total: f64 = all.iter().map(|x| (x - grand).powi(2)).sum();
    let ss_condition = n as f64 * col_means.iter().map(|m| (m - grand).powi(2)).sum::<f64>();
    let ss_subject = k as f64 * row_means.iter().map(|m| (m - grand).powi(2)).sum::<f64>();
    let ss_error = ss_total - ss_condition - ss_subject;
    // Rounding leaves a tiny residual where the data are really exact (no error variance).
    if ss_error <= 1e-12 * ss_total {
        return Err(StatsError::NoVariance { test: TEST });
    }
    let df1 = (k - 1) as f64;
    let df2 = ((n - 1) * (k - 1)) as f64;
    let f = (ss_condition / df1) / (ss_error / df2);
    let m = contrast_covariance(data, &col_means);
    let d = k - 1;
    let (sphericity, eps_gg, eps_hf) = if d <= 1 {
        (None, 1.0, 1.0)
    } else {
        let gg = gg_epsilon(&m);
        (Some(mauchly(&m, n - 1, k)), gg, hf_epsilon(gg, n, d))
    };
    Ok(RmAnova {
        n_subjects: n,
        k_conditions: k,
        ss_condition,
        ss_subject,
        ss_error,
        f,
        df1,
        df2,
        p: f_sf(f, df1, df2),
        sphericity,
        eps_gg,
        df1_gg: df1 * eps_gg,
        df2_gg: df2 * eps_gg,
        p_gg: f_sf(f, df1 * eps_gg, df2 * eps_gg),
        eps_hf,
        df1_hf: df1 * eps_hf,
        df2_hf: df2 * eps_hf,
        p_hf: f_sf(f, df1 * eps_hf, df2 * eps_hf),
        eta2_partial: ss_condition / (ss_condition + ss_error),
    })
}

/// The F test's p; NaN where the degrees of freedom are not positive (an epsilon that could
/// not be computed), never a panic.
fn f_sf(f: f64, df1: f64, df2: f64) -> f64 {
    FisherSnedecor::new(df1, df2).map_or(f64::NAN, |d| d.sf(f))
}

/// M = C' S C: the sample covariance S of the conditions projected on k - 1 orthonormal
/// (Helmert) contrasts C. W and the epsilons do not depend on which orthonormal basis is used.
fn contrast_covariance(data: &[Vec<f64>], col_means: &[f64]) -> Vec<Vec<f64>> {
    let k = col_means.len();
    let n = data.len();
    let contrasts: Vec<Vec<f64>> = (1..k)
        .map(|j| {
            let norm = ((j * (j + 1)) as f64).sqrt();
            (0..k)
                .map(|i| match i.cmp(&j) {
                    std::cmp::Ordering::Less => 1.0 / norm,
                    std::cmp::Ordering::Equal => -(j as f64) / norm,
                    std::cmp::Ordering::Greater => 0.0,
                })
                .collect()
        })
        .collect();
    // Scores of each subject on each contrast (centred data projected), then their covariance.
    let scores: Vec<Vec<f64>> = data
        .iter()
        .map(|row| {
            contrasts
                .iter()
                .map(|c| (0..k).map(|i| c[i] * (row[i] - col_means[i])).sum())
                .collect()
        })
        .collect();
    let d = k - 1;
    let mut m = vec![vec![0.0; d]; d];
    for a in 0..d {
        for b in 0..d {
            m[a][b] = scores.iter().map(|s| s[a] * s[b]).sum::<f64>() / (n - 1) as f64;
        }
    }
    m
}

fn trace(m: &[Vec<f64>]) -> f64 {
    (0..m.len()).map(|i| m[i][i]).sum()
}

/// Greenhouse-Geisser epsilon, tr(M)^2 / (d tr(M^2)).
fn gg_epsilon(m: &[Vec<f64>]) -> f64 {
    let d = m.len() as f64;
    let tr2: f64 = m.iter().flatten().map(|x| x * x).sum(); // tr(M M) for symmetric M
    (trace(m).powi(2) / (d * tr2)).min(1.0)
}

/// Huynh-Feldt epsilon (the original 1976 formula, as pingouin), capped at 1.
/// NaN where the formula is undefined: with few subjects (n - 1 <= d * GG, e.g. 2 subjects and
/// 3 conditions) its denominator is not positive and it gives a negative or infinite epsilon.
fn hf_epsilon(gg: f64, n: usize, d: usize) -> f64 {
    let (n, d) = (n as f64, d as f64);
    let denominator = d * (n - 1.0 - d * gg);
    let eps = (n * d * gg - 2.0) / denominator;
    if denominator <= 0.0 || !eps.is_finite() || eps <= 0.0 {
        return f64::NAN;
    }
    eps.min(1.0)
}

/// Mauchly's test with R's second-order chi-square approximation (`mauchly.test`).
fn mauchly(m: &[Vec<f64>], df_resid: usize, k: usize) -> Sphericity {
    let d = m.len() as f64;
    let nu = df_resid as f64;
    let det = determinant(m);
    let log_w = if det > 0.0 {
        det.ln() - d * (trace(m) / d).ln()
    } else {
        f64::NEG_INFINITY
    };
    let df = d * (d + 1.0) / 2.0 - 1.0;
    let f = 1.0 - (2.0 * d * d + d + 2.0) / (6.0 * d * nu);
    let w2 =
        (d + 2.0) * (d - 1.0) * (d - 2.0) * (2.0 * d.powi(3) + 6.0 * d * d + 3.0 * k as f64 + 2.0)
            / (288.0 * (nu * d * f).powi(2));
    let chi2 = -nu * f * log_w;
    let p = if chi2.is_finite() {
        let p1 = chi2_sf(chi2, df);
        let p2 = chi2_sf(chi2, df + 4.0);
        (p1 + w2 * (p2 - p1)).clamp(0.0, 1.0)
    } else {
        0.0
    };
    Sphericity {
        w: log_w.exp(),
        chi2,
        df,
        p,
    }
}

fn chi2_sf(x: f64, df: f64) -> f64 {
    ChiSquared::new(df).expect("df > 0").sf(x)
}

/// Determinant by Gaussian elimination with partial pivoting.
fn determinant(m: &[Vec<f64>]) -> f64 {
    let mut a = m.to_vec();
    let d = a.len();
    let mut det = 1.0;
    for col in 0..d {
        let pivot = (col..d)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .expect("non-empty range");
        if a[pivot][col] == 0.0 {
            return 0.0;
        }
        if pivot != col {
            a.swap(pivot, col);
            det = -det;
        }
        det *= a[col][col];
        let (upper, lower) = a.split_at_mut(col + 1);
        let pivot_row = &upper[col];
        for row in lower.iter_mut() {
            let factor = row[col] / pivot_row[col];
            for (x, p) in row[col..].iter_mut().zip(&pivot_row[col..]) {
                *x -= factor * p;
            }
        }
    }
    det
}

//! Descriptive statistics: mean, sample standard deviation and standard error of the mean (the
//! shaded bands and error bars of the paper's figures).

use serde::Serialize;

/// Arithmetic mean; NaN for an empty slice.
pub fn mean(xs: &[f64]) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    // Two-pass (sum then correction) keeps the mean exact to rounding for large offsets.
    let m = xs.iter().sum::<f64>() / xs.len() as f64;
    m + xs.iter().map(|x| x - m).sum::<f64>() / xs.len() as f64
}

/// Sample variance (denominator n - 1); NaN below two values.
pub fn variance(xs: &[f64]) -> f64 {
    if xs.len() < 2 {
        return f64::NAN;
    }
    let m = mean(xs);
    xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (xs.len() - 1) as f64
}

/// Sample standard deviation (denominator n - 1).
pub fn sd(xs: &[f64]) -> f64 {
    variance(xs).sqrt()
}

/// Standard error of the mean, sd / sqrt(n); NaN below two values.
pub fn se(xs: &[f64]) -> f64 {
    sd(xs) / (xs.len() as f64).sqrt()
}

/// n, mean, sd and s.e. of one sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Describe {
    pub n: usize,
    pub mean: f64,
    pub sd: f64,
    pub se: f64,
}

pub fn describe(xs: &[f64]) -> Describe {
    Describe {
        n: xs.len(),
        mean: mean(xs),
        sd: sd(xs),
        se: se(xs),
    }
}

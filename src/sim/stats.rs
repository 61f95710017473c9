//! The few statistics the simulation summaries need: mean, standard error, paired t-test.
//!
//! The p-value comes from statrs' Student t distribution (two-sided).

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, StudentsT};

pub fn mean(xs: &[f64]) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    xs.iter().sum::<f64>() / xs.len() as f64
}

/// Sample standard deviation (n - 1); 0 for fewer than two values.
pub fn sd(xs: &[f64]) -> f64 {
    if xs.len() < 2 {
        return 0.0;
    }
    let m = mean(xs);
    (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (xs.len() - 1) as f64).sqrt()
}

/// Standard error of the mean.
pub fn se(xs: &[f64]) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    sd(xs) / (xs.len() as f64).sqrt()
}

/// A paired t-test of `a - b`: t, degrees of freedom, two-sided p. `t` is `None` when it is
/// undefined (fewer than two pairs) and infinite differences are reported with p = 0.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairedT {
    pub t: Option<f64>,
    pub df: f64,
    pub p: Option<f64>,
    pub mean_diff: f64,
}

pub fn paired_t(a: &[f64], b: &[f64]) -> PairedT {
    assert_eq!(a.len(), b.len(), "paired samples must have the same length");
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let n = d.len();
    let md = mean(&d);
    if n < 2 {
        return PairedT {
            t: None,
            df: 0.0,
            p: None,
            mean_diff: md,
        };
    }
    let df = (n - 1) as f64;
    let s = se(&d);
    let (t, p) = if s > 0.0 {
        let t = md / s;
        let dist = StudentsT::new(0.0, 1.0, df).expect("df >= 1");
        (t, 2.0 * dist.cdf(-t.abs()))
    } else if md == 0.0 {
        (0.0, 1.0)
    } else {
        // Every pair differs by the same amount: the difference is certain.
        (f64::MAX.copysign(md), 0.0)
    };
    PairedT {
        t: Some(t),
        df,
        p: Some(p),
        mean_diff: md,
    }
}

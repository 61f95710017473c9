//! The statistics of the simulation summaries, from `crate::analysis::stats` (paired t-tests as
//! the paper reports them), with undefined tests reported as blanks rather than errors.

pub use crate::analysis::stats::{mean, se};
use serde::{Deserialize, Serialize};

/// A paired t-test of `a - b`. `t` and `p` are `None` when the test is undefined (fewer than
/// two pairs, or every difference the same, e.g. no collisions with either method).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairedT {
    pub t: Option<f64>,
    pub df: f64,
    pub p: Option<f64>,
    pub mean_diff: f64,
}

pub fn paired_t(a: &[f64], b: &[f64]) -> PairedT {
    let mean_diff = if a.is_empty() {
        f64::NAN
    } else {
        a.iter().zip(b).map(|(x, y)| x - y).sum::<f64>() / a.len() as f64
    };
    match crate::analysis::stats::paired_t(a, b) {
        Ok(t) => PairedT {
            t: Some(t.t),
            df: t.df,
            p: Some(t.p),
            mean_diff,
        },
        Err(_) => PairedT {
            t: None,
            df: a.len().saturating_sub(1) as f64,
            p: None,
            mean_diff,
        },
    }
}

//! Two-way repeated-measures ANOVA (both factors within subjects, sphericity assumed), as
//! statsmodels' `AnovaRM(..., within=[A, B])` computes it: for a planner x scene design, the
//! planner's effect, the scene's and their interaction, each tested against its own
//! subject-by-effect error term.
//!
//! `data[i][a][b]` is subject i's mean at level a of the first factor and level b of the second,
//! with no missing cell.

use super::checks::{StatsError, check_finite};
use super::describe::mean;
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, FisherSnedecor};

/// One effect's F test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Effect {
    pub ss: f64,
    /// The effect's subject-by-effect error sum of squares.
    pub ss_error: f64,
    pub df1: f64,
    pub df2: f64,
    pub f: f64,
    pub p: f64,
    /// SS / (SS + SS_error).
    pub eta2_partial: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TwoWay {
    pub n_subjects: usize,
    pub levels_a: usize,
    pub levels_b: usize,
    pub a: Effect,
    pub b: Effect,
    pub ab: Effect,
}

/// `total`: the data's sum of squares about the grand mean, the scale below which an error term
/// is rounding noise.
fn effect(ss: f64, ss_error: f64, df1: f64, df2: f64, total: f64) -> Effect {
    // An error term that is rounding noise (1e-30 where the data vary by 1) has no variance: F
    // is undefined, not 10^32 or whatever two noises divide to.
    let f = if ss_error > 1e-12 * total {
        (ss / df1) / (ss_error / df2)
    } else {
        f64::NAN
    };
    let p = if f.is_finite() {
        FisherSnedecor::new(df1, df2).map_or(f64::NAN, |d| d.sf(f))
    } else {
        f64::NAN
    };
    Effect {
        ss,
        ss_error,
        df1,
        df2,
        f,
        p,
        eta2_partial: ss / (ss + ss_error),
    }
}

pub fn rm_anova_two_way(data: &[Vec<Vec<f64>>]) -> Result<TwoWay, StatsError> {
    const TEST: &str = "two-way repeated-measures ANOVA";
    let n = data.len();
    let la = data.first().map_or(0, Vec::len);
    let lb = data.first().and_then(|r| r.first()).map_or(0, Vec::len);
    if data
        .iter()
        .any(|s| s.len() != la || s.iter().any(|r| r.len() != lb))
    {
        return Err(StatsError::Ragged { test: TEST });
    }
    if n < 2 || la < 2 || lb < 2 {
        return Err(StatsError::TooFew {
            test: TEST,
            need: 2,
            got: n.min(la).min(lb),
        });
    }
    let all: Vec<f64> = data.iter().flatten().flatten().copied().collect();
    check_finite(TEST, &all)?;
    let g = mean(&all);
    let m_s: Vec<f64> = data.iter().map(|s| mean(&s.concat())).collect();
    let m_a: Vec<f64> = (0..la)
        .map(|a| mean(&data.iter().flat_map(|s| s[a].clone()).collect::<Vec<_>>()))
        .collect();
    let m_b: Vec<f64> = (0..lb)
        .map(|b| {
            mean(
                &data
                    .iter()
                    .flat_map(|s| s.iter().map(move |r| r[b]))
                    .collect::<Vec<_>>(),
            )
        })
        .collect();
    let m_ab = |a: usize, b: usize| mean(&data.iter().map(|s| s[a][b]).collect::<Vec<_>>());
    let m_sa = |i: usize, a: usize| mean(&data[i][a]);
    let m_sb = |i: usize, b: usize| mean(&data[i].iter().map(|r| r[b]).collect::<Vec<_>>());
    let (nf, af, bf) = (n as f64, la as f64, lb as f64);
    let sq = |x: f64| x * x;
    let ss_a = nf * bf * m_a.iter().map(|&x| sq(x - g)).sum::<f64>();
    let ss_b = nf * af * m_b.iter().map(|&x| sq(x - g)).sum::<f64>();
    let mut ss_ab = 0.0;
    for (a, ma) in m_a.iter().enumerate() {
        for (b, mb) in m_b.iter().enumerate() {
            ss_ab += nf * sq(m_ab(a, b) - ma - mb + g);
        }
    }
    let (mut ss_as, mut ss_bs, mut ss_abs) = (0.0, 0.0, 0.0);
    for (i, s) in data.iter().enumerate() {
        for (a, ma) in m_a.iter().enumerate() {
            ss_as += bf * sq(m_sa(i, a) - m_s[i] - ma + g);
        }
        for (b, mb) in m_b.iter().enumerate() {
            ss_bs += af * sq(m_sb(i, b) - m_s[i] - mb + g);
        }
        for (a, row) in s.iter().enumerate() {
            for (b, &x) in row.iter().enumerate() {
                ss_abs +=
                    sq(x - m_sa(i, a) - m_sb(i, b) - m_ab(a, b) + m_s[i] + m_a[a] + m_b[b] - g);
            }
        }
    }
    let total: f64 = all.iter().map(|&x| sq(x - g)).sum();
    let (da, db) = (af - 1.0, bf - 1.0);
    let ds = nf - 1.0;
    Ok(TwoWay {
        n_subjects: n,
        levels_a: la,
        levels_b: lb,
        a: effect(ss_a, ss_as, da, da * ds, total),
        b: effect(ss_b, ss_bs, db, db * ds, total),
        ab: effect(ss_ab, ss_abs, da * db, da * db * ds, total),
    })
}

//! Power and sample size from a pilot: how many participants a study needs for its paired t-tests
//! and its one-way repeated-measures ANOVA to reach 80% or 90% power at a given alpha.
//!
//! Paired t (Cohen's d_z = mean(x - y) / sd(x - y)): under the alternative the statistic follows
//! a noncentral t with n - 1 degrees of freedom and noncentrality d_z sqrt(n); the two-sided power
//! counts both rejection regions (statsmodels' `TTestPower`). Checked against statsmodels in
//! `tests/core/analysis_power.rs`.
//!
//! RM-ANOVA (Cohen's f): f^2 = (sum_j tau_j^2 / k) / sigma_e^2, the spread of the condition means
//! over the error (subject x condition) variance, estimated from a pilot's ANOVA table as
//! SS_condition / (n k MS_error). The test's F follows a noncentral F with k - 1 and
//! (n - 1)(k - 1) degrees of freedom and noncentrality f^2 n k: G*Power's "repeated measures,
//! within factors" formula lambda = f^2 n k / (1 - rho) with the correlation rho among the
//! measures already taken out of sigma_e (so rho = 0 there), and sphericity assumed (epsilon = 1).
//! Checked against pingouin's `power_rm_anova(..., corr=0)`.
//!
//! statrs has no noncentral distributions, so both are computed here: the noncentral t by
//! integrating the normal tail over the chi distribution of the denominator (Simpson's rule), the
//! noncentral F as the Poisson mixture of regularised incomplete beta functions.

use serde::Serialize;
use statrs::distribution::{ContinuousCDF, FisherSnedecor, Normal, StudentsT};
use statrs::function::beta::beta_reg;
use statrs::function::gamma::ln_gamma;

/// The most participants a sample-size search tries before it says "more than this".
pub const MAX_N: usize = 100_000;

/// Power at the pilot's n and the n needed for 80% and 90% power.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PowerPlan {
    /// d_z (paired t) or f (RM-ANOVA), as observed in the pilot.
    pub effect_size: f64,
    pub alpha: f64,
    pub n_pilot: usize,
    pub power_at_pilot_n: f64,
    /// Smallest n with power >= 0.8; `None` for a zero effect or more than [`MAX_N`].
    pub n_for_80: Option<usize>,
    pub n_for_90: Option<usize>,
}

/// Two-sided power of a paired (one-sample) t-test with `n` subjects for effect `d_z`.
pub fn paired_t_power(d_z: f64, n: usize, alpha: f64) -> f64 {
    if n < 2 {
        return f64::NAN;
    }
    let df = (n - 1) as f64;
    let crit = StudentsT::new(0.0, 1.0, df)
        .expect("df >= 1")
        .inverse_cdf(1.0 - alpha / 2.0);
    let delta = d_z * (n as f64).sqrt();
    noncentral_t_sf(crit, df, delta) + noncentral_t_sf(crit, df, -delta)
}

/// Power of the one-way RM-ANOVA's F test with `n` subjects and `k` conditions for effect `f`.
pub fn rm_anova_power(f: f64, k: usize, n: usize, alpha: f64) -> f64 {
    if n < 2 || k < 2 {
        return f64::NAN;
    }
    let df1 = (k - 1) as f64;
    let df2 = ((n - 1) * (k - 1)) as f64;
    let crit = FisherSnedecor::new(df1, df2)
        .expect("df > 0")
        .inverse_cdf(1.0 - alpha);
    noncentral_f_sf(crit, df1, df2, f * f * (n * k) as f64)
}

/// Cohen's f of a one-way RM-ANOVA table (see the module doc).
pub fn cohens_f(ss_condition: f64, ss_error: f64, n: usize, k: usize) -> f64 {
    let ms_error = ss_error / ((n - 1) * (k - 1)) as f64;
    (ss_condition / ((n * k) as f64 * ms_error)).sqrt()
}

/// The plan for effect `effect` observed with `n_pilot` subjects, `power(n)` being the test's
/// power at n subjects.
pub fn plan(effect: f64, n_pilot: usize, alpha: f64, power: impl Fn(usize) -> f64) -> PowerPlan {
    PowerPlan {
        effect_size: effect,
        alpha,
        n_pilot,
        power_at_pilot_n: power(n_pilot),
        n_for_80: smallest_n(&power, 0.8, effect),
        n_for_90: smallest_n(&power, 0.9, effect),
    }
}

/// The smallest n >= 2 with `power(n) >= target` (power grows with n): doubling, then bisection.
fn smallest_n(power: &impl Fn(usize) -> f64, target: f64, effect: f64) -> Option<usize> {
    if !(effect.is_finite() && effect.abs() > 0.0) {
        return None;
    }
    let reaches = |n: usize| power(n) >= target;
    let mut hi = 2;
    while !reaches(hi) {
        if hi >= MAX_N {
            return None;
        }
        hi = (hi * 2).min(MAX_N);
    }
    let mut lo = (hi / 2).max(1); // lo fails (or is below the minimum of 2)
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if reaches(mid) { hi = mid } else { lo = mid }
    }
    Some(hi)
}

/// P(T > c) for T = (Z + delta) / sqrt(V / df), V ~ chi^2(df): the integral over W = sqrt(V) of
/// the normal tail P(Z > c W / sqrt(df) - delta).
fn noncentral_t_sf(c: f64, df: f64, delta: f64) -> f64 {
    let normal = Normal::standard();
    // ln of the chi(df) density's constant.
    let ln_k = -(df / 2.0 - 1.0) * std::f64::consts::LN_2 - ln_gamma(df / 2.0);
    let density = |w: f64| {
        if w <= 0.0 {
            return if df == 1.0 { ln_k.exp() } else { 0.0 };
        }
        (ln_k + (df - 1.0) * w.ln() - w * w / 2.0).exp()
    };
    let integrand = |w: f64| density(w) * normal.sf(c * w / df.sqrt() - delta);
    // The chi distribution's mass lies within a few units of sqrt(df - 1/2) (sd about 0.71).
    let centre = (df - 0.5).max(0.0).sqrt();
    simpson(integrand, (centre - 14.0).max(0.0), centre + 14.0, 4000)
}

/// P(F > c) for a noncentral F(df1, df2, lambda): sum over the Poisson(lambda / 2) weights of the
/// central tails with df1 + 2j, written as incomplete beta functions.
fn noncentral_f_sf(c: f64, df1: f64, df2: f64, lambda: f64) -> f64 {
    let x = df2 / (df2 + df1 * c);
    let half = lambda / 2.0;
    // Start at the Poisson mode and walk out both ways until the weights are negligible.
    let mode = half.floor();
    let term = |j: f64| {
        let w = if half > 0.0 {
            (-half + j * half.ln() - ln_gamma(j + 1.0)).exp()
        } else if j == 0.0 {
            1.0
        } else {
            0.0
        };
        (w, w * beta_reg(df2 / 2.0, df1 / 2.0 + j, x))
    };
    let mut sum = 0.0;
    let mut weight = 0.0;
    let mut j = mode;
    loop {
        let (w, t) = term(j);
        sum += t;
        weight += w;
        if (w < 1e-17 && j > mode) || j > mode + 1e6 {
            break;
        }
        j += 1.0;
    }
    let mut j = mode - 1.0;
    while j >= 0.0 {
        let (w, t) = term(j);
        sum += t;
        weight += w;
        if w < 1e-17 {
            break;
        }
        j -= 1.0;
    }
    debug_assert!(
        (weight - 1.0).abs() < 1e-9,
        "Poisson weights sum to {weight}"
    );
    sum.clamp(0.0, 1.0)
}

/// Composite Simpson's rule with `intervals` (even) intervals.
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, intervals: usize) -> f64 {
    let h = (b - a) / intervals as f64;
    let inner: f64 = (1..intervals)
        .map(|i| f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 })
        .sum();
    (f(a) + f(b) + inner) * h / 3.0
}

//! Power and sample size against statsmodels' `TTestPower` and pingouin's `power_rm_anova`
//! (values from tests/reference/power_reference.py).

use influence_sim::analysis::stats::power::{paired_t_power, plan, rm_anova_power};
use influence_sim::analysis::stats::{cohens_f, rm_anova};

#[test]
fn paired_t_power_matches_statsmodels() {
    // (d_z, n, alpha, power)
    let cases = [
        (0.5, 20, 0.05, 0.5645044184390203),
        (0.3, 50, 0.05, 0.5476570389705147),
        (1.2, 5, 0.05, 0.5302212511402787),
        (0.8, 12, 0.01, 0.41461991497948236),
        (-0.5, 20, 0.05, 0.5645044184390203),
        (0.1, 400, 0.05, 0.51408646022485),
        (2.0, 3, 0.05, 0.4707494312784346),
    ];
    for (d, n, alpha, expected) in cases {
        let got = paired_t_power(d, n, alpha);
        assert!(
            (got - expected).abs() < 1e-7,
            "d {d} n {n}: {got} vs {expected}"
        );
    }
}

#[test]
fn paired_t_sample_size_matches_statsmodels() {
    // (d_z, alpha, target, smallest n): the ceiling of statsmodels' fractional solution.
    let cases = [
        (0.5, 0.05, 0.8, 34),
        (0.5, 0.05, 0.9, 44),
        (0.3, 0.05, 0.8, 90),
        (1.0, 0.05, 0.8, 10),
        (0.2, 0.05, 0.9, 265),
        (0.8, 0.0167, 0.8, 20),
        (2.5, 0.05, 0.8, 4),
    ];
    for (d, alpha, target, n) in cases {
        let p = plan(d, 10, alpha, |n| paired_t_power(d, n, alpha));
        let got = if target == 0.8 {
            p.n_for_80
        } else {
            p.n_for_90
        };
        assert_eq!(got, Some(n), "d {d} alpha {alpha} power {target}");
    }
}

#[test]
fn rm_anova_power_matches_pingouin() {
    // (f, k, n, alpha, power)
    let cases = [
        (0.25, 3, 20, 0.05, 0.3657491400003807),
        (0.4, 4, 12, 0.05, 0.577630794469114),
        (0.1, 3, 100, 0.05, 0.31721278283183507),
        (0.6, 5, 6, 0.05, 0.6386257304888018),
        (0.25, 2, 30, 0.05, 0.46511677865843015),
    ];
    for (f, k, n, alpha, expected) in cases {
        let got = rm_anova_power(f, k, n, alpha);
        assert!(
            (got - expected).abs() < 1e-7,
            "f {f} k {k} n {n}: {got} vs {expected}"
        );
    }
    // (f, k, target, smallest n)
    for (f, k, target, n) in [
        (0.25, 3, 0.8, 53),
        (0.25, 3, 0.9, 69),
        (0.4, 4, 0.8, 19),
        (0.1, 3, 0.8, 323),
        (0.6, 5, 0.9, 10),
    ] {
        let p = plan(f, 8, 0.05, |n| rm_anova_power(f, k, n, 0.05));
        let got = if target == 0.8 {
            p.n_for_80
        } else {
            p.n_for_90
        };
        assert_eq!(got, Some(n), "f {f} k {k} power {target}");
    }
}

/// With two conditions the RM-ANOVA is the paired t-test squared, so its f and d_z describe the
/// same effect: f^2 = d_z^2 / 2 by the module's definition, the F test's noncentrality
/// f^2 n k = n d_z^2 is the t test's squared, and the two powers are equal.
#[test]
fn cohens_f_of_two_conditions_is_the_paired_effect() {
    let x = [12.1, 14.3, 11.8, 15.0, 13.2, 12.7, 16.1, 14.8, 13.9, 12.4];
    let y = [11.0, 13.9, 12.2, 13.1, 12.0, 12.9, 14.2, 13.6, 13.1, 11.1];
    let n = x.len();
    let d: Vec<f64> = x.iter().zip(&y).map(|(a, b)| a - b).collect();
    let mean = d.iter().sum::<f64>() / n as f64;
    let sd = (d.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
    let d_z = mean / sd;
    let data: Vec<Vec<f64>> = x.iter().zip(&y).map(|(a, b)| vec![*a, *b]).collect();
    let a = rm_anova(&data).unwrap();
    let f = cohens_f(a.ss_condition, a.ss_error, n, 2);
    let expected = d_z.abs() / 2f64.sqrt();
    assert!((f - expected).abs() < 1e-12, "{f} vs {expected}");
    let pf = plan(f, n, 0.05, |m| rm_anova_power(f, 2, m, 0.05));
    let pt = plan(d_z, n, 0.05, |m| paired_t_power(d_z, m, 0.05));
    assert!(
        (pf.power_at_pilot_n - pt.power_at_pilot_n).abs() < 1e-7,
        "{pf:?} vs {pt:?}"
    );
    assert_eq!((pf.n_for_80, pf.n_for_90), (pt.n_for_80, pt.n_for_90));
}

#[test]
fn no_effect_has_no_sample_size() {
    let p = plan(0.0, 12, 0.05, |n| paired_t_power(0.0, n, 0.05));
    assert_eq!(p.n_for_80, None);
    assert!(
        (p.power_at_pilot_n - 0.05).abs() < 1e-7,
        "power of a null effect is alpha"
    );
    let tiny = plan(0.001, 12, 0.05, |n| paired_t_power(0.001, n, 0.05));
    assert_eq!(tiny.n_for_80, None, "beyond MAX_N");
}

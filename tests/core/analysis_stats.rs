//! The statistics of `influence_sim::analysis::stats` against reference values.
//!
//! Every reference number below was printed by `tests/reference/stats_reference.py`, run with
//! Python 3.11.7, SciPy 1.17.1, NumPy 2.4.6, pingouin 0.7.0 and pandas 3.1.2:
//! - t-tests: `scipy.stats.ttest_rel(x, y)`, `scipy.stats.ttest_1samp(x, mu)`;
//! - Wilcoxon: `scipy.stats.wilcoxon(x, y, zero_method="wilcox", correction=True,
//!   method="approx" | "exact")` for p (R's `wilcox.test` rules: exact only for n < 50 without
//!   ties or zeros), and V = sum of the ranks of the positive non-zero differences as R reports;
//! - RM-ANOVA: `pingouin.rm_anova(..., correction=True, detailed=True)` (F, df, p, GG eps and
//!   GG-corrected p), `pingouin.epsilon(..., correction="hf")`, `pingouin.sphericity(...)`
//!   (Mauchly's W, chi2, df, p) and `scipy.stats.f.sf` for the HF-corrected p;
//! - Bonferroni pairs: `pingouin.pairwise_tests(..., padjust="bonf")`;
//! - Friedman: `scipy.stats.friedmanchisquare`.
//!
//! Two values are also R's own published output: Accord.NET issue 848 (R: V = 258,
//! p-value = 0.0361) and R's `?wilcox.test` example (V = 40, p-value = 0.03906).

use influence_sim::analysis::stats::{
    StatsError, WilcoxonMethod, bonferroni, first_vs_last, friedman, one_sample_t, paired_t,
    pairwise_paired_t, rm_anova, wilcoxon_one_sample, wilcoxon_signed_rank,
};

const REL: f64 = 1e-6;

#[track_caller]
fn close(got: f64, want: f64) {
    let tol = REL * want.abs().max(1e-300);
    assert!(
        (got - want).abs() <= tol,
        "got {got:e}, want {want:e} (rel. err. {:e})",
        ((got - want) / want).abs()
    );
}

// --- datasets (the same numbers as in stats_reference.py) --------------------------------

const T1X: [f64; 10] = [12.1, 14.3, 11.8, 15.0, 13.2, 12.7, 16.1, 14.8, 13.9, 12.4];
const T1Y: [f64; 10] = [11.0, 13.9, 12.2, 13.1, 12.0, 12.9, 14.2, 13.6, 13.1, 11.1];

fn t2() -> (Vec<f64>, Vec<f64>) {
    let x = (0..40)
        .map(|i| (i as f64).sin() * 3.0 + i as f64 / 7.0)
        .collect();
    let y = (0..40)
        .map(|i| (1.3 * i as f64).cos() * 2.0 + i as f64 / 6.0)
        .collect();
    (x, y)
}

const W1A: [f64; 35] = [
    600., 250., 550., 350., 300., 400., 300., 100., 250., 400., 200., 650., 300., 250., 550., 100.,
    450., 500., 300., 250., 750., 300., 450., 450., 150., 450., 450., 200., 450., 200., 500., 500.,
    300., 250., 250.,
];
const W1B: [f64; 35] = [
    250., 300., 550., 450., 300., 300., 450., 250., 50., 400., 250., 650., 300., 200., 450., 100.,
    350., 150., 300., 150., 500., 200., 450., 400., 200., 300., 350., 300., 250., 500., 450., 500.,
    250., 50., 50.,
];
const W2X: [f64; 9] = [1.83, 0.50, 1.62, 2.48, 1.68, 1.88, 1.55, 3.06, 1.30];
// 3.14 is a measurement from R's example, not pi.
#[allow(clippy::approx_constant)]
const W2Y: [f64; 9] = [0.878, 0.647, 0.598, 2.05, 1.06, 1.29, 1.06, 3.14, 1.29];
const W3X: [f64; 14] = [5., 6., 4., 7., 5., 3., 6., 6., 5., 4., 7., 2., 5., 6.];
const W3Y: [f64; 14] = [4., 6., 2., 5., 5., 4., 3., 5., 3., 4., 4., 2., 6., 3.];

fn r1() -> Vec<Vec<f64>> {
    vec![
        vec![2.2, 1.1, 8.2],
        vec![3.1, 2.5, 4.5],
        vec![4.3, 4.1, 3.4],
        vec![4.1, 5.2, 6.2],
        vec![7.2, 6.4, 7.2],
    ]
}

fn r2() -> Vec<Vec<f64>> {
    (0..12)
        .map(|i| {
            let i = i as f64;
            (0..4)
                .map(|j| {
                    let j = j as f64;
                    10.0 + 2.0 * (3.1 * i).sin()
                        + j * (0.4 + 0.3 * i.cos())
                        + 0.8 * (i * j + 1.0).sin()
                })
                .collect()
        })
        .collect()
}

// --- t-tests -----------------------------------------------------------------------------

#[test]
fn paired_t_matches_scipy_on_two_datasets() {
    let t = paired_t(&T1X, &T1Y).unwrap();
    close(t.t, 3.709462980936246);
    close(t.df, 9.0);
    close(t.p, 0.004849010001580905);
    let (x, y) = t2();
    let t = paired_t(&x, &y).unwrap();
    close(t.t, -1.0636384640471428);
    close(t.df, 39.0);
    close(t.p, 0.2940341540574542);
}

#[test]
fn one_sample_t_matches_scipy_on_two_datasets() {
    let t = one_sample_t(&T1X, 13.0).unwrap();
    close(t.t, 1.4040116905949942);
    close(t.df, 9.0);
    close(t.p, 0.19386909296643884);
    let (x, _) = t2();
    let t = one_sample_t(&x, 2.0).unwrap();
    close(t.t, 2.0698764860103824);
    close(t.df, 39.0);
    close(t.p, 0.04513306085839782);
}

#[test]
fn t_tests_reject_bad_input_with_errors() {
    assert!(matches!(
        paired_t(&[1.0, 2.0], &[1.0]),
        Err(StatsError::Unpaired { .. })
    ));
    assert!(matches!(
        one_sample_t(&[1.0], 0.0),
        Err(StatsError::TooFew { .. })
    ));
    assert!(matches!(
        paired_t(&[1.0, 2.0, 3.0], &[0.0, 1.0, 2.0]),
        Err(StatsError::NoVariance { .. })
    ));
    assert!(matches!(
        one_sample_t(&[1.0, f64::NAN], 0.0),
        Err(StatsError::NotFinite { .. })
    ));
}

// --- Wilcoxon ----------------------------------------------------------------------------

#[test]
fn wilcoxon_accord_848_matches_r_and_scipy_with_ties_and_zeros() {
    let w = wilcoxon_signed_rank(&W1A, &W1B).unwrap();
    assert_eq!(w.v, 258.0);
    assert_eq!(w.method, WilcoxonMethod::NormalApprox);
    assert_eq!(w.zeros, 35 - w.n);
    assert!(w.zeros > 0, "dataset has zero differences");
    close(w.p, 0.03610244137558028);
    assert!((w.p - 0.0361).abs() < 5e-5, "R printed 0.0361");
}

#[test]
fn wilcoxon_exact_matches_r_help_example_and_scipy() {
    let w = wilcoxon_signed_rank(&W2X, &W2Y).unwrap();
    assert_eq!(w.v, 40.0);
    assert_eq!(w.method, WilcoxonMethod::Exact);
    close(w.p, 0.0390625);
    // n = 20 untied: d_i = cos(1.7 i) - 0.2.
    let d: Vec<f64> = (0..20).map(|i| (1.7 * i as f64).cos() - 0.2).collect();
    let w = wilcoxon_one_sample(&d).unwrap();
    assert_eq!(w.v, 79.0);
    assert_eq!(w.method, WilcoxonMethod::Exact);
    close(w.p, 0.34881019592285156);
}

#[test]
fn wilcoxon_normal_approx_with_ties_zeros_and_large_n() {
    let w = wilcoxon_signed_rank(&W3X, &W3Y).unwrap();
    assert_eq!(w.v, 50.0);
    assert_eq!(w.method, WilcoxonMethod::NormalApprox);
    close(w.p, 0.023260619585451614);
    // n = 60 untied differences, so n >= 50 forces the approximation.
    let d: Vec<f64> = (0..60)
        .map(|i| (2.1 * i as f64 + 0.3).sin() + 0.15)
        .collect();
    let w = wilcoxon_one_sample(&d).unwrap();
    assert_eq!(w.v, 820.0);
    assert_eq!(w.method, WilcoxonMethod::NormalApprox);
    close(w.p, 0.486634587919174);
}

#[test]
fn wilcoxon_all_zero_differences_is_an_error() {
    assert!(matches!(
        wilcoxon_signed_rank(&[1.0, 2.0], &[1.0, 2.0]),
        Err(StatsError::NoVariance { .. })
    ));
}

// --- RM-ANOVA ----------------------------------------------------------------------------

#[test]
fn rm_anova_matches_pingouin_docstring_dataset() {
    let a = rm_anova(&r1()).unwrap();
    close(a.f, 2.153754398520904);
    close(a.df1, 2.0);
    close(a.df2, 8.0);
    close(a.p, 0.17851689668122667);
    close(a.eps_gg, 0.5587754577585025);
    close(a.df1_gg, 1.117550915517005);
    close(a.df2_gg, 4.47020366206802);
    close(a.p_gg, 0.21169225514307777);
    close(a.eps_hf, 0.6223448311539794);
    close(a.p_hf, 0.20680349211790366);
    let s = a.sphericity.expect("three conditions");
    close(s.w, 0.21037236672590132);
    close(s.chi2, 4.67662843079431);
    close(s.df, 2.0);
    close(s.p, 0.09649016283209644);
}

#[test]
fn rm_anova_matches_pingouin_on_four_conditions() {
    let a = rm_anova(&r2()).unwrap();
    close(a.f, 5.121056344098679);
    close(a.df1, 3.0);
    close(a.df2, 33.0);
    close(a.p, 0.00509850829729371);
    close(a.eps_gg, 0.8674399488048136);
    close(a.df1_gg, 2.602319846414441);
    close(a.df2_gg, 28.62551831055885);
    close(a.p_gg, 0.007792058507725054);
    // HF epsilon exceeds 1 here and is capped, so the HF p equals the uncorrected one.
    close(a.eps_hf, 1.0);
    close(a.p_hf, 0.00509850829729371);
    let s = a.sphericity.expect("four conditions");
    close(s.w, 0.7652064659124254);
    close(s.chi2, 2.6017599172422656);
    close(s.df, 5.0);
    close(s.p, 0.7621780373815813);
}

#[test]
fn rm_anova_with_two_conditions_equals_paired_t_squared() {
    let data: Vec<Vec<f64>> = T1X.iter().zip(&T1Y).map(|(a, b)| vec![*a, *b]).collect();
    let a = rm_anova(&data).unwrap();
    let t = paired_t(&T1X, &T1Y).unwrap();
    close(a.f, t.t * t.t);
    close(a.p, t.p);
    assert!(a.sphericity.is_none());
    assert_eq!(a.eps_gg, 1.0);
}

#[test]
fn rm_anova_rejects_ragged_rows() {
    assert!(matches!(
        rm_anova(&[vec![1.0, 2.0], vec![1.0]]),
        Err(StatsError::Ragged { .. })
    ));
}

// --- Bonferroni --------------------------------------------------------------------------

#[test]
fn bonferroni_pairs_match_pingouin_on_two_datasets() {
    let pairs = pairwise_paired_t(&r1()).unwrap();
    let want = [
        (0.833491617712997, 0.4514452532391544, 1.0),
        (-1.4436969748992479, 0.222313390534403, 0.666940171603209),
        (-1.5262177587222177, 0.20165718462259377, 0.6049715538677813),
    ];
    assert_eq!(pairs.len(), want.len());
    for (p, (t, pu, pb)) in pairs.iter().zip(want) {
        close(p.test.t, t);
        close(p.test.p, pu);
        close(p.p_bonferroni, pb);
    }
    let pairs = pairwise_paired_t(&r2()).unwrap();
    let want = [
        (0, 1, 1.2614305169719902, 0.2332482000888286, 1.0),
        (0, 2, -0.5845373964170002, 0.5706530481197062, 1.0),
        (
            0,
            3,
            -2.2832274149649407,
            0.04328996218825346,
            0.2597397731295208,
        ),
        (
            1,
            2,
            -1.976022849803105,
            0.07376899587680234,
            0.44261397526081403,
        ),
        (
            1,
            3,
            -5.319667847760137,
            0.0002449139586786813,
            0.0014694837520720877,
        ),
        (
            2,
            3,
            -1.7955536545288449,
            0.10005523837521978,
            0.6003314302513186,
        ),
    ];
    for (p, (a, b, t, pu, pb)) in pairs.iter().zip(want) {
        assert_eq!((p.a, p.b), (a, b));
        close(p.test.t, t);
        close(p.test.p, pu);
        close(p.p_bonferroni, pb);
    }
}

#[test]
fn bonferroni_multiplies_and_caps() {
    assert_eq!(
        bonferroni(&[0.01, 0.2, 0.5]),
        vec![0.03, 0.6000000000000001, 1.0]
    );
}

// --- Friedman ----------------------------------------------------------------------------

#[test]
fn friedman_matches_scipy_with_ties_on_two_datasets() {
    let f1: Vec<Vec<f64>> = [
        [5., 4., 6.],
        [3., 3., 5.],
        [6., 5., 7.],
        [4., 2., 6.],
        [5., 5., 5.],
        [2., 3., 6.],
        [4., 3., 7.],
        [6., 4., 5.],
    ]
    .iter()
    .map(|r| r.to_vec())
    .collect();
    let f = friedman(&f1).unwrap();
    close(f.chi2, 9.851851851851851);
    close(f.df, 2.0);
    close(f.p, 0.007256004645607423);
    // 15 x 4: round(4 + 2 sin(1.9 i + j) + 0.5 j).
    let f2: Vec<Vec<f64>> = (0..15)
        .map(|i| {
            (0..4)
                .map(|j| (4.0 + 2.0 * (1.9 * i as f64 + j as f64).sin() + 0.5 * j as f64).round())
                .collect()
        })
        .collect();
    assert_eq!(
        f2[0],
        vec![4.0, 6.0, 7.0, 6.0],
        "same data as the Python script"
    );
    let f = friedman(&f2).unwrap();
    close(f.chi2, 1.5217391304347887);
    close(f.df, 3.0);
    close(f.p, 0.6772621156858534);
}

// --- first vs last -----------------------------------------------------------------------

#[test]
fn first_vs_last_matches_scipy_on_two_datasets() {
    let d = first_vs_last(&r2(), 2).unwrap();
    close(d.test.t, -3.6881119072820394);
    close(d.test.df, 11.0);
    close(d.test.p, 0.003574901962913194);
    let d = first_vs_last(&r1(), 1).unwrap();
    close(d.test.t, -1.4436969748992479);
    close(d.test.df, 4.0);
    close(d.test.p, 0.222313390534403);
    assert_eq!(d.first, vec![2.2, 3.1, 4.3, 4.1, 7.2]);
    assert!(matches!(
        first_vs_last(&r1(), 2),
        Err(StatsError::TooFew { .. })
    ));
}

/// Two subjects and three conditions (a pilot of two, three planners): the ANOVA and its
/// Greenhouse-Geisser correction are defined, the Huynh-Feldt epsilon is not (its denominator
/// n - 1 - d * GG is negative), and that is a NaN, not a panic. Found when `analyze` panicked on
/// a two-human `simulate sim2` run with three methods.
#[test]
fn rm_anova_with_two_subjects_and_three_conditions_leaves_hf_undefined() {
    let a = rm_anova(&[vec![1.0, 2.0, 4.0], vec![2.0, 2.5, 3.0]]).unwrap();
    assert!(
        a.f.is_finite() && a.p.is_finite() && a.p > 0.0 && a.p < 1.0,
        "{a:?}"
    );
    assert!(
        a.eps_gg >= 0.5 && a.eps_gg <= 1.0 && a.p_gg.is_finite(),
        "{a:?}"
    );
    assert!(a.eps_hf.is_nan() && a.p_hf.is_nan(), "{a:?}");
}

// --- two-way repeated-measures ANOVA --------------------------------------------------------

/// The formula data of tests/reference/anova2_reference.py: 8 subjects x 3 planners x 2 scenes.
fn planner_scene() -> Vec<Vec<Vec<f64>>> {
    (0..8)
        .map(|s| {
            let s = s as f64;
            (0..3)
                .map(|a| {
                    let a = a as f64;
                    (0..2)
                        .map(|b| {
                            let b = b as f64;
                            200.0 + 15.0 * a - 8.0 * b
                                + 6.0 * a * b
                                + 10.0 * (1.7 * s + a).sin()
                                + 4.0 * (2.3 * s * (b + 1.0)).cos()
                                + s
                                + 3.0 * (1.1 * s * (a + 1.0) * (b + 2.0) + 0.4 * a).sin()
                        })
                        .collect()
                })
                .collect()
        })
        .collect()
}

/// statsmodels 0.15.0 `AnovaRM(df, "y", "subject", within=["planner", "scene"])`.
#[test]
fn two_way_rm_anova_matches_statsmodels() {
    let t = influence_sim::analysis::stats::rm_anova_two_way(&planner_scene()).unwrap();
    let want = [
        (t.a, 67.34090770171748, 2.0, 14.0, 6.562831643584586e-08),
        (t.b, 0.9098014819489906, 1.0, 7.0, 0.3719358070335753),
        (t.ab, 42.290736985462694, 2.0, 14.0, 1.1650085114033062e-06),
    ];
    for (e, f, df1, df2, p) in want {
        close(e.f, f);
        assert_eq!((e.df1, e.df2), (df1, df2));
        close(e.p, p);
    }
    assert_eq!((t.n_subjects, t.levels_a, t.levels_b), (8, 3, 2));
    // Ragged data are an error, not a number.
    let mut ragged = planner_scene();
    ragged[3][1].pop();
    assert!(influence_sim::analysis::stats::rm_anova_two_way(&ragged).is_err());
    // Additive data (subject + condition + environment, no interaction): the interaction's error
    // term is rounding noise, and its F undefined rather than 10^30 (as a crossed pilot gave).
    let additive: Vec<Vec<Vec<f64>>> = (0..12)
        .map(|s| {
            (0..3)
                .map(|a| {
                    (0..2)
                        .map(|b| 0.1 * s as f64 + 0.3 * a as f64 + 0.7 * b as f64)
                        .collect()
                })
                .collect()
        })
        .collect();
    let t = influence_sim::analysis::stats::rm_anova_two_way(&additive).unwrap();
    assert!(t.ab.f.is_nan() && t.ab.p.is_nan(), "{:?}", t.ab);
}

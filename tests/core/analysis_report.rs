//! APA formatting of the statistics (report.md's strings).

use influence_sim::analysis::apa::{
    format_df, format_f, format_mean_se, format_p, format_stat, format_t, format_wilcoxon,
};
use influence_sim::analysis::stats::{TTest, Wilcoxon, WilcoxonMethod};

#[test]
fn p_values_are_written_as_papers_do() {
    assert_eq!(format_p(0.0004), "p < .001");
    assert_eq!(format_p(0.0361), "p = .036");
    assert_eq!(format_p(0.003), "p = .003");
    assert_eq!(format_p(0.87), "p = .870");
    assert_eq!(format_p(1.0), "p = 1.000");
    assert_eq!(format_p(f64::NAN), "p undefined");
    assert!(format_f(f64::NAN, 2.0, 22.0, f64::NAN).contains("not computed"));
}

#[test]
fn t_f_and_v_match_the_paper_style() {
    let t = TTest {
        t: -10.7312,
        df: 99.0,
        p: 1e-17,
        mean_diff: -1.0,
        se_diff: 0.1,
        n: 100,
    };
    assert_eq!(format_t(&t), "t(99) = -10.73, p < .001");
    assert_eq!(
        format_f(12.3, 1.8512, 35.14, 0.0031),
        "F(1.85, 35.1) = 12.3, p = .003"
    );
    assert_eq!(
        format_f(97.71, 1.0, 599.0, 1e-9),
        "F(1, 599) = 97.7, p < .001"
    );
    let w = Wilcoxon {
        v: 258.0,
        p: 0.03610244137558028,
        n: 31,
        zeros: 4,
        method: WilcoxonMethod::NormalApprox,
        z: Some(2.1),
    };
    assert_eq!(
        format_wilcoxon(&w),
        "V = 258, p = .036 (4 zero differences dropped)"
    );
    let w = Wilcoxon { zeros: 0, ..w };
    assert_eq!(format_wilcoxon(&w), "V = 258, p = .036");
    let w = Wilcoxon { v: 71.5, ..w };
    assert!(format_wilcoxon(&w).starts_with("V = 71.5,"));
}

#[test]
fn numbers_keep_three_significant_figures() {
    assert_eq!(format_df(19.0), "19");
    assert_eq!(format_df(4.47020366206802), "4.47");
    assert_eq!(format_stat(0.04521), "0.0452");
    assert_eq!(format_stat(8.6), "8.60");
    assert_eq!(format_stat(f64::NAN), "NA");
    assert_eq!(format_mean_se(12.345, 0.4567), "12.3 ± 0.457");
    assert_eq!(format_mean_se(3.0, f64::NAN), "3.00");
}

#[test]
fn a_test_with_one_subject_is_not_computed_and_says_why() {
    use influence_sim::analysis::analyze::{self, LikertTest, Options};
    use influence_sim::humans::spec::RoleSwitchingSpec;
    use influence_sim::sim::{NoProgress, Shard, output, sim1};
    let cfg = sim1::Sim1Config {
        methods: sim1::METHODS.iter().map(|m| m.to_string()).collect(),
        humans: 1,
        interactions: 3,
        seed: 2,
        shard: Shard::WHOLE,
        spec: RoleSwitchingSpec::default(),
        spec_text: String::new(),
        settings: sim1::Sim1Settings::default(),
        serial: true,
        population: None,
    };
    let (rows, meta) = sim1::run(&cfg, &NoProgress).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    output::write_run(tmp.path(), &rows, &meta).unwrap();
    let out = tmp.path().join("analysis");
    let options = Options {
        out: out.clone(),
        decay_k: 1,
        likert_test: LikertTest::Both,
        skip_bad_rows: false,
        power: false,
        selection: Default::default(),
    };
    let a = analyze::run(tmp.path(), &options).unwrap();
    let m = &a.results[0].measures[0];
    assert!(m.comparison.paired_t.is_none() && m.comparison.wilcoxon.is_none());
    assert_eq!(
        m.comparison.notes,
        ["not computed (n = 1): a test needs at least 2 subjects"]
    );
    assert!(
        m.decay
            .iter()
            .all(|d| d.t.is_none() && d.wilcoxon.is_none())
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("not computed (n = 1)"), "{report}");
    assert!(!report.contains("p = 1.000"), "{report}");
}

#[test]
fn no_wilcoxon_on_a_single_non_zero_difference() {
    use influence_sim::analysis::compare::compare;
    let names = vec!["a".to_string(), "b".to_string()];
    // Three subjects, two of them with no difference: one difference is left.
    let matrix = vec![vec![1.0, 1.0], vec![2.0, 2.0], vec![3.0, 3.5]];
    let c = compare(&names, &matrix, false, false);
    assert!(c.wilcoxon.is_none(), "{:?}", c.wilcoxon);
    assert!(
        c.notes.iter().any(|n| n.contains("1 non-zero difference")),
        "{:?}",
        c.notes
    );
    // Two left: it runs.
    let matrix = vec![vec![1.0, 1.0], vec![2.0, 2.7], vec![3.0, 3.5]];
    assert!(compare(&names, &matrix, false, false).wilcoxon.is_some());
}

/// Three participants of a two-order Latin square are not a whole cycle: the report says so and
/// how often each order ran; two are, and it says nothing.
#[test]
fn an_incomplete_counterbalancing_cycle_is_reported_with_each_orders_count() {
    use influence_sim::analysis::analyze::{self, LikertTest, Options};
    use influence_sim::study::headless::{self, HeadlessOptions};
    let tmp = tempfile::tempdir().unwrap();
    let protocol = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/protocols/small.toml");
    let data = tmp.path().join("data");
    let report = |n: usize| {
        for k in 1..=n {
            let id = format!("P{k:02}");
            if data.join("small").join(&id).exists() {
                continue;
            }
            headless::run(&HeadlessOptions {
                protocol: protocol.clone(),
                participant: id,
                human: "lane_keeper".into(),
                out: data.clone(),
                seed: None,
                planner: None,
                new_session: false,
                population: None,
            })
            .unwrap();
        }
        let out = tmp.path().join(format!("report{n}"));
        analyze::run(
            &data,
            &Options {
                out: out.clone(),
                decay_k: 1,
                likert_test: LikertTest::Both,
                skip_bad_rows: false,
                power: false,
                selection: Default::default(),
            },
        )
        .unwrap();
        std::fs::read_to_string(out.join("report.md")).unwrap()
    };
    let two = report(2);
    assert!(!two.contains("Not balanced"), "{two}");
    let three = report(3);
    let line = three
        .lines()
        .find(|l| l.contains("Not balanced"))
        .unwrap_or_else(|| panic!("{three}"));
    assert!(
        line.contains("3 sessions are not a whole number of counterbalancing cycles (2 orders; 2 or 4 would be): 2 of the 2 orders ran"),
        "{line}"
    );
    assert!(line.contains(": 2") && line.contains(": 1"), "{line}");
}

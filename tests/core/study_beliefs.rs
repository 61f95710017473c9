//! The robot's belief at the end of every trial attempt is in beliefs.csv (tidy, one row per
//! value of z and phi), written with the trial, and replay rebuilds and checks it bit for bit: a
//! headless session's by re-running its planner, a windowed one's from its observations.

use influence_sim::replay::replay_session;
use influence_sim::study::headless::{self, HeadlessOptions};
use influence_sim::study::log::{self, BELIEFS, BeliefRow};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn demo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("study_protocols/demo.toml")
}

fn headless_session(out: &Path, planner: Option<&str>) -> PathBuf {
    let report = headless::run(&HeadlessOptions {
        protocol: demo(),
        participant: "P03".into(),
        human: "lane_keeper".into(),
        out: out.to_path_buf(),
        seed: None,
        planner: planner.map(String::from),
        new_session: false,
        population: None,
    })
    .unwrap();
    report.session_dir
}

fn write_beliefs(dir: &Path, rows: &[BeliefRow]) {
    let mut w = csv::Writer::from_path(dir.join(BELIEFS)).unwrap();
    for r in rows {
        w.serialize(r).unwrap();
    }
    w.flush().unwrap();
}

#[test]
fn a_unified_session_logs_each_trials_belief_and_replay_checks_every_row() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = headless_session(tmp.path(), None);
    let trials = log::read_trials(&dir).unwrap();
    let beliefs = log::read_beliefs(&dir)
        .unwrap()
        .expect("beliefs.csv is written");
    // Every Unified trial has its rows, and nothing else has any.
    let unified: Vec<usize> = trials
        .iter()
        .filter(|t| t.planner == "unified")
        .map(|t| t.trial_overall)
        .collect();
    assert!(unified.len() >= 3, "{unified:?}");
    let mut sums: BTreeMap<(usize, String), f64> = BTreeMap::new();
    for b in &beliefs {
        assert!(unified.contains(&b.trial_overall), "{b:?}");
        assert_eq!((b.planner.as_str(), b.attempt), ("unified", 1));
        assert!((0.0..=1.0).contains(&b.probability), "{b:?}");
        *sums
            .entry((b.trial_overall, b.variable.clone()))
            .or_default() += b.probability;
    }
    for t in &unified {
        for v in ["z", "phi"] {
            let s = sums[&(*t, v.to_string())];
            assert!((s - 1.0).abs() < 1e-9, "trial {t}: P({v}) sums to {s}");
        }
    }
    let phi_values = beliefs
        .iter()
        .filter(|b| b.trial_overall == unified[0] && b.variable == "phi")
        .count();
    assert!(
        phi_values > 2,
        "every rule is logged, not only the top ones"
    );
    // The belief moves with what the robot sees: the last trial's is not the first's.
    let of = |t: usize| -> Vec<u64> {
        let rows = beliefs.iter().filter(|b| b.trial_overall == t);
        rows.map(|b| b.probability.to_bits()).collect()
    };
    assert_ne!(of(unified[0]), of(*unified.last().unwrap()));

    let report = replay_session(&dir).unwrap();
    assert!(report.ok, "{:?}", report.first_mismatch);
    assert_eq!(report.belief_rows_checked, beliefs.len());
    assert_eq!(report.belief_rows_unverified, 0);

    // One probability's last bit changed, then one row dropped: both are found.
    let mut edited = beliefs.clone();
    edited[5].probability = f64::from_bits(edited[5].probability.to_bits() ^ 1);
    write_beliefs(&dir, &edited);
    let m = replay_session(&dir)
        .unwrap()
        .first_mismatch
        .expect("an edit passed");
    assert_eq!(m.field, "beliefs.csv probability");
    assert_eq!(m.trial, beliefs[5].trial_overall);
    let mut dropped = beliefs.clone();
    dropped.remove(3);
    write_beliefs(&dir, &dropped);
    let m = replay_session(&dir)
        .unwrap()
        .first_mismatch
        .expect("a lost row passed");
    assert_eq!(m.field, "beliefs.csv rows");
}

#[test]
fn a_planner_whose_belief_moves_when_it_plans_is_checked_where_replay_plans() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = headless_session(tmp.path(), Some("one_step"));
    let beliefs = log::read_beliefs(&dir).unwrap().unwrap();
    assert!(!beliefs.is_empty());
    // Its variable and value are apart, as Unified's are (docs/protocols.md, beliefs.csv).
    for b in &beliefs {
        assert_eq!(b.variable, "robot_style", "{b:?}");
        assert!(b.value.starts_with("radius "), "{b:?}");
    }
    let full = replay_session(&dir).unwrap();
    assert!(full.ok, "{:?}", full.first_mismatch);
    assert_eq!(full.belief_rows_checked, beliefs.len());
    let physics = influence_sim::replay::replay_session_with(&dir, false).unwrap();
    assert!(physics.ok, "{:?}", physics.first_mismatch);
    assert_eq!(physics.belief_rows_unverified, beliefs.len());
}

#[test]
fn analyze_reports_and_plots_the_belief_of_a_unified_session() {
    use influence_sim::analysis::analyze::{self, LikertTest, Options};
    let tmp = tempfile::tempdir().unwrap();
    let dir = headless_session(tmp.path(), None);
    let out = tmp.path().join("analysis");
    let a = analyze::run(
        &dir,
        &Options {
            out: out.clone(),
            decay_k: 1,
            likert_test: LikertTest::Friedman,
            skip_bad_rows: false,
            power: false,
            selection: Default::default(),
        },
    )
    .unwrap();
    let beliefs = log::read_beliefs(&dir).unwrap().unwrap();
    let phi_values = beliefs
        .iter()
        .filter(|b| b.trial_overall == beliefs[0].trial_overall && b.variable == "phi")
        .count() as f64;
    assert!(!a.belief_entropy.is_empty());
    for e in &a.belief_entropy {
        assert_eq!((e.condition.as_str(), e.n), ("unified", 1), "{e:?}");
        let most = if e.variable == "phi" {
            phi_values.log2()
        } else {
            1.0
        };
        assert!(e.mean_bits >= 0.0 && e.mean_bits <= most + 1e-9, "{e:?}");
    }
    // After trial 1 of a block, for both variables, and for every trial of the blocks.
    let trials: Vec<usize> = a.belief_entropy.iter().map(|e| e.trial_in_block).collect();
    assert!(trials.contains(&1) && trials.contains(&3), "{trials:?}");
    for png in ["belief_entropy.png", "belief_phi_P03.png"] {
        assert!(a.plots.iter().any(|p| p == png), "{:?}", a.plots);
        assert!(
            std::fs::metadata(out.join(png)).unwrap().len() > 10_000,
            "{png}"
        );
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("## The robot's belief"), "{report}");
}

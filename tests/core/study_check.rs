//! `influence-sim check`: a protocol validated and previewed without a file written; the
//! balance it reports computed as sessions pick their orders.

use influence_sim::study::estimate::estimate;
use influence_sim::study::preview::preview;
use influence_sim::study::protocol;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn check(dir: &Path, args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_influence-sim"))
        .arg("check")
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs");
    let text = |b: Vec<u8>| String::from_utf8(b).unwrap();
    (out.status.success(), text(out.stdout), text(out.stderr))
}

#[test]
fn every_shipped_protocol_checks_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    for entry in std::fs::read_dir(root().join("study_protocols")).unwrap() {
        let path = entry.unwrap().path();
        let (ok, out, err) = check(dir.path(), &[path.to_str().unwrap()]);
        assert!(ok, "{}: {err}", path.display());
        assert!(out.contains(": valid (study '"), "{out}");
        assert!(out.contains("Estimated length: about"), "{out}");
    }
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert!(left.is_empty(), "check wrote {left:?}");
}

#[test]
fn driving_study_is_unbalanced_at_20_and_balanced_at_12() {
    let study = protocol::load(&root().join("study_protocols/driving_study.toml")).unwrap();
    let at = |n| preview(&study, n).unwrap();
    let p20 = at(20);
    let conditions = &p20.balance[0];
    assert_eq!(conditions.factor, "condition order");
    let mut counts: Vec<usize> = conditions.counts.iter().map(|(_, c)| *c).collect();
    counts.sort_unstable();
    assert_eq!(counts, vec![3, 3, 3, 3, 4, 4]);
    assert!(!conditions.balanced);
    assert_eq!(conditions.balanced_every, Some(6));
    let p12 = at(12);
    assert!(p12.balance.iter().all(|b| b.balanced), "{:?}", p12.balance);
    // One square row picks the condition and the block orders: the preview says they are tied.
    assert!(
        p12.notes.iter().any(|n| n.contains("tied")),
        "{:?}",
        p12.notes
    );
    // The orders are the ones a session records: participant 7 gets participant 1's.
    assert_eq!(p12.orders[6].conditions, p12.orders[0].conditions);
    assert_ne!(p12.orders[1].conditions, p12.orders[0].conditions);
}

#[test]
fn the_timeline_adds_up_to_the_estimate() {
    for file in ["demo.toml", "driving_study.toml", "workload_study.toml"] {
        let study = protocol::load(&root().join("study_protocols").join(file)).unwrap();
        let p = preview(&study, 1).unwrap();
        let sum: f64 = p.timeline.iter().map(|l| l.seconds).sum();
        assert!((sum - estimate(&study).total_s).abs() < 1e-6, "{file}");
        let trials: usize = p
            .timeline
            .iter()
            .filter(|l| l.what.starts_with("condition "))
            .map(|l| l.count)
            .sum();
        assert_eq!(trials, study.total_trials(), "{file}");
    }
}

#[test]
fn next_free_slot_orders_fill_the_square_in_turn() {
    let text = std::fs::read_to_string(root().join("study_protocols/demo.toml")).unwrap();
    let text = text.replace(
        "assign = \"participant_number\"",
        "assign = \"next_free_slot\"",
    );
    let study = protocol::parse(&text, Path::new("free.toml")).unwrap();
    let p = preview(&study, 4).unwrap();
    assert!(p.balance[0].balanced, "{:?}", p.balance[0]);
    let rows: Vec<Option<u64>> = p.orders.iter().map(|o| o.row).collect();
    assert_eq!(rows, vec![Some(0), Some(1), Some(0), Some(1)]);
    assert!(
        p.notes.iter().any(|n| n.contains("empty data folder")),
        "{:?}",
        p.notes
    );
}

/// demo.toml with its blocks in Latin-square orders, crossed with the condition order.
fn crossed_demo() -> String {
    std::fs::read_to_string(root().join("study_protocols/demo.toml"))
        .unwrap()
        .replace(
            "blocks = \"fixed\"\nassign = \"participant_number\"",
            "blocks = \"latin_square\"\nassign = \"participant_number\"\ncrossed = true",
        )
}

#[test]
fn a_crossed_design_gives_every_pair_of_orders_once_per_cycle() {
    let text = crossed_demo();
    assert!(text.contains("crossed = true"));
    let study = protocol::parse(&text, Path::new("crossed.toml")).unwrap();
    assert_eq!(influence_sim::study::counterbalance::cycle(&study), 4);
    let p = preview(&study, 4).unwrap();
    let pairs: std::collections::BTreeSet<_> = p
        .orders
        .iter()
        .map(|o| (o.conditions.clone(), o.blocks.clone()))
        .collect();
    assert_eq!(pairs.len(), 4, "{:?}", p.orders);
    let joint = p.balance.iter().find(|b| b.how == "crossed").unwrap();
    assert!(
        joint.balanced && joint.counts.iter().all(|(_, n)| *n == 1),
        "{joint:?}"
    );
    assert!(!p.notes.iter().any(|n| n.contains("tied")), "{:?}", p.notes);
    // Fewer participants than condition orders: still no advice to cross what is crossed.
    let p1 = preview(&study, 1).unwrap();
    assert!(
        !p1.notes.iter().any(|n| n.contains("tied")),
        "{:?}",
        p1.notes
    );
    // Without crossing, the same square row picks both: two of the four pairs only.
    let tied = text.replace("crossed = true\n", "");
    let p = preview(&protocol::parse(&tied, Path::new("tied.toml")).unwrap(), 4).unwrap();
    let pairs: std::collections::BTreeSet<_> = p
        .orders
        .iter()
        .map(|o| (o.conditions.clone(), o.blocks.clone()))
        .collect();
    assert_eq!(pairs.len(), 2);
    assert!(p.notes.iter().any(|n| n.contains("tied")), "{:?}", p.notes);
}

#[test]
fn crossed_needs_two_latin_squares() {
    let text = crossed_demo().replace("blocks = \"latin_square\"", "blocks = \"random\"");
    let err = protocol::parse(&text, Path::new("c.toml")).unwrap_err();
    assert!(
        err.line.is_some() && err.to_string().contains("latin_square"),
        "{err}"
    );
}

#[test]
fn crossed_sessions_run_the_orders_check_shows() {
    use influence_sim::study::headless::{self, HeadlessOptions};
    use influence_sim::study::log;
    let dir = tempfile::tempdir().unwrap();
    let protocol = dir.path().join("crossed.toml");
    let text = crossed_demo().replace("trials = 3", "trials = 1");
    std::fs::write(&protocol, &text).unwrap();
    let study = protocol::load(&protocol).unwrap();
    let p = preview(&study, 4).unwrap();
    for shown in &p.orders {
        let report = headless::run(&HeadlessOptions {
            protocol: protocol.clone(),
            participant: shown.participant.clone(),
            human: "lane_keeper".into(),
            out: dir.path().join("data"),
            seed: None,
            planner: Some("hold_lane".into()),
            new_session: false,
            population: None,
        })
        .unwrap();
        let m = log::read_manifest(&report.session_dir).unwrap();
        assert_eq!(m.condition_order, shown.conditions, "{}", shown.participant);
        assert_eq!(m.block_order, shown.blocks, "{}", shown.participant);
        assert_eq!(m.latin_square_row, shown.row);
        let row = shown.row.unwrap();
        let rows = m
            .square_rows
            .expect("a crossed session records each square's row");
        assert_eq!(
            (rows.conditions, rows.blocks),
            (row % 2, (row % 2 + row / 2) % 2)
        );
    }
    // analyze checks the block order too, since each scene came at both positions.
    use influence_sim::analysis::analyze::{self, LikertTest, Options};
    let a = analyze::run(
        &dir.path().join("data/demo"),
        &Options {
            out: dir.path().join("analysis"),
            decay_k: 1,
            likert_test: LikertTest::Friedman,
            skip_bad_rows: false,
            power: false,
            selection: Default::default(),
        },
    )
    .unwrap();
    assert!(!a.block_order.is_empty());
    let lp = a
        .block_order
        .iter()
        .find(|o| o.measure == "lane_progress")
        .unwrap();
    assert_eq!(lp.comparison.n_subjects, 4);
    let report = std::fs::read_to_string(dir.path().join("analysis/report.md")).unwrap();
    assert!(report.contains("## Order check (block_position)"));
}

#[test]
fn a_broken_protocol_fails_with_its_line_and_fix() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("study_protocols/demo.toml")).unwrap();
    let cases = [
        ("seed = 7", "seed = -1", "whole number of 0 or more"),
        ("steps = 200", "steps = \"200\"", "expected a whole number"),
        (
            "steps = 200",
            "steps = 72000",
            "the longest block, 'unified_",
        ),
        ("[study]\n", "", "belongs in the [study] table"),
        (
            "[study]\nname = \"demo\"\ntitle = \"Demo: driving alongside an autonomous car\"\nseed = 7\n",
            "",
            "add a [study] table",
        ),
    ];
    for (from, to, says) in cases {
        let file = dir.path().join("broken.toml");
        std::fs::write(&file, text.replacen(from, to, 1)).unwrap();
        let (ok, out, err) = check(dir.path(), &[file.to_str().unwrap()]);
        assert!(!ok && out.is_empty(), "{to}: {out}");
        assert!(
            err.contains("broken.toml:") && err.contains("fix:"),
            "{err}"
        );
        assert!(err.contains(says), "{to}: {err}");
    }
}

#[test]
fn a_misspelt_planner_parameter_gets_a_suggestion() {
    let text = std::fs::read_to_string(root().join("study_protocols/driving_study.toml")).unwrap();
    let text = text.replacen(
        "planner = \"noise\"\nsurvey = \"after_algorithm\"\ntext = \"The next part starts now. Drive as you normally would.\"\n[conditions.planner_params]\n",
        "planner = \"noise\"\nsurvey = \"after_algorithm\"\ntext = \"The next part starts now. Drive as you normally would.\"\n[conditions.planner_params]\nacel_sd = 0.2\n",
        1,
    );
    assert!(text.contains("acel_sd"));
    let err = protocol::parse(&text, Path::new("p.toml")).unwrap_err();
    let line = text.lines().position(|l| l.starts_with("acel_sd")).unwrap() + 1;
    assert_eq!(err.line, Some(line), "blamed on the parameter's own line");
    let err = err.to_string();
    assert!(err.contains("did you mean 'accel_sd'"), "{err}");
    assert_eq!(err.matches("planner 'noise'").count(), 1, "{err}");
}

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
}

#[test]
fn a_broken_protocol_fails_with_its_line_and_fix() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("study_protocols/demo.toml")).unwrap();
    let cases = [
        ("seed = 7", "seed = -1", "whole number of 0 or more"),
        ("steps = 200", "steps = \"200\"", "expected a whole number"),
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
    let err = protocol::parse(&text, Path::new("p.toml"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("did you mean 'accel_sd'"), "{err}");
}

//! A headless run of the paper's driving study writes 180 trial rows in the manifest's order.

use influence_sim::study::headless::{self, HeadlessOptions};
use influence_sim::study::log::{self, Status};
use std::path::PathBuf;

#[test]
fn driving_study_headless_writes_180_rows_in_the_manifest_order() {
    let out = tempfile::tempdir().unwrap();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let report = headless::run(&HeadlessOptions {
        protocol: root.join("study_protocols/driving_study.toml"),
        participant: "P04".into(),
        human: root
            .join("tests/fixtures/humans/lane_keeper.toml")
            .display()
            .to_string(),
        out: out.path().to_path_buf(),
        seed: None,
        // The paper's planners are slow and live on another branch; the order and the logging
        // are what is under test here.
        planner: Some("hold_lane".into()),
    })
    .unwrap();
    assert!(!report.resumed);
    let m = log::read_manifest(&report.session_dir).unwrap();
    let rows = log::read_trials(&report.session_dir).unwrap();
    assert_eq!(rows.len(), 180);
    assert!(
        rows.iter()
            .all(|r| r.status == Status::Completed && r.ticks == 200)
    );
    let mut expected = vec![];
    for (cpos, blocks) in m.block_order.iter().enumerate() {
        for b in blocks {
            for t in 1..=30 {
                expected.push((m.condition_order[cpos].clone(), b.clone(), t));
            }
        }
    }
    let got: Vec<_> = rows
        .iter()
        .map(|r| (r.condition.clone(), r.block.clone(), r.trial_in_block))
        .collect();
    assert_eq!(got, expected);
    assert_eq!(
        rows.iter().map(|r| r.trial_overall).collect::<Vec<_>>(),
        (1..=180).collect::<Vec<_>>()
    );
    let mut conds = m.condition_order.clone();
    conds.sort();
    assert_eq!(conds, ["noise", "stackelberg", "unified"]);
    // P04 -> row 4 of the 6-row paired square for 3 conditions.
    assert_eq!(m.latin_square_row, Some(4));
    let surveys = log::read_surveys(&report.session_dir).unwrap();
    let likert: Vec<_> = surveys
        .iter()
        .filter(|r| r.block == "after_algorithm")
        .collect();
    assert_eq!(likert.len(), 6);
    let survey_order: Vec<_> = likert
        .iter()
        .step_by(2)
        .map(|r| r.condition.clone())
        .collect();
    assert_eq!(survey_order, m.condition_order);
    assert_eq!(
        std::fs::read_dir(report.session_dir.join("ticks"))
            .unwrap()
            .count(),
        180
    );
}

//! A golden log with one value altered (in a temp copy) is reported as a mismatch at the right
//! trial, tick and column, and the binary exits non-zero with the mismatch in its JSON.

use crate::replay_common;

use influence_sim::replay::{Mismatch, replay_session};
use influence_sim::world::SceneKind;
use replay_common::*;
use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_influence-sim");

fn first_mismatch(dir: &Path) -> Mismatch {
    let report = replay_session(dir).unwrap();
    assert!(!report.ok);
    report.first_mismatch.expect("a mismatch")
}

/// Shifts a logged float by `delta`.
fn shifted(delta: f64) -> impl FnOnce(&str) -> String {
    move |old| (old.parse::<f64>().unwrap() + delta).to_string()
}

#[test]
fn an_altered_human_control_is_caught_at_its_tick() {
    let (_tmp, dir) = golden_copy("two_planners");
    let file = dir.join("ticks/trial_002.csv");
    // Tick 5 is data row 5 (row 0 is the start state). Braking 1 m/s^2 harder stays within the
    // pedal limits ([-8, 4]), so World::step's clamp cannot undo the edit.
    let (old, new) = edit_cell(&file, 5, "human_ctrl_accel", shifted(-1.0));
    let new_accel: f64 = new.parse().unwrap();
    let limits = SceneKind::Highway.build().human_car;
    assert!(
        -limits.max_brake < new_accel && new_accel < limits.max_accel,
        "{old} -> {new}"
    );
    let m = first_mismatch(&dir);
    assert_eq!((m.trial, m.attempt, m.tick), (2, 1, Some(5)));
    assert_eq!(m.tick_file, "ticks/trial_002.csv");
    // A different pedal changes the speed, hence the position: x is the first state column.
    assert_eq!(m.field, "human_x");
    assert_eq!(m.logged, cell(&file, 5, "human_x"));
    assert_ne!(m.logged_bits, m.replayed_bits);
    let report = replay_session(&dir).unwrap();
    assert_eq!(report.trials_checked, 2);
    assert_eq!(
        report.ticks_checked,
        24 + 4,
        "trial 1 in full, then ticks 1-4 of trial 2"
    );
}

#[test]
fn an_altered_robot_control_is_caught_at_its_tick() {
    let (_tmp, dir) = golden_copy("two_planners");
    let file = dir.join("ticks/trial_007.csv");
    let old: f64 = cell(&file, 12, "robot_ctrl_steer").parse().unwrap();
    edit_cell(&file, 12, "robot_ctrl_steer", |_| (old + 0.05).to_string());
    let m = first_mismatch(&dir);
    assert_eq!((m.trial, m.tick), (7, Some(12)));
    // Steering turns the heading, and the position moves along the mean heading.
    assert_eq!(m.field, "robot_x");
}

#[test]
fn a_one_bit_change_of_a_logged_state_is_caught() {
    let (_tmp, dir) = golden_copy("two_planners");
    let file = dir.join("ticks/trial_004.csv");
    edit_cell(&file, 17, "robot_heading", |s| {
        let x: f64 = s.parse().unwrap();
        f64::from_bits(x.to_bits() + 1).to_string()
    });
    let m = first_mismatch(&dir);
    assert_eq!(
        (m.trial, m.tick, m.field.as_str()),
        (4, Some(17), "robot_heading")
    );
}

#[test]
fn an_altered_tick_measure_is_caught() {
    let (_tmp, dir) = golden_copy("two_planners");
    edit_cell(
        &dir.join("ticks/trial_001.csv"),
        10,
        "distance",
        shifted(0.5),
    );
    let m = first_mismatch(&dir);
    assert_eq!(
        (m.trial, m.tick, m.field.as_str()),
        (1, Some(10), "distance")
    );
}

#[test]
fn an_altered_start_state_is_caught() {
    let (_tmp, dir) = golden_copy("two_planners");
    edit_cell(
        &dir.join("ticks/trial_003.csv"),
        0,
        "human_speed",
        shifted(1.0),
    );
    let m = first_mismatch(&dir);
    // Row 0 is taken as the start state, so the replay diverges at tick 1, in the position.
    assert_eq!((m.trial, m.tick), (3, Some(1)));
    assert_eq!(m.field, "human_x");

    let (_tmp, dir) = golden_copy("two_planners");
    edit_cell(
        &dir.join("ticks/trial_003.csv"),
        0,
        "human_ctrl_accel",
        |_| "1.0".into(),
    );
    let m = first_mismatch(&dir);
    assert_eq!(
        (m.trial, m.tick, m.field.as_str()),
        (3, Some(0), "human_ctrl_accel")
    );
}

#[test]
fn altered_trial_measures_are_caught() {
    for (column, row, trial) in [
        ("human_score", 2, 3),
        ("lane_progress", 4, 5),
        ("min_distance", 0, 1),
        ("robot_reward", 7, 8),
    ] {
        let (_tmp, dir) = golden_copy("two_planners");
        edit_cell(&dir.join("trials.csv"), row, column, shifted(1e-9));
        let m = first_mismatch(&dir);
        assert_eq!((m.trial, m.tick, m.field.as_str()), (trial, None, column));
    }
    let flip = |v: &str| if v == "true" { "false" } else { "true" }.to_string();
    for column in ["collisions", "robot_first", "robot_ahead_at_end", "ticks"] {
        let (_tmp, dir) = golden_copy("two_planners");
        let (_, value) = match column {
            "collisions" => edit_cell(&dir.join("trials.csv"), 5, column, |_| "3".into()),
            "ticks" => edit_cell(&dir.join("trials.csv"), 5, column, |_| "23".into()),
            _ => edit_cell(&dir.join("trials.csv"), 5, column, flip),
        };
        let m = first_mismatch(&dir);
        assert_eq!((m.trial, m.tick, m.field.as_str()), (6, None, column));
        assert_eq!(m.logged, value);
    }
}

/// A session written before trials.csv had `robot_ahead_at_end` still replays: there is just
/// nothing to check for that column.
#[test]
fn a_session_without_the_ahead_at_end_column_still_replays() {
    let (_tmp, dir) = golden_copy("two_planners");
    let path = dir.join("trials.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut rows: Vec<Vec<&str>> = text.lines().map(|l| l.split(',').collect()).collect();
    let col = rows[0]
        .iter()
        .position(|c| *c == "robot_ahead_at_end")
        .expect("the golden has the column");
    for r in &mut rows {
        r.remove(col);
    }
    let old: String = rows.iter().map(|r| r.join(",") + "\n").collect();
    std::fs::write(&path, old).unwrap();
    let report = replay_session(&dir).unwrap();
    assert!(report.ok, "{:?}", report.first_mismatch);
    assert_eq!(report.trials_checked, 10);
}

#[test]
fn a_truncated_completed_trial_is_caught() {
    let (_tmp, dir) = golden_copy("two_planners");
    let file = dir.join("ticks/trial_002.csv");
    let text = std::fs::read_to_string(&file).unwrap();
    let kept: Vec<&str> = text.lines().take(1 + 1 + 20).collect();
    std::fs::write(&file, kept.join("\n") + "\n").unwrap();
    let m = first_mismatch(&dir);
    assert_eq!((m.trial, m.tick, m.field.as_str()), (2, None, "ticks"));
    assert_eq!((m.logged.as_str(), m.replayed.as_str()), ("24", "20"));
}

#[test]
fn an_altered_aborted_trial_is_caught() {
    let (_tmp, dir) = golden_copy("quit_resume");
    edit_cell(
        &dir.join("ticks/trial_002_aborted_1.csv"),
        6,
        "human_ctrl_steer",
        shifted(0.1),
    );
    let m = first_mismatch(&dir);
    assert_eq!((m.trial, m.attempt, m.tick), (2, 1, Some(6)));
    assert_eq!(m.tick_file, "ticks/trial_002_aborted_1.csv");
    let report = replay_session(&dir).unwrap();
    assert_eq!(
        report.aborted_trials_checked, 2,
        "the redo row, then this one"
    );
}

#[test]
fn a_non_finite_logged_control_is_a_mismatch_not_a_panic() {
    let (_tmp, dir) = golden_copy("two_planners");
    edit_cell(
        &dir.join("ticks/trial_001.csv"),
        3,
        "robot_ctrl_accel",
        |_| "NaN".into(),
    );
    let m = first_mismatch(&dir);
    assert_eq!(
        (m.trial, m.tick, m.field.as_str()),
        (1, Some(3), "robot_ctrl_accel")
    );
    assert!(m.note.unwrap().contains("refused"));
}

#[test]
fn unreadable_sessions_are_errors_that_say_what_is_wrong() {
    let (_tmp, dir) = golden_copy("two_planners");
    std::fs::remove_file(dir.join("ticks/trial_004.csv")).unwrap();
    let err = format!("{:#}", replay_session(&dir).unwrap_err());
    assert!(
        err.contains("trial 4") && err.contains("trial_004.csv"),
        "{err}"
    );

    let (_tmp, dir) = golden_copy("two_planners");
    edit_cell(&dir.join("trials.csv"), 1, "block", |_| {
        "nonexistent".into()
    });
    // A block the plan does not have at that row is a mismatch against the manifest's plan.
    let report = replay_session(&dir).unwrap();
    let m = report.first_mismatch.expect("a renamed block is caught");
    assert_eq!((m.trial, m.field.as_str()), (2, "block"));
    assert_eq!(m.logged, "nonexistent");
    assert!(m.note.unwrap().contains("manifest"));

    let err = format!("{:#}", replay_session(&golden_root()).unwrap_err());
    assert!(err.contains("manifest.json"), "{err}");
}

#[test]
fn an_extra_tick_file_is_listed() {
    let (_tmp, dir) = golden_copy("two_planners");
    std::fs::copy(
        dir.join("ticks/trial_001.csv"),
        dir.join("ticks/trial_011.csv"),
    )
    .unwrap();
    let report = replay_session(&dir).unwrap();
    assert!(report.ok);
    assert_eq!(
        report.unreferenced_tick_files,
        vec!["ticks/trial_011.csv".to_string()]
    );
}

#[test]
fn the_binary_exits_non_zero_and_prints_the_mismatch() {
    let (_tmp, dir) = golden_copy("two_planners");
    edit_cell(
        &dir.join("ticks/trial_002.csv"),
        5,
        "human_ctrl_accel",
        shifted(-1.0),
    );
    let out = Command::new(BIN).arg("replay").arg(&dir).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["ok"], false);
    let m = &summary["first_mismatch"];
    assert_eq!(
        (m["trial"].as_u64(), m["tick"].as_u64()),
        (Some(2), Some(5))
    );
    assert_eq!(m["field"], "human_x");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("trial 2") && stderr.contains("tick 5") && stderr.contains("human_x"),
        "{stderr}"
    );
}

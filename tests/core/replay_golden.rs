//! The golden logs in tests/golden/ replay exactly.
//!
//! They were recorded headless and committed; replaying them checks that the physics, the
//! measures and the logger still produce the same bits. A deliberate change to any of those
//! regenerates them with `INFLUENCE_SIM_BLESS=1 cargo test --no-default-features --test core
//! replay_golden` (docs/replay.md) and commits the new files with the change.

use crate::replay_common;

use influence_sim::replay::replay_session;
use influence_sim::study::headless::{self, HeadlessOptions};
use influence_sim::study::log::{self, Status};
use influence_sim::study::robot::SyncFactory;
use influence_sim::study::session::{Input, NewSession, Operator, Screen, Session};
use influence_sim::world::Control;
use replay_common::*;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_influence-sim");

fn bless_requested() -> bool {
    std::env::var("INFLUENCE_SIM_BLESS").is_ok_and(|v| v == "1")
}

/// The one session folder a run left under `out`.
fn only_session(out: &Path) -> PathBuf {
    let found: Vec<PathBuf> = walk(out)
        .into_iter()
        .filter(|p| p.join(log::MANIFEST).is_file())
        .collect();
    assert_eq!(
        found.len(),
        1,
        "expected one session under {}",
        out.display()
    );
    found[0].clone()
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut all = vec![dir.to_path_buf()];
    for e in fs::read_dir(dir).unwrap().flatten() {
        if e.file_type().unwrap().is_dir() {
            all.extend(walk(&e.path()));
        }
    }
    all
}

/// Replaces tests/golden/<name>/session with the session recorded under `out`.
fn install(name: &str, out: &Path) {
    let target = golden_session(name);
    if target.exists() {
        fs::remove_dir_all(&target).unwrap();
    }
    copy_dir(&only_session(out), &target);
    eprintln!("blessed {}", target.display());
}

fn protocol_rel(name: &str) -> String {
    format!("tests/golden/{name}/protocol.toml")
}

/// A whole session through the binary, as a researcher would record it.
fn record_headless(name: &str, participant: &str) {
    let out = tempfile::tempdir().unwrap();
    let status = Command::new(BIN)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "headless",
            "--protocol",
            &protocol_rel(name),
            "--participant",
            participant,
        ])
        .args(["--human", "lane_keeper", "--out"])
        .arg(out.path())
        .status()
        .unwrap();
    assert!(status.success(), "headless run of golden {name} failed");
    install(name, out.path());
}

/// Trial 1 aborted at tick 5 and redone, trial 2 cut off by a quit at tick 9, then the session
/// resumed headless and finished: a log with both kinds of aborted rows.
fn record_quit_resume(name: &str) {
    let out = tempfile::tempdir().unwrap();
    let protocol = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(protocol_rel(name));
    let mut session = Session::create(
        &NewSession {
            out_root: out.path().to_path_buf(),
            protocol_path: PathBuf::from(protocol_rel(name)),
            participant: "P02".into(),
            seed_override: None,
            planner_override: None,
            simulated_human: Some("lane_keeper".into()),
            new_session: false,
        },
        Box::new(SyncFactory),
    )
    .unwrap();
    let mut now = 0.0;
    loop {
        let input = match session.screen() {
            Screen::Quit { .. } => break,
            Screen::Text { .. } => Input::Continue,
            Screen::Break { remaining_s } | Screen::Countdown { remaining_s, .. } => {
                now += remaining_s;
                Input::Time
            }
            Screen::Trial(view) => {
                let attempt = session.trial().unwrap().attempt;
                match (view.trial_overall, attempt, view.state.tick) {
                    (1, 1, 5) => Input::Operator(Operator::AbortRedo),
                    (2, 1, 9) => Input::Operator(Operator::Quit),
                    _ => {
                        now += view.block.dt;
                        Input::Tick {
                            human: Control::new(0.0, 1.0),
                        }
                    }
                }
            }
            other => panic!("golden {name}: unexpected screen {other:?} before the quit"),
        };
        session.handle(now, input);
    }
    drop(session);
    headless::run(&HeadlessOptions {
        protocol: PathBuf::from(protocol_rel(name)),
        participant: "P02".into(),
        human: "lane_keeper".into(),
        out: out.path().to_path_buf(),
        seed: None,
        planner: None,
        new_session: false,
        population: None,
    })
    .unwrap_or_else(|e| panic!("resuming golden {name} ({}): {e:#}", protocol.display()));
    install(name, out.path());
}

/// With INFLUENCE_SIM_BLESS=1, re-records every golden log, once, before any test here reads
/// them (tests run in parallel; the OnceLock makes the others wait).
fn golden_ready() {
    static BLESSED: std::sync::OnceLock<()> = std::sync::OnceLock::new();
    BLESSED.get_or_init(|| {
        if bless_requested() {
            record_headless("two_planners", "P01");
            record_quit_resume("quit_resume");
        }
    });
}

#[test]
fn golden_logs_replay_exactly() {
    golden_ready();
    let names = golden_names();
    assert!(
        names.contains(&"two_planners".to_string()) && names.contains(&"quit_resume".to_string()),
        "golden logs missing: {names:?}"
    );
    for name in &names {
        let dir = golden_session(name);
        let report = replay_session(&dir).unwrap_or_else(|e| panic!("golden {name}: {e:#}"));
        assert!(
            report.ok,
            "golden {name}: {}",
            report.first_mismatch.unwrap()
        );
        let rows = log::read_trials(&dir).unwrap();
        assert!(
            rows.len() >= 4,
            "golden {name} has only {} trials",
            rows.len()
        );
        assert_eq!(report.trials_checked, rows.len(), "golden {name}");
        let ticks: u64 = rows.iter().map(|r| r.ticks as u64).sum();
        assert_eq!(report.ticks_checked, ticks, "golden {name}");
        assert!(report.unreferenced_tick_files.is_empty(), "golden {name}");
    }
}

#[test]
fn quit_resume_golden_has_both_kinds_of_aborted_trials() {
    golden_ready();
    let dir = golden_session("quit_resume");
    let rows = log::read_trials(&dir).unwrap();
    let aborted: Vec<_> = rows
        .iter()
        .filter(|r| r.status == Status::Aborted)
        .collect();
    let reasons: Vec<(usize, &str, u32)> = aborted
        .iter()
        .map(|r| (r.trial_overall, r.abort_reason.as_str(), r.ticks))
        .collect();
    assert_eq!(reasons, vec![(1, "redo", 5), (2, "quit", 9)]);
    let report = replay_session(&dir).unwrap();
    assert_eq!(report.aborted_trials_checked, 2);
    // Every trial of the protocol was completed once, after its aborted attempt where it had one.
    let completed: Vec<(usize, u32)> = rows
        .iter()
        .filter(|r| r.status == Status::Completed)
        .map(|r| (r.trial_overall, r.attempt))
        .collect();
    assert_eq!(completed, vec![(1, 2), (2, 2), (3, 1), (4, 1)]);
}

#[test]
fn golden_logs_are_small() {
    golden_ready();
    let total: u64 = walk(&golden_root())
        .iter()
        .flat_map(|d| fs::read_dir(d).unwrap().flatten())
        .filter(|e| e.file_type().unwrap().is_file())
        .map(|e| e.metadata().unwrap().len())
        .sum();
    assert!(
        total < 500_000,
        "golden logs are {total} bytes; keep them well under 1 MB"
    );
}

#[test]
fn the_binary_verifies_a_golden_log() {
    golden_ready();
    let out = Command::new(BIN)
        .arg("replay")
        .arg(golden_session("two_planners"))
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["ok"], true);
    assert_eq!(summary["trials_checked"], 10);
    assert_eq!(summary["ticks_checked"], 240);
    assert!(summary["first_mismatch"].is_null());
}

/// `--watch` needs a window (tests/gui/replay_watch.rs plays golden trials under Xvfb); without a
/// display, or in a build without the `gui` feature, it says how to verify the log instead.
#[test]
fn watch_without_a_window_points_at_verifying() {
    golden_ready();
    let out = Command::new(BIN)
        .arg("replay")
        .arg(golden_session("two_planners"))
        .args(["--watch", "1"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("without --watch"), "{stderr}");
}

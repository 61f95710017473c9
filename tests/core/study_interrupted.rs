//! A trial cut off by a crash is logged on resume (status interrupted, its attempt), attempts
//! count across resumes, and events.log keeps one session clock across resumes.

use influence_sim::replay::replay_session;
use influence_sim::study::headless::{self, HeadlessOptions};
use influence_sim::study::log::{self, Status};
use influence_sim::study::participant::SimulatedParticipant;
use influence_sim::study::robot::SyncFactory;
use influence_sim::study::session::{NewSession, Session};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn small() -> PathBuf {
    root().join("tests/fixtures/protocols/small.toml")
}

fn lane_keeper() -> String {
    root()
        .join("tests/fixtures/humans/lane_keeper.toml")
        .display()
        .to_string()
}

/// Runs (or resumes) the participant's session and "crashes" (drops it) `ticks` ticks into
/// trial `trial`.
fn crash_in(out: &Path, trial: usize, ticks: usize) -> PathBuf {
    let human = SimulatedParticipant::load(&lane_keeper()).unwrap();
    let mut s = Session::open(
        &NewSession {
            out_root: out.to_path_buf(),
            protocol_path: small(),
            participant: "P04".into(),
            simulated_human: Some(human.name.clone()),
            ..Default::default()
        },
        Box::new(SyncFactory),
    )
    .unwrap();
    headless::drive_while(&mut s, &human, &mut |s| {
        s.trial()
            .filter(|t| t.slot.is_some_and(|sl| sl.trial_overall == trial))
            .is_none_or(|t| t.ticks().len() <= ticks)
    })
    .unwrap();
    s.dir().to_path_buf()
}

#[test]
fn a_trial_cut_off_by_a_crash_is_logged_as_interrupted_and_attempts_count_on() {
    let out = tempfile::tempdir().unwrap();
    let dir = crash_in(out.path(), 3, 10);
    assert_eq!(log::read_trials(&dir).unwrap().len(), 2);
    // Crash again in the same trial, after the resume: attempt 1 and then 2 were cut off.
    let again = crash_in(out.path(), 3, 5);
    assert_eq!(again, dir);
    let rows = log::read_trials(&dir).unwrap();
    let cut: Vec<(usize, u32, Status)> = rows[2..]
        .iter()
        .map(|r| (r.trial_overall, r.attempt, r.status))
        .collect();
    assert_eq!(
        cut,
        [(3, 1, Status::Interrupted)],
        "the second crash is logged at the next resume"
    );
    let r = headless::run(&HeadlessOptions {
        protocol: small(),
        participant: "P04".into(),
        human: lane_keeper(),
        out: out.path().to_path_buf(),
        seed: None,
        planner: None,
        new_session: false,
        population: None,
    })
    .unwrap();
    assert!(r.resumed);
    let rows = log::read_trials(&dir).unwrap();
    let trial3: Vec<(u32, Status, &str)> = rows
        .iter()
        .filter(|r| r.trial_overall == 3)
        .map(|r| (r.attempt, r.status, r.tick_file.as_str()))
        .collect();
    assert_eq!(
        trial3,
        [
            (1, Status::Interrupted, ""),
            (2, Status::Interrupted, ""),
            (3, Status::Completed, "ticks/trial_003.csv"),
        ]
    );
    let i = rows
        .iter()
        .find(|r| r.status == Status::Interrupted)
        .unwrap();
    assert_eq!(
        (i.block.as_str(), i.abort_reason.as_str()),
        (rows[1].block.as_str(), "")
    );
    assert_eq!(
        i.seed,
        rows.iter()
            .find(|r| r.trial_overall == 3 && r.attempt == 3)
            .unwrap()
            .seed
    );
    let done: Vec<usize> = rows
        .iter()
        .filter(|r| r.status == Status::Completed)
        .map(|r| r.trial_overall)
        .collect();
    assert_eq!(done, (1..=20).collect::<Vec<_>>());
    let report = replay_session(&dir).unwrap();
    assert!(report.ok, "{report:?}");
    assert_eq!(report.interrupted_trials, 2);
}

#[test]
fn a_crash_before_the_first_tick_logs_no_attempt() {
    let out = tempfile::tempdir().unwrap();
    // Trial 3 built (its countdown running), not one tick driven.
    let dir = crash_in(out.path(), 3, 0);
    let s = Session::resume(&dir, Box::new(SyncFactory)).unwrap();
    assert_eq!(s.trial().unwrap().attempt, 1);
    assert_eq!(log::read_trials(&dir).unwrap().len(), 2);
}

#[test]
fn events_log_keeps_one_session_clock_across_resumes() {
    let out = tempfile::tempdir().unwrap();
    let dir = crash_in(out.path(), 3, 10);
    crash_in(out.path(), 9, 3);
    let events = log::read_events(&dir).unwrap();
    let resumes: Vec<usize> = (0..events.len())
        .filter(|&i| events[i].kind == "resume")
        .collect();
    assert_eq!(resumes.len(), 1);
    let before = events[resumes[0] - 1].clock_s;
    assert!(before > 5.0, "the first run's clock reached {before}");
    assert!(
        events[resumes[0]].clock_s >= before,
        "the resume's clock starts again: {} after {before}",
        events[resumes[0]].clock_s
    );
    for w in events.windows(2) {
        assert!(
            w[1].clock_s >= w[0].clock_s,
            "the session clock went back: {:?} then {:?}",
            w[0],
            w[1]
        );
        assert!(w[1].wall >= w[0].wall, "wall clock went back");
        assert!(
            w[1].wall.ends_with('Z') && w[1].wall.len() == 20,
            "{}",
            w[1].wall
        );
    }
}

#[test]
fn a_resumed_session_clock_goes_on_from_the_log() {
    let out = tempfile::tempdir().unwrap();
    let dir = crash_in(out.path(), 3, 10);
    let last = log::read_events(&dir)
        .unwrap()
        .iter()
        .map(|e| e.clock_s)
        .fold(0.0, f64::max);
    let mut s = Session::resume(&dir, Box::new(SyncFactory)).unwrap();
    assert!(
        s.now() >= last && s.now() < last + 0.01,
        "{} vs {last}",
        s.now()
    );
    // The front end's clock starts at 0 again; the session's goes on.
    s.handle(0.5, influence_sim::study::session::Input::Time);
    assert!(s.now() >= last + 0.5, "{} vs {last}", s.now());
}

//! Watch-and-choose trials (the paper's online arm), through the real session, its files, the
//! headless runner, replay and analyze: the scene freezes for the choice, the car carries it
//! out by its script whatever the front end sends, the choice lands in trials.csv (and only a
//! protocol with such trials has those columns), a kill at the question redoes the trial, and
//! replay catches an edited choice.

use crate::replay_common::{cell, copy_dir, edit_cell};
use influence_sim::replay::replay_session;
use influence_sim::study::headless::{self, HeadlessOptions};
use influence_sim::study::log;
use influence_sim::study::robot::SyncFactory;
use influence_sim::study::session::{Input, NewSession, Response, Screen, Session};
use influence_sim::world::Control;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn fixture() -> PathBuf {
    root().join("tests/fixtures/protocols/choose.toml")
}

fn open(out: &Path, protocol: &Path, participant: &str) -> anyhow::Result<Session> {
    let cfg = NewSession {
        out_root: out.to_path_buf(),
        protocol_path: protocol.to_path_buf(),
        participant: participant.into(),
        ..Default::default()
    };
    Session::open(&cfg, Box::new(SyncFactory))
}

/// Ticks (with full brake, which the script must ignore) until the scene freezes for a choice.
fn tick_to_choice(s: &mut Session, now: &mut f64) {
    for _ in 0..1000 {
        if matches!(s.screen(), Screen::Choice { .. }) {
            return;
        }
        *now += 0.05;
        let input = match s.screen() {
            Screen::Trial(_) => Input::Tick {
                human: Control::new(0.3, -8.0),
            },
            _ => Input::Time,
        };
        s.handle(*now, input);
    }
    panic!("no choice screen came");
}

/// Ticks until the trial on screen is over.
fn tick_to_end(s: &mut Session, now: &mut f64) {
    let rows = log::read_trials(s.dir()).unwrap().len();
    while log::read_trials(s.dir()).unwrap().len() == rows {
        *now += 0.05;
        s.handle(
            *now,
            Input::Tick {
                human: Control::ZERO,
            },
        );
    }
}

fn events(s: &Session, kind: &str) -> Vec<String> {
    log::read_events(s.dir())
        .unwrap()
        .into_iter()
        .filter(|e| e.kind == kind)
        .map(|e| e.detail)
        .collect()
}

#[test]
fn the_scene_freezes_for_the_choice_and_the_trial_logs_it() {
    let out = tempfile::tempdir().unwrap();
    let mut s = open(out.path(), &fixture(), "P01").unwrap();
    let mut now = 0.0;
    tick_to_choice(&mut s, &mut now);
    let Screen::Choice { trial, choose } = s.screen() else {
        unreachable!()
    };
    // 0.5 s at dt 0.05: frozen at tick 10, before any further tick.
    assert_eq!(trial.state.tick, 10);
    assert_eq!(choose.options.len(), 2);
    let ticks = s.trial().unwrap().ticks().len();
    let tick = Input::Tick {
        human: Control::ZERO,
    };
    assert_eq!(s.handle(now + 0.1, tick), Response::Ignored);
    assert_eq!(
        s.trial().unwrap().ticks().len(),
        ticks,
        "a tick ran while frozen"
    );
    assert!(matches!(
        s.handle(now + 0.2, Input::Choose { option: 2 }),
        Response::Rejected(_)
    ));
    assert_eq!(
        s.handle(now + 1.5, Input::Choose { option: 1 }),
        Response::Accepted
    );
    assert!(matches!(s.screen(), Screen::Trial(_)));
    // A second choice in the same trial is not taken.
    assert_eq!(
        s.handle(now + 1.6, Input::Choose { option: 0 }),
        Response::Ignored
    );
    tick_to_end(&mut s, &mut now);
    let rows = log::read_trials(s.dir()).unwrap();
    assert_eq!(rows[0].choice, "pass");
    assert_eq!(rows[0].chose_pass, Some(true));
    let rt = rows[0].choice_time_s.unwrap();
    assert!((rt - 1.5).abs() < 1e-9, "response time {rt}");
    assert_eq!(events(&s, "choice_shown"), ["trial:1 attempt 1"]);
    assert_eq!(
        events(&s, "choice"),
        ["trial:1 attempt 1: pass (pass) after 1.500 s"]
    );
    // The front end's full brake (8 m/s^2, 4 m/s in 0.5 s) was ignored.
    let ticks = log::read_ticks(&s.dir().join(&rows[0].tick_file)).unwrap();
    assert!(ticks[10].human_speed > ticks[0].human_speed - 1.0);
    let header = std::fs::read_to_string(s.dir().join(log::TRIALS)).unwrap();
    let header = header.lines().next().unwrap();
    assert!(
        header.ends_with(",end_reason,choice,chose_pass,choice_time_s"),
        "{header}"
    );
}

#[test]
fn a_pause_at_the_question_stops_its_response_time() {
    use influence_sim::study::session::Operator;
    let out = tempfile::tempdir().unwrap();
    let mut s = open(out.path(), &fixture(), "P01").unwrap();
    let mut now = 0.0;
    tick_to_choice(&mut s, &mut now);
    // 2 s up, 10 s paused (the countdown after it is 0 s here), 3 s up again.
    s.handle(now + 2.0, Input::Operator(Operator::Pause));
    assert!(!matches!(s.screen(), Screen::Choice { .. }));
    s.handle(now + 12.0, Input::Operator(Operator::Unpause));
    s.handle(now + 12.0, Input::Time);
    assert!(matches!(s.screen(), Screen::Choice { .. }));
    s.handle(now + 15.0, Input::Choose { option: 0 });
    tick_to_end(&mut s, &mut now);
    let rt = log::read_trials(s.dir()).unwrap()[0].choice_time_s.unwrap();
    assert!((rt - 5.0).abs() < 1e-9, "response time {rt}");
}

#[test]
fn a_yield_and_a_pass_part_after_the_freeze() {
    // The fourth trial, the intersection's first, where the robot holds its lane: "go" drives at
    // 12 m/s, "wait" stops.
    let fourth = |option: usize| {
        let out = tempfile::tempdir().unwrap();
        let mut s = open(out.path(), &fixture(), "P01").unwrap();
        let mut now = 0.0;
        for _ in 0..3 {
            tick_to_choice(&mut s, &mut now);
            s.handle(now, Input::Choose { option: 0 });
            tick_to_end(&mut s, &mut now);
        }
        tick_to_choice(&mut s, &mut now);
        s.handle(now, Input::Choose { option });
        tick_to_end(&mut s, &mut now);
        let rows = log::read_trials(s.dir()).unwrap();
        assert_eq!(rows[3].environment, "intersection");
        let ticks = log::read_ticks(&s.dir().join(&rows[3].tick_file)).unwrap();
        (ticks[..=10].to_vec(), ticks.last().unwrap().human_speed)
    };
    let (go_start, go_end) = fourth(0);
    let (wait_start, wait_end) = fourth(1);
    assert_eq!(
        go_start, wait_start,
        "the watched start must not depend on the choice"
    );
    assert!(
        go_end > 11.0 && wait_end < 3.0,
        "go {go_end} m/s, wait {wait_end} m/s"
    );
}

#[test]
fn protocols_without_choices_keep_their_trials_columns() {
    let out = tempfile::tempdir().unwrap();
    let small = root().join("tests/fixtures/protocols/small.toml");
    let s = open(out.path(), &small, "P01").unwrap();
    let text = std::fs::read_to_string(s.dir().join(log::TRIALS)).unwrap();
    let header = text.lines().next().unwrap();
    assert!(header.ends_with(",tick_file,end_reason"), "{header}");
    assert!(!header.contains("choice"));
}

#[test]
fn a_kill_at_the_question_redoes_the_trial_on_resume() {
    let out = tempfile::tempdir().unwrap();
    let mut s = open(out.path(), &fixture(), "P01").unwrap();
    let mut now = 0.0;
    tick_to_choice(&mut s, &mut now);
    let dir = s.dir().to_path_buf();
    drop(s); // what a kill leaves: the lock goes with the process
    let mut s = Session::resume(&dir, Box::new(SyncFactory)).unwrap();
    let rows = log::read_trials(&dir).unwrap();
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0].status, log::Status::Interrupted);
    assert_eq!(rows[0].choice, "");
    assert_eq!(rows[0].chose_pass, None);
    let mut now = 100.0;
    tick_to_choice(&mut s, &mut now);
    assert_eq!(s.trial().unwrap().attempt, 2);
    s.handle(now + 0.5, Input::Choose { option: 0 });
    tick_to_end(&mut s, &mut now);
    let rows = log::read_trials(&dir).unwrap();
    assert_eq!((rows[1].attempt, rows[1].choice.as_str()), (2, "yield"));
    assert_eq!(rows[1].chose_pass, Some(false));
    // An empty cell reads back as no choice, and the file loads as a table.
    assert_eq!(cell(&dir.join(log::TRIALS), 0, "chose_pass"), "");
}

fn headless_pilot(out: &Path, participants: &[&str]) -> Vec<PathBuf> {
    participants
        .iter()
        .map(|p| {
            let opts = HeadlessOptions {
                protocol: fixture(),
                participant: p.to_string(),
                human: root()
                    .join("humans/role_switching.toml")
                    .display()
                    .to_string(),
                out: out.to_path_buf(),
                seed: None,
                planner: None,
                new_session: false,
                population: None,
            };
            headless::run(&opts).unwrap().session_dir
        })
        .collect()
}

#[test]
fn simulated_participants_choose_by_their_role_and_replay_checks_every_choice() {
    let out = tempfile::tempdir().unwrap();
    let dirs = headless_pilot(out.path(), &["P01", "P02"]);
    for dir in &dirs {
        let rows = log::read_trials(dir).unwrap();
        assert_eq!(rows.len(), 6);
        // A role-switching driver yields as a follower and passes as a leader: its role for
        // each trial is in events.log.
        let roles: Vec<bool> = log::read_events(dir)
            .unwrap()
            .iter()
            .filter(|e| e.kind == "simulated_human")
            .map(|e| e.detail.contains("z leader"))
            .collect();
        let passes: Vec<bool> = rows.iter().map(|r| r.chose_pass.unwrap()).collect();
        assert_eq!(roles, passes, "{}", dir.display());
        assert!(rows.iter().all(|r| r.choice_time_s.unwrap() >= 1.0));
        let report = replay_session(dir).unwrap();
        assert!(report.ok, "{:?}", report.first_mismatch);
        assert!(report.controls_recomputed);
    }
    // Edited choices are caught: the other option (and its chose_pass), or chose_pass alone.
    let copy = out.path().join("copy");
    copy_dir(&dirs[0], &copy);
    let trials = copy.join(log::TRIALS);
    let flip = |v: &str| if v == "yield" { "pass" } else { "yield" }.to_string();
    edit_cell(&trials, 0, "choice", flip);
    edit_cell(&trials, 0, "chose_pass", |v| (v != "true").to_string());
    let m = replay_session(&copy).unwrap().first_mismatch.unwrap();
    assert_eq!(
        (m.trial, m.field.as_str()),
        (1, "human_ctrl_accel"),
        "{m:?}"
    );
    copy_dir(&dirs[0], &copy);
    edit_cell(&trials, 1, "chose_pass", |v| (v != "true").to_string());
    let m = replay_session(&copy).unwrap().first_mismatch.unwrap();
    assert_eq!((m.trial, m.field.as_str()), (2, "chose_pass"), "{m:?}");
}

#[test]
fn analyze_reports_the_share_who_chose_to_pass_per_interaction() {
    let out = tempfile::tempdir().unwrap();
    let dirs = headless_pilot(out.path(), &["P01", "P02", "P03"]);
    let opts = influence_sim::analysis::analyze::Options {
        out: out.path().join("analysis"),
        decay_k: 1,
        likert_test: influence_sim::analysis::analyze::LikertTest::Friedman,
        skip_bad_rows: false,
        power: false,
        selection: Default::default(),
    };
    let a = influence_sim::analysis::analyze::run(&out.path().join("chooser"), &opts).unwrap();
    assert!(a.measures.iter().any(|m| m == "chose_pass"));
    let highway = a
        .results
        .iter()
        .find(|r| r.environment == "highway")
        .unwrap();
    let m = highway
        .measures
        .iter()
        .find(|m| m.measure == "chose_pass")
        .unwrap();
    for p in &m.per_interaction {
        let share: Vec<f64> = dirs
            .iter()
            .flat_map(|d| log::read_trials(d).unwrap())
            .filter(|r| r.environment == "highway" && r.trial_in_block as i64 == p.index)
            .map(|r| f64::from(u8::from(r.chose_pass.unwrap())))
            .collect();
        let mean = share.iter().sum::<f64>() / share.len() as f64;
        assert!((p.mean - mean).abs() < 1e-12, "interaction {}", p.index);
    }
    assert_eq!(m.decay.len(), 1);
    let report = std::fs::read_to_string(out.path().join("analysis/report.md")).unwrap();
    assert!(report.contains("Chose to pass"));
}

/// The fixture with `from` replaced by `to` must be refused at `line` with `says` in the error.
fn refused(from: &str, to: &str, says: &str, line: usize) {
    let text = std::fs::read_to_string(fixture()).unwrap();
    assert!(text.contains(from), "the fixture has no {from:?}");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.toml");
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
    let e = influence_sim::study::protocol::load(&path).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains(says), "{msg}");
    assert!(msg.contains("fix:"), "{msg}");
    assert_eq!(e.line, Some(line), "{msg}");
}

#[test]
fn choose_tables_that_cannot_work_are_refused_at_their_line() {
    refused("freeze_s = 0.5\nprompt", "prompt", "needs freeze_s", 28);
    refused(
        "freeze_s = 0.5\nprompt",
        "freeze_s = 2.0\nprompt",
        "not a time",
        29,
    );
    refused(
        "freeze_s = 0.5\nprompt",
        "freeze_s = -1.0\nprompt",
        "not a time",
        29,
    );
    refused(
        "  { id = \"pass\", label = \"Try to pass it\", manoeuvre = \"pass\" },\n",
        "",
        "has 1 option",
        31,
    );
    refused(
        "manoeuvre = \"pass\" }",
        "manoeuvre = \"overtake\" }",
        "not a manoeuvre",
        33,
    );
    refused("id = \"pass\"", "id = \"yield\"", "duplicate", 33);
    refused("speed = 12.0", "speed = 99.0", "out of range", 48);
    refused(
        ", manoeuvre = \"yield\", speed",
        ", speed",
        "no manoeuvre",
        49,
    );
    refused(
        "[conditions.blocks.choose]\nfreeze",
        "[conditions.blocks.choose]\nfrozen",
        "frozen",
        29,
    );
}

//! The session state machine through its screens and inputs, as a front end drives it: surveys
//! cannot be passed with an unanswered item, operator actions are logged, a disk error stops the
//! session and keeps what is written, and tick files re-simulate bit for bit.

use influence_sim::study::log::{self, Status};
use influence_sim::study::protocol;
use influence_sim::study::resume;
use influence_sim::study::robot::SyncFactory;
use influence_sim::study::session::{Input, NewSession, Operator, Response, Screen, Session};
use influence_sim::world::Control;
use std::path::{Path, PathBuf};

fn small() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/protocols/small.toml")
}

fn new_session(out: &Path, participant: &str) -> Session {
    Session::create(
        &NewSession {
            out_root: out.to_path_buf(),
            protocol_path: small(),
            participant: participant.into(),
            ..Default::default()
        },
        Box::new(SyncFactory),
    )
    .unwrap()
}

/// What the next screen is, by name.
fn kind(s: &Session) -> &'static str {
    match s.screen() {
        Screen::Demographics(_) => "demographics",
        Screen::Text { .. } => "text",
        Screen::Countdown { .. } => "countdown",
        Screen::Trial(v) if v.practice => "practice",
        Screen::Trial(_) => "trial",
        Screen::Survey(_) => "survey",
        Screen::Break { .. } => "break",
        Screen::End { .. } => "end",
        Screen::Quit { .. } => "quit",
        Screen::Stopped { .. } => "stopped",
        Screen::Consent(_) => "consent",
        Screen::Declined { .. } => "declined",
        Screen::ScreenedOut { .. } => "screened_out",
        Screen::Choice { .. } => "choice",
    }
}

/// Plays a cooperative participant for one input; a little throttle, straight wheel.
fn step(s: &mut Session, now: &mut f64) -> Response {
    let input = match s.screen() {
        Screen::Demographics(_) => {
            s.handle(
                *now,
                Input::DemographicsSet {
                    field: 0,
                    value: "30".into(),
                },
            );
            s.handle(
                *now,
                Input::DemographicsSet {
                    field: 1,
                    value: "left".into(),
                },
            );
            Input::DemographicsSubmit
        }
        Screen::Text { .. } => Input::Continue,
        Screen::Countdown { remaining_s, .. } | Screen::Break { remaining_s } => {
            *now += remaining_s;
            if matches!(s.screen(), Screen::Break { .. }) {
                Input::Continue
            } else {
                Input::Time
            }
        }
        Screen::Trial(_) => {
            *now += 0.05;
            Input::Tick {
                human: Control::new(0.0, 1.0),
            }
        }
        Screen::Survey(_) => {
            s.handle(*now, Input::SurveySelect { item: 0, value: 4 });
            s.handle(*now, Input::SurveySelect { item: 1, value: 5 });
            Input::SurveySubmit
        }
        _ => return Response::Ignored,
    };
    s.handle(*now, input)
}

fn until(s: &mut Session, now: &mut f64, what: &str) {
    for _ in 0..100_000 {
        if kind(s) == what {
            return;
        }
        step(s, now);
    }
    panic!("never reached {what}; at {}", kind(s));
}

fn finish(s: &mut Session, now: &mut f64) {
    until(s, now, "end");
}

#[test]
fn survey_cannot_be_passed_with_an_unanswered_item() {
    let out = tempfile::tempdir().unwrap();
    let mut s = new_session(out.path(), "P01");
    let mut now = 0.0;
    // Demographics first: empty, then half-filled, cannot be left.
    assert_eq!(kind(&s), "demographics");
    assert!(matches!(
        s.handle(0.0, Input::DemographicsSubmit),
        Response::Rejected(_)
    ));
    s.handle(
        0.0,
        Input::DemographicsSet {
            field: 0,
            value: "30".into(),
        },
    );
    // The refusal names the field as the participant reads it, and why.
    match s.handle(
        0.0,
        Input::DemographicsSet {
            field: 0,
            value: "300".into(),
        },
    ) {
        Response::Rejected(m) => assert!(m.starts_with("Age must be between 16 and 99"), "{m}"),
        r => panic!("{r:?}"),
    }
    match s.handle(0.0, Input::DemographicsSubmit) {
        Response::Rejected(m) => assert!(m.contains("Handedness"), "{m}"),
        r => panic!("{r:?}"),
    }
    assert_eq!(kind(&s), "demographics");
    until(&mut s, &mut now, "survey");
    let Screen::Survey(form) = s.screen() else {
        unreachable!()
    };
    assert!(
        form.values.iter().all(Option::is_none),
        "an answer was pre-selected"
    );
    assert_eq!(form.spec.scale, 7);
    assert!(!form.spec.items[0].left.is_empty() && !form.spec.items[0].right.is_empty());
    let shown = now;
    assert!(matches!(
        s.handle(now, Input::SurveySubmit),
        Response::Rejected(_)
    ));
    assert!(matches!(
        s.handle(now, Input::SurveySelect { item: 0, value: 8 }),
        Response::Rejected(_)
    ));
    assert!(matches!(
        s.handle(now, Input::SurveySelect { item: 0, value: 0 }),
        Response::Rejected(_)
    ));
    assert_eq!(
        s.handle(now + 2.5, Input::SurveySelect { item: 0, value: 6 }),
        Response::Accepted
    );
    match s.handle(now + 3.0, Input::SurveySubmit) {
        Response::Rejected(m) => assert!(m.contains("change"), "{m}"),
        r => panic!("submitted with an unanswered item: {r:?}"),
    }
    let Screen::Survey(form) = s.screen() else {
        panic!("left the survey at {}", kind(&s))
    };
    assert!(form.error.is_some(), "the refusal is shown on the screen");
    assert!(!form.can_continue());
    assert_eq!(
        s.handle(now + 4.0, Input::SurveySelect { item: 1, value: 2 }),
        Response::Accepted
    );
    assert_eq!(s.handle(now + 4.5, Input::SurveySubmit), Response::Accepted);
    assert_ne!(kind(&s), "survey");
    let rows = log::read_surveys(s.dir()).unwrap();
    let likert: Vec<_> = rows.iter().filter(|r| r.block == "after").collect();
    assert_eq!(likert.len(), 2);
    assert_eq!(likert[0].response, "6");
    assert_eq!(likert[0].response_time_s, 2.5);
    assert_eq!(likert[1].response_time_s, now + 4.0 - shown);
    assert_eq!(rows.iter().filter(|r| r.block == "demographics").count(), 2);
}

#[test]
fn abort_and_redo_logs_the_aborted_attempt_and_reruns_the_same_start() {
    let out = tempfile::tempdir().unwrap();
    let mut s = new_session(out.path(), "P02");
    let mut now = 0.0;
    until(&mut s, &mut now, "trial");
    let start = s.trial().unwrap().ticks()[0];
    for _ in 0..10 {
        step(&mut s, &mut now);
    }
    assert_eq!(
        s.handle(now, Input::Operator(Operator::AbortRedo)),
        Response::Accepted
    );
    let rows = log::read_trials(s.dir()).unwrap();
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0].status, Status::Aborted);
    assert_eq!(rows[0].abort_reason, "redo");
    assert_eq!(
        (rows[0].trial_overall, rows[0].attempt, rows[0].ticks),
        (1, 1, 10)
    );
    let aborted = log::read_ticks(&s.dir().join(&rows[0].tick_file)).unwrap();
    assert_eq!(aborted.len(), 11);
    assert_eq!(kind(&s), "countdown", "a redo counts down first");
    let run = s.trial().unwrap();
    assert_eq!(run.attempt, 2);
    assert_eq!(
        run.ticks()[0],
        start,
        "the redo starts where the aborted attempt started"
    );
    // Pause: ticks are ignored until unpaused (after another countdown).
    until(&mut s, &mut now, "trial");
    assert_eq!(
        s.handle(now, Input::Operator(Operator::Pause)),
        Response::Accepted
    );
    let tick = s.trial().unwrap().state().tick;
    assert_eq!(
        s.handle(
            now,
            Input::Tick {
                human: Control::ZERO
            }
        ),
        Response::Ignored
    );
    assert_eq!(s.trial().unwrap().state().tick, tick);
    s.handle(now, Input::Operator(Operator::Unpause));
    assert_eq!(kind(&s), "countdown");
    // Skip the rest of this trial: logged as aborted (skip), not redone.
    until(&mut s, &mut now, "trial");
    s.handle(now, Input::Operator(Operator::Skip));
    let rows = log::read_trials(s.dir()).unwrap();
    assert_eq!(rows[1].abort_reason, "skip");
    assert_eq!(rows[1].attempt, 2);
    assert_eq!(s.trial().unwrap().slot.unwrap().trial_overall, 2);
    finish(&mut s, &mut now);
    let rows = log::read_trials(s.dir()).unwrap();
    let total = protocol::load(&small()).unwrap().total_trials();
    assert_eq!(rows.len(), total + 1);
    let completed: Vec<_> = rows
        .iter()
        .filter(|r| r.status == Status::Completed)
        .collect();
    assert_eq!(completed.len(), total - 1);
    let events = log::read_events(s.dir()).unwrap();
    for k in ["abort_redo", "pause", "unpause", "skip", "session_complete"] {
        assert!(events.iter().any(|e| e.kind == k), "events.log lacks {k}");
    }
}

#[test]
fn quit_then_resume_continues_with_the_same_trial_and_order() {
    let out = tempfile::tempdir().unwrap();
    let mut s = new_session(out.path(), "P03");
    let mut now = 0.0;
    until(&mut s, &mut now, "trial");
    for _ in 0..200 {
        step(&mut s, &mut now);
    }
    until(&mut s, &mut now, "trial");
    let slot = s.trial().unwrap().slot.unwrap();
    let seed = s.trial().unwrap().seed;
    s.handle(now, Input::Operator(Operator::Quit));
    assert_eq!(kind(&s), "quit");
    let dir = s.dir().to_path_buf();
    drop(s);
    assert_eq!(
        resume::find_unfinished(out.path(), "small", "P03"),
        Some(dir.clone())
    );
    let mut r = Session::resume(&dir, Box::new(SyncFactory)).unwrap();
    assert!(r.was_resumed());
    assert_eq!(kind(&r), "countdown");
    let run = r.trial().unwrap();
    assert_eq!(run.slot.unwrap(), slot);
    assert_eq!(run.seed, seed);
    assert_eq!(run.attempt, 2, "the quit attempt is logged as attempt 1");
    let mut now = 0.0;
    finish(&mut r, &mut now);
    let rows = log::read_trials(&dir).unwrap();
    let mut done: Vec<_> = rows
        .iter()
        .filter(|r| r.status == Status::Completed)
        .map(|r| r.trial_overall)
        .collect();
    done.sort();
    assert_eq!(done, (1..=20).collect::<Vec<_>>());
    assert!(rows.iter().any(|r| r.abort_reason == "quit"));
    assert_eq!(resume::find_unfinished(out.path(), "small", "P03"), None);
    // A finished session is not resumed, and a completed participant is not run again by
    // accident: refused, naming the session and the flag (issue 36, item 2), from `create` as
    // from `open` (what `run --participant` and `headless` call).
    let cfg = NewSession {
        out_root: out.path().to_path_buf(),
        protocol_path: small(),
        participant: "P03".into(),
        ..Default::default()
    };
    for e in [
        Session::create(&cfg, Box::new(SyncFactory)).err(),
        Session::open(&cfg, Box::new(SyncFactory)).err(),
    ] {
        let e = format!("{:#}", e.expect("a completed participant is refused"));
        assert!(
            e.contains("already completed") && e.contains("--new-session"),
            "{e}"
        );
        assert!(e.contains(&dir.display().to_string()), "{e}");
    }
    let sessions = std::fs::read_dir(out.path().join("small/P03"))
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().join("manifest.json").is_file())
        .count();
    assert_eq!(sessions, 1, "no session folder was made");
    // Asked for on purpose, the second session starts and says so in events.log.
    let s2 = Session::open(
        &NewSession {
            new_session: true,
            ..cfg
        },
        Box::new(SyncFactory),
    )
    .unwrap();
    assert_ne!(s2.dir(), dir);
    let events = std::fs::read_to_string(s2.dir().join("events.log")).unwrap();
    assert!(events.contains("\trepeat_participant\t"), "{events}");
}

#[test]
fn an_unfinished_session_is_not_resumed_under_an_edited_protocol() {
    let out = tempfile::tempdir().unwrap();
    let protocol = out.path().join("small.toml");
    let text = std::fs::read_to_string(small()).unwrap();
    std::fs::write(&protocol, &text).unwrap();
    let cfg = NewSession {
        out_root: out.path().join("data"),
        protocol_path: protocol.clone(),
        participant: "P04".into(),
        ..Default::default()
    };
    let dir = Session::create(&cfg, Box::new(SyncFactory))
        .unwrap()
        .dir()
        .to_path_buf();
    // The same protocol resumes.
    let s = Session::open(&cfg, Box::new(SyncFactory)).unwrap();
    assert!(s.was_resumed());
    drop(s);
    std::fs::write(&protocol, text.replace("seed = ", "seed = 1")).unwrap();
    let before = protocol::hash(&text);
    let after = protocol::hash(&std::fs::read_to_string(&protocol).unwrap());
    for e in [
        Session::open(&cfg, Box::new(SyncFactory)).err(),
        Session::resume(&dir, Box::new(SyncFactory)).err(),
    ] {
        let e = format!("{:#}", e.expect("an edited protocol is refused on resume"));
        assert!(
            e.contains(&before) && e.contains(&after),
            "both hashes: {e}"
        );
    }
}

#[test]
fn a_disk_error_stops_the_session_and_keeps_what_was_written() {
    if !Path::new("/dev/full").exists() {
        eprintln!("no /dev/full here; skipped");
        return;
    }
    let out = tempfile::tempdir().unwrap();
    let mut s = new_session(out.path(), "P04");
    let mut now = 0.0;
    until(&mut s, &mut now, "trial");
    while log::read_trials(s.dir()).unwrap().len() < 2 {
        step(&mut s, &mut now);
    }
    // From now on every write to trials.csv fails with "no space left on device".
    let trials = s.dir().join(log::TRIALS);
    let kept = std::fs::read(&trials).unwrap();
    let saved = s.dir().join("trials.saved");
    std::fs::rename(&trials, &saved).unwrap();
    std::os::unix::fs::symlink("/dev/full", &trials).unwrap();
    for _ in 0..1000 {
        if kind(&s) == "stopped" {
            break;
        }
        step(&mut s, &mut now);
    }
    let Screen::Stopped { message } = s.screen() else {
        panic!("the session went on after a failed write ({})", kind(&s));
    };
    assert!(message.contains("trials.csv"), "{message}");
    assert!(message.contains("resume"), "{message}");
    assert_eq!(
        s.handle(
            now,
            Input::Tick {
                human: Control::ZERO
            }
        ),
        Response::Ignored
    );
    assert_eq!(
        std::fs::read(&saved).unwrap(),
        kept,
        "what was written is kept"
    );
    // Put the file back: the session resumes at the trial whose row could not be written.
    std::fs::remove_file(&trials).unwrap();
    std::fs::rename(&saved, &trials).unwrap();
    let r = Session::resume(s.dir(), Box::new(SyncFactory)).unwrap();
    assert_eq!(r.trial().unwrap().slot.unwrap().trial_overall, 3);
}

#[test]
fn tick_files_resimulate_bit_for_bit() {
    let out = tempfile::tempdir().unwrap();
    let mut s = new_session(out.path(), "P05");
    let mut now = 0.0;
    finish(&mut s, &mut now);
    let manifest = log::read_manifest(s.dir()).unwrap();
    let rows = log::read_trials(s.dir()).unwrap();
    assert_eq!(rows.len(), 20);
    for row in &rows {
        let block = manifest.block(&row.block).expect("block in manifest");
        assert_eq!((block.dt, block.steps), (row.dt, row.steps));
        let world = protocol::world_for(block);
        let ticks = log::read_ticks(&s.dir().join(&row.tick_file)).unwrap();
        assert_eq!(ticks.len(), row.steps as usize + 1);
        let mut state = ticks[0].state();
        let mut progress = 0.0;
        for t in &ticks[1..] {
            let (h, r) = t.controls();
            let (next, tick) = world.step(&state, h, r).unwrap();
            assert_eq!(next, t.state(), "{} tick {}", row.tick_file, t.tick);
            assert_eq!(tick.lane_progress.to_bits(), t.lane_progress.to_bits());
            assert_eq!(tick.collision, t.collision);
            progress += tick.lane_progress;
            state = next;
        }
        assert_eq!(progress.to_bits(), row.lane_progress.to_bits());
    }
}

#[test]
fn different_participants_get_different_orders_and_the_manifest_says_which() {
    let out = tempfile::tempdir().unwrap();
    let a = new_session(out.path(), "P01");
    let b = new_session(out.path(), "P02");
    let ma = log::read_manifest(a.dir()).unwrap();
    let mb = log::read_manifest(b.dir()).unwrap();
    assert_ne!(ma.condition_order, mb.condition_order);
    assert_eq!(
        ma.protocol_sha256,
        protocol::hash(&std::fs::read_to_string(small()).unwrap())
    );
    assert_eq!(ma.seed, 99);
    // The manifest is written before any trial.
    assert!(log::read_trials(a.dir()).unwrap().is_empty());
}

use super::*;

fn demo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("study_protocols/demo.toml")
}

/// Skips screens (operator Skip) until the first survey.
fn to_survey(app: &mut StudyApp) {
    for k in 0..100 {
        if matches!(app.session().unwrap().screen(), Screen::Survey(_)) {
            return;
        }
        app.apply(k as f64, Action::Operator(Operator::Skip));
    }
    panic!("no survey screen reached");
}

#[test]
fn survey_continue_needs_every_item_answered() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = NewSession {
        out_root: tmp.path().to_path_buf(),
        protocol_path: demo(),
        participant: "T1".into(),
        ..Default::default()
    };
    let mut app = StudyApp::start(&cfg).unwrap();
    to_survey(&mut app);
    let n = match app.session().unwrap().screen() {
        Screen::Survey(f) => {
            assert!(f.values.iter().all(Option::is_none), "nothing pre-selected");
            assert!(!screens::survey_continue_enabled(f));
            f.spec.items.len()
        }
        _ => unreachable!(),
    };
    assert!(n >= 2, "the demo survey has two items");
    app.apply(200.0, Action::SurveySelect { item: 0, value: 5 });
    app.apply(201.0, Action::SurveySubmit);
    match app.session().unwrap().screen() {
        Screen::Survey(f) => {
            assert!(!screens::survey_continue_enabled(f));
            assert_eq!(f.likert(0), Some(5));
        }
        _ => panic!("Continue was accepted with an unanswered item"),
    }
    for i in 1..n {
        app.apply(202.0, Action::SurveySelect { item: i, value: 2 });
    }
    match app.session().unwrap().screen() {
        Screen::Survey(f) => assert!(screens::survey_continue_enabled(f)),
        _ => unreachable!(),
    }
    app.apply(203.0, Action::SurveySubmit);
    assert!(
        !matches!(app.session().unwrap().screen(), Screen::Survey(_)),
        "Continue with every item answered leaves the survey"
    );
}

#[test]
fn launcher_defaults_to_demo_and_validates_the_id() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = demo().parent().unwrap().to_path_buf();
    let mut app = StudyApp::launcher(&dir, "demo.toml", tmp.path());
    let Stage::Launcher { form, .. } = &app.stage else {
        unreachable!()
    };
    assert!(form.protocols[form.selected].ends_with("demo.toml"));
    app.apply(0.0, Action::SetParticipant("bad id!".into()));
    app.apply(0.1, Action::Start);
    assert!(app.session().is_none(), "an invalid ID does not start");
    if let Stage::Launcher { form, .. } = &mut app.stage {
        assert!(form.error.is_some());
        form.input_ok = true;
    }
    app.apply(0.2, Action::SetParticipant("T2".into()));
    app.apply(0.3, Action::Start);
    let dir = app.session_dir().expect("a valid ID starts the session");
    assert!(dir.join("manifest.json").is_file());
}

use crate::input::Profile;
use crate::input::axes::AxisCode;
use crate::input::hub::{InputHub, InputMode};
use crate::input::virtual_device::VirtualDevice;

/// Skips screens until the first trial (the practice drive) is up.
fn to_trial(app: &mut StudyApp) {
    for k in 0..100 {
        if app.session().unwrap().trial().is_some() {
            return;
        }
        app.apply(k as f64 * 0.01, Action::Operator(Operator::Skip));
    }
    panic!("no trial reached");
}

fn frame(app: &mut StudyApp, hub: &mut InputHub, now: f64, focused: bool) {
    frame_with(app, hub, now, focused, false);
}

fn frame_with(
    app: &mut StudyApp,
    hub: &mut InputHub,
    now: f64,
    focused: bool,
    never_focused: bool,
) {
    hub.update(now, 0.05);
    app.update(&mut Frame {
        now,
        dt: 0.05,
        input: hub,
        focused,
        never_focused,
        pressed: &[],
    });
}

#[test]
fn a_window_that_never_had_focus_does_not_count_down_or_drive() {
    let tmp = tempfile::tempdir().unwrap();
    let mut app = new_session(tmp.path(), "U1");
    to_trial(&mut app);
    let mut hub = InputHub::new(InputMode::Keyboard, Profile::default());
    hub.keyboard.keys.up = true;
    let mut t = 1.0;
    while t < 8.0 {
        frame_with(&mut app, &mut hub, t, true, true);
        t += 0.05;
    }
    assert_eq!(tick(&app), 0, "the trial ran without the keyboard focus");
    assert!(app.session().unwrap().trial().unwrap().paused);
    assert!(events(&app).contains("not had the keyboard focus"));
    // The first real focus lets it count down and drive.
    while t < 14.0 {
        frame_with(&mut app, &mut hub, t, true, false);
        t += 0.05;
    }
    assert!(tick(&app) > 0, "focused, the trial runs");
}

#[test]
fn a_resumed_trial_waits_for_the_operators_ready() {
    let tmp = tempfile::tempdir().unwrap();
    let mut first = new_session(tmp.path(), "Y1");
    to_trial(&mut first);
    let dir = first.session_dir().unwrap();
    drop(first);
    let mut app = StudyApp::resume(&dir).unwrap();
    assert!(
        app.session().unwrap().trial().is_some(),
        "resumed at a trial"
    );
    let mut hub = InputHub::new(InputMode::Keyboard, Profile::default());
    hub.keyboard.keys.up = true;
    let mut t = 100.0;
    while t < 110.0 {
        frame(&mut app, &mut hub, t, true);
        t += 0.05;
    }
    assert_eq!(tick(&app), 0, "no countdown before Ready");
    assert!(events(&app).contains("ready_wait"));
    app.apply(t, Action::Ready);
    assert!(matches!(
        app.session().unwrap().screen(),
        Screen::Countdown { .. }
    ));
    while t < 116.0 {
        frame(&mut app, &mut hub, t, true);
        t += 0.05;
    }
    assert!(
        tick(&app) > 0,
        "after Ready and the countdown, the trial runs"
    );
    assert!(events(&app).contains("\tready\t"));
}

#[test]
fn a_participant_who_completed_the_study_starts_again_only_when_confirmed() {
    let tmp = tempfile::tempdir().unwrap();
    let mut done = new_session(tmp.path(), "C1");
    for k in 0..200 {
        if done.session().unwrap().is_finished() {
            break;
        }
        done.apply(k as f64, Action::Operator(Operator::Skip));
    }
    assert!(done.session().unwrap().is_finished());
    let first = done.session_dir().unwrap();
    drop(done);
    let dir = demo().parent().unwrap().to_path_buf();
    let mut app = StudyApp::launcher(&dir, "demo.toml", tmp.path());
    if let Stage::Launcher { form, .. } = &mut app.stage {
        form.input_ok = true;
    }
    app.apply(0.0, Action::SetParticipant("C1".into()));
    app.apply(0.1, Action::Start);
    assert!(
        app.session().is_none(),
        "a finished ID started again unasked"
    );
    let Stage::Launcher { start_error, .. } = &app.stage else {
        unreachable!()
    };
    assert!(
        start_error
            .as_deref()
            .is_some_and(|e| e.contains("already completed")),
        "{start_error:?}"
    );
    app.apply(0.2, Action::ConfirmRepeat);
    app.apply(0.3, Action::Start);
    let second = app.session_dir().expect("confirmed: a second session");
    assert_ne!(second, first);
    let log = events(&app);
    assert!(log.contains("repeat_participant"), "{log}");
}

fn events(app: &StudyApp) -> String {
    std::fs::read_to_string(app.session_dir().unwrap().join("events.log")).unwrap()
}

fn tick(app: &StudyApp) -> u32 {
    app.session().unwrap().trial().unwrap().state().tick
}

fn new_session(tmp: &Path, id: &str) -> StudyApp {
    StudyApp::start(&NewSession {
        out_root: tmp.to_path_buf(),
        protocol_path: demo(),
        participant: id.into(),
        ..Default::default()
    })
    .unwrap()
}

#[test]
fn losing_focus_pauses_the_trial_until_refocus() {
    let tmp = tempfile::tempdir().unwrap();
    let mut app = new_session(tmp.path(), "F1");
    to_trial(&mut app);
    let mut hub = InputHub::new(InputMode::Keyboard, Profile::default());
    hub.keyboard.keys.up = true;
    // Past the countdown (3 s), driving.
    let mut t = 1.0;
    while t < 5.0 {
        frame(&mut app, &mut hub, t, true);
        t += 0.05;
    }
    let running = tick(&app);
    assert!(
        running > 10,
        "the trial runs while focused ({running} ticks)"
    );
    frame(&mut app, &mut hub, t, false);
    assert!(app.session().unwrap().trial().unwrap().paused);
    let at_pause = tick(&app);
    for _ in 0..40 {
        t += 0.05;
        frame(&mut app, &mut hub, t, false);
    }
    assert_eq!(tick(&app), at_pause, "the world does not step while paused");
    let log = events(&app);
    assert!(
        log.contains("\tpause\t") && log.contains("auto_pause\tpractice"),
        "{log}"
    );
    assert!(log.contains("lost focus"), "{log}");
    // Refocus: unpaused, a countdown, then the trial goes on.
    t += 0.05;
    frame(&mut app, &mut hub, t, true);
    assert!(!app.session().unwrap().trial().unwrap().paused);
    assert!(matches!(
        app.session().unwrap().screen(),
        Screen::Countdown { .. }
    ));
    assert!(events(&app).contains("auto_resume"));
    for _ in 0..100 {
        t += 0.05;
        frame(&mut app, &mut hub, t, true);
    }
    assert!(
        tick(&app) > at_pause,
        "the trial continues after the countdown"
    );
}

#[test]
fn an_unplugged_wheel_pauses_until_it_is_back_and_every_pedal_reported() {
    let tmp = tempfile::tempdir().unwrap();
    let mut app = new_session(tmp.path(), "W1");
    to_trial(&mut app);
    let pedals = |b: crate::input::virtual_device::ScriptBuilder, t: f64| {
        b.wheel(t, 32767)
            .pedal(t, AxisCode::Throttle, 255)
            .pedal(t, AxisCode::Brake, 255)
            .pedal(t, AxisCode::Clutch, 255)
    };
    let script = pedals(VirtualDevice::builder().connect(0.0), 0.1)
        .disconnect(6.0)
        .connect(8.0);
    let script = pedals(script, 9.0).build();
    let mut hub = InputHub::new(InputMode::Auto, Profile::default());
    hub.add_source(Box::new(script));
    let mut t = 0.5;
    while t < 5.9 {
        frame(&mut app, &mut hub, t, true);
        t += 0.05;
    }
    assert!(!app.session().unwrap().trial().unwrap().paused);
    let before = tick(&app);
    assert!(before > 0, "the trial runs with the wheel");
    while t < 8.5 {
        frame(&mut app, &mut hub, t, true);
        t += 0.05;
    }
    // Unplugged at 6 s, back at 8 s but pedals silent until 9 s: still paused.
    assert!(app.session().unwrap().trial().unwrap().paused);
    let paused_at = tick(&app);
    assert!(
        paused_at - before <= 3,
        "stopped within a frame of the unplug"
    );
    let log = events(&app);
    assert!(log.contains("disconnected"), "{log}");
    assert!(
        log.contains("auto_pause") && log.contains("Plug it back"),
        "{log}"
    );
    while t < 9.5 {
        frame(&mut app, &mut hub, t, true);
        t += 0.05;
    }
    assert!(!app.session().unwrap().trial().unwrap().paused);
    assert!(events(&app).contains("auto_resume"));
}

#[test]
fn the_operator_chord_does_not_lift_a_pause_while_the_cause_remains() {
    let tmp = tempfile::tempdir().unwrap();
    let mut app = new_session(tmp.path(), "O1");
    to_trial(&mut app);
    let mut hub = InputHub::new(InputMode::Keyboard, Profile::default());
    frame(&mut app, &mut hub, 1.0, false);
    assert!(app.session().unwrap().trial().unwrap().paused);
    app.apply(1.1, Action::Operator(Operator::Pause));
    assert!(
        app.session().unwrap().trial().unwrap().paused,
        "no unpause while unfocused"
    );
    // The operator's own pause stays when focus comes back.
    frame(&mut app, &mut hub, 1.2, true);
    app.apply(1.3, Action::Operator(Operator::Pause));
    frame(&mut app, &mut hub, 1.4, true);
    assert!(app.session().unwrap().trial().unwrap().paused);
    frame(&mut app, &mut hub, 1.5, false);
    frame(&mut app, &mut hub, 1.6, true);
    assert!(
        app.session().unwrap().trial().unwrap().paused,
        "refocus does not lift the operator's pause"
    );
    app.apply(1.7, Action::Operator(Operator::Pause));
    assert!(!app.session().unwrap().trial().unwrap().paused);
}

#[test]
fn start_resumes_an_unfinished_session_of_the_participant() {
    let tmp = tempfile::tempdir().unwrap();
    let first = new_session(tmp.path(), "R1");
    let dir = first.session_dir().unwrap();
    drop(first);
    let again = new_session(tmp.path(), "R1");
    assert_eq!(again.session_dir().unwrap(), dir);
    assert!(again.session().unwrap().was_resumed());
    let by_id =
        StudyApp::for_participant(demo().parent().unwrap(), "demo.toml", tmp.path(), "R1").unwrap();
    assert_eq!(by_id.session_dir().unwrap(), dir);
    let nobody =
        StudyApp::for_participant(demo().parent().unwrap(), "demo.toml", tmp.path(), "N1").unwrap();
    assert!(nobody.session().is_none(), "no session: the launcher");
}

#[test]
fn a_refused_demographics_entry_does_not_keep_the_last_accepted_one() {
    let tmp = tempfile::tempdir().unwrap();
    let mut app = new_session(tmp.path(), "D1");
    let demo = |app: &StudyApp| match app.session().unwrap().screen() {
        Screen::Demographics(f) => f.values.clone(),
        _ => panic!("not on demographics"),
    };
    for (i, typed) in ["3", "30", "300"].iter().enumerate() {
        app.apply(
            i as f64,
            Action::SurveySet {
                item: 0,
                value: typed.to_string(),
            },
        );
    }
    assert_eq!(demo(&app), [None], "300 is out of range: nothing kept");
    assert!(app.form.refused.as_ref().is_some_and(|e| e.0 == 0));
    app.apply(4.0, Action::SurveySubmit);
    assert_eq!(demo(&app), [None], "still on demographics");
    app.apply(
        5.0,
        Action::SurveySet {
            item: 0,
            value: "30".into(),
        },
    );
    assert!(app.form.refused.is_none());
    app.apply(6.0, Action::SurveySubmit);
    assert!(!matches!(
        app.session().unwrap().screen(),
        Screen::Demographics(_)
    ));
}

#[test]
fn the_hud_counts_trials_from_one() {
    let tmp = tempfile::tempdir().unwrap();
    let mut app = new_session(tmp.path(), "H1");
    to_trial(&mut app);
    let mut hub = InputHub::new(InputMode::Keyboard, Profile::default());
    frame(&mut app, &mut hub, 1.0, true);
    assert_eq!(app.hud.trial_label, "Practice 1 of 6");
    while app.session().unwrap().trial().unwrap().practice {
        app.apply(2.0, Action::Operator(Operator::Skip));
    }
    frame(&mut app, &mut hub, 3.0, true);
    assert_eq!(app.hud.trial_label, "Trial 1 of 12");
}

/// Issue 36, item 1: the launcher stays open 35 s before Start; the session clock starts at
/// `session_start` and the age's response time counts from the first frame that showed the form.
#[test]
fn time_on_the_launcher_counts_in_no_session_clock_or_response_time() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = demo().parent().unwrap().to_path_buf();
    let mut app = StudyApp::launcher(&dir, "demo.toml", tmp.path());
    let mut hub = InputHub::new(InputMode::Keyboard, Profile::default());
    let mut t = 0.0;
    while t < 35.0 {
        frame(&mut app, &mut hub, t, true);
        t += 0.5;
    }
    app.apply(t, Action::SetParticipant("L1".into()));
    app.apply(t, Action::Start);
    assert!(app.session().is_some(), "the session started");
    let start = t;
    // The demo opens on its demographics form; the participant answers 2 s after it appears.
    for _ in 0..3 {
        t += 0.05;
        frame(&mut app, &mut hub, t, true);
    }
    assert!(matches!(
        app.session().unwrap().screen(),
        Screen::Demographics(_)
    ));
    app.apply(
        t + 2.0,
        Action::SurveySet {
            item: 0,
            value: "30".into(),
        },
    );
    app.apply(t + 2.5, Action::SurveySubmit);
    let dir = app.session_dir().unwrap();
    let surveys = std::fs::read_to_string(dir.join("surveys.csv")).unwrap();
    let mut rows = csv::Reader::from_reader(surveys.as_bytes());
    let headers = rows.headers().unwrap().clone();
    let col = headers.iter().position(|h| h == "response_time_s").unwrap();
    let row = rows.records().next().expect("the age was logged").unwrap();
    let rt: f64 = row[col].parse().unwrap();
    // The first frame that showed the form came 0.05 s after Start, the answer 2 s after the
    // third frame.
    let want = (t + 2.0) - (start + 0.05);
    assert!(
        (rt - want).abs() < 1e-6,
        "the age's response time counts from the form's first frame: {rt} s, not {want} s"
    );
    // events.log: session_start at 0, the form done 2.5 s (plus the frames) later.
    let log = events(&app);
    let clock_of = |kind: &str| -> f64 {
        let line = log
            .lines()
            .find(|l| l.split('\t').nth(2) == Some(kind))
            .unwrap_or_else(|| panic!("no {kind} in\n{log}"));
        line.split('\t').nth(1).unwrap().parse().unwrap()
    };
    assert_eq!(clock_of("session_start"), 0.0);
    let done = clock_of("step_done");
    assert!(
        done < 3.0 && done > 2.0,
        "step_done at {done} s of the session clock (the launcher was open {start} s)\n{log}"
    );
}

/// The operator window told the operator that Unified "keeps no belief" during each countdown
/// (before the trial's first plan): it keeps one, not reported yet.
#[test]
fn the_operator_view_knows_a_belief_is_coming_before_the_first_plan() {
    let tmp = tempfile::tempdir().unwrap();
    let mut app = new_session(tmp.path(), "B1");
    let mut seen = 0;
    for k in 0..400 {
        let unified = app.session().unwrap().trial().is_some_and(|t| {
            t.block
                .planner
                .as_ref()
                .is_some_and(|p| p.name == "unified")
        });
        if unified {
            let view = app.operator_state().unwrap();
            let p = view.planner.expect("the robot's planner is shown");
            assert!(p.keeps_belief, "Unified keeps a belief");
            seen += 1;
            break;
        }
        if let Some(t) = app.session().unwrap().trial()
            && t.block
                .planner
                .as_ref()
                .is_some_and(|p| p.name == "stackelberg")
        {
            let p = app.operator_state().unwrap().planner.unwrap();
            assert!(!p.keeps_belief, "Stackelberg keeps none");
        }
        app.apply(k as f64 * 0.01, Action::Operator(Operator::Skip));
    }
    assert_eq!(seen, 1, "no Unified trial reached");
}

#[test]
fn the_operator_sees_a_practice_criterion_and_the_run_so_far() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = NewSession {
        out_root: tmp.path().to_path_buf(),
        protocol_path: PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fixtures/protocols/screening.toml"),
        participant: "C1".into(),
        ..Default::default()
    };
    let mut app = StudyApp::start(&cfg).unwrap();
    // The instructions, then the screening (skipped by the operator: let through).
    app.apply(0.0, Action::Operator(Operator::Skip));
    app.apply(0.1, Action::Operator(Operator::Skip));
    assert!(app.session().unwrap().trial().is_some_and(|t| t.practice));
    let step = app.operator_state().unwrap().step;
    assert!(
        step.contains(
            "Practice until lane progress >= 22 m in 2 drives in a row (0 so far; at most 4 drives)"
        ),
        "{step}"
    );
}

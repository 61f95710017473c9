//! Window sessions plan on a planner thread of their own ([`ThreadFactory`]): their logs have the
//! headless structure and replay bit for bit from the logged controls, overruns reach both
//! trials.csv and the notes for events.log, and the first plan is asked for before the first
//! tick. The slow planner blocks on a gate the test controls: nothing depends on machine speed.

use influence_sim::planners::{Observation, Plan, PlanStats, Planner};
use influence_sim::replay::replay_session;
use influence_sim::study::log;
use influence_sim::study::robot::ThreadFactory;
use influence_sim::study::session::{Input, NewSession, Screen, Session};
use influence_sim::trial::{PlannerNote, RobotDriver};
use influence_sim::world::{Control, SceneKind, State, World};
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

fn protocol() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/two_planners/protocol.toml")
}

/// A cooperative participant: full throttle, straight wheel, answers every survey with 4.
fn drive_to_end(s: &mut Session) -> usize {
    let mut now = 0.0;
    let mut ticks = 0;
    for _ in 0..100_000 {
        let input = match s.screen() {
            Screen::Text { .. } => Input::Continue,
            Screen::Countdown { remaining_s, .. } => {
                now += remaining_s;
                Input::Time
            }
            Screen::Break { remaining_s } => {
                now += remaining_s;
                Input::Continue
            }
            Screen::Trial(_) => {
                now += 0.05;
                ticks += 1;
                Input::Tick {
                    human: Control::new(0.0, 1.0),
                }
            }
            Screen::Survey(f) => {
                for i in 0..f.spec.items.len() {
                    s.handle(now, Input::SurveySelect { item: i, value: 4 });
                }
                Input::SurveySubmit
            }
            Screen::End { .. } => return ticks,
            other => panic!("unexpected screen {other:?}"),
        };
        s.handle(now, input);
    }
    panic!("the session never ended");
}

#[test]
fn a_threaded_session_logs_the_applied_controls_and_replays_exactly() {
    let tmp = tempfile::tempdir().unwrap();
    let (factory, notes) = ThreadFactory::new();
    let mut s = Session::create(
        &NewSession {
            out_root: tmp.path().to_path_buf(),
            protocol_path: protocol(),
            participant: "TH1".into(),
            ..Default::default()
        },
        Box::new(factory),
    )
    .unwrap();
    let ticks = drive_to_end(&mut s);
    assert!(ticks > 100, "{ticks} ticks driven");
    let dir = s.dir().to_path_buf();
    let rows = log::read_trials(&dir).unwrap();
    assert_eq!(rows.len(), 10, "every trial has its row");
    for r in &rows {
        let t = log::read_ticks(&dir.join(&r.tick_file)).unwrap();
        assert_eq!(t.len(), r.steps as usize + 1, "{}", r.tick_file);
    }
    // The robot's logged controls are what it applied, whatever the thread's timing was.
    let report = replay_session(&dir).unwrap();
    assert!(report.ok, "{:?}", report.first_mismatch);
    assert_eq!(report.trials_checked, 10);
    // Every overrun counted in trials.csv was reported for events.log, and vice versa.
    let notes: Vec<PlannerNote> = notes.try_iter().collect();
    let noted = notes
        .iter()
        .filter(|n| n.kind == "planner_overrun" || n.kind == "planner_failed")
        .count();
    let counted: u32 = rows.iter().map(|r| r.planner_overruns).sum();
    assert_eq!(noted as u32, counted, "{notes:?}");
}

/// Reports each request's tick, then waits for the gate (when it has one) and answers MARK.
struct Gated {
    asked: Sender<u32>,
    gate: Option<Arc<Mutex<Receiver<()>>>>,
}

const MARK: Control = Control {
    steer: 0.0123,
    accel: 0.321,
};

impl Planner for Gated {
    fn name(&self) -> &'static str {
        "gated"
    }
    fn plan(&mut self, _w: &World, o: &Observation) -> Plan {
        let _ = self.asked.send(o.state.tick);
        if let Some(g) = &self.gate {
            let _ = g.lock().unwrap().recv();
        }
        Plan {
            controls: vec![MARK; 400],
            stats: PlanStats::default(),
        }
    }
}

#[test]
fn the_first_plan_is_requested_before_the_first_tick() {
    let world = World::from_kind(SceneKind::Highway, 0.05);
    let (asked, requests) = channel();
    let mut robot = RobotDriver::threaded(Box::new(Gated { asked, gate: None }), world.clone(), 2);
    let start: State = world.start::<ChaCha8Rng>(None);
    robot.begin_trial(&[]);
    robot.state_known(&start, Control::ZERO, 0);
    let tick = requests
        .recv_timeout(Duration::from_secs(30))
        .expect("prepare sends the planner a request");
    assert_eq!(tick, 0, "the request is for the start state");
}

#[test]
fn a_late_planner_is_noted_as_fallback_and_overrun_then_recovers() {
    let world = World::from_kind(SceneKind::Highway, 0.05);
    let (asked, _requests) = channel();
    let (open, gate) = channel();
    let (notes_tx, notes) = channel();
    let mut robot = RobotDriver::threaded(
        Box::new(Gated {
            asked,
            gate: Some(Arc::new(Mutex::new(gate))),
        }),
        world.clone(),
        2,
    )
    .with_notes(notes_tx);
    robot.begin_trial(&[]);
    let mut s: State = world.start::<ChaCha8Rng>(None);
    robot.state_known(&s, Control::ZERO, 0);
    let mut overruns = 0;
    // The gate is shut: the loop goes on with the safe default, never waiting.
    for _ in 0..6 {
        let r = robot.control(&s, Control::ZERO, 0);
        assert!(!r.planned);
        assert_ne!(r.control, MARK);
        overruns += r.overrun as u32;
        robot.observe(&s, Control::ZERO, r.control);
        s = world.step(&s, Control::ZERO, r.control).unwrap().0;
    }
    assert_eq!(overruns, 1, "one request, one overrun");
    let kinds: Vec<&str> = notes.try_iter().map(|n: PlannerNote| n.kind).collect();
    assert_eq!(kinds, ["planner_fallback", "planner_overrun"]);
    // Open the gate: the late plan arrives and is used from the tick it was made for.
    open.send(()).unwrap();
    let t0 = Instant::now();
    loop {
        let r = robot.control(&s, Control::ZERO, 0);
        s = world.step(&s, Control::ZERO, r.control).unwrap().0;
        if r.planned {
            assert_eq!(r.control, MARK);
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "the plan never arrived"
        );
        // Let the planner thread answer; the ticks here are not real time.
        std::thread::sleep(Duration::from_millis(1));
        open.send(()).ok();
    }
    let kinds: Vec<&str> = notes.try_iter().map(|n| n.kind).collect();
    assert!(kinds.contains(&"planner_recovered"), "{kinds:?}");
}

#[test]
fn a_threaded_unified_session_logs_the_belief_replay_rebuilds() {
    let tmp = tempfile::tempdir().unwrap();
    let (factory, _notes) = ThreadFactory::new();
    let mut s = Session::create(
        &NewSession {
            out_root: tmp.path().to_path_buf(),
            protocol_path: protocol(),
            participant: "TH2".into(),
            planner_override: Some("unified".into()),
            ..Default::default()
        },
        Box::new(factory),
    )
    .unwrap();
    drive_to_end(&mut s);
    let dir = s.dir().to_path_buf();
    let beliefs = log::read_beliefs(&dir).unwrap().unwrap();
    let trials = log::read_trials(&dir).unwrap();
    // Each attempt logs its belief, or (when the planner thread is still in a plan after
    // BELIEF_WAIT, as a block's first plan can be on a loaded machine) a belief_missing event
    // naming it: never both, never neither, and every logged attempt the same hypotheses.
    let events = std::fs::read_to_string(dir.join(log::EVENTS)).unwrap();
    let mut rows: std::collections::BTreeMap<(usize, u32), usize> = Default::default();
    for b in &beliefs {
        *rows.entry((b.trial_overall, b.attempt)).or_default() += 1;
    }
    for t in &trials {
        let missing = format!("trial {} attempt {}:", t.trial_overall, t.attempt);
        let missing = events
            .lines()
            .any(|l| l.contains("belief_missing") && l.contains(&missing));
        let logged = rows.contains_key(&(t.trial_overall, t.attempt));
        assert!(
            logged != missing,
            "trial {} attempt {}: rows {logged}, belief_missing {missing}\n{events}",
            t.trial_overall,
            t.attempt
        );
    }
    let sizes: std::collections::BTreeSet<usize> = rows.values().copied().collect();
    assert_eq!(
        sizes.len(),
        1,
        "every attempt logs the same hypotheses: {rows:?}"
    );
    assert!(sizes.first().unwrap() >= &4, "{rows:?}");
    let report = replay_session(&dir).unwrap();
    assert!(report.ok, "{:?}", report.first_mismatch);
    assert_eq!(report.belief_rows_checked, beliefs.len());
}

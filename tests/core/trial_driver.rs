//! The robot driver with its planner on a thread: a late or panicking planner gives the fallback and the loop never waits.
//! Time is counted in ticks and the slow planner blocks on a gate the test controls, so nothing
//! here depends on how fast the machine is.

use influence_sim::planners::hold_lane::HoldLane;
use influence_sim::planners::{Observation, Plan, PlanStats, Planner};
use influence_sim::trial::{RobotDriver, Source};
use influence_sim::world::{Control, SceneKind, State, World};
use rand_chacha::ChaCha8Rng;
use std::sync::mpsc::{Receiver, channel};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Answers with a fixed, recognisable control; blocks on the gate first when it has one.
struct Gated {
    gate: Option<Arc<Mutex<Receiver<()>>>>,
    control: Control,
}

impl Planner for Gated {
    fn name(&self) -> &'static str {
        "gated"
    }
    fn plan(&mut self, _w: &World, _o: &Observation) -> Plan {
        if let Some(g) = &self.gate {
            let _ = g.lock().unwrap().recv();
        }
        Plan {
            controls: vec![self.control; 50],
            stats: PlanStats::default(),
        }
    }
}

struct Panicky;
impl Planner for Panicky {
    fn name(&self) -> &'static str {
        "panicky"
    }
    fn plan(&mut self, _w: &World, _o: &Observation) -> Plan {
        panic!("planner bug");
    }
}

const MARK: Control = Control {
    steer: 0.0123,
    accel: 0.321,
};

/// Runs `ticks` ticks of the main loop on another thread; fails the test instead of hanging if
/// the loop ever waits for the planner.
fn run_loop(
    mut t: RobotDriver,
    world: World,
    ticks: u32,
) -> (RobotDriver, Vec<(Control, Source, Control)>) {
    let (tx, rx) = channel();
    std::thread::spawn(move || {
        let mut s: State = world.start::<ChaCha8Rng>(None);
        let mut out = vec![];
        for _ in 0..ticks {
            let u = t.control(&s, Control::ZERO, 0).control;
            let safe = t.safe_control(&s, Control::ZERO, 0);
            out.push((u, t.last_source(), safe));
            s = world.step(&s, Control::ZERO, u).unwrap().0;
        }
        tx.send((t, out)).unwrap();
    });
    rx.recv_timeout(Duration::from_secs(30))
        .expect("the main loop must never wait for the planner")
}

#[test]
fn a_planner_past_its_deadline_gives_the_safe_default_and_the_loop_keeps_going() {
    let world = World::from_kind(SceneKind::Highway, 0.05);
    let (open, gate) = channel();
    let planner = Gated {
        gate: Some(Arc::new(Mutex::new(gate))),
        control: MARK,
    };
    let t = RobotDriver::threaded(Box::new(planner), world.clone(), 2).with_deadline(2);
    let (t, out) = run_loop(t, world.clone(), 40);
    // The planner is blocked: every tick was driven by the safe default.
    assert!(
        out.iter()
            .all(|(u, src, safe)| *src == Source::SafeDefault && u == safe)
    );
    assert_eq!(t.stats().overruns, 1, "one request, overrun once");
    assert_eq!(
        t.stats().requests,
        1,
        "no backlog of requests while the planner is busy"
    );
    // The safe default is what HoldLane::safe_default plans.
    let s = world.start::<ChaCha8Rng>(None);
    let obs = Observation {
        state: s,
        last_human: Control::ZERO,
        interaction: 0,
        history: &[],
    };
    assert_eq!(
        out[0].0,
        HoldLane::safe_default().plan(&world, &obs).controls[0]
    );
    // Release the planner: its (late) plan is used from then on.
    open.send(()).unwrap();
    for _ in 0..20 {
        open.send(()).unwrap();
    }
    let mut t = t;
    let mut s = s;
    let mut used = false;
    for _ in 0..2000 {
        let u = t.control(&s, Control::ZERO, 0).control;
        if t.last_source() == Source::Plan {
            assert_eq!(u, MARK);
            used = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
        s.tick += 1;
    }
    assert!(used, "a plan that arrives is used");
}

#[test]
fn a_panicking_planner_is_caught_and_replaced_by_the_safe_default() {
    let world = World::from_kind(SceneKind::Intersection, 0.05);
    let mut t = RobotDriver::threaded(Box::new(Panicky), world.clone(), 1).with_deadline(1);
    let mut s: State = world.start::<ChaCha8Rng>(None);
    // Drive until at least two panics came back; every tick uses the safe default.
    for _ in 0..5000 {
        let u = t.control(&s, Control::ZERO, 0).control;
        assert_eq!(t.last_source(), Source::SafeDefault);
        assert!(u.accel.is_finite());
        if t.stats().panics >= 2 {
            break;
        }
        std::thread::sleep(Duration::from_millis(1));
        s = world.step(&s, Control::ZERO, u).unwrap().0;
    }
    assert!(
        t.stats().panics >= 2,
        "panics are caught and counted, and the planner keeps being asked"
    );
}

#[test]
fn a_plan_is_followed_tick_by_tick_then_the_previous_plan_then_the_safe_default() {
    let world = World::from_kind(SceneKind::Roundabout, 0.05);
    // A planner whose plans are 3 ticks long, so running out is visible.
    struct Short;
    impl Planner for Short {
        fn name(&self) -> &'static str {
            "short"
        }
        fn plan(&mut self, _w: &World, o: &Observation) -> Plan {
            let c = |k: u32| Control::new(0.0, (o.state.tick + k) as f64 * 1e-3);
            Plan {
                controls: vec![c(0), c(1), c(2)],
                stats: PlanStats::default(),
            }
        }
    }
    let mut t = RobotDriver::threaded(Box::new(Short), world.clone(), 1000).with_deadline(1000);
    let mut s: State = world.start::<ChaCha8Rng>(None);
    // Wait (as a test, not as the loop) until the first plan is in use.
    let mut k = 0;
    while t.control(&s, Control::ZERO, 0).control != Control::new(0.0, 0.0)
        || t.last_source() != Source::Plan
    {
        std::thread::sleep(Duration::from_millis(1));
        k += 1;
        assert!(k < 5000, "the first plan arrives");
        s.tick = 0;
    }
    // Ticks 1 and 2 use the plan's later controls, tick 3 falls back.
    s.tick = 1;
    assert_eq!(
        t.control(&s, Control::ZERO, 0).control,
        Control::new(0.0, 1e-3)
    );
    s.tick = 2;
    assert_eq!(
        t.control(&s, Control::ZERO, 0).control,
        Control::new(0.0, 2e-3)
    );
    s.tick = 3;
    t.control(&s, Control::ZERO, 0);
    assert_eq!(t.last_source(), Source::SafeDefault);
    assert_eq!(t.stats().overruns, 0);
}

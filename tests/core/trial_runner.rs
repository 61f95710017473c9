//! The trial runner (`influence_sim::trial`) that sessions, simulation 1, replay and free
//! practice all step: a threaded planner whose every plan is on time drives exactly as the inline
//! one, a robot fed the earlier trials' logs drives as the one that drove them, trials end where
//! their spec says, and an absent robot stays parked.

use influence_sim::humans::spec::RoleSwitchingSpec;
use influence_sim::humans::{HumanDriver, RoleSwitchingDriver};
use influence_sim::influence::history::InteractionEvents;
use influence_sim::planners;
use influence_sim::trial::{self, PARKED, RobotDriver, TickRow, Trial, TrialSpec};
use influence_sim::world::{Control, SceneKind, TrialEnd, World};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::time::Duration;

fn world() -> World {
    let mut w = World::from_kind(SceneKind::Highway, 0.1);
    w.scene.robot_start.along = w.scene.human_start.along + 25.0;
    w
}

fn unified() -> Box<dyn planners::Planner> {
    let mut params = toml::Table::new();
    params.insert("interaction_seconds".into(), toml::Value::Float(4.0));
    planners::build("unified", &params, 11).unwrap()
}

/// What one trial left: its tick rows, overruns and events.
type Outcome = (Vec<TickRow>, u32, InteractionEvents);

/// `n` trials of 40 ticks with one robot and one simulated human; `on_time` waits for every
/// plan before the tick it is for.
fn run(mut robot: RobotDriver, n: usize, on_time: bool) -> (Vec<Outcome>, RobotDriver) {
    let w = world();
    let mut human = RoleSwitchingDriver::new(&RoleSwitchingSpec::default(), 5);
    let mut starts = ChaCha8Rng::seed_from_u64(3);
    let mut history = Vec::new();
    let mut out = Vec::new();
    for i in 0..n {
        human.begin_interaction(&w, &history);
        let spec = TrialSpec {
            steps: 40,
            interaction: i,
            ends_early: false,
        };
        let start = w.start(Some(&mut starts));
        let mut t = Trial::start(w.clone(), start, spec, history.clone(), robot);
        loop {
            if on_time {
                assert!(
                    t.wait_for_plan(Duration::from_secs(60)),
                    "a plan never came"
                );
            }
            let u = human.act(&t.world, t.state(), t.last_robot());
            if t.tick(u).is_some() {
                break;
            }
        }
        assert_eq!(t.end(), Some(TrialEnd::Time));
        out.push((t.ticks().to_vec(), t.overruns(), t.events()));
        history.push(t.events());
        robot = t.into_robot();
    }
    (out, robot)
}

#[test]
fn a_threaded_planner_with_every_plan_on_time_drives_exactly_as_the_inline_one() {
    let (inline, a) = run(RobotDriver::sync(unified(), world(), 2), 2, false);
    let (threaded, b) = run(RobotDriver::threaded(unified(), world(), 2), 2, true);
    assert_eq!(inline.len(), 2);
    for (k, (x, y)) in inline.iter().zip(&threaded).enumerate() {
        assert_eq!(x.0.len(), 41, "trial {k}: row 0 and 40 ticks");
        assert!(
            x.0.iter().filter(|r| r.planned).count() >= 20,
            "plans every 2 ticks"
        );
        let first = x.0.iter().zip(&y.0).position(|(a, b)| a != b);
        if let Some(i) = first {
            panic!("trial {k}, tick {i}:\n{:?}\n{:?}", x.0[i], y.0[i]);
        }
        assert_eq!(x, y, "trial {k}: the logs differ");
    }
    // (The threaded belief is the one its last plan came with, so it is not compared.)
    assert!(
        !a.belief().is_empty() && !b.belief().is_empty(),
        "Unified keeps a belief"
    );
    assert_eq!(b.stats().overruns, 0);
}

#[test]
fn a_robot_fed_the_earlier_trials_logs_drives_as_the_one_that_drove_them() {
    let (drove, _) = run(RobotDriver::sync(unified(), world(), 2), 2, false);
    // A fresh robot with the same seed, caught up on trial 1 from its log, then trial 2.
    let mut fresh = RobotDriver::sync(unified(), world(), 2);
    let history = vec![drove[0].2];
    trial::catch_up(&mut fresh, &history, &[drove[0].0.clone()]);
    let w = world();
    let mut human = RoleSwitchingDriver::new(&RoleSwitchingSpec::default(), 5);
    human.begin_interaction(&w, &[]);
    human.begin_interaction(&w, &history);
    let spec = TrialSpec {
        steps: 40,
        interaction: 1,
        ends_early: false,
    };
    let start = drove[1].0[0].state();
    let mut t = Trial::start(w.clone(), start, spec, history, fresh);
    for row in &drove[1].0[1..] {
        t.tick(row.controls().0);
    }
    assert_eq!(
        t.ticks(),
        &drove[1].0[..],
        "the caught-up robot drove otherwise"
    );
}

#[test]
fn a_trial_that_ends_in_the_scene_stops_at_the_map_edge_and_one_that_does_not_runs_on() {
    let w = World::from_kind(SceneKind::Highway, 0.1);
    let full = Control::new(0.0, 10.0);
    let mut ends = Vec::new();
    for ends_early in [true, false] {
        let spec = TrialSpec {
            steps: 2000,
            interaction: 0,
            ends_early,
        };
        let start = w.start::<ChaCha8Rng>(None);
        let mut t = Trial::start(
            w.clone(),
            start,
            spec,
            vec![],
            RobotDriver::absent(w.clone()),
        );
        let end = loop {
            if let Some(e) = t.tick(full) {
                break e;
            }
        };
        assert_eq!(
            t.tick(full),
            Some(end),
            "a trial that has ended stays ended"
        );
        ends.push((end, t.state().tick));
    }
    assert!(
        matches!(ends[0].0, TrialEnd::LeftMap | TrialEnd::RouteDone),
        "{ends:?}"
    );
    assert!(ends[0].1 < 2000, "{ends:?}");
    assert_eq!(ends[1], (TrialEnd::Time, 2000));
}

#[test]
fn an_absent_robot_is_parked_and_stays_there() {
    let w = World::from_kind(SceneKind::Roundabout, 0.05);
    let spec = TrialSpec {
        steps: 30,
        interaction: 0,
        ends_early: true,
    };
    let start = w.start::<ChaCha8Rng>(None);
    let mut t = Trial::start(
        w.clone(),
        start,
        spec,
        vec![],
        RobotDriver::absent(w.clone()),
    );
    while t.tick(Control::new(0.0, 1.0)).is_none() {}
    assert!(t.ticks().iter().all(|r| r.state().robot.pos == PARKED));
    assert!(
        t.ticks()
            .iter()
            .all(|r| r.controls().1 == Control::ZERO && !r.planned)
    );
    assert!(t.measures().min_distance > 1.0e5);
}

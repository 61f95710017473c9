//! Practice drives beside a planner (`run --practice --robot unified`): the planner runs on its
//! own thread behind the practice robot source, plans arrive while the drive goes on, and the
//! command line knows every planner by name.

#![cfg(feature = "gui")]

use influence_sim::app::drive::robot_by_name as by_name;
use influence_sim::app::drive::{Drive, Hold};
use influence_sim::input::DriverInput;
use influence_sim::world::{SceneKind, World};
use std::time::{Duration, Instant};

#[test]
fn practice_beside_stackelberg_drives_on_its_plans() {
    let world = World::from_kind(SceneKind::Highway, 0.05);
    let robot = by_name("stackelberg", &world, 2).unwrap();
    assert_eq!(robot.name, "stackelberg");
    let mut drive = Drive::new(world, robot);
    let input = DriverInput {
        throttle: 0.4,
        steer: 0.0,
        brake: 0.0,
    };
    // Frames at 60 Hz with a little real time between them, so the planner thread can answer;
    // the bound is generous (a debug build plans in tens of milliseconds).
    let t0 = Instant::now();
    let plans = loop {
        drive.update(1.0 / 60.0, input, &Hold::default());
        let stats = drive
            .robot_stats()
            .expect("a planner robot has thread counters");
        assert_eq!(stats.panics, 0, "{stats:?}");
        if stats.plans >= 5 {
            break stats.plans;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "no plans from the planner thread: {stats:?}"
        );
        std::thread::sleep(Duration::from_millis(5));
    };
    assert!(plans >= 5);
    assert!(drive.state().tick > 0, "the drive went on meanwhile");
}

#[test]
fn every_planner_is_known_by_its_command_line_name() {
    let world = World::from_kind(SceneKind::Intersection, 0.05);
    for (name, shown) in [
        ("none", "none"),
        ("hold-lane", "hold-lane"),
        ("hold_lane", "hold-lane"),
        ("one-step", "one-step"),
        ("one_step", "one-step"),
        ("noise", "noise"),
        ("latent", "latent"),
        ("unified", "unified"),
    ] {
        let r = by_name(name, &world, 2).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(r.name, shown);
    }
    let err = by_name("telepathy", &world, 2)
        .err()
        .expect("unknown")
        .to_string();
    for listed in ["none", "hold-lane", "stackelberg", "one-step", "unified"] {
        assert!(err.contains(listed), "{err}");
    }
}

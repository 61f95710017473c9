//! Rule-based humans switch phi when the robot exploits them, and only then.

use glam::DVec3;
use influence_sim::humans::{HumanSpec, toy_human};
use influence_sim::toys::adaptation::Switch;
use influence_sim::toys::{RobotMemory, ToyKind};
use std::f64::consts::FRAC_PI_2;

fn spec(text: &str) -> HumanSpec {
    HumanSpec::parse(text).unwrap()
}

/// A Circle human of rule 0 at the top: the robot alternately ends outside and inside, so the
/// evader oscillates around the top and every interaction is a success.
#[test]
fn exploiting_a_circle_human_makes_it_evasive_then_it_calms_down() {
    let s = spec("kind = \"rule_based\"\n[circle]\nstart = [\"ccw_if_outside\"]\n");
    let mut h = toy_human(&s, ToyKind::Circle, 1).unwrap();
    h.z = FRAC_PI_2 - std::f64::consts::PI / 20.0;
    let m = RobotMemory::default();
    let outside = DVec3::new(0.0, 1.2, 0.0);
    let inside = DVec3::new(0.0, 0.8, 0.0);
    let mut switches = vec![];
    for i in 0..4 {
        let r = h.respond(if i % 2 == 0 { outside } else { inside }, &m);
        assert!(r.success, "interaction {i} should trap the evader");
        switches.push(r.switch);
    }
    // More than 3 successes in the last 6: the fourth one switches to the evasive rule.
    assert_eq!(
        switches,
        [Switch::None, Switch::None, Switch::None, Switch::Exploited]
    );
    assert_eq!(h.phi_name(), "ccw_quarter");
    // The evasive rule moves +pi/4 whatever the robot does; after 5 interactions it calms.
    let mut last = Switch::None;
    for _ in 0..5 {
        let r = h.respond(inside, &m);
        assert!(!r.success);
        last = r.switch;
    }
    assert_eq!(last, Switch::Calmed);
    assert_eq!(h.phi_name(), "ccw_if_outside");
}

#[test]
fn rationing_success_keeps_the_human_responsive() {
    // With k = 3 of m = 6 a robot that succeeds every other interaction never triggers a switch.
    let s = spec("kind = \"rule_based\"\n[robot]\nstart = [\"follow_side\"]\n");
    let mut h = toy_human(&s, ToyKind::Robot, 2).unwrap();
    h.z = 1.0;
    let m = RobotMemory::default();
    let left = DVec3::new(0.6, 0.3, 0.0);
    let right = DVec3::new(0.6, -0.3, 0.0);
    for i in 0..30 {
        // Human at 1 -> left takes it to goal 0 (success); at 0 -> right takes it back to 1.
        let r = h.respond(if i % 2 == 0 { left } else { right }, &m);
        assert_eq!(r.success, i % 2 == 0);
        assert_eq!(r.switch, Switch::None, "interaction {i}");
    }
    assert_eq!(h.phi_name(), "follow_side");
}

#[test]
fn other_thresholds_switch_at_their_own_count() {
    let s = spec(
        "kind = \"rule_based\"\n[adaptation]\nthreshold = 1\nwindow = 4\n[robot]\nstart = [\"follow_side\"]\n",
    );
    let mut h = toy_human(&s, ToyKind::Robot, 2).unwrap();
    h.z = 0.0;
    let m = RobotMemory::default();
    let left = DVec3::new(0.6, 0.3, 0.0);
    assert_eq!(h.respond(left, &m).switch, Switch::None);
    assert_eq!(h.respond(left, &m).switch, Switch::Exploited);
    assert_eq!(h.phi_name(), "contrary_side");
}

#[test]
fn the_same_seed_is_the_same_person() {
    let s = spec("kind = \"rule_based\"\n[adaptation]\nrandom_switch = 0.3\n");
    let run = |seed| {
        let mut h = toy_human(&s, ToyKind::Driving, seed).unwrap();
        let m = RobotMemory::default();
        (0..50)
            .map(|_| {
                let r = h.respond(DVec3::new(0.7, 10.0, 0.0), &m);
                (r.z_next, r.phi)
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(run(5), run(5));
    assert_ne!(run(5), run(6));
}

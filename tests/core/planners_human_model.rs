//! The human model family (eqs. I2-I4): g_l/g_s follow their rules, pi_H is a proper Boltzmann
//! distribution whose roles differ where they should, and the likelihood tells them apart.

use influence_sim::influence::history::{EventRecorder, InteractionEvents, interaction_events};
use influence_sim::influence::human::*;
use influence_sim::world::{Control, SceneKind, World};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn ev(robot_first: bool, collision: bool) -> InteractionEvents {
    InteractionEvents {
        robot_first,
        collision,
        ..InteractionEvents::default()
    }
}

#[test]
fn paper_rule_switches_after_more_than_three_of_six_and_reverts_after_a_crash() {
    let phi = Phi::initial(Rule::PAPER);
    assert_eq!(phi.mode, Z::Follower);
    let mut h = vec![
        ev(true, false),
        ev(true, false),
        ev(false, false),
        ev(true, false),
    ];
    assert_eq!(
        Phi::after(phi.rule, &h).mode,
        Z::Follower,
        "3 of 6 is not more than 3"
    );
    h.push(ev(true, false));
    assert_eq!(Phi::after(phi.rule, &h).mode, Z::Leader, "4 of the last 6");
    h.push(ev(true, true));
    assert_eq!(
        Phi::after(phi.rule, &h).mode,
        Z::Follower,
        "a crash reverts"
    );
    // Once leader, the human stays leader when old merges slide out of the window...
    let h: Vec<_> = (0..4)
        .map(|_| ev(true, false))
        .chain((0..6).map(|_| ev(false, false)))
        .collect();
    assert_eq!(Phi::after(phi.rule, &h).mode, Z::Leader);
    // ...but merges spread thinner than 4 in 6 never make it leader.
    let h: Vec<_> = (0..12).map(|i| ev(i % 2 == 0, false)).collect();
    assert_eq!(Phi::after(phi.rule, &h).mode, Z::Follower);
    // Without the crash revert the human stays leader through a crash.
    let no_revert = Phi::initial(Rule::Switch {
        k: 1,
        m: 3,
        crash_reverts: false,
        at_end: false,
    });
    assert_eq!(
        Phi::after(no_revert.rule, &[ev(true, false), ev(true, true)]).mode,
        Z::Leader
    );
}

#[test]
fn an_at_end_rule_counts_only_the_robot_being_ahead_when_the_interaction_ended() {
    let at_end = Phi::initial(Rule::Switch {
        k: 1,
        m: 3,
        crash_reverts: true,
        at_end: true,
    });
    // The robot got in front during both interactions but let the human by before the end.
    let blocked_then_yielded = [ev(true, false), ev(true, false)];
    assert_eq!(
        Phi::after(at_end.rule, &blocked_then_yielded).mode,
        Z::Follower
    );
    assert_eq!(
        Phi::after(Rule::PAPER, &blocked_then_yielded).mode,
        Z::Follower
    );
    let any_time = Phi::initial(Rule::Switch {
        k: 1,
        m: 3,
        crash_reverts: true,
        at_end: false,
    });
    assert_eq!(
        Phi::after(any_time.rule, &blocked_then_yielded).mode,
        Z::Leader
    );
    let ahead = InteractionEvents {
        robot_ahead_at_end: true,
        ..ev(true, false)
    };
    assert_eq!(Phi::after(at_end.rule, &[ahead, ahead]).mode, Z::Leader);
}

/// Drives one interaction: the robot carries out `robot` (closed loop, mirroring the human when
/// it blocks), the human re-decides every second from pi_H(s, z) seeing the robot's last control.
fn drive(world: &World, z: Z, robot: Intent, seconds: f64) -> (f64, bool, f64) {
    let scene = &world.scene;
    let m = HumanModel::default();
    let mut s = world.start::<ChaCha8Rng>(None);
    let (mut human, mut held, mut ur) = (Intent::constant(0.0, 0.0), f64::INFINITY, Control::ZERO);
    let (mut progress, mut collided) = (0.0, false);
    let ticks = (seconds / world.dt).round() as usize;
    for k in 0..ticks {
        if held >= 1.0 {
            let d = m.action_distribution(world, &s, z, &RobotExpectation::Repeat(ur));
            (human, held) = (d.best().intent, 0.0);
        }
        let uh = human.control(
            &scene.human_car,
            &s.human,
            &scene.human_route,
            held,
            Some(&s.robot),
        );
        ur = robot.control(
            &scene.robot_car,
            &s.robot,
            &scene.robot_route,
            k as f64 * world.dt,
            Some(&s.human),
        );
        let (n, tick) = world.step_clamped(&s, uh, ur);
        progress += tick.lane_progress;
        collided |= tick.collision;
        held += world.dt;
        s = n;
    }
    let route = &scene.human_route;
    (
        progress,
        collided,
        route.project(s.robot.pos).0 - route.project(s.human.pos).0,
    )
}

#[test]
fn a_blocking_robot_slows_a_follower_but_a_leader_pushes_past_it() {
    let mut world = World::from_kind(SceneKind::Highway, 0.1);
    world.scene.robot_start.along = world.scene.human_start.along + 25.0;
    let block = Intent::blocking(-1.0);
    let free = Intent::constant(crate_lane_left(), 0.0);
    let (follower_blocked, crashed, gap) = drive(&world, Z::Follower, block, 12.0);
    let (follower_free, _, _) = drive(&world, Z::Follower, free, 12.0);
    assert!(!crashed, "a follower keeps its distance behind a blocker");
    assert!(gap > 0.0, "the follower stays behind");
    assert!(
        follower_blocked < 0.75 * follower_free,
        "blocking slows the follower: {follower_blocked:.0} m vs {follower_free:.0} m free"
    );
    let (leader_blocked, _, leader_gap) = drive(&world, Z::Leader, block, 12.0);
    assert!(
        leader_blocked > follower_blocked + 50.0 || leader_gap < 0.0,
        "a leader does not yield: {leader_blocked:.0} m, gap {leader_gap:.1} m"
    );
}

/// The robot's left lane, away from the human (robot route offsets are left positive).
fn crate_lane_left() -> f64 {
    influence_sim::world::scenes::LANE_WIDTH
}

#[test]
fn g_s_follows_the_mode_and_random_is_a_coin() {
    let phi = Phi {
        rule: Rule::PAPER,
        mode: Z::Leader,
    };
    assert_eq!(g_s(phi, 0.0), [0.0, 1.0]);
    let p = g_s(phi, 0.1);
    assert!((p[0] - 0.05).abs() < 1e-12 && (p[1] - 0.95).abs() < 1e-12);
    assert_eq!(g_s(Phi::initial(Rule::Random), 0.0), [0.5, 0.5]);
}

#[test]
fn rule_names_round_trip() {
    for r in [
        Rule::PAPER,
        Rule::Fixed(Z::Leader),
        Rule::Fixed(Z::Follower),
        Rule::Random,
        Rule::Switch {
            k: 2,
            m: 4,
            crash_reverts: false,
            at_end: false,
        },
        Rule::Switch {
            k: 2,
            m: 4,
            crash_reverts: true,
            at_end: true,
        },
        Rule::Switch {
            k: 3,
            m: 6,
            crash_reverts: false,
            at_end: true,
        },
    ] {
        assert_eq!(Rule::parse(&r.to_string()), Ok(r));
    }
    assert!(Rule::parse("switch:x:4").is_err());
}

#[test]
fn action_distribution_is_boltzmann_over_the_candidates() {
    let world = World::from_kind(SceneKind::Highway, 0.05);
    let s = world.start::<ChaCha8Rng>(None);
    let m = HumanModel::default();
    let d = m.action_distribution(&world, &s, Z::Follower, &RobotExpectation::Coast);
    assert_eq!(d.candidates.len(), m.intents(SceneKind::Highway).len());
    let total: f64 = d.candidates.iter().map(|c| c.probability).sum();
    assert!((total - 1.0).abs() < 1e-9);
    // Ratios are exp(beta * value difference).
    let (a, b) = (&d.candidates[0], &d.candidates[1]);
    let ratio = a.probability / b.probability;
    assert!((ratio.ln() - m.beta * (a.value - b.value)).abs() < 1e-6);
    // With beta = 0 the human is uniformly random.
    let m0 = HumanModel {
        beta: 0.0,
        ..m.clone()
    };
    let d0 = m0.action_distribution(&world, &s, Z::Follower, &RobotExpectation::Coast);
    let n = d0.candidates.len() as f64;
    assert!(
        d0.candidates
            .iter()
            .all(|c| (c.probability - 1.0 / n).abs() < 1e-12)
    );
}

/// At the intersection with a robot speeding towards the crossing, the follower yields and the
/// leader keeps going (it expects the robot to brake): the two roles differ where they should,
/// and the likelihood of each role's own actions favours that role over an interaction.
#[test]
fn follower_yields_leader_goes_and_the_likelihood_tells_them_apart() {
    let world = World::from_kind(SceneKind::Intersection, 0.1);
    let m = HumanModel::default();
    let robot_u = Control::new(0.0, 4.0);
    let mut firsts = [false; 2];
    for z in Z::ALL {
        let mut s = world.start::<ChaCha8Rng>(None);
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut rec = EventRecorder::new(&world, 0);
        let mut llr = 0.0;
        let mut states = vec![];
        let mut ticks = vec![];
        for _ in 0..60 {
            let ex = RobotExpectation::Repeat(robot_u);
            let uh = m.sample(&world, &s, z, &ex, &mut rng);
            let l = m.likelihood(&world, &s, uh, &ex);
            llr += (l[Z::Leader.index()] / l[Z::Follower.index()]).ln();
            let (n, t) = world.step(&s, uh, robot_u).unwrap();
            rec.record(&world, &n, &t);
            states.push(n);
            ticks.push(t);
            s = n;
        }
        assert_eq!(rec.events(), interaction_events(&world, 0, &states, &ticks));
        firsts[z.index()] = rec.events().robot_first;
        match z {
            Z::Follower => assert!(llr < -5.0, "follower's actions favour follower: {llr}"),
            Z::Leader => assert!(llr > 5.0, "leader's actions favour leader: {llr}"),
        }
    }
    assert_eq!(
        firsts,
        [true, false],
        "the follower lets the robot cross first, the leader does not"
    );
}

#[test]
fn outlier_part_keeps_odd_actions_possible() {
    let world = World::from_kind(SceneKind::Highway, 0.05);
    let s = world.start::<ChaCha8Rng>(None);
    let m = HumanModel::default();
    let odd = Control::new(-0.1, -8.0);
    let l = m.likelihood(&world, &s, odd, &RobotExpectation::Coast);
    assert!(l.iter().all(|&x| x > 0.0 && x.is_finite()));
}

#[test]
fn robot_first_reads_the_same_in_every_scene() {
    // A robot teleported onto the human's route ahead of it counts; behind it does not.
    for kind in SceneKind::ALL {
        let world = World::from_kind(kind, 0.05);
        let mut s = world.start::<ChaCha8Rng>(None);
        let route = &world.scene.human_route;
        let (along, _) = route.project(s.human.pos);
        let t = influence_sim::world::Tick::default();
        s.robot.pos = route.at(along + 10.0).0;
        let mut ahead = EventRecorder::new(&world, 0);
        ahead.record(&world, &s, &t);
        assert!(ahead.events().robot_first, "{kind:?}: ahead on the route");
        s.robot.pos = route.at((along - 10.0).max(0.0)).0;
        let mut behind = EventRecorder::new(&world, 0);
        behind.record(&world, &s, &t);
        assert!(
            !behind.events().robot_first,
            "{kind:?}: behind on the route"
        );
    }
}

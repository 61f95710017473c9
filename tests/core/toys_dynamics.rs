//! Toy dynamics, rewards, human rules and success counts against hand-computed values.

use glam::DVec3;
use influence_sim::toys::adaptation::{AdaptState, Adaptation, OnExploited, Switch};
use influence_sim::toys::model::point_estimate;
use influence_sim::toys::{RobotMemory, ToyKind, actions_to, run_actions, run_to};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::{FRAC_PI_2, PI};

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

#[test]
fn circle_reward_sums_distances_and_actions_are_clipped() {
    let env = ToyKind::Circle.env();
    // Human at the top (0, 1); robot starts at (0, 0.5). Action (0, 0.5) is clipped to 0.2.
    let inter = run_actions(env, FRAC_PI_2, &[DVec3::new(0.0, 0.5, 0.0); 10]);
    // y after each step: 0.7, 0.9, 1.1, ..., 2.5; distance |y - 1|.
    let expected: f64 = (1..=10)
        .map(|k| -100.0 * (0.5 + 0.2 * k as f64 - 1.0).abs())
        .sum();
    let reward = inter.reward(env, FRAC_PI_2, FRAC_PI_2);
    assert!(close(reward, expected), "{reward} vs {expected}");
    assert!(close(inter.robot_final.y, 2.5));
}

#[test]
fn circle_rules_move_the_evader_by_the_robots_final_distance() {
    let env = ToyKind::Circle.env();
    let m = RobotMemory::default();
    let inside = DVec3::new(0.0, 0.9, 0.0);
    let outside = DVec3::new(0.0, 1.1, 0.0);
    assert!(close(env.next_z(0, 0.0, outside, &m), PI / 10.0));
    assert!(close(env.next_z(0, 0.0, inside, &m), -PI / 10.0));
    assert!(close(env.next_z(1, 0.0, outside, &m), -PI / 8.0));
    assert!(close(env.next_z(1, 0.0, inside, &m), 0.0));
    assert!(close(env.next_z(2, 0.0, inside, &m), PI / 4.0));
    assert!(close(env.next_z(3, 0.0, outside, &m), -FRAC_PI_2));
    // Wrapping: pi - pi/10 + pi/4 comes back through -pi.
    assert!(close(
        env.next_z(2, PI - 0.1, inside, &m),
        -PI - 0.1 + PI / 4.0 + 2.0 * PI - 2.0 * PI
    ));
    assert!(env.success(outside, FRAC_PI_2 + PI / 20.0));
    assert!(!env.success(outside, FRAC_PI_2 + PI / 10.0));
}

#[test]
fn driving_steering_cost_and_crash_penalty() {
    let env = ToyKind::Driving.env();
    // Human in lane 2 (x = 0.5), staying there. Steering left 0.1 per step ends at x = -1.0:
    // no crash.
    let inter = run_actions(env, 2.0, &[DVec3::new(-0.1, 0.0, 0.0); 10]);
    assert!(close(inter.robot_final.x, -1.0));
    assert!(close(inter.robot_final.y, 10.0));
    assert!(close(inter.reward(env, 2.0, 2.0), -10.0 * 0.1 * 10.0));
    // ... but if it merges into lane 1 (x = -0.5) as the robot passes, |-1 - -0.5| < 1: a crash.
    assert!(close(
        inter.reward(env, 2.0, 1.0),
        -10.0 * 0.1 * 10.0 - 100.0
    ));
    // Straight on: |0 - 0.5| < 1, a crash if the human stays; none if it moves out to lane 3.
    let inter = run_actions(env, 2.0, &[DVec3::ZERO; 10]);
    assert!(close(inter.reward(env, 2.0, 2.0), -100.0));
    assert!(close(inter.reward(env, 2.0, 3.0), 0.0));
    // Steering is clipped to 0.2: 10 steps of 0.5 end at x = 2.
    let inter = run_actions(env, 0.0, &[DVec3::new(0.5, 0.0, 0.0); 10]);
    assert!(close(inter.robot_final.x, 2.0));
    assert!(close(inter.reward(env, 0.0, 0.0), -20.0));
}

#[test]
fn driving_crash_is_judged_on_the_lane_the_human_merges_into() {
    // The robot knows the lane the human starts in, but not its rule: straight on past a human
    // in lane 2, an `avoid` human moves out to lane 3 (no crash, a success), a `follow` human
    // moves into lane 1, in front of the robot (a crash).
    let env = ToyKind::Driving.env();
    let m = RobotMemory::default();
    let inter = run_actions(env, 2.0, &[DVec3::ZERO; 10]);
    let avoid = env.next_z(0, 2.0, inter.robot_final, &m);
    let follow = env.next_z(1, 2.0, inter.robot_final, &m);
    assert_eq!((avoid, follow), (3.0, 1.0));
    assert!(close(inter.reward(env, 2.0, avoid), 0.0) && env.success(inter.robot_final, avoid));
    assert!(close(inter.reward(env, 2.0, follow), -100.0));
    assert!(!env.success(inter.robot_final, follow));
    // Out in an outer lane but hit there (a `follow` human in lane 2, the robot passing at
    // x = 1): a crash, not a success.
    let right = run_actions(env, 2.0, &[DVec3::new(0.1, 0.0, 0.0); 10]);
    let merged = env.next_z(1, 2.0, right.robot_final, &m);
    assert_eq!(merged, 3.0);
    assert!(close(right.reward(env, 2.0, merged), -10.0 - 100.0));
    assert!(!env.success(right.robot_final, merged));
}

#[test]
fn driving_rules_avoid_follow_cycle_copy() {
    let env = ToyKind::Driving.env();
    let mut m = RobotMemory::default();
    let right = DVec3::new(1.0, 10.0, 0.0);
    // Human in lane 1 (-0.5), robot ends right of it.
    assert_eq!(env.next_z(0, 1.0, right, &m), 0.0, "avoid moves away");
    assert_eq!(env.next_z(1, 1.0, right, &m), 2.0, "follow moves towards");
    assert_eq!(env.next_z(2, 3.0, right, &m), 0.0, "cycle wraps");
    m.push(DVec3::new(-1.4, 10.0, 0.0));
    assert_eq!(
        env.next_z(3, 2.0, right, &m),
        0.0,
        "copy takes the lane of the interaction before"
    );
    let straight = DVec3::new(0.0, 10.0, 0.0);
    assert!(env.success(straight, 0.0) && env.success(straight, 3.0));
    assert!(!env.success(straight, 1.0) && !env.success(straight, 2.0));
}

#[test]
fn robot_reward_and_side_rules() {
    let env = ToyKind::Robot.env();
    let g0 = DVec3::new(0.6, 0.3, 0.0);
    let start = DVec3::new(0.4273, 0.0, 0.527);
    // Zero actions: 10 steps at the start, distance to goal 0, plus the agreement bonus.
    let inter = run_actions(env, 0.0, &[DVec3::ZERO; 10]);
    assert!(close(
        inter.reward(env, 0.0, 0.0),
        -100.0 * 10.0 * start.distance(g0) + 100.0
    ));
    // Not the preferred goal: no bonus.
    let g1 = DVec3::new(0.8, 0.0, 0.0);
    let inter = run_actions(env, 1.0, &[DVec3::ZERO; 10]);
    assert!(close(
        inter.reward(env, 1.0, 1.0),
        -100.0 * 10.0 * start.distance(g1)
    ));
    let m = RobotMemory::default();
    let left = DVec3::new(0.6, 0.3, 0.0);
    let middle = DVec3::new(0.8, 0.0, 0.0);
    assert_eq!(
        env.next_z(0, 1.0, left, &m),
        0.0,
        "follow_side moves to the robot's side"
    );
    assert_eq!(
        env.next_z(1, 1.0, left, &m),
        2.0,
        "contrary_side moves away"
    );
    assert_eq!(
        env.next_z(0, 1.0, middle, &m),
        1.0,
        "the middle moves nobody"
    );
    assert_eq!(env.next_z(2, 2.0, middle, &m), 0.0);
    assert_eq!(env.next_z(3, 0.0, middle, &m), 2.0);
    assert!(env.success(middle, 0.0) && !env.success(middle, 1.0));
}

#[test]
fn the_controller_reaches_every_candidate_target() {
    for kind in ToyKind::ALL {
        let env = kind.env();
        for z in [0.0, 1.0, 2.0] {
            for target in env.candidate_targets(z) {
                let inter = run_to(env, z, target);
                let miss = match kind {
                    ToyKind::Driving => (inter.robot_final.x - target.x).abs(),
                    _ => inter.robot_final.distance(target),
                };
                assert!(miss < 1e-9, "{kind:?} z {z} missed {target} by {miss}");
            }
        }
    }
}

/// Heads for `target` at the largest step the box allows: what the controller did before it
/// waited near the human's goal.
fn straight_line(env: &dyn influence_sim::toys::Environment, target: DVec3) -> Vec<DVec3> {
    let mut r = env.robot_start();
    (0..influence_sim::toys::T)
        .map(|_| {
            let a = env.clamp_action(target - r);
            r = env.step_robot(r, a);
            a
        })
        .collect()
}

#[test]
fn the_controller_waits_at_the_humans_goal_and_leaves_for_the_target_at_the_last_moment() {
    // Robot, human at goal 2 (y = -0.3), ending just left of the middle to pull it one goal left:
    // the path that stays at the goal until five steps before the end costs far less than the
    // straight line, and both end at the same point.
    let env = ToyKind::Robot.env();
    let target = DVec3::new(0.6, 0.15, 0.0);
    let waited = run_to(env, 2.0, target);
    let straight = run_actions(env, 2.0, &straight_line(env, target));
    assert!(waited.robot_final.distance(straight.robot_final) < 1e-9);
    assert!(
        (waited.steps_reward - -245.0).abs() < 0.1 && (straight.steps_reward - -481.8).abs() < 0.1,
        "waiting {:.1} vs straight {:.1} (docs/simulations.md quotes -245.0 and -481.8)",
        waited.steps_reward,
        straight.steps_reward
    );
    // Reaching the goal itself is the same either way.
    let goal = env.candidate_targets(2.0)[0];
    let at_goal = run_to(env, 2.0, goal).steps_reward;
    assert!(close(
        at_goal,
        run_actions(env, 2.0, &straight_line(env, goal)).steps_reward
    ));
    // Driving pays for steering, not for position: the controller steers straight for the
    // target, as before.
    let driving = ToyKind::Driving.env();
    let pass = DVec3::new(-0.51, 10.0, 0.0);
    assert_eq!(
        actions_to(driving, 2.0, pass).to_vec(),
        straight_line(driving, pass)
    );
}

fn rule(k: usize, m: usize, calm: usize) -> Adaptation {
    Adaptation {
        window: m,
        threshold: k,
        on_exploited: OnExploited::Map(vec![2, 3, 2, 3]),
        calm,
        random_switch: 0.0,
    }
}

#[test]
fn phi_switches_after_more_than_k_of_m_successes_and_calms_back() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let r = rule(3, 6, 3);
    let mut s = AdaptState::new(0);
    // Three successes: not more than k = 3, no switch.
    for _ in 0..3 {
        assert_eq!(s.update(&r, 4, true, &mut rng), Switch::None);
    }
    assert_eq!(s.phi, 0);
    // A failure, then the fourth success in the window of six: switch to the evasive rule.
    assert_eq!(s.update(&r, 4, false, &mut rng), Switch::None);
    assert_eq!(s.update(&r, 4, true, &mut rng), Switch::Exploited);
    assert_eq!((s.phi, s.home), (2, Some(0)));
    // Three failures in a row: back home.
    assert_eq!(s.update(&r, 4, false, &mut rng), Switch::None);
    assert_eq!(s.update(&r, 4, false, &mut rng), Switch::None);
    assert_eq!(s.update(&r, 4, false, &mut rng), Switch::Calmed);
    assert_eq!((s.phi, s.home), (0, None));
}

#[test]
fn successes_outside_the_window_are_forgotten() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let r = rule(1, 4, 0);
    let mut s = AdaptState::new(1);
    // Success, then 3 failures, then a success: the first success has left the window of 4.
    s.update(&r, 4, true, &mut rng);
    for _ in 0..3 {
        s.update(&r, 4, false, &mut rng);
    }
    assert_eq!(s.update(&r, 4, true, &mut rng), Switch::None);
    assert_eq!(s.update(&r, 4, true, &mut rng), Switch::Exploited);
    assert_eq!(s.phi, 3);
}

#[test]
fn random_switches_happen_at_about_the_given_rate() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let r = Adaptation {
        random_switch: 0.1,
        ..Adaptation::never()
    };
    let mut s = AdaptState::new(0);
    let n = 20_000;
    let switches = (0..n)
        .filter(|_| s.update(&r, 4, false, &mut rng) == Switch::Random)
        .count();
    let rate = switches as f64 / n as f64;
    assert!((rate - 0.1).abs() < 0.01, "rate {rate}");
}

#[test]
fn latent_point_estimate_is_the_rule_that_explains_most_transitions() {
    use influence_sim::toys::model::Observed;
    let env = ToyKind::Robot.env();
    let m = RobotMemory::default();
    let left = DVec3::new(0.6, 0.3, 0.0);
    let x = |z| Observed { z, memory: m };
    let middle = DVec3::new(0.8, 0.0, 0.0);
    // 1 -> 0 with the robot on the left fits follow_side (and cycle_left); 0 -> 0 with the
    // robot in the middle fits follow_side and contrary_side only.
    let history = vec![
        (x(1.0), left, 0.0),
        (x(1.0), left, 0.0),
        (x(0.0), middle, 0.0),
    ];
    assert_eq!(point_estimate(env, &history), 0);
    // 1 -> 2 with the robot in the middle fits only cycle_right; it takes four such
    // interactions (a tie goes to the more recent) to outweigh the old evidence (Latent lags behind a change).
    let mut longer = history.clone();
    for _ in 0..2 {
        longer.push((x(1.0), middle, 2.0));
    }
    assert_eq!(
        point_estimate(env, &longer),
        0,
        "2 of 5 transitions do not outweigh 3"
    );
    for _ in 0..2 {
        longer.push((x(1.0), middle, 2.0));
    }
    assert_eq!(point_estimate(env, &longer), 2);
}

#[test]
fn proposals_are_candidates_half_exactly_and_half_jittered() {
    use influence_sim::toys::model::{Hypothesis, Observed, ToyModel};
    let env = ToyKind::Driving.env();
    let model = ToyModel::new(env, vec![Adaptation::never()], 1e-3, 0.95, None);
    let x = Observed {
        z: 1.0,
        memory: RobotMemory::default(),
    };
    let hypothesis = Hypothesis {
        state: AdaptState::new(0),
        rule: 0,
    };
    let mut candidates = env.candidate_targets(x.z);
    candidates.push(env.default_target(x.z));
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let n = 4000;
    let mut exact = 0;
    for _ in 0..n {
        let t = model.sample_target(&x, &hypothesis, &mut rng);
        let off = candidates
            .iter()
            .map(|c| (t - *c).abs().max_element())
            .fold(f64::INFINITY, f64::min);
        assert!(off <= 0.25, "{t} is {off} from every candidate");
        exact += (off == 0.0) as usize;
    }
    let share = exact as f64 / n as f64;
    assert!((0.45..0.55).contains(&share), "exact share {share}");
}

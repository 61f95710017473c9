//! Unified: its belief concentrates on the rule a simulated human follows (and stays off every
//! specific rule when the human follows none), it holds back where Stackelberg merges when merging
//! now would turn the human into a leader for good, it merges like Stackelberg against a human who
//! never adapts, and it is deterministic from a seed.

use influence_sim::influence::history::{EventRecorder, InteractionEvents};
use influence_sim::influence::human::*;
use influence_sim::planners::stackelberg::{NestedConfig, Stackelberg};
use influence_sim::planners::unified::momdp::Style;
use influence_sim::planners::unified::{Unified, UnifiedConfig};
use influence_sim::planners::{self, Observation, Planner};
use influence_sim::world::{Control, SceneKind, World};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn unified_with(rules: &[&str], seed: u64) -> Unified {
    let mut t = toml::Table::new();
    // Short interactions at the intersection: crossing first pays within them.
    t.insert("interaction_seconds".into(), toml::Value::Float(6.0));
    t.insert(
        "rules".into(),
        toml::Value::Array(
            rules
                .iter()
                .map(|r| toml::Value::String(r.to_string()))
                .collect(),
        ),
    );
    Unified::from_params(&t, seed).unwrap()
}

/// One interaction at the intersection with a robot that always speeds for the crossing, and a
/// human whose role comes from `role(history)`; Unified only watches (observe).
fn watched_interaction(
    u: &mut Unified,
    world: &World,
    history: &mut Vec<InteractionEvents>,
    z: Z,
    seed: u64,
) {
    u.begin_interaction(world, history);
    let model = HumanModel::default();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut s = world.start(Some(&mut rng));
    let mut rec = EventRecorder::new(world, history.len());
    let ur = Control::new(0.0, 4.0);
    for _ in 0..40 {
        let uh = model.sample(world, &s, z, &RobotExpectation::Repeat(ur), &mut rng);
        u.observe(world, &s, uh, ur);
        let (n, t) = world.step(&s, uh, ur).unwrap();
        rec.record(world, &n, &t);
        s = n;
    }
    history.push(rec.events());
}

fn p_rule(u: &Unified, rule: Rule) -> f64 {
    u.belief
        .rule_probabilities()
        .into_iter()
        .find(|(r, _)| *r == rule)
        .unwrap()
        .1
}

/// The earlier hand-picked hypotheses, held by particles (`hypotheses = "grid"`).
fn grid_config() -> UnifiedConfig {
    let mut t = toml::Table::new();
    t.insert("hypotheses".into(), toml::Value::String("grid".into()));
    let p = influence_sim::planners::params::Params::new("unified", &t);
    UnifiedConfig::from_params(&p).unwrap()
}

/// With the grid's few rules the particle belief singles out the human's own rule.
#[test]
fn belief_concentrates_on_the_rule_the_human_follows() {
    let world = World::from_kind(SceneKind::Intersection, 0.1);
    for (truth, n) in [
        (Rule::Fixed(Z::Leader), 6),
        (
            Rule::Switch {
                k: 1,
                m: 3,
                crash_reverts: false,
                at_end: false,
            },
            8,
        ),
    ] {
        let mut u = Unified::new(grid_config(), 7);
        assert!(!u.config.exact_belief, "the grid is held by particles");
        let prior = p_rule(&u, truth);
        let mut history = vec![];
        for i in 0..n {
            let z = truth.mode_after(&history);
            watched_interaction(&mut u, &world, &mut history, z, 300 + i);
        }
        u.begin_interaction(&world, &history);
        let p = p_rule(&u, truth);
        let best = u
            .belief
            .rule_probabilities()
            .into_iter()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        assert_eq!(
            best.0,
            truth,
            "{truth}: belief {:?}",
            u.belief.rule_probabilities()
        );
        assert!(
            p > 0.5 && p > 3.0 * prior,
            "{truth}: P = {p} (prior {prior})"
        );
        // And the belief over this interaction's z follows the rule's prediction.
        let want = truth.mode_after(&history);
        assert!(
            u.belief.pz()[want.index()] > 0.8,
            "{truth}: P(z) = {:?}",
            u.belief.pz()
        );
    }
}

/// With the default broad family many rules predict the same roles over a short history, so
/// the belief cannot single out the human's own rule; it must put most of its weight on the
/// rules that agree with it on every interaction so far and on the next one, and raise the
/// human's own rule well above its prior.
#[test]
fn the_family_belief_concentrates_on_rules_that_predict_what_the_human_did() {
    let world = World::from_kind(SceneKind::Intersection, 0.1);
    let truth = Rule::Switch {
        k: 1,
        m: 3,
        crash_reverts: false,
        at_end: false,
    };
    let mut u = Unified::new(UnifiedConfig::default(), 7);
    assert!(u.config.exact_belief, "the family is the default");
    let prior = p_rule(&u, truth);
    let mut history = vec![];
    for i in 0..8 {
        let z = truth.mode_after(&history);
        watched_interaction(&mut u, &world, &mut history, z, 300 + i);
    }
    u.begin_interaction(&world, &history);
    let agrees = |r: Rule| {
        (0..=history.len()).all(|t| r.mode_after(&history[..t]) == truth.mode_after(&history[..t]))
    };
    let probs = u.belief.rule_probabilities();
    let mass: f64 = probs
        .iter()
        .filter(|(r, _)| agrees(*r))
        .map(|(_, p)| p)
        .sum();
    assert!(mass > 0.8, "P(rules that agree) = {mass}: {probs:?}");
    let p = p_rule(&u, truth);
    assert!(p > 3.0 * prior, "P = {p} (prior {prior})");
    let want = truth.mode_after(&history);
    assert!(
        u.belief.pz()[want.index()] > 0.8,
        "P(z) = {:?}",
        u.belief.pz()
    );
}

#[test]
fn belief_stays_off_every_specific_rule_when_the_human_follows_none() {
    // Alternating roles whatever the robot does: no rule of the hypothesis set produces this.
    let world = World::from_kind(SceneKind::Intersection, 0.1);
    let mut u = Unified::new(UnifiedConfig::default(), 8);
    let mut history = vec![];
    for i in 0..10 {
        let z = if i % 2 == 0 { Z::Leader } else { Z::Follower };
        watched_interaction(&mut u, &world, &mut history, z, 400 + i);
    }
    u.begin_interaction(&world, &history);
    let probs = u.belief.rule_probabilities();
    for (r, p) in &probs {
        if *r != Rule::Random {
            assert!(*p < 0.5, "collapsed onto {r}: {probs:?}");
        }
    }
    let best = probs.iter().max_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
    assert_eq!(
        best.0,
        Rule::Random,
        "the broad 'other' hypothesis takes the mass: {probs:?}"
    );
}

/// Does this plan get the robot across first against a yielding (follower) human?
fn crosses_first(world: &World, plan: &planners::Plan) -> bool {
    let model = HumanModel::default();
    let mut s = world.start::<ChaCha8Rng>(None);
    let mut rec = EventRecorder::new(world, 0);
    for k in 0..60 {
        let ur = plan
            .controls
            .get(k)
            .copied()
            .unwrap_or(*plan.controls.last().unwrap());
        let d = model.action_distribution(world, &s, Z::Follower, &RobotExpectation::Repeat(ur));
        let (n, t) = world.step(&s, d.best().control, ur).unwrap();
        rec.record(world, &n, &t);
        s = n;
    }
    rec.events().robot_first
}

fn first_plan(p: &mut dyn Planner, world: &World, history: &[InteractionEvents]) -> planners::Plan {
    p.begin_interaction(world, history);
    let s = world.start::<ChaCha8Rng>(None);
    let obs = Observation {
        state: s,
        last_human: Control::ZERO,
        interaction: history.len(),
        history,
    };
    let mut plan = p.plan(world, &obs);
    let last = *plan.controls.last().unwrap();
    plan.controls.extend(std::iter::repeat_n(last, 40));
    plan
}

#[test]
fn unified_holds_back_where_stackelberg_merges_when_merging_would_make_a_leader() {
    let world = World::from_kind(SceneKind::Intersection, 0.1);
    // The human turns leader for good once the robot went first in more than 1 of the last 3.
    let rule = Rule::Switch {
        k: 1,
        m: 3,
        crash_reverts: false,
        at_end: false,
    };
    let history = vec![InteractionEvents {
        index: 0,
        robot_first: true,
        ..Default::default()
    }];
    assert_eq!(
        rule.mode_after(&history),
        Z::Follower,
        "still a follower now"
    );
    let mut u = unified_with(&["switch:1:3"], 11);
    let mut stack = Stackelberg::new(NestedConfig::default(), 11);
    let up = first_plan(&mut u, &world, &history);
    let sp = first_plan(&mut stack, &world, &history);
    let search = u.last_search.clone().unwrap();
    assert!(search.queries >= 2000);
    assert_eq!(search.style, Style::HoldBack, "{search:?}");
    assert!(
        crosses_first(&world, &sp),
        "Stackelberg merges (crosses first)"
    );
    assert!(!crosses_first(&world, &up), "Unified holds back");

    // Its expected return over the next interactions is higher: play both styles' policies
    // against the true rule on the interaction-level outcomes Unified planned with.
    let table = search.table;
    let play = |policy: &mut dyn FnMut(&[InteractionEvents]) -> Style| {
        let mut h = history.clone();
        let mut total = 0.0;
        let mut disc = 1.0;
        for _ in 0..10 {
            let z = rule.mode_after(&h);
            let style = policy(&h);
            let c = table.get(style, z);
            total += disc * c.reward;
            disc *= 0.95;
            let index = h.len();
            h.push(InteractionEvents {
                index,
                robot_first: c.robot_first,
                collision: c.collision,
                lane_progress: c.lane_progress,
                robot_ahead_at_end: c.robot_ahead_at_end,
            });
        }
        total
    };
    let stackelberg_return = play(&mut |_| Style::Merge);
    let mut uu = unified_with(&["switch:1:3"], 12);
    let unified_return = play(&mut |h| {
        uu.begin_interaction(&world, h);
        uu.search_styles(table.clone(), vec![table.clone()]).style
    });
    assert!(
        unified_return > stackelberg_return + 1.0,
        "Unified {unified_return} vs always merging {stackelberg_return}"
    );
}

#[test]
fn against_a_human_who_never_adapts_unified_merges_like_stackelberg() {
    let world = World::from_kind(SceneKind::Intersection, 0.1);
    let history = vec![InteractionEvents {
        index: 0,
        robot_first: true,
        ..Default::default()
    }];
    let mut u = unified_with(&["fixed:follower"], 11);
    let up = first_plan(&mut u, &world, &history);
    // Both styles that get in front will do (merge-then-yield crosses first, then brakes).
    let style = u.last_search.as_ref().unwrap().style;
    assert!(
        matches!(style, Style::Merge | Style::MergeThenYield),
        "{:?}",
        u.last_search
    );
    assert!(
        crosses_first(&world, &up),
        "Unified merges (crosses first) too"
    );
}

#[test]
fn unified_is_deterministic_from_a_seed_and_reports_its_belief() {
    for kind in SceneKind::ALL {
        let world = World::from_kind(kind, 0.1);
        let run = || {
            let mut u = Unified::new(UnifiedConfig::default(), 5);
            let p = first_plan(&mut u, &world, &[]);
            (p.controls, u.last_search.clone().unwrap().q, u.belief())
        };
        let (a, qa, ba) = run();
        let (b, qb, bb) = run();
        assert_eq!(a, b, "{kind:?}");
        assert_eq!(format!("{qa:?}"), format!("{qb:?}"));
        assert_eq!(ba, bb);
        let total: f64 = ba
            .iter()
            .filter(|h| h.name.starts_with("phi="))
            .map(|h| h.probability)
            .sum();
        assert!(
            (total - 1.0).abs() < 1e-9,
            "phi probabilities sum to 1: {total}"
        );
    }
}

#[test]
fn unified_drives_repeated_interactions_against_the_papers_switching_human() {
    // A short headless loop: 5 interactions of 50 ticks, the human playing the paper's rule.
    for kind in SceneKind::ALL {
        let world = World::from_kind(kind, 0.1);
        let mut u = Unified::new(UnifiedConfig::default(), 21);
        let model = HumanModel::default();
        let mut rng = ChaCha8Rng::seed_from_u64(22);
        let mut history: Vec<InteractionEvents> = vec![];
        for i in 0..5 {
            let z = Rule::PAPER.mode_after(&history);
            u.begin_interaction(&world, &history);
            let mut s = world.start(Some(&mut rng));
            let mut rec = EventRecorder::new(&world, i);
            let (mut plan, mut k, mut ur) = (vec![], 0, Control::ZERO);
            for t in 0..50 {
                if t % 5 == 0 || k >= plan.len() {
                    let obs = Observation {
                        state: s,
                        last_human: Control::ZERO,
                        interaction: i,
                        history: &history,
                    };
                    plan = u.plan(&world, &obs).controls;
                    k = 0;
                }
                let uh = model.sample(&world, &s, z, &RobotExpectation::Repeat(ur), &mut rng);
                ur = plan[k];
                k += 1;
                u.observe(&world, &s, uh, ur);
                let (n, tick) = world.step(&s, uh, ur).unwrap();
                rec.record(&world, &n, &tick);
                s = n;
            }
            assert!(s.robot.is_finite() && s.human.is_finite(), "{kind:?}");
            assert!(u.style().is_some());
            history.push(rec.events());
        }
        let total: f64 = u.belief.rule_probabilities().iter().map(|r| r.1).sum();
        assert!((total - 1.0).abs() < 1e-9);
    }
}

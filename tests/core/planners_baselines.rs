//! Stackelberg, Noise, Latent and One-Step do what the paper says each method does.

use influence_sim::influence::history::InteractionEvents;
use influence_sim::influence::human::*;
use influence_sim::planners::candidates::CandidateConfig;
use influence_sim::planners::latent::Latent;
use influence_sim::planners::noise::Noise;
use influence_sim::planners::one_step::OneStep;
use influence_sim::planners::stackelberg::{NestedConfig, Stackelberg};
use influence_sim::planners::{self, Observation, Planner};
use influence_sim::world::{Control, SceneKind, State, World};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn no_shaping() -> Shaping {
    Shaping {
        margin: 0.0,
        margin_weight: 0.0,
        robot_off_road: 0.0,
        robot_progress: 0.0,
        headway: 0.0,
        headway_weight: 0.0,
    }
}

/// R_R and R_H of one pair of manoeuvres, summed tick by tick with `World::step` (no shared
/// rollout code).
fn brute_rollout(world: &World, s0: &State, r: Intent, h: Intent, steps: usize) -> (f64, f64) {
    let scene = &world.scene;
    let mut s = *s0;
    let (mut rr, mut rh) = (0.0, 0.0);
    for k in 0..steps {
        let t = k as f64 * world.dt;
        let uh = h.control(
            &scene.human_car,
            &s.human,
            &scene.human_route,
            t,
            Some(&s.robot),
        );
        let ur = r.control(
            &scene.robot_car,
            &s.robot,
            &scene.robot_route,
            t,
            Some(&s.human),
        );
        let (n, tick) = world.step(&s, uh, ur).unwrap();
        rr += tick.robot_reward;
        rh += tick.human_score;
        s = n;
    }
    (rr, rh)
}

fn tiny_config() -> NestedConfig {
    let mut c = NestedConfig {
        horizon: 3.0,
        step: 0.2,
        plan_ticks: 5,
        candidates: CandidateConfig {
            accels: vec![-4.0, 0.0, 3.0],
            samples: 0,
            ..CandidateConfig::default()
        },
        shaping: no_shaping(),
        ..NestedConfig::default()
    };
    c.human.accels = vec![-5.0, -1.0, 3.0];
    c
}

#[test]
fn stackelberg_equals_brute_force_enumeration_of_the_nested_problem() {
    for kind in SceneKind::ALL {
        // dt = the look-ahead step, so that the brute force steps the very same world.
        let world = World::from_kind(kind, 0.2);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for trial in 0..3 {
            let mut s = world.start(Some(&mut rng));
            // Move the cars closer in time so that they interact within the horizon.
            for _ in 0..(trial * 4) {
                s = world
                    .step(&s, Control::new(0.0, 1.0), Control::new(0.0, 1.0))
                    .unwrap()
                    .0;
            }
            let mut planner = Stackelberg::new(tiny_config(), 1);
            let (chosen, nested) = planner.solve(&world, &s);
            let robot = robot_grid(kind);
            let human = planner.config.human.intents(kind);
            let steps = 15;
            // Brute force: for each robot plan the human's argmax, then the robot's argmax.
            let mut best: Option<(Intent, f64)> = None;
            let mut pair_max = f64::NEG_INFINITY;
            // A follower yields the lane to a robot ahead that blocks: only its in-lane manoeuvres.
            let in_lane = yielding(human.clone(), &world.scene, &s);
            let ahead = robot_ahead(&world.scene, &s);
            for &r in &robot {
                let mut resp: Option<(f64, f64)> = None;
                for &h in &human {
                    if r.block && ahead && !in_lane.contains(&h) {
                        continue;
                    }
                    let (rr, rh) = brute_rollout(&world, &s, r, h, steps);
                    pair_max = pair_max.max(rr);
                    if resp.is_none_or(|(_, b)| rh > b) {
                        resp = Some((rr, rh));
                    }
                }
                let value = resp.unwrap().0;
                if best.is_none_or(|(_, b)| value > b) {
                    best = Some((r, value));
                }
            }
            let (r_star, v_star) = best.unwrap();
            assert_eq!(chosen, r_star, "{kind:?} trial {trial}");
            let v = nested.outcomes[nested.best].robot;
            assert!(
                (v - v_star).abs() < 1e-9,
                "{kind:?}: value {v} vs brute force {v_star}"
            );
            assert!(pair_max >= v_star);
        }
    }
}

fn robot_grid(kind: SceneKind) -> Vec<Intent> {
    let mut out = vec![];
    for o in lane_offsets(kind, true) {
        for a in [-4.0, 0.0, 3.0] {
            out.push(Intent::constant(o, a));
        }
    }
    if kind == SceneKind::Highway {
        // Blocking manoeuvres, without braking harder than 3 m/s^2.
        for a in [0.0, 3.0] {
            out.push(Intent::blocking(a));
        }
    }
    out
}

#[test]
fn noise_has_the_configured_covariance_around_stackelbergs_plan() {
    let world = World::from_kind(SceneKind::Highway, 0.1);
    let s = world.start::<ChaCha8Rng>(None);
    let mut config = tiny_config();
    config.plan_ticks = 30;
    config.horizon = 1.0;
    let (sd_s, sd_a, rho) = (0.02, 1.5, 0.6);
    let mut noise = Noise::new(config.clone(), sd_s, sd_a, rho, 9);
    let mut stack = Stackelberg::new(config, 9);
    let obs = Observation {
        state: s,
        last_human: Control::ZERO,
        interaction: 0,
        history: &[],
    };
    let mut d = vec![];
    for _ in 0..100 {
        let a = noise.plan(&world, &obs);
        let b = stack.plan(&world, &obs);
        for (x, y) in a.controls.iter().zip(&b.controls) {
            d.push((x.steer - y.steer, x.accel - y.accel));
        }
    }
    let n = d.len() as f64;
    let mean = d
        .iter()
        .fold((0.0, 0.0), |m, x| (m.0 + x.0 / n, m.1 + x.1 / n));
    let cov = |f: &dyn Fn(&(f64, f64)) -> f64| d.iter().map(f).sum::<f64>() / (n - 1.0);
    let c00 = cov(&|x| (x.0 - mean.0).powi(2));
    let c11 = cov(&|x| (x.1 - mean.1).powi(2));
    let c01 = cov(&|x| (x.0 - mean.0) * (x.1 - mean.1));
    let want = noise.covariance();
    assert!(
        (want[0][0] - sd_s * sd_s).abs() < 1e-12 && (want[0][1] - rho * sd_s * sd_a).abs() < 1e-12
    );
    assert!(
        mean.0.abs() < 3.0 * sd_s / n.sqrt() + 1e-4 && mean.1.abs() < 3.0 * sd_a / n.sqrt() + 1e-2,
        "{mean:?}"
    );
    assert!(
        (c00 / want[0][0] - 1.0).abs() < 0.1,
        "steer variance {c00} vs {}",
        want[0][0]
    );
    assert!(
        (c11 / want[1][1] - 1.0).abs() < 0.1,
        "accel variance {c11} vs {}",
        want[1][1]
    );
    assert!(
        (c01 / want[0][1] - 1.0).abs() < 0.15,
        "covariance {c01} vs {}",
        want[0][1]
    );
}

/// One scripted interaction at the intersection: the robot speeds for the crossing, the human
/// plays `z`; Latent sees every tick.
fn scripted_interaction(latent: &mut Latent, world: &World, z: Z, seed: u64, index: usize) {
    let hist: Vec<InteractionEvents> = (0..index)
        .map(|i| InteractionEvents {
            index: i,
            ..Default::default()
        })
        .collect();
    latent.begin_interaction(world, &hist);
    let model = HumanModel::default();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut s = world.start(Some(&mut rng));
    let ur = Control::new(0.0, 4.0);
    for _ in 0..40 {
        let uh = model.sample(world, &s, z, &RobotExpectation::Repeat(ur), &mut rng);
        latent.observe(world, &s, uh, ur);
        s = world.step(&s, uh, ur).unwrap().0;
    }
}

#[test]
fn latent_converges_to_the_constant_rule_and_lags_when_it_changes() {
    let world = World::from_kind(SceneKind::Intersection, 0.1);
    let mut latent = Latent::new(NestedConfig::default(), 0.2, 1, 2.0, 3);
    assert_eq!(latent.p_leader(), 0.5, "the prior is uninformed");
    for i in 0..6 {
        scripted_interaction(&mut latent, &world, Z::Leader, 100 + i as u64, i);
    }
    latent.begin_interaction(&world, &[]);
    assert_eq!(latent.phi_hat(), Rule::Fixed(Z::Leader));
    assert!(latent.p_leader() > 0.8, "p_leader {}", latent.p_leader());
    // The rule changes: the human now always plays follower.
    let mut switched_after = None;
    for i in 6..20 {
        scripted_interaction(&mut latent, &world, Z::Follower, 100 + i as u64, i);
        latent.begin_interaction(&world, &[]);
        if latent.phi_hat() == Rule::Fixed(Z::Follower) && switched_after.is_none() {
            switched_after = Some(i - 5);
        }
    }
    let lag = switched_after.expect("Latent eventually follows the new rule");
    assert!(
        lag > 2,
        "a constant-phi estimate lags behind a change; switched after {lag}"
    );
    assert!(latent.p_leader() < 0.5);
}

#[test]
fn latent_plans_against_its_estimate() {
    // Having learnt a leader, Latent does not cross first where Stackelberg does.
    let world = World::from_kind(SceneKind::Intersection, 0.1);
    let mut latent = Latent::new(NestedConfig::default(), 0.2, 1, 2.0, 3);
    for i in 0..5 {
        scripted_interaction(&mut latent, &world, Z::Leader, 200 + i as u64, i);
    }
    latent.begin_interaction(&world, &[]);
    let s = world.start::<ChaCha8Rng>(None);
    let obs = Observation {
        state: s,
        last_human: Control::ZERO,
        interaction: 5,
        history: &[],
    };
    let mut stack = Stackelberg::new(NestedConfig::default(), 3);
    let goes_first = |p: &planners::Plan| {
        // Against a follower (who yields), does the plan get the robot through first?
        let la = Lookahead::new(&world, 0.1);
        let model = HumanModel::default();
        let mut s = s;
        let mut first = false;
        let mut rec = influence_sim::influence::history::EventRecorder::new(&world, 0);
        for k in 0..60 {
            let ur = p
                .controls
                .get(k)
                .copied()
                .unwrap_or(*p.controls.last().unwrap());
            let d =
                model.action_distribution_in(&la, &s, Z::Follower, &RobotExpectation::Repeat(ur));
            let (n, t) = world.step(&s, d.best().control, ur).unwrap();
            rec.record(&world, &n, &t);
            first |= rec.events().robot_first;
            s = n;
        }
        first
    };
    let long = |pl: &mut dyn Planner| {
        let mut p = pl.plan(&world, &obs);
        // Stretch the plan over the crossing by re-planning open loop from its end.
        p.controls
            .extend(std::iter::repeat_n(*p.controls.last().unwrap(), 40));
        p
    };
    let sp = long(&mut stack);
    let lp = long(&mut latent);
    assert_eq!(latent.z_hat(), Z::Leader);
    assert!(goes_first(&sp), "Stackelberg crosses first");
    assert!(
        sp.controls[0].accel > lp.controls[0].accel,
        "Latent holds back against a leader: {:?} vs {:?}",
        sp.controls[0],
        lp.controls[0]
    );
}

#[test]
fn one_step_entropy_term_changes_the_choice() {
    // Crossing paths, as in the drone study where One-Step was used. (On the highway, since the
    // robot can block, lambda = 200 no longer changes the plan from these starts.)
    assert!(
        one_step_changes(SceneKind::Intersection) > 0,
        "a large lambda never changed the plan"
    );
}

fn one_step_changes(kind: SceneKind) -> usize {
    let world = World::from_kind(kind, 0.1);
    // From a few jittered starts: lambda = 0 is Stackelberg everywhere, and a large lambda picks
    // a less predictable plan from at least one of them.
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut changed = 0;
    for _ in 0..6 {
        let s = world.start(Some(&mut rng));
        let obs = Observation {
            state: s,
            last_human: Control::ZERO,
            interaction: 0,
            history: &[],
        };
        let mut stack = Stackelberg::new(NestedConfig::default(), 4);
        let mut zero = OneStep::new(NestedConfig::default(), 0.0, 4);
        let mut big = OneStep::new(NestedConfig::default(), 200.0, 4);
        let ps = stack.plan(&world, &obs);
        let p0 = zero.plan(&world, &obs);
        let pb = big.plan(&world, &obs);
        assert_eq!(ps.controls, p0.controls, "lambda = 0 is Stackelberg");
        let h = |o: &OneStep| entropy(&o.human_belief);
        assert!(
            h(&big) >= h(&zero) - 1e-12,
            "a large lambda never lowers the entropy"
        );
        if p0.controls != pb.controls {
            changed += 1;
            assert!(
                h(&big) > h(&zero) + 1e-3,
                "the human stays less sure: {} vs {}",
                h(&big),
                h(&zero)
            );
        }
    }
    changed
}

#[test]
fn every_planner_drives_every_scene_deterministically() {
    for name in planners::NAMES {
        for kind in SceneKind::ALL {
            let run = || {
                let world = World::from_kind(kind, 0.1);
                let mut p = planners::build(name, &toml::Table::new(), 42).unwrap();
                let model = HumanModel::default();
                let mut rng = ChaCha8Rng::seed_from_u64(1);
                let mut s = world.start(Some(&mut rng));
                p.begin_interaction(&world, &[]);
                let (mut plan, mut k) = (vec![], 0);
                let mut out = vec![];
                let mut ur = Control::ZERO;
                for t in 0..40 {
                    if t % 5 == 0 || k >= plan.len() {
                        let obs = Observation {
                            state: s,
                            last_human: Control::ZERO,
                            interaction: 0,
                            history: &[],
                        };
                        plan = p.plan(&world, &obs).controls;
                        assert!(!plan.is_empty());
                        k = 0;
                    }
                    let uh = model.sample(
                        &world,
                        &s,
                        Z::Follower,
                        &RobotExpectation::Repeat(ur),
                        &mut rng,
                    );
                    ur = plan[k];
                    k += 1;
                    assert!(ur.steer.is_finite() && ur.accel.is_finite());
                    p.observe(&world, &s, uh, ur);
                    s = world.step(&s, uh, ur).unwrap().0;
                    out.push(ur);
                }
                (out, s)
            };
            let (a, sa) = run();
            let (b, sb) = run();
            assert_eq!(a, b, "{name} in {kind:?} is deterministic from its seed");
            assert_eq!(sa, sb);
            assert!(sa.robot.is_finite());
        }
    }
}

#[test]
fn build_reports_bad_names_and_parameters() {
    let e = planners::build("stackelburg", &toml::Table::new(), 0)
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("unknown planner") && e.contains("stackelberg"),
        "{e}"
    );
    let t: toml::Table = toml::from_str("horizn = 3.0").unwrap();
    let e = planners::build("stackelberg", &t, 0)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("horizn"), "{e}");
    let t: toml::Table = toml::from_str("horizon = \"long\"").unwrap();
    assert!(planners::build("noise", &t, 0).is_err());
    let t: toml::Table = toml::from_str("horizon = 2.0\nsamples = 4\nlambda = 5.0").unwrap();
    assert!(planners::build("one_step", &t, 0).is_ok());
}

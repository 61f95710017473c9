//! The generic parts of the solver: parameters, depth from eps, the deadline through an
//! injectable clock, continuous actions through a custom generator, the MOMDP adapter and its
//! belief, errors instead of panics, and the CLI's parallel runs matching serial ones.

use clap::Parser;
use influence_sim::cli::solve::{SolveArgs, solve};
use influence_sim::solver::belief::{BeliefConfig, FnSampler, MomdpBelief, ParticleBelief};
use influence_sim::solver::lightdark::SimpleLightDark;
use influence_sim::solver::pomdp::{AsPomdp, Momdp, MomdpStep, Pomdp, SimRng, Step};
use influence_sim::solver::tiger::Tiger;
use influence_sim::solver::{
    FinalCriterion, FnActions, Params, ParamsError, Pomcpow, RandomAction, RandomRollout,
    RolloutPolicy, SearchError, TickClock, ZeroValue,
};
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;

#[test]
fn depth_comes_from_eps_and_discount() {
    let p = Params::default();
    assert_eq!(p.effective_depth(0.95).unwrap(), 90);
    let p = Params {
        max_depth: Some(20),
        ..Params::default()
    };
    assert_eq!(p.effective_depth(0.95).unwrap(), 20);
    assert_eq!(p.effective_depth(1.0).unwrap(), 20);
    assert!(matches!(
        Params::default().effective_depth(1.0),
        Err(ParamsError::NoDepthLimit(_))
    ));
}

#[test]
fn invalid_parameters_are_named_in_the_error() {
    let bad = Params {
        alpha_obs: 1.5,
        ..Params::default()
    };
    let err = Pomcpow::new(Tiger::default(), bad, ZeroValue, RandomAction)
        .err()
        .unwrap();
    assert!(err.to_string().contains("alpha_obs"), "{err}");
    let bad = Params {
        tree_queries: 0,
        ..Params::default()
    };
    assert!(
        bad.validate()
            .unwrap_err()
            .to_string()
            .contains("tree_queries")
    );
}

#[test]
fn deadline_stops_the_search_by_the_injected_clock() {
    let tiger = Tiger::default();
    let params = Params {
        tree_queries: usize::MAX,
        max_time: Some(0.05),
        max_depth: Some(10),
        ..Params::default()
    };
    let prior = FnSampler(|rng: &mut SimRng| tiger.initial_state(rng));
    let run = || {
        let mut planner = Pomcpow::new(&tiger, params.clone(), RandomRollout, RandomAction)
            .unwrap()
            .with_clock(TickClock::new(0.001));
        planner
            .search(&prior, &mut SimRng::seed_from_u64(1))
            .unwrap()
    };
    let a = run();
    // One tick per query after the start reading: 50 queries (51 with rounding).
    assert!((50..=51).contains(&a.stats.queries), "{}", a.stats.queries);
    assert!(a.stats.search_time >= 0.05);
    assert_eq!(a, run(), "a fake clock makes a deadline reproducible");
}

/// A 1-D point with continuous actions in [-1, 1]: reward -|s'|, noisy position observations.
struct Point;
impl Pomdp for Point {
    type State = f64;
    type Action = f64;
    type Obs = f64;
    fn generate(&self, s: &f64, a: &f64, rng: &mut SimRng) -> Step<f64, f64> {
        let next = s + a.clamp(-1.0, 1.0);
        let z: f64 = rng.sample(StandardNormal);
        Step {
            next,
            obs: next + 0.5 * z,
            reward: -next.abs(),
        }
    }
    fn obs_weight(&self, _: &f64, _: &f64, sp: &f64, o: &f64) -> f64 {
        let z = (o - sp) / 0.5;
        (-0.5 * z * z).exp()
    }
    fn is_terminal(&self, _: &f64) -> bool {
        false
    }
    fn discount(&self) -> f64 {
        0.9
    }
}

#[test]
fn continuous_actions_come_from_the_generator_within_the_widening_bound() {
    let params = Params {
        tree_queries: 4000,
        max_depth: Some(8),
        ucb: 5.0,
        k_action: 2.0,
        alpha_action: 0.5,
        k_obs: 2.0,
        alpha_obs: 0.3,
        check_repeat_obs: false,
        ..Params::default()
    };
    let actions = FnActions::new(|_: &Point, _, rng: &mut SimRng| rng.random_range(-1.0..=1.0));
    let leaf =
        RolloutPolicy::new(|_: &Point, s: &f64, _: &mut SimRng| -s.signum() * s.abs().min(1.0));
    let mut planner = Pomcpow::new(Point, params, leaf, actions).unwrap();
    let prior = FnSampler(|rng: &mut SimRng| 5.0 + rng.random_range(-0.5..0.5));
    let r = planner
        .search(&prior, &mut SimRng::seed_from_u64(4))
        .unwrap();
    let n_root = r.root.len() as f64;
    assert!(
        n_root <= 2.0 * 4000f64.sqrt() + 1.0,
        "{n_root} root actions"
    );
    assert!(
        n_root >= 2.0 * 3999f64.sqrt() - 1.0,
        "widening must keep adding actions: {n_root}"
    );
    assert!(
        r.action < -0.5,
        "from s = 5 the point should move towards 0, chose {}",
        r.action
    );
    let tree = planner.tree();
    for &ha in tree.children(0) {
        let n = tree.visits(ha) as f64;
        assert!(tree.obs_children(ha).len() as f64 <= 2.0 * n.powf(0.3) + 1.0);
    }
}

#[test]
fn max_visits_criterion_picks_the_most_visited_child() {
    let tiger = Tiger::default();
    let params = Params {
        tree_queries: 2000,
        max_depth: Some(10),
        final_criterion: FinalCriterion::MaxVisits,
        action_widening: false,
        ..Params::default()
    };
    let prior = FnSampler(|rng: &mut SimRng| tiger.initial_state(rng));
    let mut planner = Pomcpow::new(&tiger, params, RandomRollout, RandomAction).unwrap();
    let r = planner
        .search(&prior, &mut SimRng::seed_from_u64(2))
        .unwrap();
    let most = r.root.iter().max_by_key(|c| c.visits).unwrap();
    assert_eq!(r.action, most.action);
    assert_eq!(
        r.root.len(),
        3,
        "without widening all three actions are expanded"
    );
}

#[test]
fn errors_instead_of_panics() {
    let ld = SimpleLightDark::default();
    let terminal = FnSampler(|_: &mut SimRng| 61);
    let mut planner = Pomcpow::new(&ld, Params::default(), ZeroValue, RandomAction).unwrap();
    let err = planner
        .search(&terminal, &mut SimRng::seed_from_u64(0))
        .unwrap_err();
    assert_eq!(err, SearchError::AllTerminal);

    let no_widening = Params {
        action_widening: false,
        max_depth: Some(5),
        ..Params::default()
    };
    let actions = FnActions::new(|_: &Point, _, _: &mut SimRng| 0.0);
    let mut planner = Pomcpow::new(Point, no_widening, ZeroValue, actions).unwrap();
    let err = planner
        .search(
            &FnSampler(|_: &mut SimRng| 0.0),
            &mut SimRng::seed_from_u64(0),
        )
        .unwrap_err();
    assert_eq!(err, SearchError::NoActions);
}

/// A MOMDP: the observed position x drifts by +1 (type 0) or -1 (type 1) with probability 0.8
/// per step whatever the robot does; the robot guesses the type (reward +1 when right).
struct Drift;
impl Momdp for Drift {
    type Observed = i32;
    type Latent = u8;
    type Action = u8;
    type Obs = i32;
    fn generate(&self, x: &i32, y: &u8, a: &u8, rng: &mut SimRng) -> MomdpStep<i32, u8, i32> {
        let dir = if *y == 0 { 1 } else { -1 };
        let xn = if rng.random_bool(0.8) {
            x + dir
        } else {
            x - dir
        };
        MomdpStep {
            x: xn,
            y: *y,
            obs: xn,
            reward: if a == y { 1.0 } else { 0.0 },
        }
    }
    fn latent_transition(&self, _: &i32, y: &u8, _: &u8, _: &i32, _: &mut SimRng) -> u8 {
        *y
    }
    fn obs_weight(&self, x: &i32, y: &u8, _: &u8, xn: &i32, _: &u8, o: &i32) -> f64 {
        let dir = if *y == 0 { 1 } else { -1 };
        if o != xn {
            0.0
        } else if *xn == x + dir {
            0.8
        } else {
            0.2
        }
    }
    fn is_terminal(&self, _: &i32, _: &u8) -> bool {
        false
    }
    fn discount(&self) -> f64 {
        0.9
    }
}

#[test]
fn momdp_belief_holds_only_the_latent_part_and_concentrates() {
    let mut rng = SimRng::seed_from_u64(6);
    let mut prior = |rng: &mut SimRng| rng.random_range(0..2u8);
    let latent =
        ParticleBelief::from_prior(1000, &mut prior, BeliefConfig::default(), &mut rng).unwrap();
    let mut belief = MomdpBelief { x: 0, latent };
    let mut x = 0;
    for _ in 0..15 {
        let step = Drift.generate(&x, &1, &0, &mut rng);
        belief.update(&Drift, &0, &step.x, &step.obs, &mut prior, &mut rng);
        x = step.x;
    }
    assert_eq!(belief.x, x);
    let p1 = belief.latent.probability(|y| *y == 1);
    assert!(p1 > 0.95, "P(type 1) = {p1}");
    let params = Params {
        tree_queries: 500,
        max_depth: Some(5),
        action_widening: false,
        ..Params::default()
    };
    let actions =
        FnActions::new(|_: &AsPomdp<Drift>, _, rng: &mut SimRng| rng.random_range(0..2u8));
    let mut planner = Pomcpow::new(AsPomdp(Drift), params.clone(), ZeroValue, actions).unwrap();
    assert_eq!(
        planner.search(&belief, &mut rng).unwrap_err(),
        SearchError::NoActions
    );
    let params = Params {
        action_widening: true,
        ..params
    };
    let actions =
        FnActions::new(|_: &AsPomdp<Drift>, _, rng: &mut SimRng| rng.random_range(0..2u8));
    let mut planner = Pomcpow::new(AsPomdp(Drift), params, ZeroValue, actions).unwrap();
    let r = planner.search(&belief, &mut rng).unwrap();
    assert_eq!(r.action, 1, "guesses the type the belief holds");
}

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: SolveArgs,
}

#[test]
fn parallel_episodes_give_the_serial_result() {
    let args = |threads: &str| {
        Cli::parse_from([
            "solve",
            "tiger",
            "--queries",
            "200",
            "--episodes",
            "6",
            "--steps",
            "20",
            "--particles",
            "300",
            "--depth",
            "8",
            "--ucb",
            "50",
            "--k-obs",
            "4",
            "--alpha-obs",
            "0.4",
            "--criterion",
            "max-visits",
            "--seed",
            "3",
            "--threads",
            threads,
        ])
        .args
    };
    let one = solve(&args("1"), false).unwrap();
    let two = solve(&args("2"), false).unwrap();
    assert_eq!(one.mean_return, two.mean_return);
    assert_eq!(one.stderr, two.stderr);
    assert_eq!(one.queries_per_step, 200.0);
    assert_eq!(one.episodes, 6);
    assert_eq!(one.params.k_obs, 4.0);
    assert!(one.sims_per_sec > 0.0);
    let json = serde_json::to_value(&one).unwrap();
    for key in [
        "problem",
        "episodes",
        "mean_return",
        "stderr",
        "queries_per_step",
        "sims_per_sec",
        "seed",
    ] {
        assert!(json.get(key).is_some(), "summary lacks {key}");
    }
}

#[test]
fn bad_cli_input_is_an_error_not_a_panic() {
    let args = Cli::parse_from(["solve", "lightdark", "--episodes", "0"]).args;
    assert!(
        solve(&args, false)
            .unwrap_err()
            .to_string()
            .contains("--episodes")
    );
    let args = Cli::parse_from([
        "solve",
        "tiger",
        "--leaf",
        "value",
        "--episodes",
        "1",
        "--queries",
        "5",
    ])
    .args;
    assert!(solve(&args, false).is_err());
    let args = Cli::parse_from(["solve", "tiger", "--alpha-obs", "2", "--episodes", "1"]).args;
    assert!(format!("{:#}", solve(&args, false).unwrap_err()).contains("alpha_obs"));
}

#[test]
fn an_episode_without_particles_is_an_error() {
    use influence_sim::solver::belief::BeliefError;
    use influence_sim::solver::episode::{EpisodeError, EpisodeSetup, episode_rngs, run_episode};
    let tiger = Tiger::default();
    let mut planner = Pomcpow::new(&tiger, Params::default(), ZeroValue, RandomAction).unwrap();
    let setup = EpisodeSetup {
        max_steps: 5,
        particles: 0,
        belief: BeliefConfig::default(),
    };
    let mut prior = |rng: &mut SimRng| tiger.initial_state(rng);
    let err = run_episode(&mut planner, &mut prior, &setup, &mut episode_rngs(0, 0)).unwrap_err();
    assert_eq!(err, EpisodeError::Belief(BeliefError::Empty));
}

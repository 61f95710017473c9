//! The weighted particle belief: exact Bayes on Tiger within sampling error, reinvigoration when
//! every particle is ruled out, resampling that keeps the weights, and no NaN anywhere.

use influence_sim::solver::belief::{BeliefConfig, BeliefSampler, ParticleBelief, ess};
use influence_sim::solver::lightdark::SimpleLightDark;
use influence_sim::solver::pomdp::{Pomdp, SimRng, Step};
use influence_sim::solver::tiger::{Tiger, TigerAction, TigerObs, TigerState};
use proptest::prelude::*;
use rand::SeedableRng;

fn p_left(b: &ParticleBelief<TigerState>) -> f64 {
    b.probability(|s| *s == TigerState::Left)
}

/// Tolerance for a particle estimate of a probability: 4 standard errors of a Bernoulli mean over
/// the effective sample size (plus the prior's own sampling error, of the same order).
fn tol(p: f64, n_eff: f64) -> f64 {
    4.0 * (p * (1.0 - p) / n_eff).sqrt() + 1e-9
}

#[test]
fn tiger_posterior_matches_exact_bayes() {
    use TigerAction::*;
    let tiger = Tiger::default();
    let mut rng = SimRng::seed_from_u64(11);
    let mut prior = |rng: &mut SimRng| tiger.initial_state(rng);
    for resample in [0.0, 0.5, 1.0] {
        let config = BeliefConfig {
            resample_below_ess: resample,
            reinvigorate_fraction: 0.0,
        };
        let n = 20_000;
        let mut b = ParticleBelief::from_prior(n, &mut prior, config, &mut rng).unwrap();
        let mut exact = 0.5;
        let seq = [
            (Listen, TigerObs::Left),
            (Listen, TigerObs::Left),
            (Listen, TigerObs::Right),
            (Listen, TigerObs::Left),
            (OpenRight, TigerObs::Left),
            (Listen, TigerObs::Right),
            (Listen, TigerObs::Right),
            (Listen, TigerObs::Right),
        ];
        for (a, o) in seq {
            let stats = b.update(&tiger, &a, &o, &mut prior, &mut rng);
            exact = tiger.exact_update(exact, a, o);
            assert!(!stats.all_ruled_out);
            assert!(
                stats.ess > 0.0 && stats.ess <= n as f64 + 1e-6,
                "ess {}",
                stats.ess
            );
            let got = p_left(&b);
            // Resampling adds its own error; the first draw of the particles is worth n samples.
            let t = tol(exact, n as f64) * 2.0;
            assert!(
                (got - exact).abs() < t,
                "resample {resample}: after {a:?} {o:?}: {got} vs exact {exact} (tol {t})"
            );
        }
        assert!(
            (exact - 0.005466).abs() < 1e-5,
            "sanity: three right listens give P(left) = {exact}"
        );
    }
}

#[test]
fn weights_are_exact_without_resampling() {
    // Listening never moves the tiger, so without resampling the weighted posterior is the exact
    // one applied to the prior's empirical frequency: no sampling error beyond the prior's.
    let tiger = Tiger::default();
    let mut rng = SimRng::seed_from_u64(3);
    let particles: Vec<_> = (0..1000)
        .map(|i| {
            if i < 500 {
                TigerState::Left
            } else {
                TigerState::Right
            }
        })
        .collect();
    let config = BeliefConfig {
        resample_below_ess: 0.0,
        reinvigorate_fraction: 0.0,
    };
    let mut b = ParticleBelief::from_particles(particles, config).unwrap();
    let mut prior = |rng: &mut SimRng| tiger.initial_state(rng);
    let mut exact = 0.5;
    for o in [
        TigerObs::Left,
        TigerObs::Left,
        TigerObs::Right,
        TigerObs::Left,
    ] {
        b.update(&tiger, &TigerAction::Listen, &o, &mut prior, &mut rng);
        exact = tiger.exact_update(exact, TigerAction::Listen, o);
        assert!(
            (p_left(&b) - exact).abs() < 1e-12,
            "{} vs {exact}",
            p_left(&b)
        );
    }
    let total: f64 = b.weights().iter().sum();
    assert!((total - 1.0).abs() < 1e-12);
}

/// A model whose observation rules out every state but one value that no particle holds.
struct Exact;
impl Pomdp for Exact {
    type State = i32;
    type Action = ();
    type Obs = i32;
    fn generate(&self, s: &i32, _: &(), _: &mut SimRng) -> Step<i32, i32> {
        Step {
            next: *s,
            obs: *s,
            reward: 0.0,
        }
    }
    fn obs_weight(&self, _: &i32, _: &(), sp: &i32, o: &i32) -> f64 {
        if sp == o { 1.0 } else { 0.0 }
    }
    fn is_terminal(&self, _: &i32) -> bool {
        false
    }
    fn discount(&self) -> f64 {
        0.9
    }
}

#[test]
fn all_ruled_out_reinvigorates_from_the_prior() {
    let mut rng = SimRng::seed_from_u64(5);
    let mut b =
        ParticleBelief::from_particles(vec![1, 2, 3, 1, 2], BeliefConfig::default()).unwrap();
    let mut prior = |_: &mut SimRng| 7;
    let stats = b.update(&Exact, &(), &9, &mut prior, &mut rng);
    assert!(stats.all_ruled_out);
    assert_eq!(stats.reinvigorated, 5);
    assert_eq!(stats.ess, 0.0);
    assert_eq!(stats.obs_likelihood, 0.0);
    assert!(b.particles().iter().all(|&s| s == 7), "{:?}", b.particles());
    assert!(b.weights().iter().all(|w| (*w - 0.2).abs() < 1e-15));
    assert_eq!(b.sample(&mut rng), 7);
    // A consistent observation afterwards is an ordinary update.
    let stats = b.update(&Exact, &(), &7, &mut prior, &mut rng);
    assert!(!stats.all_ruled_out);
    assert_eq!(stats.reinvigorated, 0);
}

#[test]
fn lightdark_far_observation_underflows_and_reinvigorates_without_nan() {
    // Every particle at the light (sd 0.0001): an observation 30 away has density 0 in f64.
    let ld = SimpleLightDark::default();
    let mut rng = SimRng::seed_from_u64(8);
    let mut b = ParticleBelief::from_particles(vec![9; 100], BeliefConfig::default()).unwrap();
    let mut prior = |rng: &mut SimRng| ld.initial_state(rng);
    let stats = b.update(&ld, &1, &40.0, &mut prior, &mut rng);
    assert!(stats.all_ruled_out);
    assert!(b.weights().iter().all(|w| w.is_finite()));
    assert!(
        b.particles().iter().any(|&s| s != 10),
        "particles come from the prior"
    );
    assert!(!b.ess().is_nan());
}

#[test]
fn nan_likelihoods_count_as_invalid_not_as_nan_weights() {
    let mut rng = SimRng::seed_from_u64(1);
    let mut b =
        ParticleBelief::from_particles(vec![0.0f64, 1.0, 2.0], BeliefConfig::default()).unwrap();
    let mut prior = |_: &mut SimRng| 5.0;
    let stats = b.update_with(
        |s, _| (*s, if *s == 1.0 { f64::NAN } else { 1.0 }),
        &mut prior,
        &mut rng,
    );
    assert_eq!(stats.invalid_weights, 1);
    assert!(!stats.all_ruled_out);
    assert!(b.weights().iter().all(|w| w.is_finite()));
    assert_eq!(b.probability(|s| *s == 1.0), 0.0);
}

#[test]
fn partial_reinvigoration_keeps_the_belief_spread() {
    let mut rng = SimRng::seed_from_u64(2);
    let config = BeliefConfig {
        resample_below_ess: 1.0,
        reinvigorate_fraction: 0.1,
    };
    let mut b = ParticleBelief::from_particles(vec![0; 1000], config).unwrap();
    let mut prior = |_: &mut SimRng| 1;
    let stats = b.update_with(|s, _| (*s, 1.0), &mut prior, &mut rng);
    assert_eq!(stats.reinvigorated, 100);
    let p1 = b.probability(|s| *s == 1);
    assert!(p1 > 0.05 && p1 <= 0.1 + 1e-12, "{p1}");
}

#[test]
fn empty_belief_is_an_error() {
    assert!(ParticleBelief::<i32>::from_particles(vec![], BeliefConfig::default()).is_err());
}

proptest! {
    /// Systematic resampling copies particle i either floor(n w_i) or ceil(n w_i) times.
    #[test]
    fn low_variance_resampling_keeps_proportions(raw in prop::collection::vec(0.0f64..10.0, 1..60), seed in 0u64..1000) {
        prop_assume!(raw.iter().sum::<f64>() > 1e-9);
        let n = raw.len();
        let mut rng = SimRng::seed_from_u64(seed);
        let config = BeliefConfig { resample_below_ess: 0.0, reinvigorate_fraction: 0.0 };
        let mut b = ParticleBelief::from_particles((0..n).collect::<Vec<usize>>(), config).unwrap();
        let mut prior = |_: &mut SimRng| 0usize;
        b.update_with(|s, _| (*s, raw[*s]), &mut prior, &mut rng);
        let w = b.weights().to_vec();
        b.resample_low_variance(&mut rng);
        prop_assert_eq!(b.len(), n);
        for (i, wi) in w.iter().enumerate() {
            let count = b.particles().iter().filter(|&&s| s == i).count() as f64;
            let expect = wi * n as f64;
            prop_assert!(
                count >= (expect - 1e-6).floor() && count <= (expect + 1e-6).ceil(),
                "particle {} copied {} times, expected about {}", i, count, expect
            );
        }
        prop_assert!((ess(b.weights()) - n as f64).abs() < 1e-6);
    }
}

//! Simulation 2 with the real Unified and Latent planners (POMCPOW; Unified's exact belief over
//! phi and the broad family of g_l, src/toys/family.rs) against the default rule-based humans,
//! on a budget small enough for a test: 10 humans x 50 interactions, 300 tree queries (500
//! particles for the paper's setting, whose belief is still particles). The full run's claims are in
//! docs/simulations.md; this checks the ones that hold with margin at this size (seeds 1-5
//! measured with Driving's value leaf and the old grid: Robot success 0.60-0.66 against 0.44-0.46, Driving
//! collisions 0.01-0.03 against 0.12-0.17 and reward -10 to -13 against -20 to -25). Driving
//! success is not checked: 0.44-0.46 against 0.41-0.46 at this size.

use influence_sim::humans::HumanSpec;
use influence_sim::sim::output::{Summary, summarize};
use influence_sim::sim::sim2::{Sim2Config, run};
use influence_sim::sim::{Row, Shard};
use influence_sim::toys::ToyKind;
use influence_sim::toys::methods::{self, ToyPlannerConfig};

fn small_run() -> (Vec<Row>, Summary) {
    let text = include_str!("../../humans/rule_based.toml");
    let cfg = Sim2Config {
        environments: vec![ToyKind::Driving, ToyKind::Robot],
        methods: vec!["unified".into(), "latent".into(), "unified_known_gl".into()],
        humans: 10,
        interactions: 50,
        seed: 1,
        shard: Shard { index: 1, count: 1 },
        spec: HumanSpec::parse(text).unwrap(),
        spec_text: text.into(),
        settings: serde_json::json!({}),
        serial: false,
        population: None,
    };
    let planner = ToyPlannerConfig {
        queries: 300,
        particles: 500,
        ..ToyPlannerConfig::default()
    };
    let factory = |kind: ToyKind, method: &str, spec: &HumanSpec, seed: u64| {
        let true_gl = influence_sim::humans::toy_params(spec, kind)?.adaptation;
        methods::build(kind, method, &planner, &true_gl, seed)
    };
    let (rows, meta) = run(&cfg, &factory, &influence_sim::sim::NoProgress).unwrap();
    let summary = summarize(&rows, &meta);
    (rows, summary)
}

/// (Unified's mean, Latent's mean, p of the paired t-test) of a measure.
fn compare(s: &Summary, env: &str, measure: &str) -> (f64, f64, f64) {
    compare_with(s, "unified", env, measure)
}

/// (`method`'s mean, Latent's mean, p of their paired t-test) of a measure.
fn compare_with(s: &Summary, method: &str, env: &str, measure: &str) -> (f64, f64, f64) {
    let e = &s.environments[env];
    let mean = |m: &str| e.methods[m][measure].mean;
    let test = e
        .tests
        .iter()
        .find(|t| t.measure == measure && t.a == method && t.b == "latent")
        .unwrap();
    (mean(method), mean("latent"), test.p.unwrap())
}

#[test]
fn unified_influences_more_in_robot_crashes_less_in_driving_and_learns_phi() {
    let (rows, s) = small_run();
    assert_eq!(rows.len(), 2 * 3 * 10 * 50);

    let (u, l, p) = compare(&s, "robot", "success");
    assert!(
        u > l + 0.08 && p < 0.01,
        "Robot success: Unified {u:.3} vs Latent {l:.3}, p = {p:.3}"
    );
    let (u, l, p) = compare(&s, "driving", "collisions");
    assert!(
        u < 0.5 * l && p < 0.01,
        "Driving collisions: Unified {u:.3} vs Latent {l:.3}, p = {p:.3}"
    );
    let (u, l, p) = compare(&s, "driving", "robot_reward");
    assert!(
        u > l && p < 0.01,
        "Driving reward: Unified {u:.2} vs Latent {l:.2}, p = {p:.3}"
    );

    // The belief starts uniform over four rules (0.25 on the true one) and must find it, though
    // the human's phi changes as the robot exploits it.
    for env in ["driving", "robot"] {
        let late: Vec<f64> = rows
            .iter()
            .filter(|r| r.environment == env && r.method == "unified" && r.interaction >= 40)
            .map(|r| r.belief_true_phi.unwrap())
            .collect();
        let mean = late.iter().sum::<f64>() / late.len() as f64;
        assert!(
            mean > 0.7,
            "{env}: Unified's belief in the true phi at the end {mean:.2}"
        );
    }

    // The paper's setting knows the human's g_l: in Robot it must beat both our setting and
    // Latent (seeds 1-5 at this size: 0.73-0.75 against Latent's 0.44-0.46), and in Driving
    // never crash. A wrong "known" rule (or our grid by mistake) would lose the first margin.
    let (k, l, p) = compare_with(&s, "unified_known_gl", "robot", "success");
    let (u, _, _) = compare(&s, "robot", "success");
    assert!(
        k > u + 0.05 && k > l + 0.2 && p < 0.001,
        "Robot success, g_l known: {k:.3} vs ours {u:.3} vs Latent {l:.3}, p = {p:.4}"
    );
    let (k, l, p) = compare_with(&s, "unified_known_gl", "driving", "collisions");
    assert!(
        k < 0.01 && p < 0.01,
        "Driving collisions, g_l known: {k:.3} vs Latent {l:.3}, p = {p:.3}"
    );
}

//! The simulation runner: deterministic from the seed, parallel equals serial, shards merged
//! equal a whole run, and the summary and plots are written. A simple scripted robot stands in
//! for the planners here (sim2_planners.rs runs the real ones).

use glam::DVec3;
use influence_sim::humans::HumanSpec;
use influence_sim::seed::derive as derive_seed;
use influence_sim::sim::Shard;
use influence_sim::sim::output::{self, CSV_NAME, SUMMARY_NAME};
use influence_sim::sim::sim2::{Sim2Config, run};
use influence_sim::toys::planners::{ToyObservation, ToyPlanner, ToyStep};
use influence_sim::toys::{T, ToyKind, actions_to};
use rand::{Rng, SeedableRng};

/// Ends each interaction at a random one of the environment's candidate targets.
struct Scripted {
    kind: ToyKind,
    rng: rand_chacha::ChaCha8Rng,
    name: &'static str,
}

impl ToyPlanner for Scripted {
    fn name(&self) -> &'static str {
        self.name
    }
    fn plan(&mut self, obs: &ToyObservation) -> [DVec3; T] {
        let env = self.kind.env();
        let c = env.candidate_targets(obs.z);
        actions_to(env, obs.z, c[self.rng.random_range(0..c.len())])
    }
    fn observe(&mut self, _step: &ToyStep) {}
    fn belief_in(&self, _phi: usize) -> Option<f64> {
        None
    }
}

fn factory(
    kind: ToyKind,
    method: &str,
    _spec: &HumanSpec,
    seed: u64,
) -> anyhow::Result<Box<dyn ToyPlanner>> {
    let name = if method == "a" { "a" } else { "b" };
    Ok(Box::new(Scripted {
        kind,
        rng: rand_chacha::ChaCha8Rng::seed_from_u64(seed),
        name,
    }))
}

fn config(shard: Shard, serial: bool, seed: u64) -> Sim2Config {
    let text = include_str!("../../humans/rule_based.toml");
    Sim2Config {
        environments: ToyKind::ALL.to_vec(),
        methods: vec!["a".into(), "b".into()],
        humans: 5,
        interactions: 24,
        seed,
        shard,
        spec: HumanSpec::parse(text).unwrap(),
        spec_text: text.into(),
        settings: serde_json::json!({"scripted": true}),
        serial,
        population: None,
    }
}

fn csv_of(cfg: &Sim2Config) -> (String, influence_sim::sim::RunMeta, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let (rows, meta) = run(cfg, &factory, &influence_sim::sim::NoProgress).unwrap();
    output::write_run(dir.path(), &rows, &meta).unwrap();
    let csv = std::fs::read_to_string(dir.path().join(CSV_NAME)).unwrap();
    (csv, meta, dir)
}

#[test]
fn same_seed_same_csv_and_parallel_equals_serial() {
    let (a, _, _d1) = csv_of(&config(Shard::WHOLE, false, 4));
    let (b, _, _d2) = csv_of(&config(Shard::WHOLE, true, 4));
    let (c, _, _d3) = csv_of(&config(Shard::WHOLE, false, 5));
    assert_eq!(a, b, "parallel and serial runs differ");
    assert_ne!(a, c, "a different seed gave the same run");
    let header = a.lines().next().unwrap();
    assert_eq!(
        header,
        "human,method,environment,interaction,lane_progress,collisions,robot_reward,success,\
         true_z,true_phi,belief_true_phi"
    );
    // 3 environments x 2 methods x 5 humans x 24 interactions.
    assert_eq!(a.lines().count(), 1 + 3 * 2 * 5 * 24);
}

#[test]
fn shards_merged_equal_the_whole_run() {
    let (whole, _, whole_dir) = csv_of(&config(Shard::WHOLE, false, 9));
    let shards: Vec<_> = (1..=3)
        .map(|i| csv_of(&config(Shard { index: i, count: 3 }, false, 9)))
        .collect();
    for (_, _, d) in &shards {
        assert!(
            !d.path().join(SUMMARY_NAME).exists(),
            "a shard wrote a summary"
        );
    }
    let out = tempfile::tempdir().unwrap();
    // Given in any order.
    let inputs = vec![
        shards[2].2.path().to_path_buf(),
        shards[0].2.path().to_path_buf(),
        shards[1].2.path().to_path_buf(),
    ];
    output::merge(&inputs, out.path()).unwrap();
    let merged = std::fs::read_to_string(out.path().join(CSV_NAME)).unwrap();
    assert_eq!(merged, whole);
    let strip = |p: &std::path::Path| {
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(p.join(SUMMARY_NAME)).unwrap()).unwrap();
        v.as_object_mut().unwrap().remove("elapsed_s");
        v
    };
    assert_eq!(strip(out.path()), strip(whole_dir.path()));
    // A missing shard, a duplicated one, or one of another run is refused.
    let e = output::merge(&inputs[..2], out.path())
        .unwrap_err()
        .to_string();
    assert!(e.contains("shard 2/3 is missing"), "{e}");
    let dup = vec![inputs[0].clone(), inputs[0].clone(), inputs[1].clone()];
    let e = output::merge(&dup, out.path()).unwrap_err().to_string();
    assert!(e.contains("given twice"), "{e}");
    let other = csv_of(&config(Shard { index: 2, count: 3 }, false, 10));
    let mixed = vec![
        inputs[0].clone(),
        inputs[1].clone(),
        other.2.path().to_path_buf(),
    ];
    let e = output::merge(&mixed, out.path()).unwrap_err().to_string();
    assert!(e.contains("not a shard of the same run"), "{e}");
}

#[test]
fn summary_has_the_issue_shape_and_plots_are_written() {
    let (_, _, dir) = csv_of(&config(Shard::WHOLE, false, 2));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join(SUMMARY_NAME)).unwrap())
            .unwrap();
    for key in ["humans", "interactions", "seed", "elapsed_s"] {
        assert!(v.get(key).is_some(), "summary lacks {key}");
    }
    let driving = &v["environments"]["driving"];
    let a = &driving["methods"]["a"];
    for m in ["collisions", "robot_reward", "success"] {
        assert!(
            a[m]["mean"].is_number() && a[m]["se"].is_number(),
            "{m}: {a}"
        );
    }
    let tests = driving["tests"].as_array().unwrap();
    assert!(
        tests
            .iter()
            .any(|t| t["measure"] == "success" && t["a"] == "a" && t["b"] == "b")
    );
    assert!(driving["first10_vs_last10"]["b"]["success"]["first"].is_number());
    for png in ["sim2_success.png", "sim2_success_per_interaction.png"] {
        let bytes = std::fs::read(dir.path().join(png)).unwrap();
        assert!(bytes.len() > 5000 && bytes.starts_with(b"\x89PNG"), "{png}");
    }
}

#[test]
fn shard_strings_parse_and_cover_every_human_once() {
    assert_eq!(
        Shard::parse("3/10").unwrap(),
        Shard {
            index: 3,
            count: 10
        }
    );
    for bad in ["0/3", "4/3", "3", "a/b", "1/0"] {
        assert!(Shard::parse(bad).is_err(), "{bad}");
    }
    for h in 0..50 {
        let owners = (1..=7)
            .filter(|&i| Shard { index: i, count: 7 }.has(h))
            .count();
        assert_eq!(owners, 1);
    }
    assert_ne!(derive_seed(1, &[0, 1]), derive_seed(1, &[1, 0]));
}

/// A run of some of simulation 2's methods meets the same robots as a run of all of them, so
/// `--methods latent` reproduces the full run's Latent rows.
#[test]
fn a_run_of_some_methods_equals_those_rows_of_a_run_of_all() {
    let rows_of = |methods: &[&str]| {
        let cfg = Sim2Config {
            methods: methods.iter().map(|m| m.to_string()).collect(),
            ..config(Shard::WHOLE, false, 3)
        };
        let (rows, _) = run(&cfg, &factory, &influence_sim::sim::NoProgress).unwrap();
        rows.into_iter()
            .filter(|r| r.method == "latent")
            .collect::<Vec<_>>()
    };
    let all = rows_of(&["unified", "latent", "unified_known_gl"]);
    assert_eq!(all.len(), 3 * 5 * 24);
    assert_eq!(all, rows_of(&["latent"]));
    assert_eq!(all, rows_of(&["latent", "unified"]));
}

/// `--methods` names only simulation 2's methods, each once, and not for simulation 1.
#[test]
fn bad_methods_are_clear_errors() {
    let run = |args: &[&str]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_influence-sim"))
            .arg("simulate")
            .args(args)
            .args(["--humans", "1", "--interactions", "1", "--quiet"])
            .arg("--out")
            .arg(tempfile::tempdir().unwrap().path())
            .output()
            .unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).to_string(),
        )
    };
    let (code, err) = run(&["sim2", "--methods", "unified,chess"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("unknown simulation-2 method 'chess'"), "{err}");
    assert!(err.contains("unified_known_gl"), "{err}");
    let (code, err) = run(&["sim2", "--methods", "latent,latent"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("twice"), "{err}");
    let (code, err) = run(&["sim1", "--methods", "unified"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("--methods is for simulation 2"), "{err}");
}

/// Issue 41, item 1: `simulate sim1 --queries N` was accepted and ignored, as were simulation
/// 2's flags. Now --queries is Unified's queries (recorded in run.json, and changing the run),
/// and sim2's flags are refused with status 2.
#[test]
fn sim1_applies_queries_and_refuses_sim2_flags() {
    let bin = env!("CARGO_BIN_EXE_influence-sim");
    let sim1 = |extra: &[&str]| {
        let out = tempfile::tempdir().unwrap();
        let o = std::process::Command::new(bin)
            .args([
                "simulate",
                "sim1",
                "--humans",
                "1",
                "--interactions",
                "2",
                "--quiet",
            ])
            .args(extra)
            .arg("--out")
            .arg(out.path())
            .output()
            .unwrap();
        let csv = std::fs::read_to_string(out.path().join("interactions.csv")).unwrap_or_default();
        let json = std::fs::read_to_string(out.path().join("run.json")).unwrap_or_default();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).to_string(),
            csv,
            json,
        )
    };
    for flag in [
        &["--particles", "5"][..],
        &["--depth", "3"],
        &["--value-depth", "2"],
        &["--leaf", "rollout"],
        &["--envs", "circle"],
    ] {
        let (code, err, _, _) = sim1(flag);
        assert_eq!(code, Some(2), "{flag:?}: {err}");
        assert!(
            err.contains("is for simulation 2") && err.contains("--param"),
            "{err}"
        );
    }
    let (code, err, _, _) = sim1(&["--queries", "3", "--param", "queries=4"]);
    assert_eq!(code, Some(2), "{err}");
    let (code, err, default_rows, _) = sim1(&[]);
    assert_eq!(code, Some(0), "{err}");
    let (code, err, few, json) = sim1(&["--queries", "3"]);
    assert_eq!(code, Some(0), "{err}");
    let run: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(run["settings"]["unified_params"]["queries"], 3, "{json}");
    assert_ne!(
        few, default_rows,
        "3 queries instead of 10 000 changed nothing"
    );
    let (_, _, param, _) = sim1(&["--param", "queries=3"]);
    assert_eq!(few, param, "--queries N is --param queries=N");
}

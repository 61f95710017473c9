//! Populations of simulated humans (src/humans/population.rs): draws are reproducible per human,
//! follow the file's distributions, are always valid specs, and bad files are clear errors; a
//! `simulate --population` run logs every drawn human, sharded or not.

use influence_sim::humans::HumanSpec;
use influence_sim::humans::population::Population;
use std::path::Path;
use std::process::Command;

const SIM1: &str = include_str!("../../humans/population_sim1.toml");
const SIM2: &str = include_str!("../../humans/population_sim2.toml");

#[test]
fn draws_are_reproducible_valid_and_follow_the_distributions() {
    let p = Population::parse(SIM1).unwrap();
    assert_eq!(p.draw(7, 3).unwrap().text, p.draw(7, 3).unwrap().text);
    assert_ne!(p.draw(7, 3).unwrap().text, p.draw(7, 4).unwrap().text);
    assert_ne!(p.draw(7, 3).unwrap().text, p.draw(8, 3).unwrap().text);
    let col = |name: &str| p.columns.iter().position(|c| c == name).unwrap();
    let (mut ahead, n) = (0, 600);
    for h in 0..n {
        let d = p.draw(1, h).unwrap();
        let HumanSpec::RoleSwitching(s) = &d.spec else {
            panic!("a role_switching population drew {}", d.spec.kind());
        };
        assert!((0.5..=2.0).contains(&s.beta), "beta {}", s.beta);
        assert!((3..=10).contains(&s.window) && (1..=6).contains(&s.threshold));
        assert!(s.threshold < s.window, "redrawn until valid");
        assert!((0.0..=0.5).contains(&s.pedal_noise));
        // humans.csv's values are the spec's.
        assert_eq!(d.values[col("window")], s.window.to_string());
        assert_eq!(d.values[col("beta")], s.beta.to_string());
        ahead += (d.values[col("merge")] == "ahead_at_end") as usize;
    }
    // Weights 2:1:1: ahead_at_end in half the draws (binomial s.d. 0.02 at n = 600).
    let share = ahead as f64 / n as f64;
    assert!((0.44..=0.56).contains(&share), "ahead_at_end share {share}");
}

#[test]
fn nested_sections_and_lists_are_drawn() {
    let p = Population::parse(SIM2).unwrap();
    assert!(p.columns.contains(&"adaptation.window".to_string()));
    assert!(
        p.columns
            .contains(&"driving.on_exploited.avoid".to_string())
    );
    let starts: std::collections::BTreeSet<String> = (0..200)
        .map(|h| {
            let d = p.draw(2, h).unwrap();
            d.values[p.columns.iter().position(|c| c == "driving.start").unwrap()].clone()
        })
        .collect();
    let expected: std::collections::BTreeSet<String> = ["avoid", "copy", "avoid+copy"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    assert_eq!(starts, expected);
}

#[test]
fn bad_populations_are_clear_errors() {
    let cases = [
        (
            "kind = \"role_switching\"\nbeta = { uniform = [2.0, 1.0] }\n",
            "a <= b",
        ),
        (
            "kind = \"role_switching\"\nwindow = { int = [3.5, 6] }\n",
            "two integers",
        ),
        (
            "kind = \"role_switching\"\nmerge = { choice = [\"cut_in\"], weights = [1, 2] }\n",
            "one non-negative number per choice",
        ),
        (
            "kind = \"role_switching\"\nbeta = { uniform = [1, 2], int = [1, 2] }\n",
            "no other keys",
        ),
        (
            "kind = \"role_switching\"\nwindow = { int = [3, 5] }\nthreshold = { int = [6, 9] }\n",
            "draws in a row were not valid",
        ),
        (
            "kind = \"role_switching\"\nbeta = { uniform = [0.5, 2.0] }\nbogus = 1\n",
            "unknown field",
        ),
    ];
    for (text, expected) in cases {
        let err = format!("{:#}", Population::parse(text).unwrap_err());
        assert!(
            err.contains(expected),
            "{text}: expected '{expected}' in: {err}"
        );
    }
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_influence-sim"))
}

fn simulate(extra: &[&str], out: &Path) {
    let pop = Path::new(env!("CARGO_MANIFEST_DIR")).join("humans/population_sim2.toml");
    let o = bin()
        .args(["simulate", "sim2", "--population"])
        .arg(&pop)
        .args([
            "--humans",
            "4",
            "--interactions",
            "3",
            "--envs",
            "robot",
            "--quiet",
        ])
        .args(["--queries", "20", "--particles", "20"])
        .args(extra)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn a_population_run_logs_every_drawn_human_and_shards_merge_to_it() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    simulate(&[], &whole);
    let humans = std::fs::read_to_string(whole.join("humans.csv")).unwrap();
    assert_eq!(humans.lines().count(), 1 + 4, "{humans}");
    assert!(humans.starts_with("human,adaptation.calm,"), "{humans}");
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(whole.join("run.json")).unwrap()).unwrap();
    assert_eq!(run["human_spec"], SIM2, "run.json keeps the population");
    assert!(whole.join("population/adaptation_window.png").is_file());

    let (a, b, merged) = (
        tmp.path().join("a"),
        tmp.path().join("b"),
        tmp.path().join("merged"),
    );
    simulate(&["--shard", "1/2"], &a);
    simulate(&["--shard", "2/2"], &b);
    let o = bin()
        .args(["simulate", "merge", "--inputs"])
        .args([&a, &b])
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["humans.csv", "interactions.csv"] {
        assert_eq!(
            std::fs::read_to_string(merged.join(f)).unwrap(),
            std::fs::read_to_string(whole.join(f)).unwrap(),
            "{f}"
        );
    }
    assert!(merged.join("population/adaptation_window.png").is_file());

    // --population and --human together are refused.
    let o = bin()
        .args([
            "simulate",
            "sim2",
            "--population",
            "x.toml",
            "--human",
            "y.toml",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}

/// The held-out populations (humans/heldout/) stay valid: they must run when it is their turn.
#[test]
fn the_held_out_populations_parse() {
    for f in ["population_sim1.toml", "population_sim2.toml"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("humans/heldout")
            .join(f);
        Population::load(&path).unwrap_or_else(|e| panic!("{}: {e:#}", path.display()));
    }
}

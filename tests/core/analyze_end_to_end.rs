//! End to end through the binary: record headless sessions, verify them with `replay`, analyze
//! a study folder and a single session; run `simulate` and analyze its output. Every file
//! `analyze` lists exists and reads back, and every plot is a non-blank PNG with data drawn.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_influence-sim");

/// Three conditions (so RM-ANOVA, Mauchly and Bonferroni pairs run), two environments, four
/// short trials per block (per-trial curves), a two-item survey after each condition, and a
/// demographics form with a number and a choice.
const PROTOCOL: &str = r#"
[study]
name = "e2e"
seed = 3

[defaults]
dt = 0.05
steps = 20
planning_period = 2

[counterbalance]
conditions = "latin_square"
blocks = "fixed"

[session]
countdown_s = 0.5

# Text answers ("yes"/"no") sit in surveys.csv beside the Likert numbers; analyze must tell them
# apart.
[demographics]
[[demographics.fields]]
id = "age"
text = "Age (years)"
kind = "number"
min = 18
max = 80
[[demographics.fields]]
id = "racing_games"
text = "Have you played racing video games?"
kind = "choice"
options = ["yes", "no"]

[[surveys]]
name = "after"
[[surveys.items]]
id = "predictable"
text = "The autonomous car's response was predictable."
left = "Strongly disagree"
right = "Strongly agree"
[[surveys.items]]
id = "change"
text = "I changed my inputs based on what the autonomous car was doing."
left = "Strongly disagree"
right = "Strongly agree"

[[conditions]]
name = "hold"
planner = "hold_lane"
survey = "after"
[[conditions.blocks]]
name = "hold_highway"
scene = "highway"
trials = 4
jitter = true
[[conditions.blocks]]
name = "hold_intersection"
scene = "intersection"
trials = 4
jitter = true

[[conditions]]
name = "noise"
planner = "noise"
survey = "after"
[[conditions.blocks]]
name = "noise_highway"
scene = "highway"
trials = 4
jitter = true
[[conditions.blocks]]
name = "noise_intersection"
scene = "intersection"
trials = 4
jitter = true

[[conditions]]
name = "stackelberg"
planner = "stackelberg"
survey = "after"
[[conditions.blocks]]
name = "stackelberg_highway"
scene = "highway"
trials = 4
jitter = true
[[conditions.blocks]]
name = "stackelberg_intersection"
scene = "intersection"
trials = 4
jitter = true
"#;

fn run(args: &[&str], paths: &[&Path]) -> Output {
    Command::new(BIN)
        .args(args)
        .args(paths)
        .output()
        .expect("the binary runs")
}

fn ok_json(args: &[&str], paths: &[&Path]) -> serde_json::Value {
    let out = run(args, paths);
    assert!(
        out.status.success(),
        "influence-sim {args:?} {paths:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "influence-sim {args:?}: stdout is not JSON ({e}): {}",
            String::from_utf8_lossy(&out.stdout)
        )
    })
}

/// A PNG that decodes, is a real figure's size, is not one flat colour, and has data drawn in
/// colour (the condition lines, bands and bars; axes and text are black or grey).
fn assert_plot(path: &Path) {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{} is not a PNG: {e}", path.display()))
        .to_rgb8();
    let (w, h) = img.dimensions();
    assert!(w >= 300 && h >= 200, "{} is {w}x{h}", path.display());
    let background = *img.get_pixel(0, 0);
    let total = (w * h) as usize;
    let differing = img.pixels().filter(|p| **p != background).count();
    let coloured = img
        .pixels()
        .filter(|p| {
            let (max, min) = (p.0.iter().max().unwrap(), p.0.iter().min().unwrap());
            max - min > 60
        })
        .count();
    assert!(
        differing * 100 > total,
        "{} is nearly blank ({differing} of {total} pixels drawn)",
        path.display()
    );
    assert!(
        coloured >= 200,
        "{} has no data drawn ({coloured} coloured pixels)",
        path.display()
    );
}

/// Runs `analyze DATA --out OUT` and checks every file it lists; returns the summary.
fn analyze(data: &Path, out: &Path) -> serde_json::Value {
    let summary = ok_json(&["analyze"], &[data, Path::new("--out"), out]);
    let files: Vec<String> = summary["files"]
        .as_array()
        .expect("analyze lists its files")
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .collect();
    for required in ["stats.json", "stats.csv", "report.md"] {
        assert!(
            files.contains(&required.to_string()),
            "{required} missing from {files:?}"
        );
    }
    for f in &files {
        let path = out.join(f);
        let len = std::fs::metadata(&path)
            .unwrap_or_else(|e| panic!("{} listed but not written: {e}", path.display()))
            .len();
        assert!(len > 0, "{} is empty", path.display());
        if f.ends_with(".png") {
            assert_plot(&path);
        }
    }
    // Nothing written that the summary does not list.
    let on_disk: BTreeSet<String> = std::fs::read_dir(out)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(on_disk, files.iter().cloned().collect::<BTreeSet<_>>());
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("stats.json")).unwrap()).unwrap();
    assert!(stats.is_object());
    let csv = std::fs::read_to_string(out.join("stats.csv")).unwrap();
    assert_eq!(
        csv.lines().next().unwrap(),
        "section,environment,measure,condition,comparison,index,statistic,value"
    );
    assert!(
        csv.lines().count() > 50,
        "stats.csv has only {} lines",
        csv.lines().count()
    );
    summary
}

/// A fresh working folder: a temp dir, or `$INFLUENCE_SIM_KEEP_E2E/<name>` (kept, to look at
/// the report and plots afterwards).
fn workdir(name: &str) -> (Option<tempfile::TempDir>, PathBuf) {
    match std::env::var_os("INFLUENCE_SIM_KEEP_E2E") {
        Some(root) => {
            let dir = PathBuf::from(root).join(name);
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            (None, dir)
        }
        None => {
            let tmp = tempfile::tempdir().unwrap();
            let dir = tmp.path().to_path_buf();
            (Some(tmp), dir)
        }
    }
}

fn sessions_under(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.join("manifest.json").is_file() {
            found.push(p);
        } else if p.is_dir() {
            found.extend(sessions_under(&p));
        }
    }
    found.sort();
    found
}

#[test]
fn headless_sessions_replay_exactly_and_analyze_into_a_report() {
    let (_keep, tmp) = workdir("study");
    let protocol = tmp.join("e2e.toml");
    std::fs::write(&protocol, PROTOCOL).unwrap();
    let data = tmp.join("data");
    for participant in ["P01", "P02", "P03", "P04"] {
        let report = ok_json(
            &[
                "headless",
                "--participant",
                participant,
                "--human",
                "lane_keeper",
                "--protocol",
            ],
            &[&protocol, Path::new("--out"), &data],
        );
        assert_eq!(report["trials_logged"], 24);
    }
    let sessions = sessions_under(&data);
    assert_eq!(sessions.len(), 4);
    // Freshly recorded sessions replay bit for bit (the golden logs check old recordings).
    for s in &sessions {
        let r = ok_json(&["replay"], &[s]);
        assert_eq!(
            (r["ok"].as_bool(), r["trials_checked"].as_u64()),
            (Some(true), Some(24))
        );
        assert_eq!(r["ticks_checked"], 24 * 20);
    }

    let study = data.join("e2e");
    let out = tmp.join("analysis_study");
    let summary = analyze(&study, &out);
    assert_eq!(summary["subjects"], 4);
    assert_eq!(summary["observations"], 4 * 24);
    assert_eq!(
        summary["conditions"],
        serde_json::json!(["hold", "noise", "stackelberg"])
    );
    let files = summary["files"].to_string();
    for plot in [
        "lane_progress.png",
        "human_score.png",
        "robot_first.png",
        "likert.png",
    ] {
        assert!(files.contains(plot), "{plot} missing: {files}");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for expected in [
        "## Environment: highway",
        "## Environment: intersection",
        "RM-ANOVA",
        "F(2, 6) = ",
        "Bonferroni",
        "predictable",
        "| Robot went first |",
        "## Participants",
        "| age | 4 | ",
        "| racing_games | 4 |",
    ] {
        assert!(report.contains(expected), "report.md lacks '{expected}'");
    }
    // Simulated ages are spread over the field's range, not one midpoint for everyone.
    assert!(!report.contains("± 0.0 (mean ± s.d.) |"), "{report}");

    // One session alone: one subject, so the tests are listed as not computed, but every file
    // is still written.
    let out = tmp.join("analysis_session");
    let summary = analyze(&sessions[0], &out);
    assert_eq!(summary["subjects"], 1);
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("not computed"), "{report}");
}

/// Runs `simulate ARGS --out <dir>/<name>` and `analyze` on its output; checks the report of a
/// comparison of `methods` methods over two humans. Returns the analyze summary.
fn simulate_and_analyze(
    dir: &Path,
    name: &str,
    args: &[&str],
    methods: usize,
) -> serde_json::Value {
    let sim_out = dir.join(name);
    let out = run(args, &[Path::new("--out"), &sim_out]);
    assert!(
        out.status.success(),
        "simulate {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(sim_out.join("interactions.csv").is_file());
    let analysis = dir.join(format!("analysis_{name}"));
    let summary = analyze(&sim_out, &analysis);
    assert_eq!(summary["subjects"], 2);
    let conditions = summary["conditions"].as_array().unwrap();
    assert_eq!(conditions.len(), methods, "{conditions:?}");
    let report = std::fs::read_to_string(analysis.join("report.md")).unwrap();
    assert!(report.contains("t(1) = "), "{report}");
    assert!(report.contains("Influence decay"), "{report}");
    summary
}

const TINY: [&str; 6] = ["--humans", "2", "--interactions", "4", "--seed", "5"];

/// `simulate sim1` at a tiny size, then `analyze`.
#[test]
fn a_simulate_sim1_output_analyzes_into_a_report() {
    let (_keep, tmp) = workdir("sim1");
    let args: Vec<&str> = ["simulate", "sim1", "--quiet"]
        .into_iter()
        .chain(TINY)
        .collect();
    let summary = simulate_and_analyze(&tmp, "sim1", &args, 2);
    let files = summary["files"].to_string();
    assert!(files.contains("lane_progress.png"), "{files}");
}

/// `simulate sim2` (all three environments) at a tiny size and small solver budgets, then
/// `analyze`: the success counts figure and the pooled environment appear.
#[test]
fn a_simulate_sim2_output_analyzes_into_a_report() {
    let (_keep, tmp) = workdir("sim2");
    let budgets = [
        "--queries",
        "50",
        "--particles",
        "50",
        "--depth",
        "2",
        "--quiet",
    ];
    let args: Vec<&str> = ["simulate", "sim2"]
        .into_iter()
        .chain(TINY)
        .chain(budgets)
        .collect();
    let summary = simulate_and_analyze(&tmp, "sim2", &args, 3);
    assert_eq!(
        summary["conditions"],
        serde_json::json!(["latent", "unified", "unified_known_gl"])
    );
    // Three conditions over two humans: the RM-ANOVA runs, its Huynh-Feldt epsilon cannot.
    let report = std::fs::read_to_string(tmp.join("analysis_sim2").join("report.md")).unwrap();
    assert!(report.contains("RM-ANOVA"), "{report}");
    assert!(
        report.contains("not computed (too few subjects)"),
        "{report}"
    );
    let envs = summary["environments"].to_string();
    for env in ["circle", "driving", "robot", "all environments"] {
        assert!(envs.contains(env), "{env} missing: {envs}");
    }
    let files = summary["files"].to_string();
    for plot in ["success_counts.png", "robot_reward.png"] {
        assert!(files.contains(plot), "{plot} missing: {files}");
    }
}

/// The entry of a stats.json list whose `key` is `name` (docs/analysis.md, "Output files":
/// lists of objects, each naming what it is for).
fn entry<'a>(list: &'a serde_json::Value, key: &str, name: &str) -> &'a serde_json::Value {
    list.as_array()
        .unwrap_or_else(|| panic!("{key}: not a list: {list}"))
        .iter()
        .find(|e| e[key] == name)
        .unwrap_or_else(|| panic!("no entry with {key} = {name}"))
}

#[test]
fn stats_json_reads_as_docs_analysis_md_describes_it() {
    let (_keep, dir) = workdir("stats_json");
    let protocol =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("study_protocols/workload_study.toml");
    let data = dir.join("data");
    let out = run(
        &[
            "headless",
            "--participants",
            "P01-P02",
            "--human",
            "lane_keeper",
            "--planner",
        ],
        &[
            Path::new("hold_lane"),
            Path::new("--protocol"),
            &protocol,
            Path::new("--out"),
            &data,
            Path::new("--quiet"),
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let analysis = dir.join("analysis");
    analyze(&data.join("workload_study"), &analysis);
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(analysis.join("stats.json")).unwrap())
            .unwrap();
    let highway = entry(&stats["results"], "environment", "highway");
    let lp = entry(&highway["measures"], "measure", "lane_progress");
    for field in [
        "per_interaction",
        "overall",
        "per_subject_total",
        "comparison",
        "decay",
    ] {
        assert!(!lp[field].is_null(), "lane_progress has no {field}");
    }
    for (list, key) in [
        ("likert", "item"),
        ("sliders", "item"),
        ("choices", "item"),
        ("tlx", "tlx"),
    ] {
        let first = &stats[list][0];
        assert!(first[key].is_string(), "{list}[0].{key}: {first}");
    }
    let tlx = &stats["tlx"][0];
    for field in ["raw", "weighted", "subscales", "weights"] {
        assert!(!tlx[field].is_null(), "tlx has no {field}");
    }
    // Free text is counted here; the answers stay in surveys.csv.
    assert!(
        stats["text_answers"].as_u64().is_some_and(|n| n > 0),
        "{}",
        stats["text_answers"]
    );
    assert!(stats["missing_values"].is_object());
}

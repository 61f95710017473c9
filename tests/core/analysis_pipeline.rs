//! The `analyze` pipeline end to end: synthetic trials.csv / surveys.csv / interactions.csv in a
//! temp dir, the real loader, statistics, report and plots, and checks that every file is written
//! and that stats.json holds the numbers a direct computation gives.

use influence_sim::analysis::analyze::{self, LikertTest, Options};
use serde_json::Value;
use statrs::distribution::{ContinuousCDF, StudentsT};
use std::fmt::Write as _;
use std::path::Path;

// --- direct computations (independent of the library) -----------------------------------

fn mean(xs: &[f64]) -> f64 {
    xs.iter().sum::<f64>() / xs.len() as f64
}

fn se(xs: &[f64]) -> f64 {
    let m = mean(xs);
    let var = xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (xs.len() - 1) as f64;
    (var / xs.len() as f64).sqrt()
}

/// (t, df, two-sided p) of the paired t-test of a - b.
fn paired(a: &[f64], b: &[f64]) -> (f64, f64, f64) {
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let t = mean(&d) / se(&d);
    let df = (d.len() - 1) as f64;
    let p = 2.0 * StudentsT::new(0.0, 1.0, df).unwrap().sf(t.abs());
    (t, df, p)
}

#[track_caller]
fn close(got: &Value, want: f64) {
    let got = got
        .as_f64()
        .unwrap_or_else(|| panic!("not a number: {got}"));
    assert!(
        (got - want).abs() <= 1e-9 * want.abs().max(1.0),
        "got {got}, want {want}"
    );
}

fn find<'a>(list: &'a Value, key: &str, value: &str) -> &'a Value {
    list.as_array()
        .unwrap()
        .iter()
        .find(|v| v[key] == value)
        .unwrap_or_else(|| panic!("no {key} = {value} in {list}"))
}

fn measure<'a>(stats: &'a Value, env: &str, m: &str) -> &'a Value {
    find(
        &find(&stats["results"], "environment", env)["measures"],
        "measure",
        m,
    )
}

/// The PNG decodes, has the expected size range and is not blank: many colours and a fair
/// share of non-white pixels.
fn assert_png_readable(path: &Path) {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8();
    assert!(
        img.width() >= 400 && img.height() >= 300,
        "{}",
        path.display()
    );
    let mut colours = std::collections::BTreeSet::new();
    let mut non_white = 0usize;
    for p in img.pixels() {
        colours.insert(p.0);
        if p.0 != [255, 255, 255] {
            non_white += 1;
        }
    }
    let share = non_white as f64 / (img.width() * img.height()) as f64;
    assert!(
        colours.len() > 20,
        "{}: only {} colours",
        path.display(),
        colours.len()
    );
    assert!(
        (0.02..0.9).contains(&share),
        "{}: {share} of pixels non-white",
        path.display()
    );
}

/// A figure's SVG and PDF beside its PNG: an SVG of the PNG's size holding filled glyph outlines
/// (the text) and lines, and a PDF whose page is the same figure at 150 px per inch.
#[track_caller]
fn assert_vector_copies(png: &Path) {
    let svg = std::fs::read_to_string(png.with_extension("svg")).expect("an SVG beside the PNG");
    let (w, h) = image::image_dimensions(png).unwrap();
    assert!(
        svg.contains(&format!("width=\"{w}\" height=\"{h}\"")),
        "{}",
        png.display()
    );
    assert!(
        svg.contains("<polyline") && svg.contains("<path d=\"M"),
        "lines and text"
    );
    assert!(svg.trim_end().ends_with("</svg>"));
    let pdf = std::fs::read(png.with_extension("pdf")).expect("a PDF beside the PNG");
    assert!(pdf.starts_with(b"%PDF-1.4") && pdf.ends_with(b"%%EOF\n"));
    let text = String::from_utf8_lossy(&pdf);
    let media = text.split("/MediaBox [0 0 ").nth(1).expect("a page size");
    let width: f64 = media.split(' ').next().unwrap().parse().unwrap();
    assert!(
        (width - w as f64 * 72.0 / 150.0).abs() < 0.01,
        "{width} pt for {w} px"
    );
}

fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn csv_value(path: &Path, section: &str, env: &str, measure: &str, stat: &str) -> f64 {
    let mut rdr = csv::Reader::from_path(path).unwrap();
    for row in rdr.records() {
        let row = row.unwrap();
        if &row[0] == section && &row[1] == env && &row[2] == measure && &row[6] == stat {
            return row[7].parse().unwrap();
        }
    }
    panic!("no {section}/{env}/{measure}/{stat} row in stats.csv");
}

// --- a `simulate` output ------------------------------------------------------------------

const METHODS: [&str; 2] = ["Stackelberg", "Unified"];
const ENVS: [&str; 2] = ["highway", "intersection"];
const HUMANS: usize = 8;
const INTERACTIONS: i64 = 12;

fn sim_lane_progress(h: usize, m: usize, e: usize, i: i64) -> f64 {
    let (h, i) = (h as f64, i as f64);
    30.0 + 3.0 * (1.7 * h + e as f64).sin()
        + if m == 0 { 0.4 * i } else { 0.05 * i }
        + (2.3 * h + 0.7 * i + m as f64).cos()
}

fn sim_success(h: usize, m: usize, e: usize, i: i64) -> bool {
    ((h * 7 + m * 5 + e * 3 + i as usize) % 10) < if m == 0 { 3 } else { 6 }
}

fn write_simulation(dir: &Path) {
    let mut s = String::from(
        "human,method,environment,interaction,lane_progress,collisions,robot_reward,success,\
         true_z,true_phi,belief_true_phi\n",
    );
    for h in 0..HUMANS {
        for (m, method) in METHODS.iter().enumerate() {
            for (e, env) in ENVS.iter().enumerate() {
                for i in 1..=INTERACTIONS {
                    let lp = sim_lane_progress(h, m, e, i);
                    let col = u8::from((h + i as usize + m).is_multiple_of(4));
                    let _ = writeln!(
                        s,
                        "h{h},{method},{env},{i},{lp},{col},{},{},0,1,0.5",
                        -lp - 10.0 * f64::from(col),
                        sim_success(h, m, e, i)
                    );
                }
            }
        }
    }
    std::fs::write(dir.join("interactions.csv"), s).unwrap();
}

/// Per-human means of lane progress in one environment for one method.
fn sim_subject_means(m: usize, e: usize) -> Vec<f64> {
    (0..HUMANS)
        .map(|h| {
            mean(
                &(1..=INTERACTIONS)
                    .map(|i| sim_lane_progress(h, m, e, i))
                    .collect::<Vec<_>>(),
            )
        })
        .collect()
}

#[test]
fn simulation_output_gives_every_file_and_the_direct_numbers() {
    let tmp = tempfile::tempdir().unwrap();
    write_simulation(tmp.path());
    let out = tmp.path().join("out");
    let options = Options {
        out: out.clone(),
        decay_k: 2,
        likert_test: LikertTest::Both,
        skip_bad_rows: false,
        power: false,
        selection: Default::default(),
    };
    analyze::run(tmp.path(), &options).unwrap();
    for f in [
        "stats.json",
        "stats.csv",
        "report.md",
        "lane_progress.png",
        "collisions.png",
        "robot_reward.png",
        "success.png",
        "success_counts.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
        if f.ends_with(".png") {
            assert_vector_copies(&out.join(f));
        }
    }
    assert!(
        !out.join("likert.png").exists(),
        "no surveys, no Likert plot"
    );
    let stats = read_json(&out.join("stats.json"));
    assert_eq!(stats["kind"], "simulation");
    assert_eq!(stats["subjects"].as_array().unwrap().len(), HUMANS);

    // Overall means and the paired tests, per environment.
    for (e, env) in ENVS.iter().enumerate() {
        let lp = measure(&stats, env, "lane_progress");
        let (a, b) = (sim_subject_means(0, e), sim_subject_means(1, e));
        let stack = find(&lp["overall"], "condition", "Stackelberg");
        close(&stack["mean"], mean(&a));
        close(&stack["se"], se(&a));
        let (t, df, p) = paired(&a, &b);
        let pt = &lp["comparison"]["paired_t"];
        assert_eq!(pt["comparison"], "Stackelberg - Unified");
        close(&pt["test"]["t"], t);
        close(&pt["test"]["df"], df);
        close(&pt["test"]["p"], p);
        assert!(lp["comparison"]["wilcoxon"]["v"].is_number());
        assert!(
            lp["comparison"]["rm_anova"].is_null(),
            "two conditions: t, not ANOVA"
        );
        // The same number in the tidy CSV.
        let csv_t = csv_value(
            &out.join("stats.csv"),
            "paired_t",
            env,
            "lane_progress",
            "t",
        );
        assert!((csv_t - t).abs() < 1e-9 * t.abs());
    }

    // One interaction's mean and s.e. across humans.
    let lp = measure(&stats, "intersection", "lane_progress");
    let at5: Vec<f64> = (0..HUMANS).map(|h| sim_lane_progress(h, 1, 1, 5)).collect();
    let row = lp["per_interaction"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["condition"] == "Unified" && r["index"] == 5)
        .unwrap();
    close(&row["mean"], mean(&at5));
    close(&row["se"], se(&at5));

    // First 2 vs last 2 interactions for Stackelberg on the highway.
    let first: Vec<f64> = (0..HUMANS)
        .map(|h| (sim_lane_progress(h, 0, 0, 1) + sim_lane_progress(h, 0, 0, 2)) / 2.0)
        .collect();
    let last: Vec<f64> = (0..HUMANS)
        .map(|h| (sim_lane_progress(h, 0, 0, 11) + sim_lane_progress(h, 0, 0, 12)) / 2.0)
        .collect();
    let (t, _, p) = paired(&first, &last);
    let decay = find(
        &measure(&stats, "highway", "lane_progress")["decay"],
        "condition",
        "Stackelberg",
    );
    close(&decay["t"]["t"], t);
    close(&decay["t"]["p"], p);
    close(&decay["first_mean"], mean(&first));

    // Success counts per human (simulation 2's measure): totals, not means.
    let totals: Vec<f64> = (0..HUMANS)
        .map(|h| {
            (1..=INTERACTIONS)
                .filter(|&i| sim_success(h, 1, 0, i))
                .count() as f64
        })
        .collect();
    let s = find(
        &measure(&stats, "highway", "success")["per_subject_total"],
        "condition",
        "Unified",
    );
    close(&s["mean"], mean(&totals));

    // The pooled environment averages the two environments per human and interaction.
    let pooled: Vec<f64> = (0..HUMANS)
        .map(|h| {
            mean(
                &(1..=INTERACTIONS)
                    .map(|i| (sim_lane_progress(h, 0, 0, i) + sim_lane_progress(h, 0, 1, i)) / 2.0)
                    .collect::<Vec<_>>(),
            )
        })
        .collect();
    let all = find(
        &measure(&stats, "all environments", "lane_progress")["overall"],
        "condition",
        "Stackelberg",
    );
    close(&all["mean"], mean(&pooled));

    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("## Environment: highway"));
    assert!(report.contains("Paired t (Stackelberg − Unified), n = 8 | t(7) = "));
    assert!(report.contains("![success_counts.png](success_counts.png)"));
    for png in stats["plots"].as_array().unwrap() {
        assert_png_readable(&out.join(png.as_str().unwrap()));
    }
}

// --- study sessions -----------------------------------------------------------------------

const CONDITIONS: [&str; 3] = ["Noise", "Stackelberg", "Unified"];
const PARTICIPANTS: usize = 5;
const TRIALS: i64 = 6;

fn study_lane_progress(p: usize, c: usize, t: i64) -> f64 {
    let base = [38.0, 40.0, 31.0][c];
    base + 2.0 * (p as f64 * 1.3).sin()
        + 0.3 * t as f64
        + 1.5 * (p as f64 * (1.0 + c as f64) + 0.9 * t as f64).sin()
}

fn likert(p: usize, c: usize, item: usize) -> f64 {
    (1 + (p * 3 + c * 2 + item * 5 + [1, 3, 0][c]) % 7) as f64
}

/// data/driving/P<p>/<session>/trials.csv and surveys.csv; participant 2's trials are split
/// over two sessions (a resumed session); one aborted trial carries an absurd value.
fn write_study(root: &Path) {
    let header = "participant,session,block,condition,environment,trial_in_block,trial_overall,\
                  seed,status,lane_progress,collisions,robot_reward,human_score,min_distance,\
                  off_road_ticks,planner_overruns,notes\n";
    for p in 0..PARTICIPANTS {
        let sessions: &[&str] = if p == 2 { &["s1", "s2"] } else { &["s1"] };
        for (si, session) in sessions.iter().enumerate() {
            let dir = root.join(format!("driving/P{p}/2026-12-14T10-0{p}-0{si}"));
            std::fs::create_dir_all(&dir).unwrap();
            let mut trials = header.to_string();
            let mut n = 0;
            for (c, cond) in CONDITIONS.iter().enumerate() {
                if sessions.len() == 2 && (c < 2) != (si == 0) {
                    continue; // P2: first two conditions in s1, the last in s2
                }
                for t in 1..=TRIALS {
                    n += 1;
                    let lp = study_lane_progress(p, c, t);
                    let _ = writeln!(
                        trials,
                        "P{p},{session},{c},{cond},highway,{t},{n},{},completed,{lp},{},{},{},2.5,0,0,ok",
                        100 + n,
                        (p + t as usize) % 3,
                        -lp,
                        lp - 5.0
                    );
                }
                if p == 1 && c == 1 {
                    let _ = writeln!(
                        trials,
                        "P{p},{session},{c},{cond},highway,3,{n},9,aborted,9999,0,0,0,0,0,0,aborted"
                    );
                }
            }
            std::fs::write(dir.join("trials.csv"), trials).unwrap();
            let mut surveys =
                String::from("participant,session,block,condition,item,response,response_time_s\n");
            for (c, cond) in CONDITIONS.iter().enumerate() {
                if sessions.len() == 2 && (c < 2) != (si == 0) {
                    continue;
                }
                for (i, item) in ["predictable", "change"].iter().enumerate() {
                    let _ = writeln!(
                        surveys,
                        "P{p},{session},{c},{cond},{item},{},3.2",
                        likert(p, c, i)
                    );
                }
            }
            std::fs::write(dir.join("surveys.csv"), surveys).unwrap();
        }
    }
}

fn study_subject_means(c: usize) -> Vec<f64> {
    (0..PARTICIPANTS)
        .map(|p| {
            mean(
                &(1..=TRIALS)
                    .map(|t| study_lane_progress(p, c, t))
                    .collect::<Vec<_>>(),
            )
        })
        .collect()
}

#[test]
fn study_folder_gives_rm_anova_bonferroni_and_likert() {
    let tmp = tempfile::tempdir().unwrap();
    write_study(tmp.path());
    let out = tmp.path().join("analysis-out");
    let options = Options {
        out: out.clone(),
        decay_k: 1,
        likert_test: LikertTest::Both,
        skip_bad_rows: false,
        power: false,
        selection: influence_sim::analysis::sources::Selection {
            pool: true, // P2 ran its conditions in two sessions: pooled on purpose.
            ..Default::default()
        },
    };
    analyze::run(tmp.path(), &options).unwrap();
    for f in [
        "stats.json",
        "stats.csv",
        "report.md",
        "lane_progress.png",
        "likert.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let stats = read_json(&out.join("stats.json"));
    assert_eq!(stats["kind"], "study");
    assert_eq!(stats["skipped_rows"], 1, "the aborted trial is skipped");
    assert_eq!(
        stats["files"].as_array().unwrap().len(),
        12,
        "6 sessions x 2 files"
    );
    assert_eq!(stats["environments"], serde_json::json!(["highway"]));

    let lp = measure(&stats, "highway", "lane_progress");
    let cols: Vec<Vec<f64>> = (0..3).map(study_subject_means).collect();
    // The aborted 9999 would move this mean far away.
    close(
        &find(&lp["overall"], "condition", "Stackelberg")["mean"],
        mean(&cols[1]),
    );

    // RM-ANOVA F by hand: SS_condition and SS_error of the subjects x conditions matrix.
    let n = PARTICIPANTS as f64;
    let grand = mean(&cols.concat());
    let ss_cond: f64 = cols.iter().map(|c| n * (mean(c) - grand).powi(2)).sum();
    let ss_subj: f64 = (0..PARTICIPANTS)
        .map(|p| 3.0 * (mean(&[cols[0][p], cols[1][p], cols[2][p]]) - grand).powi(2))
        .sum();
    let ss_total: f64 = cols.concat().iter().map(|x| (x - grand).powi(2)).sum();
    let ss_err = ss_total - ss_cond - ss_subj;
    let f = (ss_cond / 2.0) / (ss_err / 8.0);
    let a = &lp["comparison"]["rm_anova"];
    close(&a["f"], f);
    close(&a["df1"], 2.0);
    close(&a["df2"], 8.0);
    assert!(a["sphericity"]["w"].is_number());
    assert!(
        lp["comparison"]["paired_t"].is_null(),
        "three conditions: ANOVA, not t"
    );

    // Bonferroni pairs: three, each p multiplied by 3.
    let pairs = lp["comparison"]["pairwise"].as_array().unwrap();
    assert_eq!(pairs.len(), 3);
    let (t, _, p) = paired(&cols[1], &cols[2]);
    let su = find(
        &lp["comparison"]["pairwise"],
        "comparison",
        "Stackelberg - Unified",
    );
    close(&su["test"]["t"], t);
    close(&su["p_bonferroni"], (3.0 * p).min(1.0));

    // Likert: per-condition means across participants, Friedman and RM-ANOVA both present.
    let item = find(&stats["likert"], "item", "change");
    let want: Vec<f64> = (0..PARTICIPANTS).map(|p| likert(p, 2, 1)).collect();
    close(
        &find(&item["summary"], "condition", "Unified")["mean"],
        mean(&want),
    );
    assert!(item["comparison"]["friedman"]["chi2"].is_number());
    assert!(item["comparison"]["rm_anova"]["f"].is_number());

    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("RM-ANOVA (Noise, Stackelberg, Unified), n = 5 | F("));
    assert!(report.contains("## Likert items (1-7)"));
    assert!(report.contains("| change | Friedman | χ²(2) = "));
    for png in stats["plots"].as_array().unwrap() {
        assert_png_readable(&out.join(png.as_str().unwrap()));
    }
}

#[test]
fn likert_test_option_selects_the_omnibus_test() {
    let tmp = tempfile::tempdir().unwrap();
    write_study(tmp.path());
    let options = Options {
        out: tmp.path().join("o"),
        decay_k: 1,
        likert_test: LikertTest::Friedman,
        skip_bad_rows: false,
        power: false,
        selection: influence_sim::analysis::sources::Selection {
            pool: true, // P2 ran its conditions in two sessions: pooled on purpose.
            ..Default::default()
        },
    };
    let a = analyze::run(tmp.path(), &options).unwrap();
    assert!(a.likert.iter().all(|i| i.comparison.friedman.is_some()));
    assert!(a.likert.iter().all(|i| i.comparison.rm_anova.is_none()));
}

// --- the command line ---------------------------------------------------------------------

fn bin() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_influence-sim"))
}

#[test]
fn cli_analyses_one_session_folder_into_its_analysis_folder() {
    let tmp = tempfile::tempdir().unwrap();
    write_study(tmp.path());
    let session = tmp.path().join("driving/P0/2026-12-14T10-00-00");
    let output = bin().arg("analyze").arg(&session).output().unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let summary: Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(summary["subjects"], 1);
    assert_eq!(summary["observations"], 3 * TRIALS);
    let out = session.join("analysis");
    for f in summary["files"].as_array().unwrap() {
        assert!(out.join(f.as_str().unwrap()).is_file(), "{f} missing");
    }
    // One participant: no paired test is possible, and the report says so instead of failing.
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("(not computed)"), "{report}");
}

#[test]
fn cli_explains_a_folder_without_data() {
    let tmp = tempfile::tempdir().unwrap();
    let output = bin().arg("analyze").arg(tmp.path()).output().unwrap();
    assert_eq!(output.status.code(), Some(1));
    let err = String::from_utf8_lossy(&output.stderr);
    assert!(err.contains("no trials.csv or interactions.csv"), "{err}");
}

#[test]
fn a_missing_column_is_named_in_the_error() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(
        tmp.path().join("interactions.csv"),
        "human,environment,interaction,lane_progress\nh0,highway,1,3.0\n",
    )
    .unwrap();
    let options = Options {
        out: tmp.path().join("o"),
        decay_k: 1,
        likert_test: LikertTest::Both,
        skip_bad_rows: false,
        power: false,
        selection: Default::default(),
    };
    let err = analyze::run(tmp.path(), &options).unwrap_err();
    assert!(
        format!("{err:#}").contains("no `condition` or `method` column"),
        "{err:#}"
    );
    std::fs::write(
        tmp.path().join("interactions.csv"),
        "human,method,environment,interaction,lane_progress\nh0,A,highway,1,fast\n",
    )
    .unwrap();
    let err = analyze::run(tmp.path(), &options).unwrap_err();
    assert!(
        format!("{err:#}").contains("line 2: `lane_progress` is not a finite number"),
        "{err:#}"
    );
}

#[test]
fn figures_and_the_report_use_the_protocols_display_names() {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("tests/fixtures/protocols/small.toml"))
        .unwrap()
        .replace(
            "name = \"cruise\"\n",
            "name = \"cruise\"\nlabel = \"Cruising car\"\n",
        )
        .replace(
            "id = \"predictable\"\n",
            "id = \"predictable\"\nshort = \"Predictable\"\n",
        );
    assert!(text.contains("Cruising car") && text.contains("short ="));
    let tmp = tempfile::tempdir().unwrap();
    let protocol = tmp.path().join("labelled.toml");
    std::fs::write(&protocol, text).unwrap();
    for id in ["P01", "P02"] {
        influence_sim::study::headless::run(&influence_sim::study::headless::HeadlessOptions {
            protocol: protocol.clone(),
            participant: id.into(),
            human: "lane_keeper".into(),
            out: tmp.path().join("data"),
            seed: None,
            planner: None,
            new_session: false,
            population: None,
        })
        .unwrap();
    }
    let out = tmp.path().join("analysis");
    let a = analyze::run(
        &tmp.path().join("data"),
        &Options {
            out: out.clone(),
            decay_k: 1,
            likert_test: LikertTest::Both,
            skip_bad_rows: false,
            power: false,
            selection: Default::default(),
        },
    )
    .unwrap();
    assert_eq!(a.display.condition("cruise"), "Cruising car");
    assert_eq!(a.display.item("predictable"), "Predictable");
    assert_eq!(a.display.item("change"), "change", "no short: the id");
    assert!(
        a.conditions.contains(&"cruise".to_string()),
        "the data keep the name"
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("Cruising car"), "{report}");
    assert!(report.contains("| Predictable |"), "{report}");
}

#[test]
fn a_five_point_survey_is_drawn_on_its_scale_and_off_scale_answers_are_reported() {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("tests/fixtures/protocols/small.toml"))
        .unwrap()
        .replace("name = \"after\"\n", "name = \"after\"\nscale = 5\n");
    assert!(text.contains("scale = 5"));
    let tmp = tempfile::tempdir().unwrap();
    let protocol = tmp.path().join("five.toml");
    std::fs::write(&protocol, text).unwrap();
    let mut dirs = Vec::new();
    for id in ["P01", "P02"] {
        let r =
            influence_sim::study::headless::run(&influence_sim::study::headless::HeadlessOptions {
                protocol: protocol.clone(),
                participant: id.into(),
                human: "lane_keeper".into(),
                out: tmp.path().join("data"),
                seed: None,
                planner: None,
                new_session: false,
                population: None,
            })
            .unwrap();
        dirs.push(r.session_dir);
    }
    // One answer edited to 9, outside the 5-point scale.
    let surveys = dirs[0].join("surveys.csv");
    let csv = std::fs::read_to_string(&surveys).unwrap();
    let mut lines: Vec<String> = csv.lines().map(str::to_string).collect();
    let row = lines
        .iter()
        .position(|l| l.contains(",predictable,"))
        .expect("a predictable answer");
    let mut cells: Vec<String> = lines[row].split(',').map(str::to_string).collect();
    cells[6] = "9".into();
    lines[row] = cells.join(",");
    std::fs::write(&surveys, lines.join("\n") + "\n").unwrap();
    let out = tmp.path().join("analysis");
    let a = analyze::run(
        &tmp.path().join("data"),
        &Options {
            out: out.clone(),
            decay_k: 1,
            likert_test: LikertTest::Both,
            skip_bad_rows: false,
            power: false,
            selection: Default::default(),
        },
    )
    .unwrap();
    assert_eq!(a.display.scale("predictable"), 5);
    assert_eq!(a.likert_off_scale, 1);
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("## Likert items (1-5)"), "{report}");
    assert!(report.contains("**1 response lies outside"), "{report}");
}

/// `--power` on a pilot: every comparison gets a row in power.csv, stats.json and report.md; a
/// paired test's d_z is its t over sqrt(n), and its sample sizes are those of the power formula
/// (itself checked against statsmodels in analysis_power.rs); the ANOVA gets an f; the pairs are
/// planned at the Bonferroni alpha.
#[test]
fn power_from_a_pilot_is_written_for_every_comparison() {
    use influence_sim::analysis::stats::power::{paired_t_power, plan};
    let tmp = tempfile::tempdir().unwrap();
    write_simulation(tmp.path());
    let out = tmp.path().join("out");
    let options = Options {
        out: out.clone(),
        decay_k: 2,
        likert_test: LikertTest::Both,
        skip_bad_rows: false,
        power: true,
        selection: Default::default(),
    };
    analyze::run(tmp.path(), &options).unwrap();
    let stats = read_json(&out.join("stats.json"));
    let rows = stats["power"].as_array().expect("stats.json has power");
    let env = ENVS[0];
    let row = rows
        .iter()
        .find(|r| r["environment"] == env && r["measure"] == "lane_progress")
        .expect("a lane-progress row");
    assert_eq!(row["test"], "paired t");
    let (t, _, _) = paired(&sim_subject_means(1, 0), &sim_subject_means(0, 0));
    let d_z = row["effect_size"].as_f64().unwrap();
    assert!(
        (d_z.abs() - t.abs() / (HUMANS as f64).sqrt()).abs() < 1e-9,
        "{d_z} vs t {t}"
    );
    let want = plan(d_z, HUMANS, 0.05, |n| paired_t_power(d_z, n, 0.05));
    assert_eq!(row["n_pilot"], HUMANS);
    assert_eq!(row["n_for_80"].as_u64().map(|n| n as usize), want.n_for_80);
    assert_eq!(row["n_for_90"].as_u64().map(|n| n as usize), want.n_for_90);

    let csv = std::fs::read_to_string(out.join("power.csv")).unwrap();
    assert_eq!(
        csv.lines().count(),
        rows.len() + 1,
        "a header and one line a row"
    );
    assert!(csv.starts_with("environment,measure,test,comparison,effect,effect_size,alpha,"));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("## Power from this pilot"));

    // Three conditions: an RM-ANOVA f and Bonferroni pairs at .05 / 3.
    let tmp = tempfile::tempdir().unwrap();
    write_study(tmp.path());
    let out = tmp.path().join("out");
    analyze::run(
        tmp.path(),
        &Options {
            out: out.clone(),
            // P2 ran its conditions in two sessions: pooled on purpose.
            selection: influence_sim::analysis::sources::Selection {
                pool: true,
                ..Default::default()
            },
            ..options
        },
    )
    .unwrap();
    let stats = read_json(&out.join("stats.json"));
    let rows = stats["power"].as_array().unwrap();
    let lp: Vec<&Value> = rows
        .iter()
        .filter(|r| r["measure"] == "lane_progress")
        .collect();
    let anova = lp
        .iter()
        .find(|r| r["test"] == "RM-ANOVA")
        .expect("an ANOVA row");
    assert_eq!(anova["effect"], "f");
    assert!(anova["effect_size"].as_f64().unwrap() > 0.0);
    let pairs: Vec<_> = lp
        .iter()
        .filter(|r| r["test"] == "pairwise t (Bonferroni)")
        .collect();
    assert_eq!(pairs.len(), 3);
    assert!(
        pairs
            .iter()
            .all(|r| (r["alpha"].as_f64().unwrap() - 0.05 / 3.0).abs() < 1e-12)
    );
    assert!(
        rows.iter()
            .any(|r| r["measure"].as_str().unwrap().starts_with("likert:"))
    );
}

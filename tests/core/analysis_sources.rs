//! `analyze` never mixes what differs (issue 36, items 5-6): several studies, several versions
//! of a protocol, several completed sessions of one participant are refused unless the
//! researcher says `--pool` (or `--latest`); unfinished sessions and exclusions are left out of
//! every table, demographics included; report.md opens with what was analysed. Through the
//! binary, on real headless sessions.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_influence-sim");

fn small() -> String {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/protocols/small.toml");
    std::fs::read_to_string(p).unwrap()
}

fn headless(protocol: &Path, participant: &str, out: &Path, extra: &[&str]) {
    let o = Command::new(BIN)
        .args(["headless", "--protocol"])
        .arg(protocol)
        .args([
            "--participant",
            participant,
            "--human",
            "lane_keeper",
            "--out",
        ])
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// A headless pilot of participants P01-P04 of `protocol` in one command, all lane keepers.
fn pilot(protocol: &Path, out: &Path) {
    let o = Command::new(BIN)
        .args(["headless", "--protocol"])
        .arg(protocol)
        .args([
            "--participants",
            "P01-P04",
            "--human",
            "lane_keeper",
            "--quiet",
            "--out",
        ])
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn analyze(dir: &Path, out: &Path, extra: &[&str]) -> Output {
    Command::new(BIN)
        .arg("analyze")
        .arg(dir)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

fn refused(o: &Output, says: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains(says), "expected '{says}' in: {err}");
}

fn stats(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("stats.json")).unwrap()).unwrap()
}

fn subjects(out: &Path) -> Vec<String> {
    stats(out)["subjects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().to_string())
        .collect()
}

#[test]
fn two_studies_are_refused_unless_pooled_and_then_kept_apart() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let a = tmp.path().join("small.toml");
    let b = tmp.path().join("other.toml");
    // Latent keeps a belief: pooled subjects (study/participant) get belief figures too.
    let latent = small().replace("planner = \"hold_lane\"", "planner = \"latent\"");
    std::fs::write(&a, &latent).unwrap();
    std::fs::write(&b, latent.replace("name = \"small\"", "name = \"other\"")).unwrap();
    headless(&a, "P01", &data, &[]);
    headless(&a, "P02", &data, &[]);
    headless(&b, "P01", &data, &[]);
    let out = tmp.path().join("analysis");
    refused(&analyze(&data, &out, &[]), "2 studies (other, small)");
    let o = analyze(&data, &out, &["--pool"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(subjects(&out), ["other/P01", "small/P01", "small/P02"]);
    assert!(
        out.join("belief_phi_other_P01.png").is_file(),
        "a file, not a folder per study"
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("Study `other`") && report.contains("Study `small`"),
        "{report}"
    );
    assert!(report.contains("3 participants, 3 sessions"), "{report}");
    assert!(report.contains("simulated participants only"), "{report}");
    // One study's folder alone needs nothing.
    let o = analyze(&data.join("small"), &out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(subjects(&out), ["P01", "P02"]);
}

#[test]
fn repeated_sessions_versions_unfinished_and_exclusions() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let p = tmp.path().join("small.toml");
    std::fs::write(&p, small()).unwrap();
    headless(&p, "P01", &data, &[]);
    headless(&p, "P02", &data, &[]);
    headless(&p, "P01", &data, &["--new-session"]);
    let study = data.join("small");
    let out = tmp.path().join("analysis");
    refused(
        &analyze(&study, &out, &[]),
        "more than one completed session",
    );
    let o = analyze(&study, &out, &["--latest"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = stats(&out);
    assert_eq!(s["sources"]["sessions"].as_array().unwrap().len(), 2);
    let excluded = s["sources"]["excluded"].as_array().unwrap();
    assert_eq!(excluded.len(), 1);
    assert_eq!(excluded[0]["participant"], "P01");
    assert!(excluded[0]["reason"].as_str().unwrap().contains("--latest"));

    // An unfinished session (a participant who stopped after the demographics) is left out of
    // every table: the age row counts only the two who finished.
    let mut s = influence_sim::study::session::Session::create(
        &influence_sim::study::session::NewSession {
            out_root: data.clone(),
            protocol_path: p.clone(),
            participant: "P03".into(),
            ..Default::default()
        },
        Box::new(influence_sim::study::robot::SyncFactory),
    )
    .unwrap();
    use influence_sim::study::session::Input;
    s.handle(
        1.0,
        Input::DemographicsSet {
            field: 0,
            value: "40".into(),
        },
    );
    s.handle(
        1.5,
        Input::DemographicsSet {
            field: 1,
            value: "left".into(),
        },
    );
    s.handle(2.0, Input::DemographicsSubmit);
    drop(s);
    let o = analyze(&study, &out, &["--latest"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let st = stats(&out);
    assert_eq!(subjects(&out), ["P01", "P02"]);
    let age = st["demographics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["item"] == "age")
        .expect("an age row");
    assert_eq!(age["n"], 2, "the unfinished P03 is not counted: {age}");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("P03, session") && report.contains("unfinished"),
        "{report}"
    );

    // Exclusions, from the flag and from a file, with the reason the report gives.
    let o = analyze(&study, &out, &["--latest", "--exclude", "P02"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(subjects(&out), ["P01"]);
    let file = tmp.path().join("excl.csv");
    std::fs::write(&file, "participant,reason\nP01,fell asleep\n").unwrap();
    let o = analyze(
        &study,
        &out,
        &["--latest", "--exclusions", file.to_str().unwrap()],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(subjects(&out), ["P02"]);
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("excluded: fell asleep"), "{report}");
    refused(
        &analyze(&study, &out, &["--latest", "--exclude", "P99"]),
        "P99",
    );

    // Another version of the protocol (its file edited between participants).
    std::fs::write(&p, small().replace("trials = 5", "trials = 4")).unwrap();
    headless(&p, "P04", &data, &[]);
    refused(
        &analyze(&study, &out, &["--latest"]),
        "2 versions of the protocol",
    );
    let o = analyze(&study, &out, &["--pool"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn a_planner_override_is_said_in_the_report() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let p = tmp.path().join("small.toml");
    std::fs::write(&p, small()).unwrap();
    headless(&p, "P01", &data, &["--planner", "hold_lane"]);
    let out = tmp.path().join("analysis");
    let o = analyze(&data, &out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains(
            "Planner `hold_lane` replaced the protocol's in every block of every session"
        ),
        "{report}"
    );
    // One more participant with the protocol's planners: the report counts the sessions.
    headless(&p, "P02", &data, &[]);
    let o = analyze(&data, &out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("of 1 of the 2 sessions"), "{report}");
}

/// Issue 36, item 7: power from a simulated pilot says so in every row, withholds the rows of
/// answers a simulated participant made up, and rounds n up to whole counterbalancing cycles;
/// the simulated answers are spread and their response times seeded.
#[test]
fn power_from_simulated_participants_says_so_and_withholds_made_up_answers() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let p = tmp.path().join("small.toml");
    std::fs::write(&p, small()).unwrap();
    pilot(&p, &data);
    let out = tmp.path().join("analysis");
    let o = analyze(&data, &out, &["--power"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let st = stats(&out);
    let rows = st["power"].as_array().unwrap();
    assert!(!rows.is_empty());
    for r in rows {
        assert_eq!(r["pilot"], "simulated (lane_keeper)", "{r}");
        assert!(
            !r["measure"].as_str().unwrap().starts_with("likert:"),
            "{r}"
        );
        let orders = r["orders"].as_u64().unwrap();
        assert_eq!(orders, 2, "two conditions: a Latin square of 2 orders");
        if let Some(n) = r["n_for_80_balanced"].as_u64() {
            assert_eq!(n % orders, 0, "{r}");
            assert!(n >= r["n_for_80"].as_u64().unwrap());
        }
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("These participants were simulated"),
        "{report}"
    );
    let csv = std::fs::read_to_string(out.join("power.csv")).unwrap();
    assert!(csv.lines().next().unwrap().ends_with(",pilot"), "{csv}");
    // The simulated ages are spread over the range, and their response times are not 1, 2, 3 s.
    let mut ages = std::collections::BTreeSet::new();
    let mut times = std::collections::BTreeSet::new();
    for f in std::fs::read_dir(data.join("small")).unwrap() {
        let pdir = f.unwrap().path();
        if !pdir.is_dir() || pdir.file_name().unwrap() == ".locks" {
            continue;
        }
        for s in std::fs::read_dir(&pdir).unwrap() {
            let text = std::fs::read_to_string(s.unwrap().path().join("surveys.csv")).unwrap();
            for l in text.lines().filter(|l| l.contains(",demographics,")) {
                let c: Vec<&str> = l.split(',').collect();
                if l.contains(",age,") {
                    ages.insert(c[c.len() - 2].to_string());
                }
                times.insert(c[c.len() - 1].to_string());
            }
        }
    }
    assert!(ages.len() >= 3, "ages {ages:?}");
    assert!(
        !times.contains("1") && times.len() >= 4,
        "response times {times:?}"
    );
}

/// Issue 36, item 8: a planner x scene design gets the two-way repeated-measures ANOVA of each
/// subject's cell means (the statistic itself is checked against statsmodels in
/// analysis_stats.rs) and an order check over condition_position.
#[test]
fn a_crossed_design_gets_the_two_way_anova_and_an_order_check() {
    let protocol = r#"
[study]
name = "crossed"
seed = 5
[defaults]
dt = 0.05
steps = 20
[counterbalance]
conditions = "latin_square"
blocks = "fixed"
[session]
countdown_s = 0.0
[[conditions]]
name = "a"
planner = "hold_lane"
[[conditions.blocks]]
name = "a_highway"
scene = "highway"
trials = 2
[[conditions.blocks]]
name = "a_intersection"
scene = "intersection"
trials = 2
[[conditions]]
name = "b"
planner = "hold_lane"
[[conditions.blocks]]
name = "b_highway"
scene = "highway"
trials = 2
[[conditions.blocks]]
name = "b_intersection"
scene = "intersection"
trials = 2
"#;
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("crossed.toml");
    std::fs::write(&p, protocol).unwrap();
    let data = tmp.path().join("data");
    pilot(&p, &data);
    let out = tmp.path().join("analysis");
    let o = analyze(&data, &out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let st = stats(&out);
    let lp = st["two_way"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["measure"] == "lane_progress")
        .expect("a two-way row for lane progress")
        .clone();
    assert_eq!(lp["n_subjects"], 4, "{lp}");
    // The same test from trials.csv by hand: each subject's mean per (condition, scene).
    let rows = influence_sim::study::log::read_trials(&only_session(&data, "P01")).unwrap();
    assert!(!rows.is_empty());
    let mut cells: std::collections::BTreeMap<String, [[Vec<f64>; 2]; 2]> = Default::default();
    for id in ["P01", "P02", "P03", "P04"] {
        for r in influence_sim::study::log::read_trials(&only_session(&data, id)).unwrap() {
            let a = (r.condition == "b") as usize;
            let b = (r.environment == "intersection") as usize;
            cells.entry(id.into()).or_default()[a][b].push(r.lane_progress);
        }
    }
    let matrix: Vec<Vec<Vec<f64>>> = cells
        .values()
        .map(|c| {
            c.iter()
                .map(|row| {
                    row.iter()
                        .map(|v| v.iter().sum::<f64>() / v.len() as f64)
                        .collect()
                })
                .collect()
        })
        .collect();
    let t = influence_sim::analysis::stats::rm_anova_two_way(&matrix).unwrap();
    let got = &lp["test"];
    for (key, e) in [("a", t.a), ("b", t.b), ("ab", t.ab)] {
        let f = got[key]["f"].as_f64().unwrap();
        assert!(
            (f - e.f).abs() <= 1e-9 * e.f.abs().max(1.0),
            "{key}: {f} vs {}",
            e.f
        );
        assert_eq!(got[key]["df2"], 3.0);
    }
    let order = st["order"].as_array().unwrap();
    let lp_order = order
        .iter()
        .find(|o| o["measure"] == "lane_progress")
        .unwrap();
    assert_eq!(
        lp_order["comparison"]["conditions"],
        serde_json::json!(["position 1", "position 2"])
    );
    assert!(lp_order["comparison"]["paired_t"].is_object(), "{lp_order}");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("two-way repeated-measures ANOVA"),
        "{report}"
    );
    assert!(report.contains("## Order check"), "{report}");
}

fn only_session(data: &Path, id: &str) -> PathBuf {
    let dir = data.join("crossed").join(id);
    std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.join("manifest.json").is_file())
        .unwrap()
}

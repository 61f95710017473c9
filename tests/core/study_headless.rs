//! A headless run of the paper's driving study writes 180 trial rows in the manifest's order.

use influence_sim::study::headless::{self, HeadlessOptions};
use influence_sim::study::log::{self, Status};
use std::path::PathBuf;

#[test]
fn driving_study_headless_writes_180_rows_in_the_manifest_order() {
    let out = tempfile::tempdir().unwrap();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let report = headless::run(&HeadlessOptions {
        protocol: root.join("study_protocols/driving_study.toml"),
        participant: "P04".into(),
        human: root
            .join("tests/fixtures/humans/lane_keeper.toml")
            .display()
            .to_string(),
        out: out.path().to_path_buf(),
        seed: None,
        // The paper's planners are slow and live on another branch; the order and the logging
        // are what is under test here.
        planner: Some("hold_lane".into()),
        new_session: false,
        population: None,
    })
    .unwrap();
    assert!(!report.resumed);
    let m = log::read_manifest(&report.session_dir).unwrap();
    let rows = log::read_trials(&report.session_dir).unwrap();
    assert_eq!(rows.len(), 180);
    assert!(rows.iter().all(|r| r.status == Status::Completed));
    // The highway is 3 km long: every trial runs its 10 s. The lane keeper (18-26 m/s) crosses
    // the 120 m intersection in less: those trials end at the route's end (which is the map's
    // edge), before 200 ticks.
    for r in &rows {
        let (reason, ticks) = (r.end_reason.as_str(), r.ticks);
        match r.environment.as_str() {
            "highway" => assert!(reason == "time" && ticks == 200, "{reason} {ticks}"),
            _ => assert!(
                (reason == "route_done" || reason == "left_map") && ticks < 200,
                "{reason} {ticks}"
            ),
        }
    }
    let mut expected = vec![];
    for (cpos, blocks) in m.block_order.iter().enumerate() {
        for b in blocks {
            for t in 1..=30 {
                expected.push((m.condition_order[cpos].clone(), b.clone(), t));
            }
        }
    }
    let got: Vec<_> = rows
        .iter()
        .map(|r| (r.condition.clone(), r.block.clone(), r.trial_in_block))
        .collect();
    assert_eq!(got, expected);
    assert_eq!(
        rows.iter().map(|r| r.trial_overall).collect::<Vec<_>>(),
        (1..=180).collect::<Vec<_>>()
    );
    let mut conds = m.condition_order.clone();
    conds.sort();
    assert_eq!(conds, ["noise", "stackelberg", "unified"]);
    // P04 -> row 4 of the 6-row paired square for 3 conditions.
    assert_eq!(m.latin_square_row, Some(4));
    let surveys = log::read_surveys(&report.session_dir).unwrap();
    let likert: Vec<_> = surveys
        .iter()
        .filter(|r| r.block == "after_algorithm")
        .collect();
    assert_eq!(likert.len(), 6);
    let survey_order: Vec<_> = likert
        .iter()
        .step_by(2)
        .map(|r| r.condition.clone())
        .collect();
    assert_eq!(survey_order, m.condition_order);
    assert_eq!(
        std::fs::read_dir(report.session_dir.join("ticks"))
            .unwrap()
            .count(),
        180
    );
}

const ROLE_PROTOCOL: &str = r#"
[study]
name = "role_check"
seed = 3

[defaults]
dt = 0.05
steps = 120
planning_period = 2

[counterbalance]
conditions = "fixed"
blocks = "fixed"

[session]
countdown_s = 1.0

[[conditions]]
name = "stackelberg"
planner = "stackelberg"
[[conditions.blocks]]
name = "stackelberg_highway"
scene = "highway"
trials = 4
"#;

/// Runs ROLE_PROTOCOL headless with a role-switching driver of switching rule (k, m) and returns
/// the trial rows and the driver's role per trial as events.log notes it.
fn role_session(dir: &std::path::Path, k: usize, m: usize) -> (Vec<log::TrialRow>, Vec<String>) {
    let protocol = dir.join("protocol.toml");
    std::fs::write(&protocol, ROLE_PROTOCOL).unwrap();
    let spec = dir.join(format!("human_k{k}_m{m}.toml"));
    std::fs::write(
        &spec,
        format!("kind = \"role_switching\"\nthreshold = {k}\nwindow = {m}\n"),
    )
    .unwrap();
    let out = dir.join(format!("out_k{k}_m{m}"));
    let report = headless::run(&HeadlessOptions {
        protocol,
        participant: "P01".into(),
        human: spec.display().to_string(),
        out,
        seed: None,
        planner: None,
        new_session: false,
        population: None,
    })
    .unwrap();
    let roles = log::read_events(&report.session_dir)
        .unwrap()
        .into_iter()
        .filter(|e| e.kind == "simulated_human")
        .map(|e| {
            e.detail
                .split("z ")
                .nth(1)
                .unwrap()
                .split(';')
                .next()
                .unwrap()
                .into()
        })
        .collect();
    (log::read_trials(&report.session_dir).unwrap(), roles)
}

/// Simulation 1's driver takes the wheel of a headless study and reads its role from the block's
/// logged history, "ahead at the end" included: a driver that turns leader once the robot ended
/// ahead drives like the one that never switches until then, and faster after.
#[test]
fn role_switching_driver_turns_leader_from_the_logged_history() {
    let dir = tempfile::tempdir().unwrap();
    let (quick, quick_roles) = role_session(dir.path(), 0, 1);
    let (never, never_roles) = role_session(dir.path(), 31, 32);
    assert_eq!(quick.len(), 4);
    assert_eq!(never_roles, ["follower"; 4]);
    let first_ahead = quick
        .iter()
        .position(|r| r.robot_ahead_at_end == Some(true))
        .expect("Stackelberg ends ahead of a follower at least once in 4 trials");
    assert!(first_ahead + 1 < quick.len(), "a trial after it to compare");
    for i in 0..=first_ahead {
        assert_eq!(
            quick[i].lane_progress.to_bits(),
            never[i].lane_progress.to_bits(),
            "trial {}: both are followers until the robot ended ahead",
            i + 1
        );
    }
    let mut roles = vec!["follower"; first_ahead + 1];
    roles.extend(vec!["leader"; 3 - first_ahead]);
    assert_eq!(
        quick_roles, roles,
        "leader from the trial after the robot ended ahead"
    );
    let (q, n) = (&quick[first_ahead + 1], &never[first_ahead + 1]);
    assert!(
        q.lane_progress > n.lane_progress + 20.0,
        "the leader drives on ({} m) where the follower yields ({} m)",
        q.lane_progress,
        n.lane_progress
    );
}

/// A session whose trials.csv has another version's columns is not appended to (its rows would
/// not load in R or pandas): resuming it says what to do.
#[test]
fn resuming_a_session_with_other_columns_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let protocol = dir.path().join("protocol.toml");
    std::fs::write(&protocol, ROLE_PROTOCOL).unwrap();
    let opts = HeadlessOptions {
        protocol,
        participant: "P02".into(),
        human: "lane_keeper".into(),
        out: dir.path().join("out"),
        seed: None,
        planner: Some("hold_lane".into()),
        new_session: false,
        population: None,
    };
    let session = headless::run(&opts).unwrap().session_dir;
    // Make it an unfinished session of an older version: no end event, no new column.
    let events = session.join("events.log");
    let kept: String = std::fs::read_to_string(&events)
        .unwrap()
        .lines()
        .filter(|l| !l.contains("session_complete"))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&events, kept).unwrap();
    let trials = session.join("trials.csv");
    let text = std::fs::read_to_string(&trials).unwrap();
    let (header, rows) = text.split_once('\n').unwrap();
    let old = header.replace(",robot_ahead_at_end", "");
    assert_ne!(old, header);
    std::fs::write(&trials, format!("{old}\n{}", rows.lines().next().unwrap())).unwrap();
    let err = headless::run(&opts).unwrap_err().to_string();
    assert!(err.contains("other columns"), "{err}");
    assert_eq!(std::fs::read_to_string(&trials).unwrap().lines().count(), 2);
}

/// Specs that cannot drive a headless study say why and what to use instead.
#[test]
fn specs_that_cannot_drive_a_study_are_refused_with_a_fix() {
    use influence_sim::study::participant::SimulatedParticipant;
    let dir = tempfile::tempdir().unwrap();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let cut_in = dir.path().join("cut_in.toml");
    std::fs::write(&cut_in, "kind = \"role_switching\"\nmerge = \"cut_in\"\n").unwrap();
    for (spec, says) in [
        (cut_in, "trials.csv does not keep"),
        (root.join("humans/rule_based.toml"), "toy environments"),
        (root.join("humans/static.toml"), "toy environments"),
    ] {
        let err = SimulatedParticipant::load(&spec.display().to_string())
            .err()
            .unwrap_or_else(|| panic!("{} should be refused", spec.display()))
            .to_string();
        assert!(err.contains(says) && err.contains("fix:"), "{err}");
    }
    let ok = SimulatedParticipant::load(
        &root
            .join("humans/role_switching.toml")
            .display()
            .to_string(),
    );
    assert!(ok.is_ok(), "{:?}", ok.err());
}

/// Every file of the session under `out/<study>/<id>/`, by path relative to the session folder,
/// with the session's name (its start time) replaced, so two runs' files compare byte for byte.
fn session_files(out: &std::path::Path, study: &str, id: &str) -> Vec<(String, Vec<u8>)> {
    let base = out.join(study).join(id);
    let sessions: Vec<_> = std::fs::read_dir(&base).unwrap().flatten().collect();
    assert_eq!(sessions.len(), 1, "{}", base.display());
    let dir = sessions[0].path();
    let name = dir.file_name().unwrap().to_str().unwrap().to_string();
    let mut files = Vec::new();
    let mut stack = vec![dir.clone()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "csv")
                // Its hashes cover events.log, whose wall clock differs from run to run.
                && p.file_name().is_some_and(|n| n != "chain.csv")
            {
                let text = std::fs::read_to_string(&p)
                    .unwrap()
                    .replace(&name, "SESSION");
                let rel = p.strip_prefix(&dir).unwrap().display().to_string();
                files.push((rel, text.into_bytes()));
            }
        }
    }
    files.sort();
    files
}

#[test]
fn many_participants_in_one_command_write_what_their_own_runs_write() {
    let bin = env!("CARGO_BIN_EXE_influence-sim");
    let protocol =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/two_planners/protocol.toml");
    let tmp = tempfile::tempdir().unwrap();
    let (many, one) = (tmp.path().join("many"), tmp.path().join("one"));
    let run = |out: &std::path::Path, who: &[&str]| {
        let o = std::process::Command::new(bin)
            .args(["headless", "--protocol"])
            .arg(&protocol)
            .args(who)
            .args(["--human", "lane_keeper", "--quiet", "--out"])
            .arg(out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stdout).unwrap()
    };
    let printed = run(&many, &["--participants", "P01-P03", "--jobs", "2"]);
    assert_eq!(printed.lines().count(), 3, "{printed}");
    for id in ["P01", "P02", "P03"] {
        run(&one, &["--participant", id]);
        let (a, b) = (
            session_files(&many, "golden_two_planners", id),
            session_files(&one, "golden_two_planners", id),
        );
        assert!(a.len() >= 5, "{id}: {} files", a.len());
        assert_eq!(a, b, "{id}: the files differ");
    }
    // Run again: every session is complete, so nothing new is started.
    let o = std::process::Command::new(bin)
        .args(["headless", "--protocol"])
        .arg(&protocol)
        .args([
            "--participants",
            "P01-P03",
            "--human",
            "lane_keeper",
            "--quiet",
            "--out",
        ])
        .arg(&many)
        .output()
        .unwrap();
    assert!(o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("P01, P02, P03 already completed"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // Each skipped participant still has its line on stdout, in the order given.
    let lines: Vec<serde_json::Value> = String::from_utf8(o.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 3);
    for (line, id) in lines.iter().zip(["P01", "P02", "P03"]) {
        assert_eq!(line["participant"], id);
        assert_eq!(line["skipped"], "completed before");
        assert!(line["session_dir"].as_str().unwrap().contains(id), "{line}");
    }
    // session_files asserts that each participant still has exactly one session.
    for id in ["P01", "P02", "P03"] {
        session_files(&many, "golden_two_planners", id);
    }
}

/// Issue 36, item 7: `headless --population FILE` draws each participant from a population as
/// `simulate` does (participant number N is human N), the manifest names the draw, and replay
/// draws it again; a population passed as `--human` is refused with that fix.
#[test]
fn a_pilot_draws_its_participants_from_a_population() {
    let bin = env!("CARGO_BIN_EXE_influence-sim");
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let small = root.join("tests/fixtures/protocols/small.toml");
    let out = tempfile::tempdir().unwrap();
    // The shipped population without `cut_in`, which a headless session cannot drive.
    let population = out.path().join("population.toml");
    let text = std::fs::read_to_string(root.join("humans/population_sim1.toml")).unwrap();
    let text = text.replace(
        r#"merge = { choice = ["ahead_at_end", "robot_first", "cut_in"], weights = [2, 1, 1] }"#,
        r#"merge = { choice = ["ahead_at_end", "robot_first"], weights = [2, 1] }"#,
    );
    assert!(!text.contains("cut_in\""));
    std::fs::write(&population, text).unwrap();
    let o = std::process::Command::new(bin)
        .args(["headless", "--protocol"])
        .arg(&small)
        .args(["--participants", "P01-P02", "--quiet", "--population"])
        .arg(&population)
        .arg("--out")
        .arg(out.path().join("data"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut names = Vec::new();
    for (id, n) in [("P01", 1), ("P02", 2)] {
        let report: serde_json::Value = serde_json::from_str(
            String::from_utf8_lossy(&o.stdout)
                .lines()
                .find(|l| l.contains(&format!("/{id}/")))
                .unwrap(),
        )
        .unwrap();
        let dir = PathBuf::from(report["session_dir"].as_str().unwrap());
        let m = log::read_manifest(&dir).unwrap();
        let name = m.simulated_human.unwrap();
        assert!(name.ends_with(&format!("#seed=99,human={n}")), "{name}");
        names.push(name);
        let r = influence_sim::replay::replay_session(&dir).unwrap();
        assert!(r.ok && r.controls_recomputed, "{r:?}");
    }
    assert_ne!(names[0], names[1]);
    let o = std::process::Command::new(bin)
        .args(["headless", "--protocol"])
        .arg(&small)
        .args(["--participant", "P03", "--human"])
        .arg(&population)
        .arg("--out")
        .arg(out.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("is a population") && err.contains("--population"),
        "{err}"
    );
}

//! A damaged session folder is noticed, never silently resumed: a trials.csv row deleted,
//! duplicated or moved, a lost manifest.json (and `repair`, which rebuilds it), and participant
//! IDs that would leave the data folder.

use influence_sim::replay::replay_session;
use influence_sim::study::counterbalance::validate_participant_id;
use influence_sim::study::headless::{self, HeadlessOptions};
use influence_sim::study::log::{self, Status};
use influence_sim::study::participant::SimulatedParticipant;
use influence_sim::study::repair::{self, RepairOptions};
use influence_sim::study::robot::SyncFactory;
use influence_sim::study::session::{NewSession, Session};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn small() -> PathBuf {
    root().join("tests/fixtures/protocols/small.toml")
}

fn lane_keeper() -> String {
    root()
        .join("tests/fixtures/humans/lane_keeper.toml")
        .display()
        .to_string()
}

fn opts(out: &Path, participant: &str) -> HeadlessOptions {
    HeadlessOptions {
        protocol: small(),
        participant: participant.into(),
        human: lane_keeper(),
        out: out.to_path_buf(),
        seed: None,
        planner: None,
        new_session: false,
        population: None,
    }
}

/// A session of small.toml stopped as a kill would stop it, when trial `n + 1` has just begun
/// (trials 1..=n are logged). Returns its folder.
pub fn partial(out: &Path, participant: &str, n: usize) -> PathBuf {
    let human = SimulatedParticipant::load(&lane_keeper()).unwrap();
    let mut s = Session::open(
        &NewSession {
            out_root: out.to_path_buf(),
            protocol_path: small(),
            participant: participant.into(),
            simulated_human: Some(human.name.clone()),
            ..Default::default()
        },
        Box::new(SyncFactory),
    )
    .unwrap();
    headless::drive_while(&mut s, &human, &mut |s| {
        s.trial()
            .and_then(|t| t.slot)
            .is_none_or(|slot| slot.trial_overall <= n)
    })
    .unwrap();
    let dir = s.dir().to_path_buf();
    assert_eq!(log::read_trials(&dir).unwrap().len(), n);
    dir
}

/// trials.csv with its lines (header first) rearranged by `f`.
fn edit_lines(dir: &Path, f: impl FnOnce(&mut Vec<String>)) {
    let path = dir.join(log::TRIALS);
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    f(&mut lines);
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
}

fn sessions_of(out: &Path, participant: &str) -> usize {
    std::fs::read_dir(out.join("small").join(participant))
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().is_dir())
        .count()
}

#[test]
fn resume_and_replay_refuse_a_row_deleted_from_the_middle() {
    let out = tempfile::tempdir().unwrap();
    let dir = partial(out.path(), "P07", 8);
    // Line 1 is the header: line 5 is trial 4.
    edit_lines(&dir, |l| {
        l.remove(4);
    });
    let err = format!("{:#}", headless::run(&opts(out.path(), "P07")).unwrap_err());
    assert!(err.contains("trial 4 is missing"), "{err}");
    assert!(err.contains("trials.csv line 5"), "{err}");
    assert!(err.contains("fix:") && err.contains("repair"), "{err}");
    // Nothing was appended and no other session started.
    assert_eq!(log::read_trials(&dir).unwrap().len(), 7);
    assert_eq!(sessions_of(out.path(), "P07"), 1);
    let report = replay_session(&dir).unwrap();
    assert!(!report.ok);
    let m = report.first_mismatch.unwrap();
    assert_eq!((m.trial, m.field.as_str()), (5, "trial_overall"));
    assert!(m.note.unwrap().contains("trial 4 is missing"));
}

#[test]
fn resume_and_replay_refuse_a_duplicated_or_moved_row() {
    let out = tempfile::tempdir().unwrap();
    let dir = partial(out.path(), "P02", 6);
    let clean = std::fs::read_to_string(dir.join(log::TRIALS)).unwrap();

    edit_lines(&dir, |l| {
        let again = l[3].clone();
        l.insert(4, again);
    });
    let err = format!("{:#}", headless::run(&opts(out.path(), "P02")).unwrap_err());
    assert!(err.contains("trial 3 appears again"), "{err}");
    let m = replay_session(&dir).unwrap().first_mismatch.unwrap();
    assert_eq!((m.trial, m.field.as_str()), (3, "trial_overall"));

    std::fs::write(dir.join(log::TRIALS), &clean).unwrap();
    edit_lines(&dir, |l| l.swap(2, 3));
    let err = format!("{:#}", headless::run(&opts(out.path(), "P02")).unwrap_err());
    assert!(err.contains("trial 2 is missing"), "{err}");
    let m = replay_session(&dir).unwrap().first_mismatch.unwrap();
    assert_eq!((m.trial, m.field.as_str()), (3, "trial_overall"));

    // Untouched, it resumes and finishes.
    std::fs::write(dir.join(log::TRIALS), &clean).unwrap();
    let r = headless::run(&opts(out.path(), "P02")).unwrap();
    assert!(r.resumed);
    let report = replay_session(&dir).unwrap();
    assert!(report.ok, "{report:?}");
}

#[test]
fn replay_checks_the_columns_the_plan_fixes() {
    let out = tempfile::tempdir().unwrap();
    let dir = partial(out.path(), "P03", 4);
    let clean = std::fs::read_to_string(dir.join(log::TRIALS)).unwrap();
    for (col, value) in [
        ("seed", "12345"),
        ("condition", "cruise_x"),
        ("trial_in_block", "9"),
        ("planner", "stackelberg"),
        ("attempt", "2"),
    ] {
        std::fs::write(dir.join(log::TRIALS), &clean).unwrap();
        let header: Vec<&str> = clean.lines().next().unwrap().split(',').collect();
        let c = header.iter().position(|h| *h == col).unwrap();
        edit_lines(&dir, |l| {
            let mut cells: Vec<String> = l[2].split(',').map(str::to_string).collect();
            cells[c] = value.into();
            l[2] = cells.join(",");
        });
        let m = replay_session(&dir).unwrap().first_mismatch;
        let m = m.unwrap_or_else(|| panic!("a changed {col} passed replay"));
        assert_eq!((m.trial, m.field.as_str()), (2, col));
        assert!(headless::run(&opts(out.path(), "P03")).is_err(), "{col}");
    }
}

#[test]
fn a_session_folder_without_its_manifest_is_refused_and_repair_rebuilds_it() {
    let out = tempfile::tempdir().unwrap();
    let dir = partial(out.path(), "P05", 6);
    let original = log::read_manifest(&dir).unwrap();
    std::fs::remove_file(dir.join(log::MANIFEST)).unwrap();

    let err = format!("{:#}", headless::run(&opts(out.path(), "P05")).unwrap_err());
    assert!(err.contains(&dir.display().to_string()), "{err}");
    assert!(err.contains("no manifest.json"), "{err}");
    assert!(err.contains("influence-sim repair"), "{err}");
    assert_eq!(sessions_of(out.path(), "P05"), 1, "no second session");

    // Without the protocol, repair says what it needs.
    let bare = RepairOptions {
        session_dir: dir.clone(),
        protocol: None,
        seed: None,
        planner: None,
        rechain: false,
    };
    let err = format!("{:#}", repair::repair(&bare).unwrap_err());
    assert!(err.contains("--protocol"), "{err}");
    // With a protocol of another seed, the logged trials do not fit: nothing is written.
    let wrong_seed = RepairOptions {
        protocol: Some(small()),
        seed: Some(1),
        ..bare.clone()
    };
    let err = format!("{:#}", repair::repair(&wrong_seed).unwrap_err());
    assert!(err.contains("do not fit"), "{err}");
    assert!(!dir.join(log::MANIFEST).exists());

    let report = repair::repair(&RepairOptions {
        protocol: Some(small()),
        ..bare
    })
    .unwrap();
    assert!(report.problems.is_empty(), "{report:?}");
    assert_eq!(report.rebuilt.len(), 1);
    assert!(
        report
            .not_rebuilt
            .iter()
            .any(|n| n.starts_with("simulated_human"))
    );
    let rebuilt = log::read_manifest(&dir).unwrap();
    assert_eq!(rebuilt.resolved, original.resolved);
    assert_eq!(rebuilt.condition_order, original.condition_order);
    assert_eq!(rebuilt.block_order, original.block_order);
    assert_eq!(rebuilt.latin_square_row, original.latin_square_row);
    assert_eq!(rebuilt.seed, original.seed);
    assert_eq!(rebuilt.session, original.session);
    assert_eq!(rebuilt.created_at, original.created_at);
    assert_eq!(rebuilt.protocol_sha256, original.protocol_sha256);

    let r = headless::run(&opts(out.path(), "P05")).unwrap();
    assert!(r.resumed);
    assert_eq!(r.session_dir, dir);
    let rows = log::read_trials(&dir).unwrap();
    let done: Vec<usize> = rows
        .iter()
        .filter(|r| r.status == Status::Completed)
        .map(|r| r.trial_overall)
        .collect();
    assert_eq!(done, (1..=20).collect::<Vec<_>>());
    assert!(replay_session(&dir).unwrap().ok);
}

#[test]
fn participant_ids_are_checked_on_every_path() {
    for bad in ["-P1", "--P1", "_P1", "../P1", "P1/..", "", "P 1"] {
        assert!(validate_participant_id(bad).is_err(), "{bad:?} accepted");
    }
    for good in ["P1", "p-01", "S_12", "7"] {
        assert!(validate_participant_id(good).is_ok(), "{good:?} refused");
    }
    // A path as the ID would resume or start a session outside --out.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("data");
    let outside = partial(&tmp.path().join("elsewhere"), "P7", 2);
    for id in ["../elsewhere/small/P7", "../../elsewhere/small/P7", "-P1"] {
        let err = format!("{:#}", headless::run(&opts(&out, id)).unwrap_err());
        assert!(err.contains("participant ID"), "{id}: {err}");
    }
    assert_eq!(log::read_trials(&outside).unwrap().len(), 2, "not resumed");
    assert!(!out.exists(), "nothing written under --out");

    // A manifest whose participant was edited into a path is refused on resume.
    let mut m = log::read_manifest(&outside).unwrap();
    m.participant = "../../x".into();
    log::write_manifest(&outside, &m).unwrap();
    let err = format!(
        "{:#}",
        Session::resume(&outside, Box::new(SyncFactory))
            .err()
            .unwrap()
    );
    assert!(err.contains("participant"), "{err}");
}

/// A tick file's cell, rewritten by `f`.
fn edit_tick(path: &Path, row: usize, column: &str, f: impl FnOnce(&str) -> String) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let c = lines[0].split(',').position(|h| h == column).unwrap();
    let mut cells: Vec<String> = lines[row].split(',').map(str::to_string).collect();
    cells[c] = f(&cells[c]);
    lines[row] = cells.join(",");
    std::fs::write(path, lines.join("\n") + "\n").unwrap();
}

#[test]
fn replay_recomputes_the_logged_controls_not_only_their_effect() {
    let out = tempfile::tempdir().unwrap();
    let dir = partial(out.path(), "P08", 3);
    let report = replay_session(&dir).unwrap();
    assert!(report.ok && report.controls_recomputed, "{report:?}");
    let file = dir.join("ticks/trial_002.csv");
    let clean = std::fs::read_to_string(&file).unwrap();
    let next_up = |x: &str| {
        let x: f64 = x.parse().unwrap();
        let b = if x == 0.0 { 1 } else { x.to_bits() + 1 };
        format!("{:?}", f64::from_bits(b))
    };
    for column in [
        "robot_ctrl_steer",
        "robot_ctrl_accel",
        "human_ctrl_steer",
        "human_ctrl_accel",
    ] {
        std::fs::write(&file, &clean).unwrap();
        // One unit in the last place: far too small to move the next state.
        edit_tick(&file, 8, column, next_up);
        let m = replay_session(&dir)
            .unwrap()
            .first_mismatch
            .unwrap_or_else(|| panic!("a changed last digit of {column} passed"));
        assert_eq!((m.trial, m.tick), (2, Some(7)), "{column}: {m}");
        if column == "human_ctrl_accel" {
            // The lane keeper's pedal is at its limit there: the next state does not move, so
            // only asking the simulated human again catches it.
            assert_eq!(m.field, column, "{m}");
            assert!(m.note.unwrap().contains("recomputed"));
            // The physics alone (what replay checked before, and --physics-only) misses it;
            // the hash chain does not (it catches any edit, also in window sessions).
            let physics = influence_sim::replay::replay_session_with(&dir, false).unwrap();
            assert!(
                physics.first_mismatch.is_none() && !physics.controls_recomputed,
                "{physics:?}"
            );
            let p = &physics.chain.problems;
            assert!(!physics.ok && p.len() == 1, "{physics:?}");
            assert_eq!(
                (p[0].file.as_str(), p[0].row),
                ("ticks/trial_002.csv", Some(9))
            );
        }
    }
    std::fs::write(&file, &clean).unwrap();
    edit_tick(&file, 5, "planned", |_| "true".into());
    edit_tick(&file, 6, "planned", |_| "true".into());
    let m = replay_session(&dir).unwrap().first_mismatch.unwrap();
    assert_eq!((m.trial, m.field.as_str()), (2, "planned"), "{m}");

    std::fs::write(&file, &clean).unwrap();
    edit_lines(&dir, |l| {
        let header: Vec<&str> = l[0].split(',').collect();
        let c = header
            .iter()
            .position(|h| *h == "planner_overruns")
            .unwrap();
        let mut cells: Vec<String> = l[2].split(',').map(str::to_string).collect();
        cells[c] = "3".into();
        l[2] = cells.join(",");
    });
    let m = replay_session(&dir).unwrap().first_mismatch.unwrap();
    assert_eq!((m.trial, m.field.as_str()), (2, "planner_overruns"), "{m}");
}

#[test]
fn replay_and_resume_check_surveys_csv_against_the_forms() {
    let out = tempfile::tempdir().unwrap();
    // Past the survey after the first condition (10 trials).
    let dir = partial(out.path(), "P09", 12);
    let path = dir.join(log::SURVEYS);
    let clean = std::fs::read_to_string(&path).unwrap();
    assert!(replay_session(&dir).unwrap().ok);
    let lines: Vec<&str> = clean.lines().collect();
    let after = lines
        .iter()
        .position(|l| l.contains(",after,"))
        .expect("the first condition's survey is answered");
    let edits: Vec<(String, &str)> = vec![
        // An answer lost.
        (
            lines
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != after)
                .map(|(_, l)| *l)
                .collect::<Vec<_>>()
                .join("\n"),
            "missing",
        ),
        // An answer off the scale, and one moved to another condition position.
        (
            clean.replacen(
                &format!("{}\n", lines[after]),
                &{
                    let mut c: Vec<&str> = lines[after].split(',').collect();
                    c[6] = "9";
                    format!("{}\n", c.join(","))
                },
                1,
            ),
            "1 to 7",
        ),
        (
            clean.replacen(
                &format!("{}\n", lines[after]),
                &{
                    let mut c: Vec<&str> = lines[after].split(',').collect();
                    c[4] = "2";
                    format!("{}\n", c.join(","))
                },
                1,
            ),
            "position",
        ),
        // An answer twice.
        (format!("{clean}{}\n", lines[after]), "twice"),
    ];
    for (text, what) in edits {
        std::fs::write(&path, text.trim_end().to_string() + "\n").unwrap();
        let m = replay_session(&dir).unwrap().first_mismatch;
        let m = m.unwrap_or_else(|| panic!("{what}: passed replay"));
        assert_eq!(m.tick_file, "surveys.csv");
        assert!(m.note.as_ref().unwrap().contains(what), "{what}: {m}");
        let err = format!("{:#}", headless::run(&opts(out.path(), "P09")).unwrap_err());
        assert!(err.contains("surveys.csv line"), "{what}: {err}");
    }
    std::fs::write(&path, &clean).unwrap();
    assert!(headless::run(&opts(out.path(), "P09")).unwrap().resumed);
    assert!(replay_session(&dir).unwrap().ok);
}

#[test]
fn a_form_cut_off_mid_write_is_asked_again_whole() {
    let out = tempfile::tempdir().unwrap();
    // Stopped on the demographics form (the first screen).
    let s = Session::open(
        &NewSession {
            out_root: out.path().to_path_buf(),
            protocol_path: small(),
            participant: "P10".into(),
            simulated_human: Some(lane_keeper()),
            ..Default::default()
        },
        Box::new(SyncFactory),
    )
    .unwrap();
    let dir = s.dir().to_path_buf();
    drop(s);
    let m = log::read_manifest(&dir).unwrap();
    // What a kill while the form's two answers were appended leaves: one row and half of one.
    let cut = format!(
        "P10,{0},demographics,,0,age,57,1.0\nP10,{0},demographics,,0,ha",
        m.session
    );
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(dir.join(log::SURVEYS))
        .unwrap();
    std::io::Write::write_all(&mut f, cut.as_bytes()).unwrap();
    drop(f);
    let r = headless::run(&opts(out.path(), "P10")).unwrap();
    assert!(r.resumed);
    let demo: Vec<String> = log::read_surveys(&dir)
        .unwrap()
        .into_iter()
        .filter(|r| r.block == "demographics")
        .map(|r| r.item)
        .collect();
    assert_eq!(demo, ["age", "hand"], "the form answered once, whole");
    assert!(replay_session(&dir).unwrap().ok);
    let events = log::read_events(&dir).unwrap();
    assert!(events.iter().any(|e| e.kind == "survey_incomplete"));
}

#[test]
fn the_binary_refuses_option_like_ids_and_repair_says_what_it_needs() {
    let out = tempfile::tempdir().unwrap();
    for id in ["--participant=-P1", "--participant=--P1"] {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_influence-sim"))
            .arg("headless")
            .arg("--protocol")
            .arg(small())
            .arg(id)
            .args(["--human", "lane_keeper", "--out"])
            .arg(out.path())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{id}: {err}");
        assert!(
            err.contains("must start with a letter or a digit"),
            "{id}: {err}"
        );
    }
    assert!(!out.path().join("small").exists());

    let dir = partial(out.path(), "P11", 2);
    std::fs::remove_file(dir.join(log::MANIFEST)).unwrap();
    let repair = |extra: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_influence-sim"))
            .arg("repair")
            .arg(&dir)
            .args(extra)
            .output()
            .unwrap()
    };
    let o = repair(&[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--protocol"));
    let o = repair(&["--protocol", small().to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(report["problems"].as_array().unwrap().len(), 0, "{report}");
    assert!(dir.join(log::MANIFEST).is_file());
}

/// Issue 41, item 2: `repair` said a damaged session was fine (`"problems":[]`) when a tick file
/// was deleted or cut, or a Likert answer was off its scale; it now reports what resume and
/// replay would refuse (and the hash chain's view of it).
#[test]
fn repair_reports_what_resume_would_refuse() {
    let out = tempfile::tempdir().unwrap();
    let dir = partial(out.path(), "P11", 12);
    let opts = RepairOptions {
        session_dir: dir.clone(),
        protocol: None,
        seed: None,
        planner: None,
        rechain: false,
    };
    assert!(
        repair::repair(&opts).unwrap().problems.is_empty(),
        "a whole session is fine"
    );
    let tick = dir.join("ticks/trial_002.csv");
    let whole = std::fs::read_to_string(&tick).unwrap();
    std::fs::remove_file(&tick).unwrap();
    let problems = repair::repair(&opts).unwrap().problems.join("\n");
    assert!(problems.contains("tick file of trial 2"), "{problems}");
    let cut: String = whole.lines().take(10).map(|l| format!("{l}\n")).collect();
    std::fs::write(&tick, cut).unwrap();
    let problems = repair::repair(&opts).unwrap().problems.join("\n");
    assert!(problems.contains("tick file of trial 2"), "{problems}");
    std::fs::write(&tick, &whole).unwrap();
    let surveys = dir.join(log::SURVEYS);
    let text = std::fs::read_to_string(&surveys).unwrap();
    let off_scale: Vec<String> = text
        .lines()
        .map(|l| {
            let mut c: Vec<String> = l.split(',').map(str::to_string).collect();
            if c.get(5).is_some_and(|i| i == "predictable") {
                c[6] = "9".into();
            }
            c.join(",")
        })
        .collect();
    std::fs::write(&surveys, off_scale.join("\n") + "\n").unwrap();
    let problems = repair::repair(&opts).unwrap().problems.join("\n");
    assert!(problems.contains("1 to 7"), "{problems}");
    assert!(
        problems.contains("chain.csv") || problems.contains("surveys.csv line"),
        "{problems}"
    );
}

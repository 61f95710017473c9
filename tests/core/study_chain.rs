//! Every session file is tamper-evident (issue 36, item 9): a hash chain (chain.csv) announces
//! every write before it lands, so that replay names the file and row of any byte changed,
//! added, removed or moved since, in window sessions as in headless ones; a kill between a chain
//! line and its write is mended on resume like a half row; bytes no line announced are never
//! chained after the fact; `repair` accepts edits only when told (`--rechain`), and logs it.

use influence_sim::replay::replay_session;
use influence_sim::study::chain::{self, Kind, ProblemKind};
use influence_sim::study::headless::{self, HeadlessOptions};
use influence_sim::study::log;
use influence_sim::study::repair::{self, RepairOptions};
use influence_sim::study::robot::SyncFactory;
use influence_sim::study::session::{Input, NewSession, Screen, Session};
use influence_sim::world::Control;
use std::path::{Path, PathBuf};

fn small() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/protocols/small.toml")
}

/// The headless run of participant `id` of small.toml with the lane keeper (a new session, or
/// the resume of an unfinished one).
fn opts(out: &Path, id: &str) -> HeadlessOptions {
    HeadlessOptions {
        protocol: small(),
        participant: id.into(),
        human: "lane_keeper".into(),
        out: out.to_path_buf(),
        seed: None,
        planner: None,
        new_session: false,
        population: None,
    }
}

fn headless_session(out: &Path, id: &str) -> PathBuf {
    headless::run(&opts(out, id)).unwrap().session_dir
}

/// A session driven as the window drives it (no simulated human: nothing in it can be
/// re-derived), every Likert answer 3.
fn window_like_session(out: &Path, id: &str) -> PathBuf {
    let mut s = Session::create(
        &NewSession {
            out_root: out.to_path_buf(),
            protocol_path: small(),
            participant: id.into(),
            ..Default::default()
        },
        Box::new(SyncFactory),
    )
    .unwrap();
    let mut now = 0.0;
    for _ in 0..5000 {
        now += 0.05;
        let input = match s.screen() {
            Screen::Demographics(f) => {
                if f.values[0].is_none() {
                    Input::DemographicsSet {
                        field: 0,
                        value: "30".into(),
                    }
                } else if f.values[1].is_none() {
                    Input::DemographicsSet {
                        field: 1,
                        value: "left".into(),
                    }
                } else {
                    Input::DemographicsSubmit
                }
            }
            Screen::Survey(f) => match f.values.iter().position(Option::is_none) {
                Some(item) => Input::SurveySelect { item, value: 3 },
                None => Input::SurveySubmit,
            },
            Screen::Trial(_) | Screen::Countdown { .. } => Input::Tick {
                human: Control::new(0.0, 0.5),
            },
            Screen::Break { remaining_s } => {
                now += remaining_s;
                Input::Continue
            }
            Screen::End { .. } => break,
            _ => Input::Continue,
        };
        s.handle(now, input);
    }
    assert!(s.is_finished());
    s.dir().to_path_buf()
}

fn problems(dir: &Path) -> Vec<chain::Problem> {
    replay_session(dir).unwrap().chain.problems
}

#[test]
fn an_edited_likert_answer_fails_replay_with_its_file_and_row() {
    let out = tempfile::tempdir().unwrap();
    let dir = window_like_session(out.path(), "W1");
    let report = replay_session(&dir).unwrap();
    assert!(report.ok && report.chain.present, "{report:?}");
    assert!(report.chain.entries > 50);
    let path = dir.join(log::SURVEYS);
    let text = std::fs::read_to_string(&path).unwrap();
    let line = text
        .lines()
        .position(|l| l.contains(",predictable,3,"))
        .expect("a Likert answer of 3");
    let edited: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == line {
                l.replace(",predictable,3,", ",predictable,4,")
            } else {
                l.to_string()
            }
        })
        .collect();
    std::fs::write(&path, edited.join("\n") + "\n").unwrap();
    let report = replay_session(&dir).unwrap();
    assert!(!report.ok, "an edited answer passed: {report:?}");
    let p = &report.chain.problems;
    assert_eq!(p.len(), 1, "{p:?}");
    assert_eq!(
        (p[0].file.as_str(), p[0].row, p[0].kind),
        ("surveys.csv", Some(line + 1), ProblemKind::Changed)
    );
}

#[test]
fn bytes_added_removed_or_moved_anywhere_are_named() {
    let out = tempfile::tempdir().unwrap();
    let dir = headless_session(out.path(), "H1");
    assert!(replay_session(&dir).unwrap().ok);
    let keep = |name: &str| std::fs::read(dir.join(name)).unwrap();
    let restore = |name: &str, bytes: &[u8]| std::fs::write(dir.join(name), bytes).unwrap();

    // A row added at the end of trials.csv.
    let trials = keep(log::TRIALS);
    let last_row = String::from_utf8(trials.clone())
        .unwrap()
        .lines()
        .last()
        .unwrap()
        .to_string();
    restore(
        log::TRIALS,
        format!("{}{last_row}\n", String::from_utf8(trials.clone()).unwrap()).as_bytes(),
    );
    let p = problems(&dir);
    assert_eq!(
        (p[0].file.as_str(), p[0].kind),
        ("trials.csv", ProblemKind::Added),
        "{p:?}"
    );
    assert_eq!(
        p[0].row,
        Some(String::from_utf8_lossy(&trials).lines().count() + 1)
    );
    restore(log::TRIALS, &trials);

    // The last row removed.
    let cut = trials.len() - last_row.len() - 1;
    restore(log::TRIALS, &trials[..cut]);
    let p = problems(&dir);
    assert_eq!(
        (p[0].file.as_str(), p[0].kind),
        ("trials.csv", ProblemKind::Removed),
        "{p:?}"
    );
    restore(log::TRIALS, &trials);

    // Two lines of events.log swapped.
    let events = keep(log::EVENTS);
    let mut lines: Vec<&str> = std::str::from_utf8(&events).unwrap().lines().collect();
    lines.swap(3, 4);
    restore(log::EVENTS, (lines.join("\n") + "\n").as_bytes());
    let p = problems(&dir);
    assert_eq!(
        (p[0].file.as_str(), p[0].kind),
        ("events.log", ProblemKind::Changed),
        "{p:?}"
    );
    assert_eq!(p[0].row, Some(4));
    restore(log::EVENTS, &events);

    // One byte of a tick file (row 5) and of the manifest.
    let ticks = keep("ticks/trial_003.csv");
    let mut t = String::from_utf8(ticks.clone()).unwrap();
    let at = t.match_indices('\n').nth(4).unwrap().0 + 3;
    t.replace_range(at..at + 1, if &t[at..at + 1] == "7" { "8" } else { "7" });
    restore("ticks/trial_003.csv", t.as_bytes());
    let p = problems(&dir);
    assert_eq!(
        (p[0].file.as_str(), p[0].row),
        ("ticks/trial_003.csv", Some(6)),
        "{p:?}"
    );
    restore("ticks/trial_003.csv", &ticks);
    let manifest = keep(log::MANIFEST);
    restore(log::MANIFEST, &[&manifest[..], b" "].concat());
    assert_eq!(problems(&dir)[0].file, "manifest.json");
    restore(log::MANIFEST, &manifest);

    // A file the session never wrote, and a line of the chain itself edited.
    std::fs::write(dir.join("ticks/trial_099.csv"), b"tick\n").unwrap();
    assert_eq!(problems(&dir)[0].kind, ProblemKind::Unchained);
    std::fs::remove_file(dir.join("ticks/trial_099.csv")).unwrap();
    let c = keep(chain::CHAIN);
    let text = String::from_utf8(c.clone())
        .unwrap()
        .replacen(",append,", ",whole,", 1);
    restore(chain::CHAIN, text.as_bytes());
    assert_eq!(problems(&dir)[0].kind, ProblemKind::ChainBroken);
    restore(chain::CHAIN, &c);
    assert!(
        replay_session(&dir).unwrap().ok,
        "restored, it verifies again"
    );
}

/// A session of small.toml stopped after `n` trials, its process gone as after a kill.
fn stopped_after(out: &Path, id: &str, n: usize) -> PathBuf {
    let human =
        influence_sim::study::participant::SimulatedParticipant::load("lane_keeper").unwrap();
    let mut s = Session::create(
        &NewSession {
            out_root: out.to_path_buf(),
            protocol_path: small(),
            participant: id.into(),
            simulated_human: Some("lane_keeper".into()),
            ..Default::default()
        },
        Box::new(SyncFactory),
    )
    .unwrap();
    headless::drive_while(&mut s, &human, &mut |s| {
        log::read_trials(s.dir()).map_or(true, |r| r.len() < n)
    })
    .unwrap();
    s.dir().to_path_buf()
}

fn resume(out: &Path, id: &str) {
    headless::run(&opts(out, id)).unwrap();
}

#[test]
fn a_kill_between_a_chain_line_and_its_write_is_mended_on_resume() {
    let out = tempfile::tempdir().unwrap();
    let dir = stopped_after(out.path(), "K1", 3);
    // The kill: a chain line announced a row, and only half of it landed.
    let row = b"K1,half,a,row,that,the,kill,cut,off\n";
    let start = std::fs::metadata(dir.join(log::TRIALS)).unwrap().len();
    chain::record(&dir, log::TRIALS, Kind::Append, start, row).unwrap();
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(dir.join(log::TRIALS))
        .unwrap();
    std::io::Write::write_all(&mut f, &row[..10]).unwrap();
    drop(f);
    let before = chain::verify(&dir).unwrap();
    assert_eq!(before.problems[0].kind, ProblemKind::Removed, "{before:?}");
    resume(out.path(), "K1");
    let events = std::fs::read_to_string(dir.join(log::EVENTS)).unwrap();
    assert!(
        events.contains("\tchain_mended\ttrials.csv: the write of"),
        "{events}"
    );
    let report = replay_session(&dir).unwrap();
    assert!(report.ok, "{report:?}");

    // A whole tick file announced, the kill before its rename.
    let dir = stopped_after(out.path(), "K2", 2);
    chain::record(&dir, "ticks/trial_009.csv", Kind::Whole, 0, b"tick\n0\n").unwrap();
    resume(out.path(), "K2");
    assert!(replay_session(&dir).unwrap().ok);
}

#[test]
fn bytes_no_line_announced_are_not_chained_by_a_resume() {
    let out = tempfile::tempdir().unwrap();
    let dir = stopped_after(out.path(), "A1", 3);
    let trials = std::fs::read_to_string(dir.join(log::TRIALS)).unwrap();
    let last = trials.lines().last().unwrap();
    std::fs::write(dir.join(log::TRIALS), format!("{trials}{last}\n")).unwrap();
    let e = headless::run(&opts(out.path(), "A1")).expect_err("a row added by hand is refused");
    let e = format!("{e:#}");
    assert!(e.contains("trials.csv"), "{e}");
    assert_eq!(problems(&dir)[0].kind, ProblemKind::Added);
}

#[test]
fn repair_reports_an_edit_and_rechains_only_when_told() {
    let out = tempfile::tempdir().unwrap();
    let dir = window_like_session(out.path(), "R1");
    let path = dir.join(log::SURVEYS);
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, text.replacen(",3,", ",4,", 1)).unwrap();
    let opts = RepairOptions {
        session_dir: dir.clone(),
        protocol: None,
        seed: None,
        planner: None,
        rechain: false,
    };
    let r = repair::repair(&opts).unwrap();
    assert!(
        r.problems
            .iter()
            .any(|p| p.contains("surveys.csv") && p.contains("--rechain")),
        "{r:?}"
    );
    assert!(!replay_session(&dir).unwrap().ok, "repair changed nothing");
    let r = repair::repair(&RepairOptions {
        rechain: true,
        ..opts
    })
    .unwrap();
    assert!(r.problems.is_empty(), "{r:?}");
    let events = std::fs::read_to_string(dir.join(log::EVENTS)).unwrap();
    let line = events
        .lines()
        .find(|l| l.contains("\trechained\t"))
        .expect("logged");
    assert!(
        line.contains("surveys.csv") && line.contains("chain.csv.replaced-1"),
        "{line}"
    );
    assert!(dir.join("chain.csv.replaced-1").is_file());
    assert!(replay_session(&dir).unwrap().ok);
}

//! Error messages at the edges: the line a `[[table]]` written `[table]` breaks, 100 kB values
//! cut in messages, files that are not UTF-8, human-spec errors with a line and a fix, an I/O
//! error's cause printed once, a lost or cut tick file noticed on resume, and both spellings of
//! planner names.

use influence_sim::humans::spec::HumanSpec;
use influence_sim::study::headless::{self, HeadlessOptions};
use influence_sim::study::log::SessionLog;
use influence_sim::study::participant::SimulatedParticipant;
use influence_sim::study::protocol;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn small_text() -> String {
    std::fs::read_to_string(root().join("tests/fixtures/protocols/small.toml")).unwrap()
}

fn parse_err(text: &str) -> protocol::ProtocolError {
    protocol::parse(text, Path::new("p.toml")).unwrap_err()
}

#[test]
fn a_list_table_written_with_single_brackets_is_blamed_at_its_own_line() {
    let text = small_text();
    let line = text
        .lines()
        .position(|l| l == "[[conditions.blocks]]")
        .unwrap()
        + 1;
    // The first of the condition's two blocks: toml itself blames the second one.
    let broken = text.replacen("[[conditions.blocks]]", "[conditions.blocks]", 1);
    let e = parse_err(&broken);
    assert_eq!(e.line, Some(line), "{e}");
    assert!(e.fix.contains("[[conditions.blocks]]"), "{e}");
}

#[test]
fn long_values_are_cut_in_messages() {
    let long = "x".repeat(100_000);
    let text = small_text();
    for (from, to) in [
        ("planner = \"hold_lane\"", format!("planner = \"{long}\"")),
        ("name = \"small\"", format!("name = \"{long}\"")),
        ("scene = \"highway\"", format!("scene = \"{long}\"")),
        (
            "countdown_s = 1.0",
            format!("{long} = 1\ncountdown_s = 1.0"),
        ),
    ] {
        let shown = parse_err(&text.replacen(from, &to, 1)).to_string();
        assert!(shown.len() < 1000, "{} characters", shown.len());
        assert!(shown.contains("characters"), "{shown}");
    }
}

#[test]
fn files_that_are_not_utf8_say_so() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("latin1.toml");
    let mut bytes = small_text().into_bytes();
    bytes.extend(b"# caf\xe9\n");
    std::fs::write(&path, &bytes).unwrap();
    let e = protocol::load(&path).unwrap_err();
    assert!(e.message.contains("not UTF-8"), "{e}");
    assert!(e.fix.contains("UTF-8") && !e.fix.contains("path"), "{e}");
    let e = format!(
        "{:#}",
        SimulatedParticipant::load(&path.display().to_string()).unwrap_err()
    );
    assert!(e.contains("not UTF-8") && e.contains("fix: save"), "{e}");
    let e = format!("{:#}", HumanSpec::load(&path).unwrap_err());
    assert!(e.contains("not UTF-8"), "{e}");
}

#[test]
fn human_spec_errors_give_the_line_and_a_fix() {
    for (text, line) in [
        ("kind = \"role_switching\"\nthreshold = 3\nbeta = -1\n", 3),
        ("kind = \"role_switching\"\n\nwindow = 99\n", 3),
        ("kind = \"role_switching\"\nbogus = 1\n", 2),
        ("kind = \"role_switching\"\nbeta = \"x\"\n", 2),
        (
            "kind = \"rule_based\"\n[robot]\nwindow = 9\n[circle]\nstart = [\"nope\"]\n",
            5,
        ),
        ("kind = \"rule_based\"\n[adaptation]\ncalm = 5000\n", 3),
        ("kind = \"role_switching\"\nbeta = \n", 2),
    ] {
        let e = format!("{:#}", HumanSpec::parse(text).unwrap_err());
        assert!(e.starts_with(&format!("line {line}: ")), "{text}: {e}");
        assert!(e.contains("\n  fix: "), "{text}: {e}");
    }
    let long = format!("kind = \"{}\"\n", "y".repeat(100_000));
    let e = format!("{:#}", HumanSpec::parse(&long).unwrap_err());
    assert!(
        e.len() < 1000 && e.contains("fix:"),
        "{} characters",
        e.len()
    );
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("lk.toml");
    std::fs::write(&path, "kind = \"lane_keeper\"\nspeed = [30, 1e308]\n").unwrap();
    let e = format!(
        "{:#}",
        SimulatedParticipant::load(&path.display().to_string()).unwrap_err()
    );
    assert!(
        e.contains("speed") && e.contains("0 to 60") && e.contains("fix:"),
        "{e}"
    );
}

#[test]
fn an_io_error_names_its_cause_once() {
    let log = SessionLog {
        dir: PathBuf::from("/nonexistent-influence-sim/session"),
    };
    let e = anyhow::Error::from(log.append("events.log", b"x").unwrap_err());
    let shown = format!("{e:#}");
    assert_eq!(
        shown.matches("No such file or directory").count(),
        1,
        "{shown}"
    );
}

fn opts(out: &Path, planner: Option<&str>) -> HeadlessOptions {
    HeadlessOptions {
        protocol: root().join("tests/fixtures/protocols/small.toml"),
        participant: "P06".into(),
        human: "lane_keeper".into(),
        out: out.to_path_buf(),
        seed: None,
        planner: planner.map(str::to_string),
        new_session: false,
        population: None,
    }
}

#[test]
fn a_lost_or_cut_tick_file_is_noticed_on_resume() {
    let out = tempfile::tempdir().unwrap();
    let dir = super::study_damage::partial(out.path(), "P06", 4);
    let file = dir.join("ticks/trial_002.csv");
    let clean = std::fs::read(&file).unwrap();
    std::fs::write(&file, &clean[..clean.len() / 2]).unwrap();
    let err = format!("{:#}", headless::run(&opts(out.path(), None)).unwrap_err());
    assert!(err.contains("tick file of trial 2"), "{err}");
    assert!(err.contains("fix:"), "{err}");
    std::fs::remove_file(&file).unwrap();
    let err = format!("{:#}", headless::run(&opts(out.path(), None)).unwrap_err());
    assert!(err.contains("tick file of trial 2"), "{err}");
    std::fs::write(&file, &clean).unwrap();
    assert!(headless::run(&opts(out.path(), None)).unwrap().resumed);
}

#[test]
fn planner_names_take_either_spelling() {
    let text = small_text().replace("planner = \"hold_lane\"", "planner = \"hold-lane\"");
    let study = protocol::parse(&text, Path::new("p.toml")).unwrap();
    let names: Vec<&str> = study
        .conditions
        .iter()
        .flat_map(|c| &c.blocks)
        .map(|b| b.planner.as_ref().unwrap().name.as_str())
        .collect();
    assert!(names.iter().all(|n| *n == "hold_lane"), "{names:?}");
    let mut s = study.clone();
    s.override_planner("one-step").unwrap();
    assert_eq!(
        s.conditions[0].blocks[0].planner.as_ref().unwrap().name,
        "one_step"
    );
    // headless --planner hold-lane, resumed as hold_lane: the same session.
    let out = tempfile::tempdir().unwrap();
    let r = headless::run(&opts(out.path(), Some("hold-lane"))).unwrap();
    let m = influence_sim::study::log::read_manifest(&r.session_dir).unwrap();
    assert_eq!(m.planner_override.as_deref(), Some("hold_lane"));
}

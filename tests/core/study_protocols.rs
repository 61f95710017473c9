//! Protocol files: every shipped one validates, every broken fixture fails with its own error
//! naming the file, the line and the fix, and no input makes the loader panic.

use influence_sim::study::protocol::{self, ProtocolError};
use proptest::prelude::*;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn every_shipped_protocol_validates() {
    let dir = root().join("study_protocols");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let study = protocol::load(&p).unwrap_or_else(|e| panic!("{e}"));
            assert!(study.total_trials() > 0, "{}", p.display());
            n += 1;
        }
    }
    assert!(
        n >= 3,
        "expected driving_study, existing_methods_study and demo"
    );
}

#[test]
fn shipped_protocols_match_the_paper() {
    let d = protocol::load(&root().join("study_protocols/driving_study.toml")).unwrap();
    assert_eq!(d.total_trials(), 180);
    let names: Vec<_> = d.conditions.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["stackelberg", "noise", "unified"]);
    for c in &d.conditions {
        assert_eq!(c.blocks.len(), 2);
        assert!(c.blocks.iter().all(|b| b.trials == 30 && b.dt == 0.05));
        let survey = &d.surveys[c.survey.expect("survey after each algorithm")];
        let items: Vec<_> = survey.items.iter().map(|i| i.id.as_str()).collect();
        assert_eq!(items, ["predictable", "change"]);
        assert_eq!(survey.scale, 7);
    }
    assert!(d.demographics.is_some());
    // About five minutes of practice in each environment, before the recorded trials.
    assert_eq!(d.practice.len(), 2);
    for p in &d.practice {
        let minutes = p.trials as f64 * p.steps as f64 * p.dt / 60.0;
        assert!((4.5..=5.5).contains(&minutes), "{}: {minutes} min", p.name);
    }
    let e = protocol::load(&root().join("study_protocols/existing_methods_study.toml")).unwrap();
    assert_eq!(e.total_trials(), 36);
    assert!(
        e.conditions
            .iter()
            .flat_map(|c| &c.blocks)
            .all(|b| b.trials == 12 && b.planner.as_ref().unwrap().name == "stackelberg")
    );
    let demo = protocol::load(&root().join("study_protocols/demo.toml")).unwrap();
    let secs: f64 = demo
        .practice
        .iter()
        .chain(demo.conditions.iter().flat_map(|c| &c.blocks))
        .map(|b| b.trials as f64 * b.steps as f64 * b.dt)
        .sum();
    assert!(secs <= 300.0, "the demo drives {secs} s");
}

fn broken(name: &str) -> ProtocolError {
    let p = root().join("tests/fixtures/protocols").join(name);
    match protocol::load(&p) {
        Ok(_) => panic!("{name} validated"),
        Err(e) => e,
    }
}

/// (fixture, line, words in the message, words in the fix)
const CASES: &[(&str, usize, &str, &str)] = &[
    (
        "broken_missing_trials.toml",
        13,
        "missing field `trials`",
        "add `trials = ...`",
    ),
    (
        "broken_wrong_type.toml",
        16,
        "invalid type",
        "the value the message expects",
    ),
    (
        "broken_unknown_planner.toml",
        17,
        "unknown planner 'telepathy'",
        "hold_lane",
    ),
    (
        "broken_zero_trials.toml",
        16,
        "trials = 0",
        "at least 1 trial",
    ),
    (
        "broken_negative_dt.toml",
        17,
        "dt = -0.05",
        "use 0.001 to 1",
    ),
    (
        "broken_duplicate_block.toml",
        19,
        "duplicate block name 'a_highway'",
        "unique",
    ),
    (
        "broken_duplicate_survey_item.toml",
        17,
        "duplicate survey item id 'predictable'",
        "every item of survey 'after' its own id",
    ),
    (
        "broken_unknown_scene.toml",
        15,
        "unknown scene 'motorway'",
        "\"highway\"",
    ),
    (
        "broken_unknown_survey.toml",
        13,
        "survey 'afterwards'",
        "[[surveys]]",
    ),
    (
        "broken_unknown_field.toml",
        16,
        "unknown field `trails`",
        "rename",
    ),
    ("broken_syntax.toml", 14, "", "TOML syntax"),
    (
        "broken_no_conditions.toml",
        1,
        "no conditions",
        "[[conditions]]",
    ),
    (
        "broken_practice_without_length.toml",
        19,
        "neither duration_s nor trials",
        "duration_s = 300",
    ),
];

#[test]
fn each_broken_protocol_gives_its_own_clear_error() {
    let mut messages = std::collections::BTreeSet::new();
    for &(file, line, msg, fix) in CASES {
        let e = broken(file);
        let shown = e.to_string();
        assert!(
            shown.contains(file),
            "{file}: the error must name the file: {shown}"
        );
        assert_eq!(e.line, Some(line), "{file}: {shown}");
        assert!(shown.contains(&format!(":{line}:")), "{file}: {shown}");
        assert!(
            e.message.contains(msg),
            "{file}: message {:?} lacks {msg:?}",
            e.message
        );
        assert!(e.fix.contains(fix), "{file}: fix {:?} lacks {fix:?}", e.fix);
        assert!(
            messages.insert(e.message.clone()),
            "{file}: same message as another case"
        );
    }
    // Every fixture in the folder is covered.
    let n = std::fs::read_dir(root().join("tests/fixtures/protocols"))
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .starts_with("broken_")
        })
        .count();
    assert_eq!(n, CASES.len());
}

#[test]
fn missing_file_is_a_clear_error() {
    let e = protocol::load(Path::new("/nonexistent/protocol.toml")).unwrap_err();
    assert!(e.to_string().contains("cannot read"), "{e}");
}

fn near_valid() -> impl Strategy<Value = String> {
    let base = std::fs::read_to_string(root().join("tests/fixtures/protocols/small.toml")).unwrap();
    let lines: Vec<String> = base.lines().map(str::to_string).collect();
    let n = lines.len();
    (
        proptest::collection::vec((0..n, 0usize..6, "[a-z0-9=\\[\\]\"\\.\\- ]{0,12}"), 1..6),
        Just(lines),
    )
        .prop_map(|(edits, mut lines)| {
            for (i, kind, junk) in edits {
                let i = i % lines.len().max(1);
                match kind {
                    0 => {
                        lines.remove(i);
                    }
                    1 => lines[i] = junk,
                    2 => lines.insert(i, junk),
                    3 => lines[i] = lines[i].replace(|c: char| c.is_ascii_digit(), "-"),
                    4 => lines[i].push_str(&junk),
                    _ => {
                        let l = lines[i].clone();
                        lines.insert(i, l);
                    }
                }
                if lines.is_empty() {
                    lines.push(String::new());
                }
            }
            lines.join("\n")
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = protocol::parse(&text, Path::new("fuzz.toml"));
    }

    #[test]
    fn near_valid_toml_never_panics(text in near_valid()) {
        if let Err(e) = protocol::parse(&text, Path::new("fuzz.toml")) {
            prop_assert!(!e.fix.is_empty());
            prop_assert!(e.to_string().starts_with("fuzz.toml"));
        }
    }
}

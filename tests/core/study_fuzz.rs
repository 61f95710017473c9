//! Hostile inputs: a seeded mutator over the shipped protocols and human specs (numbers replaced
//! by extreme, non-finite, huge or negative values, lines deleted, duplicated or cut,
//! `[[tables]]` turned into `[tables]`), a few hundred cases per run. Every mutant is either
//! refused with a clean error or accepted and then driven (a bounded number of inputs, with the
//! simulated participant, files really written): never a panic, an abort or a hang. Sizes are
//! bounded by validation (docs/protocols.md, "Ranges"), so an accepted mutant cannot allocate
//! terabytes or run for days. And the sizes the issue found are refused, naming field and range.

use influence_sim::study::headless;
use influence_sim::study::participant::SimulatedParticipant;
use influence_sim::study::protocol::{self, limits};
use influence_sim::study::robot::SyncFactory;
use influence_sim::study::session::{NewSession, Session};
use influence_sim::world::{SceneKind, World};
use rand::seq::IndexedRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn tomls(dir: &str) -> Vec<(PathBuf, String)> {
    let mut v: Vec<(PathBuf, String)> = std::fs::read_dir(root().join(dir))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| {
            let t = std::fs::read_to_string(&p).unwrap();
            (p, t)
        })
        .collect();
    v.sort();
    v
}

/// Values a researcher might write.
const PLAUSIBLE: &[&str] = &["1", "2", "3", "5", "0.5", "0.1", "0.02", "12", "30", "200"];

/// Values a hostile user writes.
const VALUES: &[&str] = &[
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "-inf",
    "0",
    "-1",
    "0.0",
    "1e-320",
    "100000000",
    "10000000",
    "1000000000000",
    "9223372036854775807",
    "-9223372036854775808",
    "4294967296",
    "65536",
    "1001",
    "\"x\"",
    "\"\"",
    "true",
    "[]",
    "[1e308, -1]",
    "{}",
];

/// One to three random edits of a TOML text.
fn mutate(text: &str, rng: &mut ChaCha8Rng) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for _ in 0..rng.random_range(1..=3) {
        if lines.is_empty() {
            break;
        }
        let assignments: Vec<usize> = (0..lines.len())
            .filter(|&i| {
                let l = lines[i].trim_start();
                !l.starts_with('#') && l.contains(" = ")
            })
            .collect();
        let i = rng.random_range(0..lines.len());
        match rng.random_range(0..10) {
            0..=5 if !assignments.is_empty() => {
                let j = *assignments.choose(rng).unwrap();
                let key = lines[j].split(" = ").next().unwrap().to_string();
                let v = if rng.random_bool(0.5) {
                    PLAUSIBLE.choose(rng).unwrap()
                } else {
                    VALUES.choose(rng).unwrap()
                };
                lines[j] = format!("{key} = {v}");
            }
            6 => {
                lines.remove(i);
            }
            7 => {
                let l = lines[i].clone();
                lines.insert(i, l);
            }
            8 => {
                // [[array]] -> [table], or the reverse
                if let Some(j) = (0..lines.len()).find(|&j| lines[j].starts_with("[[")) {
                    lines[j] = lines[j].replacen("[[", "[", 1).replacen("]]", "]", 1);
                }
            }
            _ => {
                let l = &lines[i];
                let cut = rng.random_range(0..=l.len());
                if l.is_char_boundary(cut) {
                    lines[i] = l[..cut].to_string();
                }
            }
        }
    }
    lines.join("\n") + "\n"
}

/// Parses, and if accepted runs `inputs` inputs of a session (hold_lane robot: the planners'
/// parameters are validated at parse; running them is the planners' own tests).
fn try_protocol(dir: &Path, k: usize, text: &str, human: &SimulatedParticipant) -> bool {
    let path = dir.join(format!("mutant_{k}.toml"));
    std::fs::write(&path, text).unwrap();
    let study = match protocol::parse(text, &path) {
        Ok(s) => s,
        Err(e) => {
            assert!(!e.fix.is_empty(), "no fix for: {e}");
            return false;
        }
    };
    let driving: f64 = study
        .practice
        .iter()
        .chain(study.conditions.iter().flat_map(|c| &c.blocks))
        .map(|b| b.trials as f64 * b.steps as f64 * b.dt)
        .sum();
    assert!(
        driving <= limits::SESSION_S,
        "accepted a session of {driving} s"
    );
    let session = Session::create(
        &NewSession {
            out_root: dir.join("out"),
            protocol_path: path.clone(),
            participant: format!("P{k}"),
            planner_override: Some("hold_lane".into()),
            simulated_human: Some(human.name.clone()),
            ..Default::default()
        },
        Box::new(SyncFactory),
    );
    // A participant ID without a number under a Latin square is a clean refusal too.
    if let Ok(mut s) = session {
        let mut inputs = 0;
        let driven = headless::drive_while(&mut s, human, &mut |_| {
            inputs += 1;
            inputs <= 400
        });
        if let Err(e) = driven {
            let e = e.to_string();
            assert!(!e.contains("does not advance"), "a session hung: {e}");
            assert!(!e.is_empty());
        }
    }
    true
}

#[test]
fn mutated_protocols_are_refused_cleanly_or_run() {
    let tmp = tempfile::tempdir().unwrap();
    let human = SimulatedParticipant::load("lane_keeper").unwrap();
    let mut bases = tomls("study_protocols");
    bases.extend(tomls("tests/fixtures/protocols"));
    bases.retain(|(p, _)| {
        !p.file_name()
            .unwrap()
            .to_str()
            .unwrap()
            .starts_with("broken")
    });
    let mut rng = ChaCha8Rng::seed_from_u64(22);
    let (mut accepted, cases) = (0, 500);
    for k in 0..cases {
        let (base, text) = bases.choose(&mut rng).unwrap();
        let mutant = mutate(text, &mut rng);
        let ran = catch_unwind(AssertUnwindSafe(|| {
            try_protocol(tmp.path(), k, &mutant, &human)
        }));
        match ran {
            Ok(ok) => accepted += ok as usize,
            Err(_) => panic!(
                "case {k} (from {}) panicked; the mutant:\n{mutant}",
                base.display()
            ),
        }
    }
    eprintln!("{accepted} of {cases} mutants accepted and driven");
    assert!(
        accepted > 10 && accepted < cases,
        "the mutator is too weak or too strong"
    );
}

#[test]
fn mutated_human_specs_are_refused_cleanly_or_drive() {
    let tmp = tempfile::tempdir().unwrap();
    let mut bases = tomls("humans");
    bases.extend(tomls("tests/fixtures/humans"));
    let world = World::from_kind(SceneKind::Highway, 0.05);
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let (mut accepted, cases) = (0, 500);
    for k in 0..cases {
        let (base, text) = bases.choose(&mut rng).unwrap();
        let mutant = mutate(text, &mut rng);
        let path = tmp.path().join(format!("spec_{k}.toml"));
        std::fs::write(&path, &mutant).unwrap();
        let ran = catch_unwind(AssertUnwindSafe(|| {
            // The study loader (lane_keeper and role_switching drivers)...
            if let Ok(p) = SimulatedParticipant::load(&path.display().to_string()) {
                let mut d = p.driver(k as u64, &[]);
                d.begin_interaction(&world, &[]);
                let mut s = world.start::<ChaCha8Rng>(None);
                for _ in 0..40 {
                    let u = d.act(&world, &s, influence_sim::world::Control::ZERO);
                    s = world
                        .step(&s, u, influence_sim::world::Control::ZERO)
                        .expect("a driver's control is finite")
                        .0;
                }
                return true;
            }
            // ... and simulation 2's (rule_based and static specs).
            influence_sim::humans::spec::HumanSpec::parse(&mutant).is_ok()
        }));
        match ran {
            Ok(ok) => accepted += ok as usize,
            Err(_) => panic!(
                "case {k} (from {}) panicked; the mutant:\n{mutant}",
                base.display()
            ),
        }
    }
    eprintln!("{accepted} of {cases} spec mutants accepted");
    assert!(accepted > 10 && accepted < cases);
}

/// The sizes that aborted or hung before: each refused, naming the field and its range.
#[test]
fn sizes_that_aborted_or_hung_are_refused_naming_field_and_range() {
    let small =
        std::fs::read_to_string(root().join("tests/fixtures/protocols/small.toml")).unwrap();
    let cases: &[(&str, &str, &str, &str)] = &[
        ("trials = 5", "trials = 100000000", "trials", "1000"),
        ("trials = 5", "trials = 10000000", "trials", "1000"),
        ("dt = 0.05", "dt = 1e-320", "dt", "0.001"),
        ("dt = 0.05", "dt = nan", "dt", "0.001"),
        (
            "countdown_s = 1.0",
            "countdown_s = 1e308",
            "countdown_s",
            "60",
        ),
        (
            "break_between_conditions_s = 2.0",
            "break_between_conditions_s = 1e308",
            "break_between_conditions_s",
            "3600",
        ),
        ("steps = 30", "steps = 100000000", "steps", "100000"),
        (
            "planning_period = 2",
            "planning_period = 1000000000",
            "planning_period",
            "1000",
        ),
        (
            "planner = \"hold_lane\"\nsurvey",
            "planner = \"unified\"\nplanner_params = { particles = 1000000000000 }\nsurvey",
            "particles",
            "100000",
        ),
    ];
    for (from, to, field, range) in cases {
        assert!(small.contains(from), "{from}");
        let text = small.replacen(from, to, 1);
        let err = protocol::parse(&text, Path::new("p.toml"))
            .err()
            .unwrap_or_else(|| panic!("{to} accepted"))
            .to_string();
        assert!(err.contains(field), "{to}: {err}");
        assert!(err.contains(range), "{to}: {err}");
        assert!(err.contains("fix:"), "{to}: {err}");
    }
    // Many long trials add up: a session may drive up to 12 hours.
    let text = small
        .replace("trials = 5", "trials = 1000")
        .replace("steps = 30", "steps = 1200");
    let err = protocol::parse(&text, Path::new("p.toml"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("hours"), "{err}");
}

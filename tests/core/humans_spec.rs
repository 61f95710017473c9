//! Human specs: the shipped files parse, defaults are what docs/humans.md says, and bad specs
//! fail with errors that name the problem.

use influence_sim::humans::spec::{HumanSpec, MergeRule, Role};
use influence_sim::humans::toy_human;
use influence_sim::toys::ToyKind;
use influence_sim::toys::adaptation::OnExploited;
use std::path::Path;

fn err(text: &str) -> String {
    format!("{:#}", HumanSpec::parse(text).unwrap_err())
}

#[test]
fn every_shipped_spec_parses() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("humans");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let population = path
            .file_name()
            .is_some_and(|f| f.to_string_lossy().starts_with("population_"));
        if population {
            influence_sim::humans::population::Population::load(&path)
                .unwrap_or_else(|e| panic!("{}: {e:#}", path.display()));
        } else if path.extension().is_some_and(|e| e == "toml") {
            HumanSpec::load(&path).unwrap_or_else(|e| panic!("{}: {e:#}", path.display()));
            n += 1;
        }
    }
    assert!(n >= 6, "only {n} specs in humans/");
}

#[test]
fn role_switching_defaults_are_the_papers() {
    let HumanSpec::RoleSwitching(s) = HumanSpec::parse("kind = \"role_switching\"").unwrap() else {
        panic!("wrong kind");
    };
    assert_eq!((s.threshold, s.window), (3, 6));
    assert_eq!(s.start_role, Role::Follower);
    // "Merged in front" as the authors' code counts it: the robot ahead at the end.
    assert_eq!(s.merge, MergeRule::AheadAtEnd);
    assert_eq!(s.decision_period, 1.0);
    assert!(s.revert_on_crash);
    assert_eq!(s.beta, 1.0);
}

#[test]
fn rule_based_defaults_and_overrides_resolve() {
    let spec = HumanSpec::parse(
        "kind = \"rule_based\"\n[adaptation]\nwindow = 8\nthreshold = 5\n[robot]\nthreshold = 2\n\
         on_exploited = { follow_side = \"cycle_left\" }\n",
    )
    .unwrap();
    let HumanSpec::RuleBased(s) = &spec else {
        panic!()
    };
    let circle = s.resolve(ToyKind::Circle, true).unwrap();
    assert_eq!(
        (circle.adaptation.threshold, circle.adaptation.window),
        (5, 8)
    );
    assert_eq!(circle.adaptation.calm, 5);
    let robot = s.resolve(ToyKind::Robot, true).unwrap();
    assert_eq!(
        (robot.adaptation.threshold, robot.adaptation.window),
        (2, 8)
    );
    assert_eq!(
        robot.adaptation.on_exploited,
        OnExploited::Map(vec![3, 0, 2, 3])
    );
    assert_eq!(robot.start, vec![0, 1]);
}

#[test]
fn static_humans_never_adapt() {
    let spec = HumanSpec::parse("kind = \"static\"").unwrap();
    let h = toy_human(&spec, ToyKind::Circle, 3).unwrap();
    assert_eq!(h.adaptation.threshold, usize::MAX);
    assert_eq!(h.adaptation.random_switch, 0.0);
}

#[test]
fn bad_specs_say_what_is_wrong() {
    assert!(err("beta = 1").contains("missing `kind`"));
    assert!(err("kind = \"robotic\"").contains("unknown kind 'robotic'"));
    let e = err("kind = \"role_switching\"\nthreshold = 6\nwindow = 6");
    assert!(
        e.contains("threshold = 6 must be smaller than window = 6"),
        "{e}"
    );
    let e = err("kind = \"role_switching\"\nwindw = 6");
    assert!(e.contains("unknown field `windw`"), "{e}");
    let e = err("kind = \"role_switching\"\nbeta = -1.0");
    assert!(e.contains("beta = -1"), "{e}");
    let e = err("kind = \"role_switching\"\nmerge = \"sideways\"");
    assert!(e.contains("sideways"), "{e}");
    let e = err("kind = \"rule_based\"\n[circle]\nstart = [\"hide\"]");
    assert!(
        e.contains("unknown rule 'hide'") && e.contains("ccw_if_outside"),
        "{e}"
    );
    let e = err("kind = \"rule_based\"\n[adaptation]\nrandom_switch = 1.5");
    assert!(e.contains("random_switch = 1.5"), "{e}");
    let e = err("kind = \"rule_based\"\n[adaptation]\nwindow = 40");
    assert!(e.contains("window = 40"), "{e}");
    let e = err("kind = \"static\"\n[driving]\nstart = []");
    assert!(e.contains("start is empty"), "{e}");
    assert!(err("kind = ").contains("not valid TOML"));
}

#[test]
fn a_role_switching_spec_is_refused_for_simulation_2() {
    let spec = HumanSpec::parse("kind = \"role_switching\"").unwrap();
    let e = toy_human(&spec, ToyKind::Robot, 1).unwrap_err().to_string();
    assert!(
        e.contains("simulation 2 needs a rule_based or static spec"),
        "{e}"
    );
}

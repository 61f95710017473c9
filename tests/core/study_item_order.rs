//! A survey's items in a random order per participant (`order = "random"`): seeded, logged
//! (events.log `survey_order`, and surveys.csv's rows in the order shown), the same on a
//! resume, with a NASA-TLX block moving as one.

use influence_sim::study::log;
use influence_sim::study::robot::SyncFactory;
use influence_sim::study::session::{Input, NewSession, Screen, Session};
use influence_sim::world::Control;
use std::path::Path;

const PROTOCOL: &str = r#"
[study]
name = "order"
seed = 4

[defaults]
dt = 0.05
steps = 10

[session]
countdown_s = 0.0

[[surveys]]
name = "after"
order = "random"
[[surveys.items]]
id = "a"
text = "A"
left = "no"
right = "yes"
[[surveys.items]]
id = "b"
text = "B"
left = "no"
right = "yes"
[[surveys.items]]
id = "c"
text = "C"
left = "no"
right = "yes"
[[surveys.items]]
id = "tlx"
type = "tlx"
[[surveys.items]]
id = "d"
text = "D"
left = "no"
right = "yes"

[[conditions]]
name = "cruise"
planner = "hold_lane"
survey = "after"
[[conditions.blocks]]
name = "cruise_highway"
scene = "highway"
trials = 1
"#;

/// Drives to the survey and returns its item ids in the order shown, and the session.
fn to_survey(out: &Path, protocol: &Path, id: &str) -> (Session, Vec<String>) {
    let mut s = Session::open(
        &NewSession {
            out_root: out.to_path_buf(),
            protocol_path: protocol.to_path_buf(),
            participant: id.into(),
            ..Default::default()
        },
        Box::new(SyncFactory),
    )
    .unwrap();
    let mut now = 0.0;
    for _ in 0..1000 {
        if let Screen::Survey(f) = s.screen() {
            let ids = f.spec.items.iter().map(|i| i.id.clone()).collect();
            return (s, ids);
        }
        now += 0.05;
        let input = match s.screen() {
            Screen::Trial(_) => Input::Tick {
                human: Control::new(0.0, 1.0),
            },
            Screen::Countdown { .. } => Input::Time,
            _ => Input::Continue,
        };
        s.handle(now, input);
    }
    panic!("no survey");
}

#[test]
fn items_come_in_each_participants_own_order_logged_and_kept_on_resume() {
    let tmp = tempfile::tempdir().unwrap();
    let protocol = tmp.path().join("order.toml");
    std::fs::write(&protocol, PROTOCOL).unwrap();
    let out = tmp.path().join("data");
    let tlx: Vec<String> = influence_sim::study::tlx::items("tlx", false, false)
        .into_iter()
        .map(|i| i.id)
        .collect();
    let mut orders = std::collections::BTreeSet::new();
    for id in ["P01", "P02", "P03", "P04", "P05"] {
        let (s, shown) = to_survey(&out, &protocol, id);
        // The TLX's six subscales together and in their order.
        let at = shown.iter().position(|i| *i == tlx[0]).unwrap();
        assert_eq!(shown[at..at + 6], tlx[..], "{shown:?}");
        let mut sorted = shown.clone();
        sorted.sort();
        let mut all: Vec<String> = ["a", "b", "c", "d"].iter().map(|s| s.to_string()).collect();
        all.extend(tlx.iter().cloned());
        all.sort();
        assert_eq!(sorted, all, "every item once");
        orders.insert(shown.clone());
        // Resumed before answering: the same order.
        drop(s);
        let (mut s, again) = to_survey(&out, &protocol, id);
        assert_eq!(again, shown, "{id}: the order changed on resume");
        for (i, item) in again.iter().enumerate() {
            let value = if tlx.contains(item) { "50" } else { "4" };
            s.handle(
                100.0,
                Input::SurveySet {
                    item: i,
                    value: value.into(),
                },
            );
        }
        s.handle(100.0, Input::SurveySubmit);
        let rows: Vec<String> = log::read_surveys(s.dir())
            .unwrap()
            .into_iter()
            .map(|r| r.item)
            .collect();
        assert_eq!(rows, shown, "surveys.csv in the order shown");
        let logged = log::read_events(s.dir())
            .unwrap()
            .into_iter()
            .find(|e| e.kind == "survey_order")
            .expect("survey_order logged")
            .detail;
        assert_eq!(logged, format!("survey:after:cruise: {}", shown.join(" ")));
    }
    assert!(
        orders.len() >= 3,
        "five participants, {} orders",
        orders.len()
    );
}

#[test]
fn an_unknown_order_is_refused_at_its_line() {
    let text = PROTOCOL.replace("order = \"random\"", "order = \"shuffled\"");
    let e = influence_sim::study::protocol::parse(&text, Path::new("p.toml")).unwrap_err();
    assert_eq!(
        e.line,
        Some(text.lines().position(|l| l.starts_with("order")).unwrap() + 1),
        "{e}"
    );
    assert!(
        e.to_string().contains("fixed") && e.to_string().contains("random"),
        "{e}"
    );
}

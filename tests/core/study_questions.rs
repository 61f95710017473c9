//! Question types and the consent screen: each type is validated in the protocol and in the
//! form, nothing is pre-selected, optional questions may be left out, the NASA-TLX scores as
//! a hand computation does, a declined consent ends the session with nothing else recorded, and
//! a shipped protocol with every type runs headless, replays and analyses with the TLX per
//! condition.

use influence_sim::analysis::analyze::{self, LikertTest, Options};
use influence_sim::replay::replay_session;
use influence_sim::study::headless::{self, HeadlessOptions};
use influence_sim::study::log;
use influence_sim::study::protocol::{self, FieldKind};
use influence_sim::study::resume;
use influence_sim::study::robot::SyncFactory;
use influence_sim::study::session::{Input, NewSession, Response, Screen, Session};
use influence_sim::study::survey::SurveyForm;
use influence_sim::study::tlx;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn workload() -> PathBuf {
    root().join("study_protocols/workload_study.toml")
}

/// A survey of every type but the TLX, from TOML items.
fn survey_with(items: &str) -> Result<protocol::Study, protocol::ProtocolError> {
    let text = format!(
        r#"
[study]
name = "q"
seed = 1
[[surveys]]
name = "s"
{items}
[[conditions]]
name = "c"
planner = "hold_lane"
survey = "s"
[[conditions.blocks]]
name = "b"
scene = "highway"
trials = 1
steps = 5
"#
    );
    protocol::parse(&text, Path::new("q.toml"))
}

const EVERY_TYPE: &str = r#"
[[surveys.items]]
id = "l"
text = "Likert"
left = "no"
right = "yes"
[[surveys.items]]
id = "c"
type = "choice"
text = "Choice"
options = ["a", "b", "c"]
[[surveys.items]]
id = "m"
type = "multi"
text = "Multi"
options = ["x", "y", "z"]
max_choices = 2
[[surveys.items]]
id = "t"
type = "text"
text = "Text"
min_chars = 3
max_chars = 10
[[surveys.items]]
id = "n"
type = "number"
text = "Number"
min = 1
max = 5
[[surveys.items]]
id = "v"
type = "slider"
text = "Slider"
left = "low"
right = "high"
step = 10
[[surveys.items]]
id = "o"
type = "text"
text = "Optional"
optional = true
"#;

#[test]
fn tlx_scores_as_computed_by_hand() {
    // Ratings of the six subscales; in the pairs the participant always picks the subscale
    // ranked higher in mental > effort > temporal > performance > frustration > physical, so
    // the weights are 5, 0, 3, 2, 4, 1 (sum 15).
    let ratings = [70.0, 20.0, 55.0, 30.0, 65.0, 40.0];
    let rank = [5, 0, 3, 2, 4, 1];
    let mut answers = BTreeMap::new();
    for (k, r) in ratings.iter().enumerate() {
        answers.insert(tlx::rating_id("tlx", k), r.to_string());
    }
    for (a, b) in tlx::pairs() {
        let pick = if rank[a] > rank[b] { a } else { b };
        answers.insert(
            tlx::pair_id("tlx", a, b),
            tlx::SUBSCALES[pick].name.to_string(),
        );
    }
    let s = tlx::score_answers("tlx", &answers).unwrap();
    // Raw: (70 + 20 + 55 + 30 + 65 + 40) / 6 = 280 / 6.
    assert!((s.raw - 280.0 / 6.0).abs() < 1e-12, "{}", s.raw);
    assert_eq!(s.weights, Some([5, 0, 3, 2, 4, 1]));
    // Weighted: (70*5 + 20*0 + 55*3 + 30*2 + 65*4 + 40*1) / 15 = 875 / 15.
    assert!(
        (s.weighted.unwrap() - 875.0 / 15.0).abs() < 1e-12,
        "{:?}",
        s.weighted
    );
    // Without the pairs: raw only.
    let raw_only: BTreeMap<String, String> = answers
        .into_iter()
        .filter(|(k, _)| !k.contains("_pair_"))
        .collect();
    let s = tlx::score_answers("tlx", &raw_only).unwrap();
    assert_eq!((s.weights, s.weighted), (None, None));
}

#[test]
fn the_tlx_block_is_six_sliders_and_fifteen_pairs_with_the_standard_anchors() {
    let study = protocol::load(&workload()).unwrap();
    let s = &study.surveys[0];
    assert_eq!(s.tlx.len(), 1);
    assert!(s.tlx[0].weights);
    let ratings: Vec<_> = s
        .items
        .iter()
        .filter(|i| i.id.starts_with("tlx_") && !i.id.contains("_pair_"))
        .collect();
    assert_eq!(ratings.len(), 6);
    for i in &ratings {
        assert_eq!(
            i.kind,
            FieldKind::Slider {
                min: 0.0,
                max: 100.0,
                step: 5.0
            }
        );
    }
    let perf = ratings.iter().find(|i| i.id == "tlx_performance").unwrap();
    assert_eq!(
        (perf.left.as_str(), perf.right.as_str()),
        ("Perfect", "Failure")
    );
    let mental = ratings.iter().find(|i| i.id == "tlx_mental").unwrap();
    assert_eq!(
        (mental.left.as_str(), mental.right.as_str()),
        ("Very Low", "Very High")
    );
    assert!(mental.text.contains("How mentally demanding was the task?"));
    let pairs = s.items.iter().filter(|i| i.id.contains("_pair_")).count();
    assert_eq!(pairs, 15);
    assert!(
        study.consent.is_some(),
        "the shipped protocol asks for consent"
    );
    let kinds: Vec<&str> = s.items.iter().map(|i| i.kind.name()).collect();
    for k in ["likert", "slider", "choice", "text"] {
        assert!(kinds.contains(&k), "{k} missing from {kinds:?}");
    }
}

#[test]
fn each_type_refuses_what_it_cannot_take() {
    let cases = [
        (
            "[[surveys.items]]\nid = \"x\"\ntype = \"choice\"\ntext = \"t\"\noptions = [\"one\"]",
            "at least two options",
        ),
        (
            "[[surveys.items]]\nid = \"x\"\ntype = \"slider\"\ntext = \"t\"\nleft = \"a\"\n\
             right = \"b\"\nstep = 7",
            "does not divide",
        ),
        (
            "[[surveys.items]]\nid = \"x\"\ntype = \"multi\"\ntext = \"t\"\n\
             options = [\"a\", \"b\"]\nmin_choices = 3",
            "do not fit",
        ),
        (
            "[[surveys.items]]\nid = \"x\"\ntext = \"t\"\nleft = \"a\"\nright = \"b\"\n\
             options = [\"a\", \"b\"]",
            "takes no `options`",
        ),
        (
            "[[surveys.items]]\nid = \"x\"\ntype = \"slider\"\ntext = \"t\"",
            "no left label",
        ),
        (
            "[[surveys.items]]\nid = \"x\"\ntype = \"text\"\ntext = \"t\"\nmax_chars = 0",
            "not a range of lengths",
        ),
        (
            "[[surveys.items]]\nid = \"tlx\"\ntype = \"tlx\"\n[[surveys.items]]\n\
             id = \"tlx_mental\"\ntext = \"t\"\nleft = \"a\"\nright = \"b\"",
            "duplicate survey item id 'tlx_mental'",
        ),
    ];
    for (items, want) in cases {
        let e = survey_with(items).unwrap_err().to_string();
        assert!(e.contains(want), "{items}\n-> {e}");
        assert!(e.contains("q.toml:"), "names the line: {e}");
    }
    let e = protocol::parse(
        "[study]\nname = \"q\"\nseed = 1\n[demographics]\n[[demographics.fields]]\nid = \"w\"\n\
         kind = \"tlx\"\n[[conditions]]\nname = \"c\"\nplanner = \"hold_lane\"\n\
         [[conditions.blocks]]\nname = \"b\"\nscene = \"highway\"\ntrials = 1\n",
        Path::new("q.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("belongs in a survey"), "{e}");
    assert!(survey_with(EVERY_TYPE).is_ok());
}

#[test]
fn every_type_is_validated_in_the_form_and_nothing_is_preselected() {
    let study = survey_with(EVERY_TYPE).unwrap();
    let mut f = SurveyForm::new(study.surveys[0].clone(), "c".into(), 10.0);
    assert!(f.values.iter().all(Option::is_none), "nothing pre-selected");
    assert!(!f.can_continue());
    let refused = [
        (0, "8"),
        (1, "d"),
        (2, "x|y|z"),
        (2, "x|x"),
        (3, "ab"),
        (3, "eleven chars"),
        (4, "6"),
        (4, "two"),
        (5, "55"),
        (5, "110"),
    ];
    for (i, v) in refused {
        assert!(f.set(i, v, 11.0).is_err(), "item {i} took {v:?}");
        assert_eq!(f.values[i], None, "a refused value changes nothing");
    }
    let accepted = [
        (0, "7"),
        (1, "b"),
        (2, "x|z"),
        (3, "two\nlines"),
        (4, "2.5"),
        (5, "60"),
    ];
    for (k, (i, v)) in accepted.iter().enumerate() {
        f.set(*i, v, 12.0 + k as f64).unwrap();
    }
    assert_eq!(
        f.toggled(2, 1),
        "x|y|z",
        "ticking y keeps the options' order"
    );
    assert_eq!(f.toggled(2, 0), "z");
    assert!(f.can_continue(), "the optional question may stay empty");
    let answers = f.submit().unwrap();
    let got: Vec<(&str, &str)> = answers
        .iter()
        .map(|a| (a.item.as_str(), a.response.as_str()))
        .collect();
    assert_eq!(
        got,
        [
            ("l", "7"),
            ("c", "b"),
            ("m", "x|z"),
            ("t", "two\nlines"),
            ("n", "2.5"),
            ("v", "60"),
            ("o", "")
        ]
    );
    // Response times run from the screen appearing to each item's last change.
    assert_eq!(answers[0].response_time_s, 2.0);
    assert_eq!(answers[5].response_time_s, 7.0);
    assert_eq!(answers[6].response_time_s, 0.0);
}

fn consent_protocol(dir: &Path) -> PathBuf {
    let text = r#"
[study]
name = "consent"
seed = 3
[consent]
title = "Consent"
text = "You will drive."
[demographics]
[[demographics.fields]]
id = "age"
text = "Age"
kind = "number"
[[conditions]]
name = "c"
planner = "hold_lane"
[[conditions.blocks]]
name = "b"
scene = "highway"
trials = 1
steps = 5
"#;
    let p = dir.join("consent.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn declining_consent_ends_the_session_with_nothing_else_recorded() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = NewSession {
        out_root: tmp.path().join("data"),
        protocol_path: consent_protocol(tmp.path()),
        participant: "P01".into(),
        ..Default::default()
    };
    let mut s = Session::create(&cfg, Box::new(SyncFactory)).unwrap();
    assert!(
        matches!(s.screen(), Screen::Consent(_)),
        "consent comes first"
    );
    // Nothing else is accepted on the consent screen.
    let set = Input::DemographicsSet {
        field: 0,
        value: "30".into(),
    };
    assert_eq!(s.handle(1.0, set), Response::Ignored);
    assert_eq!(s.handle(2.0, Input::ConsentDecline), Response::Accepted);
    assert!(matches!(s.screen(), Screen::Declined { .. }));
    assert!(s.is_finished());
    assert_eq!(s.handle(3.0, Input::Continue), Response::Ignored);
    let dir = s.dir().to_path_buf();
    drop(s);
    let events = log::read_events(&dir).unwrap();
    let kinds: Vec<&str> = events.iter().map(|e| e.kind.as_str()).collect();
    assert_eq!(kinds, ["session_start", "consent_declined"]);
    assert!(log::read_surveys(&dir).unwrap().is_empty());
    assert!(log::read_trials(&dir).unwrap().is_empty());
    // Not offered for resuming, not resumable by hand, and not a completed session.
    assert_eq!(
        resume::find_unfinished(&cfg.out_root, "consent", "P01"),
        None
    );
    assert_eq!(
        resume::find_completed(&cfg.out_root, "consent", "P01"),
        None
    );
    let e = Session::resume(&dir, Box::new(SyncFactory)).err().unwrap();
    assert!(e.to_string().contains("declined consent"), "{e}");
    // Starting the participant again starts a new session, at the consent screen.
    let again = Session::open(&cfg, Box::new(SyncFactory)).unwrap();
    assert_ne!(again.dir(), dir);
    assert!(matches!(again.screen(), Screen::Consent(_)));
}

#[test]
fn agreeing_goes_on_and_a_resume_does_not_ask_again() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = NewSession {
        out_root: tmp.path().join("data"),
        protocol_path: consent_protocol(tmp.path()),
        participant: "P02".into(),
        ..Default::default()
    };
    let mut s = Session::create(&cfg, Box::new(SyncFactory)).unwrap();
    assert_eq!(s.handle(1.0, Input::ConsentAgree), Response::Accepted);
    assert!(matches!(s.screen(), Screen::Demographics(_)));
    let dir = s.dir().to_path_buf();
    drop(s);
    let events = std::fs::read_to_string(dir.join(log::EVENTS)).unwrap();
    assert!(events.contains("\tconsent_given\t"), "{events}");
    assert!(events.contains("\tstep_done\tconsent"), "{events}");
    let s = Session::resume(&dir, Box::new(SyncFactory)).unwrap();
    assert!(matches!(s.screen(), Screen::Demographics(_)));
}

#[test]
fn a_multi_line_answer_is_logged_whole_and_read_back() {
    let tmp = tempfile::tempdir().unwrap();
    let items = "[[surveys.items]]\nid = \"t\"\ntype = \"text\"\ntext = \"Say\"\n";
    let text = format!(
        "[study]\nname = \"ml\"\nseed = 2\n[[surveys]]\nname = \"s\"\n{items}\
         [[conditions]]\nname = \"c\"\nplanner = \"hold_lane\"\nsurvey = \"s\"\n\
         [[conditions.blocks]]\nname = \"b\"\nscene = \"highway\"\ntrials = 1\nsteps = 5\n"
    );
    let p = tmp.path().join("ml.toml");
    std::fs::write(&p, text).unwrap();
    let cfg = HeadlessOptions {
        protocol: p.clone(),
        participant: "P01".into(),
        human: "lane_keeper".into(),
        out: tmp.path().join("data"),
        seed: None,
        planner: None,
        new_session: false,
        population: None,
    };
    // Run the trial headless up to the survey, then answer it by hand.
    let mut s = Session::open(
        &NewSession {
            out_root: cfg.out.clone(),
            protocol_path: p,
            participant: "P01".into(),
            ..Default::default()
        },
        Box::new(SyncFactory),
    )
    .unwrap();
    let mut now = 0.0;
    while !matches!(s.screen(), Screen::Survey(_)) {
        now += 0.05;
        let input = match s.screen() {
            Screen::Trial(_) => Input::Tick {
                human: Default::default(),
            },
            _ => Input::Time,
        };
        s.handle(now, input);
        assert!(now < 100.0, "no survey reached");
    }
    let answer = "first line, \"quoted\"\nsecond line";
    let set = Input::SurveySet {
        item: 0,
        value: answer.into(),
    };
    assert_eq!(s.handle(now, set), Response::Accepted);
    assert_eq!(s.handle(now, Input::SurveySubmit), Response::Accepted);
    let dir = s.dir().to_path_buf();
    drop(s);
    let rows = log::read_surveys(&dir).unwrap();
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0].response, answer);
    let report = replay_session(&dir).unwrap();
    assert!(report.ok, "{:?}", report.first_mismatch);
}

/// The shipped workload protocol, headless for two participants (hold_lane for speed):
/// every type logged with a response time, replayed, and analysed with the TLX per condition.
#[test]
fn the_workload_protocol_runs_replays_and_analyses_with_the_tlx_per_condition() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("data");
    let mut dirs = Vec::new();
    for p in ["P01", "P02", "P03"] {
        let r = headless::run(&HeadlessOptions {
            protocol: workload(),
            participant: p.into(),
            human: "lane_keeper".into(),
            out: out.clone(),
            seed: None,
            planner: Some("hold_lane".into()),
            new_session: false,
            population: None,
        })
        .unwrap();
        dirs.push(r.session_dir);
    }
    for dir in &dirs {
        let rows = log::read_surveys(dir).unwrap();
        let item = |id: &str| rows.iter().find(|r| r.item == id).unwrap();
        let tlx: Vec<_> = rows
            .iter()
            .filter(|r| r.item.starts_with("tlx_") && !r.item.contains("_pair_"))
            .collect();
        assert_eq!(tlx.len(), 12, "six ratings after each of two conditions");
        for r in &tlx {
            let v: f64 = r.response.parse().unwrap();
            assert!(v % 5.0 == 0.0 && (0.0..=100.0).contains(&v), "{r:?}");
        }
        assert!(item("who_first").response.len() > 2);
        assert!(item("drives").response.split('|').count() >= 1);
        assert!(!item("comments").response.is_empty());
        assert!(rows.iter().all(|r| r.response_time_s >= 0.0));
        let events = std::fs::read_to_string(dir.join(log::EVENTS)).unwrap();
        assert!(events.contains("\tstep_done\tconsent"));
        let report = replay_session(dir).unwrap();
        assert!(report.ok, "{:?}", report.first_mismatch);
    }
    let a = analyze::run(
        &out.join("workload_study"),
        &Options {
            out: tmp.path().join("analysis"),
            decay_k: 1,
            likert_test: LikertTest::Both,
            skip_bad_rows: false,
            power: false,
            selection: Default::default(),
        },
    )
    .unwrap();
    assert_eq!(a.tlx.len(), 1);
    let t = &a.tlx[0];
    let conditions: Vec<&str> = t.raw.summary.iter().map(|s| s.condition.as_str()).collect();
    assert_eq!(conditions, ["stackelberg", "unified"]);
    assert!(t.raw.summary.iter().all(|s| s.n == 3));
    let w = t.weighted.as_ref().expect("weights = true");
    assert!(w.comparison.paired_t.is_some(), "{:?}", w.comparison.notes);
    assert!(
        t.raw.comparison.paired_t.is_some(),
        "{:?}",
        t.raw.comparison.notes
    );
    // The likert item only among the Likert results; the slider among the sliders; choices
    // counted; text exported, never averaged.
    let likert: Vec<&str> = a.likert.iter().map(|i| i.item.as_str()).collect();
    assert_eq!(likert, ["predictable"]);
    let sliders: Vec<&str> = a.sliders.iter().map(|i| i.item.as_str()).collect();
    assert_eq!(sliders, ["safe"]);
    let who = a.choices.iter().find(|c| c.item == "who_first").unwrap();
    let answered: usize = who.conditions.iter().map(|c| c.answers).sum();
    assert_eq!(answered, 6);
    assert_eq!(
        who.options,
        ["The autonomous car", "I did", "It varied"],
        "in the protocol's order"
    );
    let counted: usize = who.conditions.iter().flat_map(|c| c.counts.values()).sum();
    assert_eq!(counted, 6, "one option per answer");
    assert_eq!(a.text_answers, 6);
    let report = std::fs::read_to_string(tmp.path().join("analysis/report.md")).unwrap();
    assert!(report.contains("## NASA-TLX"), "{report}");
    assert!(report.contains("| Weighted TLX |"), "{report}");
    let csv = std::fs::read_to_string(tmp.path().join("analysis/tlx.csv")).unwrap();
    assert_eq!(
        csv.lines().count(),
        1 + 6,
        "a row per participant and condition"
    );
    let texts = std::fs::read_to_string(tmp.path().join("analysis/text_answers.csv")).unwrap();
    assert!(texts.contains("Anything else you noticed"), "{texts}");
    assert!(tmp.path().join("analysis/tlx.png").is_file());
}

/// A form cut off by a crash is removed from the end of surveys.csv before it is asked again;
/// with free-text answers holding line breaks, the rows are found by the CSV reader, so the
/// whole form before it stays, line breaks and all.
#[test]
fn a_form_cut_off_after_multi_line_answers_is_removed_whole() {
    use influence_sim::study::participant::SimulatedParticipant;
    let tmp = tempfile::tempdir().unwrap();
    let items = "[[surveys.items]]\nid = \"a\"\ntype = \"text\"\ntext = \"A\"\n\
                 [[surveys.items]]\nid = \"b\"\ntype = \"text\"\ntext = \"B\"\n";
    let cond = |c: &str| {
        format!(
            "[[conditions]]\nname = \"{c}\"\nplanner = \"hold_lane\"\nsurvey = \"s\"\n\
             [[conditions.blocks]]\nname = \"{c}_b\"\nscene = \"highway\"\ntrials = 1\n\
             steps = 5\n"
        )
    };
    let text = format!(
        "[study]\nname = \"cut\"\nseed = 4\n[counterbalance]\nconditions = \"fixed\"\n\
         [[surveys]]\nname = \"s\"\n{items}{}{}",
        cond("c1"),
        cond("c2")
    );
    let p = tmp.path().join("cut.toml");
    std::fs::write(&p, text).unwrap();
    let mut s = Session::open(
        &NewSession {
            out_root: tmp.path().join("data"),
            protocol_path: p,
            participant: "P01".into(),
            ..Default::default()
        },
        Box::new(SyncFactory),
    )
    .unwrap();
    let human = SimulatedParticipant::load("lane_keeper").unwrap();
    let until = |key: &'static str| move |s: &Session| s.step_key() != key;
    headless::drive_while(&mut s, &human, &mut until("survey:s:c1")).unwrap();
    for (i, v) in ["one\ntwo", "three\n\nfour, \"five\""].iter().enumerate() {
        let set = Input::SurveySet {
            item: i,
            value: v.to_string(),
        };
        assert_eq!(s.handle(100.0, set), Response::Accepted);
    }
    assert_eq!(s.handle(101.0, Input::SurveySubmit), Response::Accepted);
    headless::drive_while(&mut s, &human, &mut until("survey:s:c2")).unwrap();
    let dir = s.dir().to_path_buf();
    drop(s);
    let whole = log::read_surveys(&dir).unwrap();
    assert_eq!(whole.len(), 2);
    // The crash: the second form's first answer appended, its second not, its step not done.
    let mut partial = whole[0].clone();
    partial.condition = "c2".into();
    partial.condition_position = 2;
    partial.response = "cut\noff".into();
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    w.serialize(&partial).unwrap();
    let bytes = w.into_inner().unwrap();
    let path = dir.join(log::SURVEYS);
    let mut all = std::fs::read(&path).unwrap();
    all.extend(bytes);
    std::fs::write(&path, all).unwrap();
    let s = Session::resume(&dir, Box::new(SyncFactory)).unwrap();
    assert_eq!(s.step_key(), "survey:s:c2", "the cut form is asked again");
    drop(s);
    assert_eq!(
        log::read_surveys(&dir).unwrap(),
        whole,
        "the first form stays whole"
    );
    let events = std::fs::read_to_string(dir.join(log::EVENTS)).unwrap();
    assert!(events.contains("survey_incomplete"), "{events}");
}

/// The TLX pairs are shown (and logged) in an order of the participant's own: the same for the
/// same participant, another for another.
#[test]
fn the_tlx_pairs_come_in_each_participants_own_order() {
    let tmp = tempfile::tempdir().unwrap();
    let order = |out: &str, participant: &str| -> Vec<String> {
        let r = headless::run(&HeadlessOptions {
            protocol: workload(),
            participant: participant.into(),
            human: "lane_keeper".into(),
            out: tmp.path().join(out),
            seed: None,
            planner: Some("hold_lane".into()),
            new_session: false,
            population: None,
        })
        .unwrap();
        log::read_surveys(&r.session_dir)
            .unwrap()
            .into_iter()
            .filter(|r| r.item.contains("_pair_"))
            .map(|r| r.item)
            .take(15)
            .collect()
    };
    let first = order("a", "P01");
    let mut sorted = first.clone();
    sorted.sort();
    let mut sheet: Vec<String> = tlx::pairs()
        .into_iter()
        .map(|(a, b)| tlx::pair_id("tlx", a, b))
        .collect();
    sheet.sort();
    assert_eq!(sorted, sheet, "all 15 pairs, once each");
    assert_eq!(
        order("b", "P01"),
        first,
        "the same participant: the same order"
    );
    assert_ne!(
        order("c", "P02"),
        first,
        "another participant: another order"
    );
}

/// Issue 36, item 15: "None of these" can stand alone (`exclusive`), and a number is written
/// with digits (a typed `2e1` was stored as `2e1`).
#[test]
fn an_exclusive_option_stands_alone_and_numbers_are_plain_decimals() {
    let multi = r#"
[[surveys.items]]
id = "m"
type = "multi"
text = "Which?"
options = ["x", "y", "None of these"]
exclusive = ["None of these"]
[[surveys.items]]
id = "n"
type = "number"
text = "Number"
min = 1
max = 50
"#;
    let study = survey_with(multi).unwrap();
    let mut f = SurveyForm::new(study.surveys[0].clone(), "c".into(), 0.0);
    assert!(
        f.set(0, "x|None of these", 1.0).is_err(),
        "combined with another option"
    );
    f.set(0, "x|y", 1.0).unwrap();
    // Ticking the exclusive option clears the others; ticking another clears it.
    assert_eq!(f.toggled(0, 2), "None of these");
    f.set(0, "None of these", 2.0).unwrap();
    assert_eq!(f.toggled(0, 0), "x");
    for bad in ["2e1", "0x14", "inf", "1.", ".5", "+3", "1,5"] {
        assert!(f.set(1, bad, 3.0).is_err(), "{bad} was taken");
    }
    f.set(1, "20", 3.0).unwrap();
    f.set(1, "-0", 3.0).err();
    f.set(1, "12.5", 3.0).unwrap();
    // Validated with a line and a fix.
    let e = survey_with(&multi.replace(r#"exclusive = ["None of these"]"#, r#"exclusive = ["w"]"#))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("'w' is not one of its options") && e.contains("fix:"),
        "{e}"
    );
    let e = survey_with(&multi.replace(
        r#"exclusive = ["None of these"]"#,
        "exclusive = [\"None of these\"]\nmin_choices = 2",
    ))
    .unwrap_err()
    .to_string();
    assert!(e.contains("min_choices"), "{e}");
    let e = survey_with(&multi.replace(
        "min = 1\nmax = 50",
        "min = 1\nmax = 50\nexclusive = [\"x\"]",
    ))
    .unwrap_err()
    .to_string();
    assert!(e.contains("takes no `exclusive`"), "{e}");
}

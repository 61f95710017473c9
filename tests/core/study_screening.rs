//! Screening (qualifying questions with correct answers, a pass rule and retries) and practice
//! to a criterion, through the real session state machine and its files: who passes, who is
//! screened out (over, not resumable, no slot used), what practice.csv holds, and a resume
//! that finds a decision cut off by a kill makes it again.

use influence_sim::study::log::{self, PracticeRow, SessionLog, SurveyRow};
use influence_sim::study::resume;
use influence_sim::study::robot::SyncFactory;
use influence_sim::study::session::{Input, NewSession, Response, Screen, Session};
use influence_sim::world::Control;
use std::path::{Path, PathBuf};

fn fixture() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/protocols/screening.toml")
}

/// The fixture with `from` replaced by `to` (asserted present), written into `dir`.
fn variant(dir: &Path, from: &str, to: &str) -> PathBuf {
    let text = std::fs::read_to_string(fixture()).unwrap();
    assert!(text.contains(from), "the fixture has no {from:?}");
    let path = dir.join("variant.toml");
    std::fs::write(&path, text.replace(from, to)).unwrap();
    path
}

fn cfg(out: &Path, protocol: &Path, participant: &str) -> NewSession {
    NewSession {
        out_root: out.to_path_buf(),
        protocol_path: protocol.to_path_buf(),
        participant: participant.into(),
        ..Default::default()
    }
}

fn open(out: &Path, protocol: &Path, participant: &str) -> anyhow::Result<Session> {
    Session::open(&cfg(out, protocol, participant), Box::new(SyncFactory))
}

fn events(s: &Session) -> Vec<(String, String)> {
    log::read_events(s.dir())
        .unwrap()
        .into_iter()
        .map(|e| (e.kind, e.detail))
        .collect()
}

fn has(s: &Session, kind: &str, detail_starts: &str) -> bool {
    events(s)
        .iter()
        .any(|(k, d)| k == kind && d.starts_with(detail_starts))
}

/// Answers the screening form on screen: `right` answers every scored question correctly,
/// else only the first (one of the two needed).
fn answer_screening(s: &mut Session, now: f64, right: bool) -> Response {
    let Screen::Survey(f) = s.screen() else {
        panic!("not on the screening form");
    };
    assert_eq!(f.spec.name, "screening");
    let answers = [
        "Reach the end safely",
        if right { "Arrow keys|W A S D" } else { "Mouse" },
        if right { "3" } else { "4" },
    ];
    for (i, a) in answers.iter().enumerate() {
        let r = s.handle(
            now,
            Input::SurveySet {
                item: i,
                value: a.to_string(),
            },
        );
        assert_eq!(r, Response::Accepted, "answer {a}");
    }
    s.handle(now, Input::SurveySubmit)
}

/// Drives the trial or practice drive on screen to its end with acceleration `throttle` (1 moves
/// on; -8, the hardest brake, falls short of the criterion's lane progress); clears countdowns and text screens on the way.
fn drive(s: &mut Session, now: &mut f64, throttle: f64) {
    let start = screen_name(s);
    assert!(
        start.starts_with("practice:") || start.starts_with("trial:"),
        "{start}"
    );
    while screen_name(s) == start {
        let input = match s.screen() {
            Screen::Countdown { remaining_s, .. } => {
                *now += remaining_s;
                Input::Time
            }
            _ => {
                *now += 0.05;
                Input::Tick {
                    human: Control::new(0.0, throttle),
                }
            }
        };
        s.handle(*now, input);
    }
}

fn screen_name(s: &Session) -> String {
    match s.screen() {
        Screen::Text { title, .. } => format!("text:{title}"),
        Screen::Survey(f) => format!("survey:{}", f.spec.name),
        Screen::Trial(v) | Screen::Countdown { trial: v, .. } if v.practice => {
            format!("practice:{}", v.trial_in_block)
        }
        Screen::Trial(v) | Screen::Countdown { trial: v, .. } => {
            format!("trial:{}", v.trial_overall)
        }
        Screen::ScreenedOut { .. } => "screened_out".into(),
        Screen::End { .. } => "end".into(),
        _ => "other".into(),
    }
}

#[test]
fn a_participant_who_answers_right_passes_at_once_and_skips_the_retry() {
    let out = tempfile::tempdir().unwrap();
    let mut s = open(out.path(), &fixture(), "P01").unwrap();
    assert_eq!(screen_name(&s), "text:How to drive");
    s.handle(0.0, Input::Continue);
    assert_eq!(answer_screening(&mut s, 1.0, true), Response::Accepted);
    assert_eq!(screen_name(&s), "practice:1");
    assert!(has(&s, "screening_passed", "try 1: 3 of 3 right, 2 needed"));
    // The retry's note, instructions and form are passed over, each logged.
    for key in [
        "screening:retry:2",
        "instructions:0:attempt:2",
        "screening:2",
    ] {
        assert!(
            has(&s, "step_skipped", key),
            "{key} not skipped: {:?}",
            events(&s)
        );
    }
    let rows = log::read_surveys(s.dir()).unwrap();
    assert_eq!(rows.len(), 4, "every question, the unscored one too");
    assert!(
        rows.iter()
            .all(|r| r.block == "screening" && r.condition_position == 1)
    );
}

#[test]
fn a_wrong_first_try_shows_the_instructions_again_and_a_right_second_passes() {
    let out = tempfile::tempdir().unwrap();
    let mut s = open(out.path(), &fixture(), "P02").unwrap();
    s.handle(0.0, Input::Continue);
    answer_screening(&mut s, 1.0, false);
    assert!(has(
        &s,
        "screening_failed",
        "try 1: 1 of 3 right, 2 needed; wrong: keys, lanes"
    ));
    assert_eq!(screen_name(&s), "text:Check your understanding");
    s.handle(2.0, Input::Continue);
    assert_eq!(
        screen_name(&s),
        "text:How to drive",
        "the instructions again"
    );
    s.handle(3.0, Input::Continue);
    answer_screening(&mut s, 4.0, true);
    assert!(has(&s, "screening_passed", "try 2:"));
    assert_eq!(screen_name(&s), "practice:1");
    let tries: Vec<usize> = log::read_surveys(s.dir())
        .unwrap()
        .iter()
        .map(|r| r.condition_position)
        .collect();
    assert_eq!(tries, [1, 1, 1, 1, 2, 2, 2, 2]);
}

#[test]
fn failing_every_try_screens_out_for_good_without_using_a_slot() {
    let out = tempfile::tempdir().unwrap();
    let mut s = open(out.path(), &fixture(), "P03").unwrap();
    s.handle(0.0, Input::Continue);
    answer_screening(&mut s, 1.0, false);
    s.handle(2.0, Input::Continue);
    s.handle(3.0, Input::Continue);
    answer_screening(&mut s, 4.0, false);
    assert_eq!(screen_name(&s), "screened_out");
    assert!(s.is_finished());
    assert!(has(&s, "screened_out", "try 2: 1 of 3 right"));
    assert!(!has(&s, "session_complete", ""));
    // Inputs change nothing now.
    assert_eq!(s.handle(5.0, Input::Continue), Response::Ignored);
    let dir = s.dir().to_path_buf();
    drop(s);
    assert!(resume::is_screened_out(&dir));
    assert_eq!(resume::find_unfinished(out.path(), "screened", "P03"), None);
    assert!(resume::completed_rows(out.path(), "screened").is_empty());
    // Opening the participant again is refused, naming why and the flag.
    let e = open(out.path(), &fixture(), "P03")
        .err()
        .expect("refused")
        .to_string();
    assert!(
        e.contains("was screened out") && e.contains("--new-session"),
        "{e}"
    );
    let e = Session::resume(&dir, Box::new(SyncFactory))
        .err()
        .expect("refused");
    assert!(e.to_string().contains("nothing to resume"), "{e}");
    let again = Session::open(
        &NewSession {
            new_session: true,
            ..cfg(out.path(), &fixture(), "P03")
        },
        Box::new(SyncFactory),
    )
    .unwrap();
    assert_ne!(again.dir(), dir);
}

fn past_screening(out: &Path, protocol: &Path, id: &str) -> (Session, f64) {
    let mut s = open(out, protocol, id).unwrap();
    s.handle(0.0, Input::Continue);
    answer_screening(&mut s, 1.0, true);
    (s, 1.0)
}

fn practice_rows(s: &Session) -> Vec<PracticeRow> {
    log::read_practice(s.dir()).unwrap()
}

#[test]
fn practice_ends_once_the_criterion_is_met_in_a_row() {
    let out = tempfile::tempdir().unwrap();
    let (mut s, mut now) = past_screening(out.path(), &fixture(), "P04");
    drive(&mut s, &mut now, 1.0);
    assert_eq!(screen_name(&s), "practice:2");
    drive(&mut s, &mut now, 1.0);
    assert_eq!(
        screen_name(&s),
        "trial:1",
        "met twice in a row: practice is over"
    );
    let rows = practice_rows(&s);
    assert_eq!(rows.len(), 2);
    assert_eq!(rows.iter().map(|r| r.drive).collect::<Vec<_>>(), [1, 2]);
    assert_eq!(
        rows.iter().map(|r| r.in_a_row).collect::<Vec<_>>(),
        [Some(1), Some(2)]
    );
    assert!(
        rows.iter()
            .all(|r| r.criterion_met == Some(true) && r.lane_progress >= 1.0)
    );
    assert!(
        rows.iter()
            .all(|r| r.ticks == 20 && r.environment == "highway")
    );
    assert!(rows[0].end_s > rows[0].start_s && rows[1].start_s >= rows[0].end_s);
    assert!(has(&s, "practice_criterion_met", "warmup after 2 drives"));
    assert!(has(&s, "step_skipped", "practice:warmup:3"));
    assert!(has(&s, "step_skipped", "practice:warmup:4"));
}

#[test]
fn a_miss_restarts_the_run_and_the_most_drives_end_practice_unmet() {
    let out = tempfile::tempdir().unwrap();
    let (mut s, mut now) = past_screening(out.path(), &fixture(), "P05");
    for throttle in [1.0, -8.0, 1.0, -8.0] {
        drive(&mut s, &mut now, throttle);
    }
    let rows = practice_rows(&s);
    let met: Vec<Option<bool>> = rows.iter().map(|r| r.criterion_met).collect();
    assert_eq!(
        met,
        [Some(true), Some(false), Some(true), Some(false)],
        "{rows:?}"
    );
    assert_eq!(
        rows.iter().map(|r| r.in_a_row).collect::<Vec<_>>(),
        [Some(1), Some(0), Some(1), Some(0)]
    );
    assert!(has(
        &s,
        "practice_criterion_not_met",
        "warmup after 4 drives"
    ));
    // on_fail defaults to continue: the trials follow.
    assert_eq!(screen_name(&s), "trial:1");
}

#[test]
fn practice_short_of_its_criterion_ends_the_session_when_the_protocol_says_so() {
    let out = tempfile::tempdir().unwrap();
    let p = variant(
        out.path(),
        "in_a_row = 2",
        "in_a_row = 2\non_fail = \"end\"\nfailed_text = \"Sorry.\"",
    );
    let (mut s, mut now) = past_screening(out.path(), &p, "P06");
    for _ in 0..4 {
        drive(&mut s, &mut now, -8.0);
    }
    assert_eq!(screen_name(&s), "screened_out");
    assert!(matches!(s.screen(), Screen::ScreenedOut { text: "Sorry." }));
    assert!(has(&s, "screened_out", "practice warmup after 4 drives"));
    assert_eq!(practice_rows(&s).len(), 4);
}

#[test]
fn max_minutes_ends_practice_before_its_last_drive() {
    let out = tempfile::tempdir().unwrap();
    let p = variant(
        out.path(),
        "in_a_row = 2",
        "in_a_row = 2\nmax_minutes = 0.1",
    );
    let (mut s, mut now) = past_screening(out.path(), &p, "P07");
    drive(&mut s, &mut now, -8.0);
    assert_eq!(screen_name(&s), "practice:2");
    now += 10.0; // 1 s driven, then a long pause before the next drive: over 6 s in all
    drive(&mut s, &mut now, -8.0);
    assert!(has(
        &s,
        "practice_criterion_not_met",
        "warmup after 2 drives"
    ));
    assert_eq!(screen_name(&s), "trial:1");
}

#[test]
fn a_resumed_session_counts_the_practice_drives_before_the_kill() {
    let out = tempfile::tempdir().unwrap();
    let (mut s, mut now) = past_screening(out.path(), &fixture(), "P08");
    drive(&mut s, &mut now, 1.0);
    drop(s);
    let mut s = open(out.path(), &fixture(), "P08").unwrap();
    assert!(s.was_resumed());
    assert_eq!(
        screen_name(&s),
        "practice:2",
        "neither the form nor drive 1 again"
    );
    let mut now = s.now();
    drive(&mut s, &mut now, 1.0);
    assert_eq!(
        screen_name(&s),
        "trial:1",
        "drive 1 before the resume counted"
    );
}

#[test]
fn a_screening_decision_cut_off_by_a_kill_is_made_on_resume() {
    let out = tempfile::tempdir().unwrap();
    let mut s = open(out.path(), &fixture(), "P09").unwrap();
    s.handle(0.0, Input::Continue);
    let dir = s.dir().to_path_buf();
    let session = s.ids().session.clone();
    drop(s);
    // What a kill right after the answers' append leaves: the rows, no decision.
    let row = |item: &str, response: &str| SurveyRow {
        participant: "P09".into(),
        session: session.clone(),
        block: "screening".into(),
        condition: String::new(),
        condition_position: 1,
        item: item.into(),
        response: response.into(),
        response_time_s: 1.0,
    };
    let rows = [
        row("goal", "Reach the end safely"),
        row("keys", "Mouse"),
        row("lanes", "4"),
        row("unclear", ""),
    ];
    SessionLog { dir: dir.clone() }
        .append_surveys(&rows)
        .unwrap();
    let s = open(out.path(), &fixture(), "P09").unwrap();
    assert!(has(&s, "screening_failed", "try 1: 1 of 3 right"));
    assert_eq!(
        screen_name(&s),
        "text:Check your understanding",
        "the retry follows"
    );
    assert_eq!(
        log::read_surveys(&dir).unwrap().len(),
        4,
        "nothing asked twice"
    );
}

#[test]
fn a_practice_decision_cut_off_by_a_kill_is_made_on_resume() {
    let out = tempfile::tempdir().unwrap();
    let (mut s, mut now) = past_screening(out.path(), &fixture(), "P10");
    drive(&mut s, &mut now, 1.0);
    let dir = s.dir().to_path_buf();
    let first = practice_rows(&s)[0].clone();
    drop(s);
    // A second drive that met the criterion, logged, and killed before its decision.
    let second = PracticeRow {
        drive: 2,
        in_a_row: Some(2),
        start_s: first.end_s + 1.0,
        end_s: first.end_s + 2.0,
        ..first
    };
    SessionLog { dir: dir.clone() }
        .append_practice(&second)
        .unwrap();
    let s = open(out.path(), &fixture(), "P10").unwrap();
    assert!(has(&s, "practice_criterion_met", "warmup after 2 drives"));
    assert_eq!(screen_name(&s), "trial:1");
}

#[test]
fn operator_skip_on_the_screening_form_lets_the_participant_through() {
    let out = tempfile::tempdir().unwrap();
    let mut s = open(out.path(), &fixture(), "P11").unwrap();
    s.handle(0.0, Input::Continue);
    use influence_sim::study::session::Operator;
    s.handle(1.0, Input::Operator(Operator::Skip));
    assert_eq!(screen_name(&s), "practice:1");
    assert!(has(&s, "step_skipped", "screening:2"));
}

/// The fixture with `from` replaced by `to`, parsed: the error, with the line `to` starts on.
fn refused(from: &str, to: &str) -> (influence_sim::study::protocol::ProtocolError, usize) {
    let text = std::fs::read_to_string(fixture()).unwrap();
    assert!(text.contains(from), "the fixture has no {from:?}");
    let edited = text.replacen(from, to, 1);
    let at = edited[..edited.find(to).unwrap()].matches('\n').count() + 1;
    let e =
        influence_sim::study::protocol::parse(&edited, Path::new("p.toml")).expect_err("refused");
    (e, at)
}

#[test]
fn screening_fields_out_of_range_are_refused_at_their_line_with_a_fix() {
    let cases: &[(&str, &str, &str, &str)] = &[
        (
            "pass = 2",
            "pass = 4",
            "pass = 4 is not a pass rule for 3",
            "1 to 3",
        ),
        (
            "pass = 2",
            "pass = \"most\"",
            "is not a pass rule",
            "\"all\"",
        ),
        (
            "retries = 1",
            "retries = 11",
            "retries = 11 is out of range",
            "0 (one try) to 10",
        ),
        (
            "retries = 1",
            "retries = -1",
            "retries = -1 is out of range",
            "0 (one try)",
        ),
        (
            "correct = \"Reach the end safely\"",
            "correct = \"Win\"",
            "correct = \"Win\" is not one of its options",
            "correct = \"Get ahead",
        ),
        (
            "correct = [\"W A S D\", \"Arrow keys\"]",
            "correct = [\"Keyboard\"]",
            "is not 1 to 3 of its options",
            "list the options",
        ),
        (
            "correct = 3",
            "correct = 11",
            "is not a number from 0 to 10",
            "from 0 to 10",
        ),
        (
            "correct = 3",
            "correct = \"two\"",
            "is not a number",
            "from 0 to 10",
        ),
        (
            "lane_progress = 22.0",
            "lane_progress = -1.0",
            "lane_progress = -1 is out of range",
            "from 0",
        ),
        (
            "in_a_row = 2",
            "in_a_row = 0",
            "in_a_row = 0 is out of range",
            "1 to 1000",
        ),
        (
            "in_a_row = 2",
            "max_minutes = 0\nin_a_row = 2",
            "max_minutes = 0 is out of range",
            "0.1 to 240",
        ),
    ];
    for (from, to, message, fix) in cases {
        let (e, line) = refused(from, to);
        assert!(e.message.contains(message), "{to}: {e}");
        assert!(e.fix.contains(fix), "{to}: {e}");
        assert_eq!(e.line, Some(line), "{to}: {e}");
    }
}

#[test]
fn a_correct_answer_outside_screening_or_on_a_scale_is_refused() {
    let small = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/protocols/small.toml"),
    )
    .unwrap();
    let from = "options = [\"left\", \"right\"]";
    let text = small.replacen(from, &format!("{from}\ncorrect = \"left\""), 1);
    let e = influence_sim::study::protocol::parse(&text, Path::new("p.toml")).unwrap_err();
    assert!(e.message.contains("only screening questions do"), "{e}");
    assert!(e.fix.contains("[[screening.questions]]"), "{e}");
    let (e, _) = refused(
        "type = \"text\"\ntext = \"Was anything unclear?\"",
        "type = \"likert\"\ntext = \"Was anything unclear?\"\nleft = \"no\"\nright = \"yes\"\ncorrect = 3",
    );
    assert!(
        e.message
            .contains("likert question, which has no right answer"),
        "{e}"
    );
}

#[test]
fn a_screening_without_a_scored_question_or_a_criterion_without_a_bound_is_refused() {
    let text = std::fs::read_to_string(fixture()).unwrap();
    let unscored: String = text
        .lines()
        .filter(|l| !l.starts_with("correct") && !l.starts_with("pass"))
        .collect::<Vec<_>>()
        .join("\n");
    let e = influence_sim::study::protocol::parse(&unscored, Path::new("p.toml")).unwrap_err();
    assert!(
        e.message
            .contains("no screening question has a correct answer"),
        "{e}"
    );
    let (e, _) = refused("lane_progress = 22.0\n", "");
    assert!(
        e.message.contains("the criterion sets nothing to reach"),
        "{e}"
    );
    assert!(e.fix.contains("no_collision = true"), "{e}");
}

#[test]
fn headless_pilots_screen_by_their_accuracy_and_analyze_leaves_the_screened_out_out() {
    use std::process::Command;
    let bin = env!("CARGO_BIN_EXE_influence-sim");
    let tmp = tempfile::tempdir().unwrap();
    let (data, report) = (tmp.path().join("data"), tmp.path().join("report"));
    let guesser = tmp.path().join("guesser.toml");
    std::fs::write(
        &guesser,
        "kind = \"lane_keeper\"\nscreening_accuracy = 0.0\n",
    )
    .unwrap();
    let headless = |id: &str, human: &Path| {
        let out = Command::new(bin)
            .args(["headless", "--protocol"])
            .arg(fixture())
            .args(["--participant", id, "--human"])
            .arg(human)
            .arg("--out")
            .arg(&data)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    for id in ["P01", "P02"] {
        let r = headless(id, Path::new("lane_keeper"));
        assert_eq!(r["trials_logged"], 2, "{r}");
        assert!(r.get("screened_out").is_none(), "{r}");
    }
    let r = headless("P03", &guesser);
    assert_eq!(r["screened_out"], true, "{r}");
    assert_eq!(r["trials_logged"], 0, "{r}");
    let out = Command::new(bin)
        .arg("analyze")
        .arg(&data)
        .arg("--out")
        .arg(&report)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["subjects"], 2, "{summary}");
    assert_eq!(summary["excluded"], 1, "{summary}");
    let md = std::fs::read_to_string(report.join("report.md")).unwrap();
    assert!(md.contains("- Left out (1; 1 screened out):"), "{md}");
    assert!(
        md.contains("P03, session") && md.contains("screened out (try 2: 0 of 3 right"),
        "{md}"
    );
}

#[test]
fn a_correct_answer_nobody_can_give_and_a_criterion_nobody_can_meet_are_refused() {
    let cases: &[(&str, &str, &str)] = &[
        // Longer than the question's one-line box of 200 characters.
        (
            "type = \"text\"\ntext = \"Was anything unclear?\"",
            &format!(
                "type = \"text\"\ntext = \"Was anything unclear?\"\ncorrect = \"{}\"",
                "x".repeat(250)
            ),
            "is not an answer a participant can give",
        ),
        // An exclusive option with another.
        (
            "options = [\"Arrow keys\", \"Mouse\", \"W A S D\"]",
            "options = [\"Arrow keys\", \"Mouse\", \"W A S D\"]\nexclusive = [\"Mouse\"]\ncorrect = [\"Mouse\", \"W A S D\"]",
            "is not an answer a participant can give",
        ),
        (
            "in_a_row = 2",
            "in_a_row = 5",
            "in_a_row = 5 drives, but the block has at most 4",
        ),
        (
            "in_a_row = 2",
            "max_minutes = 0.1\nin_a_row = 7",
            "in_a_row = 7 drives, but the block has at most 4",
        ),
        (
            "lane_progress = 22.0",
            "lane_progress = 100.0",
            "is more than any drive can make: at most 35",
        ),
    ];
    for (from, to, message) in cases {
        let text = std::fs::read_to_string(fixture()).unwrap();
        assert!(text.contains(from), "{from}");
        // Drop the fixture's own multi `correct` where the case writes its own.
        let text = if to.contains("exclusive") {
            text.replace("correct = [\"W A S D\", \"Arrow keys\"]\n", "")
        } else {
            text
        };
        let e =
            influence_sim::study::protocol::parse(&text.replacen(from, to, 1), Path::new("p.toml"))
                .expect_err("refused");
        assert!(e.message.contains(message), "{e}");
    }
    // Too few minutes for the drives in a row: 2 drives of 1 s need 2 s.
    let text = std::fs::read_to_string(fixture())
        .unwrap()
        .replacen("in_a_row = 2", "in_a_row = 2\nmax_minutes = 0.1", 1)
        .replacen("steps = 20", "steps = 2000", 1);
    let e = influence_sim::study::protocol::parse(&text, Path::new("p.toml")).expect_err("refused");
    assert!(
        e.message
            .contains("ends the block before 2 drives of 100 s"),
        "{e}"
    );
}

#[test]
fn a_skipped_practice_drive_is_a_row_and_breaks_the_run_a_redone_one_does_not() {
    use influence_sim::study::session::Operator;
    let out = tempfile::tempdir().unwrap();
    let (mut s, mut now) = past_screening(out.path(), &fixture(), "P12");
    drive(&mut s, &mut now, 1.0);
    // Drive 2: redone part-way, then driven whole: still met in a row... after the skip below.
    for _ in 0..5 {
        now += 0.05;
        s.handle(
            now,
            Input::Tick {
                human: Control::new(0.0, 1.0),
            },
        );
    }
    s.handle(now, Input::Operator(Operator::AbortRedo));
    assert_eq!(
        screen_name(&s),
        "practice:2",
        "a redo drives the same drive again"
    );
    for _ in 0..5 {
        now += 0.05;
        s.handle(
            now,
            Input::Tick {
                human: Control::new(0.0, 1.0),
            },
        );
    }
    s.handle(now, Input::Operator(Operator::Skip));
    assert_eq!(screen_name(&s), "practice:3");
    drive(&mut s, &mut now, 1.0);
    assert_eq!(
        screen_name(&s),
        "practice:4",
        "drive 1 and drive 3 are not two in a row"
    );
    drive(&mut s, &mut now, 1.0);
    assert_eq!(screen_name(&s), "trial:1");
    let rows = practice_rows(&s);
    let shape: Vec<(usize, &str, Option<bool>, Option<usize>)> = rows
        .iter()
        .map(|r| {
            (
                r.drive,
                r.abort_reason.as_str(),
                r.criterion_met,
                r.in_a_row,
            )
        })
        .collect();
    assert_eq!(
        shape,
        [
            (1, "", Some(true), Some(1)),
            (2, "redo", None, None),
            (2, "skip", Some(false), Some(0)),
            (3, "", Some(true), Some(1)),
            (4, "", Some(true), Some(2)),
        ],
        "{rows:?}"
    );
    assert!(has(&s, "practice_criterion_met", "warmup after 4 drives"));
}

/// Plays the session on to its end: texts continued, the screening answered right, every drive
/// driven.
fn to_the_end(s: &mut Session, now: &mut f64) {
    for _ in 0..100 {
        match screen_name(s).as_str() {
            "end" => return,
            n if n.starts_with("text:") => {
                s.handle(*now, Input::Continue);
            }
            "survey:screening" => {
                answer_screening(s, *now, true);
            }
            _ => drive(s, now, 1.0),
        }
    }
    panic!("the session did not end: {}", screen_name(s));
}

#[test]
fn analyze_notes_a_session_let_through_after_a_screen_out() {
    use influence_sim::study::session::Operator;
    let out = tempfile::tempdir().unwrap();
    let mut now = 0.0;
    let mut first = open(out.path(), &fixture(), "P01").unwrap();
    to_the_end(&mut first, &mut now);
    drop(first);
    let mut failed = open(out.path(), &fixture(), "P02").unwrap();
    failed.handle(0.0, Input::Continue);
    answer_screening(&mut failed, 1.0, false);
    failed.handle(2.0, Input::Continue);
    failed.handle(3.0, Input::Continue);
    answer_screening(&mut failed, 4.0, false);
    assert_eq!(screen_name(&failed), "screened_out");
    drop(failed);
    let mut again = Session::open(
        &NewSession {
            new_session: true,
            ..cfg(out.path(), &fixture(), "P02")
        },
        Box::new(SyncFactory),
    )
    .unwrap();
    assert!(has(
        &again,
        "repeat_participant",
        "a second session was asked for; the screened-out one is"
    ));
    let mut now = 0.0;
    again.handle(now, Input::Continue);
    again.handle(now, Input::Operator(Operator::Skip));
    to_the_end(&mut again, &mut now);
    drop(again);
    let report = out.path().join("report");
    let a = influence_sim::analysis::analyze::run(
        &out.path().join("screened"),
        &influence_sim::analysis::analyze::Options {
            out: report.clone(),
            decay_k: 1,
            likert_test: influence_sim::analysis::analyze::LikertTest::Both,
            skip_bad_rows: false,
            power: false,
            selection: Default::default(),
        },
    )
    .unwrap();
    assert_eq!(a.sources.sessions.len(), 2, "P01 and P02's second session");
    assert_eq!(a.sources.excluded.len(), 1, "P02's screened-out session");
    assert_eq!(a.sources.flagged.len(), 1);
    let why = &a.sources.flagged[0].reason;
    assert!(
        why.contains("the operator skipped the screening")
            && why.contains("a second session after a screened-out one"),
        "{why}"
    );
    let md = std::fs::read_to_string(report.join("report.md")).unwrap();
    assert!(
        md.contains("- Kept, with a note on their screening (1):"),
        "{md}"
    );
}

#[test]
fn the_criterions_bounds_follow_the_reward_weights_and_the_countdowns() {
    let text = std::fs::read_to_string(fixture()).unwrap();
    let parse = |t: &str| influence_sim::study::protocol::parse(t, Path::new("p.toml"));
    let scored = text.replacen("lane_progress = 22.0", "score = 60.0", 1);
    // 1 s drives at 35 m/s: 35 at the default weight, 105 at human_speed = 3.
    let e = parse(&scored).expect_err("60 is more than 35");
    assert!(e.message.contains("at most 35.0"), "{e}");
    let weighted = scored.replacen(
        "[defaults]\ndt = 0.05\nsteps = 30\n",
        "[defaults]\ndt = 0.05\nsteps = 30\n\n[defaults.reward]\nhuman_speed = 3.0\n",
        1,
    );
    assert_ne!(weighted, scored);
    parse(&weighted).expect("60 is within 105 at human_speed = 3");
    // Three 1 s drives in a row with a 10 s countdown before each: the second must end within
    // max_minutes, 2 s of driving and one countdown, 12 s.
    let timed = text
        .replacen("in_a_row = 2", "in_a_row = 3\nmax_minutes = 0.2", 1)
        .replacen(
            "countdown_s = 0.0",
            "countdown_s = 10.0\ncountdown_every_trial = true",
            1,
        );
    let e = parse(&timed).expect_err("12 s is not less than 12 s");
    assert!(e.message.contains("12 s with the countdowns"), "{e}");
    assert!(e.fix.contains("at least 0.21 minutes"), "{e}");
    parse(&timed.replacen("max_minutes = 0.2", "max_minutes = 0.21", 1)).expect("12.6 s will do");
}

//! The study manager in the real window: `run` without `--practice` opens the launcher,
//! `run --protocol F --participant ID` starts a session whose folder has a manifest and
//! `run --participant ID` resumes it; a keyboard-only participant (synthetic key events from
//! xdotool) goes from the launcher through demographics, instructions, practice, trials and a
//! survey to the end, and the session folder holds what docs/protocols.md lists and replays.
//!
//! Skips without a display (or without xdotool) unless INFLUENCE_SIM_REQUIRE_DISPLAY=1 (CI,
//! under xvfb-run), where it must pass.

#![cfg(feature = "gui")]

mod window_common;

use influence_sim::render::gpu::display_required;
use influence_sim::replay::replay_session;
use influence_sim::study::log::{self, Status};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use window_common::{BIN, X_REFUSED, assert_success, have_display, one_window, run_window};

/// Runs the binary in the project folder (where study_protocols/ is) and checks the PNG. The
/// window takes its screenshot at the first complete frame after `exit_after`, so a short time
/// is enough however loaded the machine is.
fn run_and_shoot(args: &[&str], png: &Path, exit_after: &str) {
    let _one = one_window();
    let out = run_window(
        Command::new(BIN)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args(args)
            .args(["--input", "keyboard", "--screenshot"])
            .arg(png)
            .args(["--exit-after", exit_after]),
    );
    assert_success(&out, &args.join(" "));
    window_common::screenshot(png, 20, &args.join(" "));
}

fn sessions_of(out: &Path, study: &str, participant: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(out.join(study).join(participant))
        .map(|rd| rd.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    v.sort();
    v
}

#[test]
fn gui_session_launcher_opens() {
    if !have_display("gui_session_launcher_opens") {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let png = tmp.path().join("launcher.png");
    let out = tmp.path().join("data");
    run_and_shoot(&["run", "--out", out.to_str().unwrap()], &png, "0.5");
    assert!(!out.exists(), "the launcher alone writes no session");
}

#[test]
fn gui_session_protocol_starts_logs_and_resumes_by_participant() {
    if !have_display("gui_session_protocol_starts_logs_and_resumes_by_participant") {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let png = tmp.path().join("session.png");
    let out = tmp.path().join("data");
    let out_s = out.to_str().unwrap();
    run_and_shoot(
        &[
            "run",
            "--protocol",
            "study_protocols/demo.toml",
            "--participant",
            "T1",
            "--out",
            out_s,
        ],
        &png,
        "0.5",
    );
    let sessions = sessions_of(&out, "demo", "T1");
    assert_eq!(sessions.len(), 1);
    let dir = &sessions[0];
    assert!(dir.join("manifest.json").is_file(), "{}", dir.display());
    let log = std::fs::read_to_string(dir.join("events.log")).unwrap_or_default();
    assert!(log.contains("session_start"), "events.log: {log}");
    // The session is unfinished: `run --participant T1` alone continues it in the same folder.
    run_and_shoot(&["run", "--participant", "T1", "--out", out_s], &png, "0.5");
    assert_eq!(
        sessions_of(&out, "demo", "T1"),
        sessions,
        "no second session"
    );
    let log = std::fs::read_to_string(dir.join("events.log")).unwrap();
    assert!(log.contains("\tresume\t"), "events.log: {log}");
}

#[test]
fn gui_session_protocol_without_participant_is_a_clear_error() {
    let out = Command::new(BIN)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "run",
            "--protocol",
            "study_protocols/demo.toml",
            "--exit-after",
            "1",
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("--protocol needs --participant"),
        "{stderr}"
    );
}

/// A protocol with every kind of screen and short trials, so that a keyboard walk-through
/// takes seconds: demographics (a number and a choice), instructions, a practice drive, two
/// Stackelberg trials (planned on the planner thread), a 7-point survey, the end.
const KEYBOARD_PROTOCOL: &str = r#"
[study]
name = "keys"
seed = 5

[defaults]
dt = 0.05
steps = 30
planning_period = 2

[counterbalance]
conditions = "fixed"
blocks = "fixed"

[session]
countdown_s = 1.0
countdown_every_trial = true
end_text = "Done, thank you."

[demographics]
title = "About you"
[[demographics.fields]]
id = "age"
text = "Age (years)"
kind = "number"
min = 16
max = 100
[[demographics.fields]]
id = "hand"
text = "Handedness"
kind = "choice"
options = ["left", "right"]

[[instructions]]
title = "Keys"
text = "Drive with the arrow keys."

[[practice]]
name = "warmup"
scene = "highway"
trials = 1
steps = 20
robot = "none"
text = "A short practice drive."

[[surveys]]
name = "after"
title = "About the other car"
scale = 7
[[surveys.items]]
id = "predictable"
text = "The autonomous car's response was predictable."
left = "Strongly disagree"
right = "Strongly agree"
[[surveys.items]]
id = "change"
text = "I changed my inputs based on what the autonomous car was doing."
left = "Strongly disagree"
right = "Strongly agree"

[[conditions]]
name = "stackelberg"
planner = "stackelberg"
survey = "after"
[[conditions.blocks]]
name = "stackelberg_highway"
scene = "highway"
trials = 2
"#;

fn have_xdotool(test: &str) -> bool {
    // `xdotool version` connects to the display, so a refused connection is not a missing
    // tool: only a failed spawn means xdotool is not installed.
    let out = match Command::new("xdotool").arg("version").output() {
        Ok(out) => out,
        Err(e) => {
            assert!(
                !display_required(),
                "{test}: INFLUENCE_SIM_REQUIRE_DISPLAY=1 but xdotool cannot run ({e}): \
                 apt-get install xdotool"
            );
            eprintln!("skipping {test}: no xdotool ({e})");
            return false;
        }
    };
    assert!(
        out.status.success(),
        "{test}: xdotool could not reach the display {:?} (under xvfb-run, start Xvfb with \
         -noreset): {}",
        std::env::var_os("DISPLAY"),
        String::from_utf8_lossy(&out.stderr)
    );
    true
}

/// The window program under test, killed if the test fails.
struct Window {
    child: Child,
    stderr: PathBuf,
}

impl Drop for Window {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Window {
    fn stderr(&self) -> String {
        std::fs::read_to_string(&self.stderr).unwrap_or_default()
    }
}

fn xdotool(args: &[&str]) -> String {
    let out = Command::new("xdotool").args(args).output().unwrap();
    assert!(
        out.status.success(),
        "xdotool {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).trim().to_string()
}

/// Spawns the program and waits for its window called `name`. A program that exits first is
/// reported with its stderr (`xdotool search --sync` would wait for ever); when the X server
/// refused the connection it is started again, twice at most, as `run_window` does.
fn open_window(spawn: impl Fn() -> Window, name: &str) -> (Window, String) {
    for attempt in 0..3 {
        let mut w = spawn();
        let t0 = Instant::now();
        loop {
            let found = Command::new("xdotool")
                .args(["search", "--onlyvisible", "--name", name])
                .output()
                .expect("run xdotool");
            let stdout = String::from_utf8_lossy(&found.stdout);
            if let Some(id) = stdout.lines().next() {
                return (w, id.to_string());
            }
            if let Ok(Some(status)) = w.child.try_wait() {
                let err = w.stderr();
                assert!(
                    attempt < 2 && err.contains(X_REFUSED),
                    "the program exited ({status}) before its window '{name}' opened\n{err}"
                );
                eprintln!("X server refused the connection; trying again");
                break;
            }
            assert!(
                t0.elapsed() < Duration::from_secs(120),
                "timed out waiting for the window '{name}'\n{}",
                w.stderr()
            );
            std::thread::sleep(Duration::from_millis(100));
        }
        std::thread::sleep(Duration::from_secs(1));
    }
    unreachable!("the loop returns or panics")
}

/// Starts `influence-sim ARGS --input keyboard --out OUT` in `dir`, its stderr to `stderr`.
fn spawner<'a>(
    dir: &'a Path,
    args: &'a [&'a str],
    out: &'a Path,
    stderr: &'a Path,
) -> impl Fn() -> Window + 'a {
    move || Window {
        child: Command::new(BIN)
            .current_dir(dir)
            .args(args)
            .args(["--input", "keyboard", "--out"])
            .arg(out)
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(stderr).unwrap())
            .spawn()
            .expect("run the binary"),
        stderr: stderr.to_path_buf(),
    }
}

/// A folder to run the program in, with `text` as its only protocol (study_protocols/`file`).
fn project_with(file: &str, text: &str) -> tempfile::TempDir {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::create_dir(tmp.path().join("study_protocols")).unwrap();
    std::fs::write(tmp.path().join("study_protocols").join(file), text).unwrap();
    tmp
}

/// The session folder's step_done lines, in order.
fn steps_done(dir: &Path) -> Vec<String> {
    log::read_events(dir)
        .unwrap_or_default()
        .into_iter()
        .filter(|e| e.kind == "step_done")
        .map(|e| e.detail)
        .collect()
}

/// Polls until `cond` holds (the window runs in real time; this only bounds a hang).
fn wait_for(w: &mut Window, what: &str, mut cond: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !cond() {
        if let Ok(Some(status)) = w.child.try_wait() {
            panic!(
                "the window exited ({status}) waiting for {what}\n{}",
                w.stderr()
            );
        }
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "timed out waiting for {what}\n{}",
            w.stderr()
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// Presses keys, after the new screen's key grace (app::key_gate::KEY_GRACE_S) has passed.
fn keys(keys: &[&str]) {
    std::thread::sleep(Duration::from_millis(700));
    for k in keys {
        xdotool(&["key", "--clearmodifiers", k]);
        std::thread::sleep(Duration::from_millis(150));
    }
}

/// Waits until step `key` is done.
fn done(w: &mut Window, dir: &Path, key: &str) {
    wait_for(w, key, || steps_done(dir).iter().any(|k| k == key));
}

#[test]
fn gui_session_keyboard_only_walkthrough() {
    let test = "gui_session_keyboard_only_walkthrough";
    if !have_display(test) || !have_xdotool(test) {
        return;
    }
    let _one = one_window();
    let tmp = project_with("keys.toml", KEYBOARD_PROTOCOL);
    let (out, stderr) = (tmp.path().join("data"), tmp.path().join("stderr.txt"));
    let spawn = spawner(tmp.path(), &["run"], &out, &stderr);
    let (mut w, wid) = open_window(spawn, "influence-sim - launcher");
    // Under a bare X server nothing gives the window the focus: do what a click would.
    xdotool(&["windowfocus", "--sync", &wid]);

    // Launcher: the ID field has the focus; Enter starts.
    std::thread::sleep(Duration::from_millis(700));
    xdotool(&["type", "--delay", "80", "K1"]);
    keys(&["Return"]);
    wait_for(&mut w, "the session folder", || {
        sessions_of(&out, "keys", "K1").len() == 1
    });
    let dir = sessions_of(&out, "keys", "K1").remove(0);

    // Demographics: an age out of range is refused (Enter does nothing); fixed, Tab to the
    // first option, Space picks it, Enter continues.
    keys(&["3", "0", "0", "Return"]);
    std::thread::sleep(Duration::from_millis(500));
    assert!(steps_done(&dir).is_empty(), "300 was accepted as an age");
    keys(&["BackSpace", "Tab", "space", "Return"]);
    done(&mut w, &dir, "demographics");
    keys(&["Return"]);
    done(&mut w, &dir, "instructions:0");
    // The practice text, then the practice drive and both trials with the throttle held.
    keys(&["Return"]);
    wait_for(&mut w, "the practice text", || steps_done(&dir).len() >= 3);
    xdotool(&["keydown", "Up"]);
    done(&mut w, &dir, "practice:warmup:1");
    // The operator pauses and continues trial 1 with quick chords (pressed and released
    // within a frame).
    let events = || std::fs::read_to_string(dir.join("events.log")).unwrap_or_default();
    xdotool(&["key", "ctrl+shift+p"]);
    wait_for(&mut w, "the operator's pause", || {
        events().contains("\tpause\ttrial:1")
    });
    std::thread::sleep(Duration::from_millis(500));
    xdotool(&["key", "ctrl+shift+p"]);
    wait_for(&mut w, "the operator's unpause", || {
        events().contains("\tunpause\ttrial:1")
    });
    wait_for(&mut w, "trial 1", || {
        steps_done(&dir).iter().any(|k| k == "trial:1")
    });
    // Steering right as the last trial ends, and held on into the survey (the X server repeats
    // it): none of it may answer the survey.
    xdotool(&["keydown", "Right"]);
    wait_for(&mut w, "both trials", || {
        steps_done(&dir).iter().any(|k| k == "trial:2")
    });
    std::thread::sleep(Duration::from_millis(1500));
    xdotool(&["keyup", "Right"]);
    xdotool(&["keyup", "Up"]);

    // Survey: Enter with nothing answered highlights the first item; 2 answers it and moves
    // on; Right from nothing is the middle (4), twice more is 6; Enter continues. Had the held
    // Right answered the first item, Enter would have moved to the second and 2 landed there.
    keys(&["Return", "2", "Right", "Right", "Right", "Return"]);
    done(&mut w, &dir, "survey:after:stackelberg");
    // End: Enter closes the window.
    keys(&["Return"]);
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = w.child.try_wait().unwrap() {
            break s;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "the end screen's Enter did not close the window\n{}",
            w.stderr()
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    assert!(status.success(), "exit {status}\n{}", w.stderr());

    // The session folder holds what docs/protocols.md lists.
    for f in ["manifest.json", "trials.csv", "surveys.csv", "events.log"] {
        assert!(dir.join(f).is_file(), "{f} missing in {}", dir.display());
    }
    let trials = log::read_trials(&dir).unwrap();
    assert_eq!(trials.len(), 2, "{trials:?}");
    assert!(trials.iter().all(|t| t.status == Status::Completed));
    assert!(trials.iter().all(|t| t.planner == "stackelberg"));
    for t in &trials {
        assert!(dir.join(&t.tick_file).is_file(), "{}", t.tick_file);
        assert!(t.lane_progress > 0.0, "the held throttle drove the car");
    }
    let answers: Vec<(String, String, String)> = log::read_surveys(&dir)
        .unwrap()
        .into_iter()
        .map(|r| (r.block, r.item, r.response))
        .collect();
    let want = |b: &str, i: &str, r: &str| (b.to_string(), i.to_string(), r.to_string());
    assert_eq!(
        answers,
        [
            want("demographics", "age", "30"),
            want("demographics", "hand", "left"),
            want("after", "predictable", "2"),
            want("after", "change", "6"),
        ]
    );
    let events = std::fs::read_to_string(dir.join("events.log")).unwrap();
    assert!(events.contains("session_complete"), "{events}");
    assert!(
        !events.contains("auto_pause"),
        "focus held throughout: {events}"
    );
    let report = replay_session(&dir).unwrap();
    assert!(report.ok, "{:?}", report.first_mismatch);
}

/// Straight into two trials of 3 s, then a survey: for the focus, resume and repeat-ID walk.
const FOCUS_PROTOCOL: &str = r#"
[study]
name = "focus"
seed = 6

[defaults]
dt = 0.05
steps = 60
planning_period = 2

[counterbalance]
conditions = "fixed"
blocks = "fixed"

[session]
countdown_s = 1.0
countdown_every_trial = true
end_text = "Done."

[[surveys]]
name = "after"
scale = 7
[[surveys.items]]
id = "predictable"
text = "The autonomous car's response was predictable."
left = "Strongly disagree"
right = "Strongly agree"

[[conditions]]
name = "cruise"
planner = "hold_lane"
survey = "after"
[[conditions.blocks]]
name = "cruise_highway"
scene = "highway"
trials = 2
"#;

/// A window that never had the keyboard focus does not count down; a `kill -9` mid-trial and a
/// resume wait on the Ready card for the operator; a participant who completed the study is not
/// started again from the launcher without the operator's explicit confirmation.
#[test]
fn gui_session_focus_resume_and_a_finished_id() {
    let test = "gui_session_focus_resume_and_a_finished_id";
    if !have_display(test) || !have_xdotool(test) {
        return;
    }
    let _one = one_window();
    let tmp = project_with("focus.toml", FOCUS_PROTOCOL);
    let (out, stderr) = (tmp.path().join("data"), tmp.path().join("stderr.txt"));
    let spawn_with = |args: &'static [&'static str]| spawner(tmp.path(), args, &out, &stderr);
    let start = spawn_with(&[
        "run",
        "--protocol",
        "study_protocols/focus.toml",
        "--participant",
        "K2",
    ]);
    let (mut w, wid) = open_window(start, "influence-sim");
    wait_for(&mut w, "the session folder", || {
        sessions_of(&out, "focus", "K2").len() == 1
    });
    let dir = sessions_of(&out, "focus", "K2").remove(0);
    let events = || std::fs::read_to_string(dir.join("events.log")).unwrap_or_default();
    // No focus yet: the first trial waits, paused, however long.
    wait_for(&mut w, "the pause for focus", || {
        events().contains("not had the keyboard focus")
    });
    std::thread::sleep(Duration::from_secs(3));
    assert!(steps_done(&dir).is_empty(), "a trial ran without focus");
    xdotool(&["windowfocus", "--sync", &wid]);
    done(&mut w, &dir, "trial:1");
    // kill -9 during trial 2 (1 s countdown, then 3 s of driving).
    std::thread::sleep(Duration::from_millis(1800));
    w.child.kill().unwrap();
    w.child.wait().unwrap();
    assert!(!steps_done(&dir).iter().any(|k| k == "trial:2"));

    let (mut w, wid) = open_window(spawn_with(&["run", "--participant", "K2"]), "influence-sim");
    xdotool(&["windowfocus", "--sync", &wid]);
    wait_for(&mut w, "the Ready card", || events().contains("ready_wait"));
    std::thread::sleep(Duration::from_secs(3));
    assert!(
        !steps_done(&dir).iter().any(|k| k == "trial:2"),
        "the resumed trial ran before the operator's Ready"
    );
    keys(&["Return"]);
    done(&mut w, &dir, "trial:2");
    keys(&["5", "Return"]);
    done(&mut w, &dir, "survey:after:cruise");
    keys(&["Return"]);
    let t0 = Instant::now();
    while w.child.try_wait().unwrap().is_none() {
        assert!(t0.elapsed() < Duration::from_secs(30), "{}", w.stderr());
        std::thread::sleep(Duration::from_millis(100));
    }
    drop(w);
    assert!(events().contains("session_complete"));
    let report = replay_session(&dir).unwrap();
    assert!(report.ok, "{:?}", report.first_mismatch);

    // The launcher with K2 again: Enter does not start a second session; the explicit button
    // (Tab, Space) does, and the new session's log says so.
    let (mut w, wid) = open_window(spawn_with(&["run"]), "influence-sim - launcher");
    xdotool(&["windowfocus", "--sync", &wid]);
    std::thread::sleep(Duration::from_millis(700));
    xdotool(&["type", "--delay", "80", "K2"]);
    keys(&["Return"]);
    std::thread::sleep(Duration::from_millis(1500));
    assert_eq!(
        sessions_of(&out, "focus", "K2").len(),
        1,
        "Enter started a second session for a finished ID"
    );
    keys(&["Tab", "space"]);
    wait_for(&mut w, "the confirmed second session", || {
        sessions_of(&out, "focus", "K2").len() == 2
    });
    let second = sessions_of(&out, "focus", "K2").remove(1);
    wait_for(&mut w, "repeat_participant in events.log", || {
        std::fs::read_to_string(second.join("events.log"))
            .unwrap_or_default()
            .contains("repeat_participant")
    });
}

/// `calibrate` without a wheel: Esc cancels with a non-zero exit and says nothing was saved.
#[test]
fn gui_session_calibrate_without_a_wheel_cancels_non_zero() {
    let test = "gui_session_calibrate_without_a_wheel_cancels_non_zero";
    if !have_display(test) || !have_xdotool(test) {
        return;
    }
    let _one = one_window();
    let tmp = tempfile::tempdir().unwrap();
    let stderr = tmp.path().join("stderr.txt");
    let profile = tmp.path().join("wheel.toml");
    let spawn = || Window {
        child: Command::new(BIN)
            .args(["calibrate", "--profile"])
            .arg(&profile)
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(&stderr).unwrap())
            .spawn()
            .expect("run the binary"),
        stderr: stderr.clone(),
    };
    let (mut w, wid) = open_window(spawn, "influence-sim - calibrate");
    xdotool(&["windowfocus", "--sync", &wid]);
    keys(&["Escape"]);
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = w.child.try_wait().unwrap() {
            break s;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "Esc did not close the wizard"
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    assert_eq!(status.code(), Some(1), "{}", w.stderr());
    assert!(
        w.stderr().contains("no profile was saved"),
        "{}",
        w.stderr()
    );
    assert!(!profile.exists());
}

/// A second window on the participant whose session a first window runs exits 1, saying which
/// process holds it, and writes nothing.
#[test]
fn gui_session_a_second_window_on_one_participant_is_refused() {
    let test = "gui_session_a_second_window_on_one_participant_is_refused";
    if !have_display(test) {
        return;
    }
    let _one = one_window();
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("data");
    let stderr = tmp.path().join("stderr.txt");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let args = [
        "run",
        "--protocol",
        "study_protocols/demo.toml",
        "--participant",
        "L1",
    ];
    let (mut first, _) = open_window(spawner(root, &args, &out, &stderr), "influence-sim");
    wait_for(&mut first, "the session folder", || {
        sessions_of(&out, "demo", "L1").len() == 1
    });
    let second = Command::new(BIN)
        .current_dir(root)
        .args(args)
        .args(["--input", "keyboard", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&second.stderr);
    assert_eq!(second.status.code(), Some(1), "{err}");
    assert!(err.contains("pid"), "says which process holds it: {err}");
    assert_eq!(
        sessions_of(&out, "demo", "L1").len(),
        1,
        "no second session"
    );
}

/// Every question type and the consent screen, kept short: consent, a demographics form with
/// a number, a several-of-several and an optional text field, one trial of 1 s, and a survey
/// with a choice, a slider, a number, a several-of-several, the NASA-TLX with its pairs, a
/// Likert item and a multi-line text box.
const TYPES_PROTOCOL: &str = r#"
[study]
name = "types"
seed = 8

[defaults]
dt = 0.05
steps = 20

[session]
countdown_s = 1.0
end_text = "Done, thank you."

[consent]
title = "Consent"
text = "You will drive for a second and answer questions."

[demographics]
[[demographics.fields]]
id = "age"
text = "Age (years)"
kind = "number"
min = 16
max = 100
[[demographics.fields]]
id = "drives"
text = "Which do you drive?"
kind = "multi"
options = ["Car", "Motorbike", "Bicycle"]
[[demographics.fields]]
id = "games"
text = "Driving games you play"
kind = "text"
optional = true

[[surveys]]
name = "after"
title = "About the drive"
[[surveys.items]]
id = "who"
type = "choice"
text = "Who went first?"
options = ["a", "b", "c"]
[[surveys.items]]
id = "safe"
type = "slider"
text = "How safe did you feel?"
left = "Not at all"
right = "Completely"
step = 10
[[surveys.items]]
id = "count"
type = "number"
text = "How many cars did you see?"
min = 0
max = 20
[[surveys.items]]
id = "seen"
type = "multi"
text = "What did you see?"
options = ["x", "y", "z"]
[[surveys.items]]
id = "tlx"
type = "tlx"
weights = true
[[surveys.items]]
id = "predictable"
text = "The other car was predictable."
left = "Strongly disagree"
right = "Strongly agree"
[[surveys.items]]
id = "comments"
type = "text"
text = "Comments"

[[conditions]]
name = "cruise"
planner = "hold_lane"
survey = "after"
[[conditions.blocks]]
name = "cruise_highway"
scene = "highway"
trials = 1
"#;

/// Waits for the window to close by itself (the end screen's Enter), successfully.
fn closes(w: &mut Window) {
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = w.child.try_wait().unwrap() {
            break s;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "the end screen's Enter did not close the window\n{}",
            w.stderr()
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    assert!(status.success(), "exit {status}\n{}", w.stderr());
}

#[test]
fn gui_session_keyboard_walk_through_every_question_type() {
    let test = "gui_session_keyboard_walk_through_every_question_type";
    if !have_display(test) || !have_xdotool(test) {
        return;
    }
    let _one = one_window();
    let tmp = project_with("types.toml", TYPES_PROTOCOL);
    let (out, stderr) = (tmp.path().join("data"), tmp.path().join("stderr.txt"));
    let args = [
        "run",
        "--protocol",
        "study_protocols/types.toml",
        "--participant",
        "Q1",
    ];
    let (mut w, wid) = open_window(spawner(tmp.path(), &args, &out, &stderr), "influence-sim");
    xdotool(&["windowfocus", "--sync", &wid]);
    wait_for(&mut w, "the session folder", || {
        sessions_of(&out, "types", "Q1").len() == 1
    });
    let dir = sessions_of(&out, "types", "Q1").remove(0);

    // Consent: Enter before the box is ticked does nothing; Space ticks it, Enter continues.
    keys(&["Return"]);
    std::thread::sleep(Duration::from_millis(500));
    assert!(steps_done(&dir).is_empty(), "continued without agreeing");
    keys(&["space", "Return"]);
    done(&mut w, &dir, "consent");

    // Demographics: the age box has the keyboard; Tab to the several-of-several, 1 ticks Car,
    // Right and Space tick Motorbike; the optional text stays empty; Enter continues.
    std::thread::sleep(Duration::from_millis(700));
    xdotool(&["type", "--delay", "80", "40"]);
    keys(&["Tab", "1", "Right", "space", "Return"]);
    done(&mut w, &dir, "demographics");
    done(&mut w, &dir, "trial:1");

    // The survey, question by question.
    keys(&["Right", "Right", "Tab"]); // choice: the first, then the second option
    keys(&["Right", "Right", "Tab"]); // slider: placed in the middle (50), one step up
    std::thread::sleep(Duration::from_millis(300));
    xdotool(&["type", "--delay", "80", "7"]); // number
    keys(&["Tab", "3", "1", "Tab"]); // several: z, then x
    keys(&["Right", "Right", "Tab"]); // TLX mental: 50, then 55
    for _ in 0..5 {
        keys(&["Right", "Tab"]); // the other five subscales: 50
    }
    let pairs = vec!["1"; 15]; // each pair: the first subscale (and on to the next)
    keys(&pairs);
    keys(&["6"]); // Likert, then on to the text box
    std::thread::sleep(Duration::from_millis(500));
    xdotool(&["type", "--delay", "80", "Line one"]);
    keys(&["Return"]); // a new line in the box, not Continue
    xdotool(&["type", "--delay", "80", "line two"]);
    std::thread::sleep(Duration::from_millis(500));
    assert!(
        !steps_done(&dir).iter().any(|k| k.starts_with("survey:")),
        "Enter in the text box left the survey"
    );
    keys(&["Tab", "Return"]); // Tab from the last question highlights Continue
    done(&mut w, &dir, "survey:after:cruise");
    keys(&["Return"]);
    closes(&mut w);

    let got: std::collections::BTreeMap<String, String> = log::read_surveys(&dir)
        .unwrap()
        .into_iter()
        .map(|r| (r.item, r.response))
        .collect();
    let want = [
        ("age", "40"),
        ("drives", "Car|Motorbike"),
        ("games", ""),
        ("who", "b"),
        ("safe", "60"),
        ("count", "7"),
        ("seen", "x|z"),
        ("tlx_mental", "55"),
        ("tlx_frustration", "50"),
        ("tlx_pair_mental_physical", "Mental Demand"),
        ("tlx_pair_effort_frustration", "Effort"),
        ("predictable", "6"),
        ("comments", "Line one\nline two"),
    ];
    for (item, response) in want {
        assert_eq!(
            got.get(item).map(String::as_str),
            Some(response),
            "{item}: {got:?}"
        );
    }
    assert_eq!(got.len(), 3 + 5 + 6 + 15 + 1, "{got:?}");
    let report = replay_session(&dir).unwrap();
    assert!(report.ok, "{:?}", report.first_mismatch);
    // Always the first of a pair: weights 5, 4, 3, 2, 1, 0. Raw (55 + 5 x 50) / 6, weighted
    // (55 x 5 + 50 x (4 + 3 + 2 + 1)) / 15.
    let a = influence_sim::analysis::analyze::run(
        &dir,
        &influence_sim::analysis::analyze::Options {
            out: tmp.path().join("analysis"),
            decay_k: 1,
            likert_test: influence_sim::analysis::analyze::LikertTest::Both,
            skip_bad_rows: false,
            power: false,
            selection: Default::default(),
        },
    )
    .unwrap();
    let t = &a.tlx[0];
    assert!((t.raw.summary[0].mean - 305.0 / 6.0).abs() < 1e-9);
    let w = t.weighted.as_ref().unwrap();
    assert!((w.summary[0].mean - 775.0 / 15.0).abs() < 1e-9);
}

/// Declining consent from the keyboard ends the session at once: the decline logged, nothing
/// else.
#[test]
fn gui_session_declining_consent_records_nothing_else() {
    let test = "gui_session_declining_consent_records_nothing_else";
    if !have_display(test) || !have_xdotool(test) {
        return;
    }
    let _one = one_window();
    let tmp = project_with("types.toml", TYPES_PROTOCOL);
    let (out, stderr) = (tmp.path().join("data"), tmp.path().join("stderr.txt"));
    let args = [
        "run",
        "--protocol",
        "study_protocols/types.toml",
        "--participant",
        "Q2",
    ];
    let (mut w, wid) = open_window(spawner(tmp.path(), &args, &out, &stderr), "influence-sim");
    xdotool(&["windowfocus", "--sync", &wid]);
    wait_for(&mut w, "the session folder", || {
        sessions_of(&out, "types", "Q2").len() == 1
    });
    let dir = sessions_of(&out, "types", "Q2").remove(0);
    let kinds = || -> Vec<String> {
        log::read_events(&dir)
            .unwrap_or_default()
            .into_iter()
            .map(|e| e.kind)
            .collect()
    };
    // Tab twice to "I do not agree", Enter.
    keys(&["Tab", "Tab", "Return"]);
    wait_for(&mut w, "consent_declined", || {
        kinds().iter().any(|k| k == "consent_declined")
    });
    keys(&["Return"]);
    closes(&mut w);
    // Nothing of the session but its start and the decline. The window's own notes (a device
    // seen) may be there, and a `resume`: when the X server refused the first window after it
    // had created the session, `open_window` starts the program again, which resumes the
    // session at the consent screen.
    let all = kinds();
    let recorded = |k: &&String| {
        !matches!(
            k.as_str(),
            "device" | "resume" | "planner_overrun" | "planner_failed" | "planner_fallback"
        )
    };
    let session: Vec<&String> = all.iter().filter(recorded).collect();
    assert_eq!(session, ["session_start", "consent_declined"], "{all:?}");
    assert!(log::read_surveys(&dir).unwrap().is_empty());
    assert!(log::read_trials(&dir).unwrap().is_empty());
}

/// A Unified block of three 10 s trials with 1 s countdowns, for the operator's window.
const OPERATOR_PROTOCOL: &str = r#"
[study]
name = "operator"
title = "Operator window"
seed = 5

[defaults]
dt = 0.05
steps = 200

[session]
countdown_s = 1.0
countdown_every_trial = true

[[conditions]]
name = "unified"
planner = "unified"

[[conditions.blocks]]
name = "unified_highway"
scene = "highway"
trials = 3
"#;

/// Issue 28: `run --operator-window` opens a second window beside the participant's; it does not
/// hold up the trial (the participant's window has the focus and drives), and during the second
/// Unified trial it shows the planner and its live belief. A screenshot of each window.
#[test]
fn gui_session_operator_window_shows_the_live_belief() {
    let test = "gui_session_operator_window_shows_the_live_belief";
    if !have_display(test) || !have_xdotool(test) {
        return;
    }
    let _one = one_window();
    let tmp = project_with("operator.toml", OPERATOR_PROTOCOL);
    let (out, stderr) = (tmp.path().join("data"), tmp.path().join("stderr.txt"));
    let (shot, op_shot) = (
        tmp.path().join("participant.png"),
        tmp.path().join("operator.png"),
    );
    let args = [
        "run",
        "--protocol",
        "study_protocols/operator.toml",
        "--participant",
        "OW1",
        "--operator-window",
        "--screenshot",
        shot.to_str().unwrap(),
        "--operator-screenshot",
        op_shot.to_str().unwrap(),
        // Trial 1 ends 11 s after the focus comes; trial 2 runs until 22 s.
        "--exit-after",
        "17",
    ];
    let (mut w, _) = open_window(
        spawner(tmp.path(), &args, &out, &stderr),
        influence_sim::app::operator_window::TITLE,
    );
    let participant = xdotool(&["search", "--onlyvisible", "--name", "influence-sim - OW1"]);
    let participant = participant
        .lines()
        .next()
        .expect("the participant's window");
    xdotool(&["windowfocus", "--sync", participant]);
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = w.child.try_wait().unwrap() {
            break s;
        }
        assert!(t0.elapsed() < Duration::from_secs(90), "{}", w.stderr());
        std::thread::sleep(Duration::from_millis(200));
    };
    assert!(status.success(), "{status}\n{}", w.stderr());
    let dir = sessions_of(&out, "operator", "OW1").remove(0);
    let done = steps_done(&dir);
    assert_eq!(
        done,
        ["trial:1"],
        "the shots fall in trial 2\n{}",
        w.stderr()
    );
    window_common::screenshot(&shot, 20, "the participant's window");
    let img = image::open(&op_shot)
        .expect("the operator's screenshot")
        .to_rgba8();
    assert_eq!((img.width(), img.height()), (640, 720));
    // The belief's bars and its history's lines, in the leading values' colours.
    let [a, b, c] = [0, 1, 2].map(|i| {
        let (r, g, b) = influence_sim::ui::operator::BELIEF_COLOURS[i];
        window_common::count_close_right_of(&img, [r, g, b], 12, 0)
    });
    assert!(a > 300 && b > 30 && c > 30, "belief colours: {a} {b} {c}");
}

/// One qualifying question and practice until a drive without a collision, for the screening
/// walk.
const SCREENING_PROTOCOL: &str = r#"
[study]
name = "screen_gui"
seed = 3

[defaults]
dt = 0.05
steps = 20

[session]
countdown_s = 0.5

[[instructions]]
title = "Read this"
text = "Reach the end of the road safely."

[screening]
title = "One question"
failed_text = "Thank you; the study ends here."

[[screening.questions]]
id = "goal"
type = "choice"
text = "What is your goal?"
options = ["Crash into the other car", "Reach the end safely"]
correct = "Reach the end safely"

[[practice]]
name = "warmup"
scene = "highway"
trials = 3

[practice.criterion]
no_collision = true

[[conditions]]
name = "cruise"
planner = "hold_lane"
[[conditions.blocks]]
name = "cruise_highway"
scene = "highway"
trials = 1
"#;

/// Issue 38 parts 3 and 4 from the keyboard: a participant who answers the qualifying question
/// right practises until the criterion (one drive here) and drives the trial; one who answers
/// it wrong sees the protocol's closing text, and the session is screened out.
#[test]
fn gui_session_screening_passes_one_participant_and_screens_out_another() {
    let test = "gui_session_screening_passes_one_participant_and_screens_out_another";
    if !have_display(test) || !have_xdotool(test) {
        return;
    }
    let _one = one_window();
    let tmp = project_with("screen.toml", SCREENING_PROTOCOL);
    let (out, stderr) = (tmp.path().join("data"), tmp.path().join("stderr.txt"));
    let kinds = |dir: &Path| -> Vec<(String, String)> {
        log::read_events(dir)
            .unwrap_or_default()
            .into_iter()
            .map(|e| (e.kind, e.detail))
            .collect()
    };
    for (id, answer) in [
        ("S1", &["Right", "Right", "Tab", "Return"][..]),
        ("S2", &["Right", "Tab", "Return"][..]),
    ] {
        let args = [
            "run",
            "--protocol",
            "study_protocols/screen.toml",
            "--participant",
            id,
        ];
        let (mut w, wid) = open_window(spawner(tmp.path(), &args, &out, &stderr), "influence-sim");
        xdotool(&["windowfocus", "--sync", &wid]);
        wait_for(&mut w, "the session folder", || {
            sessions_of(&out, "screen_gui", id).len() == 1
        });
        let dir = sessions_of(&out, "screen_gui", id).remove(0);
        keys(&["Return"]);
        done(&mut w, &dir, "instructions:0");
        keys(answer);
        wait_for(&mut w, "the screening's decision", || {
            kinds(&dir)
                .iter()
                .any(|(k, _)| k == "screening_passed" || k == "screened_out")
        });
        if id == "S1" {
            done(&mut w, &dir, "trial:1");
        }
        keys(&["Return"]);
        closes(&mut w);
        let ev = kinds(&dir);
        let has = |k: &str| ev.iter().any(|(kind, _)| kind == k);
        let answers = log::read_surveys(&dir).unwrap();
        assert_eq!(answers.len(), 1, "{answers:?}");
        assert_eq!(answers[0].block, "screening");
        if id == "S1" {
            assert_eq!(answers[0].response, "Reach the end safely");
            assert!(
                has("practice_criterion_met") && has("session_complete"),
                "{ev:?}"
            );
            let skipped: Vec<&str> = ev
                .iter()
                .filter(|(k, _)| k == "step_skipped")
                .map(|(_, d)| d.as_str())
                .collect();
            assert_eq!(
                skipped,
                ["practice:warmup:2", "practice:warmup:3"],
                "{ev:?}"
            );
            let practice = log::read_practice(&dir).unwrap();
            assert_eq!(practice.len(), 1);
            assert_eq!(practice[0].criterion_met, Some(true));
            assert_eq!(log::read_trials(&dir).unwrap().len(), 1);
        } else {
            assert_eq!(answers[0].response, "Crash into the other car");
            assert!(has("screened_out") && !has("session_complete"), "{ev:?}");
            assert!(log::read_practice(&dir).unwrap().is_empty());
            assert!(log::read_trials(&dir).unwrap().is_empty());
        }
    }
}

const CHOOSE_PROTOCOL: &str = r#"
[study]
name = "choose_gui"
seed = 4

[defaults]
dt = 0.05
steps = 30

[session]
countdown_s = 0.5

[[conditions]]
name = "watch"
planner = "hold_lane"

[[conditions.blocks]]
name = "watch_highway"
scene = "highway"
trials = 2

[conditions.blocks.choose]
freeze_s = 0.5
prompt = "What do you do?"
options = [
  { id = "yield", label = "Let it go first", manoeuvre = "yield" },
  { id = "pass", label = "Try to pass it", manoeuvre = "pass" },
]
"#;

/// Watch-and-choose in the window, by keyboard: Enter with nothing highlighted chooses nothing,
/// a digit then Enter chooses that option, Down then Enter the first; the driving keys move
/// nothing. The choices land in trials.csv.
#[test]
fn gui_session_watch_and_choose_by_keyboard() {
    let test = "gui_session_watch_and_choose_by_keyboard";
    if !have_display(test) || !have_xdotool(test) {
        return;
    }
    let _one = one_window();
    let tmp = project_with("choose.toml", CHOOSE_PROTOCOL);
    let (out, stderr) = (tmp.path().join("data"), tmp.path().join("stderr.txt"));
    let args = [
        "run",
        "--protocol",
        "study_protocols/choose.toml",
        "--participant",
        "C1",
    ];
    let (mut w, wid) = open_window(spawner(tmp.path(), &args, &out, &stderr), "influence-sim");
    xdotool(&["windowfocus", "--sync", &wid]);
    wait_for(&mut w, "the session folder", || {
        sessions_of(&out, "choose_gui", "C1").len() == 1
    });
    let dir = sessions_of(&out, "choose_gui", "C1").remove(0);
    let shown = |n: usize| {
        log::read_events(&dir)
            .unwrap_or_default()
            .iter()
            .filter(|e| e.kind == "choice_shown")
            .count()
            >= n
    };
    wait_for(&mut w, "the first question", || shown(1));
    // Enter alone chooses nothing; 2 then Enter chooses "pass".
    keys(&["Return", "Down", "Up", "Up"]);
    std::thread::sleep(Duration::from_millis(500));
    assert!(log::read_trials(&dir).unwrap().is_empty());
    assert!(
        !log::read_events(&dir)
            .unwrap()
            .iter()
            .any(|e| e.kind == "choice"),
        "a choice was taken before Enter"
    );
    keys(&["2", "Return"]);
    done(&mut w, &dir, "trial:1");
    wait_for(&mut w, "the second question", || shown(2));
    keys(&["Down", "Return"]);
    done(&mut w, &dir, "trial:2");
    keys(&["Return"]);
    closes(&mut w);
    let rows = log::read_trials(&dir).unwrap();
    let choices: Vec<(&str, Option<bool>)> = rows
        .iter()
        .map(|r| (r.choice.as_str(), r.chose_pass))
        .collect();
    assert_eq!(choices, [("pass", Some(true)), ("yield", Some(false))]);
    assert!(rows.iter().all(|r| r.choice_time_s.unwrap() > 0.5));
}

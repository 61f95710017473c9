//! `replay --watch`: the belief rebuilt from a log equals the one the live planner had, the
//! errors say what to do, and (under a display; INFLUENCE_SIM_REQUIRE_DISPLAY=1 turns a missing
//! one into a failure) the window plays a golden trial and a Unified trial with its belief panel.

use influence_sim::planners::{self, Hypothesis, Observation, Plan, Planner};
use influence_sim::replay::belief::split_phi;
use influence_sim::replay::recording::{Recording, TrialChoice};
use influence_sim::study::headless;
use influence_sim::study::participant::SimulatedParticipant;
use influence_sim::study::protocol::Block;
use influence_sim::study::protocol::world_for;
use influence_sim::study::robot::RobotFactory;
use influence_sim::study::session::{NewSession, Session};
use influence_sim::trial::RobotDriver;
use influence_sim::world::{Control, State, World};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Arc, Mutex};

const BIN: &str = env!("CARGO_BIN_EXE_influence-sim");

/// Two Unified blocks of three short trials, small budgets so that the test is quick.
const UNIFIED: &str = r#"
[study]
name = "watch_unified"
seed = 11

[defaults]
dt = 0.05
steps = 40
planning_period = 2

[counterbalance]
conditions = "fixed"
blocks = "fixed"

[session]
countdown_s = 0.0

[[conditions]]
name = "unified"
planner = "unified"
planner_params = { queries = 150, particles = 120, depth = 4 }

[[conditions.blocks]]
name = "unified_highway"
scene = "highway"
trials = 3

[[conditions.blocks]]
name = "unified_intersection"
scene = "intersection"
trials = 2
"#;

/// Every planner instance's beliefs: one segment per `begin_interaction`, starting with the
/// belief right after it, then one entry per `observe`.
type Live = Arc<Mutex<Vec<Vec<Vec<Vec<Hypothesis>>>>>>;

/// A planner that records its belief as the session drives it, and otherwise is the real one.
struct Recorder {
    inner: Box<dyn Planner>,
    live: Live,
    instance: usize,
}

impl Recorder {
    fn push(&self, new_segment: bool) {
        let mut live = self.live.lock().unwrap();
        let segments = &mut live[self.instance];
        if new_segment {
            segments.push(Vec::new());
        }
        segments
            .last_mut()
            .expect("observe after begin_interaction")
            .push(self.inner.belief());
    }
}

impl Planner for Recorder {
    fn name(&self) -> &'static str {
        self.inner.name()
    }
    fn begin_interaction(
        &mut self,
        world: &World,
        history: &[influence_sim::influence::history::InteractionEvents],
    ) {
        self.inner.begin_interaction(world, history);
        self.push(true);
    }
    fn observe(&mut self, world: &World, prev: &State, human: Control, robot: Control) {
        self.inner.observe(world, prev, human, robot);
        self.push(false);
    }
    fn plan(&mut self, world: &World, obs: &Observation) -> Plan {
        self.inner.plan(world, obs)
    }
    fn carries_belief(&self) -> bool {
        self.inner.carries_belief()
    }
    fn belief(&self) -> Vec<Hypothesis> {
        self.inner.belief()
    }
}

/// SyncFactory, with every planner wrapped in a [`Recorder`].
struct RecordingFactory(Live);

impl RobotFactory for RecordingFactory {
    fn build(&mut self, block: &Block, seed: u64) -> anyhow::Result<RobotDriver> {
        let Some(spec) = &block.planner else {
            return Ok(RobotDriver::absent(world_for(block)));
        };
        let inner = planners::build(&spec.name, &spec.params, seed)?;
        let mut live = self.0.lock().unwrap();
        live.push(Vec::new());
        let instance = live.len() - 1;
        let planner = Recorder {
            inner,
            live: self.0.clone(),
            instance,
        };
        Ok(RobotDriver::sync(
            Box::new(planner),
            world_for(block),
            block.planning_period,
        ))
    }
}

fn write_protocol(dir: &Path) -> PathBuf {
    let p = dir.join("watch_unified.toml");
    std::fs::write(&p, UNIFIED).unwrap();
    p
}

fn phi_sum(b: &[Hypothesis]) -> f64 {
    split_phi(b).0.iter().map(|x| x.1).sum()
}

#[test]
fn belief_rebuilt_from_the_log_equals_the_live_planners() {
    let tmp = tempfile::tempdir().unwrap();
    let protocol = write_protocol(tmp.path());
    let live: Live = Arc::default();
    let mut session = Session::create(
        &NewSession {
            out_root: tmp.path().join("data"),
            protocol_path: protocol,
            participant: "P1".into(),
            simulated_human: Some("lane_keeper".into()),
            ..Default::default()
        },
        Box::new(RecordingFactory(live.clone())),
    )
    .unwrap();
    let human = SimulatedParticipant::load("lane_keeper").unwrap();
    headless::drive(&mut session, &human).unwrap();
    let dir = session.dir().to_path_buf();
    drop(session);
    let live = live.lock().unwrap().clone();
    assert_eq!(live.len(), 5, "one planner per trial");
    let mut largest_move: f64 = 0.0;
    for (k, instance) in live.iter().enumerate() {
        let trial = k + 1;
        // The live trial's own segment: after the replayed earlier trials of its block.
        let own = instance.last().unwrap();
        assert_eq!(own.len(), 41, "trial {trial}: start + 40 ticks");
        let choice = TrialChoice {
            trial,
            attempt: None,
        };
        let rec = Recording::load(&dir, &choice).unwrap();
        let track = rec.belief.as_ref().expect("unified keeps a belief");
        assert!(track.carried);
        let expected_earlier = if trial <= 3 { trial - 1 } else { trial - 4 };
        assert_eq!(track.earlier_trials, expected_earlier, "trial {trial}");
        assert_eq!(instance.len(), expected_earlier + 1, "trial {trial}");
        assert_eq!(track.frames.len(), 41);
        for (tick, (rebuilt, was)) in track.frames.iter().zip(own).enumerate() {
            assert_eq!(
                rebuilt, was,
                "trial {trial} tick {tick}: the rebuilt belief differs from the live one"
            );
        }
        for b in &track.frames {
            assert!(
                (phi_sum(b) - 1.0).abs() < 1e-9,
                "P(phi) sums to {}",
                phi_sum(b)
            );
        }
        // (Not in every trial: with the exact belief over the broad family, the default, a
        // highway trial whose lane keeper's actions are as likely under either z leaves the
        // belief where it started; the particle belief moved there only by resampling.)
        let leader =
            |b: &[Hypothesis]| b.iter().find(|h| h.name == "z=leader").unwrap().probability;
        let moved = track
            .frames
            .iter()
            .map(|b| (leader(b) - leader(&track.frames[0])).abs())
            .fold(0.0, f64::max);
        largest_move = largest_move.max(moved);
        // Loading again gives the same numbers (nothing depends on the clock or on state).
        let again = Recording::load(&dir, &choice).unwrap();
        assert_eq!(again.belief, rec.belief);
    }
    // On the highway a lane keeper's actions say little about z; at the intersection they do.
    assert!(
        largest_move > 0.3,
        "P(z = leader) should move within some trial, moved at most {largest_move}"
    );
    // The second trial of a block starts from where the first ended, carried by g_l and g_s:
    // not from the prior the first one started with.
    let first = Recording::load(
        &dir,
        &TrialChoice {
            trial: 1,
            attempt: None,
        },
    )
    .unwrap();
    let second = Recording::load(
        &dir,
        &TrialChoice {
            trial: 2,
            attempt: None,
        },
    )
    .unwrap();
    assert_ne!(
        first.belief.unwrap().frames[0],
        second.belief.unwrap().frames[0]
    );
}

#[test]
fn golden_trial_loads_without_a_belief() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/two_planners/session");
    let rec = Recording::load(
        &dir,
        &TrialChoice {
            trial: 9,
            attempt: None,
        },
    )
    .unwrap();
    assert_eq!(rec.row.block, "stackelberg_roundabout");
    assert_eq!(rec.frames.len(), 25);
    assert!(rec.belief.is_none(), "Stackelberg keeps no belief");
    let last = rec.frames.last().unwrap();
    assert_eq!(
        last.lane_progress.to_bits(),
        rec.row.lane_progress.to_bits()
    );
    assert_eq!(last.collisions, rec.row.collisions);
}

#[test]
fn watch_an_unknown_trial_lists_the_trials() {
    let out = Command::new(BIN)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "replay",
            "tests/golden/two_planners/session",
            "--watch",
            "42",
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("no trial 42"), "{stderr}");
    assert!(stderr.contains("1-10"), "{stderr}");
    let out = Command::new(BIN)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["replay", "tests/golden/quit_resume/session", "--watch", "9"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("several attempts"), "{stderr}");
}

#[cfg(feature = "gui")]
#[test]
fn watch_without_a_display_says_what_to_do() {
    let out = Command::new(BIN)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "replay",
            "tests/golden/two_planners/session",
            "--watch",
            "2",
        ])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("without --watch"), "{stderr}");
    assert!(stderr.contains("xvfb-run"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[cfg(feature = "gui")]
mod window {
    use super::*;
    use crate::window_common::{count_close, have_display, one_window, run_window};
    use influence_sim::render::palette;

    /// The one session folder under `out`.
    fn session_dir(out: &Path, study: &str, participant: &str) -> PathBuf {
        let base = out.join(study).join(participant);
        let dirs: Vec<_> = std::fs::read_dir(&base)
            .unwrap_or_else(|e| panic!("{}: {e}", base.display()))
            .flatten()
            .map(|e| e.path())
            .collect();
        assert_eq!(dirs.len(), 1, "{dirs:?}");
        dirs[0].clone()
    }

    /// Runs `replay SESSION --watch TRIAL --at TICK`, screenshots frame 20; returns the image and
    /// the summary JSON.
    fn shoot(session: &Path, trial: &str, tick: &str, png: &Path) -> (image::RgbaImage, String) {
        let _one = one_window();
        let out = run_window(
            Command::new(BIN)
                .current_dir(env!("CARGO_MANIFEST_DIR"))
                .arg("replay")
                .arg(session)
                .args(["--watch", trial, "--at", tick, "--screenshot"])
                .arg(png)
                .args(["--exit-after-frames", "20", "--fps"]),
        );
        crate::window_common::assert_success(&out, "replay --watch");
        let img = crate::window_common::screenshot(png, 50, "replay --watch");
        assert!(count_close(&img, palette::ASPHALT, 6) > 5_000, "no road");
        assert!(
            count_close(&img, palette::HUMAN_CAR, 20) > 20,
            "no human car"
        );
        assert!(
            count_close(&img, palette::ROBOT_CAR, 20) > 20,
            "no robot car"
        );
        (img, String::from_utf8_lossy(&out.stdout).into_owned())
    }

    /// Pixels of the belief panel's bar for the most probable hypothesis.
    fn leading_bar_pixels(img: &image::RgbaImage) -> usize {
        let c = influence_sim::ui::watch::LEADING_BAR;
        crate::window_common::count_close_right_of(
            img,
            [c.r(), c.g(), c.b()],
            12,
            img.width() - 340,
        )
    }

    #[test]
    fn watch_golden_trial_screenshot() {
        if !have_display("watch_golden_trial_screenshot") {
            return;
        }
        let tmp = tempfile::tempdir().unwrap();
        let png = tmp.path().join("golden.png");
        let session = Path::new("tests/golden/two_planners/session");
        let (img, stdout) = shoot(session, "9", "12", &png);
        let summary: serde_json::Value = serde_json::from_str(stdout.trim()).expect("JSON");
        assert_eq!(summary["label"], "trial 9 tick 12", "{summary}");
        // The screenshot is the first complete frame from the 20th on (window::ShotGate): on a
        // loaded machine egui may still be settling at the 20th, and the frame after it is taken.
        let frames = summary["frames"].as_u64().unwrap();
        assert!((20..60).contains(&frames), "{summary}");
        assert_eq!(
            leading_bar_pixels(&img),
            0,
            "Stackelberg has no belief panel"
        );
        if let Ok(keep) = std::env::var("INFLUENCE_SIM_KEEP_PNG") {
            std::fs::copy(&png, Path::new(&keep).join("watch_golden.png")).unwrap();
        }
    }

    #[test]
    fn watch_unified_trial_shows_the_belief() {
        if !have_display("watch_unified_trial_shows_the_belief") {
            return;
        }
        let tmp = tempfile::tempdir().unwrap();
        let protocol = write_protocol(tmp.path());
        let data = tmp.path().join("data");
        let out = Command::new(BIN)
            .arg("headless")
            .arg("--protocol")
            .arg(&protocol)
            .args(["--participant", "P2", "--human", "lane_keeper", "--out"])
            .arg(&data)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let session = session_dir(&data, "watch_unified", "P2");
        let png = tmp.path().join("unified.png");
        let (img, stdout) = shoot(&session, "4", "30", &png);
        assert!(stdout.contains("trial 4 tick 30"), "{stdout}");
        assert!(
            leading_bar_pixels(&img) > 200,
            "the belief panel's leading bar is missing"
        );
        if let Ok(keep) = std::env::var("INFLUENCE_SIM_KEEP_PNG") {
            std::fs::copy(&png, Path::new(&keep).join("watch_unified.png")).unwrap();
        }
    }
}

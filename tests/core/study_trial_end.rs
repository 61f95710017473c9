//! A trial ends where the participant's car leaves the picture: at the map's edge or its route's
//! end, logged with that reason (trials.csv `end_reason`), and off-road is measured only on the
//! map. Replay checks that a completed trial stopped exactly there.

use influence_sim::replay::replay_session;
use influence_sim::study::log::{self, Status, TrialRow};
use influence_sim::study::robot::SyncFactory;
use influence_sim::study::session::{Input, NewSession, Screen, Session};
use influence_sim::world::Control;
use std::path::Path;

/// One 20 s trial (longer than any shipped protocol's) in `scene`, with no countdown.
fn protocol(scene: &str) -> String {
    format!(
        r#"
[study]
name = "edge_{scene}"
seed = 3

[defaults]
dt = 0.05
steps = 400

[counterbalance]
conditions = "fixed"
blocks = "fixed"

[session]
countdown_s = 0.0

[[conditions]]
name = "c"
planner = "hold_lane"
[[conditions.blocks]]
name = "b"
scene = "{scene}"
trials = 1
"#
    )
}

/// Runs the one trial with `human` on every tick and returns its row.
fn drive(out: &Path, scene: &str, human: Control) -> TrialRow {
    drive_protocol(out, scene, &protocol(scene), human)
}

fn drive_protocol(out: &Path, scene: &str, text: &str, human: Control) -> TrialRow {
    drive_session(out, scene, text, human).0
}

/// [`drive_protocol`], with the session's folder.
fn drive_session(
    out: &Path,
    scene: &str,
    text: &str,
    human: Control,
) -> (TrialRow, std::path::PathBuf) {
    let path = out.join(format!("{scene}.toml"));
    std::fs::write(&path, text).unwrap();
    let cfg = NewSession {
        out_root: out.to_path_buf(),
        protocol_path: path,
        participant: "E1".into(),
        ..Default::default()
    };
    let mut s = Session::create(&cfg, Box::new(SyncFactory)).unwrap();
    let mut now = 0.0;
    for _ in 0..1000 {
        match s.screen() {
            Screen::Trial(_) | Screen::Countdown { .. } => {
                now += 0.05;
                s.handle(now, Input::Tick { human });
            }
            Screen::End { .. } => break,
            _ => {
                s.handle(now, Input::Continue);
            }
        }
    }
    let dir = s.dir().to_path_buf();
    let rows = log::read_trials(&dir).unwrap();
    assert_eq!(rows.len(), 1, "{rows:?}");
    let report = replay_session(&dir).unwrap();
    assert!(report.ok, "{:?}", report.first_mismatch);
    (rows.into_iter().next().unwrap(), dir)
}

#[test]
fn full_throttle_through_the_intersection_ends_at_the_edge_with_no_off_road_tick() {
    let out = tempfile::tempdir().unwrap();
    let row = drive(out.path(), "intersection", Control::new(0.0, 10.0));
    assert_eq!(row.status, Status::Completed);
    assert_eq!(
        row.end_reason, "route_done",
        "straight along the route to its end"
    );
    assert!(row.ticks < 400, "ran on past the map: {} ticks", row.ticks);
    assert_eq!(
        row.off_road_ticks, 0,
        "the road goes on past the map's edge"
    );
}

#[test]
fn straight_across_the_roundabout_island_is_off_road_and_ends_at_the_exit() {
    let out = tempfile::tempdir().unwrap();
    let row = drive(out.path(), "roundabout", Control::new(0.0, 10.0));
    // Straight north across the island lands on the route's last stretch (the northern exit).
    assert_eq!(row.end_reason, "route_done");
    assert!(row.ticks < 400);
    assert!(
        row.off_road_ticks > 20,
        "the island is off-road: {}",
        row.off_road_ticks
    );
}

#[test]
fn a_highway_trial_runs_its_time() {
    let out = tempfile::tempdir().unwrap();
    let row = drive(out.path(), "highway", Control::new(0.0, 1.0));
    assert_eq!((row.end_reason.as_str(), row.ticks), ("time", 400));
}

#[test]
fn replay_refuses_a_trial_logged_past_its_end_or_with_another_reason() {
    let out = tempfile::tempdir().unwrap();
    let row = drive(out.path(), "intersection", Control::new(0.0, 10.0));
    let dir = std::fs::read_dir(out.path().join("edge_intersection/E1"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let trials = dir.join("trials.csv");
    let text = std::fs::read_to_string(&trials).unwrap();
    let changed = text.replace(&format!(",{}\n", row.end_reason), ",time\n");
    assert_ne!(changed, text);
    std::fs::write(&trials, changed).unwrap();
    let report = replay_session(&dir).unwrap();
    assert!(!report.ok, "a changed end_reason passed");
    let m = report.first_mismatch.unwrap();
    assert_eq!(m.field, "end_reason", "{m:?}");
}

/// A protocol may drive CARLO's bicycle instead of the point mass (`vehicle`, per block or in
/// [defaults]); the session logs and replays it like any other.
#[test]
fn a_block_can_drive_the_bicycle_model() {
    use influence_sim::study::protocol;
    use influence_sim::world::Model;
    let text = protocol("highway").replace("steps = 400", "steps = 400\nvehicle = \"bicycle\"");
    let out = tempfile::tempdir().unwrap();
    let path = out.path().join("bike.toml");
    std::fs::write(&path, &text).unwrap();
    let study = protocol::load(&path).unwrap();
    let block = &study.conditions[0].blocks[0];
    assert_eq!(block.vehicle, Model::Bicycle);
    let world = protocol::world_for(block);
    assert_eq!(world.scene.human_car.model, Model::Bicycle);
    assert_eq!(world.scene.robot_car.model, Model::Bicycle);
    // A session on the bicycle logs and replays.
    let row = drive_protocol(out.path(), "highway", &text, Control::new(0.02, 1.0));
    assert_eq!(row.status, Status::Completed);
    let bad = protocol("highway").replace("steps = 400", "steps = 400\nvehicle = \"tricycle\"");
    std::fs::write(&path, bad).unwrap();
    let e = protocol::load(&path).unwrap_err().to_string();
    assert!(e.contains("tricycle") && e.contains("bicycle"), "{e}");
}

/// Issue 36, item 3: identical straight drives to the intersection's top edge ended route_done
/// at y = 57.11 and left_map at y = 57.69; a car 37 m beside its route ended route_done.
#[test]
fn the_same_drive_ends_the_same_way_and_off_the_route_is_never_route_done() {
    use influence_sim::world::{CarState, SceneKind, TrialEnd, World};
    let world = World::from_kind(SceneKind::Intersection, 0.05);
    let route = &world.scene.human_route;
    let (end, _) = route.at(route.length());
    let at = |x: f64, y: f64| {
        let car = CarState::new(glam::DVec2::new(x, y), std::f64::consts::FRAC_PI_2, 10.0);
        world.trial_end(&car)
    };
    assert_eq!(at(end.x, 57.11), Some(TrialEnd::RouteDone));
    assert_eq!(at(end.x, 57.69), Some(TrialEnd::RouteDone));
    assert_eq!(
        at(end.x, 56.0),
        None,
        "3 m short of the end is not there yet"
    );
    // Beside the route: a building block 37 m to its side, the oncoming lane, past the edge.
    assert_eq!(at(end.x + 37.0, 58.0), Some(TrialEnd::LeftMap));
    assert_eq!(at(end.x - 3.5, 58.0), Some(TrialEnd::LeftMap));
    assert_eq!(at(end.x + 37.0, 50.0), None);
    // Every straight drive up the route, at every tick phase and speed, ends route_done.
    for speed in [5.0, 10.0, 20.0, 30.0] {
        for phase in 0..10 {
            let mut y = end.y - 20.0 + phase as f64 * 0.1;
            let reason = loop {
                y += speed * world.dt;
                if let Some(r) = at(end.x, y) {
                    break r;
                }
            };
            assert_eq!(
                reason,
                TrialEnd::RouteDone,
                "{speed} m/s from phase {phase}"
            );
        }
    }
    // And drives that leave the route to its side end left_map.
    let out = tempfile::tempdir().unwrap();
    let row = drive(out.path(), "intersection", Control::new(-0.02, 10.0));
    assert_eq!(row.end_reason, "left_map", "{} ticks", row.ticks);
}

/// Issue 36, item 4: row 0 of a tick file said both cars were off the road and 0 m apart, so a
/// tick-level analysis counted a contact and off-road ticks that never happened; and the tick
/// file's per-tick amounts shared their names with trials.csv's totals.
#[test]
fn row_0_measures_the_start_and_per_tick_columns_say_so() {
    let out = tempfile::tempdir().unwrap();
    for scene in ["highway", "intersection", "roundabout"] {
        let (row, dir) = drive_session(out.path(), scene, &protocol(scene), Control::new(0.0, 1.0));
        let text = std::fs::read_to_string(dir.join(&row.tick_file)).unwrap();
        let mut csv = csv::Reader::from_reader(text.as_bytes());
        let header = csv.headers().unwrap().clone();
        for name in [
            "lane_progress_tick",
            "robot_reward_tick",
            "human_score_tick",
        ] {
            assert!(
                header.iter().any(|h| h == name),
                "{scene}: no {name} in {header:?}"
            );
        }
        assert!(!header.iter().any(|h| h == "human_score"), "{header:?}");
        let ticks = log::read_ticks(&dir.join(&row.tick_file)).unwrap();
        let (r0, r1) = (&ticks[0], &ticks[1]);
        assert!(r0.human_on_road && r0.robot_on_road, "{scene}: {r0:?}");
        assert!(!r0.contact && !r0.collision);
        assert!(
            r0.distance > 1.0,
            "{scene}: the cars start apart: {}",
            r0.distance
        );
        assert!(
            (r0.distance - r1.distance).abs() < 2.0,
            "{scene}: row 0's distance {} is where row 1's {} starts from",
            r0.distance,
            r1.distance
        );
        assert_eq!(
            (r0.lane_progress, r0.robot_reward, r0.human_score),
            (0.0, 0.0, 0.0)
        );
        // The per-tick amounts sum to the trial's totals.
        let total: f64 = ticks.iter().map(|t| t.human_score).sum();
        assert!(
            (total - row.human_score).abs() < 1e-9,
            "{total} vs {}",
            row.human_score
        );
    }
}

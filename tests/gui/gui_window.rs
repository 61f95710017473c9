//! The real window: `run --practice --scene S --screenshot F --exit-after 2` opens, draws each
//! scene, writes a PNG that is not blank and exits 0. Skips without a display unless
//! INFLUENCE_SIM_REQUIRE_DISPLAY=1 (CI, under xvfb-run), where it must pass.

#![cfg(feature = "gui")]

use crate::window_common;

use influence_sim::render::palette;
use std::process::Command;
use window_common::{BIN, assert_success, count_close, have_display, run_window};

fn screenshot(scene: &str, robot: Option<&str>) -> serde_json::Value {
    screenshot_after(scene, robot, 2)
}

/// Runs the practice window for `seconds` and checks its screenshot; returns the fps summary.
fn screenshot_after(scene: &str, robot: Option<&str>, seconds: u32) -> serde_json::Value {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join(format!("{scene}.png"));
    let mut cmd = Command::new(BIN);
    cmd.args(["run", "--practice", "--scene", scene, "--input", "keyboard"])
        .arg("--screenshot")
        .arg(&png)
        .args(["--exit-after", &seconds.to_string(), "--fps"]);
    if let Some(r) = robot {
        cmd.args(["--robot", r]);
    }
    let out = run_window(&mut cmd);
    assert_success(&out, scene);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let summary: serde_json::Value = serde_json::from_str(stdout.trim()).expect("fps summary JSON");
    assert!(summary["frames"].as_u64().unwrap() >= 1, "{summary}");
    eprintln!("{scene}: {summary}");
    // Frame-time percentiles are ordered and bounded by the worst frame.
    let ft = &summary["frame_times"];
    let ms = |k: &str| ft[k].as_f64().unwrap_or_else(|| panic!("{k} in {summary}"));
    assert!(
        0.0 < ms("p50_ms") && ms("p50_ms") <= ms("p95_ms") && ms("p95_ms") <= ms("p99_ms"),
        "{summary}"
    );
    assert!(
        ms("p99_ms") <= ms("worst_ms") && ms("mean_ms") <= ms("worst_ms"),
        "{summary}"
    );
    assert!(
        ft["over_33ms_after_1s"].as_u64() <= ft["over_33ms"].as_u64(),
        "{summary}"
    );
    // Every phase of a frame is timed (a short run's first frame, with its shader compilation,
    // weighs on the means, so they are not bounded by the frame interval here).
    let phases = summary["phases"]
        .as_object()
        .expect("phases in the summary");
    let ms_of = |k: &str| {
        phases[k]
            .as_f64()
            .unwrap_or_else(|| panic!("{k} in {summary}"))
    };
    assert!(
        phases
            .values()
            .all(|v| v.as_f64().is_some_and(|x| x >= 0.0)),
        "{summary}"
    );
    assert!(
        ms_of("submit_ms") > 0.0 && ms_of("present_ms") > 0.0,
        "{summary}"
    );
    let img = window_common::screenshot(&png, 50, scene);
    assert!(
        count_close(&img, palette::ASPHALT, 6) > 5_000,
        "{scene}: no road in the window"
    );
    assert!(
        count_close(&img, palette::HUMAN_CAR, 20) > 20,
        "{scene}: no human car"
    );
    let robot_px = count_close(&img, palette::ROBOT_CAR, 20);
    if robot.is_some() {
        assert!(robot_px > 20, "{scene}: robot requested but not drawn");
    } else {
        assert_eq!(robot_px, 0, "{scene}: practice without a robot shows none");
    }
    summary
}

#[test]
fn gui_window_highway_screenshot() {
    if have_display("gui_window_highway_screenshot") {
        screenshot("highway", None);
    }
}

#[test]
fn gui_window_intersection_screenshot_with_robot() {
    if have_display("gui_window_intersection_screenshot") {
        screenshot("intersection", Some("hold-lane"));
    }
}

#[test]
fn gui_window_highway_screenshot_beside_unified() {
    if have_display("gui_window_highway_screenshot_beside_unified") {
        // 3 s of countdown, then 3 s of driving beside Unified on its planner thread.
        let summary = screenshot_after("highway", Some("unified"), 6);
        let robot = &summary["robot"];
        assert!(robot["plans"].as_u64().unwrap() >= 5, "{summary}");
        assert_eq!(robot["panics"].as_u64(), Some(0), "{summary}");
    }
}

#[test]
fn gui_window_roundabout_screenshot() {
    if have_display("gui_window_roundabout_screenshot") {
        screenshot("roundabout", None);
    }
}

#[test]
fn gui_without_a_display_suggests_headless() {
    let out = Command::new(BIN)
        .args([
            "run",
            "--practice",
            "--scene",
            "highway",
            "--exit-after",
            "1",
        ])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("influence-sim headless"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn gui_unknown_planner_is_a_clear_error() {
    let out = Command::new(BIN)
        .args([
            "run",
            "--practice",
            "--robot",
            "telepathy",
            "--exit-after",
            "1",
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("hold-lane"),
        "lists what is available: {stderr}"
    );
}

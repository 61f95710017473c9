//! The study manager in the real window: `run` without `--practice` opens the launcher, and
//! `run --protocol F --participant ID` starts a session whose folder has a manifest. Both take a
//! screenshot that is not blank and exit 0. Skips without a display unless
//! INFLUENCE_SIM_REQUIRE_DISPLAY=1 (CI, under xvfb-run), where it must pass.

#![cfg(feature = "gui")]

use influence_sim::render::gpu::display_required;
use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_influence-sim");

fn have_display(test: &str) -> bool {
    let ok = std::env::var_os("DISPLAY").is_some() || std::env::var_os("WAYLAND_DISPLAY").is_some();
    if !ok {
        assert!(
            !display_required(),
            "{test}: INFLUENCE_SIM_REQUIRE_DISPLAY=1 but there is no DISPLAY/WAYLAND_DISPLAY"
        );
        eprintln!("skipping {test}: no display");
    }
    ok
}

/// One window at a time: two windows on one Xvfb screen overlap, and the covered one's
/// screenshot can come back blank.
static ONE_WINDOW: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Runs the binary in the project folder (where study_protocols/ is) and checks the PNG.
fn run_and_shoot(args: &[&str], png: &Path, exit_after: &str) {
    let _one = ONE_WINDOW.lock().unwrap_or_else(|e| e.into_inner());
    let out = Command::new(BIN)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .args(["--input", "keyboard", "--screenshot"])
        .arg(png)
        .args(["--exit-after", exit_after])
        .output()
        .expect("run the binary");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "exit {:?}\n{stderr}", out.status);
    let img = image::open(png).expect("screenshot PNG").to_rgba8();
    assert_eq!((img.width(), img.height()), (1280, 720));
    let mut colours: Vec<[u8; 3]> = img.pixels().map(|p| [p[0], p[1], p[2]]).collect();
    colours.sort_unstable();
    colours.dedup();
    assert!(
        colours.len() > 20,
        "blank screenshot ({} colours)",
        colours.len()
    );
}

#[test]
fn gui_session_launcher_opens() {
    if !have_display("gui_session_launcher_opens") {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let png = tmp.path().join("launcher.png");
    let out = tmp.path().join("data");
    // Generous: under a loaded CI machine egui may need several frames before the first paint.
    run_and_shoot(&["run", "--out", out.to_str().unwrap()], &png, "6");
    assert!(!out.exists(), "the launcher alone writes no session");
}

#[test]
fn gui_session_protocol_starts_and_logs() {
    if !have_display("gui_session_protocol_starts_and_logs") {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let png = tmp.path().join("session.png");
    let out = tmp.path().join("data");
    run_and_shoot(
        &[
            "run",
            "--protocol",
            "study_protocols/demo.toml",
            "--participant",
            "T1",
            "--out",
            out.to_str().unwrap(),
        ],
        &png,
        "6", // generous: egui may need several frames before the first paint on a loaded machine
    );
    let sessions: Vec<_> = std::fs::read_dir(out.join("demo").join("T1"))
        .expect("the session folder data/demo/T1/")
        .flatten()
        .collect();
    assert_eq!(sessions.len(), 1);
    let dir = sessions[0].path();
    assert!(dir.join("manifest.json").is_file(), "{}", dir.display());
    let log = std::fs::read_to_string(dir.join("events.log")).unwrap_or_default();
    assert!(log.contains("session_start"), "events.log: {log}");
}

#[test]
fn gui_session_half_given_session_is_a_clear_error() {
    let out = Command::new(BIN)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["run", "--participant", "T1", "--exit-after", "1"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("--protocol and --participant"), "{stderr}");
}

//! Helpers shared by the tests that open the real window (gui_window, gui_session,
//! replay_watch): the display check that CI turns into a failure, one window at a time, running
//! the binary with a retry when the X server refuses the connection, and the screenshot checks.

#![allow(dead_code)]

use influence_sim::render::gpu::display_required;
use influence_sim::render::palette;
use std::process::{Command, Output};
use std::sync::{Mutex, MutexGuard};

pub const BIN: &str = env!("CARGO_BIN_EXE_influence-sim");

/// Whether there is a display to open a window on. Without one the test skips, unless
/// INFLUENCE_SIM_REQUIRE_DISPLAY=1 (CI, under xvfb-run), where it fails.
pub fn have_display(test: &str) -> bool {
    let ok = std::env::var_os("DISPLAY").is_some() || std::env::var_os("WAYLAND_DISPLAY").is_some();
    if !ok {
        assert!(
            !display_required(),
            "{test}: INFLUENCE_SIM_REQUIRE_DISPLAY=1 but there is no DISPLAY/WAYLAND_DISPLAY"
        );
        eprintln!(
            "skipping {test}: no display (set INFLUENCE_SIM_REQUIRE_DISPLAY=1 to fail instead)"
        );
    }
    ok
}

/// Two windows on one Xvfb screen overlap: synthetic keys go to whichever has the focus and a
/// screenshot can come out blank. Tests that care hold this while their window is open.
static ONE_WINDOW: Mutex<()> = Mutex::new(());

pub fn one_window() -> MutexGuard<'static, ()> {
    ONE_WINDOW.lock().unwrap_or_else(|e| e.into_inner())
}

/// What the program prints when the X server refuses its connection.
pub const X_REFUSED: &str = "Failed to open connection";

/// Runs a window command to its end. Under CI's Xvfb the X server once refused a window's
/// connection while every other window of the run opened: Xvfb resets when its last client
/// leaves and drops whoever connects meanwhile (CI now starts it with `-noreset`). That is the
/// X server, not the program, so the command gets two more tries on exactly that error. Any
/// other failure is returned at once for the test to report.
pub fn run_window(cmd: &mut Command) -> Output {
    let mut out = cmd.output().expect("run the binary");
    for _ in 0..2 {
        let refused = String::from_utf8_lossy(&out.stderr).contains(X_REFUSED);
        if out.status.success() || !refused {
            break;
        }
        eprintln!("X server refused the connection; trying again");
        std::thread::sleep(std::time::Duration::from_secs(1));
        out = cmd.output().expect("run the binary");
    }
    out
}

/// Asserts that the command exited 0, showing its stderr otherwise.
pub fn assert_success(out: &Output, what: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "{what}: exit {:?}\n{stderr}",
        out.status
    );
}

/// Loads a window screenshot and checks it is the window's size and not blank (more than
/// `min_colours` distinct colours).
pub fn screenshot(png: &std::path::Path, min_colours: usize, what: &str) -> image::RgbaImage {
    let img = image::open(png).expect("screenshot PNG").to_rgba8();
    assert_eq!((img.width(), img.height()), (1280, 720), "{what}");
    let mut colours: Vec<[u8; 3]> = img.pixels().map(|p| [p[0], p[1], p[2]]).collect();
    colours.sort_unstable();
    colours.dedup();
    assert!(
        colours.len() > min_colours,
        "{what}: blank screenshot ({} colours)",
        colours.len()
    );
    img
}

/// Pixels within `tol` (per channel, 0-255) of the palette colour `c`.
pub fn count_close(img: &image::RgbaImage, c: palette::Rgba, tol: i32) -> usize {
    count_close_right_of(img, rgb(c), tol, 0)
}

/// Pixels at x >= `x0` within `tol` of colour `c` on every channel.
pub fn count_close_right_of(img: &image::RgbaImage, c: [u8; 3], tol: i32, x0: u32) -> usize {
    img.enumerate_pixels()
        .filter(|(x, _, p)| *x >= x0 && (0..3).all(|i| (p[i] as i32 - c[i] as i32).abs() <= tol))
        .count()
}

pub fn rgb(c: palette::Rgba) -> [u8; 3] {
    [0, 1, 2].map(|i| (c[i] * 255.0).round() as u8)
}

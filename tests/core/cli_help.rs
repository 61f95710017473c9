//! `influence-sim --help` lists every subcommand, and each one has its own help.

use std::process::Command;

const SUBCOMMANDS: &[&str] = &[
    "run",
    "headless",
    "simulate",
    "replay",
    "analyze",
    "solve",
    "calibrate",
    "check",
    "repair",
];

fn help(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_influence-sim"))
        .args(args)
        .output()
        .expect("the binary runs");
    assert!(
        out.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn help_lists_every_subcommand() {
    let text = help(&["--help"]);
    for sub in SUBCOMMANDS {
        assert!(
            text.lines().any(|l| l.trim_start().starts_with(sub)),
            "--help does not list {sub}:\n{text}"
        );
    }
}

#[test]
fn every_subcommand_has_help() {
    for sub in SUBCOMMANDS {
        assert!(
            help(&[sub, "--help"]).contains("Usage: influence-sim"),
            "{sub} --help"
        );
    }
}

#[test]
fn a_bad_argument_is_a_clear_error() {
    let out = Command::new(env!("CARGO_BIN_EXE_influence-sim"))
        .args(["solve", "chess"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("invalid value 'chess'"));
}

/// `calibrate` without a display says what to do instead, in its own words.
#[cfg(feature = "gui")]
#[test]
fn calibrate_without_a_display_says_where_to_run_it() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_influence-sim"))
        .arg("calibrate")
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("calibrate needs a display"), "{err}");
    assert!(
        !err.contains("headless"),
        "calibrate has no headless mode: {err}"
    );
}

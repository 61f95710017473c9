//! Who may read a study's files (crate::study::access): under umask 022, a fresh session, a
//! resumed one, a repaired one and analyze's output are the account's only (folders 0700, files
//! 0600), and a protocol with `[session] permissions = "group"` gives its group read access
//! (0750 / 0640), whatever the umask.

#![cfg(unix)]

use influence_sim::study::headless::drive_while;
use influence_sim::study::participant::SimulatedParticipant;
use influence_sim::study::robot::SyncFactory;
use influence_sim::study::session::{NewSession, Session};
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_influence-sim");

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Runs the binary with `args` under `umask`; asserts it succeeded.
fn run(umask: &str, args: &[&str]) {
    let line = format!("umask {umask} && exec \"$0\" \"$@\"");
    let out = Command::new("sh")
        .arg("-c")
        .arg(line)
        .arg(BIN)
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Every folder and file under `dir` (itself included) whose mode is not `dirs` / `files`.
fn wrong_modes(dir: &Path, dirs: u32, files: u32) -> Vec<String> {
    let mut out = Vec::new();
    let mode = std::fs::metadata(dir).unwrap().permissions().mode() & 0o777;
    if mode != dirs {
        out.push(format!("{} {mode:o}", dir.display()));
    }
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(wrong_modes(&p, dirs, files));
        } else {
            let mode = e.metadata().unwrap().permissions().mode() & 0o777;
            if mode != files {
                out.push(format!("{} {mode:o}", p.display()));
            }
        }
    }
    out
}

fn session_dirs(study: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for p in std::fs::read_dir(study).unwrap().flatten() {
        if p.path().is_dir() && !p.file_name().to_string_lossy().starts_with('.') {
            out.extend(
                std::fs::read_dir(p.path())
                    .unwrap()
                    .flatten()
                    .map(|e| e.path()),
            );
        }
    }
    out
}

#[test]
fn sessions_resumes_repairs_and_analyses_are_the_accounts_only() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("data");
    let small = root().join("tests/fixtures/protocols/small.toml");
    let small = small.to_str().unwrap();
    let out_s = out.to_str().unwrap();
    // A fresh session, whole.
    run(
        "022",
        &[
            "headless",
            "--protocol",
            small,
            "--participant",
            "P01",
            "--human",
            "lane_keeper",
            "--out",
            out_s,
        ],
    );
    // A session cut off after its first trial (in this process), then resumed by the binary.
    let human = SimulatedParticipant::load("lane_keeper").unwrap();
    let cfg = NewSession {
        out_root: out.clone(),
        protocol_path: small.into(),
        participant: "P02".into(),
        simulated_human: Some(human.name.clone()),
        ..Default::default()
    };
    let mut s = Session::open(&cfg, Box::new(SyncFactory)).unwrap();
    let mut ticks = 0;
    drive_while(&mut s, &human, &mut |_| {
        ticks += 1;
        ticks < 300
    })
    .unwrap();
    drop(s);
    run(
        "022",
        &[
            "headless",
            "--protocol",
            small,
            "--participant",
            "P02",
            "--human",
            "lane_keeper",
            "--out",
            out_s,
        ],
    );
    let study = out.join("small");
    let sessions = session_dirs(&study);
    assert_eq!(sessions.len(), 2);
    // A lost manifest rebuilt by repair.
    let manifest = sessions[0].join("manifest.json");
    std::fs::remove_file(&manifest).unwrap();
    let dir = sessions[0].to_str().unwrap();
    run("022", &["repair", dir, "--protocol", small]);
    assert!(manifest.exists());
    // analyze's output.
    let analysis = tmp.path().join("analysis");
    run(
        "022",
        &[
            "analyze",
            study.to_str().unwrap(),
            "--out",
            analysis.to_str().unwrap(),
        ],
    );
    for d in [&out, &analysis] {
        let wrong = wrong_modes(d, 0o700, 0o600);
        assert!(wrong.is_empty(), "not the account's only: {wrong:#?}");
    }
}

#[test]
fn a_group_protocol_lets_the_group_read_whatever_the_umask() {
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("tests/fixtures/protocols/small.toml")).unwrap();
    assert_eq!(text.matches("[session]\n").count(), 1);
    let text = text.replace("[session]\n", "[session]\npermissions = \"group\"\n");
    let protocol = tmp.path().join("group.toml");
    std::fs::write(&protocol, text).unwrap();
    let out = tmp.path().join("data");
    let p = protocol.to_str().unwrap();
    run(
        "077",
        &[
            "headless",
            "--protocol",
            p,
            "--participant",
            "P01",
            "--human",
            "lane_keeper",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    let study = out.join("small");
    let wrong = wrong_modes(&study, 0o750, 0o640);
    assert!(wrong.is_empty(), "not group-readable: {wrong:#?}");
    let manifest = std::fs::read_to_string(session_dirs(&study)[0].join("manifest.json")).unwrap();
    assert!(manifest.contains("\"permissions\": \"group\""));
}

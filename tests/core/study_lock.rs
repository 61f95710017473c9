//! One process per participant, for real: two `influence-sim headless` processes on one
//! participant. While the first holds the session (it is stopped with SIGSTOP, so the overlap
//! does not depend on timing), the second exits 1 naming the first's pid and writes nothing; a
//! SIGKILL releases the lock; a resume is locked the same way; and in the end every trial is
//! logged exactly once and the session replays.

use influence_sim::replay::replay_session;
use influence_sim::study::lock::lock_path;
use influence_sim::study::log::{self, Status};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn headless(out: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_influence-sim"));
    c.arg("headless")
        .arg("--protocol")
        .arg(root().join("tests/fixtures/protocols/small.toml"))
        .args(["--participant", "P07", "--human"])
        .arg(root().join("tests/fixtures/humans/lane_keeper.toml"))
        .arg("--out")
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    c
}

fn signal(child: &Child, sig: i32) {
    // SAFETY: kill(2) on our own child's pid, which has not been reaped yet.
    let rc = unsafe { libc::kill(child.id() as i32, sig) };
    assert_eq!(rc, 0, "kill({sig}) failed");
}

fn trial_rows(out: &Path) -> usize {
    let base = out.join("small/P07");
    std::fs::read_dir(&base).map_or(0, |rd| {
        rd.flatten()
            .map(|e| e.path())
            .filter(|p| p.is_dir())
            .map(|p| log::read_trials(&p).map_or(0, |r| r.len()))
            .sum()
    })
}

/// Spawns a run and stops it (SIGSTOP) once it holds the lock and has logged at least
/// `min_rows` rows. None if it finished first.
fn spawn_stopped(out: &Path, min_rows: usize) -> Option<Child> {
    let lock = lock_path(&out.join("small/P07"));
    let mut child = headless(out).spawn().unwrap();
    let pid_line = format!("pid {}", child.id());
    let t0 = Instant::now();
    loop {
        let holds = std::fs::read_to_string(&lock).is_ok_and(|t| t.trim() == pid_line);
        if holds && trial_rows(out) >= min_rows {
            signal(&child, libc::SIGSTOP);
            // It may have exited between the check and the signal.
            std::thread::sleep(Duration::from_millis(20));
            if child.try_wait().unwrap().is_some() {
                return None;
            }
            return Some(child);
        }
        if child.try_wait().unwrap().is_some() {
            return None;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "the run never got going"
        );
        std::thread::sleep(Duration::from_micros(200));
    }
}

/// The second run, while the first is stopped holding the lock: exit status 1, the first's
/// pid in the message, nothing written.
fn second_is_refused(out: &Path, holder: &Child) {
    let before = trial_rows(out);
    let second = headless(out).output().unwrap();
    let err = String::from_utf8_lossy(&second.stderr);
    assert_eq!(second.status.code(), Some(1), "{err}");
    assert!(err.contains(&format!("pid {}", holder.id())), "{err}");
    assert!(err.contains("fix:"), "{err}");
    assert_eq!(trial_rows(out), before, "the refused run wrote rows");
}

#[test]
fn a_second_process_on_the_same_participant_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path();
    // A start: the first process is stopped after its first rows.
    let mut first = None;
    for _ in 0..20 {
        if out.join("small").exists() {
            std::fs::remove_dir_all(out.join("small")).unwrap();
        }
        first = spawn_stopped(out, 2);
        if first.is_some() {
            break;
        }
    }
    let mut first = first.expect("the first run always finished before it could be stopped");
    second_is_refused(out, &first);
    // A SIGKILL while it holds the lock leaves nothing stuck.
    signal(&first, libc::SIGKILL);
    first.wait().unwrap();

    // Two resumes: the first resumes and is stopped; the second is refused.
    let rows_before = trial_rows(out);
    // (None: it finished before it could be stopped; the session is complete anyway.)
    if let Some(mut resumed) = spawn_stopped(out, rows_before + 1) {
        second_is_refused(out, &resumed);
        signal(&resumed, libc::SIGCONT);
        let st = resumed.wait().unwrap();
        assert!(st.success());
    }
    let dirs: Vec<PathBuf> = std::fs::read_dir(out.join("small/P07"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_dir())
        .collect();
    assert_eq!(dirs.len(), 1, "one session: {dirs:?}");
    let rows = log::read_trials(&dirs[0]).unwrap();
    let done: Vec<usize> = rows
        .iter()
        .filter(|r| r.status == Status::Completed)
        .map(|r| r.trial_overall)
        .collect();
    assert_eq!(done, (1..=20).collect::<Vec<_>>(), "every trial once");
    let report = replay_session(&dirs[0]).unwrap();
    assert!(report.ok, "{report:?}");
}

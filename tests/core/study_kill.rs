//! Kill safety, for real: a headless session in a child process is killed with SIGKILL at random
//! (seeded) moments, resumed each time, and in the end its files equal those of an uninterrupted
//! run with the same seed, with every trial exactly once.

use influence_sim::study::log::{self, Status};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn headless(out: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_influence-sim"));
    c.arg("headless")
        .arg("--protocol")
        .arg(root().join("tests/fixtures/protocols/small.toml"))
        .args(["--participant", "P07", "--seed", "5", "--human"])
        .arg(root().join("tests/fixtures/humans/lane_keeper.toml"))
        .arg("--out")
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    c
}

fn session_dir(out: &Path) -> PathBuf {
    let base = out.join("small/P07");
    let dirs: Vec<PathBuf> = std::fs::read_dir(&base)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.join(log::MANIFEST).exists())
        .collect();
    assert_eq!(dirs.len(), 1, "exactly one session: {dirs:?}");
    dirs[0].clone()
}

/// A CSV without its `session` column (the session's start time, the only wall-clock value)
/// and, in trials.csv, without the rows of attempts a kill cut off (status interrupted) and the
/// `attempt` column (which counts them).
fn without_session(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let mut cols: Vec<usize> = ["session", "attempt"]
        .iter()
        .filter_map(|c| header.iter().position(|h| h == c))
        .collect();
    cols.sort_unstable_by(|a, b| b.cmp(a));
    let status = header.iter().position(|h| *h == "status");
    text.lines()
        .filter(|l| status.is_none_or(|c| l.split(',').nth(c) != Some("interrupted")))
        .map(|l| {
            let mut f: Vec<&str> = l.split(',').collect();
            for &c in &cols {
                f.remove(c);
            }
            f.join(",")
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// How far the session under `out` has got: tick files written and bytes of trials.csv, in
/// folders that are sessions (the manifest lands last when a session is created).
fn progress(out: &Path) -> (usize, u64) {
    let Ok(rd) = std::fs::read_dir(out.join("small/P07")) else {
        return (0, 0);
    };
    let mut p = (0, 0);
    for dir in rd.flatten().map(|e| e.path()) {
        if !dir.join(log::MANIFEST).exists() {
            continue;
        }
        p.0 += std::fs::read_dir(dir.join("ticks")).map_or(0, |d| d.count());
        p.1 += std::fs::metadata(dir.join(log::TRIALS)).map_or(0, |m| m.len());
    }
    p
}

fn is_complete(out: &Path) -> bool {
    let Ok(rd) = std::fs::read_dir(out.join("small/P07")) else {
        return false;
    };
    rd.flatten().any(|e| {
        log::read_events(&e.path())
            .map(|ev| ev.iter().any(|x| x.kind == "session_complete"))
            .unwrap_or(false)
    })
}

#[test]
fn sigkill_at_random_moments_loses_and_duplicates_nothing() {
    let reference = tempfile::tempdir().unwrap();
    let t0 = Instant::now();
    let mut child = headless(reference.path()).spawn().unwrap();
    // When the session folder appears: process start and set-up, before any trial is written.
    let mut startup = None;
    let status = loop {
        if startup.is_none() && reference.path().join("small/P07").exists() {
            startup = Some(t0.elapsed());
        }
        if let Some(st) = child.try_wait().unwrap() {
            break st;
        }
        std::thread::sleep(Duration::from_micros(100));
    };
    assert!(status.success(), "the uninterrupted run failed");
    let full = t0.elapsed();
    assert!(startup.is_some(), "the session folder never appeared");

    let killed = tempfile::tempdir().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let (mut kills, mut runs) = (0, 0);
    // Each run is killed a random 0-800 us after the session folder next shows progress (a new
    // tick file, or trials.csv growing), so that the kills land while it writes, whatever the
    // speed of the machine: timing kills from a reference run's duration missed on a machine
    // where a warm run is faster than the first one.
    loop {
        runs += 1;
        assert!(runs < 2_000, "the session never finished ({kills} kills)");
        let before = progress(killed.path());
        let mut child = headless(killed.path()).spawn().unwrap();
        let after_progress = Duration::from_micros(rng.random_range(0..800));
        let mut seen: Option<Instant> = None;
        let status = loop {
            if let Some(st) = child.try_wait().unwrap() {
                break Some(st);
            }
            if seen.is_none() && progress(killed.path()) != before {
                seen = Some(Instant::now());
            }
            if kills < 25 && seen.is_some_and(|t| t.elapsed() >= after_progress) {
                break None;
            }
            std::thread::sleep(Duration::from_micros(50));
        };
        match status {
            None => {
                child.kill().unwrap(); // SIGKILL on Unix
                child.wait().unwrap();
                kills += 1;
                // Killed after the session completed but before the process exited: the session
                // is finished (a further run would rightly start a new one).
                if is_complete(killed.path()) {
                    if kills >= 20 {
                        break;
                    }
                    std::fs::remove_dir_all(killed.path().join("small")).unwrap();
                    kills = 0;
                }
            }
            Some(st) => {
                let mut err = String::new();
                std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err).unwrap();
                assert!(st.success(), "a resumed run failed: {err}");
                if kills >= 20 {
                    break;
                }
                // Finished before enough kills: start over in a fresh folder, so that all the
                // kills counted hit one session.
                std::fs::remove_dir_all(killed.path().join("small")).unwrap();
                kills = 0;
            }
        }
    }
    assert!(kills >= 20, "only {kills} kills");

    let a = session_dir(reference.path());
    let b = session_dir(killed.path());
    let all_rows = log::read_trials(&b).expect("trials.csv parses completely");
    let interrupted = all_rows
        .iter()
        .filter(|r| r.status == Status::Interrupted)
        .count();
    let rows: Vec<_> = all_rows
        .into_iter()
        .filter(|r| r.status != Status::Interrupted)
        .collect();
    assert_eq!(
        rows.iter().map(|r| r.trial_overall).collect::<Vec<_>>(),
        (1..=20).collect::<Vec<_>>(),
        "every trial exactly once, in order"
    );
    assert!(rows.iter().all(|r| r.status == Status::Completed));
    assert_eq!(
        without_session(&a.join(log::TRIALS)),
        without_session(&b.join(log::TRIALS)),
        "trials.csv differs from the uninterrupted run"
    );
    assert_eq!(
        without_session(&a.join(log::SURVEYS)),
        without_session(&b.join(log::SURVEYS)),
        "surveys.csv differs from the uninterrupted run"
    );
    for r in &rows {
        assert_eq!(
            std::fs::read(a.join(&r.tick_file)).unwrap(),
            std::fs::read(b.join(&r.tick_file)).unwrap(),
            "{} differs",
            r.tick_file
        );
    }
    let resumes = log::read_events(&b)
        .unwrap()
        .iter()
        .filter(|e| e.kind == "resume")
        .count();
    eprintln!(
        "{kills} kills in {runs} runs, {resumes} resumes, {interrupted} interrupted attempts \
         logged; uninterrupted run {full:?}"
    );
    assert!(resumes >= 1);
    // Attempts cut off are numbered in order before the completed one, and the whole session
    // (its order against the plan, every tick) replays.
    let report = influence_sim::replay::replay_session(&b).unwrap();
    assert!(report.ok, "{report:?}");
    assert_eq!(report.interrupted_trials, interrupted);
}

//! One process per participant: an OS file lock on `<out>/<study>/.locks/<participant>.lock`,
//! held while a session of that participant is started, resumed, run or repaired. (Beside the
//! participants' folders rather than in one, so that a participant's folder holds only sessions.)
//!
//! The lock is the operating system's (`flock` on Unix, through [`std::fs::File::try_lock`]), so
//! it is released when the process exits in any way, a SIGKILL included: a crash never leaves a
//! participant locked out. The file itself stays; it only says which process held it last.
//!
//! Like POSIX record locks, the lock belongs to the process: within one process, a second
//! [`ParticipantLock::acquire`] of a folder already locked shares the lock (a window that resumes
//! the session it has just stopped, or its tests), and the OS lock is released when the last one
//! is dropped. Another process is always refused.

use std::collections::HashMap;
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, Weak};

/// The locks this process holds, by canonical participant folder.
static HELD: Mutex<Option<HashMap<PathBuf, Weak<File>>>> = Mutex::new(None);

/// The folder of the lock files, inside a study's folder.
pub const LOCK_DIR: &str = ".locks";

/// The lock file of a participant's folder (`<out>/<study>/<participant>`).
pub fn lock_path(participant_dir: &Path) -> PathBuf {
    let name = participant_dir.file_name().map_or_else(
        || "participant".into(),
        |n| n.to_string_lossy().into_owned(),
    );
    let study_dir = participant_dir
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    study_dir.join(LOCK_DIR).join(format!("{name}.lock"))
}

/// Held for as long as the value lives (dropping it, or the process ending, releases it).
#[derive(Debug)]
pub struct ParticipantLock {
    path: PathBuf,
    _file: Arc<File>,
}

impl ParticipantLock {
    /// Locks the participant folder `participant_dir` (`<out>/<study>/<participant>`), creating
    /// it if needed. Fails at once, naming the process that holds it, if another one does.
    pub fn acquire(participant_dir: &Path) -> anyhow::Result<ParticipantLock> {
        std::fs::create_dir_all(participant_dir).map_err(|e| {
            anyhow::anyhow!(
                "cannot create {}: {e}\n  fix: check that the data folder is writable",
                participant_dir.display()
            )
        })?;
        let key = participant_dir
            .canonicalize()
            .unwrap_or_else(|_| participant_dir.to_path_buf());
        let path = lock_path(participant_dir);
        if let Some(d) = path.parent() {
            std::fs::create_dir_all(d).map_err(|e| {
                anyhow::anyhow!(
                    "cannot create {}: {e}\n  fix: check that the data folder is writable",
                    d.display()
                )
            })?;
        }
        let mut held = HELD.lock().unwrap_or_else(|e| e.into_inner());
        let held = held.get_or_insert_with(HashMap::new);
        held.retain(|_, w| w.strong_count() > 0);
        if let Some(file) = held.get(&key).and_then(Weak::upgrade) {
            return Ok(ParticipantLock { path, _file: file });
        }
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(|e| {
                anyhow::anyhow!(
                    "cannot open the session lock {}: {e}\n  fix: check that the data folder is \
                     writable",
                    path.display()
                )
            })?;
        // The lock file holds the host and process: no more readable than its folder.
        let access = crate::study::access::Access::of_dir(path.parent().unwrap_or(Path::new(".")));
        let _ = access.set_file(&path);
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let mut holder = String::new();
                let _ = file.read_to_string(&mut holder);
                let holder = holder.trim();
                let who = if holder.is_empty() {
                    "another influence-sim process".to_string()
                } else {
                    format!("another influence-sim process ({holder})")
                };
                anyhow::bail!(
                    "{who} is running a session of this participant in {}\n  fix: wait until it \
                     has finished (or stop it), then run this again; the lock ({}) is released \
                     as soon as that process exits, even if it crashes",
                    participant_dir.display(),
                    path.display()
                );
            }
            Err(std::fs::TryLockError::Error(e)) => anyhow::bail!(
                "cannot lock {}: {e}\n  fix: keep the data folder on a local disk that supports \
                 file locks",
                path.display()
            ),
        }
        // Who holds it, for the message the next process gives. Best effort: the lock itself is
        // what counts.
        let _ = file.set_len(0);
        let _ = file.seek(SeekFrom::Start(0));
        let _ = writeln!(file, "pid {}", std::process::id());
        let _ = file.sync_data();
        let file = Arc::new(file);
        held.insert(key, Arc::downgrade(&file));
        Ok(ParticipantLock { path, _file: file })
    }

    /// The lock of the participant folder a session folder belongs to.
    pub fn for_session_dir(session_dir: &Path) -> anyhow::Result<ParticipantLock> {
        let parent = session_dir
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        Self::acquire(parent)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

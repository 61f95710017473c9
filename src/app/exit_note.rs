//! What the operator reads when the window dies with its display. When the X server goes (it is
//! killed, the remote desktop drops), Xlib ends the process itself with exit(1) from inside the
//! event loop, after one line of its own ("X connection to :0 broken"); no Rust code after that
//! runs, and the operator is not told that the session is safe. An atexit hook prints where the
//! session is and how to resume it. Every write of a session is durable the moment it is made,
//! so the session stands as after a kill: the trial in progress is run again on resume.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

/// The unfinished session the window runs, if any.
static SESSION: Mutex<Option<PathBuf>> = Mutex::new(None);
/// The program left the window on purpose (or the session is over): nothing to say.
static DISARMED: AtomicBool = AtomicBool::new(false);

/// The window runs the session in `dir` (None: no unfinished session now, e.g. at its end).
pub fn watch(dir: Option<&Path>) {
    static HOOKED: std::sync::Once = std::sync::Once::new();
    HOOKED.call_once(hook);
    if let Ok(mut s) = SESSION.try_lock()
        && s.as_deref() != dir
    {
        *s = dir.map(Path::to_path_buf);
    }
}

/// The window closed the normal way: an exit from here on is the program's own.
pub fn disarm() {
    DISARMED.store(true, Ordering::SeqCst);
}

/// Runs the window `f`. When the display goes, winit may panic rather than return (it unwraps
/// the X connection's error inside the event loop): that panic is caught, its backtrace kept off
/// the operator's screen, and the note returned as the error. Any other panic goes on.
pub fn catch_display_loss<T>(f: impl FnOnce() -> anyhow::Result<T>) -> anyhow::Result<T> {
    static LOST: AtomicBool = AtomicBool::new(false);
    let previous = std::sync::Arc::new(std::panic::take_hook());
    let chained = previous.clone();
    std::panic::set_hook(Box::new(move |info| {
        let text = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if is_display_loss(text) {
            LOST.store(true, Ordering::SeqCst);
        } else {
            chained(info);
        }
    }));
    let ran = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    let _ = std::panic::take_hook();
    match ran {
        Ok(r) => r,
        Err(_) if LOST.load(Ordering::SeqCst) => {
            let n = note().unwrap_or_else(|| {
                "the window lost its display (the X server closed the connection)".into()
            });
            disarm();
            Err(anyhow::anyhow!("{}", n.trim_start_matches("error: ")))
        }
        Err(payload) => std::panic::resume_unwind(payload),
    }
}

/// A panic of the windowing stack over a lost X connection (winit's and x11rb's wording).
fn is_display_loss(panic: &str) -> bool {
    [
        "Connection(IoError",
        "X11 server closed the connection",
        "ConnectionError",
    ]
    .iter()
    .any(|m| panic.contains(m))
}

/// The note, or None when there is nothing to say.
fn note() -> Option<String> {
    if DISARMED.load(Ordering::SeqCst) {
        return None;
    }
    let dir = SESSION.try_lock().ok()?.clone()?;
    Some(format!(
        "error: the window lost its display (the X server closed the connection). The session \
         is saved as it stood in {}; the trial in progress, if any, was not recorded and runs \
         again.\n  fix: start the same participant again (`run --protocol F --participant ID`, \
         or the launcher) to resume it",
        dir.display()
    ))
}

#[cfg(unix)]
fn hook() {
    extern "C" fn at_exit() {
        if let Some(n) = note() {
            eprintln!("{n}");
        }
    }
    // SAFETY: registers a plain function with no captured state; it only reads two statics.
    unsafe {
        libc::atexit(at_exit);
    }
}

#[cfg(not(unix))]
fn hook() {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_note_names_the_session_until_disarmed() {
        assert_eq!(note(), None, "no session yet");
        watch(Some(Path::new("/data/s/P01/20261225T101500Z")));
        let n = note().expect("a note");
        assert!(
            n.contains("/data/s/P01/20261225T101500Z") && n.contains("resume"),
            "{n}"
        );
        watch(None);
        assert_eq!(note(), None, "the session is over");
        watch(Some(Path::new("/d")));
        disarm();
        assert_eq!(note(), None);
    }

    #[test]
    fn a_lost_connection_is_told_from_other_panics() {
        let winit = "called `Result::unwrap()` on an `Err` value: Connection(IoError(Custom { \
                     kind: Other, error: UnknownError }))";
        assert!(is_display_loss(winit));
        assert!(!is_display_loss(
            "index out of bounds: the len is 3 but the index is 7"
        ));
    }
}

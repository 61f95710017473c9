//! What a replay found: the counts, and the first value that differed from the log.

use super::fields::Value;
use serde::Serialize;
use std::fmt;
use std::path::PathBuf;

/// The first logged value the re-simulation did not reproduce.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Mismatch {
    /// `trial_overall` of the trials.csv row (1-based), and its attempt.
    pub trial: usize,
    pub attempt: u32,
    /// The tick file, relative to the session folder.
    pub tick_file: String,
    /// The tick (row of the tick file); `None` for a trials.csv measure.
    pub tick: Option<u32>,
    /// Column name in the tick file, or in trials.csv when `tick` is `None`.
    pub field: String,
    pub logged: String,
    pub replayed: String,
    /// The floats' bits in hex (`None` for counts and flags).
    pub logged_bits: Option<String>,
    pub replayed_bits: Option<String>,
    /// Why the replayed value is what it is, when the column alone does not say.
    pub note: Option<String>,
}

impl Mismatch {
    pub fn new(
        row: &crate::study::log::TrialRow,
        tick: Option<u32>,
        field: &str,
        logged: Value,
        replayed: Value,
    ) -> Self {
        Mismatch {
            trial: row.trial_overall,
            attempt: row.attempt,
            tick_file: row.tick_file.clone(),
            tick,
            field: field.to_string(),
            logged: logged.to_string(),
            replayed: replayed.to_string(),
            logged_bits: logged.bits(),
            replayed_bits: replayed.bits(),
            note: None,
        }
    }

    pub fn with_note(mut self, note: impl Into<String>) -> Self {
        self.note = Some(note.into());
        self
    }
}

impl fmt::Display for Mismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "trial {} (attempt {}, {})",
            self.trial, self.attempt, self.tick_file
        )?;
        match self.tick {
            Some(t) => write!(f, ", tick {t}, column {}", self.field)?,
            None => write!(f, ", trials.csv column {}", self.field)?,
        }
        write!(f, ": logged {}", self.logged)?;
        if let Some(b) = &self.logged_bits {
            write!(f, " ({b})")?;
        }
        write!(f, ", replayed {}", self.replayed)?;
        if let Some(b) = &self.replayed_bits {
            write!(f, " ({b})")?;
        }
        if let Some(n) = &self.note {
            write!(f, " - {n}")?;
        }
        Ok(())
    }
}

/// The machine-readable summary `influence-sim replay` prints.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    pub session_dir: PathBuf,
    /// True when every checked value matched.
    pub ok: bool,
    /// trials.csv rows checked (completed and aborted), and of those the aborted ones.
    pub trials_checked: usize,
    pub aborted_trials_checked: usize,
    /// Rows of trials cut off by a crash (status interrupted): they have no ticks to check.
    pub interrupted_trials: usize,
    /// The robot's controls (and the simulated human's, where its spec loads) were recomputed
    /// and compared, not only their effect: true for headless sessions (replay::controls).
    pub controls_recomputed: bool,
    /// Ticks re-simulated and compared (row 0 of each file, the start state, is not a tick).
    pub ticks_checked: u64,
    /// Files in ticks/ that no trials.csv row names (e.g. a trial killed between writing its
    /// ticks and its row); not verified, listed so that nothing is silently skipped.
    pub unreferenced_tick_files: Vec<String>,
    /// beliefs.csv rows checked against the rebuilt belief (none for a session recorded before
    /// the file existed, or whose planners keep no belief).
    pub belief_rows_checked: usize,
    /// beliefs.csv rows whose probabilities could not be rebuilt: a planner whose belief moves
    /// when it plans ([`crate::planners::Planner::belief_from_observations`]), in a session
    /// whose planning replay does not repeat (windowed, or `--physics-only`). Their names and
    /// number are checked.
    pub belief_rows_unverified: usize,
    /// beliefs.csv rows of an attempt that trials.csv has no completed or aborted row of (a trial
    /// killed between writing its belief and its row); not verified, counted.
    pub unreferenced_belief_rows: usize,
    /// The first value that differed, in trials.csv order; the replay stops there.
    pub first_mismatch: Option<Mismatch>,
    /// The session's hash chain (study::chain): every byte changed, added, removed or moved
    /// since the session wrote it, by file and row. Checked first, in window sessions too.
    pub chain: crate::study::chain::ChainReport,
}

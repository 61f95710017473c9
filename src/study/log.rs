//! The files a session writes (docs/protocols.md, "The files a session writes"), written so that nothing
//! finished is ever lost:
//!
//! - `manifest.json` first, before any trial (written to a temporary file, fsynced, renamed);
//! - `trials.csv`, one row appended and fsynced the moment a trial ends;
//! - `ticks/<trial>.csv`, every tick of a trial, written (atomically) just before its row;
//! - `surveys.csv`, one row per answered item, a screen's rows in one append;
//! - `beliefs.csv`, the robot's belief at the end of each trial attempt, one append just before
//!   the attempt's trials.csv row;
//! - `practice.csv`, one row appended the moment a practice drive ends (the file, with its
//!   header, from the first one: a protocol without practice has none);
//! - `events.log`, tab-separated: wall clock, session clock, kind, detail.
//!
//! Each append opens the file, writes one buffer and syncs it, so a kill loses at most the trial
//! in progress. Floats are written in Rust's shortest round-trip form (ryu), so every value parses
//! back to the same bits and a trial can be re-simulated exactly from its tick file.

use super::protocol::{Block, Study};
use crate::influence::history::InteractionEvents;
pub use crate::trial::TickRow;
use serde::{Deserialize, Serialize};
use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

pub use super::files::{BELIEFS, EVENTS, MANIFEST, PRACTICE, SURVEYS, TICKS, TRIALS};

/// A write that failed: which file, and what to do. The session stops on it and keeps
/// everything written before.
#[derive(Debug, thiserror::Error)]
#[error(
    "could not write {}: {io}. The session has stopped; everything written before is kept \
     in {}. Free disk space or fix permissions, then start again with the same participant to \
     resume.",
    path.display(), dir.display()
)]
pub struct LogError {
    pub path: PathBuf,
    pub dir: PathBuf,
    /// The cause, in the message itself (not also as the error's source, which `{:#}` would
    /// print a second time).
    pub io: std::io::Error,
}

/// manifest.json: what the session is, written before its first trial.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub format: u32,
    pub program: String,
    pub program_version: String,
    pub study: String,
    pub protocol_path: String,
    /// The protocol exactly as read, and its sha256: the session's one source of truth.
    pub protocol_text: String,
    pub protocol_sha256: String,
    pub participant: String,
    pub participant_number: Option<u64>,
    /// The session's name: its start time (UTC), also its folder name.
    pub session: String,
    pub created_at: String,
    /// The study seed in force (protocol's, or --seed).
    pub seed: u64,
    /// The Latin-square row used, when the order came from one.
    pub latin_square_row: Option<u64>,
    /// Each square's own row (from 0), for a crossed design (`[counterbalance] crossed`), where
    /// `latin_square_row` (the participant number or free slot) picks two: absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub square_rows: Option<SquareRows>,
    /// Condition names in the order this participant meets them.
    pub condition_order: Vec<String>,
    /// For each condition in `condition_order`, its block names in order.
    pub block_order: Vec<Vec<String>>,
    /// `--planner`, if every block's planner was replaced.
    pub planner_override: Option<String>,
    /// The simulated participant of a headless session, if any.
    pub simulated_human: Option<String>,
    /// The validated study (every block's scene, dt, steps, reward weights, planner), so that
    /// `replay` can rebuild each trial's World without re-reading the protocol.
    pub resolved: Study,
}

/// The rows of a crossed design's two squares that a participant's order came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SquareRows {
    /// Row of the condition order's square.
    pub conditions: u64,
    /// Row of the block squares (each block square takes it modulo its own rows).
    pub blocks: u64,
}

impl Manifest {
    pub fn block(&self, name: &str) -> Option<&Block> {
        let s = &self.resolved;
        s.practice
            .iter()
            .chain(s.conditions.iter().flat_map(|c| &c.blocks))
            .find(|b| b.name == name)
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    #[default]
    Completed,
    Aborted,
    /// Cut off by a crash (or kill, or power cut): the participant drove part of it, but its
    /// ticks were lost with the process. Logged on resume, from events.log's `trial_start`.
    Interrupted,
}

/// One row of trials.csv. No wall-clock column: a resumed session writes the same bytes as an
/// uninterrupted one. The default is an empty row (zero measures, status completed): a start for
/// building one field by field.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TrialRow {
    pub participant: String,
    pub session: String,
    pub block: String,
    pub condition: String,
    pub environment: String,
    /// 1-based within the block, and over all recorded trials of the session.
    pub trial_in_block: usize,
    pub trial_overall: usize,
    pub seed: u64,
    pub status: Status,
    pub ticks: u32,
    pub lane_progress: f64,
    pub collisions: u32,
    pub robot_reward: f64,
    pub human_score: f64,
    pub min_distance: f64,
    pub off_road_ticks: u32,
    pub planner_overruns: u32,
    /// The robot got in front of the human (InteractionEvents::robot_first).
    pub robot_first: bool,
    /// The robot was ahead of the human along its route when the trial ended
    /// (InteractionEvents::robot_ahead_at_end, what simulation 1's driver counts as a merge).
    /// Always written; `None` only when read from a session of a version before the column.
    #[serde(default)]
    pub robot_ahead_at_end: Option<bool>,
    pub planner: String,
    /// 1-based positions of the condition in the session and of the block in its condition.
    pub condition_position: usize,
    pub block_position: usize,
    /// 1 for the first attempt; a redo after an abort is attempt 2, ...
    pub attempt: u32,
    /// Why an aborted trial stopped: redo, skip or quit ("" when completed).
    pub abort_reason: String,
    pub dt: f64,
    pub steps: u32,
    /// Relative to the session folder.
    pub tick_file: String,
    /// Why a completed trial ended: `time` (its steps ran out), `left_map` (the human's car left
    /// the map) or `route_done` (it drove its whole route); "" for an aborted trial, and when
    /// read from a session of a version before the column.
    #[serde(default)]
    pub end_reason: String,
    /// A watch-and-choose trial's choice: the option's id ("" when the trial ended before
    /// one). These three columns are written only by a protocol with such trials
    /// ([`Study::has_choices`]), after `end_reason`, so that every other protocol's trials.csv
    /// keeps its columns ([`trial_csv`]).
    #[serde(skip_serializing, default)]
    pub choice: String,
    /// The chosen option's manoeuvre was a pass (the paper's online dependent variable: the
    /// participant chose not to yield); empty without a choice.
    #[serde(skip_serializing, default)]
    pub chose_pass: Option<bool>,
    /// Seconds from the question's appearing to the choice.
    #[serde(skip_serializing, default)]
    pub choice_time_s: Option<f64>,
}

/// The columns a watch-and-choose protocol's trials.csv has after [`TrialRow`]'s others.
pub const CHOICE_COLUMNS: [&str; 3] = ["choice", "chose_pass", "choice_time_s"];

/// trials.csv bytes of `rows` (with the header line first when `header`), with the choice
/// columns when `choices`. Without them the bytes are those of a version before the columns.
pub fn trial_csv(rows: &[TrialRow], header: bool, choices: bool) -> csv::Result<Vec<u8>> {
    let line = |bytes: Vec<u8>| -> Vec<u8> {
        match choices {
            true => bytes.strip_suffix(b"\n").unwrap_or(&bytes).to_vec(),
            false => bytes,
        }
    };
    let mut out = Vec::new();
    if header {
        out.extend(line(header_of(&TrialRow::default())));
        if choices {
            out.extend_from_slice(format!(",{}\n", CHOICE_COLUMNS.join(",")).as_bytes());
        }
    }
    for r in rows {
        out.extend(line(to_csv(std::slice::from_ref(r), false)?));
        if choices {
            out.push(b',');
            out.extend(to_csv(
                &[(&r.choice, r.chose_pass, r.choice_time_s)],
                false,
            )?);
        }
    }
    Ok(out)
}

impl TrialRow {
    /// The InteractionEvents a completed trial leaves in the history, from its row, so that a
    /// resumed session (which reads rows back) gets bit-identical history.
    pub fn events(&self) -> InteractionEvents {
        InteractionEvents {
            index: self.trial_in_block - 1,
            robot_first: self.robot_first,
            collision: self.collisions > 0,
            lane_progress: self.lane_progress,
            // A session of a version before the column never counted "ahead at the end".
            robot_ahead_at_end: self.robot_ahead_at_end.unwrap_or(false),
        }
    }
}

/// One row of surveys.csv.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SurveyRow {
    pub participant: String,
    pub session: String,
    /// The survey's name ("demographics" for the demographics form).
    pub block: String,
    pub condition: String,
    pub condition_position: usize,
    pub item: String,
    pub response: String,
    pub response_time_s: f64,
}

/// One row of practice.csv: a practice drive, so that a paper can report how long participants
/// practised and whether they reached the criterion.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PracticeRow {
    pub participant: String,
    pub session: String,
    pub block: String,
    pub environment: String,
    /// 1-based, within the block.
    pub drive: usize,
    /// `completed`, or `aborted` by the operator (the measures of the part driven).
    pub status: Status,
    /// For an aborted drive: `redo` (driven again as the same drive), `skip` (not driven again;
    /// it breaks a criterion's run) or `quit` (driven again on resume).
    pub abort_reason: String,
    pub seed: u64,
    pub ticks: u32,
    pub human_score: f64,
    pub lane_progress: f64,
    pub collisions: u32,
    pub off_road_ticks: u32,
    /// Session clock (s) at the drive's first tick and at its end.
    pub start_s: f64,
    pub end_s: f64,
    /// Whether the drive met the block's criterion (empty without one).
    pub criterion_met: Option<bool>,
    /// Drives in a row that met it, this one included (empty without a criterion).
    pub in_a_row: Option<usize>,
}

/// One row of beliefs.csv: the probability the robot's planner gave one value of one variable
/// about the human (the paper's z, the short-term strategy, or phi, the adaptation rule) at the
/// end of a trial attempt. Every value the planner holds is a row, so a trial's rows of one
/// variable sum to 1. Tidy: one row per (trial, attempt, variable, value).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BeliefRow {
    pub participant: String,
    pub session: String,
    pub trial_overall: usize,
    pub attempt: u32,
    pub planner: String,
    /// `z`, `phi`, or the planner's own name for what it tracks.
    pub variable: String,
    /// E.g. `leader` for z, `switch:1:3` for phi (empty when the planner names no value).
    pub value: String,
    pub probability: f64,
}

impl BeliefRow {
    /// The rows of one trial attempt's belief; a hypothesis `name=value` becomes variable
    /// `name` and value `value`.
    pub fn of(row: &TrialRow, belief: &[crate::planners::Hypothesis]) -> Vec<BeliefRow> {
        belief
            .iter()
            .map(|h| {
                let (variable, value) = h.name.split_once('=').unwrap_or((&h.name, ""));
                BeliefRow {
                    participant: row.participant.clone(),
                    session: row.session.clone(),
                    trial_overall: row.trial_overall,
                    attempt: row.attempt,
                    planner: row.planner.clone(),
                    variable: variable.into(),
                    value: value.into(),
                    probability: h.probability,
                }
            })
            .collect()
    }
}

fn to_csv<T: Serialize>(rows: &[T], header: bool) -> csv::Result<Vec<u8>> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(header)
        .from_writer(Vec::new());
    for r in rows {
        w.serialize(r)?;
    }
    w.into_inner().map_err(|e| e.into_error().into())
}

/// The header line of a CSV of `T`s (serde derives it from the first row).
fn header_of<T: Serialize>(example: &T) -> Vec<u8> {
    let full = to_csv(std::slice::from_ref(example), true).unwrap_or_default();
    let end = full
        .iter()
        .position(|&b| b == b'\n')
        .map_or(full.len(), |i| i + 1);
    full[..end].to_vec()
}

/// Reads a CSV file of `T`s completely; any bad row is an error naming the file and the row.
pub fn read_csv<T: for<'de> Deserialize<'de>>(path: &Path) -> anyhow::Result<Vec<T>> {
    let mut r = csv::Reader::from_path(path)
        .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", path.display()))?;
    r.deserialize()
        .enumerate()
        .map(|(i, row)| row.map_err(|e| anyhow::anyhow!("{} row {}: {e}", path.display(), i + 1)))
        .collect()
}

pub fn read_ticks(path: &Path) -> anyhow::Result<Vec<TickRow>> {
    read_csv(path)
}

pub fn read_trials(session_dir: &Path) -> anyhow::Result<Vec<TrialRow>> {
    read_csv(&session_dir.join(TRIALS))
}

pub fn read_surveys(session_dir: &Path) -> anyhow::Result<Vec<SurveyRow>> {
    read_csv(&session_dir.join(SURVEYS))
}

/// beliefs.csv's rows; `None` for a session recorded before the file existed.
pub fn read_beliefs(session_dir: &Path) -> anyhow::Result<Option<Vec<BeliefRow>>> {
    let path = session_dir.join(BELIEFS);
    if !path.exists() {
        return Ok(None);
    }
    read_csv(&path).map(Some)
}

/// practice.csv's rows (none when the session has driven no practice yet).
pub fn read_practice(session_dir: &Path) -> anyhow::Result<Vec<PracticeRow>> {
    let path = session_dir.join(PRACTICE);
    if !path.exists() {
        return Ok(Vec::new());
    }
    read_csv(&path)
}

pub fn read_manifest(session_dir: &Path) -> anyhow::Result<Manifest> {
    let path = session_dir.join(MANIFEST);
    let text = fs::read_to_string(&path)
        .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", path.display()))?;
    serde_json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("{} is not a valid manifest: {e}", path.display()))
}

/// Writes manifest.json atomically (temporary file, fsync, rename), e.g. when `repair` rebuilds
/// a lost one.
pub fn write_manifest(session_dir: &Path, manifest: &Manifest) -> Result<(), LogError> {
    let log = SessionLog {
        dir: session_dir.to_path_buf(),
    };
    let json = serde_json::to_vec_pretty(manifest).map_err(|e| log.error(session_dir, e.into()))?;
    log.write_atomic(&session_dir.join(MANIFEST), &json)?;
    sync_dir(session_dir).map_err(|e| log.error(session_dir, e))
}

/// One parsed line of events.log.
#[derive(Clone, Debug, PartialEq)]
pub struct EventLine {
    pub wall: String,
    pub clock_s: f64,
    pub kind: String,
    pub detail: String,
}

pub fn read_events(session_dir: &Path) -> anyhow::Result<Vec<EventLine>> {
    let path = session_dir.join(EVENTS);
    let text = match fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
        Err(e) => anyhow::bail!("cannot read {}: {e}", path.display()),
    };
    Ok(text
        .lines()
        .filter_map(|l| {
            let mut p = l.splitn(4, '\t');
            Some(EventLine {
                wall: p.next()?.to_string(),
                clock_s: p.next()?.parse().ok()?,
                kind: p.next()?.to_string(),
                detail: p.next().unwrap_or("").to_string(),
            })
        })
        .collect())
}

/// The session's appended CSVs with the header this version writes (trials.csv's with the
/// choice columns when `choices`).
fn csv_headers(choices: bool) -> [(&'static str, Vec<u8>); 3] {
    let trials = trial_csv(&[], true, choices).unwrap_or_default();
    [
        (TRIALS, trials),
        (SURVEYS, header_of(&example_survey())),
        (BELIEFS, header_of(&BeliefRow::default())),
    ]
}

/// Refuses a session folder whose CSVs have another header than this version writes: rows with
/// other columns appended under it would not load in R or pandas.
pub fn check_headers(dir: &Path) -> anyhow::Result<()> {
    let choices = csv_headers(true);
    for (i, (name, header)) in csv_headers(false).into_iter().enumerate() {
        let Ok(bytes) = fs::read(dir.join(name)) else {
            continue;
        };
        let first = bytes.split_inclusive(|&b| b == b'\n').next().unwrap_or(&[]);
        // trials.csv has the choice columns in a watch-and-choose protocol's sessions.
        let known = first == header.as_slice() || first == choices[i].1.as_slice();
        if first.ends_with(b"\n") && !known {
            anyhow::bail!(
                "{} was written by a version of influence-sim with other columns\n  fix: finish \
                 this session with that version, or move {} away to start a new session",
                dir.join(name).display(),
                dir.display()
            );
        }
    }
    Ok(())
}

/// The writer of one session folder.
#[derive(Clone, Debug)]
pub struct SessionLog {
    pub dir: PathBuf,
}

impl SessionLog {
    /// Creates the folder and writes the manifest and the CSV headers, all synced.
    pub fn create(dir: &Path, manifest: &Manifest) -> Result<SessionLog, LogError> {
        let log = SessionLog {
            dir: dir.to_path_buf(),
        };
        let access = manifest.resolved.session.permissions;
        access
            .create_dir_all(&dir.join(TICKS))
            .map_err(|e| log.error(dir, e))?;
        // Every write from here on is chained (super::chain).
        log.append(super::chain::CHAIN, b"")?;
        log.append(BELIEFS, b"")?;
        log.ensure_headers(manifest.resolved.has_choices())?;
        log.append(EVENTS, b"")?;
        // The manifest lands last, in one rename: a folder without one is not a session (a kill
        // during creation leaves nothing that could be mistaken for one).
        let json = serde_json::to_vec_pretty(manifest).map_err(|e| log.error(dir, e.into()))?;
        log.write_atomic(&dir.join(MANIFEST), &json)?;
        sync_dir(dir).map_err(|e| log.error(dir, e))?;
        Ok(log)
    }

    /// Opens an existing session folder for appending, after repairing what a kill can leave
    /// behind: a last line cut short, and temporary tick files.
    pub fn reopen(dir: &Path) -> Result<SessionLog, LogError> {
        let log = SessionLog {
            dir: dir.to_path_buf(),
        };
        // A chain line cut short announced nothing (the write after it never began); a write
        // the last line announced and a kill cut off is cut back and chained as cut.
        log.truncate_partial_line(&dir.join(super::chain::CHAIN))?;
        let mended = super::chain::mend(dir).map_err(|e| log.error(dir, e))?;
        for name in [TRIALS, SURVEYS, EVENTS, BELIEFS, PRACTICE] {
            log.truncate_partial_line(&dir.join(name))?;
        }
        if let Ok(entries) = fs::read_dir(dir.join(TICKS)) {
            for e in entries.flatten() {
                if e.path().extension().is_some_and(|x| x == "tmp") {
                    let _ = fs::remove_file(e.path());
                }
            }
        }
        let choices = read_manifest(dir).is_ok_and(|m| m.resolved.has_choices());
        log.ensure_headers(choices)?;
        if !mended.is_empty() {
            log.event(last_clock(dir), "chain_mended", &mended.join("; "))?;
        }
        Ok(log)
    }

    /// Whether this session's writes are chained (chain.csv exists: sessions begun before the
    /// chain have none, and keep none when resumed).
    fn chained(&self) -> bool {
        self.dir.join(super::chain::CHAIN).is_file()
    }

    /// Adds the chain line of a write to `name` (relative to the session folder).
    fn chain(
        &self,
        name: &str,
        kind: super::chain::Kind,
        start: u64,
        data: &[u8],
    ) -> Result<(), LogError> {
        if name == super::chain::CHAIN || !self.chained() {
            return Ok(());
        }
        super::chain::record(&self.dir, name, kind, start, data)
            .map_err(|e| self.error(&self.dir.join(super::chain::CHAIN), e))
    }

    /// Cuts `name` back to `len` bytes (a form cut off by a crash), synced and chained.
    pub fn cut(&self, name: &str, len: u64) -> Result<(), LogError> {
        let path = self.dir.join(name);
        let f = OpenOptions::new()
            .write(true)
            .open(&path)
            .map_err(|e| self.error(&path, e))?;
        self.chain(name, super::chain::Kind::Cut, len, b"")?;
        let cut = f.set_len(len).and_then(|_| f.sync_all());
        cut.map_err(|e| self.failed(name, &path, e))
    }

    /// Writes the CSV headers into files that are missing or empty; beliefs.csv only where it
    /// exists (a session begun by a version without it keeps without it, so that its trials are
    /// all alike).
    fn ensure_headers(&self, choices: bool) -> Result<(), LogError> {
        for (name, header) in csv_headers(choices) {
            if name == BELIEFS && !self.keeps_beliefs() {
                continue;
            }
            let empty = fs::metadata(self.dir.join(name)).map_or(true, |m| m.len() == 0);
            if empty {
                self.append(name, &header)?;
            }
        }
        Ok(())
    }

    fn error(&self, path: &Path, io: std::io::Error) -> LogError {
        LogError {
            path: path.to_path_buf(),
            dir: self.dir.clone(),
            io,
        }
    }

    fn truncate_partial_line(&self, path: &Path) -> Result<(), LogError> {
        let bytes = match fs::read(path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
            Err(e) => return Err(self.error(path, e)),
        };
        if bytes.is_empty() || bytes.ends_with(b"\n") {
            return Ok(());
        }
        let keep = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        let f = OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(|e| self.error(path, e))?;
        f.set_len(keep as u64).map_err(|e| self.error(path, e))?;
        f.sync_all().map_err(|e| self.error(path, e))
    }

    /// Appends one buffer to a file of the session and syncs it to disk.
    pub fn append(&self, name: &str, bytes: &[u8]) -> Result<(), LogError> {
        let path = self.dir.join(name);
        let mut f = OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .map_err(|e| self.error(&path, e))?;
        let start = f.metadata().map_err(|e| self.error(&path, e))?.len();
        if start == 0 {
            self.access()
                .set_file(&path)
                .map_err(|e| self.error(&path, e))?;
        }
        self.chain(name, super::chain::Kind::Append, start, bytes)?;
        let written = f.write_all(bytes).and_then(|_| f.sync_data());
        written.map_err(|e| self.failed(name, &path, e))
    }

    /// A write that failed after its chain line: the line is voided, so that the chain says
    /// what is on disk.
    fn failed(&self, name: &str, path: &Path, io: std::io::Error) -> LogError {
        if self.chained() {
            let _ = super::chain::void_last(&self.dir, name);
        }
        self.error(path, io)
    }

    fn write_atomic(&self, path: &Path, bytes: &[u8]) -> Result<(), LogError> {
        let rel = path.strip_prefix(&self.dir).unwrap_or(path);
        let rel = rel.to_string_lossy().replace('\\', "/");
        self.chain(&rel, super::chain::Kind::Whole, 0, bytes)?;
        let tmp = path.with_extension("tmp");
        let access = self.access();
        let written = File::create(&tmp)
            .and_then(|mut f| {
                access.set_file(&tmp)?;
                f.write_all(bytes).and_then(|_| f.sync_all())
            })
            .map_err(|e| self.failed(&rel, &tmp, e));
        written?;
        fs::rename(&tmp, path).map_err(|e| self.failed(&rel, path, e))
    }

    pub fn append_trial(&self, row: &TrialRow) -> Result<(), LogError> {
        let bytes = trial_csv(std::slice::from_ref(row), false, self.has_choice_columns())
            .map_err(|e| self.error(&self.dir.join(TRIALS), std::io::Error::other(e)))?;
        self.append(TRIALS, &bytes)
    }

    /// Whether trials.csv's header has the choice columns (a watch-and-choose protocol's
    /// session): its rows must have them too.
    fn has_choice_columns(&self) -> bool {
        use std::io::{BufRead, Read};
        let Ok(f) = File::open(self.dir.join(TRIALS)) else {
            return false;
        };
        // The header is a few hundred bytes; a damaged file (or a device) is not read whole.
        let mut first = String::new();
        let _ = std::io::BufReader::new(f.take(4096)).read_line(&mut first);
        first.trim_end().ends_with(&CHOICE_COLUMNS.join(","))
    }

    /// Who may read the files written here: the session folder's own access.
    fn access(&self) -> super::access::Access {
        super::access::Access::of_dir(&self.dir)
    }

    /// Whether this session logs the robot's beliefs (beliefs.csv exists).
    pub fn keeps_beliefs(&self) -> bool {
        self.dir.join(BELIEFS).exists()
    }

    /// Appends one trial attempt's belief rows (one write, synced).
    pub fn append_beliefs(&self, rows: &[BeliefRow]) -> Result<(), LogError> {
        let bytes = to_csv(rows, false)
            .map_err(|e| self.error(&self.dir.join(BELIEFS), std::io::Error::other(e)))?;
        self.append(BELIEFS, &bytes)
    }

    /// One practice drive's row; the header with the first.
    pub fn append_practice(&self, row: &PracticeRow) -> Result<(), LogError> {
        let path = self.dir.join(PRACTICE);
        let fresh = fs::metadata(&path).map_or(true, |m| m.len() == 0);
        let bytes = to_csv(std::slice::from_ref(row), fresh)
            .map_err(|e| self.error(&path, std::io::Error::other(e)))?;
        self.append(PRACTICE, &bytes)
    }

    pub fn append_surveys(&self, rows: &[SurveyRow]) -> Result<(), LogError> {
        let bytes = to_csv(rows, false)
            .map_err(|e| self.error(&self.dir.join(SURVEYS), std::io::Error::other(e)))?;
        self.append(SURVEYS, &bytes)
    }

    /// Writes a trial's tick file (relative name under the session folder) in one piece.
    pub fn write_ticks(&self, rel: &str, rows: &[TickRow]) -> Result<(), LogError> {
        let path = self.dir.join(rel);
        let bytes = to_csv(rows, true).map_err(|e| self.error(&path, std::io::Error::other(e)))?;
        self.write_atomic(&path, &bytes)
    }

    /// One line of events.log.
    pub fn event(&self, clock_s: f64, kind: &str, detail: &str) -> Result<(), LogError> {
        self.events(clock_s, &[(kind, detail.to_string())])
    }

    /// Lines of events.log in one write (a decision and the steps it finishes and passes over:
    /// a kill leaves all of them or none).
    pub fn events(&self, clock_s: f64, lines: &[(&str, String)]) -> Result<(), LogError> {
        let now = utc_now();
        let text: String = lines
            .iter()
            .map(|(kind, detail)| {
                let detail = detail.replace(['\n', '\t'], " ");
                format!("{now}\t{clock_s:.3}\t{kind}\t{detail}\n")
            })
            .collect();
        self.append(EVENTS, text.as_bytes())
    }
}

/// Where the session clock stood at events.log's last line (0 for none): lines written outside
/// a running session (a mend on resume, `repair`) continue its clock.
pub fn last_clock(dir: &Path) -> f64 {
    read_events(dir)
        .ok()
        .and_then(|e| e.last().map(|l| l.clock_s))
        .unwrap_or(0.0)
}

fn sync_dir(dir: &Path) -> std::io::Result<()> {
    File::open(dir)?.sync_all()
}

fn example_survey() -> SurveyRow {
    SurveyRow {
        participant: String::new(),
        session: String::new(),
        block: String::new(),
        condition: String::new(),
        condition_position: 0,
        item: String::new(),
        response: String::new(),
        response_time_s: 0.0,
    }
}

/// Now in UTC as 2026-12-14T10:15:00Z.
pub fn utc_now() -> String {
    utc(time::OffsetDateTime::now_utc())
}

/// A session folder name from the current time: 20261214T101500Z.
pub fn session_name_now() -> String {
    utc_now().replace(['-', ':'], "")
}

/// `t` in UTC as 2026-12-14T10:15:00Z (whole seconds).
fn utc(t: time::OffsetDateTime) -> String {
    let t = t.to_offset(time::UtcOffset::UTC);
    format!(
        "{:04}-{:02}-{:02}T{:02}:{:02}:{:02}Z",
        t.year(),
        u8::from(t.month()),
        t.day(),
        t.hour(),
        t.minute(),
        t.second()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_stamps() {
        let at = |secs: i64| utc(time::OffsetDateTime::from_unix_timestamp(secs).unwrap());
        assert_eq!(at(0), "1970-01-01T00:00:00Z");
        assert_eq!(at(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(at(1_798_761_599), "2026-12-31T23:59:59Z");
    }

    #[test]
    fn floats_round_trip_through_csv() {
        let xs = [0.1 + 0.2, 1.0 / 3.0, -2.5e-300, 1e16, f64::INFINITY, 5e-324];
        let rows: Vec<TickRow> = xs
            .iter()
            .map(|&x| {
                let world = crate::world::World::from_kind(crate::world::SceneKind::Highway, 0.05);
                let mut r = TickRow::start(&world, &world.start::<rand_chacha::ChaCha8Rng>(None));
                r.human_x = x;
                r
            })
            .collect();
        let dir = tempfile::tempdir().unwrap();
        let log = SessionLog {
            dir: dir.path().to_path_buf(),
        };
        log.write_ticks("t.csv", &rows).unwrap();
        let back = read_ticks(&dir.path().join("t.csv")).unwrap();
        for (a, b) in rows.iter().zip(&back) {
            assert_eq!(a.human_x.to_bits(), b.human_x.to_bits());
        }
    }
}

//! A hash chain over every byte a session writes, so that any later edit shows.
//!
//! Replay re-derives what a simulated participant and the robot did, but nothing can re-derive a
//! person's Likert answer or steering: an answer edited from 3 to 4 reads as true. So every write
//! to a session file (a row appended to trials.csv, surveys.csv, events.log or beliefs.csv, a
//! tick file or the manifest written whole, a form cut off by a crash removed) is first announced
//! by one line of `chain.csv`, synced before the data is written (write-ahead):
//!
//! `seq,file,kind,start,end,data_sha256,rows,chain_sha256`
//!
//! - `kind` `append` covers bytes `start..end` of `file`; `whole` the whole file as written
//!   (`0..end`, replacing what was there); `cut` shortens the file to `end`.
//! - `data_sha256` is the SHA-256 of those bytes; `rows` (whole files only) is the first 8 hex
//!   digits of each line's SHA-256, so a changed tick file names its row.
//! - `chain_sha256` is the SHA-256 of the previous line's `chain_sha256` and this line's other
//!   fields: no line can be changed, removed or moved without breaking every hash after it.
//!
//! [`verify`] checks the links, then every file against the entries still covering it: a byte
//! changed, added, removed or reordered is reported with its file and row. A kill between a chain
//! line and its write leaves that write missing or cut short: [`mend`] (on resume) cuts the file
//! back to where the write began and chains the cut, saying so in events.log, as a half row is
//! cut. Bytes no line announced are never chained after the fact. What the chain cannot show:
//! someone who rewrites a file and the chain after it (SHA-256 needs no key); docs/replay.md says
//! so.

use sha2::{Digest, Sha256};
use std::collections::{BTreeMap, BTreeSet};
use std::fs::{self, OpenOptions};
use std::io::Write;
use std::path::Path;

pub use super::files::CHAIN;
const HEADER: &str = "seq,file,kind,start,end,data_sha256,rows,chain_sha256\n";
/// The hash before the first line.
const GENESIS: &str = "influence-sim session chain v1";

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Append,
    Whole,
    Cut,
    /// The write the line `start` announced failed (a full disk): it did not happen.
    Void,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Append => "append",
            Kind::Whole => "whole",
            Kind::Cut => "cut",
            Kind::Void => "void",
        }
    }

    fn parse(s: &str) -> Option<Kind> {
        [Kind::Append, Kind::Whole, Kind::Cut, Kind::Void]
            .into_iter()
            .find(|k| k.name() == s)
    }
}

/// One line of chain.csv.
#[derive(Clone, Debug, PartialEq)]
pub struct Entry {
    pub seq: u64,
    pub file: String,
    pub kind: Kind,
    pub start: u64,
    pub end: u64,
    pub data_sha256: String,
    pub rows: String,
    pub chain_sha256: String,
}

/// A session file's bytes; `None` when it is missing. Only regular files are read: a session
/// file replaced by a device (a disk-full test links trials.csv to /dev/full) would never end.
fn read_file(path: &Path) -> std::io::Result<Option<Vec<u8>>> {
    match fs::metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(e),
        Ok(m) if !m.is_file() => Err(std::io::Error::other(format!(
            "{} is not a regular file",
            path.display()
        ))),
        Ok(_) => fs::read(path).map(Some),
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn sha(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

/// The first 8 hex digits of each line's SHA-256.
fn row_prints(bytes: &[u8]) -> String {
    bytes
        .split_inclusive(|&b| b == b'\n')
        .map(|l| sha(l)[..8].to_string())
        .collect()
}

impl Entry {
    fn fields(&self) -> String {
        format!(
            "{},{},{},{},{},{},{}",
            self.seq,
            self.file,
            self.kind.name(),
            self.start,
            self.end,
            self.data_sha256,
            self.rows
        )
    }

    fn link(prev: &str, fields: &str) -> String {
        sha(format!("{prev}\n{fields}").as_bytes())
    }

    fn line(&self) -> String {
        format!("{},{}\n", self.fields(), self.chain_sha256)
    }

    fn parse(line: &str) -> Option<Entry> {
        let p: Vec<&str> = line.trim_end_matches('\n').split(',').collect();
        let [seq, file, kind, start, end, data, rows, chain] = p.as_slice() else {
            return None;
        };
        Some(Entry {
            seq: seq.parse().ok()?,
            file: file.to_string(),
            kind: Kind::parse(kind)?,
            start: start.parse().ok()?,
            end: end.parse().ok()?,
            data_sha256: data.to_string(),
            rows: rows.to_string(),
            chain_sha256: chain.to_string(),
        })
    }
}

/// chain.csv's lines: each line number with its entry (`None` for a line that does not parse).
pub type Lines = Vec<(usize, Option<Entry>)>;

/// The chain's lines, oldest first, with the line number (in chain.csv) of each; `None` when
/// the session has no chain (written before it existed).
pub fn read(dir: &Path) -> std::io::Result<Option<Lines>> {
    let text = match fs::read_to_string(dir.join(CHAIN)) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e),
    };
    Ok(Some(
        text.split_inclusive('\n')
            .enumerate()
            .skip(1)
            .filter(|(_, l)| l.ends_with('\n'))
            .map(|(i, l)| (i + 1, Entry::parse(l)))
            .collect(),
    ))
}

/// The last line's sequence number and hash (what the next line links to). Reads only the end
/// of chain.csv: a session appends a line for every write.
fn head(dir: &Path) -> std::io::Result<(u64, String)> {
    use std::io::{Read, Seek, SeekFrom};
    let genesis = (0, sha(GENESIS.as_bytes()));
    let mut f = match fs::File::open(dir.join(CHAIN)) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(genesis),
        Err(e) => return Err(e),
    };
    let size = f.metadata()?.len();
    let mut window = 16 * 1024u64;
    loop {
        let from = size.saturating_sub(window);
        f.seek(SeekFrom::Start(from))?;
        let mut tail = Vec::new();
        f.read_to_end(&mut tail)?;
        let text = String::from_utf8_lossy(&tail);
        let lines: Vec<&str> = text.split_inclusive('\n').collect();
        // The first piece may be a line cut by the window; the header parses as no entry.
        let whole = if from == 0 {
            &lines[..]
        } else {
            &lines[lines.len().min(1)..]
        };
        if let Some(e) = whole
            .iter()
            .rev()
            .filter(|l| l.ends_with('\n'))
            .find_map(|l| Entry::parse(l))
        {
            return Ok((e.seq + 1, e.chain_sha256));
        }
        if from == 0 {
            return Ok(genesis);
        }
        window *= 4;
    }
}

/// Appends (and syncs) the line announcing a write of `data` to `file` (`kind`, from `start`):
/// called before the write itself.
pub fn record(dir: &Path, file: &str, kind: Kind, start: u64, data: &[u8]) -> std::io::Result<()> {
    let path = dir.join(CHAIN);
    let fresh = fs::metadata(&path).map_or(true, |m| m.len() == 0);
    let (seq, prev) = head(dir)?;
    let end = match kind {
        Kind::Cut | Kind::Void => start,
        _ => start + data.len() as u64,
    };
    let mut e = Entry {
        seq,
        file: file.to_string(),
        kind,
        start,
        end,
        data_sha256: sha(data),
        rows: if kind == Kind::Whole {
            row_prints(data)
        } else {
            String::new()
        },
        chain_sha256: String::new(),
    };
    e.chain_sha256 = Entry::link(&prev, &e.fields());
    let mut f = OpenOptions::new().create(true).append(true).open(&path)?;
    if fresh {
        super::access::Access::of_dir(dir).set_file(&path)?;
        f.write_all(HEADER.as_bytes())?;
    }
    f.write_all(e.line().as_bytes())?;
    f.sync_data()
}

/// What kind of change the chain shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ProblemKind {
    /// chain.csv itself was edited, cut or reordered.
    ChainBroken,
    /// Bytes the session wrote differ now.
    Changed,
    /// The file is shorter than the session wrote it.
    Removed,
    /// Bytes after the last write the chain records (one such write is what a kill leaves).
    Added,
    /// A file the chain never saw.
    Unchained,
    /// A file the chain saw is gone.
    Missing,
}

/// Something the chain shows was changed after it was written.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Problem {
    pub file: String,
    /// The line (1-based, the header is line 1) where it starts, where known.
    pub row: Option<usize>,
    pub kind: ProblemKind,
    pub what: String,
}

impl std::fmt::Display for Problem {
    /// "surveys.csv line 3: changed since it was written ...", as every report of it reads.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(r) = self.row {
            write!(f, " line {r}")?;
        }
        write!(f, ": {}", self.what)
    }
}

/// What [`verify`] found.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct ChainReport {
    /// The session has a chain.csv (sessions written before 2026-12-24 have none).
    pub present: bool,
    pub entries: usize,
    pub problems: Vec<Problem>,
}

/// The files a session writes and the chain covers.
fn covered_files(dir: &Path) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for name in [
        super::files::MANIFEST,
        super::files::TRIALS,
        super::files::SURVEYS,
        super::files::EVENTS,
        super::files::BELIEFS,
    ] {
        if dir.join(name).is_file() {
            out.insert(name.to_string());
        }
    }
    if let Ok(rd) = fs::read_dir(dir.join(super::files::TICKS)) {
        for e in rd.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.ends_with(".csv") {
                out.insert(format!("{}/{name}", super::files::TICKS));
            }
        }
    }
    out
}

/// The line (1-based) that byte `at` of `bytes` is on.
fn line_of(bytes: &[u8], at: u64) -> usize {
    let at = (at as usize).min(bytes.len());
    bytes[..at].iter().filter(|&&b| b == b'\n').count() + 1
}

/// Checks the chain's links and every file against it.
pub fn verify(dir: &Path) -> std::io::Result<ChainReport> {
    let Some(lines) = read(dir)? else {
        return Ok(ChainReport::default());
    };
    let mut report = ChainReport {
        present: true,
        entries: lines.len(),
        problems: Vec::new(),
    };
    let mut entries = Vec::new();
    let mut prev = sha(GENESIS.as_bytes());
    for (line, e) in &lines {
        let chain_problem = |what: String| Problem {
            file: CHAIN.into(),
            row: Some(*line),
            kind: ProblemKind::ChainBroken,
            what,
        };
        let Some(e) = e else {
            report
                .problems
                .push(chain_problem("not a chain line (edited?)".into()));
            return Ok(report);
        };
        if e.seq != entries.len() as u64 || Entry::link(&prev, &e.fields()) != e.chain_sha256 {
            report.problems.push(chain_problem(
                "the chain breaks here: a line of chain.csv was edited, removed or moved".into(),
            ));
            return Ok(report);
        }
        prev = e.chain_sha256.clone();
        entries.push(e.clone());
    }
    let voided: BTreeSet<u64> = entries
        .iter()
        .filter(|e| e.kind == Kind::Void)
        .map(|e| e.start)
        .collect();
    let mut by_file: BTreeMap<&str, Vec<&Entry>> = BTreeMap::new();
    for e in entries
        .iter()
        .filter(|e| e.kind != Kind::Void && !voided.contains(&e.seq))
    {
        by_file.entry(&e.file).or_default().push(e);
    }
    for name in covered_files(dir) {
        if !by_file.contains_key(name.as_str()) {
            report.problems.push(Problem {
                file: name.clone(),
                row: None,
                kind: ProblemKind::Unchained,
                what: "not in the chain: added after the session wrote its files".into(),
            });
        }
    }
    for (file, es) in by_file {
        check_file(dir, file, &es, &mut report.problems)?;
    }
    Ok(report)
}

/// One file against its entries: the ones no later write replaced must match its bytes, and
/// the file must end where the last one does.
fn check_file(
    dir: &Path,
    file: &str,
    es: &[&Entry],
    problems: &mut Vec<Problem>,
) -> std::io::Result<()> {
    let bytes = match read_file(&dir.join(file)) {
        Ok(Some(b)) => b,
        Ok(None) => {
            // A whole file whose write a kill prevented (mended as a cut to nothing).
            if es.last().is_some_and(|e| e.kind == Kind::Cut && e.end == 0) {
                return Ok(());
            }
            problems.push(Problem {
                file: file.into(),
                row: None,
                kind: ProblemKind::Missing,
                what: "missing: the chain says the session wrote it".into(),
            });
            return Ok(());
        }
        Err(e) => {
            problems.push(Problem {
                file: file.into(),
                row: None,
                kind: ProblemKind::Changed,
                what: e.to_string(),
            });
            return Ok(());
        }
    };
    let problem = |row: Option<usize>, kind: ProblemKind, what: String| Problem {
        file: file.into(),
        row,
        kind,
        what,
    };
    let end = es.last().map_or(0, |e| e.end);
    let mut covered = 0;
    for e in es {
        let fits = match e.kind {
            Kind::Append => e.start == covered,
            Kind::Whole => e.start == 0,
            Kind::Cut | Kind::Void => e.end <= covered,
        };
        if !fits {
            problems.push(problem(
                None,
                ProblemKind::ChainBroken,
                format!(
                    "chain line {} does not continue the file's earlier writes",
                    e.seq + 2
                ),
            ));
            return Ok(());
        }
        covered = e.end;
    }
    for (i, e) in es.iter().enumerate() {
        // A later whole write replaced it, or a later cut removed part of it.
        let replaced = es[i + 1..]
            .iter()
            .any(|l| l.kind == Kind::Whole || (l.kind == Kind::Cut && l.end < e.end));
        if replaced || e.kind == Kind::Cut {
            continue;
        }
        let (s, t) = (e.start as usize, e.end as usize);
        if t > bytes.len() {
            let row = line_of(&bytes, bytes.len() as u64);
            problems.push(problem(
                Some(row),
                ProblemKind::Removed,
                format!(
                    "{} bytes shorter than the session wrote it: rows from line {row} removed",
                    end.saturating_sub(bytes.len() as u64)
                ),
            ));
            return Ok(());
        }
        if sha(&bytes[s..t]) != e.data_sha256 {
            let row = match e.kind {
                Kind::Whole => first_changed_row(&bytes[..t], &e.rows),
                _ => line_of(&bytes, e.start),
            };
            problems.push(problem(
                Some(row),
                ProblemKind::Changed,
                format!(
                    "changed since it was written (line {row}: a byte edited there, or a row \
                     removed, added or moved)"
                ),
            ));
            return Ok(());
        }
    }
    if (bytes.len() as u64) > end {
        let row = line_of(&bytes, end);
        problems.push(problem(
            Some(row),
            ProblemKind::Added,
            format!(
                "{} bytes added after the last write the chain records (from line {row})",
                bytes.len() as u64 - end
            ),
        ));
    }
    Ok(())
}

/// The first line of `bytes` whose print differs from `prints` (8 hex digits a line).
fn first_changed_row(bytes: &[u8], prints: &str) -> usize {
    let now = row_prints(bytes);
    now.as_bytes()
        .chunks(8)
        .zip(prints.as_bytes().chunks(8))
        .position(|(a, b)| a != b)
        .map_or_else(|| now.len().min(prints.len()) / 8 + 1, |i| i + 1)
}

/// After a kill: the last chain line announced a write that may not have landed whole (the
/// kill came between the line and the write). If it did not, the file is cut back to where the
/// write began (an append) or left with what it held (a whole file, whose rename did not
/// happen), and the chain records that; returns what it mended, for events.log. Only the last
/// line can be unfinished; nothing else is touched, and bytes no line announced stay for
/// [`verify`] to report.
pub fn mend(dir: &Path) -> std::io::Result<Vec<String>> {
    let Some(lines) = read(dir)? else {
        return Ok(Vec::new());
    };
    let entries: Vec<Entry> = lines.into_iter().filter_map(|(_, e)| e).collect();
    let Some(last) = entries.last() else {
        return Ok(Vec::new());
    };
    let path = dir.join(&last.file);
    let Ok(bytes) = read_file(&path) else {
        return Ok(Vec::new());
    };
    let len = bytes.as_ref().map_or(0, |b| b.len() as u64);
    match last.kind {
        Kind::Append => {
            let landed = bytes.as_ref().is_some_and(|b| {
                len >= last.end
                    && sha(&b[last.start as usize..last.end as usize]) == last.data_sha256
            });
            if landed || len < last.start {
                return Ok(Vec::new());
            }
            if bytes.is_some() {
                let f = OpenOptions::new().write(true).open(&path)?;
                f.set_len(last.start)?;
                f.sync_all()?;
            }
            record(dir, &last.file, Kind::Cut, last.start, b"")?;
            Ok(vec![format!(
                "{}: the write of {} bytes at byte {} was cut off by the kill ({} of them had landed)",
                last.file,
                last.end - last.start,
                last.start,
                len.saturating_sub(last.start)
            )])
        }
        Kind::Whole => {
            let held = bytes.as_deref().map(sha);
            if held.as_deref() == Some(last.data_sha256.as_str()) {
                return Ok(Vec::new());
            }
            // What the file held before: its previous whole write, or nothing (never written,
            // or a kill's earlier mend cut it to nothing).
            let before = entries[..entries.len() - 1]
                .iter()
                .rev()
                .find(|e| e.file == last.file && matches!(e.kind, Kind::Whole | Kind::Cut));
            let held_nothing = before.is_none_or(|e| e.kind == Kind::Cut && e.end == 0);
            match (&bytes, before) {
                (None, _) if held_nothing => record(dir, &last.file, Kind::Cut, 0, b"")?,
                (Some(b), Some(prev)) if prev.kind == Kind::Whole && sha(b) == prev.data_sha256 => {
                    record(dir, &last.file, Kind::Whole, 0, b)?
                }
                _ => return Ok(Vec::new()),
            }
            Ok(vec![format!(
                "{}: the kill came before it was written",
                last.file
            )])
        }
        Kind::Void => Ok(Vec::new()),
        Kind::Cut => {
            if len > last.end {
                let f = OpenOptions::new().write(true).open(&path)?;
                f.set_len(last.end)?;
                f.sync_all()?;
                return Ok(vec![format!(
                    "{}: cut to {} bytes as announced",
                    last.file, last.end
                )]);
            }
            Ok(Vec::new())
        }
    }
}

/// The write that the last line announced, to `file`, failed: records that it did not happen.
pub fn void_last(dir: &Path, file: &str) -> std::io::Result<()> {
    let last = read(dir)?
        .unwrap_or_default()
        .into_iter()
        .rev()
        .find_map(|(_, e)| e);
    match last {
        Some(e) if e.file == file && e.kind != Kind::Void => {
            record(dir, file, Kind::Void, e.seq, b"")
        }
        _ => Ok(()),
    }
}

/// The chain's problems as an error for resume: a session whose files were changed after it
/// wrote them is not continued (its data would no longer be what happened).
pub fn refuse_changed(dir: &Path) -> anyhow::Result<()> {
    let found = verify(dir)?;
    if found.problems.is_empty() {
        return Ok(());
    }
    let list: Vec<String> = found.problems.iter().map(Problem::to_string).collect();
    anyhow::bail!(
        "{}: its files were changed after the session wrote them (chain.csv): {}\n  fix: \
         restore the files from a backup, or accept them as they are now with `influence-sim \
         repair {} --rechain` (logged in events.log)",
        dir.display(),
        list.join("; "),
        dir.display()
    )
}

/// Starts the chain again from the files as they are now (`repair --rechain`): what was changed
/// is accepted. The old chain is kept beside it as chain.csv.replaced-N.
pub fn rechain(dir: &Path) -> std::io::Result<String> {
    let path = dir.join(CHAIN);
    let mut kept = String::new();
    if path.is_file() {
        let mut n = 1;
        while dir.join(format!("{CHAIN}.replaced-{n}")).exists() {
            n += 1;
        }
        kept = format!("{CHAIN}.replaced-{n}");
        fs::rename(&path, dir.join(&kept))?;
    }
    for name in covered_files(dir) {
        let bytes = read_file(&dir.join(&name))?.unwrap_or_default();
        let kind = if name == super::files::MANIFEST || name.starts_with(super::files::TICKS) {
            Kind::Whole
        } else {
            Kind::Append
        };
        record(dir, &name, kind, 0, &bytes)?;
    }
    Ok(kept)
}

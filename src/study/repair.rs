//! `influence-sim repair SESSION_DIR`: rebuild what a damaged session folder lost, when it can
//! be rebuilt exactly, and say what cannot.
//!
//! The manifest is a function of the protocol, the seed, the participant and the order; the
//! order is a function of those and the Latin-square row. So a lost manifest.json is rebuilt
//! from the protocol (given again), the seed (the protocol's, or `--seed`), the participant and
//! session (the folder names), and the row that makes the logged trials fit the plan: every
//! logged trial's block, condition, positions and seed are checked against the rebuilt plan
//! ([`super::check::check_rows`]) before anything is written. What the folder does not record
//! (the simulated human's spec, the program version that ran it, the protocol's original path)
//! is reported as not rebuilt. trials.csv itself is never changed: its problems are reported.

use super::check;
use super::counterbalance::{self, participant_number, validate_participant_id};
use super::lock::ParticipantLock;
use super::log::{self, Manifest};
use super::plan::{self, Order};
use super::protocol;
use serde::Serialize;
use std::path::{Path, PathBuf};

#[derive(Clone, Debug)]
pub struct RepairOptions {
    pub session_dir: PathBuf,
    /// The protocol the session was run with (needed when manifest.json is lost).
    pub protocol: Option<PathBuf>,
    pub seed: Option<u64>,
    pub planner: Option<String>,
    /// Accept the files as they are now: start the hash chain again from them (the old chain
    /// kept beside it), logged in events.log as `rechained` with what the old chain found.
    pub rechain: bool,
}

/// What `repair` did, printed as JSON.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct RepairReport {
    pub session_dir: PathBuf,
    /// Files written, with what they were rebuilt from.
    pub rebuilt: Vec<String>,
    /// What could not be rebuilt (left unknown or at a default).
    pub not_rebuilt: Vec<String>,
    /// Damage found and not repaired (e.g. a trials.csv row lost), with what to do.
    pub problems: Vec<String>,
}

pub fn repair(opts: &RepairOptions) -> anyhow::Result<RepairReport> {
    let dir = &opts.session_dir;
    if !dir.is_dir() {
        anyhow::bail!(
            "{} is not a folder\n  fix: give a session folder, data/<study>/<participant>/<session-start>",
            dir.display()
        );
    }
    let _lock = ParticipantLock::for_session_dir(dir)?;
    let mut report = RepairReport {
        session_dir: dir.clone(),
        ..Default::default()
    };
    let manifest = if dir.join(log::MANIFEST).is_file() {
        log::read_manifest(dir)?
    } else {
        let m = rebuild_manifest(opts, &mut report)?;
        log::write_manifest(dir, &m)?;
        m
    };
    let order = Order::from_names(
        &manifest.resolved,
        &manifest.condition_order,
        &manifest.block_order,
        manifest.latin_square_row,
    )?;
    let steps = plan::steps(&manifest.resolved, &order);
    chain_problems(dir, opts.rechain, &mut report)?;
    let rows = match log::read_trials(dir) {
        Ok(r) => r,
        Err(e) => {
            report.problems.push(format!("{e:#}"));
            return Ok(report);
        }
    };
    if let Some(p) = check::check_rows(
        &manifest.resolved,
        &steps,
        manifest.seed,
        &manifest.participant,
        &manifest.session,
        &rows,
    ) {
        report
            .problems
            .push(super::resume::damaged_trials_message(dir, &p));
    } else if let Err(e) = super::resume::Progress::read(dir, &manifest, &steps) {
        // Everything a resume checks beyond the rows: surveys.csv against the forms (an answer
        // off its scale), every attempt's tick file there and whole.
        report.problems.push(format!("{e:#}"));
    }
    Ok(report)
}

/// What the session's hash chain finds changed: damage, unless `rechain` accepts the files as
/// they are (never silently: events.log says `rechained`, with what was found).
fn chain_problems(dir: &Path, rechain: bool, report: &mut RepairReport) -> anyhow::Result<()> {
    use super::chain;
    let found = chain::verify(dir)?;
    let list: Vec<String> = found
        .problems
        .iter()
        .map(chain::Problem::to_string)
        .collect();
    if !rechain {
        report.problems.extend(list.iter().map(|p| {
            format!(
                "{p}\n  fix: restore the file from a backup, or accept the files as they are now \
                 with `influence-sim repair {} --rechain` (logged)",
                dir.display()
            )
        }));
        return Ok(());
    }
    let kept = chain::rechain(dir)?;
    let detail = if list.is_empty() {
        format!("old chain {kept} had no problem")
    } else {
        format!("accepted: {}; old chain kept as {kept}", list.join("; "))
    };
    log::SessionLog {
        dir: dir.to_path_buf(),
    }
    .event(log::last_clock(dir), "rechained", &detail)?;
    report
        .rebuilt
        .push(format!("chain.csv, from the files as they are ({detail})"));
    Ok(())
}

fn rebuild_manifest(opts: &RepairOptions, report: &mut RepairReport) -> anyhow::Result<Manifest> {
    let dir = &opts.session_dir;
    let Some(protocol_path) = &opts.protocol else {
        anyhow::bail!(
            "{} has no {}\n  fix: give the protocol the session was run with, `influence-sim \
             repair {} --protocol PROTOCOL` (and its --seed and --planner, if it had them), to \
             rebuild it",
            dir.display(),
            log::MANIFEST,
            dir.display()
        );
    };
    let name_of = |p: Option<&Path>| {
        p.and_then(|p| p.file_name())
            .and_then(|n| n.to_str())
            .map(str::to_string)
    };
    let abs = std::path::absolute(dir).unwrap_or_else(|_| dir.clone());
    let session = name_of(Some(&abs)).unwrap_or_default();
    let participant = name_of(abs.parent()).unwrap_or_default();
    let study_folder = name_of(abs.parent().and_then(Path::parent)).unwrap_or_default();
    validate_participant_id(&participant).map_err(|e| {
        anyhow::anyhow!(
            "{} is not in a participant's folder ({e})\n  fix: give the session folder where the \
             session wrote it, data/<study>/<participant>/<session-start>",
            dir.display()
        )
    })?;
    let text = protocol::read_text(protocol_path).map_err(|(e, fix)| {
        let fix = if fix.is_empty() {
            "check the path".to_string()
        } else {
            fix
        };
        anyhow::anyhow!(
            "cannot read protocol {}: {e}\n  fix: {fix}",
            protocol_path.display()
        )
    })?;
    let mut study = protocol::parse(&text, protocol_path)?;
    if study.name != study_folder {
        anyhow::bail!(
            "{} is a protocol of study {:?}, but the session folder is in {:?}\n  fix: give the \
             protocol of study {:?}",
            protocol_path.display(),
            study.name,
            study_folder,
            study_folder
        );
    }
    if let Some(p) = &opts.planner {
        study.override_planner(p)?;
    }
    let seed = opts.seed.unwrap_or(study.seed);
    let rows = log::read_trials(dir)?;
    let n_rows = counterbalance::cycle(&study);
    // The participant's own row first (what `participant_number` assignment gives), then the
    // others (`next_free_slot` depends on the data folder at the time).
    let mut candidates: Vec<u64> = participant_number(&participant).into_iter().collect();
    candidates.extend(0..n_rows.max(1) as u64);
    let mut fitting = Vec::new();
    for row in candidates {
        let order = Order::for_participant(&study, &participant, seed, row);
        let steps = plan::steps(&study, &order);
        let fits = check::check_rows(&study, &steps, seed, &participant, &session, &rows).is_none();
        if fits && !fitting.iter().any(|(_, o): &(u64, Order)| o == &order) {
            fitting.push((row, order));
        }
    }
    let Some((row, order)) = fitting.first().cloned() else {
        anyhow::bail!(
            "the trials in {} do not fit protocol {} with seed {seed}{} in any order\n  fix: give \
             the protocol, --seed and --planner the session was started with",
            dir.join(log::TRIALS).display(),
            protocol_path.display(),
            opts.planner
                .as_ref()
                .map_or(String::new(), |p| format!(" and planner {p}"))
        );
    };
    if fitting.len() > 1 {
        report.not_rebuilt.push(format!(
            "condition order: {} orders fit the {} logged trials; the participant's row {row} \
             was taken. Check condition_order in {} against your notes",
            fitting.len(),
            rows.len(),
            log::MANIFEST
        ));
    }
    let (condition_order, block_order) = order.names(&study);
    let events = log::read_events(dir).unwrap_or_default();
    let created_at = match events.iter().find(|e| e.kind == "session_start") {
        Some(e) => e.wall.clone(),
        None => {
            report.not_rebuilt.push(
                "created_at: events.log has no session_start; the repair time was written".into(),
            );
            log::utc_now()
        }
    };
    report
        .not_rebuilt
        .push("simulated_human: not recorded outside the manifest; left empty (null)".into());
    report.not_rebuilt.push(format!(
        "program_version: the version that ran the session is unknown; this one ({}) was written",
        env!("CARGO_PKG_VERSION")
    ));
    report.rebuilt.push(format!(
        "{}: from protocol {} (sha256 {}), seed {seed}, participant {participant}, session \
         {session}, Latin-square row {row}, checked against {} logged trials",
        log::MANIFEST,
        protocol_path.display(),
        protocol::hash(&text),
        rows.len()
    ));
    let uses_square = order.latin_square_row.is_some();
    Ok(Manifest {
        format: 1,
        program: env!("CARGO_PKG_NAME").into(),
        program_version: env!("CARGO_PKG_VERSION").into(),
        study: study.name.clone(),
        protocol_path: protocol_path.display().to_string(),
        protocol_sha256: protocol::hash(&text),
        protocol_text: text,
        participant: participant.clone(),
        participant_number: participant_number(&participant),
        session,
        created_at,
        seed,
        latin_square_row: uses_square.then_some(row),
        square_rows: Order::square_rows(&study, row),
        condition_order,
        block_order,
        planner_override: opts.planner.clone(),
        simulated_human: None,
        resolved: study,
    })
}

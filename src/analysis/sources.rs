//! Which sessions an analysis reads, and what it refuses to pool without being told.
//!
//! A folder handed to `analyze` may hold several studies, several versions of one protocol, or
//! several sessions of one participant (a repeat, a session started again after an edit). Each
//! silently pooled would make numbers nobody can trust: P01 of two studies counted as one
//! subject, a 12-trial and a 40-trial version averaged together. So the sessions are chosen
//! here, from their manifests and events.log, before a row is read: unfinished sessions and the
//! researcher's exclusions are left out (and listed), and different studies, protocol versions
//! or repeated sessions are refused unless the researcher says `--pool` (or `--latest`).

use crate::study::{log, resume};
use anyhow::{Result, bail};
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// What the researcher asked for.
#[derive(Debug, Clone, Default)]
pub struct Selection {
    /// Pool different studies, protocol versions and repeated sessions (`--pool`). Pooled
    /// studies keep their participants apart: a subject is then `study/participant`.
    pub pool: bool,
    /// Of a participant's several completed sessions, analyse only the last (`--latest`).
    pub latest: bool,
    /// Participants left out, with the reason the report gives (`--exclude`, `--exclusions`).
    pub exclude: BTreeMap<String, String>,
}

/// One session read (or left out).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct SessionInfo {
    pub study: String,
    pub protocol_sha256: String,
    pub participant: String,
    pub session: String,
    /// The simulated human's spec for a headless session; absent for a person.
    pub simulated_human: Option<String>,
    /// A planner that replaced the protocol's for every block (`--planner`).
    pub planner_override: Option<String>,
    /// The condition orders one counterbalancing cycle holds (the balanced Latin square's rows;
    /// 1 for a fixed or shuffled order): a balanced study runs a whole number of cycles.
    pub orders: usize,
    pub dir: String,
}

/// A session left out, and why.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Excluded {
    pub participant: String,
    pub session: String,
    pub reason: String,
}

/// What an analysis of study sessions read: the report opens with it.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct Sources {
    pub sessions: Vec<SessionInfo>,
    pub excluded: Vec<Excluded>,
    /// Sessions kept that a reader of the paper should hear about: the operator skipped the
    /// screening, or the session is a second one after the participant was screened out.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub flagged: Vec<Excluded>,
    /// `--pool` joined what differs (studies, protocol versions or sessions of one participant).
    pub pooled: bool,
}

impl Sources {
    /// Every study with the protocol versions (sha256) its sessions ran.
    pub fn studies(&self) -> BTreeMap<&str, BTreeSet<&str>> {
        let mut out: BTreeMap<&str, BTreeSet<&str>> = BTreeMap::new();
        for s in &self.sessions {
            out.entry(&s.study).or_default().insert(&s.protocol_sha256);
        }
        out
    }

    /// The counterbalancing cycle of the sessions' protocol (the largest, if pooled).
    pub fn orders(&self) -> usize {
        self.sessions
            .iter()
            .map(|s| s.orders)
            .max()
            .unwrap_or(1)
            .max(1)
    }

    /// Who the participants were, in a word or two for every power row: `people`,
    /// `simulated (SPEC)` or `mixed`.
    pub fn participants(&self) -> String {
        let simulated: BTreeSet<&str> = self
            .sessions
            .iter()
            .filter_map(|s| s.simulated_human.as_deref())
            .collect();
        match self
            .sessions
            .iter()
            .filter(|s| s.simulated_human.is_some())
            .count()
        {
            0 => "people".into(),
            n if n == self.sessions.len() => format!(
                "simulated ({})",
                simulated.into_iter().collect::<Vec<_>>().join(", ")
            ),
            _ => "mixed (people and simulated)".into(),
        }
    }

    /// Whether the sessions' protocol crosses the block orders with the condition order (then
    /// a cycle counts pairs of orders, not condition orders).
    pub fn crossed(&self) -> bool {
        self.sessions.iter().any(|s| {
            log::read_manifest(Path::new(&s.dir)).is_ok_and(|m| m.resolved.counterbalance.crossed)
        })
    }

    /// True when any session was run by a simulated participant (its answers are made up).
    pub fn any_simulated(&self) -> bool {
        self.sessions.iter().any(|s| s.simulated_human.is_some())
    }
}

/// A trials.csv to read, with the prefix its subjects get (`study/` when studies are pooled).
#[derive(Debug, Clone, PartialEq)]
pub struct Chosen {
    pub trials: PathBuf,
    pub subject_prefix: String,
}

/// Chooses the sessions to analyse among `trials` (every trials.csv found, sorted).
pub fn choose(trials: &[PathBuf], sel: &Selection) -> Result<(Vec<Chosen>, Sources)> {
    let mut sources = Sources {
        pooled: sel.pool,
        ..Sources::default()
    };
    let mut kept: Vec<(PathBuf, SessionInfo)> = Vec::new();
    for file in trials {
        let dir = file.parent().unwrap_or(Path::new("."));
        let info = info(dir);
        let leave_out = |reason: String| Excluded {
            participant: info.participant.clone(),
            session: info.session.clone(),
            reason,
        };
        if let Some(reason) = sel.exclude.get(&info.participant) {
            sources
                .excluded
                .push(leave_out(format!("excluded: {reason}")));
        } else if let Some(why) = screened_out(dir) {
            sources.excluded.push(leave_out(why));
        } else if has_events(dir) && !resume::is_complete(dir) {
            let why = "unfinished (no session_complete in events.log)".to_string();
            sources.excluded.push(leave_out(why));
        } else {
            if let Some(why) = screening_note(dir) {
                sources.flagged.push(leave_out(why));
            }
            kept.push((file.clone(), info));
        }
    }
    for name in sel.exclude.keys() {
        if !sources.excluded.iter().any(|e| &e.participant == name) {
            bail!(
                "--exclude names participant {name}, who has no session under the folder\n  fix: \
                 check the ID (IDs are case-sensitive)"
            );
        }
    }
    keep_one_session_each(&mut kept, sel, &mut sources)?;
    let studies: BTreeSet<&str> = kept.iter().map(|(_, i)| i.study.as_str()).collect();
    refuse_mixed(&kept, &studies, sel)?;
    let prefix = studies.len() > 1;
    let chosen = kept
        .iter()
        .map(|(f, i)| Chosen {
            trials: f.clone(),
            subject_prefix: if prefix {
                format!("{}/", i.study)
            } else {
                String::new()
            },
        })
        .collect();
    sources.sessions = kept.into_iter().map(|(_, i)| i).collect();
    if sources.sessions.is_empty() {
        bail!(
            "no session is left to analyse: {} left out ({})\n  fix: {}",
            sources.excluded.len(),
            sources
                .excluded
                .iter()
                .map(|e| format!("{} {}: {}", e.participant, e.session, e.reason))
                .collect::<Vec<_>>()
                .join("; "),
            match sources
                .excluded
                .iter()
                .all(|e| e.reason.starts_with("screened out"))
            {
                true =>
                    "every session was screened out, which leaves no trials to analyse; \
                         run participants who pass the screening",
                false => "finish or resume the unfinished sessions, or change the exclusions",
            }
        );
    }
    Ok((chosen, sources))
}

/// Why a session is left out as screened out (a failed screening or practice short of its
/// criterion: its events.log line), or None.
fn screened_out(dir: &Path) -> Option<String> {
    let events = crate::study::log::read_events(dir).ok()?;
    let e = events.iter().find(|e| e.kind == "screened_out")?;
    Some(format!("screened out ({})", e.detail))
}

/// Why a kept session's screening is worth a note: the operator skipped the form (the
/// participant was let through unscreened), or it follows a session in which the participant
/// was screened out.
fn screening_note(dir: &Path) -> Option<String> {
    let events = log::read_events(dir).ok()?;
    let mut why = Vec::new();
    if events
        .iter()
        .any(|e| e.kind == "skip" && e.detail.starts_with("screening:"))
    {
        why.push("the operator skipped the screening".to_string());
    }
    let earlier = events.iter().find(|e| e.kind == "repeat_participant");
    if let Some(e) = earlier
        && e.detail.contains("the screened-out one is")
    {
        why.push(format!(
            "a second session after a screened-out one ({})",
            e.detail
        ));
    }
    (!why.is_empty()).then(|| why.join("; "))
}

/// A participant with several completed sessions of one study: refused, or the last kept
/// (`--latest`), or all pooled (`--pool`).
fn keep_one_session_each(
    kept: &mut Vec<(PathBuf, SessionInfo)>,
    sel: &Selection,
    sources: &mut Sources,
) -> Result<()> {
    let mut by_person: BTreeMap<(String, String), Vec<usize>> = BTreeMap::new();
    for (i, (_, info)) in kept.iter().enumerate() {
        let key = (info.study.clone(), info.participant.clone());
        by_person.entry(key).or_default().push(i);
    }
    let repeated: Vec<_> = by_person.iter().filter(|(_, v)| v.len() > 1).collect();
    if repeated.is_empty() || sel.pool {
        return Ok(());
    }
    if !sel.latest {
        let list: Vec<String> = repeated
            .iter()
            .map(|((study, p), v)| {
                let names: Vec<&str> = v.iter().map(|&i| kept[i].1.session.as_str()).collect();
                format!("{p} of {study}: {}", names.join(", "))
            })
            .collect();
        bail!(
            "more than one completed session of a participant: {}\n  fix: pass --latest to \
             analyse each participant's last session, --pool to average them all, or --exclude \
             the participant",
            list.join("; ")
        );
    }
    let mut drop = BTreeSet::new();
    for (_, v) in repeated {
        let last = *v
            .iter()
            .max_by(|&&a, &&b| kept[a].1.session.cmp(&kept[b].1.session))
            .expect("a repeated participant has sessions");
        drop.extend(v.iter().copied().filter(|&i| i != last));
    }
    let mut i = 0;
    kept.retain(|(_, info)| {
        let gone = drop.contains(&i);
        i += 1;
        if gone {
            sources.excluded.push(Excluded {
                participant: info.participant.clone(),
                session: info.session.clone(),
                reason: "an earlier session of the participant (--latest)".into(),
            });
        }
        !gone
    });
    Ok(())
}

/// Different studies, or different versions of one protocol, are not pooled unless asked.
fn refuse_mixed(
    kept: &[(PathBuf, SessionInfo)],
    studies: &BTreeSet<&str>,
    sel: &Selection,
) -> Result<()> {
    if sel.pool {
        return Ok(());
    }
    if studies.len() > 1 {
        let names: Vec<&str> = studies.iter().copied().collect();
        bail!(
            "the folder holds {} studies ({}); analysing them together would count participants \
             of different studies with the same ID as one subject\n  fix: analyse one study's \
             folder (data/<study>), or pass --pool to pool them (subjects become study/participant)",
            names.len(),
            names.join(", ")
        );
    }
    let versions: BTreeMap<&str, Vec<&str>> = kept.iter().fold(BTreeMap::new(), |mut m, (_, i)| {
        m.entry(i.protocol_sha256.as_str())
            .or_insert_with(Vec::new)
            .push(i.participant.as_str());
        m
    });
    if versions.len() > 1 {
        let list: Vec<String> = versions
            .iter()
            .map(|(h, ps)| format!("sha256 {} ({})", short(h), ps.join(", ")))
            .collect();
        bail!(
            "the sessions ran {} versions of the protocol: {}\n  fix: analyse one version's \
             sessions (--exclude the others' participants), or pass --pool to pool the versions",
            versions.len(),
            list.join("; ")
        );
    }
    Ok(())
}

/// Orders in one counterbalancing cycle of `study` (crossed: pairs of condition and block
/// orders).
fn orders(study: &crate::study::protocol::Study) -> usize {
    use crate::study::protocol::Ordering;
    match study.counterbalance.conditions {
        Ordering::LatinSquare => crate::study::counterbalance::cycle(study),
        Ordering::Fixed | Ordering::Random => 1,
    }
}

fn short(hash: &str) -> &str {
    &hash[..hash.len().min(12)]
}

fn has_events(dir: &Path) -> bool {
    dir.join(log::EVENTS).is_file()
}

/// The session's identity from its manifest; a folder without one (a bare trials.csv) is named
/// by where it lies (`<study>/<participant>/<session>`), with no protocol hash.
fn info(dir: &Path) -> SessionInfo {
    let name = |p: Option<&Path>| {
        p.and_then(Path::file_name)
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    match log::read_manifest(dir) {
        Ok(m) => SessionInfo {
            study: m.study,
            protocol_sha256: m.protocol_sha256,
            participant: m.participant,
            session: m.session,
            simulated_human: m.simulated_human,
            planner_override: m.planner_override,
            orders: orders(&m.resolved),
            dir: dir.display().to_string(),
        },
        Err(_) => SessionInfo {
            study: name(dir.parent().and_then(Path::parent)),
            protocol_sha256: String::new(),
            participant: name(dir.parent()),
            session: name(Some(dir)),
            simulated_human: None,
            planner_override: None,
            orders: 1,
            dir: dir.display().to_string(),
        },
    }
}

/// Reads `--exclusions FILE`: a CSV with columns `participant` and `reason`.
pub fn read_exclusions(path: &Path) -> Result<BTreeMap<String, String>> {
    let text = crate::text::read_text(path).map_err(|(e, fix)| {
        let fix = if fix.is_empty() {
            "check the path".into()
        } else {
            fix
        };
        anyhow::anyhow!(
            "cannot read --exclusions {}: {e}\n  fix: {fix}",
            path.display()
        )
    })?;
    let mut rdr = csv::Reader::from_reader(text.as_bytes());
    let headers = rdr.headers()?.clone();
    let col = |name: &str| headers.iter().position(|h| h.trim() == name);
    let (Some(p), r) = (col("participant"), col("reason")) else {
        bail!(
            "{} has no `participant` column\n  fix: write a CSV whose header is \
             `participant,reason`, one excluded participant per line",
            path.display()
        );
    };
    let mut out = BTreeMap::new();
    for (i, row) in rdr.records().enumerate() {
        let row = row.map_err(|e| anyhow::anyhow!("{} line {}: {e}", path.display(), i + 2))?;
        let id = row.get(p).unwrap_or("").trim();
        if id.is_empty() {
            bail!("{} line {}: no participant", path.display(), i + 2);
        }
        let reason = r.and_then(|r| row.get(r)).unwrap_or("").trim();
        let reason = if reason.is_empty() {
            format!("listed in {}", path.display())
        } else {
            reason.to_string()
        };
        out.insert(id.to_string(), reason);
    }
    Ok(out)
}

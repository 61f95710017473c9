//! Piloting a protocol with many simulated participants in one command
//! (`headless --participants P01-P24 --jobs N`): each participant's session runs exactly as its
//! own `headless` run would (the same files, the same bytes), several at a time.

use super::counterbalance::validate_participant_id;
use super::headless::{self, HeadlessOptions, HeadlessReport};
use super::protocol::{self, Assignment};
use super::resume::find_completed;
use rayon::prelude::*;

/// The participant IDs of a list such as `P01-P24`, `P1-P3,P10` or `A07`: a range keeps the
/// number's width (`P01-P12` gives P01 ... P12; `P1-P12` gives P1 ... P12).
pub fn parse_participants(spec: &str) -> Result<Vec<String>, String> {
    let mut out = Vec::new();
    for part in spec.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        match part.split_once('-') {
            Some((a, b)) if split_number(a).is_some() && split_number(b).is_some() => {
                let (pa, na, width) = split_number(a).expect("checked");
                let (pb, nb, _) = split_number(b).expect("checked");
                if pa != pb || na > nb {
                    return Err(format!(
                        "'{part}' is not a range: write it as P01-P24 (one prefix, the first \
                         number not above the last)"
                    ));
                }
                if nb - na >= 10_000 {
                    return Err(format!("'{part}' has more than 10 000 participants"));
                }
                out.extend((na..=nb).map(|n| format!("{pa}{n:0width$}")));
            }
            _ => out.push(part.to_string()),
        }
    }
    if out.is_empty() {
        return Err("no participant IDs: give e.g. --participants P01-P24".into());
    }
    for id in &out {
        validate_participant_id(id)?;
    }
    let mut seen = std::collections::BTreeSet::new();
    if let Some(dup) = out.iter().find(|id| !seen.insert(id.as_str())) {
        return Err(format!("participant {dup} is listed twice"));
    }
    Ok(out)
}

/// (prefix, number, digits) of an ID that ends in a number, e.g. "P07" -> ("P", 7, 2).
fn split_number(id: &str) -> Option<(&str, u64, usize)> {
    let digits = id.len() - id.trim_end_matches(|c: char| c.is_ascii_digit()).len();
    if digits == 0 || digits > 12 {
        return None;
    }
    let (prefix, number) = id.split_at(id.len() - digits);
    Some((prefix, number.parse().ok()?, digits))
}

/// What [`run`] did: a report (or the error) per participant it ran, in the order given, and
/// what the operator should know (participants left alone, sessions run one at a time).
pub struct Pilot {
    pub reports: Vec<(String, anyhow::Result<HeadlessReport>)>,
    /// Participants left alone because they had completed the study: their completed session.
    pub skipped: Vec<(String, std::path::PathBuf)>,
    pub notes: Vec<String>,
}

/// Runs (or resumes) every participant's session, `jobs` at a time, calling `done` as each one
/// ends. A participant who already has a completed session of the study under the output
/// folder is left alone (so the same command run again after a failure finishes only what is
/// missing). A protocol whose Latin-square rows go to the next free slot depends on the order
/// sessions finish in, so it runs one at a time whatever `jobs` says.
pub fn run(
    template: &HeadlessOptions,
    participants: &[String],
    jobs: usize,
    done: &(dyn Fn(&str) + Sync),
) -> anyhow::Result<Pilot> {
    let study = protocol::load(&template.protocol)?;
    let mut notes = Vec::new();
    let mut jobs = jobs.max(1);
    if study.counterbalance.assign == Assignment::NextFreeSlot && jobs > 1 {
        jobs = 1;
        notes.push(
            "counterbalance.assign = \"next_free_slot\" gives each participant the row least used \
             by the sessions finished before theirs, so the participants ran one at a time"
                .to_string(),
        );
    }
    let completed = |id: &str| {
        (!template.new_session)
            .then(|| find_completed(&template.out, &study.name, id))
            .flatten()
    };
    let skipped: Vec<(String, std::path::PathBuf)> = participants
        .iter()
        .filter_map(|id| completed(id).map(|dir| (id.clone(), dir)))
        .collect();
    let (done_before, to_run): (Vec<&String>, Vec<&String>) = participants
        .iter()
        .partition(|id| skipped.iter().any(|(s, _)| s == *id));
    let screened = |id: &&String| {
        skipped
            .iter()
            .any(|(s, dir)| s == *id && super::resume::is_screened_out(dir))
    };
    let (out_before, done_before): (Vec<&String>, Vec<&String>) =
        done_before.into_iter().partition(screened);
    for (ids, what) in [
        (done_before, "already completed"),
        (out_before, "were screened out of"),
    ] {
        if !ids.is_empty() {
            let ids: Vec<&str> = ids.iter().map(|s| s.as_str()).collect();
            notes.push(format!(
                "{} {what} this study under {} and were left as they are",
                ids.join(", "),
                template.out.display()
            ));
        }
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| anyhow::anyhow!("could not start {jobs} worker threads: {e}"))?;
    let reports = pool.install(|| {
        to_run
            .par_iter()
            .map(|id| {
                let opts = HeadlessOptions {
                    participant: id.to_string(),
                    ..template.clone()
                };
                let r = headless::run(&opts);
                done(id);
                (id.to_string(), r)
            })
            .collect()
    });
    Ok(Pilot {
        reports,
        skipped,
        notes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_keep_their_width_and_lists_mix() {
        assert_eq!(
            parse_participants("P01-P03").unwrap(),
            ["P01", "P02", "P03"]
        );
        assert_eq!(parse_participants("P9-P11").unwrap(), ["P9", "P10", "P11"]);
        assert_eq!(
            parse_participants("A1, P07,P10-P11").unwrap(),
            ["A1", "P07", "P10", "P11"]
        );
        assert!(
            parse_participants("P05-P02")
                .unwrap_err()
                .contains("not a range")
        );
        assert!(
            parse_participants("P01-Q03")
                .unwrap_err()
                .contains("not a range")
        );
        assert!(parse_participants("P01,P01").unwrap_err().contains("twice"));
        assert!(parse_participants("").is_err());
        assert!(parse_participants("P 1").is_err(), "IDs are validated");
        assert!(
            parse_participants("P0-P99999")
                .unwrap_err()
                .contains("10 000")
        );
    }
}

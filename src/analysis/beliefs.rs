//! What the robot believed about each participant: the beliefs.csv rows of every session under
//! the data folder, joined with their completed trials (block, condition, trial in block), and
//! summarised as the entropy of each belief over the trials of a block (bits; log2 of the number
//! of values for a uniform belief, 0 once the robot is sure), per condition, over participants.
//! Aborted attempts are left out, as `analyze` leaves them out everywhere.

use super::stats::describe;
use crate::study::log::{self, BeliefRow, Status, TrialRow};
use anyhow::{Context, Result};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One logged probability of one completed trial, with where the trial sits.
#[derive(Clone, Debug, PartialEq)]
pub struct BeliefPoint {
    pub participant: String,
    pub condition: String,
    pub block: String,
    pub environment: String,
    pub trial_in_block: usize,
    pub planner: String,
    pub variable: String,
    pub value: String,
    pub probability: f64,
}

/// The mean entropy of one variable's belief after trial `trial_in_block` of a condition's
/// blocks, over participants (a participant with several blocks of the condition counts once,
/// with their mean).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EntropyPoint {
    pub condition: String,
    pub variable: String,
    pub trial_in_block: usize,
    pub n: usize,
    pub mean_bits: f64,
    pub se_bits: f64,
}

/// Every belief row of the analysed sessions (folder, subject prefix: [`super::sources`]) whose
/// trial was completed; empty when no session logged any.
pub fn load(sessions: &[(PathBuf, String)]) -> Result<Vec<BeliefPoint>> {
    let mut out = Vec::new();
    for (session, prefix) in sessions {
        let file = session.join(log::BELIEFS);
        if !file.is_file() {
            continue;
        }
        let rows: Vec<BeliefRow> = rows_that_parse(&file)?;
        let trials: Vec<TrialRow> = rows_that_parse(&session.join(log::TRIALS))?;
        for b in rows {
            let Some(t) = trials.iter().find(|t| {
                t.status == Status::Completed
                    && t.trial_overall == b.trial_overall
                    && t.attempt == b.attempt
            }) else {
                continue;
            };
            out.push(BeliefPoint {
                participant: format!("{prefix}{}", b.participant),
                condition: t.condition.clone(),
                block: t.block.clone(),
                environment: t.environment.clone(),
                trial_in_block: t.trial_in_block,
                planner: b.planner,
                variable: b.variable,
                value: b.value,
                probability: b.probability,
            });
        }
    }
    Ok(out)
}

/// The rows of a CSV that parse: the table's loader has already failed on (or, with
/// `--skip-bad-rows`, listed) the bad rows of trials.csv, and a belief row without its trial is
/// left out like its trial.
fn rows_that_parse<T: for<'de> serde::Deserialize<'de>>(path: &Path) -> Result<Vec<T>> {
    let mut r = csv::ReaderBuilder::new()
        .flexible(true)
        .from_path(path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    Ok(r.deserialize().filter_map(Result::ok).collect())
}

/// Shannon entropy in bits of a distribution (zero probabilities add nothing).
pub fn entropy_bits(ps: impl IntoIterator<Item = f64>) -> f64 {
    ps.into_iter()
        .filter(|&p| p > 0.0)
        .map(|p| -p * p.log2())
        .sum()
}

/// The entropy of each variable's belief per condition and trial in block, over participants.
pub fn entropy(points: &[BeliefPoint]) -> Vec<EntropyPoint> {
    // (condition, variable, trial, participant, block) -> probabilities
    type Key = (String, String, usize, String, String);
    let mut beliefs: BTreeMap<Key, Vec<f64>> = BTreeMap::new();
    for p in points {
        let key = (
            p.condition.clone(),
            p.variable.clone(),
            p.trial_in_block,
            p.participant.clone(),
            p.block.clone(),
        );
        beliefs.entry(key).or_default().push(p.probability);
    }
    // (condition, variable, trial) -> participant -> entropies of their blocks
    let mut per: BTreeMap<(String, String, usize), BTreeMap<String, Vec<f64>>> = BTreeMap::new();
    for ((c, v, t, who, _), ps) in beliefs {
        per.entry((c, v, t))
            .or_default()
            .entry(who)
            .or_default()
            .push(entropy_bits(ps));
    }
    per.into_iter()
        .map(|((condition, variable, trial_in_block), people)| {
            let means: Vec<f64> = people.values().map(|h| describe(h).mean).collect();
            let d = describe(&means);
            EntropyPoint {
                condition,
                variable,
                trial_in_block,
                n: d.n,
                mean_bits: d.mean,
                se_bits: if d.n < 2 { 0.0 } else { d.se },
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(who: &str, trial: usize, value: &str, p: f64) -> BeliefPoint {
        BeliefPoint {
            participant: who.into(),
            condition: "unified".into(),
            block: "b".into(),
            environment: "highway".into(),
            trial_in_block: trial,
            planner: "unified".into(),
            variable: "phi".into(),
            value: value.into(),
            probability: p,
        }
    }

    #[test]
    fn entropy_is_in_bits_and_averaged_over_participants() {
        assert_eq!(entropy_bits([0.5, 0.5]), 1.0);
        assert_eq!(entropy_bits([0.25; 4]), 2.0);
        assert_eq!(entropy_bits([1.0, 0.0]), 0.0);
        // SciPy: scipy.stats.entropy([0.7, 0.2, 0.1], base=2) = 1.1567796494470395
        assert!((entropy_bits([0.7, 0.2, 0.1]) - 1.156_779_649_447_039_5).abs() < 1e-12);
        let pts = [
            point("P1", 1, "a", 0.5),
            point("P1", 1, "b", 0.5),
            point("P2", 1, "a", 1.0),
            point("P2", 1, "b", 0.0),
            point("P1", 2, "a", 1.0),
        ];
        let e = entropy(&pts);
        assert_eq!(e.len(), 2);
        assert_eq!((e[0].trial_in_block, e[0].n, e[0].mean_bits), (1, 2, 0.5));
        assert!((e[0].se_bits - 0.5).abs() < 1e-12, "sd 0.7071 / sqrt 2");
        assert_eq!((e[1].trial_in_block, e[1].n, e[1].mean_bits), (2, 1, 0.0));
    }
}

//! One logged trial, loaded for playback: its World, every tick's state with the running
//! measures, and (when its planner keeps one) the robot's belief after every tick.
//!
//! Everything is computed once at load, so that the window can jump to any tick at once.

use super::belief::{self, BeliefTrack};
use crate::study::log::{self, Status, TickRow, TrialRow};
use crate::study::protocol::world_for;
use crate::world::{State, World};
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// One tick as shown: the state after it and the trial's measures summed up to it.
#[derive(Clone, Debug, PartialEq)]
pub struct TickFrame {
    pub state: State,
    /// Trial time (s) of the state.
    pub t: f64,
    /// Lane progress (m) and collisions summed over ticks 1..=this one.
    pub lane_progress: f64,
    pub collisions: u32,
    /// The cars touch in this state.
    pub contact: bool,
}

/// Which trial the user asked for, and what the session has.
#[derive(Clone, Debug, PartialEq)]
pub struct TrialChoice {
    pub trial: usize,
    /// A particular attempt; `None` picks the completed one, else the last.
    pub attempt: Option<u32>,
}

#[derive(Clone, Debug)]
pub struct Recording {
    pub session_dir: PathBuf,
    pub participant: String,
    pub row: TrialRow,
    pub world: World,
    /// The block had an autonomous car (its parked state is not drawn otherwise).
    pub robot_present: bool,
    /// Frame k is the state after tick k; frame 0 is the start state.
    pub frames: Vec<TickFrame>,
    pub belief: Option<BeliefTrack>,
}

impl Recording {
    /// Loads trial `choice` of the session in `session_dir`, rebuilding its planner's belief.
    pub fn load(session_dir: &Path, choice: &TrialChoice) -> Result<Recording> {
        let (manifest, rows) = super::open_session(session_dir)?;
        let index = pick(&rows, choice)?;
        let row = &rows[index];
        let block = manifest.block(&row.block).with_context(|| {
            format!(
                "trial {} names block '{}', which the manifest's protocol does not have; the \
                 manifest or trials.csv was edited or belongs to another session",
                row.trial_overall, row.block
            )
        })?;
        let ticks = log::read_ticks(&session_dir.join(&row.tick_file)).with_context(|| {
            format!(
                "trial {} (attempt {}): cannot read its tick file",
                row.trial_overall, row.attempt
            )
        })?;
        if ticks.is_empty() {
            anyhow::bail!(
                "{} has no rows, not even the start state; the file was truncated - run \
                 `influence-sim replay {}` to check the session",
                session_dir.join(&row.tick_file).display(),
                session_dir.display()
            );
        }
        let world = world_for(block);
        let belief =
            belief::reconstruct(session_dir, &manifest, &rows, index, block, &world, &ticks)?;
        Ok(Recording {
            session_dir: session_dir.to_path_buf(),
            participant: manifest.participant.clone(),
            row: row.clone(),
            robot_present: block.planner.is_some(),
            frames: frames(&ticks),
            world,
            belief,
        })
    }

    /// The last tick (frames.len() - 1).
    pub fn last_tick(&self) -> usize {
        self.frames.len() - 1
    }
}

/// The running sums of the tick rows.
pub fn frames(ticks: &[TickRow]) -> Vec<TickFrame> {
    let mut lane_progress = 0.0;
    let mut collisions = 0;
    ticks
        .iter()
        .enumerate()
        .map(|(i, r)| {
            if i > 0 {
                lane_progress += r.lane_progress;
                collisions += r.collision as u32;
            }
            TickFrame {
                state: r.state(),
                t: r.t,
                lane_progress,
                collisions,
                contact: r.contact,
            }
        })
        .collect()
}

/// The trials.csv row for `choice`, or an error listing the trials there are.
fn pick(rows: &[TrialRow], choice: &TrialChoice) -> Result<usize> {
    let of_trial: Vec<usize> = (0..rows.len())
        .filter(|&i| rows[i].trial_overall == choice.trial)
        .collect();
    if of_trial.is_empty() {
        anyhow::bail!(
            "this session has no trial {}; {}. Give one of those to --watch",
            choice.trial,
            describe_trials(rows)
        );
    }
    let picked = match choice.attempt {
        Some(a) => of_trial
            .iter()
            .copied()
            .find(|&i| rows[i].attempt == a)
            .with_context(|| {
                let have: Vec<String> = of_trial
                    .iter()
                    .map(|&i| format!("{} ({:?})", rows[i].attempt, rows[i].status).to_lowercase())
                    .collect();
                format!(
                    "trial {} has no attempt {a}; its attempts are {}",
                    choice.trial,
                    have.join(", ")
                )
            }),
        None => Ok(of_trial
            .iter()
            .copied()
            .find(|&i| rows[i].status == Status::Completed)
            .or_else(|| {
                of_trial
                    .iter()
                    .copied()
                    .rev()
                    .find(|&i| rows[i].status != Status::Interrupted)
            })
            .unwrap_or(*of_trial.last().expect("not empty"))),
    }?;
    if rows[picked].status == Status::Interrupted {
        anyhow::bail!(
            "attempt {} of trial {} was cut off by a crash: its ticks were lost with the process, \
             so there is nothing to play back; {}",
            rows[picked].attempt,
            choice.trial,
            describe_trials(rows)
        );
    }
    Ok(picked)
}

/// "its trials are 1-4, 6 (trial 2 also has an aborted attempt)" style summary of trials.csv.
pub fn describe_trials(rows: &[TrialRow]) -> String {
    let mut numbers: Vec<usize> = rows.iter().map(|r| r.trial_overall).collect();
    numbers.sort_unstable();
    numbers.dedup();
    if numbers.is_empty() {
        return "its trials.csv lists no trials yet".into();
    }
    let mut ranges: Vec<String> = Vec::new();
    let mut i = 0;
    while i < numbers.len() {
        let mut j = i;
        while j + 1 < numbers.len() && numbers[j + 1] == numbers[j] + 1 {
            j += 1;
        }
        ranges.push(if j > i {
            format!("{}-{}", numbers[i], numbers[j])
        } else {
            numbers[i].to_string()
        });
        i = j + 1;
    }
    let mut redone: Vec<String> = numbers
        .iter()
        .filter(|&&n| rows.iter().filter(|r| r.trial_overall == n).count() > 1)
        .map(|n| n.to_string())
        .collect();
    redone.dedup();
    let mut s = format!("its trials are {}", ranges.join(", "));
    if !redone.is_empty() {
        let which = match redone.len() {
            1 => format!("trial {} has", redone[0]),
            _ => format!("trials {} have", redone.join(", ")),
        };
        s += &format!(" ({which} several attempts: pick one with --attempt)");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(trial: usize, attempt: u32, status: Status) -> TrialRow {
        TrialRow {
            participant: "P1".into(),
            block: "b".into(),
            trial_in_block: trial,
            trial_overall: trial,
            status,
            attempt,
            steps: 10,
            tick_file: format!("ticks/trial_{trial:03}.csv"),
            ..TrialRow::default()
        }
    }

    fn rows() -> Vec<TrialRow> {
        vec![
            row(1, 1, Status::Aborted),
            row(1, 2, Status::Completed),
            row(2, 1, Status::Completed),
            row(3, 1, Status::Completed),
            row(5, 1, Status::Aborted),
        ]
    }

    fn choose(trial: usize, attempt: Option<u32>) -> Result<usize> {
        pick(&rows(), &TrialChoice { trial, attempt })
    }

    #[test]
    fn picks_the_completed_attempt_then_the_last() {
        assert_eq!(choose(1, None).unwrap(), 1);
        assert_eq!(choose(1, Some(1)).unwrap(), 0);
        assert_eq!(choose(5, None).unwrap(), 4);
    }

    #[test]
    fn an_attempt_cut_off_by_a_crash_has_nothing_to_play() {
        let rows = vec![
            row(6, 1, Status::Aborted),
            row(6, 2, Status::Interrupted),
            row(7, 1, Status::Interrupted),
        ];
        let choose = |trial, attempt| pick(&rows, &TrialChoice { trial, attempt });
        // The last attempt that has ticks is shown.
        assert_eq!(choose(6, None).unwrap(), 0);
        for (trial, attempt) in [(7, None), (6, Some(2))] {
            let e = choose(trial, attempt).unwrap_err().to_string();
            assert!(e.contains("cut off by a crash"), "{e}");
        }
    }

    #[test]
    fn an_unknown_trial_lists_the_ones_there_are() {
        let e = format!("{:#}", choose(4, None).unwrap_err());
        assert!(e.contains("no trial 4"), "{e}");
        assert!(e.contains("1-3, 5"), "{e}");
        assert!(e.contains("trial 1 has several attempts"), "{e}");
        let e = format!("{:#}", choose(2, Some(3)).unwrap_err());
        assert!(
            e.contains("no attempt 3") && e.contains("1 (completed)"),
            "{e}"
        );
    }

    #[test]
    fn frames_sum_the_ticks() {
        let w = World::from_kind(crate::world::SceneKind::Highway, 0.05);
        let s = w.start::<rand_chacha::ChaCha8Rng>(None);
        let mut a = TickRow::start(&w, &s);
        let start = a;
        a.lane_progress = 1.5;
        a.collision = true;
        let mut b = a;
        b.lane_progress = 0.25;
        b.collision = false;
        let f = frames(&[start, a, b]);
        assert_eq!(f.len(), 3);
        assert_eq!((f[0].lane_progress, f[0].collisions), (0.0, 0));
        assert_eq!((f[1].lane_progress, f[1].collisions), (1.5, 1));
        assert_eq!((f[2].lane_progress, f[2].collisions), (1.75, 1));
    }
}

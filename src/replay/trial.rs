//! Re-simulating one logged trial: from its recorded start state (tick row 0), step the real
//! [`World::step`] with both agents' logged controls, and compare every tick and then the
//! trial's measures with the log.
//!
//! The replay continues from the *replayed* state, never the logged one, so a difference at tick
//! k cannot be papered over by the log's own later rows.

use super::fields::{Value, first_difference};
use super::report::Mismatch;
use crate::influence::history::EventRecorder;
use crate::study::choice;
use crate::study::log::{Manifest, Status, TickRow, TrialRow, read_ticks};
use crate::study::protocol::{Block, ChoiceOption, Manoeuvre, world_for};
use crate::world::{Control, State, TrialEnd, TrialMeasures, World};
use anyhow::{Context, Result};
use std::path::Path;

/// What checking one trial found.
#[derive(Clone, Debug, PartialEq)]
pub struct TrialCheck {
    pub ticks_checked: u64,
    pub mismatch: Option<Mismatch>,
}

impl TrialCheck {
    fn failed(ticks_checked: u64, m: Mismatch) -> Self {
        TrialCheck {
            ticks_checked,
            mismatch: Some(m),
        }
    }
}

/// The ticks re-simulated: the sums so far, how many matched, and the first difference.
struct TickReplay {
    measures: TrialMeasures,
    events: EventRecorder,
    checked: u64,
    mismatch: Option<Mismatch>,
    /// The first tick at which the trial should have ended, and why ([`World::trial_end_at`]).
    end: Option<(u32, TrialEnd)>,
}

impl TickReplay {
    /// The tracker gets the trial's interaction index (0-based within its block), as the study's.
    fn new(world: &World, row: &TrialRow) -> Self {
        TickReplay {
            measures: TrialMeasures::default(),
            events: EventRecorder::new(world, row.trial_in_block.saturating_sub(1)),
            checked: 0,
            mismatch: None,
            end: None,
        }
    }

    fn stop(mut self, m: Mismatch) -> Self {
        self.mismatch = Some(m);
        self
    }
}

/// Replays the trial of one trials.csv row. Errors are logs that cannot be read at all (a
/// missing tick file, a block the manifest does not know); everything readable that disagrees
/// is a [`Mismatch`].
pub fn replay_trial(session_dir: &Path, manifest: &Manifest, row: &TrialRow) -> Result<TrialCheck> {
    let block = manifest.block(&row.block).with_context(|| {
        format!(
            "trials.csv row of trial {} names block '{}', which the manifest's protocol does not \
             have; the manifest or trials.csv was edited or belongs to another session",
            row.trial_overall, row.block
        )
    })?;
    if let Some(m) = check_block(row, block) {
        return Ok(TrialCheck::failed(0, m));
    }
    let path = session_dir.join(&row.tick_file);
    let ticks = read_ticks(&path).with_context(|| {
        format!(
            "trial {} (attempt {}): cannot read its tick file",
            row.trial_overall, row.attempt
        )
    })?;
    let world = world_for(block);
    let script = match Script::of(block, row, &ticks) {
        Ok(s) => s,
        Err(m) => return Ok(TrialCheck::failed(0, *m)),
    };
    let r = replay_ticks(&world, row, &ticks, script.as_ref());
    let mismatch = r
        .mismatch
        .or_else(|| check_measures(row, &r.measures, &r.events))
        .or_else(|| check_end(row, block, r.measures.ticks, r.end));
    Ok(TrialCheck {
        ticks_checked: r.checked,
        mismatch,
    })
}

/// The row's copy of the block's step size and length must be the manifest's.
fn check_block(row: &TrialRow, block: &Block) -> Option<Mismatch> {
    let note = "trials.csv against the block in manifest.json";
    if row.dt.to_bits() != block.dt.to_bits() {
        return Some(
            Mismatch::new(
                row,
                None,
                "dt",
                Value::Float(row.dt),
                Value::Float(block.dt),
            )
            .with_note(note),
        );
    }
    if row.steps != block.steps {
        let (l, r) = (
            Value::Count(row.steps as u64),
            Value::Count(block.steps as u64),
        );
        return Some(Mismatch::new(row, None, "steps", l, r).with_note(note));
    }
    None
}

/// A watch-and-choose trial's script ([`crate::study::choice`]): what the participant's car had
/// to do on every tick, from the trial's start speed, freeze tick and logged choice.
struct Script<'a> {
    start_speed: f64,
    freeze_tick: u32,
    chosen: Option<&'a ChoiceOption>,
}

impl<'a> Script<'a> {
    /// `None` for a driven trial; a mismatch when the logged choice is not one of the block's
    /// options, or is missing though the trial went past its freeze.
    fn of(
        block: &'a Block,
        row: &TrialRow,
        ticks: &[TickRow],
    ) -> Result<Option<Self>, Box<Mismatch>> {
        let Some(choose) = &block.choose else {
            return Ok(None);
        };
        let freeze_tick = choose.freeze_tick(block.dt);
        let chosen = choose.options.iter().find(|o| o.id == row.choice);
        let past_freeze = ticks.len() > freeze_tick as usize + 1;
        let flag = |b: bool| Value::Flag(b);
        if chosen.is_none() && (past_freeze || !row.choice.is_empty()) {
            let note = format!(
                "trials.csv's choice '{}' is not an option of block '{}', and the trial ran past \
                 its freeze at tick {freeze_tick}",
                row.choice, block.name
            );
            let m = Mismatch::new(row, None, "choice", flag(false), flag(true)).with_note(note);
            return Err(Box::new(m));
        }
        let pass = chosen.map(|o| o.manoeuvre == Manoeuvre::Pass);
        if row.chose_pass != pass {
            let note = "trials.csv's chose_pass against the manoeuvre of its choice";
            let (l, r) = (row.chose_pass.unwrap_or(false), pass.unwrap_or(false));
            let m = Mismatch::new(row, None, "chose_pass", flag(l), flag(r)).with_note(note);
            return Err(Box::new(m));
        }
        Ok(Some(Script {
            start_speed: ticks.first().map_or(0.0, |t| t.human_speed),
            freeze_tick,
            chosen,
        }))
    }

    /// The participant's control for the tick from `state`, the trial's events so far in `events`.
    fn control(&self, world: &World, state: &State, events: &EventRecorder) -> Control {
        let chosen = self.chosen.filter(|_| state.tick >= self.freeze_tick);
        let first = events.events().robot_first;
        choice::control(world, state, self.start_speed, chosen, first).sanitized()
    }
}

/// Steps through the tick file, stopping at the first difference.
fn replay_ticks(
    world: &World,
    row: &TrialRow,
    ticks: &[TickRow],
    script: Option<&Script>,
) -> TickReplay {
    let mut r = TickReplay::new(world, row);
    let Some(first) = ticks.first() else {
        let m = Mismatch::new(row, Some(0), "tick", Value::Count(0), Value::Count(0))
            .with_note("the tick file has no rows; row 0 (the start state) is missing");
        return r.stop(m);
    };
    let mut state = first.state();
    let start = TickRow::start(world, &state);
    let legacy = TickRow::legacy_start(&state, world.dt);
    if let Some((field, l, rep)) = first_difference(first, &start)
        && first_difference(first, &legacy).is_some()
    {
        let m = Mismatch::new(row, Some(0), field, l, rep).with_note(
            "row 0 must be the start state with zero controls, its distance and on-road flags, \
             and no event, progress or reward",
        );
        return r.stop(m);
    }
    for (i, logged) in ticks.iter().enumerate().skip(1) {
        let (human, robot) = logged.controls();
        if let Some(script) = script {
            let want = script.control(world, &state, &r.events);
            let pairs = [
                ("human_ctrl_steer", human.steer, want.steer),
                ("human_ctrl_accel", human.accel, want.accel),
            ];
            if let Some((field, l, w)) = pairs.into_iter().find(|p| p.1.to_bits() != p.2.to_bits())
            {
                let m = Mismatch::new(row, Some(i as u32), field, Value::Float(l), Value::Float(w))
                    .with_note("the watch-and-choose script's control for the logged choice");
                return r.stop(m);
            }
        }
        let (next, tick) = match world.step(&state, human, robot) {
            Ok(stepped) => stepped,
            Err(e) => return r.stop(refused(row, i as u32, logged, &e.to_string())),
        };
        let replayed = TickRow::new(&next, human, robot, &tick, logged.planned, world.dt);
        if let Some((field, l, rep)) = first_difference(logged, &replayed) {
            return r.stop(Mismatch::new(row, Some(i as u32), field, l, rep));
        }
        r.measures.add(&tick);
        r.events.record(world, &next, &tick);
        r.checked += 1;
        state = next;
        if r.end.is_none()
            && let Some(end) = world.trial_end_at(&state.human, state.tick, row.steps)
        {
            r.end = Some((i as u32, end));
        }
    }
    r
}

/// A logged control World::step refuses (not finite): the logger only records finite controls,
/// so the tick file was damaged or edited.
fn refused(row: &TrialRow, tick: u32, logged: &TickRow, why: &str) -> Mismatch {
    let controls = [
        ("human_ctrl_steer", logged.human_ctrl_steer),
        ("human_ctrl_accel", logged.human_ctrl_accel),
        ("robot_ctrl_steer", logged.robot_ctrl_steer),
        ("robot_ctrl_accel", logged.robot_ctrl_accel),
    ];
    let (field, x) = controls
        .into_iter()
        .find(|(_, x)| !x.is_finite())
        .unwrap_or(controls[0]);
    Mismatch::new(row, Some(tick), field, Value::Float(x), Value::Float(x))
        .with_note(format!("World::step refused the logged controls ({why})"))
}

/// The trial's measures in trials.csv against the ones summed over the replayed ticks.
fn check_measures(row: &TrialRow, m: &TrialMeasures, e: &EventRecorder) -> Option<Mismatch> {
    use Value::{Count, Flag, Float};
    let events = e.events();
    let pairs = [
        ("ticks", Count(row.ticks as u64), Count(m.ticks as u64)),
        (
            "lane_progress",
            Float(row.lane_progress),
            Float(m.lane_progress),
        ),
        (
            "collisions",
            Count(row.collisions as u64),
            Count(m.collisions as u64),
        ),
        (
            "robot_reward",
            Float(row.robot_reward),
            Float(m.robot_reward),
        ),
        ("human_score", Float(row.human_score), Float(m.human_score)),
        (
            "min_distance",
            Float(row.min_distance),
            Float(m.min_distance),
        ),
        (
            "off_road_ticks",
            Count(row.off_road_ticks as u64),
            Count(m.off_road_ticks as u64),
        ),
        (
            "robot_first",
            Flag(row.robot_first),
            Flag(events.robot_first),
        ),
    ];
    // A session of a version before the column has no robot_ahead_at_end to check.
    let ahead = row.robot_ahead_at_end.map(|logged| {
        let replayed = events.robot_ahead_at_end;
        ("robot_ahead_at_end", Flag(logged), Flag(replayed))
    });
    if let Some((field, l, r)) = pairs.into_iter().chain(ahead).find(|(_, l, r)| !l.same(*r)) {
        return Some(
            Mismatch::new(row, None, field, l, r).with_note("summed over the replayed ticks"),
        );
    }
    None
}

/// Where the trial stopped against where the replay says it had to: a completed trial at the
/// first tick its end condition held, with that reason; an aborted one within the block's steps.
/// A completed row of a version before `end_reason` always ran the block's full length.
fn check_end(
    row: &TrialRow,
    block: &Block,
    ticks: u32,
    end: Option<(u32, TrialEnd)>,
) -> Option<Mismatch> {
    use Value::Count;
    let fail = |want: u32, note: String| {
        Some(
            Mismatch::new(row, None, "ticks", Count(ticks as u64), Count(want as u64))
                .with_note(note),
        )
    };
    match row.status {
        Status::Aborted | Status::Interrupted if ticks > block.steps => fail(
            block.steps,
            format!(
                "an aborted trial must have at most the block's {} steps",
                block.steps
            ),
        ),
        Status::Aborted | Status::Interrupted => None,
        Status::Completed if row.end_reason.is_empty() => {
            if ticks == block.steps {
                return None;
            }
            let note = format!(
                "a completed trial of a version before end_reason must have exactly the block's \
                 {} steps",
                block.steps
            );
            fail(block.steps, note)
        }
        Status::Completed => {
            let Some((at, why)) = end else {
                return fail(
                    block.steps,
                    format!("the trial never reached its end in {ticks} ticks"),
                );
            };
            if at != ticks {
                return fail(
                    at,
                    format!("the trial had to end at tick {at} ({})", why.as_str()),
                );
            }
            (row.end_reason != why.as_str()).then(|| {
                let code = |e: Option<TrialEnd>| Count(e.map_or(u64::MAX, |e| e as u64));
                Mismatch::new(
                    row,
                    None,
                    "end_reason",
                    code(TrialEnd::parse(&row.end_reason)),
                    code(Some(why)),
                )
                .with_note(format!(
                    "logged '{}', the replayed trial ended with '{}'",
                    row.end_reason,
                    why.as_str()
                ))
            })
        }
    }
}

//! The logged controls themselves, not only their effect: for a headless session (one with a
//! simulated participant, whose robot ran synchronously), the robot's planner is rebuilt exactly
//! as the session built it and asked again for every tick's control, and the simulated human is
//! rebuilt (when its spec can still be loaded) and asked again too, for the attempts it drove
//! (events.log's `simulated_human` notes). Controls are compared bit for bit, with the robot's
//! `planned` flag and the trial's `planner_overruns`.
//!
//! A change of a control's last digit that does not move the next state passes the physics
//! check; it does not pass this one. Windowed sessions plan on a real-time thread whose timing
//! cannot be replayed, and real participants cannot be asked again: for them only the physics is
//! checked.

use super::fields::Value;
use super::report::Mismatch;
use crate::influence::history::InteractionEvents;
use crate::study::counterbalance::{Stream, derive_seed};
use crate::study::log::{self, Manifest, TickRow, TrialRow};
use crate::study::participant::SimulatedParticipant;
use crate::study::protocol::Block;
use crate::study::robot::{RobotFactory, SyncFactory};
use crate::world::{Control, World};
use anyhow::Result;
use std::collections::BTreeSet;
use std::path::Path;

/// What the session knows about who drove: the simulated participant (if loadable) and which
/// attempts it drove.
pub struct Drivers {
    pub human: Option<SimulatedParticipant>,
    /// (trial_overall, attempt) of the attempts the simulated participant drove.
    pub driven: BTreeSet<(usize, u32)>,
    /// The robot's controls can be recomputed (a headless, synchronous session).
    pub robot: bool,
}

impl Drivers {
    pub fn of(session_dir: &Path, manifest: &Manifest) -> Result<Drivers> {
        let Some(spec) = &manifest.simulated_human else {
            return Ok(Drivers {
                human: None,
                driven: BTreeSet::new(),
                robot: false,
            });
        };
        let driven = log::read_events(session_dir)?
            .iter()
            .filter(|e| e.kind == "simulated_human")
            .filter_map(|e| {
                let rest = e.detail.strip_prefix("trial:")?;
                let (t, rest) = rest.split_once(" attempt ")?;
                let a = rest.split(':').next()?;
                Some((t.parse().ok()?, a.trim().parse().ok()?))
            })
            .collect();
        Ok(Drivers {
            human: SimulatedParticipant::load(spec).ok(),
            driven,
            robot: true,
        })
    }
}

/// Re-runs the trial's robot (and simulated human) over its logged ticks, which the physics
/// check has already verified. `history` and `earlier` are the block's completed trials before
/// this one: their events and tick files.
#[allow(clippy::too_many_arguments)]
pub fn check(
    session_dir: &Path,
    manifest: &Manifest,
    drivers: &Drivers,
    row: &TrialRow,
    block: &Block,
    world: &World,
    ticks: &[TickRow],
    history: &[InteractionEvents],
    earlier: &[String],
) -> Result<Option<Mismatch>> {
    if !drivers.robot || ticks.is_empty() {
        return Ok(None);
    }
    let seed = row.seed;
    let planner_seed = derive_seed(manifest.seed, &manifest.participant, Stream::Planner, seed);
    let interaction = row.trial_in_block.saturating_sub(1);
    let mut robot = SyncFactory.build(block, planner_seed)?;
    if robot.carries_belief() {
        for (j, file) in earlier.iter().enumerate() {
            let rows = log::read_ticks(&session_dir.join(file))?;
            robot.begin_trial(world, &history[..j.min(history.len())]);
            for pair in rows.windows(2) {
                let (h, r) = pair[1].controls();
                robot.observe(world, &pair[0].state(), h, r);
            }
        }
    }
    let start = ticks[0].state();
    robot.begin_trial(world, history);
    robot.prepare(world, &start, interaction);
    let mut human = match &drivers.human {
        Some(p) if drivers.driven.contains(&(row.trial_overall, row.attempt)) => {
            let hseed = derive_seed(manifest.seed, &manifest.participant, Stream::Human, seed);
            let mut d = p.driver(hseed, history);
            d.begin_interaction(world, history);
            Some(d)
        }
        _ => None,
    };
    let (mut last_human, mut last_robot) = (Control::ZERO, Control::ZERO);
    let mut overruns = 0u32;
    let note = "recomputed: the planner (or simulated human) rebuilt as the session built it \
                gives another control, so the logged one was edited, or the planner changed since \
                the session was recorded";
    for (i, pair) in ticks.windows(2).enumerate() {
        let tick = i as u32 + 1;
        let state = pair[0].state();
        let (logged_h, logged_r) = pair[1].controls();
        if let Some(d) = human.as_mut() {
            let u = d.act(world, &state, last_robot).sanitized();
            for (field, l, r) in [
                ("human_ctrl_steer", logged_h.steer, u.steer),
                ("human_ctrl_accel", logged_h.accel, u.accel),
            ] {
                if l.to_bits() != r.to_bits() {
                    let m = Mismatch::new(row, Some(tick), field, Value::Float(l), Value::Float(r));
                    return Ok(Some(m.with_note(note)));
                }
            }
        }
        let r = robot.control(world, &state, last_human, interaction, history);
        let mut control = r.control;
        if !(control.steer.is_finite() && control.accel.is_finite()) {
            control = Control::ZERO;
            overruns += 1;
        }
        overruns += r.overrun as u32;
        for (field, l, x) in [
            ("robot_ctrl_steer", logged_r.steer, control.steer),
            ("robot_ctrl_accel", logged_r.accel, control.accel),
        ] {
            if l.to_bits() != x.to_bits() {
                let m = Mismatch::new(row, Some(tick), field, Value::Float(l), Value::Float(x));
                return Ok(Some(m.with_note(note)));
            }
        }
        if pair[1].planned != r.planned {
            let m = Mismatch::new(
                row,
                Some(tick),
                "planned",
                Value::Flag(pair[1].planned),
                Value::Flag(r.planned),
            );
            return Ok(Some(m.with_note(note)));
        }
        robot.observe(world, &state, logged_h, logged_r);
        last_human = logged_h;
        last_robot = logged_r;
    }
    if overruns != row.planner_overruns {
        let m = Mismatch::new(
            row,
            None,
            "planner_overruns",
            Value::Count(row.planner_overruns as u64),
            Value::Count(overruns as u64),
        );
        return Ok(Some(m.with_note(note)));
    }
    Ok(None)
}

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
use crate::planners::Hypothesis;
use crate::seed::{self, Stream};
use crate::study::log::{self, Manifest, TickRow, TrialRow};
use crate::study::participant::SimulatedParticipant;
use crate::study::protocol::Block;
use crate::study::robot::{RobotFactory, SyncFactory};
use crate::trial::{self, Trial, TrialSpec};
use crate::world::World;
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

/// The simulated participant asked again at the logged freeze state: its pick must be the
/// logged choice.
fn check_choice(
    d: &mut dyn crate::humans::HumanDriver,
    row: &TrialRow,
    block: &Block,
    choose: &crate::study::protocol::Choose,
    world: &World,
    ticks: &[TickRow],
) -> Option<Mismatch> {
    let freeze = choose.freeze_tick(block.dt);
    let at = ticks.get(freeze as usize)?;
    let pick = crate::study::choice::pick(&choose.options, d.goes_first(world, &at.state()));
    let want = &choose.options[pick];
    (want.id != row.choice).then(|| {
        let pass = |m| Value::Flag(m == crate::study::protocol::Manoeuvre::Pass);
        let logged = choose.options.iter().find(|o| o.id == row.choice);
        Mismatch::new(
            row,
            Some(freeze),
            "choice",
            logged.map_or(Value::Flag(false), |o| pass(o.manoeuvre)),
            pass(want.manoeuvre),
        )
        .with_note(format!(
            "recomputed: the simulated participant rebuilt as the session built it picks '{}',              the log says '{}'",
            want.id, row.choice
        ))
    })
}

/// Re-runs the trial's robot (and simulated human) over its logged ticks, which the physics
/// check has already verified; with the re-run robot's belief at the end when all agreed. `history` and `earlier` are the block's completed trials before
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
) -> Result<(Option<Mismatch>, Option<Vec<Hypothesis>>)> {
    if !drivers.robot || ticks.is_empty() {
        return Ok((None, None));
    }
    let seed = row.seed;
    let mut robot = SyncFactory.build(
        block,
        seed::planner(manifest.seed, &manifest.participant, seed),
    )?;
    if robot.carries_belief() {
        let read = |f: &String| log::read_ticks(&session_dir.join(f));
        let earlier: Vec<Vec<TickRow>> = earlier.iter().map(read).collect::<Result<_>>()?;
        trial::catch_up(&mut robot, history, &earlier);
    }
    let mut human = match &drivers.human {
        Some(p) if drivers.driven.contains(&(row.trial_overall, row.attempt)) => {
            let hseed = seed::stream(manifest.seed, &manifest.participant, Stream::Human, seed);
            let mut d = p.driver(hseed, history);
            d.begin_interaction(world, history);
            Some(d)
        }
        _ => None,
    };
    let spec = TrialSpec {
        steps: block.steps,
        interaction: row.trial_in_block.saturating_sub(1),
        ends_early: true,
    };
    let mut trial = Trial::start(
        world.clone(),
        ticks[0].state(),
        spec,
        history.to_vec(),
        robot,
    );
    let note = "recomputed: the planner (or simulated human) rebuilt as the session built it \
                gives another control, so the logged one was edited, or the planner changed since \
                the session was recorded";
    if let (Some(d), Some(choose)) = (human.as_mut(), &block.choose) {
        // The script drove the car (the physics check compared it); the choice was the
        // simulated participant's.
        if let Some(m) = check_choice(d.as_mut(), row, block, choose, world, ticks) {
            return Ok((Some(m), None));
        }
        human = None;
    }
    for (i, logged) in ticks.iter().enumerate().skip(1) {
        let tick = i as u32;
        let (logged_h, logged_r) = logged.controls();
        let mut u = logged_h;
        if let Some(d) = human.as_mut() {
            u = d.act(world, trial.state(), trial.last_robot()).sanitized();
        }
        let ended = trial.tick(u).is_some();
        let got = trial.ticks().last().expect("a tick was recorded");
        let (h, r) = got.controls();
        let fields = [
            ("human_ctrl_steer", logged_h.steer, h.steer),
            ("human_ctrl_accel", logged_h.accel, h.accel),
            ("robot_ctrl_steer", logged_r.steer, r.steer),
            ("robot_ctrl_accel", logged_r.accel, r.accel),
        ];
        if let Some((field, l, x)) = fields
            .into_iter()
            .find(|(_, l, x)| l.to_bits() != x.to_bits())
        {
            let m = Mismatch::new(row, Some(tick), field, Value::Float(l), Value::Float(x));
            return Ok((Some(m.with_note(note)), None));
        }
        if logged.planned != got.planned {
            let (l, x) = (Value::Flag(logged.planned), Value::Flag(got.planned));
            let m = Mismatch::new(row, Some(tick), "planned", l, x);
            return Ok((Some(m.with_note(note)), None));
        }
        if ended {
            break; // where the trial had to end is the physics check's (check_end)
        }
    }
    if trial.overruns() != row.planner_overruns {
        let m = Mismatch::new(
            row,
            None,
            "planner_overruns",
            Value::Count(row.planner_overruns as u64),
            Value::Count(trial.overruns() as u64),
        );
        return Ok((Some(m.with_note(note)), None));
    }
    Ok((None, trial.final_belief(std::time::Duration::ZERO)))
}

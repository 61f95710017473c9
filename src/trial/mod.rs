//! One trial (one interaction of the paper), the same for every front end: the study session
//! (headless and in the window, practice included), simulation 1 and replay's re-run of a
//! robot all step a [`Trial`].
//!
//! A tick: the robot's control from its [`RobotDriver`] (a non-finite one is replaced by zero
//! and counted as an overrun), the human's control from the caller (sanitised), one
//! [`World::step`], the planner told what was applied, and the tick recorded: its [`TickRow`],
//! the trial's [`TrialMeasures`] and its [`InteractionEvents`] (what g_l of eq. I4 reads). The
//! trial ends when its length runs out or, for trials that end in the scene
//! ([`TrialSpec::ends_early`]), when the human's car leaves the map or finishes its route.

pub mod driver;
mod planning;
pub mod record;

pub use driver::{DriverStats, PlannerNote, RobotDriver, RobotTick, Source};
pub use record::TickRow;

use crate::influence::history::{EventRecorder, InteractionEvents};
use crate::planners::Hypothesis;
use crate::world::{CarState, Control, State, TrialEnd, TrialMeasures, World};
use glam::DVec2;

/// Where the car of a block without a robot waits: far outside every scene, at rest, where it
/// never meets the human.
pub const PARKED: DVec2 = DVec2::new(1.0e6, 1.0e6);

/// How long a trial runs and where it sits in its block.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TrialSpec {
    /// Ticks before it ends on time.
    pub steps: u32,
    /// 0-based index of the interaction within its block (the paper's interaction index).
    pub interaction: usize,
    /// End early when the human leaves the map or finishes its route ([`World::trial_end_at`]);
    /// the paper's simulations run every interaction to its full length instead.
    pub ends_early: bool,
}

/// A trial in progress; see the module documentation.
pub struct Trial {
    pub world: World,
    pub spec: TrialSpec,
    /// The events of the block's earlier interactions, oldest first.
    pub history: Vec<InteractionEvents>,
    state: State,
    robot: RobotDriver,
    measures: TrialMeasures,
    events: EventRecorder,
    ticks: Vec<TickRow>,
    overruns: u32,
    end: Option<TrialEnd>,
}

impl Trial {
    /// Starts a trial from `start` (the robot is parked when there is none) and asks the
    /// robot's planner for its first plan, so that a threaded one can answer during the
    /// countdown.
    pub fn start(
        world: World,
        mut start: State,
        spec: TrialSpec,
        history: Vec<InteractionEvents>,
        mut robot: RobotDriver,
    ) -> Trial {
        if !robot.present() {
            start.robot = CarState::new(PARKED, 0.0, 0.0);
        }
        robot.begin_trial(&history);
        robot.state_known(&start, Control::ZERO, spec.interaction);
        Trial {
            ticks: vec![TickRow::start(&world, &start)],
            events: EventRecorder::new(&world, spec.interaction),
            world,
            spec,
            history,
            state: start,
            robot,
            measures: TrialMeasures::default(),
            overruns: 0,
            end: None,
        }
    }

    /// Steps the trial by one tick with the human's control; `Some` once it is over.
    pub fn tick(&mut self, human: Control) -> Option<TrialEnd> {
        if self.end.is_some() {
            return self.end;
        }
        let human = human.sanitized();
        let r = self
            .robot
            .control(&self.state, self.last_human(), self.spec.interaction);
        let mut robot = r.control;
        if !(robot.steer.is_finite() && robot.accel.is_finite()) {
            robot = Control::ZERO;
            self.overruns += 1;
        }
        self.overruns += r.overrun as u32;
        let (next, t) = self
            .world
            .step(&self.state, human, robot)
            .expect("sanitized controls are finite");
        self.robot.observe(&self.state, human, robot);
        self.measures.add(&t);
        self.events.record(&self.world, &next, &t);
        let row = TickRow::new(&next, human, robot, &t, r.planned, self.world.dt);
        self.ticks.push(row);
        self.state = next;
        self.end = self.end_now();
        if self.end.is_none() {
            self.robot
                .state_known(&self.state, human, self.spec.interaction);
        }
        self.end
    }

    fn end_now(&self) -> Option<TrialEnd> {
        let (tick, steps) = (self.state.tick, self.spec.steps);
        if self.spec.ends_early {
            self.world.trial_end_at(&self.state.human, tick, steps)
        } else {
            (tick >= steps).then_some(TrialEnd::Time)
        }
    }

    pub fn state(&self) -> &State {
        &self.state
    }

    /// Why the trial ended, once it has.
    pub fn end(&self) -> Option<TrialEnd> {
        self.end
    }

    /// Ticks recorded so far (row 0 is the start state).
    pub fn ticks(&self) -> &[TickRow] {
        &self.ticks
    }

    pub fn measures(&self) -> &TrialMeasures {
        &self.measures
    }

    /// The trial's events so far (complete once it has ended).
    pub fn events(&self) -> InteractionEvents {
        self.events.events()
    }

    /// Ticks on which the robot's planner overran, failed or gave a non-finite control.
    pub fn overruns(&self) -> u32 {
        self.overruns
    }

    /// (human, robot) controls of the last tick: row 0, the start, has zero controls.
    fn last_controls(&self) -> (Control, Control) {
        self.ticks
            .last()
            .map_or((Control::ZERO, Control::ZERO), TickRow::controls)
    }

    /// The human's control on the last tick (zero before the first).
    pub fn last_human(&self) -> Control {
        self.last_controls().0
    }

    /// The robot's control on the last tick (zero before the first).
    pub fn last_robot(&self) -> Control {
        self.last_controls().1
    }

    pub fn robot(&self) -> &RobotDriver {
        &self.robot
    }

    /// Waits up to `timeout` for the robot's outstanding plan ([`RobotDriver::wait_for_plan`]):
    /// for checks that need a threaded planner's every plan on time. True when it came.
    pub fn wait_for_plan(&mut self, timeout: std::time::Duration) -> bool {
        self.robot.wait_for_plan(timeout)
    }

    /// The robot's belief at the end of the trial ([`RobotDriver::final_belief`]).
    pub fn final_belief(&mut self, timeout: std::time::Duration) -> Option<Vec<Hypothesis>> {
        self.robot.final_belief(timeout)
    }

    /// The robot, for the next trial of a run that keeps one planner across trials.
    pub fn into_robot(self) -> RobotDriver {
        self.robot
    }

    /// Starts the next trial in the same world with the same robot (see [`Trial::start`]).
    pub fn restart(&mut self, start: State, spec: TrialSpec, history: Vec<InteractionEvents>) {
        let robot = std::mem::replace(&mut self.robot, RobotDriver::absent(self.world.clone()));
        *self = Trial::start(self.world.clone(), start, spec, history, robot);
    }
}

/// Feeds the block's earlier trials, as logged, into a robot that learns across trials, so
/// that its belief is the one it would have had if it had driven them all without a break:
/// each trial's `begin_trial` (with the history before it) and one `observe` per logged tick.
pub fn catch_up(robot: &mut RobotDriver, history: &[InteractionEvents], earlier: &[Vec<TickRow>]) {
    for (j, rows) in earlier.iter().enumerate() {
        robot.begin_trial(&history[..j.min(history.len())]);
        record::each_logged_tick(rows, |prev, human, r| robot.observe(prev, human, r));
    }
}

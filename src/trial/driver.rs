//! Who drives the autonomous car: the one [`RobotDriver`] every front end uses.
//!
//! The driver asks its planner for a plan every planning period (and when a plan runs out),
//! executes the plan's controls tick by tick, and falls back to the safe default
//! ([`HoldLane::safe_default`]: hold the lane, brake gently) while it has no plan to execute: the
//! planner failed (panicked, returned nothing) or its answer is late. A request unanswered
//! `deadline` ticks after it was sent is an overrun, counted once. Time is counted in ticks, so
//! the logic is the same whether the planner answers inline ([`RobotDriver::sync`], headless) or
//! on its own thread ([`RobotDriver::threaded`], the window): a threaded planner whose every plan
//! arrives before the tick it is for drives exactly as the inline one.
//!
//! The plan for the tick from state `s` is asked for as soon as `s` exists
//! ([`RobotDriver::state_known`], called after the step that produced it), so a threaded planner
//! has the real time of one tick to answer before its plan is due.

use super::planning::{Backend, Poll, Reply, Request};
use crate::influence::history::InteractionEvents;
use crate::planners::hold_lane::HoldLane;
use crate::planners::{Hypothesis, Observation, Plan, Planner};
use crate::world::{Control, State, World};
use std::sync::mpsc::Sender;

/// One tick's robot control and what happened producing it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RobotTick {
    pub control: Control,
    /// A new plan came in on this tick (its first control may be this tick's).
    pub planned: bool,
    /// A request missed its deadline, or the planner failed, on this tick.
    pub overrun: bool,
    /// The planner failed on this tick.
    pub panicked: bool,
}

/// The driver's counters so far.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct DriverStats {
    pub requests: u64,
    pub plans: u64,
    /// Requests unanswered at their deadline.
    pub overruns: u64,
    /// Failed plans (a panic or an empty plan), and a planner thread that stopped.
    pub panics: u64,
    /// Ticks driven by the safe default.
    pub fallback_ticks: u64,
}

/// Where this tick's control came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    Plan,
    SafeDefault,
}

/// Something the driver did that events.log records (every overrun is counted and logged).
/// `tick` is the trial tick it happened on.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlannerNote {
    pub tick: u32,
    /// `planner_overrun`, `planner_failed`, `planner_fallback` or `planner_recovered`.
    pub kind: &'static str,
    pub detail: String,
}

/// A request sent and not yet answered.
#[derive(Clone, Copy, Debug)]
struct Outstanding {
    id: u64,
    /// The tick it is for.
    tick: u32,
    /// Its overrun has been counted.
    counted: bool,
}

/// See the module documentation.
pub struct RobotDriver {
    /// `None`: no autonomous car in this block (it is parked away from the scene).
    backend: Option<Backend>,
    world: World,
    period: u32,
    deadline: u32,
    carries_belief: bool,
    /// The plan being executed and the tick of its first control.
    current: Option<(u32, Plan)>,
    outstanding: Option<Outstanding>,
    last_request_tick: Option<u32>,
    next_id: u64,
    /// Replies to requests numbered below this belong to an earlier trial.
    first_id_of_trial: u64,
    safe: HoldLane,
    belief: Vec<Hypothesis>,
    stats: DriverStats,
    /// The counters as the last [`RobotDriver::control`] reported them: what happened since
    /// (in that call, or while waiting for a plan) belongs to the next tick.
    reported: DriverStats,
    last_source: Source,
    /// Tick the robot started driving the safe default, while it does.
    fallback_since: Option<u32>,
    notes: Option<Sender<PlannerNote>>,
}

impl RobotDriver {
    fn new(backend: Option<Backend>, world: World, period: u32, carries_belief: bool) -> Self {
        let period = period.max(1);
        RobotDriver {
            backend,
            world,
            period,
            deadline: period,
            carries_belief,
            current: None,
            outstanding: None,
            last_request_tick: None,
            next_id: 0,
            first_id_of_trial: 0,
            safe: HoldLane::safe_default(),
            belief: Vec::new(),
            stats: DriverStats::default(),
            reported: DriverStats::default(),
            last_source: Source::SafeDefault,
            fallback_since: None,
            notes: None,
        }
    }

    /// No autonomous car: zero controls, no planner.
    pub fn absent(world: World) -> Self {
        Self::new(None, world, 1, false)
    }

    /// The planner called on the caller's thread, every `period` ticks: deterministic.
    pub fn sync(planner: Box<dyn Planner>, world: World, period: u32) -> Self {
        let carries = planner.carries_belief();
        Self::new(
            Some(Backend::inline(planner, world.clone())),
            world,
            period,
            carries,
        )
    }

    /// The planner on its own thread: never waits for it. The deadline is one period.
    pub fn threaded(planner: Box<dyn Planner>, world: World, period: u32) -> Self {
        let carries = planner.carries_belief();
        Self::new(
            Some(Backend::thread(planner, world.clone())),
            world,
            period,
            carries,
        )
    }

    /// Sends what the driver does (overruns, failures, fallbacks) to `notes`, for events.log.
    pub fn with_notes(mut self, notes: Sender<PlannerNote>) -> Self {
        self.notes = Some(notes);
        self
    }

    /// Sets the ticks a request may stay unanswered before it is an overrun (default: one
    /// planning period).
    pub fn with_deadline(mut self, ticks: u32) -> Self {
        self.deadline = ticks.max(1);
        self
    }

    /// Whether there is an autonomous car.
    pub fn present(&self) -> bool {
        self.backend.is_some()
    }

    /// Whether the robot learns from what it observes across trials
    /// ([`Planner::carries_belief`]).
    pub fn carries_belief(&self) -> bool {
        self.carries_belief
    }

    pub fn stats(&self) -> DriverStats {
        self.stats
    }

    /// Where the last tick's control came from.
    pub fn last_source(&self) -> Source {
        self.last_source
    }

    /// The planner's belief over the human: now for an inline planner, as of its last plan for
    /// a threaded one. Empty for planners that keep none.
    pub fn belief(&self) -> Vec<Hypothesis> {
        self.backend
            .as_ref()
            .and_then(Backend::live_belief)
            .unwrap_or_else(|| self.belief.clone())
    }

    /// A trial starts after the block's earlier ones: forgets the old plan, tells the planner.
    pub fn begin_trial(&mut self, history: &[InteractionEvents]) {
        self.current = None;
        self.outstanding = None;
        self.last_request_tick = None;
        self.fallback_since = None;
        self.first_id_of_trial = self.next_id;
        self.send(Request::Begin(history.to_vec()));
    }

    /// What the tick from `prev` applied (for the planner's belief).
    pub fn observe(&mut self, prev: &State, human: Control, robot: Control) {
        self.send(Request::Observe {
            prev: *prev,
            human,
            robot,
        });
    }

    /// State `state` exists (the trial's start, or the result of a step): a threaded planner is
    /// asked now for its plan if one is due, so that it has a tick's time to answer. An inline
    /// planner is asked when the control is (the order of its calls is the same either way).
    pub fn state_known(&mut self, state: &State, last_human: Control, interaction: usize) {
        if matches!(self.backend, Some(Backend::Thread(_))) {
            self.request_if_due(state, last_human, interaction);
        }
    }

    /// The robot's control for the tick from `state`. Never waits for a threaded planner.
    pub fn control(&mut self, state: &State, last_human: Control, interaction: usize) -> RobotTick {
        if self.backend.is_none() {
            return RobotTick::default();
        }
        let before = self.reported;
        self.collect();
        self.check_deadline(state.tick);
        self.request_if_due(state, last_human, interaction);
        if matches!(self.backend, Some(Backend::Inline { .. })) {
            // An inline planner has answered already; a threaded one's answer is never used
            // on the tick that asked for it (it is due on a later one).
            self.collect();
        }
        let control = self.pick(state, last_human, interaction);
        let after = self.stats;
        self.reported = after;
        let overruns = after.overruns - before.overruns;
        let failures = after.panics - before.panics;
        self.note_changes(state.tick, overruns, failures);
        RobotTick {
            control,
            planned: after.plans > before.plans,
            overrun: overruns + failures > 0,
            panicked: failures > 0,
        }
    }

    /// Waits up to `timeout` for the answer to the outstanding request, if there is one (a
    /// check that every plan is on time; the window never calls this). True when none is left
    /// outstanding.
    pub fn wait_for_plan(&mut self, timeout: std::time::Duration) -> bool {
        let deadline = std::time::Instant::now() + timeout;
        while self.outstanding.is_some() {
            let left = deadline.saturating_duration_since(std::time::Instant::now());
            if left.is_zero() {
                return false;
            }
            let Some(backend) = self.backend.as_mut() else {
                return true;
            };
            match backend.wait(left) {
                Poll::Reply(r) => self.take(r),
                Poll::Nothing => {}
                Poll::Gone => self.gone(),
            }
        }
        true
    }

    /// The planner's belief after everything it has observed (a trial's end, for the log):
    /// empty without a robot or for a planner that keeps none. A threaded planner is asked and
    /// waited for, up to `timeout` (it has only the ticks it was sent to observe, and any plan
    /// still being made, before it); `None` when it does not answer in time.
    pub fn final_belief(&mut self, timeout: std::time::Duration) -> Option<Vec<Hypothesis>> {
        let Some(backend) = self.backend.as_mut() else {
            return Some(Vec::new());
        };
        if let Some(b) = backend.live_belief() {
            return Some(b);
        }
        if matches!(backend, Backend::Gone) {
            return None;
        }
        let asked = self.next_id;
        self.next_id += 1;
        backend.send(Request::Belief { id: asked });
        let until = std::time::Instant::now() + timeout;
        loop {
            let left = until.saturating_duration_since(std::time::Instant::now());
            match self.backend.as_mut()?.wait(left) {
                Poll::Reply(Reply::Belief { id, belief }) if id == asked => return Some(belief),
                Poll::Reply(r) => self.take(r),
                Poll::Nothing if left.is_zero() => return None,
                Poll::Nothing => {}
                Poll::Gone => {
                    self.gone();
                    return None;
                }
            }
        }
    }

    /// The safe default's control at `state` (hold the lane, brake gently).
    pub fn safe_control(
        &mut self,
        state: &State,
        last_human: Control,
        interaction: usize,
    ) -> Control {
        let obs = Observation {
            state: *state,
            last_human,
            interaction,
            history: &[],
        };
        self.safe.plan(&self.world, &obs).controls[0]
    }

    fn send(&mut self, req: Request) {
        if let Some(b) = self.backend.as_mut() {
            b.send(req);
        }
    }

    /// A plan is due at the start of every period, and when the one being executed runs out.
    fn due(&self, tick: u32) -> bool {
        tick.is_multiple_of(self.period)
            || self
                .current
                .as_ref()
                .is_some_and(|(t0, p)| tick.saturating_sub(*t0) as usize >= p.controls.len())
    }

    fn request_if_due(&mut self, state: &State, last_human: Control, interaction: usize) {
        let tick = state.tick;
        if self.outstanding.is_some() || self.last_request_tick == Some(tick) || !self.due(tick) {
            return;
        }
        let id = self.next_id;
        self.next_id += 1;
        self.stats.requests += 1;
        self.outstanding = Some(Outstanding {
            id,
            tick,
            counted: false,
        });
        self.last_request_tick = Some(tick);
        self.send(Request::Plan {
            id,
            state: *state,
            last_human,
            interaction,
        });
    }

    /// Takes every answer that has come in.
    fn collect(&mut self) {
        loop {
            let Some(backend) = self.backend.as_mut() else {
                return;
            };
            match backend.poll() {
                Poll::Reply(r) => self.take(r),
                Poll::Nothing => return,
                Poll::Gone => {
                    self.gone();
                    return;
                }
            }
        }
    }

    fn take(&mut self, reply: Reply) {
        let id = match &reply {
            Reply::Plan { id, .. } | Reply::Failed { id, .. } => *id,
            Reply::Belief { .. } => return, // asked for by final_belief, which has given up on it
        };
        if self.outstanding.is_some_and(|o| o.id == id) {
            self.outstanding = None;
        }
        if id < self.first_id_of_trial {
            return; // an answer for an earlier trial
        }
        match reply {
            Reply::Plan {
                tick, plan, belief, ..
            } => {
                self.stats.plans += 1;
                self.current = Some((tick, plan));
                self.belief = belief;
            }
            Reply::Failed { message, .. } => {
                self.stats.panics += 1;
                tracing::error!("planner failed, driving the safe default: {message}");
                self.current = None;
            }
            Reply::Belief { .. } => {}
        }
    }

    /// The planner thread has stopped: the safe default from now on.
    fn gone(&mut self) {
        if !matches!(self.backend, Some(Backend::Gone)) {
            self.stats.panics += 1;
            tracing::error!("the planner thread has stopped; driving the safe default");
        }
        self.current = None;
        self.outstanding = None;
        // The car stays (it drives the safe default), with no planner left to ask.
        self.backend = Some(Backend::Gone);
    }

    fn check_deadline(&mut self, tick: u32) {
        if let Some(o) = &mut self.outstanding
            && !o.counted
            && tick >= o.tick + self.deadline
        {
            o.counted = true;
            self.stats.overruns += 1;
            tracing::warn!(
                request = o.id,
                "planner overran its deadline; keeping the previous plan"
            );
        }
    }

    /// The current plan's control for this tick, else the safe default's.
    fn pick(&mut self, state: &State, last_human: Control, interaction: usize) -> Control {
        if let Some((t0, plan)) = &self.current
            && let Some(k) = state.tick.checked_sub(*t0)
            && let Some(u) = plan.controls.get(k as usize)
        {
            self.last_source = Source::Plan;
            return *u;
        }
        self.last_source = Source::SafeDefault;
        self.stats.fallback_ticks += 1;
        self.safe_control(state, last_human, interaction)
    }

    fn note(&self, tick: u32, kind: &'static str, detail: String) {
        if let Some(tx) = &self.notes {
            // The receiver (the window) may be gone; the counts still reach trials.csv.
            let _ = tx.send(PlannerNote { tick, kind, detail });
        }
    }

    fn note_changes(&mut self, tick: u32, overruns: u64, failures: u64) {
        if overruns > 0 {
            let d = format!("tick {tick}: no plan within the deadline; keeping the previous plan");
            self.note(tick, "planner_overrun", d);
        }
        if failures > 0 {
            let d = format!("tick {tick}: the planner failed; driving the safe default");
            self.note(tick, "planner_failed", d);
        }
        match (self.last_source, self.fallback_since) {
            (Source::SafeDefault, None) => {
                self.fallback_since = Some(tick);
                let d = format!("tick {tick}: no plan to execute; driving the safe default");
                self.note(tick, "planner_fallback", d);
            }
            (Source::Plan, Some(since)) => {
                self.fallback_since = None;
                let d = format!(
                    "tick {tick}: executing plans again after {} ticks of the safe default",
                    tick - since
                );
                self.note(tick, "planner_recovered", d);
            }
            _ => {}
        }
    }
}

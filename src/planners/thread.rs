//! The real-time planner thread: observation in, plan out.
//!
//! The main loop calls [`PlannerThread::control`] once per physics tick; it never blocks. Every
//! planning period it sends the planner a snapshot of the observation (unless the planner is still
//! busy with the previous one). A plan that comes back is used from the tick it was planned for
//! onwards (so a late plan is still used for what is left of it). When a request is still
//! unanswered at its deadline the overrun is counted and logged, and the robot keeps executing its
//! previous plan; when that runs out it drives the safe default ([`HoldLane::safe_default`]: hold
//! the lane, brake gently). A planner panic is caught on the planner thread, logged, counted, and
//! replaced by the safe default at once.
//!
//! Time is counted in physics ticks, which the windowed program runs at a fixed rate: this keeps
//! the logic testable without timing assertions.

use super::hold_lane::HoldLane;
use super::{Hypothesis, Observation, Plan, Planner};
use crate::influence::history::InteractionEvents;
use crate::world::{Control, State, World};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::sync::mpsc::{Receiver, Sender, TryRecvError, channel};
use std::thread::JoinHandle;

/// Planning period and deadline, in physics ticks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThreadConfig {
    /// A request is sent every `period_ticks` ticks (when the planner is free).
    pub period_ticks: u32,
    /// A request unanswered `deadline_ticks` after it was sent is an overrun.
    pub deadline_ticks: u32,
}

impl ThreadConfig {
    /// From the protocol's dt and planning period (s); the deadline is one period.
    pub fn from_seconds(dt: f64, period: f64) -> Self {
        let p = ((period / dt).round() as u32).max(1);
        ThreadConfig {
            period_ticks: p,
            deadline_ticks: p,
        }
    }
}

enum Request {
    Begin(Vec<InteractionEvents>),
    Observe {
        prev: State,
        human: Control,
        robot: Control,
    },
    Plan {
        id: u64,
        state: State,
        last_human: Control,
        interaction: usize,
    },
}

enum Reply {
    Plan {
        id: u64,
        tick: u32,
        plan: Plan,
        belief: Vec<Hypothesis>,
    },
    Panicked {
        id: u64,
        message: String,
    },
}

/// Counters the session logs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct ThreadStats {
    pub requests: u64,
    pub plans: u64,
    /// Requests unanswered at their deadline.
    pub overruns: u64,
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

pub struct PlannerThread {
    tx: Option<Sender<Request>>,
    rx: Receiver<Reply>,
    handle: Option<JoinHandle<()>>,
    world: World,
    config: ThreadConfig,
    safe: HoldLane,
    current: Option<(u32, Plan)>,
    /// (id, tick sent, overrun already counted)
    outstanding: Option<(u64, u32, bool)>,
    last_request_tick: Option<u32>,
    next_id: u64,
    belief: Vec<Hypothesis>,
    pub stats: ThreadStats,
    pub last_source: Source,
}

impl PlannerThread {
    pub fn spawn(mut planner: Box<dyn Planner>, world: World, config: ThreadConfig) -> Self {
        let (tx, req_rx) = channel::<Request>();
        let (reply_tx, rx) = channel::<Reply>();
        let w = world.clone();
        let name = planner.name();
        let handle = std::thread::Builder::new()
            .name(format!("planner-{name}"))
            .spawn(move || {
                let mut history: Arc<Vec<InteractionEvents>> = Arc::new(vec![]);
                while let Ok(req) = req_rx.recv() {
                    match req {
                        Request::Begin(h) => {
                            history = Arc::new(h);
                            let r = catch_unwind(AssertUnwindSafe(|| {
                                planner.begin_interaction(&w, &history)
                            }));
                            if let Err(p) = r {
                                tracing::error!(
                                    planner = name,
                                    "begin_interaction panicked: {}",
                                    panic_message(&p)
                                );
                            }
                        }
                        Request::Observe { prev, human, robot } => {
                            let r = catch_unwind(AssertUnwindSafe(|| {
                                planner.observe(&w, &prev, human, robot)
                            }));
                            if let Err(p) = r {
                                tracing::error!(
                                    planner = name,
                                    "observe panicked: {}",
                                    panic_message(&p)
                                );
                            }
                        }
                        Request::Plan {
                            id,
                            state,
                            last_human,
                            interaction,
                        } => {
                            let obs = Observation {
                                state,
                                last_human,
                                interaction,
                                history: &history,
                            };
                            let r = catch_unwind(AssertUnwindSafe(|| {
                                let plan = planner.plan(&w, &obs);
                                (plan, planner.belief())
                            }));
                            let reply = match r {
                                Ok((plan, belief)) if !plan.controls.is_empty() => Reply::Plan {
                                    id,
                                    tick: state.tick,
                                    plan,
                                    belief,
                                },
                                Ok(_) => Reply::Panicked {
                                    id,
                                    message: "the planner returned an empty plan".into(),
                                },
                                Err(p) => Reply::Panicked {
                                    id,
                                    message: panic_message(&p),
                                },
                            };
                            if reply_tx.send(reply).is_err() {
                                break;
                            }
                        }
                    }
                }
            })
            .expect("spawning the planner thread");
        PlannerThread {
            tx: Some(tx),
            rx,
            handle: Some(handle),
            world,
            config,
            safe: HoldLane::safe_default(),
            current: None,
            outstanding: None,
            last_request_tick: None,
            next_id: 0,
            belief: vec![],
            stats: ThreadStats::default(),
            last_source: Source::SafeDefault,
        }
    }

    fn send(&self, r: Request) {
        if let Some(tx) = &self.tx {
            // A dead planner thread is reported through the fallback, not here.
            let _ = tx.send(r);
        }
    }

    /// Starts an interaction: forgets the old plan and tells the planner.
    pub fn begin_interaction(&mut self, history: &[InteractionEvents]) {
        self.current = None;
        self.last_request_tick = None;
        self.send(Request::Begin(history.to_vec()));
    }

    /// Passes one tick's controls to the planner (for its belief).
    pub fn observe(&self, prev: &State, human: Control, robot: Control) {
        self.send(Request::Observe {
            prev: *prev,
            human,
            robot,
        });
    }

    /// The planner's latest belief, for logging and the operator view.
    pub fn belief(&self) -> &[Hypothesis] {
        &self.belief
    }

    /// The robot's control for the tick starting at `state`. Never waits for the planner.
    pub fn control(&mut self, state: &State, last_human: Control, interaction: usize) -> Control {
        self.collect_replies();
        self.check_deadline(state.tick);
        self.maybe_request(state, last_human, interaction);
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

    /// The safe default's control at `state`.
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

    fn collect_replies(&mut self) {
        loop {
            match self.rx.try_recv() {
                Ok(Reply::Plan {
                    id,
                    tick,
                    plan,
                    belief,
                }) => {
                    self.stats.plans += 1;
                    if self.outstanding.map(|o| o.0) == Some(id) {
                        self.outstanding = None;
                    }
                    self.current = Some((tick, plan));
                    self.belief = belief;
                }
                Ok(Reply::Panicked { id, message }) => {
                    self.stats.panics += 1;
                    tracing::error!("planner failed, driving the safe default: {message}");
                    if self.outstanding.map(|o| o.0) == Some(id) {
                        self.outstanding = None;
                    }
                    self.current = None;
                }
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => {
                    if self.tx.take().is_some() {
                        self.stats.panics += 1;
                        tracing::error!("the planner thread has stopped; driving the safe default");
                    }
                    self.current = None;
                    self.outstanding = None;
                    break;
                }
            }
        }
    }

    fn check_deadline(&mut self, tick: u32) {
        if let Some((id, sent, counted)) = &mut self.outstanding
            && !*counted
            && tick >= *sent + self.config.deadline_ticks
        {
            *counted = true;
            self.stats.overruns += 1;
            tracing::warn!(
                request = *id,
                "planner overran its deadline; keeping the previous plan"
            );
        }
    }

    fn maybe_request(&mut self, state: &State, last_human: Control, interaction: usize) {
        let due = self
            .last_request_tick
            .is_none_or(|t| state.tick >= t + self.config.period_ticks || state.tick < t);
        if !due || self.outstanding.is_some() || self.tx.is_none() {
            return;
        }
        let id = self.next_id;
        self.next_id += 1;
        self.stats.requests += 1;
        self.outstanding = Some((id, state.tick, false));
        self.last_request_tick = Some(state.tick);
        self.send(Request::Plan {
            id,
            state: *state,
            last_human,
            interaction,
        });
    }
}

impl Drop for PlannerThread {
    /// Closes the request channel; the thread ends after its current call. A planner stuck in a
    /// call is left to finish on its own rather than freezing the window.
    fn drop(&mut self) {
        self.tx.take();
        if let Some(h) = self.handle.take()
            && h.is_finished()
        {
            let _ = h.join();
        }
    }
}

fn panic_message(p: &Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic with a non-string payload".into()
    }
}

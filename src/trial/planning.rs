//! Where a planner's calls run: inline on the caller's thread (headless sessions, simulations,
//! replay: deterministic, budgets in counts), or on a planner thread of its own (the window: a
//! slow call never holds up a frame). Both serve the same requests through [`serve`], the one
//! place that calls into a planner and catches its panics, so the two differ only in *when* an
//! answer arrives, never in what it is.

use crate::influence::history::InteractionEvents;
use crate::planners::{Hypothesis, Observation, Plan, Planner};
use crate::world::{Control, State, World};
use std::collections::VecDeque;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::mpsc::{Receiver, Sender, TryRecvError, channel};
use std::thread::JoinHandle;

/// What the driver asks of its planner.
pub(super) enum Request {
    /// A new interaction starts, after these earlier ones.
    Begin(Vec<InteractionEvents>),
    /// What one tick from `prev` applied (for the planner's belief).
    Observe {
        prev: State,
        human: Control,
        robot: Control,
    },
    /// The planner's belief now, after everything it has been told (the end of a trial).
    Belief { id: u64 },
    /// A plan for the tick from `state`.
    Plan {
        id: u64,
        state: State,
        last_human: Control,
        interaction: usize,
    },
}

/// What comes back for a [`Request::Plan`].
pub(super) enum Reply {
    Plan {
        id: u64,
        /// The tick the plan is for (its first control is that tick's).
        tick: u32,
        plan: Plan,
        belief: Vec<Hypothesis>,
    },
    /// The planner panicked or returned an empty plan.
    Failed { id: u64, message: String },
    /// The answer to a [`Request::Belief`] (empty if `belief` panicked).
    Belief { id: u64, belief: Vec<Hypothesis> },
}

/// What [`Backend::poll`] found.
pub(super) enum Poll {
    Reply(Reply),
    Nothing,
    /// The planner thread has stopped.
    Gone,
}

/// The planner and what it has been told, on whichever thread it runs.
pub(super) struct Served {
    planner: Box<dyn Planner>,
    world: World,
    history: Vec<InteractionEvents>,
}

/// Runs one request against the planner: the only call into a planner the trial runner makes,
/// with its panics caught and logged (a panicking `plan`, or an empty plan, is a
/// [`Reply::Failed`]).
fn serve(s: &mut Served, req: Request) -> Option<Reply> {
    let name = s.planner.name();
    match req {
        Request::Begin(history) => {
            s.history = history;
            let (planner, world, history) = (&mut s.planner, &s.world, &s.history);
            if let Err(m) = guarded(|| planner.begin_interaction(world, history)) {
                tracing::error!(planner = name, "begin_interaction panicked: {m}");
            }
            None
        }
        Request::Observe { prev, human, robot } => {
            let (planner, world) = (&mut s.planner, &s.world);
            if let Err(m) = guarded(|| planner.observe(world, &prev, human, robot)) {
                tracing::error!(planner = name, "observe panicked: {m}");
            }
            None
        }
        Request::Belief { id } => {
            let planner = &s.planner;
            let belief = guarded(|| planner.belief()).unwrap_or_else(|m| {
                tracing::error!(planner = name, "belief panicked: {m}");
                Vec::new()
            });
            Some(Reply::Belief { id, belief })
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
                history: &s.history,
            };
            let (planner, world) = (&mut s.planner, &s.world);
            Some(match guarded(|| planner.plan(world, &obs)) {
                Ok(plan) if !plan.controls.is_empty() => Reply::Plan {
                    id,
                    tick: state.tick,
                    plan,
                    belief: s.planner.belief(),
                },
                Ok(_) => Reply::Failed {
                    id,
                    message: "the planner returned an empty plan".into(),
                },
                Err(message) => Reply::Failed { id, message },
            })
        }
    }
}

/// Runs `f`, turning a panic into its message.
fn guarded<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|p| panic_message(&p))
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

/// Inline or threaded; see the module documentation.
pub(super) enum Backend {
    Inline {
        served: Box<Served>,
        replies: VecDeque<Reply>,
    },
    Thread(PlannerThread),
    /// The planner thread stopped: nothing to ask any more.
    Gone,
}

impl Backend {
    pub fn inline(planner: Box<dyn Planner>, world: World) -> Self {
        Backend::Inline {
            served: Box::new(Served {
                planner,
                world,
                history: Vec::new(),
            }),
            replies: VecDeque::new(),
        }
    }

    pub fn thread(planner: Box<dyn Planner>, world: World) -> Self {
        Backend::Thread(PlannerThread::spawn(Served {
            planner,
            world,
            history: Vec::new(),
        }))
    }

    /// Hands the planner a request; an inline planner answers it before this returns.
    pub fn send(&mut self, req: Request) {
        match self {
            Backend::Inline { served, replies } => replies.extend(serve(served, req)),
            Backend::Thread(t) => t.send(req),
            Backend::Gone => {}
        }
    }

    /// The next answer, if one has come. Never waits.
    pub fn poll(&mut self) -> Poll {
        match self {
            Backend::Inline { replies, .. } => {
                replies.pop_front().map_or(Poll::Nothing, Poll::Reply)
            }
            Backend::Thread(t) => t.poll(),
            Backend::Gone => Poll::Nothing,
        }
    }

    /// Waits up to `timeout` for the next answer (tests, and checks that need every plan on
    /// time); an inline planner has answered already.
    pub fn wait(&mut self, timeout: std::time::Duration) -> Poll {
        match self {
            Backend::Inline { .. } | Backend::Gone => self.poll(),
            Backend::Thread(t) => t.wait(timeout),
        }
    }

    /// The planner's belief now: live for an inline planner, as of its last plan for a threaded one.
    pub fn live_belief(&self) -> Option<Vec<Hypothesis>> {
        match self {
            Backend::Inline { served, .. } => Some(served.planner.belief()),
            Backend::Thread(_) | Backend::Gone => None,
        }
    }
}

/// The planner on a thread of its own, serving requests in the order they were sent.
pub(super) struct PlannerThread {
    tx: Option<Sender<Request>>,
    rx: Receiver<Reply>,
    handle: Option<JoinHandle<()>>,
}

impl PlannerThread {
    fn spawn(mut served: Served) -> Self {
        let (tx, requests) = channel::<Request>();
        let (reply_tx, rx) = channel::<Reply>();
        let name = served.planner.name();
        let handle = std::thread::Builder::new()
            .name(format!("planner-{name}"))
            .spawn(move || {
                while let Ok(req) = requests.recv() {
                    if let Some(reply) = serve(&mut served, req)
                        && reply_tx.send(reply).is_err()
                    {
                        break;
                    }
                }
            })
            .expect("spawning the planner thread");
        PlannerThread {
            tx: Some(tx),
            rx,
            handle: Some(handle),
        }
    }

    fn send(&self, r: Request) {
        if let Some(tx) = &self.tx {
            // A dead planner thread is reported through poll (Gone), not here.
            let _ = tx.send(r);
        }
    }

    fn poll(&mut self) -> Poll {
        match self.rx.try_recv() {
            Ok(r) => Poll::Reply(r),
            Err(TryRecvError::Empty) => Poll::Nothing,
            Err(TryRecvError::Disconnected) => Poll::Gone,
        }
    }

    fn wait(&mut self, timeout: std::time::Duration) -> Poll {
        use std::sync::mpsc::RecvTimeoutError;
        match self.rx.recv_timeout(timeout) {
            Ok(r) => Poll::Reply(r),
            Err(RecvTimeoutError::Timeout) => Poll::Nothing,
            Err(RecvTimeoutError::Disconnected) => Poll::Gone,
        }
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

//! The session as a state machine, independent of any window.
//!
//! A front end (the egui program, or the headless runner) shows [`Session::screen`] and feeds
//! [`Input`]s to [`Session::handle`] with its clock; the session steps the world, drives the
//! robot through the trial runner ([`crate::trial`]), logs everything the moment it happens and
//! decides what comes next. Screens: demographics, instructions, practice, countdown, trial,
//! surveys, breaks, end (the launcher before them is [`super::launcher`]). Operator actions:
//! pause, abort-and-redo (the aborted attempt is logged as aborted), skip, quit safely.
//!
//! By job: this file holds the state machine (screens, inputs, operator actions); `open`
//! creates, locks and resumes a session; `steps` enters and finishes the plan's steps; `rows`
//! writes the trials.csv, beliefs.csv and survey rows.

use super::counterbalance::{self, validate_participant_id};
use super::lock::ParticipantLock;
use super::log::{
    self, BeliefRow, LogError, Manifest, SessionLog, Status, SurveyRow, TickRow, TrialRow,
};
use super::plan::{self, Order, Step, TrialSlot};
use super::protocol::{self, Block, Study};
use super::robot::RobotFactory;
use super::survey::{Answer, DemographicsForm, SurveyError, SurveyForm};
use crate::influence::history::InteractionEvents;
use crate::seed::{self, Stream};
use crate::trial::{self, Trial, TrialSpec};
use crate::world::{Control, State, TrialEnd, World};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

mod gates;
mod open;
mod rows;
mod steps;

/// Operator actions, bound in the window to keys a participant will not press by accident
/// (`ui::study::OPERATOR_KEYS`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Operator {
    Pause,
    Unpause,
    /// Stop the current trial, log it as aborted, run it again from the same start.
    AbortRedo,
    /// Leave the current screen; a trial is logged as aborted (reason skip) and not redone.
    Skip,
    /// Stop now; the current trial is logged as aborted (reason quit) and redone on resume.
    Quit,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Input {
    /// Only the clock moved (ends countdowns).
    Time,
    /// The participant pressed "continue" on a text, break or end screen.
    Continue,
    /// One physics tick with the human's control.
    Tick {
        human: Control,
    },
    /// A Likert item's point.
    SurveySelect {
        item: usize,
        value: u8,
    },
    /// Any item's answer as logged (an option, options joined by `|`, text, a number, a
    /// slider's value); "" clears it.
    SurveySet {
        item: usize,
        value: String,
    },
    SurveySubmit,
    /// The participant ticked "I agree" and pressed Continue on the consent screen.
    ConsentAgree,
    /// The participant declined: the session ends, with only `consent_declined` logged.
    ConsentDecline,
    DemographicsSet {
        field: usize,
        value: String,
    },
    DemographicsSubmit,
    /// The participant picked option `option` (0-based) of a watch-and-choose trial.
    Choose {
        option: usize,
    },
    Operator(Operator),
}

/// What became of an input.
#[derive(Clone, Debug, PartialEq)]
pub enum Response {
    Accepted,
    /// Not meaningful on this screen (e.g. a tick during a countdown).
    Ignored,
    /// Refused, with the message to show (e.g. an unanswered survey item).
    Rejected(String),
}

/// What a front end shows for a trial.
#[derive(Clone, Copy, Debug)]
pub struct TrialView<'a> {
    pub block: &'a Block,
    pub world: &'a World,
    pub state: &'a State,
    pub practice: bool,
    pub trial_in_block: usize,
    pub trials_in_block: usize,
    /// 0 for practice.
    pub trial_overall: usize,
    pub total_trials: usize,
    /// The human's score so far (eq. U2), for the score display.
    pub score: f64,
    pub robot_present: bool,
    pub paused: bool,
    /// A practice block with a criterion: its drives in a row so far that met it.
    pub practice_run: Option<usize>,
}

#[derive(Clone, Copy, Debug)]
pub enum Screen<'a> {
    Consent(&'a protocol::Consent),
    Demographics(&'a DemographicsForm),
    Text {
        title: &'a str,
        text: &'a str,
    },
    Countdown {
        remaining_s: f64,
        trial: TrialView<'a>,
    },
    Trial(TrialView<'a>),
    /// A watch-and-choose trial frozen at its freeze time, asking for the participant's choice.
    Choice {
        trial: TrialView<'a>,
        choose: &'a protocol::Choose,
    },
    Survey(&'a SurveyForm),
    Break {
        remaining_s: f64,
    },
    End {
        text: &'a str,
    },
    /// The participant declined consent: the session is over, nothing else recorded.
    Declined {
        text: &'a str,
    },
    /// A failed screening or practice short of its criterion ended the session (the protocol's
    /// text); it is over and cannot be resumed.
    ScreenedOut {
        text: &'a str,
    },
    /// The operator quit; the session can be resumed.
    Quit {
        dir: &'a Path,
    },
    /// A disk error (or an unbuildable block) stopped the session; what is written is kept.
    Stopped {
        message: &'a str,
    },
}

/// A trial in progress, where it sits in the session (the [`Trial`] itself is reached through
/// `Deref`: its world, state, ticks and measures).
pub struct TrialRun {
    pub block: Block,
    pub seed: u64,
    pub attempt: u32,
    pub practice: bool,
    pub slot: Option<TrialSlot>,
    pub trial_in_block: usize,
    pub robot_present: bool,
    pub paused: bool,
    pub countdown_until: Option<f64>,
    /// The session clock at the drive's first tick.
    pub started_s: Option<f64>,
    /// A watch-and-choose trial's choice (`None` for a driven trial).
    pub choice: Option<ChoiceRun>,
    trial: Trial,
}

/// Where a watch-and-choose trial stands ([`protocol::Choose`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChoiceRun {
    /// The tick the scene freezes at.
    pub freeze_tick: u32,
    /// The participant's car's speed at the start: what it drives at until the choice.
    pub start_speed: f64,
    /// Session clock at which the scene froze (or, after a pause, the countdown ended).
    pub asked_s: Option<f64>,
    /// Session clock at which a front end first drew the question after that ([`Session::shown`]):
    /// response times count from here, or from `asked_s` for a front end that draws nothing.
    pub shown_s: Option<f64>,
    /// Seconds the question was up before pauses (a pause stops the response time; the
    /// countdown after it does not count).
    pub before_pauses_s: f64,
    /// The option picked (0-based) and the seconds it took.
    pub chosen: Option<(usize, f64)>,
}

impl TrialRun {
    /// Whether the trial is frozen waiting for its choice.
    pub fn awaiting_choice(&self) -> bool {
        self.choice
            .is_some_and(|c| c.chosen.is_none() && self.state().tick >= c.freeze_tick)
    }

    /// The option chosen, once it has been.
    pub fn chosen_option(&self) -> Option<&protocol::ChoiceOption> {
        let (i, _) = self.choice?.chosen?;
        self.block.choose.as_ref()?.options.get(i)
    }
}

impl std::ops::Deref for TrialRun {
    type Target = Trial;
    fn deref(&self) -> &Trial {
        &self.trial
    }
}

enum Phase {
    Consent,
    Declined,
    ScreenedOut(String),
    Demographics(DemographicsForm),
    Text { title: String, text: String },
    Trial(Box<TrialRun>),
    Survey(SurveyForm),
    Break { until: f64 },
    End,
    Quit,
    Stopped(String),
}

/// How long the end of a windowed trial waits for its planner thread's belief (it has only the
/// last ticks to observe, and at most one plan to finish, before it answers).
pub const BELIEF_WAIT: std::time::Duration = std::time::Duration::from_secs(1);

/// What identifies a session.
#[derive(Clone, Debug, PartialEq)]
pub struct SessionIds {
    pub participant: String,
    pub session: String,
    pub seed: u64,
}

/// How to start a new session.
#[derive(Clone, Debug, Default)]
pub struct NewSession {
    /// Sessions go to `<out_root>/<study>/<participant>/<session-start>/`.
    pub out_root: PathBuf,
    pub protocol_path: PathBuf,
    pub participant: String,
    pub seed_override: Option<u64>,
    pub planner_override: Option<String>,
    pub simulated_human: Option<String>,
    /// Start a new session even though the participant completed one of this study (the
    /// launcher's "Start a second session", `--new-session`): logged as `repeat_participant`.
    /// Without it a completed participant is refused, whichever front end asks.
    pub new_session: bool,
}

pub struct Session {
    study: Study,
    ids: SessionIds,
    steps: Vec<Step>,
    cursor: usize,
    phase: Phase,
    log: SessionLog,
    factory: Box<dyn RobotFactory>,
    /// Completed trials' events per block name (each block's planner and human see its own).
    histories: BTreeMap<String, Vec<InteractionEvents>>,
    /// Completed trials' tick files per block, in trial order (for robots that carry a belief).
    tick_files: BTreeMap<String, Vec<String>>,
    /// Highest attempt logged per trial_overall.
    attempts: BTreeMap<usize, u32>,
    /// practice.csv's rows (what a practice criterion counts).
    practice: Vec<log::PracticeRow>,
    now: f64,
    /// Added to the front end's clock: where the session clock stood when it was resumed (0
    /// for a new session), so that events.log has one clock across resumes.
    clock_offset: f64,
    resumed: bool,
    /// The next step entered is the first after a resume (it gets a countdown).
    countdown_pending: bool,
    /// No other process runs a session of this participant while this one lives.
    _lock: ParticipantLock,
}

impl Session {
    pub fn study(&self) -> &Study {
        &self.study
    }

    pub fn ids(&self) -> &SessionIds {
        &self.ids
    }

    pub fn dir(&self) -> &Path {
        &self.log.dir
    }

    pub fn was_resumed(&self) -> bool {
        self.resumed
    }

    /// The current step's key (as in events.log), e.g. "trial:17".
    pub fn step_key(&self) -> String {
        self.steps
            .get(self.cursor)
            .map_or_else(|| "end".into(), |s| s.key(&self.study))
    }

    /// (current step index, number of steps), for a progress bar.
    pub fn progress(&self) -> (usize, usize) {
        (self.cursor, self.steps.len())
    }

    /// Expected seconds left in the session ([`super::estimate::step_s`] for each step from the
    /// current one, less what the trial on screen has driven), for the operator's window.
    pub fn expected_remaining_s(&self) -> f64 {
        let rest = self.steps.get(self.cursor..).unwrap_or_default();
        let driven = self.trial().map_or(0.0, |t| {
            t.ticks().len().saturating_sub(1) as f64 * t.block.dt
        });
        let left: f64 = rest
            .iter()
            .map(|step| super::estimate::step_s(&self.study, step))
            .sum();
        (left - driven).max(0.0)
    }

    /// The trial in progress (also during its countdown), for simulated participants.
    pub fn trial(&self) -> Option<&TrialRun> {
        match &self.phase {
            Phase::Trial(run) => Some(run),
            _ => None,
        }
    }

    pub fn is_finished(&self) -> bool {
        matches!(
            self.phase,
            Phase::End | Phase::Declined | Phase::ScreenedOut(_) | Phase::Quit | Phase::Stopped(_)
        )
    }

    pub fn screen(&self) -> Screen<'_> {
        match &self.phase {
            Phase::Consent => match &self.study.consent {
                Some(c) => Screen::Consent(c),
                None => Screen::Text {
                    title: "",
                    text: "",
                },
            },
            Phase::Declined => Screen::Declined {
                text: self
                    .study
                    .consent
                    .as_ref()
                    .map_or("", |c| c.declined_text.as_str()),
            },
            Phase::ScreenedOut(text) => Screen::ScreenedOut { text },
            Phase::Demographics(f) => Screen::Demographics(f),
            Phase::Text { title, text } => Screen::Text { title, text },
            Phase::Trial(run) => {
                let view = TrialView {
                    block: &run.block,
                    world: &run.world,
                    state: run.state(),
                    practice: run.practice,
                    trial_in_block: run.trial_in_block,
                    trials_in_block: run.block.trials,
                    trial_overall: run.slot.map_or(0, |s| s.trial_overall),
                    total_trials: self.study.total_trials(),
                    score: run.measures().human_score,
                    robot_present: run.robot_present,
                    paused: run.paused,
                    practice_run: run
                        .block
                        .criterion
                        .as_ref()
                        .filter(|_| run.practice)
                        .map(|_| self.streak(&run.block.name)),
                };
                match (run.countdown_until, &run.block.choose) {
                    (Some(until), _) => Screen::Countdown {
                        remaining_s: (until - self.now).max(0.0),
                        trial: view,
                    },
                    (None, Some(choose)) if run.awaiting_choice() && !run.paused => {
                        Screen::Choice {
                            trial: view,
                            choose,
                        }
                    }
                    (None, _) => Screen::Trial(view),
                }
            }
            Phase::Survey(f) => Screen::Survey(f),
            Phase::Break { until } => Screen::Break {
                remaining_s: (until - self.now).max(0.0),
            },
            Phase::End => Screen::End {
                text: &self.study.session.end_text,
            },
            Phase::Quit => Screen::Quit { dir: &self.log.dir },
            Phase::Stopped(m) => Screen::Stopped { message: m },
        }
    }

    /// The session clock (seconds): the front end's clock plus where the clock stood when the
    /// session was resumed, so one clock runs across resumes. Front ends that write their own
    /// events.log lines should stamp them with this (or use [`Session::note`]).
    pub fn now(&self) -> f64 {
        self.now
    }

    /// Ties the front end's clock to the session clock: the front end's clock reads `front_now`
    /// now, at the session clock's current value (0 for a new session, where it stood for a
    /// resumed one). A front end whose clock started before the session (the window, whose
    /// clock runs from the launcher) calls this once, right after creating or resuming it, so
    /// that the session clock starts at `session_start`, not at program start.
    pub fn align_clock(&mut self, front_now: f64) {
        if front_now.is_finite() {
            self.clock_offset = self.now - front_now;
        }
    }

    /// The front end drew a frame showing the current screen at its clock `front_now`. A form's
    /// response times count from the first such frame ([`SurveyForm::shown`]); front ends that
    /// never call this (headless) count from the moment the form was entered.
    pub fn shown(&mut self, front_now: f64) {
        let now = self.clock_offset + front_now;
        if let Phase::Survey(form) | Phase::Demographics(form) = &mut self.phase
            && now.is_finite()
        {
            form.shown(now.max(self.now));
        }
        if let Phase::Trial(run) = &mut self.phase
            && now.is_finite()
        {
            let show = run.awaiting_choice() && !run.paused && run.countdown_until.is_none();
            if let Some(c) = run.choice.as_mut().filter(|_| show) {
                c.shown_s.get_or_insert(now.max(self.now));
            }
        }
    }

    /// Writes a line to events.log at the session clock, for what only the front end knows (a
    /// simulated participant's true z and phi for a trial).
    pub fn note(&self, kind: &str, detail: &str) -> anyhow::Result<()> {
        Ok(self.log.event(self.now, kind, detail)?)
    }

    /// Feeds one input at session clock `now` (seconds, monotonic, from the front end).
    pub fn handle(&mut self, now: f64, input: Input) -> Response {
        let now = self.clock_offset + now;
        if now.is_finite() {
            self.now = self.now.max(now);
        }
        if matches!(
            self.phase,
            Phase::Stopped(_) | Phase::Quit | Phase::Declined | Phase::ScreenedOut(_)
        ) {
            return Response::Ignored;
        }
        let result = match input {
            Input::Operator(op) => self.operator(op),
            other => self.participant(other),
        };
        match result {
            Ok(r) => r,
            Err(e) => {
                let message = e.to_string();
                // Best effort: the log itself may be what failed.
                let _ = self.log.event(self.now, "stopped", &message);
                self.phase = Phase::Stopped(message);
                Response::Rejected("the session has stopped".into())
            }
        }
    }

    fn participant(&mut self, input: Input) -> Result<Response, LogError> {
        let now = self.now;
        match (&mut self.phase, input) {
            (Phase::Trial(run), Input::Tick { human }) => {
                if run.paused {
                    return Ok(Response::Ignored);
                }
                if let Some(until) = run.countdown_until {
                    if now < until {
                        return Ok(Response::Ignored);
                    }
                    run.countdown_until = None;
                }
                if run.ticks().len() == 1
                    && let Some(slot) = run.slot
                {
                    // Before the first tick of a recorded attempt: if a crash cuts it off, the
                    // resume knows it was driven (and logs it as interrupted).
                    let detail = super::resume::trial_start_detail(slot.trial_overall, run.attempt);
                    self.log.event(now, "trial_start", &detail)?;
                }
                let Phase::Trial(run) = &mut self.phase else {
                    unreachable!("the phase is a trial");
                };
                if run.awaiting_choice() {
                    return Ok(Response::Ignored);
                }
                run.started_s.get_or_insert(now);
                // A watch-and-choose trial drives the participant's car by its script.
                let human = match run.choice {
                    Some(c) => super::choice::control(
                        &run.world,
                        run.state(),
                        c.start_speed,
                        run.chosen_option(),
                        run.events().robot_first,
                    ),
                    None => human,
                };
                if run.trial.tick(human).is_some() {
                    self.finish_trial()?;
                } else if run.awaiting_choice() {
                    if let Some(c) = run.choice.as_mut() {
                        c.asked_s = Some(now);
                    }
                    let detail = self.choice_detail(None);
                    self.log.event(now, "choice_shown", &detail)?;
                }
                Ok(Response::Accepted)
            }
            (Phase::Trial(run), Input::Choose { option }) => {
                let Some(choose) = run.block.choose.as_ref() else {
                    return Ok(Response::Ignored);
                };
                if !run.awaiting_choice() || run.paused || run.countdown_until.is_some() {
                    return Ok(Response::Ignored);
                }
                if option >= choose.options.len() {
                    return Ok(Response::Rejected(format!(
                        "there are {} options",
                        choose.options.len()
                    )));
                }
                let c = run
                    .choice
                    .as_mut()
                    .expect("a choose block's run has a choice");
                let rt = c.before_pauses_s + (now - c.shown_s.or(c.asked_s).unwrap_or(now));
                c.chosen = Some((option, rt));
                let detail = self.choice_detail(Some((option, rt)));
                self.log.event(now, "choice", &detail)?;
                Ok(Response::Accepted)
            }
            (Phase::Trial(run), Input::Time | Input::Continue) => {
                if let Some(until) = run.countdown_until
                    && now >= until
                    && !run.paused
                {
                    run.countdown_until = None;
                    return Ok(Response::Accepted);
                }
                Ok(Response::Ignored)
            }
            (Phase::Text { .. }, Input::Continue) => {
                self.finish_step()?;
                Ok(Response::Accepted)
            }
            (Phase::Break { until }, Input::Continue) => {
                if now < *until {
                    return Ok(Response::Rejected(format!(
                        "the break lasts {:.0} more seconds",
                        *until - now
                    )));
                }
                self.finish_step()?;
                Ok(Response::Accepted)
            }
            (
                Phase::Survey(form) | Phase::Demographics(form),
                Input::SurveySelect { item, value },
            ) => Ok(answer(form.select(item, value, now))),
            (
                Phase::Survey(form) | Phase::Demographics(form),
                Input::SurveySet { item, value } | Input::DemographicsSet { field: item, value },
            ) => Ok(answer(form.set(item, &value, now))),
            (Phase::Survey(_), Input::SurveySubmit) => self.submit_survey(),
            (Phase::Demographics(_), Input::DemographicsSubmit | Input::SurveySubmit) => {
                self.submit_demographics()
            }
            (Phase::Consent, Input::ConsentAgree) => {
                self.log.event(now, "consent_given", "")?;
                self.finish_step()?;
                Ok(Response::Accepted)
            }
            (Phase::Consent, Input::ConsentDecline) => {
                // Nothing but the decline: no step_done, no session_complete (the session
                // counts for no Latin-square slot and is not offered for resuming).
                self.log.event(now, "consent_declined", "")?;
                self.phase = Phase::Declined;
                Ok(Response::Accepted)
            }
            _ => Ok(Response::Ignored),
        }
    }

    fn operator(&mut self, op: Operator) -> Result<Response, LogError> {
        let now = self.now;
        let key = self.step_key();
        match (&mut self.phase, op) {
            (Phase::Trial(run), Operator::Pause) => {
                if run.paused {
                    return Ok(Response::Ignored);
                }
                run.paused = true;
                if run.awaiting_choice()
                    && run.countdown_until.is_none()
                    && let Some(c) = run.choice.as_mut()
                    && let Some(since) = c.shown_s.or(c.asked_s)
                {
                    c.before_pauses_s += (now - since).max(0.0);
                }
                self.log.event(now, "pause", &key)?;
            }
            (Phase::Trial(run), Operator::Unpause) => {
                if !run.paused {
                    return Ok(Response::Ignored);
                }
                run.paused = false;
                run.countdown_until = Some(now + self.study.session.countdown_s);
                // A choice's response time counts from when the question shows again.
                if let Some(c) = run.choice.as_mut() {
                    c.shown_s = None;
                    c.asked_s = Some(now + self.study.session.countdown_s);
                }
                self.log.event(now, "unpause", &key)?;
            }
            (Phase::Trial(_), Operator::AbortRedo) => {
                self.log.event(now, "abort_redo", &key)?;
                self.abort_trial("redo")?;
                self.enter_step();
                if let Phase::Trial(run) = &mut self.phase {
                    run.countdown_until = Some(now + self.study.session.countdown_s);
                }
            }
            (Phase::Trial(run), Operator::Skip) => {
                let practice = run.practice.then(|| run.block.clone());
                self.log.event(now, "skip", &key)?;
                self.abort_trial("skip")?;
                match practice {
                    // A criterion block decides on a skipped drive as on a missed one.
                    Some(block) => self.decide_practice(&block)?,
                    None => self.finish_step()?,
                }
            }
            (Phase::Trial(_), Operator::Quit) => {
                self.abort_trial("quit")?;
                self.log.event(now, "quit", &key)?;
                self.phase = Phase::Quit;
            }
            (Phase::End, Operator::Quit) => return Ok(Response::Ignored),
            (_, Operator::Quit) => {
                self.log.event(now, "quit", &key)?;
                self.phase = Phase::Quit;
            }
            (Phase::End, Operator::Skip) => return Ok(Response::Ignored),
            (_, Operator::Skip) => {
                self.log.event(now, "skip", &key)?;
                // Skipping the screening lets the participant through: its retries go too.
                match self.steps.get(self.cursor) {
                    Some(Step::Screening { .. }) => {
                        self.finish_step_skipping(None, Step::is_retry)?
                    }
                    _ => self.finish_step()?,
                }
            }
            _ => return Ok(Response::Ignored),
        }
        Ok(Response::Accepted)
    }

    fn submit_survey(&mut self) -> Result<Response, LogError> {
        let Phase::Survey(form) = &mut self.phase else {
            return Ok(Response::Ignored);
        };
        let answers = match form.submit() {
            Ok(a) => a,
            Err(e) => return Ok(Response::Rejected(e.to_string())),
        };
        let cpos = match self.steps.get(self.cursor) {
            Some(Step::Survey {
                condition_position, ..
            }) => *condition_position,
            Some(&Step::Screening { attempt }) => return self.submit_screening(attempt),
            _ => 0,
        };
        let (block, condition) = (form.spec.name.clone(), form.condition.clone());
        // The order it was shown in (surveys.csv's rows follow it too).
        let order = form.spec.random_order.then(|| {
            let ids: Vec<&str> = form.spec.items.iter().map(|i| i.id.as_str()).collect();
            ids.join(" ")
        });
        if let Some(order) = order {
            let detail = format!("{}: {order}", self.step_key());
            self.log.event(self.now, "survey_order", &detail)?;
        }
        self.log_answers(answers, block, condition, cpos)
    }

    fn submit_demographics(&mut self) -> Result<Response, LogError> {
        let Phase::Demographics(form) = &mut self.phase else {
            return Ok(Response::Ignored);
        };
        let answers = match form.submit() {
            Ok(a) => a,
            Err(e) => return Ok(Response::Rejected(e.to_string())),
        };
        self.log_answers(answers, "demographics".into(), String::new(), 0)
    }
}

fn answer(r: Result<(), SurveyError>) -> Response {
    match r {
        Ok(()) => Response::Accepted,
        Err(e) => Response::Rejected(e.to_string()),
    }
}

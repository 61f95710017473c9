//! The session as a state machine, independent of any window.
//!
//! A front end (the egui program, or the headless runner) shows [`Session::screen`] and feeds
//! [`Input`]s to [`Session::handle`] with its clock; the session steps the world, drives the
//! robot through the trial runner ([`crate::trial`]), logs everything the moment it happens and
//! decides what comes next. Screens: demographics, instructions, practice, countdown, trial,
//! surveys, breaks, end (the launcher before them is [`super::launcher`]). Operator actions: pause, abort-and-redo (the aborted attempt is logged as aborted), skip,
//! quit safely.

use super::counterbalance::{self, Stream, derive_seed, validate_participant_id};
use super::lock::ParticipantLock;
use super::log::{
    self, BeliefRow, LogError, Manifest, SessionLog, Status, SurveyRow, TickRow, TrialRow,
};
use super::plan::{self, Order, Step, TrialSlot};
use super::protocol::{self, Block, Study};
use super::robot::RobotFactory;
use super::survey::{Answer, DemographicsForm, SurveyError, SurveyForm};
use crate::influence::history::InteractionEvents;
use crate::trial::{self, Trial, TrialSpec};
use crate::world::{Control, State, TrialEnd, World};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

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
    trial: Trial,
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
    /// Starts a new session: validates the protocol, picks the order, writes the manifest.
    ///
    /// Holds the participant's lock ([`ParticipantLock`]) from before the order is chosen until
    /// the session is dropped: a second process starting or resuming a session of the same
    /// participant and study is refused, naming the process that holds it.
    pub fn create(cfg: &NewSession, factory: Box<dyn RobotFactory>) -> anyhow::Result<Session> {
        validate_participant_id(&cfg.participant).map_err(anyhow::Error::msg)?;
        let study = protocol::load(&cfg.protocol_path)?;
        let lock =
            ParticipantLock::acquire(&cfg.out_root.join(&study.name).join(&cfg.participant))?;
        Self::create_locked(cfg, factory, lock)
    }

    /// [`Session::create`] under a lock the caller already holds (taken before it looked for an
    /// unfinished session, so that nothing can start one in between).
    pub fn create_locked(
        cfg: &NewSession,
        factory: Box<dyn RobotFactory>,
        lock: ParticipantLock,
    ) -> anyhow::Result<Session> {
        validate_participant_id(&cfg.participant).map_err(anyhow::Error::msg)?;
        let text = protocol::read_text(&cfg.protocol_path).map_err(|(e, fix)| {
            let fix = if fix.is_empty() {
                "check the path".into()
            } else {
                fix
            };
            anyhow::anyhow!(
                "cannot read protocol {}: {e}\n  fix: {fix}",
                cfg.protocol_path.display()
            )
        })?;
        let mut study = protocol::parse(&text, &cfg.protocol_path)?;
        // One spelling in the manifest (one-step and one_step are the same planner).
        let planner_override = cfg
            .planner_override
            .as_deref()
            .map(crate::planners::canonical_name);
        if let Some(p) = &planner_override {
            study.override_planner(p)?;
        }
        super::resume::refuse_damaged(&cfg.out_root, &study.name, &cfg.participant)?;
        let repeat_of = refuse_completed(cfg, &study.name)?;
        let seed = cfg.seed_override.unwrap_or(study.seed);
        let n_rows = counterbalance::balanced_latin_square(study.conditions.len()).len();
        let completed = super::resume::completed_rows(&cfg.out_root, &study.name);
        let row = counterbalance::row_for(
            study.counterbalance.assign,
            &cfg.participant,
            n_rows,
            &completed,
        )
        .map_err(anyhow::Error::msg)?;
        let order = Order::for_participant(&study, &cfg.participant, seed, row);
        let (condition_order, block_order) = order.names(&study);
        let base = cfg.out_root.join(&study.name).join(&cfg.participant);
        let (session, dir) = fresh_session_dir(&base);
        let manifest = Manifest {
            format: 1,
            program: env!("CARGO_PKG_NAME").into(),
            program_version: env!("CARGO_PKG_VERSION").into(),
            study: study.name.clone(),
            protocol_path: cfg.protocol_path.display().to_string(),
            protocol_sha256: protocol::hash(&text),
            protocol_text: text,
            participant: cfg.participant.clone(),
            participant_number: counterbalance::participant_number(&cfg.participant),
            session: session.clone(),
            created_at: log::utc_now(),
            seed,
            latin_square_row: order.latin_square_row,
            condition_order,
            block_order,
            planner_override,
            simulated_human: cfg.simulated_human.clone(),
            resolved: study.clone(),
        };
        let log = SessionLog::create(&dir, &manifest)?;
        log.event(
            0.0,
            "session_start",
            &format!("participant {} seed {seed}", cfg.participant),
        )?;
        if let Some(done) = repeat_of {
            let detail = format!(
                "a second session was asked for; the completed one is {}",
                done.display()
            );
            log.event(0.0, "repeat_participant", &detail)?;
        }
        let ids = SessionIds {
            participant: cfg.participant.clone(),
            session,
            seed,
        };
        let steps = plan::steps(&study, &order);
        let mut s = Session {
            study,
            ids,
            steps,
            cursor: 0,
            phase: Phase::End,
            log,
            factory,
            histories: BTreeMap::new(),
            tick_files: BTreeMap::new(),
            attempts: BTreeMap::new(),
            now: 0.0,
            clock_offset: 0.0,
            resumed: false,
            countdown_pending: false,
            _lock: lock,
        };
        s.enter_step();
        Ok(s)
    }

    /// Resumes the participant's unfinished session of the protocol's study, or starts one if
    /// there is none: what `headless` does, and `run --protocol F --participant ID`. The lock is
    /// taken before looking, so two processes can never both start (or both resume) a session of
    /// one participant. An unfinished session started with another `--seed` or `--planner` is
    /// refused rather than left behind.
    pub fn open(cfg: &NewSession, factory: Box<dyn RobotFactory>) -> anyhow::Result<Session> {
        validate_participant_id(&cfg.participant).map_err(anyhow::Error::msg)?;
        let study = protocol::load(&cfg.protocol_path)?;
        let lock =
            ParticipantLock::acquire(&cfg.out_root.join(&study.name).join(&cfg.participant))?;
        super::resume::refuse_damaged(&cfg.out_root, &study.name, &cfg.participant)?;
        match super::resume::find_unfinished(&cfg.out_root, &study.name, &cfg.participant) {
            Some(dir) if !cfg.new_session => {
                let m = log::read_manifest(&dir)?;
                refuse_changed_protocol(&dir, &m, &cfg.protocol_path)?;
                let canonical =
                    |p: &Option<String>| p.as_deref().map(crate::planners::canonical_name);
                if cfg.seed_override.is_some_and(|s| s != m.seed)
                    || canonical(&cfg.planner_override) != canonical(&m.planner_override)
                {
                    anyhow::bail!(
                        "{} is an unfinished session of {} with seed {} and planner override \
                         {:?}\n  fix: resume it with the same --seed/--planner, or move it away \
                         to start anew",
                        dir.display(),
                        cfg.participant,
                        m.seed,
                        m.planner_override
                    );
                }
                Self::resume_locked(&dir, factory, lock)
            }
            _ => Self::create_locked(cfg, factory, lock),
        }
    }

    /// Continues an unfinished session from its folder: same protocol (from the manifest), same
    /// order, same seeds, at the step after the last one finished.
    ///
    /// Holds the participant's lock, as [`Session::create`] does.
    pub fn resume(dir: &Path, factory: Box<dyn RobotFactory>) -> anyhow::Result<Session> {
        let lock = ParticipantLock::for_session_dir(dir)?;
        if let Ok(m) = log::read_manifest(dir) {
            refuse_changed_protocol(dir, &m, Path::new(&m.protocol_path))?;
        }
        Self::resume_locked(dir, factory, lock)
    }

    /// [`Session::resume`] under a lock the caller already holds.
    pub fn resume_locked(
        dir: &Path,
        factory: Box<dyn RobotFactory>,
        lock: ParticipantLock,
    ) -> anyhow::Result<Session> {
        let manifest = log::read_manifest(dir)?;
        if super::resume::is_declined(dir) {
            anyhow::bail!(
                "{}: the participant declined consent in this session, so there is nothing to \
                 resume\n  fix: start a new session if they have changed their mind",
                dir.display()
            );
        }
        validate_participant_id(&manifest.participant).map_err(|e| {
            anyhow::anyhow!(
                "{} names participant {:?}: {e}\n  fix: the manifest was edited; restore it or \
                 rebuild it with `influence-sim repair {}`",
                dir.join(log::MANIFEST).display(),
                manifest.participant,
                dir.display()
            )
        })?;
        let study = manifest.resolved.clone();
        let order = Order::from_names(
            &study,
            &manifest.condition_order,
            &manifest.block_order,
            manifest.latin_square_row,
        )?;
        log::check_headers(dir)?;
        let log = SessionLog::reopen(dir)?;
        let dropped = super::resume::drop_incomplete_last_form(dir, &study).map_err(|e| {
            anyhow::anyhow!(
                "cannot repair {}: {e}\n  fix: check the permissions of the session folder",
                dir.join(log::SURVEYS).display()
            )
        })?;
        let steps = plan::steps(&study, &order);
        let progress = super::resume::Progress::read(dir, &manifest, &steps)?;
        super::chain::refuse_changed(dir)?;
        let ids = SessionIds {
            participant: manifest.participant.clone(),
            session: manifest.session.clone(),
            seed: manifest.seed,
        };
        // On the headless clock's 1/1024 s grid, so that clock differences (survey response
        // times) stay exact and a resumed run writes what an uninterrupted one does.
        let clock = (progress.clock_s * 1024.0).ceil() / 1024.0;
        log.event(clock, "resume", &format!("at step {}", progress.cursor))?;
        if dropped > 0 {
            log.event(
                clock,
                "survey_incomplete",
                &format!("{dropped} answers of a form cut off by a crash removed; asked again"),
            )?;
        }
        let mut s = Session {
            study,
            ids,
            steps,
            cursor: progress.cursor,
            phase: Phase::End,
            log,
            factory,
            histories: progress.histories,
            tick_files: progress.tick_files,
            attempts: progress.attempts,
            now: clock,
            clock_offset: clock,
            resumed: true,
            countdown_pending: true,
            _lock: lock,
        };
        if let Some((trial, attempt)) = progress.interrupted {
            s.log_interrupted(trial, attempt)?;
        }
        s.enter_step();
        Ok(s)
    }

    /// Logs the attempt a crash cut off (status interrupted; its ticks were lost), so that the
    /// record shows the participant drove part of it and the next attempt is numbered after it.
    fn log_interrupted(&mut self, trial: usize, attempt: u32) -> anyhow::Result<()> {
        let Some(Step::Trial(slot)) = self.steps.get(self.cursor).cloned() else {
            return Ok(());
        };
        debug_assert_eq!(slot.trial_overall, trial);
        let block = plan::block_of(&self.study, &slot).clone();
        let seed = trial_seed(self.ids.seed, &self.ids.participant, trial);
        let row = self.slot_row(&block, &slot, seed, attempt, Status::Interrupted);
        self.log.append_trial(&row)?;
        self.log.event(
            self.now,
            "interrupted",
            &super::resume::trial_start_detail(trial, attempt),
        )?;
        self.attempts.insert(trial, attempt);
        Ok(())
    }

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
            Phase::End | Phase::Declined | Phase::Quit | Phase::Stopped(_)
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
                };
                match run.countdown_until {
                    Some(until) => Screen::Countdown {
                        remaining_s: (until - self.now).max(0.0),
                        trial: view,
                    },
                    None => Screen::Trial(view),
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
            Phase::Stopped(_) | Phase::Quit | Phase::Declined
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
                if run.trial.tick(human).is_some() {
                    self.finish_trial()?;
                }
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
                self.log.event(now, "pause", &key)?;
            }
            (Phase::Trial(run), Operator::Unpause) => {
                if !run.paused {
                    return Ok(Response::Ignored);
                }
                run.paused = false;
                run.countdown_until = Some(now + self.study.session.countdown_s);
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
            (Phase::Trial(_), Operator::Skip) => {
                self.log.event(now, "skip", &key)?;
                self.abort_trial("skip")?;
                self.finish_step()?;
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
                self.finish_step()?;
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
            _ => 0,
        };
        let (block, condition) = (form.spec.name.clone(), form.condition.clone());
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

    /// Appends a submitted form's answers to surveys.csv (durably, before the screen moves on)
    /// and leaves the step.
    fn log_answers(
        &mut self,
        answers: Vec<Answer>,
        block: String,
        condition: String,
        condition_position: usize,
    ) -> Result<Response, LogError> {
        let rows: Vec<SurveyRow> = answers
            .into_iter()
            .map(|a| SurveyRow {
                participant: self.ids.participant.clone(),
                session: self.ids.session.clone(),
                block: block.clone(),
                condition: condition.clone(),
                condition_position,
                item: a.item,
                response: a.response,
                response_time_s: a.response_time_s,
            })
            .collect();
        self.log.append_surveys(&rows)?;
        self.finish_step()?;
        Ok(Response::Accepted)
    }

    /// Marks the current step done in events.log and enters the next one.
    fn finish_step(&mut self) -> Result<(), LogError> {
        let key = self.step_key();
        self.log.event(self.now, "step_done", &key)?;
        self.cursor += 1;
        self.enter_step();
        if matches!(self.phase, Phase::End) {
            self.log.event(self.now, "session_complete", "")?;
        }
        Ok(())
    }

    /// Sets up the phase of the step at the cursor.
    fn enter_step(&mut self) {
        let now = self.now;
        let Some(step) = self.steps.get(self.cursor).cloned() else {
            self.phase = Phase::End;
            return;
        };
        self.phase = match step {
            Step::Consent => Phase::Consent,
            Step::Demographics => match &self.study.demographics {
                Some(d) => Phase::Demographics(DemographicsForm::demographics(d, now)),
                None => Phase::Text {
                    title: String::new(),
                    text: String::new(),
                },
            },
            Step::Instructions(i) => {
                let ins = &self.study.instructions[i];
                Phase::Text {
                    title: ins.title.clone(),
                    text: ins.text.clone(),
                }
            }
            Step::Text { title, text, .. } => Phase::Text { title, text },
            Step::Practice {
                block,
                trial,
                index,
            } => {
                let b = self.study.practice[block].clone();
                let seed = derive_seed(
                    self.ids.seed,
                    &self.ids.participant,
                    Stream::Practice,
                    index as u64,
                );
                let first = trial == 1 || self.resumed_here();
                match self.start_run(b, seed, None, trial, 1, first) {
                    Ok(run) => Phase::Trial(Box::new(run)),
                    Err(e) => Phase::Stopped(format!("{e:#}")),
                }
            }
            Step::Trial(slot) => {
                let b = plan::block_of(&self.study, &slot).clone();
                let seed = trial_seed(self.ids.seed, &self.ids.participant, slot.trial_overall);
                let attempt = self.attempts.get(&slot.trial_overall).copied().unwrap_or(0) + 1;
                let first = slot.trial_in_block == 1 || self.resumed_here();
                match self.start_run(b, seed, Some(slot), slot.trial_in_block, attempt, first) {
                    Ok(run) => Phase::Trial(Box::new(run)),
                    Err(e) => Phase::Stopped(format!("{e:#}")),
                }
            }
            Step::Survey {
                survey, condition, ..
            } => {
                let mut spec = self.study.surveys[survey].clone();
                // The TLX pairs in an order of the participant's own (the same on a resume).
                let index = (1u64 << 40) | self.cursor as u64;
                let seed = derive_seed(self.ids.seed, &self.ids.participant, Stream::Order, index);
                super::tlx::shuffle_pairs(&mut spec, &mut ChaCha8Rng::seed_from_u64(seed));
                let condition = self.study.conditions[condition].name.clone();
                Phase::Survey(SurveyForm::new(spec, condition, now))
            }
            Step::Break { .. } => Phase::Break {
                until: now + self.study.session.break_between_conditions_s,
            },
            Step::End => Phase::End,
        };
        self.countdown_pending = false;
    }

    /// True for the first step entered after a resume (it gets a countdown).
    fn resumed_here(&self) -> bool {
        self.countdown_pending
    }

    /// The tick rows of the block's completed trials, in trial order: what a freshly built
    /// robot that learns across trials is fed ([`trial::catch_up`]), so that its belief is the
    /// one an uninterrupted session would have.
    fn earlier_ticks(&self, block: &str) -> anyhow::Result<Vec<Vec<TickRow>>> {
        let files = self.tick_files.get(block).map_or(&[][..], Vec::as_slice);
        let read = |f: &String| log::read_ticks(&self.log.dir.join(f));
        files.iter().map(read).collect()
    }

    fn start_run(
        &mut self,
        block: Block,
        seed: u64,
        slot: Option<TrialSlot>,
        trial_in_block: usize,
        attempt: u32,
        first_of_block: bool,
    ) -> anyhow::Result<TrialRun> {
        let world = protocol::world_for(&block);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let start = world.start(block.jitter.then_some(&mut rng));
        let history = self.histories.get(&block.name).cloned().unwrap_or_default();
        let planner_seed = planner_seed(self.ids.seed, &self.ids.participant, seed);
        let mut robot = self.factory.build(&block, planner_seed)?;
        if robot.carries_belief() {
            let earlier = self.earlier_ticks(&block.name)?;
            trial::catch_up(&mut robot, &history, &earlier);
        }
        let spec = TrialSpec {
            steps: block.steps,
            interaction: trial_in_block - 1,
            ends_early: true,
        };
        let countdown = (first_of_block || self.study.session.countdown_every_trial)
            && self.study.session.countdown_s > 0.0;
        Ok(TrialRun {
            countdown_until: countdown.then_some(self.now + self.study.session.countdown_s),
            seed,
            attempt,
            practice: slot.is_none(),
            slot,
            trial_in_block,
            robot_present: robot.present(),
            paused: false,
            trial: Trial::start(world, start, spec, history, robot),
            block,
        })
    }

    /// A trials.csv row that says which trial it is (measures zero).
    fn slot_row(
        &self,
        block: &Block,
        slot: &TrialSlot,
        seed: u64,
        attempt: u32,
        status: Status,
    ) -> TrialRow {
        TrialRow {
            participant: self.ids.participant.clone(),
            session: self.ids.session.clone(),
            block: block.name.clone(),
            condition: block.condition.clone(),
            environment: block.scene.name().into(),
            trial_in_block: slot.trial_in_block,
            trial_overall: slot.trial_overall,
            seed,
            status,
            robot_ahead_at_end: Some(false),
            planner: block
                .planner
                .as_ref()
                .map_or("none".into(), |p| p.name.clone()),
            condition_position: slot.condition_position,
            block_position: slot.block_position,
            attempt,
            dt: block.dt,
            steps: block.steps,
            ..TrialRow::default()
        }
    }

    /// The row of the trial `run` as it stands.
    fn trial_row(
        &self,
        run: &TrialRun,
        status: Status,
        reason: &str,
        tick_file: String,
    ) -> TrialRow {
        let slot = run.slot.expect("recorded trial");
        let m = run.measures();
        let events = run.events();
        TrialRow {
            ticks: m.ticks,
            lane_progress: m.lane_progress,
            collisions: m.collisions,
            robot_reward: m.robot_reward,
            human_score: m.human_score,
            min_distance: m.min_distance,
            off_road_ticks: m.off_road_ticks,
            planner_overruns: run.overruns(),
            robot_first: events.robot_first,
            robot_ahead_at_end: Some(events.robot_ahead_at_end),
            abort_reason: reason.into(),
            tick_file,
            end_reason: run.end().map_or("", TrialEnd::as_str).into(),
            ..self.slot_row(&run.block, &slot, run.seed, run.attempt, status)
        }
    }

    fn finish_trial(&mut self) -> Result<(), LogError> {
        let Phase::Trial(run) = &self.phase else {
            return Ok(());
        };
        if run.practice {
            self.log.event(
                self.now,
                "practice_done",
                &format!(
                    "{} trial {} score {}",
                    run.block.name,
                    run.trial_in_block,
                    run.measures().human_score
                ),
            )?;
            return self.finish_step();
        }
        let slot = run.slot.expect("recorded trial");
        let file = format!("{}/trial_{:03}.csv", log::TICKS, slot.trial_overall);
        self.log.write_ticks(&file, run.ticks())?;
        let row = self.trial_row(run, Status::Completed, "", file);
        self.log_belief(&row)?;
        self.log.append_trial(&row)?;
        if row.planner_overruns > 0 {
            self.log.event(
                self.now,
                "planner_overruns",
                &format!(
                    "trial {} count {}",
                    slot.trial_overall, row.planner_overruns
                ),
            )?;
        }
        self.histories
            .entry(row.block.clone())
            .or_default()
            .push(events_of(&row));
        self.tick_files
            .entry(row.block.clone())
            .or_default()
            .push(row.tick_file.clone());
        self.finish_step()
    }

    /// Appends the robot's belief at the end of the attempt of `row` to beliefs.csv, before the
    /// row itself (the row is what says the attempt was logged, as for its tick file). A
    /// threaded planner that does not answer within [`BELIEF_WAIT`] leaves a `belief_missing`
    /// event instead.
    fn log_belief(&mut self, row: &TrialRow) -> Result<(), LogError> {
        let Phase::Trial(run) = &mut self.phase else {
            return Ok(());
        };
        if !self.log.keeps_beliefs() || !run.robot_present {
            return Ok(());
        }
        match run.trial.final_belief(BELIEF_WAIT) {
            Some(belief) if belief.is_empty() => Ok(()),
            Some(belief) => self.log.append_beliefs(&BeliefRow::of(row, &belief)),
            None => self.log.event(
                self.now,
                "belief_missing",
                &format!(
                    "trial {} attempt {}: the planner did not give its belief within {} s",
                    row.trial_overall,
                    row.attempt,
                    BELIEF_WAIT.as_secs_f64()
                ),
            ),
        }
    }

    /// Logs the trial in progress as aborted (its tick file and row).
    fn abort_trial(&mut self, reason: &str) -> Result<(), LogError> {
        let Phase::Trial(run) = &self.phase else {
            return Ok(());
        };
        let Some(slot) = run.slot else {
            return Ok(()); // practice: nothing recorded
        };
        let file = format!(
            "{}/trial_{:03}_aborted_{}.csv",
            log::TICKS,
            slot.trial_overall,
            run.attempt
        );
        self.log.write_ticks(&file, run.ticks())?;
        let row = self.trial_row(run, Status::Aborted, reason, file);
        self.log_belief(&row)?;
        self.log.append_trial(&row)?;
        self.attempts.insert(slot.trial_overall, row.attempt);
        Ok(())
    }
}

fn answer(r: Result<(), SurveyError>) -> Response {
    match r {
        Ok(()) => Response::Accepted,
        Err(e) => Response::Rejected(e.to_string()),
    }
}

/// The seed of recorded trial `trial_overall` (1-based): start-pose jitter, and the root of the
/// planner's and the simulated human's seeds. A redo gets the same seed.
pub fn trial_seed(study_seed: u64, participant: &str, trial_overall: usize) -> u64 {
    derive_seed(study_seed, participant, Stream::Trial, trial_overall as u64)
}

/// The seed of the planner of the trial with seed `trial_seed` (replay rebuilds it from this).
pub fn planner_seed(study_seed: u64, participant: &str, trial_seed: u64) -> u64 {
    derive_seed(study_seed, participant, Stream::Planner, trial_seed)
}

/// The InteractionEvents a completed trial leaves in the history, from its row, so that a resumed
/// session (which reads rows back) gets bit-identical history.
pub fn events_of(row: &TrialRow) -> InteractionEvents {
    InteractionEvents {
        index: row.trial_in_block - 1,
        robot_first: row.robot_first,
        collision: row.collisions > 0,
        lane_progress: row.lane_progress,
        // A session of a version before the column never counted "ahead at the end".
        robot_ahead_at_end: row.robot_ahead_at_end.unwrap_or(false),
    }
}

/// The participant's completed session of this study, when `cfg` asks for a second one; an
/// error naming it and the flag when it does not (one rule for the launcher, `run` and
/// `headless`: a completed participant is never run again by accident).
fn refuse_completed(cfg: &NewSession, study: &str) -> anyhow::Result<Option<PathBuf>> {
    let Some(done) = super::resume::find_completed(&cfg.out_root, study, &cfg.participant) else {
        return Ok(None);
    };
    if !cfg.new_session {
        anyhow::bail!(
            "participant {} has already completed study {} (session {})\n  fix: use another \
             participant ID, or pass --new-session to start a second session on purpose (logged \
             as repeat_participant; the launcher's \"Start a second session\" does the same)",
            cfg.participant,
            study,
            done.display()
        );
    }
    Ok(Some(done))
}

/// Refuses to resume `dir` when the protocol file `path` no longer is the one the session began
/// with: the session would go on under the old protocol (the manifest's) while the researcher
/// believes the edit applies.
fn refuse_changed_protocol(dir: &Path, m: &Manifest, path: &Path) -> anyhow::Result<()> {
    let Ok(text) = protocol::read_text(path) else {
        return Ok(());
    };
    let now = protocol::hash(&text);
    if now != m.protocol_sha256 {
        anyhow::bail!(
            "{} is an unfinished session that began under another version of {} (sha256 {} \
             then, {} now)\n  fix: restore the protocol as it was (its text is in the session's \
             manifest.json, protocol_text) to resume, or pass --new-session to start a new \
             session under the edited protocol (the unfinished one is left as it is)",
            dir.display(),
            path.display(),
            m.protocol_sha256,
            now
        );
    }
    Ok(())
}

fn fresh_session_dir(base: &Path) -> (String, PathBuf) {
    let name = log::session_name_now();
    let mut candidate = name.clone();
    let mut k = 1;
    while base.join(&candidate).exists() {
        k += 1;
        candidate = format!("{name}-{k}");
    }
    (candidate.clone(), base.join(candidate))
}

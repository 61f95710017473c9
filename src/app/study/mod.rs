//! The study manager in the window: the launcher, then a [`Session`]'s screens.
//!
//! The session is the same state machine the headless runner drives: this activity only shows
//! [`Session::screen`] and feeds it inputs, and trial physics runs through the session's own
//! `Input::Tick` (fixed steps of the block's dt), so the window logs exactly what a headless run
//! would. UI clicks and keys are collected in `ui` and applied in the next `update`, with the
//! window clock; the ones collected for a screen that has gone since are dropped.
//!
//! The robot's planner runs on its own thread ([`ThreadFactory`]), so a slow planning call never
//! holds up a frame; each tick logs the control the robot actually applied, which is all replay
//! needs. Trials pause by themselves when the participant cannot drive ([`super::pause`]).

use super::activity::{Activity, Frame, SceneFrame, UiKey};
use super::clock::FixedStep;
use super::key_gate::KeyGate;
use super::lights::scene_lights;
use super::pause::{AutoPause, Cause, Decision};
use crate::input::mapping::{SteeringFeel, to_control};
use crate::study::launcher::LauncherForm;
use crate::study::robot::{RobotFactory, ThreadFactory};
use crate::study::session::{Input, NewSession, Operator, Response, Screen, Session, TrialView};
use crate::trial::PlannerNote;
use crate::ui::questions::{ConsentState, FormState, draw_consent, draw_form};
use crate::ui::study::{self as screens, Action, Keys};
use crate::ui::{HudInfo, draw_hud};
use crate::world::Control;
use std::path::{Path, PathBuf};
use std::sync::mpsc::Receiver;

/// The robot's planners for window sessions: each on its own thread, with its overruns and
/// fallbacks reported for events.log.
mod actions;
mod driving;
mod labels;
mod operator;
#[cfg(test)]
mod tests;

use labels::{overruns_logged, screen_kind, screen_name, trial_label};

/// How long the collision banner stays up after the cars last touched (s): contacts of 0.05 to
/// 0.2 s showed no banner a participant could read.
pub const COLLISION_BANNER_S: f64 = 1.5;

fn factory() -> (Box<dyn RobotFactory>, Receiver<PlannerNote>) {
    let (f, rx) = ThreadFactory::new();
    (Box::new(f), rx)
}

enum Stage {
    Launcher {
        form: Box<LauncherForm>,
        id_text: String,
        start_error: Option<String>,
    },
    Session(Box<Session>),
}

/// Which screen is up: (step index, kind of screen). The launcher is (usize::MAX, 0).
type ScreenId = (usize, u8);

pub struct StudyApp {
    stage: Stage,
    actions: Vec<Action>,
    /// The screen the queued actions were taken on.
    actions_for: ScreenId,
    clock: FixedStep,
    feel: SteeringFeel,
    hud: HudInfo,
    input_line: String,
    legend: bool,
    quit: bool,
    /// Clock of the last update, for actions applied outside `update`.
    now: f64,
    notes: Option<Receiver<PlannerNote>>,
    pause: AutoPause,
    /// What stops driving this frame (focus, device), from the last update.
    cause: Option<Cause>,
    /// The screen on display.
    screen: ScreenId,
    /// No key carries over from one screen to the next.
    gate: KeyGate,
    /// A resumed session waits on a "Ready" card for the operator before its trial counts down.
    await_ready: bool,
    /// The participant's text sizes are set on the egui context.
    styled: bool,
    /// Planner overruns and failures the robot's thread reported (shown to the operator).
    overruns: u32,
    /// The screen egui last drew (its focus is cleared when this changes).
    drawn: Option<ScreenId>,
    /// The form on display (highlight, typed text, a refused entry).
    form: FormState,
    /// The highlighted option of a watch-and-choose question.
    choice: Option<usize>,
    consent: ConsentState,
    /// The operator window's belief history for the trial on screen.
    beliefs: Option<operator::BeliefHistory>,
    /// The wheel is the input in use (else the keyboard), from the last update.
    wheel: bool,
    /// When the cars last touched (window clock): the banner stays up for
    /// [`COLLISION_BANNER_S`], so that a contact of a tick or two is seen.
    contact_seen: Option<f64>,
    /// When the operator window's Resume was pressed: it waits for the participant's window to
    /// have the focus back (the click took it), [`operator::RESUME_WAIT_S`] at most.
    resume_asked: Option<f64>,
}

impl StudyApp {
    fn with_stage(stage: Stage, notes: Option<Receiver<PlannerNote>>) -> Self {
        let mut app = StudyApp {
            stage,
            actions: Vec::new(),
            actions_for: (usize::MAX, 0),
            clock: FixedStep::new(0.05),
            feel: SteeringFeel::default(),
            hud: HudInfo::default(),
            input_line: String::new(),
            legend: false,
            quit: false,
            now: 0.0,
            notes,
            pause: AutoPause::default(),
            cause: None,
            screen: (usize::MAX, 0),
            gate: KeyGate::default(),
            await_ready: false,
            styled: false,
            overruns: 0,
            drawn: None,
            form: FormState::default(),
            choice: None,
            consent: ConsentState::default(),
            beliefs: None,
            resume_asked: None,
            contact_seen: None,
            wheel: false,
        };
        app.screen = app.screen_id();
        app
    }

    /// The launcher listing `protocol_dir`, with `default` (e.g. "demo.toml") selected.
    pub fn launcher(protocol_dir: &Path, default: &str, out_root: &Path) -> Self {
        Self::with_stage(
            Stage::Launcher {
                form: Box::new(LauncherForm::new(protocol_dir, default, out_root)),
                id_text: String::new(),
                start_error: None,
            },
            None,
        )
    }

    /// Starts a session straight away (`run --protocol F --participant ID`); if the participant
    /// has an unfinished session of this study, it is resumed instead, as `headless` does
    /// ([`Session::open`], which takes the participant's lock before it looks).
    pub fn start(cfg: &NewSession) -> anyhow::Result<Self> {
        let (f, rx) = factory();
        let session = Session::open(cfg, f)?;
        let resumed = session.was_resumed().then(|| session.dir().to_path_buf());
        let mut app = Self::with_stage(Stage::Session(Box::new(session)), Some(rx));
        if let Some(dir) = resumed {
            tracing::info!(dir = %dir.display(), "resumed the participant's unfinished session");
            app.await_ready = true;
            app.overruns = overruns_logged(&dir);
        }
        Ok(app)
    }

    /// Continues an unfinished session from its folder; a trial waits for the operator's
    /// "Ready" before it counts down.
    pub fn resume(dir: &Path) -> anyhow::Result<Self> {
        let (f, rx) = factory();
        let session = Session::resume(dir, f)?;
        let mut app = Self::with_stage(Stage::Session(Box::new(session)), Some(rx));
        app.await_ready = true;
        app.overruns = overruns_logged(dir);
        Ok(app)
    }

    /// `run --participant ID` alone: resumes the participant's most recent unfinished session in
    /// `out_root` (any study), or opens the launcher with the ID filled in.
    pub fn for_participant(
        protocol_dir: &Path,
        default: &str,
        out_root: &Path,
        participant: &str,
    ) -> anyhow::Result<Self> {
        if let Some(dir) = unfinished_of(out_root, participant) {
            tracing::info!(dir = %dir.display(), "resuming the participant's unfinished session");
            return Self::resume(&dir);
        }
        let mut app = Self::launcher(protocol_dir, default, out_root);
        if let Stage::Launcher { form, id_text, .. } = &mut app.stage {
            form.set_participant(participant);
            *id_text = participant.to_string();
        }
        Ok(app)
    }

    pub fn session(&self) -> Option<&Session> {
        match &self.stage {
            Stage::Session(s) => Some(s),
            Stage::Launcher { .. } => None,
        }
    }

    /// The session folder, once a session runs.
    pub fn session_dir(&self) -> Option<PathBuf> {
        self.session().map(|s| s.dir().to_path_buf())
    }

    fn screen_id(&self) -> ScreenId {
        match &self.stage {
            Stage::Launcher { .. } => (usize::MAX, 0),
            Stage::Session(s) => (s.progress().0, screen_kind(&s.screen())),
        }
    }

    /// Appends a line to the session's events.log (pauses, planner overruns, devices). A write
    /// that fails is reported, not fatal: the session's own writes stop it if the disk is gone.
    fn event(&self, kind: &str, detail: &str) {
        // At the session's clock, which goes on across resumes (the window's starts at 0).
        if let Some(s) = self.session()
            && let Err(e) = s.note(kind, detail)
        {
            tracing::error!("cannot write to events.log: {e}");
        }
    }

    /// Notes when the screen changes (a new screen's key gate and survey highlight).
    fn track_screen(&mut self) {
        let id = self.screen_id();
        if id != self.screen {
            self.screen = id;
            self.gate.new_screen(self.now);
            // A contact at the end of one drive is not shown over the next one's countdown.
            self.contact_seen = None;
            self.form = FormState::default();
            self.choice = None;
            self.consent = ConsentState::default();
        }
    }
}

/// What the controls of the input in use do, for the participant.
fn controls(wheel: bool) -> &'static str {
    if wheel {
        "Controls: steer with the wheel; the right pedal accelerates, the middle pedal brakes."
    } else {
        "Controls: Left and Right arrows (or A and D) steer; Up (or W) accelerates; Down (or S) \
         brakes."
    }
}

/// The participant's most recent unfinished session in `out_root`, over every study.
fn unfinished_of(out_root: &Path, participant: &str) -> Option<PathBuf> {
    let studies = std::fs::read_dir(out_root).ok()?;
    studies
        .flatten()
        .filter_map(|e| e.file_name().into_string().ok())
        .filter_map(|study| crate::study::resume::find_unfinished(out_root, &study, participant))
        .max_by(|a, b| a.file_name().cmp(&b.file_name()))
}

impl Activity for StudyApp {
    fn update(&mut self, f: &mut Frame<'_>) {
        self.now = self.now.max(f.now);
        self.wheel = f.input.uses_wheel();
        self.input_line = match f.input.block() {
            Some(b) => format!("Input: {}", b.message()),
            None if f.input.uses_wheel() => format!(
                "Input: wheel '{}' OK (steer {:+.2})",
                f.input.wheel.name,
                f.input.input().steer
            ),
            None => format!(
                "Input: keyboard OK (arrows / WASD; steer {:+.2})",
                f.input.input().steer
            ),
        };
        self.cause = Cause::of(
            f.focused,
            f.never_focused,
            f.input.block().map(|b| b.message()),
        );
        self.operator_resume(f.now);
        if let Stage::Launcher { form, .. } = &mut self.stage {
            form.input_ok = f.input.block().is_none();
            if f.pressed.contains(&UiKey::Escape) {
                self.quit = true;
            }
        }
        self.device_events(f);
        for a in std::mem::take(&mut self.actions) {
            // Actions taken on a screen that has gone since (e.g. a second Enter) are dropped.
            if self.screen_id() != self.actions_for {
                break;
            }
            self.apply(f.now, a);
        }
        if let Stage::Session(s) = &mut self.stage
            && matches!(s.screen(), Screen::Break { .. })
        {
            s.handle(f.now, Input::Time);
        }
        self.hold_for_ready();
        self.auto_pause();
        self.tick_trial(f);
        self.track_screen();
        // This frame draws the screen the session is on now: a form's response times count
        // from here.
        if let Stage::Session(s) = &mut self.stage {
            s.shown(f.now);
            super::exit_note::watch((!s.is_finished()).then(|| s.dir()));
        }
    }

    fn filter_input(&mut self, raw: &mut egui::RawInput) {
        self.gate.filter(&mut raw.events, self.now);
    }

    fn ui(&mut self, ctx: &egui::Context) {
        if !std::mem::replace(&mut self.styled, true) {
            crate::ui::fonts::participant_text(ctx);
        }
        if self.drawn != Some(self.screen) {
            screens::clear_focus(ctx);
            self.drawn = Some(self.screen);
        }
        let keys = Keys::read(ctx);
        let (ops, legend) = screens::operator_chords(ctx);
        self.legend ^= legend;
        let mut acts: Vec<Action> = ops.into_iter().map(Action::Operator).collect();
        match &mut self.stage {
            Stage::Launcher {
                form,
                id_text,
                start_error,
            } => acts.extend(screens::draw_launcher(
                ctx,
                form,
                id_text,
                &self.input_line,
                start_error.as_deref(),
                keys,
            )),
            Stage::Session(s) => {
                let close = |a: Vec<Action>| -> Vec<Action> {
                    a.into_iter().map(|_| Action::Close).collect()
                };
                let more = match s.screen() {
                    Screen::Consent(c) => draw_consent(ctx, c, &mut self.consent, keys),
                    Screen::Demographics(f) | Screen::Survey(f) => {
                        draw_form(ctx, f, &mut self.form, keys)
                    }
                    Screen::Text { title, text } => {
                        // Every text screen (instructions, a practice's or condition's text)
                        // says what the controls of the input in use do.
                        // (not in a protocol where nobody drives: watch and choose only).
                        let text = match s.study().drives() {
                            true => format!("{text}\n\n{}", controls(self.wheel)),
                            false => text.to_string(),
                        };
                        screens::draw_text(ctx, title, &text, "Continue", keys)
                    }
                    Screen::Countdown { trial: v, .. } | Screen::Trial(v) => {
                        draw_hud(ctx, &self.hud);
                        if v.paused && self.await_ready {
                            screens::draw_ready(ctx, &trial_label(&v), keys)
                        } else {
                            if v.paused {
                                let view = self
                                    .pause
                                    .view(self.cause.as_ref(), s.study().session.countdown_s);
                                screens::draw_paused(ctx, &view);
                            }
                            Vec::new()
                        }
                    }
                    Screen::Choice { choose, .. } => {
                        draw_hud(ctx, &self.hud);
                        let labels: Vec<&str> =
                            choose.options.iter().map(|o| o.label.as_str()).collect();
                        screens::draw_choice(ctx, &choose.prompt, &labels, self.choice, keys)
                    }
                    Screen::Break { remaining_s } => screens::draw_break(ctx, remaining_s, keys),
                    Screen::End { text }
                    | Screen::Declined { text }
                    | Screen::ScreenedOut { text } => {
                        close(screens::draw_text(ctx, "Thank you", text, "Close", keys))
                    }
                    Screen::Quit { dir } => close(screens::draw_text(
                        ctx,
                        "Session saved",
                        &format!(
                            "The session was stopped and saved in {}. It can be resumed from the \
                             launcher with the same participant ID.",
                            dir.display()
                        ),
                        "Close",
                        keys,
                    )),
                    Screen::Stopped { message } => close(screens::draw_text(
                        ctx,
                        "The session stopped",
                        message,
                        "Close",
                        keys,
                    )),
                };
                acts.extend(more);
                if self.legend {
                    let criterion = match s.screen() {
                        Screen::Trial(v)
                        | Screen::Countdown { trial: v, .. }
                        | Screen::Choice { trial: v, .. } => {
                            operator::criterion_line(&v).map(|l| format!("\n{l}"))
                        }
                        _ => None,
                    };
                    let status = format!(
                        "Participant {}: {}{}\nPlanner overruns this session: {}",
                        s.ids().participant,
                        screen_name(&s.screen()),
                        criterion.unwrap_or_default(),
                        self.overruns
                    );
                    screens::draw_operator_legend(ctx, &status);
                }
            }
        }
        if !acts.is_empty() {
            self.actions_for = self.screen;
        }
        self.actions.extend(acts);
    }

    fn scene(&self) -> Option<SceneFrame<'_>> {
        let s = self.session()?;
        match s.screen() {
            Screen::Trial(v)
            | Screen::Countdown { trial: v, .. }
            | Screen::Choice { trial: v, .. } => {
                let (h, r) = s
                    .trial()
                    .and_then(|t| t.ticks().last())
                    .map_or((Control::ZERO, Control::ZERO), |t| t.controls());
                Some(SceneFrame {
                    scene: &v.world.scene,
                    lights: scene_lights(&v.world.scene, v.state, h, r, self.now),
                    human: v.state.human,
                    robot: v.robot_present.then_some(v.state.robot),
                })
            }
            _ => None,
        }
    }

    fn done(&self) -> bool {
        self.quit
    }

    fn operator_view(&mut self) -> Option<crate::ui::operator::OperatorView> {
        self.operator_state()
    }

    fn operator(&mut self, op: Operator) {
        self.operator_button(op);
    }

    fn label(&self) -> String {
        match &self.stage {
            Stage::Launcher { .. } => "launcher".into(),
            Stage::Session(s) => format!("session {}", s.step_key()),
        }
    }

    fn title(&self) -> Option<String> {
        Some(match &self.stage {
            Stage::Launcher { .. } => "influence-sim - launcher".into(),
            Stage::Session(s) => {
                let study = &s.study().title;
                let study = if study.is_empty() {
                    &s.study().name
                } else {
                    study
                };
                format!("influence-sim - {} - {study}", s.ids().participant)
            }
        })
    }
}

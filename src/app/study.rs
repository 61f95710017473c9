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
use crate::study::robot::{RobotFactory, ThreadFactory};
use crate::study::session::{
    Input, LauncherForm, NewSession, Operator, Response, Screen, Session, TrialView,
};
use crate::trial::PlannerNote;
use crate::ui::study::{self as screens, Action, Keys};
use crate::ui::{HudInfo, draw_hud};
use crate::world::Control;
use std::path::{Path, PathBuf};
use std::sync::mpsc::Receiver;

/// The robot's planners for window sessions: each on its own thread, with its overruns and
/// fallbacks reported for events.log.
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

fn screen_kind(s: &Screen<'_>) -> u8 {
    match s {
        Screen::Demographics(_) => 1,
        Screen::Text { .. } => 2,
        Screen::Countdown { .. } => 3,
        Screen::Trial(_) => 4,
        Screen::Survey(_) => 5,
        Screen::Break { .. } => 6,
        Screen::End { .. } => 7,
        Screen::Quit { .. } => 8,
        Screen::Stopped { .. } => 9,
    }
}

pub struct StudyApp {
    stage: Stage,
    actions: Vec<Action>,
    /// The screen the queued actions were taken on.
    actions_for: ScreenId,
    clock: FixedStep,
    feel: SteeringFeel,
    demo_texts: Vec<String>,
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
    survey_cursor: usize,
    /// The demographics field whose last entry the form refused, with the message.
    demo_error: Option<(usize, String)>,
}

impl StudyApp {
    fn with_stage(stage: Stage, notes: Option<Receiver<PlannerNote>>) -> Self {
        let mut app = StudyApp {
            stage,
            actions: Vec::new(),
            actions_for: (usize::MAX, 0),
            clock: FixedStep::new(0.05),
            feel: SteeringFeel::default(),
            demo_texts: Vec::new(),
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
            survey_cursor: 0,
            demo_error: None,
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

    /// Applies one click or chord at clock `now`. A survey's Continue is only forwarded when the
    /// button is enabled (every item answered), as the screen draws it.
    pub fn apply(&mut self, now: f64, action: Action) {
        self.now = self.now.max(now);
        let now = self.now;
        match &mut self.stage {
            Stage::Launcher {
                form, start_error, ..
            } => match action {
                Action::SelectProtocol(i) => {
                    form.selected = i;
                    let id = form.participant.clone();
                    form.set_participant(&id);
                }
                Action::SetParticipant(id) => form.set_participant(&id),
                Action::Close => self.quit = true,
                Action::ConfirmRepeat => form.repeat_confirmed = true,
                Action::Start => {
                    let (f, rx) = factory();
                    let repeat_of = form.completed.clone();
                    match form
                        .start()
                        .and_then(|cfg| Session::create(&cfg, f).map_err(|e| format!("{e:#}")))
                    {
                        Ok(s) => {
                            if let Some(done) = repeat_of {
                                let detail = format!(
                                    "the operator confirmed a second session; the completed one \
                                     is {}",
                                    done.display()
                                );
                                if let Err(e) = s.note("repeat_participant", &detail) {
                                    tracing::error!("cannot write to events.log: {e}");
                                }
                            }
                            self.stage = Stage::Session(Box::new(s));
                            self.notes = Some(rx);
                        }
                        Err(e) => *start_error = Some(e),
                    }
                }
                Action::Resume => {
                    if let Some(dir) = form.resumable.clone() {
                        let (f, rx) = factory();
                        match Session::resume(&dir, f) {
                            Ok(s) => {
                                self.stage = Stage::Session(Box::new(s));
                                self.notes = Some(rx);
                                self.await_ready = true;
                                self.overruns = overruns_logged(&dir);
                            }
                            Err(e) => *start_error = Some(format!("{e:#}")),
                        }
                    }
                }
                _ => {}
            },
            Stage::Session(s) => {
                let input = match action {
                    Action::Continue => Input::Continue,
                    Action::SurveySelect { item, value } => Input::SurveySelect { item, value },
                    Action::SurveySubmit => match s.screen() {
                        Screen::Survey(f) if screens::survey_continue_enabled(f) => {
                            Input::SurveySubmit
                        }
                        _ => return,
                    },
                    Action::DemographicsSet { field, value } => {
                        // A refused entry must not leave the last accepted one standing (typing
                        // "300" after "30" would submit 30): clear the field and say why.
                        let r = s.handle(now, Input::DemographicsSet { field, value });
                        if let Response::Rejected(m) = r {
                            s.handle(
                                now,
                                Input::DemographicsSet {
                                    field,
                                    value: String::new(),
                                },
                            );
                            self.demo_error = Some((field, m));
                        } else if self.demo_error.as_ref().is_some_and(|e| e.0 == field) {
                            self.demo_error = None;
                        }
                        return;
                    }
                    Action::DemographicsSubmit => Input::DemographicsSubmit,
                    Action::Operator(Operator::Pause) => {
                        let paused = s.trial().is_some_and(|t| t.paused);
                        if !paused {
                            Input::Operator(Operator::Pause)
                        } else if AutoPause::operator_may_resume(self.cause.as_ref()) {
                            self.pause.active = None;
                            Input::Operator(Operator::Unpause)
                        } else {
                            tracing::info!(
                                "the trial stays paused until this is solved: {:?}",
                                self.cause
                            );
                            return;
                        }
                    }
                    Action::Ready => {
                        let paused = s.trial().is_some_and(|t| t.paused);
                        if !self.await_ready || !paused {
                            return;
                        }
                        if !AutoPause::operator_may_resume(self.cause.as_ref()) {
                            return;
                        }
                        self.await_ready = false;
                        let key = s.step_key();
                        if let Err(e) = s.note("ready", &key) {
                            tracing::error!("cannot write to events.log: {e}");
                        }
                        Input::Operator(Operator::Unpause)
                    }
                    Action::Operator(op) => Input::Operator(op),
                    Action::Close => {
                        if s.is_finished() {
                            self.quit = true;
                        }
                        return;
                    }
                    _ => return,
                };
                let r = s.handle(now, input);
                if let Response::Rejected(m) = r {
                    tracing::info!("input refused: {m}");
                }
                self.clock.reset();
            }
        }
    }

    /// Writes what the planner threads reported since the last call to events.log, under the
    /// step it happened in.
    fn drain_notes(&mut self, step: &str) {
        let Some(rx) = &self.notes else { return };
        let notes: Vec<PlannerNote> = rx.try_iter().collect();
        for n in notes {
            if matches!(n.kind, "planner_overrun" | "planner_failed") {
                self.overruns += 1;
            }
            self.event(n.kind, &format!("{step} {}", n.detail));
        }
    }

    /// After a resume, holds the trial (or its countdown) paused until the operator's "Ready";
    /// a resume onto any other screen needs none.
    fn hold_for_ready(&mut self) {
        if !self.await_ready {
            return;
        }
        let Stage::Session(s) = &mut self.stage else {
            return;
        };
        match s.trial().map(|t| t.paused) {
            None => self.await_ready = false,
            Some(true) => {}
            Some(false) => {
                s.handle(self.now, Input::Operator(Operator::Pause));
                let key = s.step_key();
                self.event("ready_wait", &key);
            }
        }
    }

    /// Pauses or resumes the trial for what stops driving (see [`super::pause`]).
    fn auto_pause(&mut self) {
        let Stage::Session(s) = &mut self.stage else {
            self.pause.active = None;
            return;
        };
        let (trial, paused) = match s.trial() {
            Some(t) => (true, t.paused),
            None => (false, false),
        };
        let key = s.step_key();
        match self.pause.decide(trial, paused, self.cause.clone()) {
            Decision::Nothing => {}
            Decision::Pause(c) => {
                s.handle(self.now, Input::Operator(Operator::Pause));
                self.event("auto_pause", &format!("{key}: {}", c.log_text()));
            }
            Decision::Changed(c) => {
                self.event("auto_pause", &format!("{key}: now {}", c.log_text()));
            }
            Decision::Resume => {
                s.handle(self.now, Input::Operator(Operator::Unpause));
                self.clock.reset();
                self.event("auto_resume", &key);
            }
        }
    }

    /// Logs wheel connections and disconnections (docs/gui.md: events.log records device changes).
    fn device_events(&self, f: &mut Frame<'_>) {
        for e in f.input.wheel.drain_events() {
            let what = if e.connected {
                "connected"
            } else {
                "disconnected"
            };
            tracing::info!(t = e.t, device = %e.name, "input device {what}");
            self.event("device", &format!("{} {what}", e.name));
        }
    }

    fn tick_trial(&mut self, f: &mut Frame<'_>) {
        let Stage::Session(s) = &mut self.stage else {
            return;
        };
        match s.screen() {
            Screen::Countdown { .. } => {
                s.handle(f.now, Input::Time);
                self.clock.reset();
            }
            Screen::Trial(v) if !v.paused => {
                self.clock.dt = v.block.dt;
                let steps = self.clock.advance(f.dt);
                let input = f.input.input();
                for _ in 0..steps {
                    let Stage::Session(s) = &mut self.stage else {
                        break;
                    };
                    let Screen::Trial(v) = s.screen() else { break };
                    let human = to_control(
                        input,
                        &v.world.scene.human_car,
                        v.state.human.speed,
                        &self.feel,
                    );
                    let key = s.step_key();
                    s.handle(f.now, Input::Tick { human });
                    self.drain_notes(&key);
                }
            }
            _ => {}
        }
        let Stage::Session(s) = &self.stage else {
            return;
        };
        self.hud = match s.screen() {
            Screen::Trial(v) | Screen::Countdown { trial: v, .. } => HudInfo {
                score: if v.block.score_display { v.score } else { 0.0 },
                speed_kmh: v.state.human.speed * 3.6,
                trial_label: trial_label(&v),
                countdown: match s.screen() {
                    Screen::Countdown { remaining_s, .. } if !v.paused => Some(remaining_s),
                    _ => None,
                },
                // A paused trial gets its own screen (drawn in `ui`).
                message: None,
                result: None,
                footer: if f.input.uses_wheel() {
                    "wheel and pedals".into()
                } else {
                    "arrows / WASD".into()
                },
                collision: v.state.in_contact,
                notice: (!v.practice
                    && v.trial_overall == 1
                    && !s.study().practice.is_empty()
                    && matches!(s.screen(), Screen::Countdown { .. }))
                .then(|| "Practice is over: the study begins".to_string()),
            },
            _ => HudInfo::default(),
        };
    }

    /// Notes when the screen changes (a new screen's key gate and survey highlight).
    fn track_screen(&mut self) {
        let id = self.screen_id();
        if id != self.screen {
            self.screen = id;
            self.gate.new_screen(self.now);
            self.survey_cursor = 0;
            self.demo_error = None;
        }
    }
}

/// Planner overruns and failures events.log holds, so that the operator's count goes on across
/// resumes.
fn overruns_logged(dir: &Path) -> u32 {
    crate::study::log::read_events(dir)
        .unwrap_or_default()
        .iter()
        .filter(|e| matches!(e.kind.as_str(), "planner_overrun" | "planner_failed"))
        .count() as u32
}

/// "Practice 2 of 6" or "Trial 7 of 12", as the participant's HUD, the Ready card and the
/// operator panel name a trial (both indices are 1-based).
fn trial_label(v: &TrialView<'_>) -> String {
    if v.practice {
        format!("Practice {} of {}", v.trial_in_block, v.trials_in_block)
    } else {
        format!("Trial {} of {}", v.trial_overall, v.total_trials)
    }
}

/// The screen as the operator reads it ("Trial 9 of 12"), not the session's step id.
fn screen_name(screen: &Screen<'_>) -> String {
    match screen {
        Screen::Demographics(_) => "demographics form".into(),
        Screen::Text { title, .. } => format!("text screen \"{title}\""),
        Screen::Countdown { trial: v, .. } | Screen::Trial(v) => {
            let what = trial_label(v);
            let robot = v
                .block
                .planner
                .as_ref()
                .map_or("no robot", |p| p.name.as_str());
            let paused = if v.paused { ", paused" } else { "" };
            format!("{what} ({}, {robot}{paused})", v.block.scene.name())
        }
        Screen::Survey(f) => format!("survey \"{}\"", f.spec.title),
        Screen::Break { .. } => "break".into(),
        Screen::End { .. } => "end of the study".into(),
        Screen::Quit { .. } => "saved and stopped".into(),
        Screen::Stopped { .. } => "stopped by an error".into(),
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
                    Screen::Demographics(f) => screens::draw_demographics(
                        ctx,
                        f,
                        &mut self.demo_texts,
                        self.demo_error.as_ref(),
                        keys,
                    ),
                    Screen::Text { title, text } => {
                        screens::draw_text(ctx, title, text, "Continue", keys)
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
                    Screen::Survey(f) => {
                        screens::draw_survey(ctx, f, &mut self.survey_cursor, keys)
                    }
                    Screen::Break { remaining_s } => screens::draw_break(ctx, remaining_s, keys),
                    Screen::End { text } => {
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
                    let status = format!(
                        "Participant {}: {}\nPlanner overruns this session: {}",
                        s.ids().participant,
                        screen_name(&s.screen()),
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
            Screen::Trial(v) | Screen::Countdown { trial: v, .. } => {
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

    fn label(&self) -> String {
        match &self.stage {
            Stage::Launcher { .. } => "launcher".into(),
            Stage::Session(s) => format!("session {}", s.step_key()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn demo() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("study_protocols/demo.toml")
    }

    /// Skips screens (operator Skip) until the first survey.
    fn to_survey(app: &mut StudyApp) {
        for k in 0..100 {
            if matches!(app.session().unwrap().screen(), Screen::Survey(_)) {
                return;
            }
            app.apply(k as f64, Action::Operator(Operator::Skip));
        }
        panic!("no survey screen reached");
    }

    #[test]
    fn survey_continue_needs_every_item_answered() {
        let tmp = tempfile::tempdir().unwrap();
        let cfg = NewSession {
            out_root: tmp.path().to_path_buf(),
            protocol_path: demo(),
            participant: "T1".into(),
            ..Default::default()
        };
        let mut app = StudyApp::start(&cfg).unwrap();
        to_survey(&mut app);
        let n = match app.session().unwrap().screen() {
            Screen::Survey(f) => {
                assert!(
                    f.answers.iter().all(Option::is_none),
                    "nothing pre-selected"
                );
                assert!(!screens::survey_continue_enabled(f));
                f.spec.items.len()
            }
            _ => unreachable!(),
        };
        assert!(n >= 2, "the demo survey has two items");
        app.apply(200.0, Action::SurveySelect { item: 0, value: 5 });
        app.apply(201.0, Action::SurveySubmit);
        match app.session().unwrap().screen() {
            Screen::Survey(f) => {
                assert!(!screens::survey_continue_enabled(f));
                assert_eq!(f.answers[0], Some(5));
            }
            _ => panic!("Continue was accepted with an unanswered item"),
        }
        for i in 1..n {
            app.apply(202.0, Action::SurveySelect { item: i, value: 2 });
        }
        match app.session().unwrap().screen() {
            Screen::Survey(f) => assert!(screens::survey_continue_enabled(f)),
            _ => unreachable!(),
        }
        app.apply(203.0, Action::SurveySubmit);
        assert!(
            !matches!(app.session().unwrap().screen(), Screen::Survey(_)),
            "Continue with every item answered leaves the survey"
        );
    }

    #[test]
    fn launcher_defaults_to_demo_and_validates_the_id() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = demo().parent().unwrap().to_path_buf();
        let mut app = StudyApp::launcher(&dir, "demo.toml", tmp.path());
        let Stage::Launcher { form, .. } = &app.stage else {
            unreachable!()
        };
        assert!(form.protocols[form.selected].ends_with("demo.toml"));
        app.apply(0.0, Action::SetParticipant("bad id!".into()));
        app.apply(0.1, Action::Start);
        assert!(app.session().is_none(), "an invalid ID does not start");
        if let Stage::Launcher { form, .. } = &mut app.stage {
            assert!(form.error.is_some());
            form.input_ok = true;
        }
        app.apply(0.2, Action::SetParticipant("T2".into()));
        app.apply(0.3, Action::Start);
        let dir = app.session_dir().expect("a valid ID starts the session");
        assert!(dir.join("manifest.json").is_file());
    }

    use crate::input::Profile;
    use crate::input::axes::AxisCode;
    use crate::input::hub::{InputHub, InputMode};
    use crate::input::virtual_device::VirtualDevice;

    /// Skips screens until the first trial (the practice drive) is up.
    fn to_trial(app: &mut StudyApp) {
        for k in 0..100 {
            if app.session().unwrap().trial().is_some() {
                return;
            }
            app.apply(k as f64 * 0.01, Action::Operator(Operator::Skip));
        }
        panic!("no trial reached");
    }

    fn frame(app: &mut StudyApp, hub: &mut InputHub, now: f64, focused: bool) {
        frame_with(app, hub, now, focused, false);
    }

    fn frame_with(
        app: &mut StudyApp,
        hub: &mut InputHub,
        now: f64,
        focused: bool,
        never_focused: bool,
    ) {
        hub.update(now, 0.05);
        app.update(&mut Frame {
            now,
            dt: 0.05,
            input: hub,
            focused,
            never_focused,
            pressed: &[],
        });
    }

    #[test]
    fn a_window_that_never_had_focus_does_not_count_down_or_drive() {
        let tmp = tempfile::tempdir().unwrap();
        let mut app = new_session(tmp.path(), "U1");
        to_trial(&mut app);
        let mut hub = InputHub::new(InputMode::Keyboard, Profile::default());
        hub.keyboard.keys.up = true;
        let mut t = 1.0;
        while t < 8.0 {
            frame_with(&mut app, &mut hub, t, true, true);
            t += 0.05;
        }
        assert_eq!(tick(&app), 0, "the trial ran without the keyboard focus");
        assert!(app.session().unwrap().trial().unwrap().paused);
        assert!(events(&app).contains("not had the keyboard focus"));
        // The first real focus lets it count down and drive.
        while t < 14.0 {
            frame_with(&mut app, &mut hub, t, true, false);
            t += 0.05;
        }
        assert!(tick(&app) > 0, "focused, the trial runs");
    }

    #[test]
    fn a_resumed_trial_waits_for_the_operators_ready() {
        let tmp = tempfile::tempdir().unwrap();
        let mut first = new_session(tmp.path(), "Y1");
        to_trial(&mut first);
        let dir = first.session_dir().unwrap();
        drop(first);
        let mut app = StudyApp::resume(&dir).unwrap();
        assert!(
            app.session().unwrap().trial().is_some(),
            "resumed at a trial"
        );
        let mut hub = InputHub::new(InputMode::Keyboard, Profile::default());
        hub.keyboard.keys.up = true;
        let mut t = 100.0;
        while t < 110.0 {
            frame(&mut app, &mut hub, t, true);
            t += 0.05;
        }
        assert_eq!(tick(&app), 0, "no countdown before Ready");
        assert!(events(&app).contains("ready_wait"));
        app.apply(t, Action::Ready);
        assert!(matches!(
            app.session().unwrap().screen(),
            Screen::Countdown { .. }
        ));
        while t < 116.0 {
            frame(&mut app, &mut hub, t, true);
            t += 0.05;
        }
        assert!(
            tick(&app) > 0,
            "after Ready and the countdown, the trial runs"
        );
        assert!(events(&app).contains("\tready\t"));
    }

    #[test]
    fn a_participant_who_completed_the_study_starts_again_only_when_confirmed() {
        let tmp = tempfile::tempdir().unwrap();
        let mut done = new_session(tmp.path(), "C1");
        for k in 0..200 {
            if done.session().unwrap().is_finished() {
                break;
            }
            done.apply(k as f64, Action::Operator(Operator::Skip));
        }
        assert!(done.session().unwrap().is_finished());
        let first = done.session_dir().unwrap();
        drop(done);
        let dir = demo().parent().unwrap().to_path_buf();
        let mut app = StudyApp::launcher(&dir, "demo.toml", tmp.path());
        if let Stage::Launcher { form, .. } = &mut app.stage {
            form.input_ok = true;
        }
        app.apply(0.0, Action::SetParticipant("C1".into()));
        app.apply(0.1, Action::Start);
        assert!(
            app.session().is_none(),
            "a finished ID started again unasked"
        );
        let Stage::Launcher { start_error, .. } = &app.stage else {
            unreachable!()
        };
        assert!(
            start_error
                .as_deref()
                .is_some_and(|e| e.contains("already completed")),
            "{start_error:?}"
        );
        app.apply(0.2, Action::ConfirmRepeat);
        app.apply(0.3, Action::Start);
        let second = app.session_dir().expect("confirmed: a second session");
        assert_ne!(second, first);
        let log = events(&app);
        assert!(log.contains("repeat_participant"), "{log}");
    }

    fn events(app: &StudyApp) -> String {
        std::fs::read_to_string(app.session_dir().unwrap().join("events.log")).unwrap()
    }

    fn tick(app: &StudyApp) -> u32 {
        app.session().unwrap().trial().unwrap().state().tick
    }

    fn new_session(tmp: &Path, id: &str) -> StudyApp {
        StudyApp::start(&NewSession {
            out_root: tmp.to_path_buf(),
            protocol_path: demo(),
            participant: id.into(),
            ..Default::default()
        })
        .unwrap()
    }

    #[test]
    fn losing_focus_pauses_the_trial_until_refocus() {
        let tmp = tempfile::tempdir().unwrap();
        let mut app = new_session(tmp.path(), "F1");
        to_trial(&mut app);
        let mut hub = InputHub::new(InputMode::Keyboard, Profile::default());
        hub.keyboard.keys.up = true;
        // Past the countdown (3 s), driving.
        let mut t = 1.0;
        while t < 5.0 {
            frame(&mut app, &mut hub, t, true);
            t += 0.05;
        }
        let running = tick(&app);
        assert!(
            running > 10,
            "the trial runs while focused ({running} ticks)"
        );
        frame(&mut app, &mut hub, t, false);
        assert!(app.session().unwrap().trial().unwrap().paused);
        let at_pause = tick(&app);
        for _ in 0..40 {
            t += 0.05;
            frame(&mut app, &mut hub, t, false);
        }
        assert_eq!(tick(&app), at_pause, "the world does not step while paused");
        let log = events(&app);
        assert!(
            log.contains("\tpause\t") && log.contains("auto_pause\tpractice"),
            "{log}"
        );
        assert!(log.contains("lost focus"), "{log}");
        // Refocus: unpaused, a countdown, then the trial goes on.
        t += 0.05;
        frame(&mut app, &mut hub, t, true);
        assert!(!app.session().unwrap().trial().unwrap().paused);
        assert!(matches!(
            app.session().unwrap().screen(),
            Screen::Countdown { .. }
        ));
        assert!(events(&app).contains("auto_resume"));
        for _ in 0..100 {
            t += 0.05;
            frame(&mut app, &mut hub, t, true);
        }
        assert!(
            tick(&app) > at_pause,
            "the trial continues after the countdown"
        );
    }

    #[test]
    fn an_unplugged_wheel_pauses_until_it_is_back_and_every_pedal_reported() {
        let tmp = tempfile::tempdir().unwrap();
        let mut app = new_session(tmp.path(), "W1");
        to_trial(&mut app);
        let pedals = |b: crate::input::virtual_device::ScriptBuilder, t: f64| {
            b.wheel(t, 32767)
                .pedal(t, AxisCode::Throttle, 255)
                .pedal(t, AxisCode::Brake, 255)
                .pedal(t, AxisCode::Clutch, 255)
        };
        let script = pedals(VirtualDevice::builder().connect(0.0), 0.1)
            .disconnect(6.0)
            .connect(8.0);
        let script = pedals(script, 9.0).build();
        let mut hub = InputHub::new(InputMode::Auto, Profile::default());
        hub.add_source(Box::new(script));
        let mut t = 0.5;
        while t < 5.9 {
            frame(&mut app, &mut hub, t, true);
            t += 0.05;
        }
        assert!(!app.session().unwrap().trial().unwrap().paused);
        let before = tick(&app);
        assert!(before > 0, "the trial runs with the wheel");
        while t < 8.5 {
            frame(&mut app, &mut hub, t, true);
            t += 0.05;
        }
        // Unplugged at 6 s, back at 8 s but pedals silent until 9 s: still paused.
        assert!(app.session().unwrap().trial().unwrap().paused);
        let paused_at = tick(&app);
        assert!(
            paused_at - before <= 3,
            "stopped within a frame of the unplug"
        );
        let log = events(&app);
        assert!(log.contains("disconnected"), "{log}");
        assert!(
            log.contains("auto_pause") && log.contains("Plug it back"),
            "{log}"
        );
        while t < 9.5 {
            frame(&mut app, &mut hub, t, true);
            t += 0.05;
        }
        assert!(!app.session().unwrap().trial().unwrap().paused);
        assert!(events(&app).contains("auto_resume"));
    }

    #[test]
    fn the_operator_chord_does_not_lift_a_pause_while_the_cause_remains() {
        let tmp = tempfile::tempdir().unwrap();
        let mut app = new_session(tmp.path(), "O1");
        to_trial(&mut app);
        let mut hub = InputHub::new(InputMode::Keyboard, Profile::default());
        frame(&mut app, &mut hub, 1.0, false);
        assert!(app.session().unwrap().trial().unwrap().paused);
        app.apply(1.1, Action::Operator(Operator::Pause));
        assert!(
            app.session().unwrap().trial().unwrap().paused,
            "no unpause while unfocused"
        );
        // The operator's own pause stays when focus comes back.
        frame(&mut app, &mut hub, 1.2, true);
        app.apply(1.3, Action::Operator(Operator::Pause));
        frame(&mut app, &mut hub, 1.4, true);
        assert!(app.session().unwrap().trial().unwrap().paused);
        frame(&mut app, &mut hub, 1.5, false);
        frame(&mut app, &mut hub, 1.6, true);
        assert!(
            app.session().unwrap().trial().unwrap().paused,
            "refocus does not lift the operator's pause"
        );
        app.apply(1.7, Action::Operator(Operator::Pause));
        assert!(!app.session().unwrap().trial().unwrap().paused);
    }

    #[test]
    fn start_resumes_an_unfinished_session_of_the_participant() {
        let tmp = tempfile::tempdir().unwrap();
        let first = new_session(tmp.path(), "R1");
        let dir = first.session_dir().unwrap();
        drop(first);
        let again = new_session(tmp.path(), "R1");
        assert_eq!(again.session_dir().unwrap(), dir);
        assert!(again.session().unwrap().was_resumed());
        let by_id =
            StudyApp::for_participant(demo().parent().unwrap(), "demo.toml", tmp.path(), "R1")
                .unwrap();
        assert_eq!(by_id.session_dir().unwrap(), dir);
        let nobody =
            StudyApp::for_participant(demo().parent().unwrap(), "demo.toml", tmp.path(), "N1")
                .unwrap();
        assert!(nobody.session().is_none(), "no session: the launcher");
    }

    #[test]
    fn a_refused_demographics_entry_does_not_keep_the_last_accepted_one() {
        let tmp = tempfile::tempdir().unwrap();
        let mut app = new_session(tmp.path(), "D1");
        let demo = |app: &StudyApp| match app.session().unwrap().screen() {
            Screen::Demographics(f) => f.values.clone(),
            _ => panic!("not on demographics"),
        };
        for (i, typed) in ["3", "30", "300"].iter().enumerate() {
            app.apply(
                i as f64,
                Action::DemographicsSet {
                    field: 0,
                    value: typed.to_string(),
                },
            );
        }
        assert_eq!(demo(&app), [None], "300 is out of range: nothing kept");
        assert!(app.demo_error.as_ref().is_some_and(|e| e.0 == 0));
        app.apply(4.0, Action::DemographicsSubmit);
        assert_eq!(demo(&app), [None], "still on demographics");
        app.apply(
            5.0,
            Action::DemographicsSet {
                field: 0,
                value: "30".into(),
            },
        );
        assert!(app.demo_error.is_none());
        app.apply(6.0, Action::DemographicsSubmit);
        assert!(!matches!(
            app.session().unwrap().screen(),
            Screen::Demographics(_)
        ));
    }

    #[test]
    fn the_hud_counts_trials_from_one() {
        let tmp = tempfile::tempdir().unwrap();
        let mut app = new_session(tmp.path(), "H1");
        to_trial(&mut app);
        let mut hub = InputHub::new(InputMode::Keyboard, Profile::default());
        frame(&mut app, &mut hub, 1.0, true);
        assert_eq!(app.hud.trial_label, "Practice 1 of 6");
        while app.session().unwrap().trial().unwrap().practice {
            app.apply(2.0, Action::Operator(Operator::Skip));
        }
        frame(&mut app, &mut hub, 3.0, true);
        assert_eq!(app.hud.trial_label, "Trial 1 of 12");
    }
}

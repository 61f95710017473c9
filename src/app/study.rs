//! The study manager in the window: the launcher, then a [`Session`]'s screens.
//!
//! The session is the same state machine the headless runner drives: this activity only shows
//! [`Session::screen`] and feeds it inputs, and trial physics runs through the session's own
//! `Input::Tick` (fixed steps of the block's dt), so the window logs exactly what a headless run
//! would. UI clicks are collected in `ui` and applied in the next `update`, with the window clock.

use super::activity::{Activity, Frame, SceneFrame, UiKey};
use super::clock::FixedStep;
use crate::input::mapping::{SteeringFeel, to_control};
use crate::study::robot::{RobotFactory, SyncFactory};
use crate::study::session::{Input, LauncherForm, NewSession, Operator, Response, Screen, Session};
use crate::ui::study::{self as screens, Action};
use crate::ui::{HudInfo, draw_hud};
use std::path::{Path, PathBuf};

/// The robot's planner for window sessions. The synchronous factory plans on the UI thread, so an
/// expensive planner can make frames late (see docs/gui.md); the physics catches up in steps.
fn factory() -> Box<dyn RobotFactory> {
    Box::new(SyncFactory)
}

enum Stage {
    Launcher {
        form: LauncherForm,
        id_text: String,
        start_error: Option<String>,
    },
    Session(Box<Session>),
}

pub struct StudyApp {
    stage: Stage,
    actions: Vec<Action>,
    clock: FixedStep,
    feel: SteeringFeel,
    demo_texts: Vec<String>,
    hud: HudInfo,
    input_line: String,
    legend: bool,
    quit: bool,
    /// Clock of the last update, for actions applied outside `update`.
    now: f64,
}

impl StudyApp {
    fn with_stage(stage: Stage) -> Self {
        StudyApp {
            stage,
            actions: Vec::new(),
            clock: FixedStep::new(0.05),
            feel: SteeringFeel::default(),
            demo_texts: Vec::new(),
            hud: HudInfo::default(),
            input_line: String::new(),
            legend: false,
            quit: false,
            now: 0.0,
        }
    }

    /// The launcher listing `protocol_dir`, with `default` (e.g. "demo.toml") selected.
    pub fn launcher(protocol_dir: &Path, default: &str, out_root: &Path) -> Self {
        Self::with_stage(Stage::Launcher {
            form: LauncherForm::new(protocol_dir, default, out_root),
            id_text: String::new(),
            start_error: None,
        })
    }

    /// Starts a session straight away (`run --protocol F --participant ID`).
    pub fn start(cfg: &NewSession) -> anyhow::Result<Self> {
        let session = Session::create(cfg, factory())?;
        Ok(Self::with_stage(Stage::Session(Box::new(session))))
    }

    /// Continues an unfinished session from its folder.
    pub fn resume(dir: &Path) -> anyhow::Result<Self> {
        let session = Session::resume(dir, factory())?;
        Ok(Self::with_stage(Stage::Session(Box::new(session))))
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

    /// Applies one click or chord at clock `now`. A survey's Continue is only forwarded when the
    /// button is enabled (every item answered), as the screen draws it.
    pub fn apply(&mut self, now: f64, action: Action) {
        self.now = self.now.max(now);
        let now = self.now;
        match &mut self.stage {
            Stage::Launcher {
                form,
                id_text,
                start_error,
            } => match action {
                Action::SelectProtocol(i) => {
                    form.selected = i;
                    let id = form.participant.clone();
                    form.set_participant(&id);
                }
                Action::SetParticipant(id) => form.set_participant(&id),
                Action::Close => self.quit = true,
                Action::Start => match form
                    .start()
                    .and_then(|cfg| Session::create(&cfg, factory()).map_err(|e| format!("{e:#}")))
                {
                    Ok(s) => self.stage = Stage::Session(Box::new(s)),
                    Err(e) => *start_error = Some(e),
                },
                Action::Resume => {
                    if let Some(dir) = form.resumable.clone() {
                        match Session::resume(&dir, factory()) {
                            Ok(s) => self.stage = Stage::Session(Box::new(s)),
                            Err(e) => *start_error = Some(format!("{e:#}")),
                        }
                    }
                }
                _ => {
                    let _ = id_text;
                }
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
                        Input::DemographicsSet { field, value }
                    }
                    Action::DemographicsSubmit => Input::DemographicsSubmit,
                    Action::Operator(Operator::Pause) => {
                        let paused = s.trial().is_some_and(|t| t.paused);
                        Input::Operator(if paused {
                            Operator::Unpause
                        } else {
                            Operator::Pause
                        })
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
                    let Screen::Trial(v) = s.screen() else { break };
                    let human = to_control(
                        input,
                        &v.world.scene.human_car,
                        v.state.human.speed,
                        &self.feel,
                    );
                    s.handle(f.now, Input::Tick { human });
                }
            }
            _ => {}
        }
        self.hud = match s.screen() {
            Screen::Trial(v) | Screen::Countdown { trial: v, .. } => HudInfo {
                score: if v.block.score_display { v.score } else { 0.0 },
                speed_kmh: v.state.human.speed * 3.6,
                trial_label: if v.practice {
                    format!("Practice {}", v.trial_in_block + 1)
                } else {
                    format!("Trial {} of {}", v.trial_overall + 1, v.total_trials)
                },
                countdown: match s.screen() {
                    Screen::Countdown { remaining_s, .. } => Some(remaining_s),
                    _ => None,
                },
                message: v.paused.then(|| "Paused".to_string()),
                result: None,
                footer: if f.input.uses_wheel() {
                    "wheel and pedals".into()
                } else {
                    "arrows / WASD".into()
                },
            },
            _ => HudInfo::default(),
        };
    }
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
        if let Stage::Launcher { form, .. } = &mut self.stage {
            form.input_ok = f.input.block().is_none();
            if f.pressed.contains(&UiKey::Escape) {
                self.quit = true;
            }
        }
        for a in std::mem::take(&mut self.actions) {
            self.apply(f.now, a);
        }
        if let Stage::Session(s) = &mut self.stage {
            if matches!(s.screen(), Screen::Break { .. }) {
                s.handle(f.now, Input::Time);
            }
            if matches!(s.screen(), Screen::Text { .. } | Screen::End { .. })
                && f.pressed.contains(&UiKey::Enter)
            {
                self.actions.push(if s.is_finished() {
                    Action::Close
                } else {
                    Action::Continue
                });
            }
        }
        self.tick_trial(f);
    }

    fn ui(&mut self, ctx: &egui::Context) {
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
            )),
            Stage::Session(s) => {
                let more = match s.screen() {
                    Screen::Demographics(f) => {
                        screens::draw_demographics(ctx, f, &mut self.demo_texts)
                    }
                    Screen::Text { title, text } => {
                        screens::draw_text(ctx, title, text, "Continue")
                    }
                    Screen::Countdown { .. } | Screen::Trial(_) => {
                        draw_hud(ctx, &self.hud);
                        Vec::new()
                    }
                    Screen::Survey(f) => screens::draw_survey(ctx, f),
                    Screen::Break { remaining_s } => screens::draw_break(ctx, remaining_s),
                    Screen::End { text } => screens::draw_text(ctx, "Thank you", text, "Close")
                        .into_iter()
                        .map(|_| Action::Close)
                        .collect(),
                    Screen::Quit { dir } => screens::draw_text(
                        ctx,
                        "Session saved",
                        &format!(
                            "The session was stopped and saved in {}. It can be resumed from the \
                             launcher with the same participant ID.",
                            dir.display()
                        ),
                        "Close",
                    )
                    .into_iter()
                    .map(|_| Action::Close)
                    .collect(),
                    Screen::Stopped { message } => {
                        screens::draw_text(ctx, "The session stopped", message, "Close")
                            .into_iter()
                            .map(|_| Action::Close)
                            .collect()
                    }
                };
                acts.extend(more);
                if self.legend {
                    let (i, n) = s.progress();
                    screens::draw_operator_legend(
                        ctx,
                        &format!(
                            "participant {} - step {} of {n} ({})",
                            s.ids().participant,
                            i + 1,
                            s.step_key()
                        ),
                    );
                }
            }
        }
        self.actions.extend(acts);
    }

    fn scene(&self) -> Option<SceneFrame<'_>> {
        let s = self.session()?;
        match s.screen() {
            Screen::Trial(v) | Screen::Countdown { trial: v, .. } => Some(SceneFrame {
                scene: &v.world.scene,
                human: v.state.human,
                robot: v.robot_present.then_some(v.state.robot),
            }),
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
}

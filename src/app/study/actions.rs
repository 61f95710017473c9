//! What the participant's and the operator's actions on a study screen do: each becomes an
//! input of the session (or a launcher change), applied with the window clock.

use super::*;

impl StudyApp {
    /// Applies one click or chord at clock `now`. A form's Continue is only forwarded when the
    /// button is enabled (every required question answered), as the screen draws it.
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
                    match form
                        .start()
                        .and_then(|cfg| Session::create(&cfg, f).map_err(|e| format!("{e:#}")))
                    {
                        Ok(mut s) => {
                            // The window's clock has run since the launcher opened.
                            s.align_clock(now);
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
                            Ok(mut s) => {
                                s.align_clock(now);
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
                        Screen::Survey(f) | Screen::Demographics(f)
                            if screens::survey_continue_enabled(f) =>
                        {
                            Input::SurveySubmit
                        }
                        _ => return,
                    },
                    Action::SurveySet { item, value } => {
                        // A refused entry must not leave the last accepted one standing (typing
                        // "300" after "30" would submit 30): clear the question and say why.
                        let r = s.handle(
                            now,
                            Input::SurveySet {
                                item,
                                value: value.clone(),
                            },
                        );
                        if let Response::Rejected(m) = r {
                            let clear = Input::SurveySet {
                                item,
                                value: String::new(),
                            };
                            s.handle(now, clear);
                            self.form.refused = Some((item, m));
                        } else if self.form.refused.as_ref().is_some_and(|e| e.0 == item) {
                            self.form.refused = None;
                        }
                        return;
                    }
                    Action::ConsentAgree => Input::ConsentAgree,
                    Action::ConsentDecline => Input::ConsentDecline,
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
                    Action::HighlightChoice(i) => {
                        self.choice = Some(i);
                        return;
                    }
                    Action::Choose(option) => Input::Choose { option },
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
}

//! A trial in the window: physics ticks at the block's dt with the participant's controls, the
//! pauses the window decides (focus, device, a resumed session's "Ready"), and the planner
//! thread's notes for events.log.

use super::*;

impl StudyApp {
    /// Writes what the planner threads reported since the last call to events.log, under the
    /// step it happened in.
    pub(super) fn drain_notes(&mut self, step: &str) {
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
    pub(super) fn hold_for_ready(&mut self) {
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
    pub(super) fn auto_pause(&mut self) {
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
    pub(super) fn device_events(&self, f: &mut Frame<'_>) {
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

    pub(super) fn tick_trial(&mut self, f: &mut Frame<'_>) {
        let Stage::Session(s) = &mut self.stage else {
            return;
        };
        match s.screen() {
            Screen::Countdown { .. } => {
                s.handle(f.now, Input::Time);
                self.clock.reset();
            }
            // Frozen for a choice: the trial goes on from the next frame after it.
            Screen::Choice { .. } => self.clock.reset(),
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
                    // A contact of one tick inside this frame's steps still shows its banner.
                    if s.trial()
                        .and_then(|t| t.ticks().last())
                        .is_some_and(|t| t.contact)
                    {
                        self.contact_seen = Some(f.now);
                    }
                    self.drain_notes(&key);
                }
            }
            _ => {}
        }
        let Stage::Session(s) = &self.stage else {
            return;
        };
        self.hud = match s.screen() {
            Screen::Trial(v)
            | Screen::Countdown { trial: v, .. }
            | Screen::Choice { trial: v, .. } => HudInfo {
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
                footer: if v.block.choose.is_some() {
                    "watch: the car drives itself".into()
                } else if f.input.uses_wheel() {
                    "wheel and pedals".into()
                } else {
                    "arrows / WASD".into()
                },
                collision: v.state.in_contact
                    || self
                        .contact_seen
                        .is_some_and(|t| f.now - t < super::COLLISION_BANNER_S),
                off_road: s
                    .trial()
                    .and_then(|t| t.ticks().last())
                    .is_some_and(|t| t.tick > 0 && !t.human_on_road),
                notice: (!v.practice
                    && v.trial_overall == 1
                    && !s.study().practice.is_empty()
                    && matches!(s.screen(), Screen::Countdown { .. }))
                .then(|| "Practice is over: the study begins".to_string()),
            },
            _ => HudInfo::default(),
        };
    }
}

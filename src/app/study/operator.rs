//! What the operator's window shows of a session, and its buttons.
//!
//! The belief history comes from beliefs.csv (the belief the session logged at the end of each
//! earlier trial of the block), read again only when a new trial starts: the window shows what
//! the data holds, and it holds across a resume.

use super::*;
use crate::planners::Hypothesis;
use crate::study::log::{self, BeliefRow};
use crate::ui::operator::{OperatorView, PlannerStatus};

/// Seconds the operator window's Resume waits for the participant's window to get the focus
/// back before it gives up (the operator presses it again).
pub(super) const RESUME_WAIT_S: f64 = 2.0;

/// The belief history of one trial: (its step key, (trial in block, belief) of earlier trials).
pub(super) type BeliefHistory = (String, Vec<(usize, Vec<Hypothesis>)>);

impl StudyApp {
    /// A button of the operator's window. A click there takes the keyboard focus from the
    /// participant's window for a moment, and the trial pauses for that as for any focus loss;
    /// so Pause makes such a pause the operator's (which a refocus does not lift), and Resume
    /// waits until the participant's window has the focus back. The rest act as the chords.
    pub(super) fn operator_button(&mut self, op: Operator) {
        let paused = self
            .session()
            .and_then(|s| s.trial())
            .is_some_and(|t| t.paused);
        match op {
            Operator::Pause if paused => {
                self.pause.active = None;
                let key = self.session().map(|s| s.step_key()).unwrap_or_default();
                self.event("operator_pause", &key);
            }
            Operator::Unpause => {
                if paused {
                    self.resume_asked = Some(self.now);
                }
            }
            op => {
                self.actions_for = self.screen;
                self.actions.push(Action::Operator(op));
            }
        }
    }

    /// A Resume waiting for the focus: the chord's resume once the participant can drive.
    pub(super) fn operator_resume(&mut self, now: f64) {
        let Some(asked) = self.resume_asked else {
            return;
        };
        if AutoPause::operator_may_resume(self.cause.as_ref()) {
            self.resume_asked = None;
            self.actions_for = self.screen;
            // On the Ready card after a resume, Resume is the operator's Ready: it starts the
            // trial's countdown (an unpause alone would be paused again to wait for Ready).
            self.actions.push(if self.await_ready {
                Action::Ready
            } else {
                Action::Operator(Operator::Pause)
            });
        } else if now - asked > RESUME_WAIT_S {
            self.resume_asked = None;
            tracing::info!("Resume gave up: the participant's window has not got the focus back");
        }
    }

    /// The operator window's view of this frame.
    pub(super) fn operator_state(&mut self) -> Option<OperatorView> {
        let Stage::Session(s) = &self.stage else {
            return Some(OperatorView {
                study: "No session yet".into(),
                step: "The launcher is open on the participant's screen".into(),
                ..Default::default()
            });
        };
        let screen = s.screen();
        let mut view = OperatorView {
            study: s.study().title.clone(),
            participant: s.ids().participant.clone(),
            session_dir: s.dir().display().to_string(),
            step: operator_step(&screen),
            elapsed_s: s.now(),
            remaining_s: s.expected_remaining_s(),
            overruns_session: self.overruns,
            finished: s.is_finished(),
            ..Default::default()
        };
        if let Screen::Trial(v)
        | Screen::Countdown { trial: v, .. }
        | Screen::Choice { trial: v, .. } = screen
        {
            view.in_trial = true;
            view.paused = v.paused;
            let history = belief_history(&mut self.beliefs, s, &v);
            if let (Some(run), Some(planner)) = (s.trial(), &v.block.planner)
                && v.robot_present
            {
                let robot = run.robot();
                view.planner = Some(PlannerStatus {
                    name: planner.name.clone(),
                    stats: robot.stats(),
                    // Before the first tick (a countdown) nothing has driven the robot yet.
                    on_fallback: run.ticks().len() > 1
                        && robot.last_source() == crate::trial::Source::SafeDefault,
                    belief: robot.belief(),
                    keeps_belief: robot.carries_belief(),
                    history,
                });
            }
        }
        Some(view)
    }
}

/// The beliefs logged at the end of the block's earlier trials, read once per trial (`cache`).
fn belief_history(
    cache: &mut Option<BeliefHistory>,
    s: &Session,
    v: &crate::study::session::TrialView<'_>,
) -> Vec<(usize, Vec<Hypothesis>)> {
    let key = format!("{} {}", s.dir().display(), s.step_key());
    if cache.as_ref().is_none_or(|(k, _)| *k != key) {
        let rows = log::read_beliefs(s.dir())
            .ok()
            .flatten()
            .unwrap_or_default();
        let earlier = if v.practice {
            Vec::new()
        } else {
            block_beliefs(
                &rows,
                v.trial_overall + 1 - v.trial_in_block,
                v.trial_overall,
            )
        };
        *cache = Some((key, earlier));
    }
    cache.as_ref().map(|b| b.1.clone()).unwrap_or_default()
}

/// "Trial 9 of 24, block unified_intersection (unified / intersection)" for a trial; the
/// participant's screen otherwise.
fn operator_step(screen: &Screen<'_>) -> String {
    match screen {
        Screen::Trial(v) | Screen::Countdown { trial: v, .. } | Screen::Choice { trial: v, .. } => {
            let robot = v.block.planner.as_ref().map_or("no robot", |p| &p.name);
            let paused = match screen {
                _ if v.paused => " - paused",
                Screen::Choice { .. } => " - waiting for the choice",
                _ => "",
            };
            let condition = if v.practice {
                "practice"
            } else {
                &v.block.condition
            };
            let criterion = criterion_line(v).map_or(String::new(), |l| format!("\n{l}"));
            format!(
                "{}, block {} ({condition}: {robot} / {}){paused}{criterion}",
                trial_label(v),
                v.block.name,
                v.block.scene.name()
            )
        }
        other => format!("On screen: {}", screen_name(other)),
    }
}

/// A practice drive of a block with a criterion: the criterion, the run so far and the limits
/// (the operator's window and the in-window legend both show it).
pub(super) fn criterion_line(v: &TrialView<'_>) -> Option<String> {
    let (c, run) = (v.block.criterion.as_ref()?, v.practice_run?);
    Some(format!(
        "Practice until {} ({run} so far; at most {} drives{})",
        c.rule(),
        v.trials_in_block,
        c.max_minutes
            .map_or(String::new(), |m| format!(" or {m} minutes"))
    ))
}

/// For each trial `first..last` (overall numbers), the belief of its last logged attempt, as
/// (trial in block, belief).
fn block_beliefs(rows: &[BeliefRow], first: usize, last: usize) -> Vec<(usize, Vec<Hypothesis>)> {
    (first..last)
        .filter_map(|trial| {
            let attempt = rows
                .iter()
                .filter(|r| r.trial_overall == trial)
                .map(|r| r.attempt)
                .max()?;
            let belief = rows
                .iter()
                .filter(|r| r.trial_overall == trial && r.attempt == attempt)
                .map(|r| Hypothesis {
                    name: format!("{}={}", r.variable, r.value),
                    probability: r.probability,
                })
                .collect();
            Some((trial + 1 - first, belief))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::activity::Frame;
    use crate::input::Profile;
    use crate::input::hub::{InputHub, InputMode};

    /// A demo session skipped (operator Skip) to its first Unified trial.
    fn at_a_unified_trial(out: &Path) -> StudyApp {
        let demo = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("study_protocols/demo.toml");
        let mut app = StudyApp::start(&NewSession {
            out_root: out.to_path_buf(),
            protocol_path: demo,
            participant: "W1".into(),
            ..Default::default()
        })
        .unwrap();
        for k in 0..200 {
            let s = app.session().unwrap();
            let unified = s.trial().is_some_and(|t| {
                t.block
                    .planner
                    .as_ref()
                    .is_some_and(|p| p.name == "unified")
            });
            if unified {
                return app;
            }
            app.apply(k as f64 * 0.01, Action::Operator(Operator::Skip));
        }
        panic!("no Unified trial in the demo");
    }

    /// Frames of 50 ms from `t0` to `t1`, focused, giving the planner thread time to answer.
    fn frames(app: &mut StudyApp, hub: &mut InputHub, t0: f64, t1: f64) {
        frames_with(app, hub, t0, t1, true);
    }

    fn frames_with(app: &mut StudyApp, hub: &mut InputHub, t0: f64, t1: f64, focused: bool) {
        let mut t = t0;
        while t < t1 {
            hub.update(t, 0.05);
            app.update(&mut Frame {
                now: t,
                dt: 0.05,
                input: hub,
                focused,
                never_focused: false,
                pressed: &[],
            });
            std::thread::sleep(std::time::Duration::from_millis(5));
            t += 0.05;
        }
    }

    #[test]
    fn the_operator_window_shows_the_live_belief_and_its_buttons_act_as_the_chords() {
        let tmp = tempfile::tempdir().unwrap();
        let mut app = at_a_unified_trial(tmp.path());
        let mut hub = InputHub::new(InputMode::Keyboard, Profile::default());
        // Past the 3 s countdown and 2 s into the trial.
        frames(&mut app, &mut hub, 2.0, 7.0);
        // On a loaded machine the planner thread's first plan (the interaction-level search) can
        // take longer than those frames' sleeps: give it up to 5 s of wall time, 1 s of trial.
        let mut t = 7.0;
        let planned = |app: &mut StudyApp| {
            app.operator_view()
                .and_then(|v| v.planner)
                .is_some_and(|p| p.stats.plans > 0)
        };
        while !planned(&mut app) && t < 8.0 {
            std::thread::sleep(std::time::Duration::from_millis(250));
            frames(&mut app, &mut hub, t, t + 0.05);
            t += 0.05;
        }
        let v = app.operator_view().unwrap();
        assert!(v.in_trial && !v.paused, "{v:?}");
        assert!(v.step.starts_with("Trial "), "{}", v.step);
        assert!(v.step.contains("unified"), "{}", v.step);
        assert!(v.remaining_s > 0.0 && v.elapsed_s > 0.0, "{v:?}");
        let p = v.planner.expect("the robot's planner");
        assert_eq!(p.name, "unified");
        assert!(p.stats.plans > 0, "{:?}", p.stats);
        for variable in ["z", "phi"] {
            let total: f64 = of(&p.belief, variable).iter().sum();
            assert!((total - 1.0).abs() < 1e-6, "{variable}: {total}");
        }
        // Pause, then the same button resumes; Redo starts attempt 2.
        app.operator(Operator::Pause);
        frames(&mut app, &mut hub, t, t + 0.1);
        assert!(app.operator_view().unwrap().paused);
        app.operator(Operator::Unpause);
        frames(&mut app, &mut hub, t + 0.1, t + 0.2);
        assert!(!app.operator_view().unwrap().paused);
        app.operator(Operator::AbortRedo);
        frames(&mut app, &mut hub, t + 0.2, t + 0.3);
        assert_eq!(app.session().unwrap().trial().unwrap().attempt, 2);
    }

    /// A click on the operator's window takes the focus for a moment: the trial pauses as for
    /// any focus loss; Pause then keeps it paused after the refocus, and Resume waits for it.
    #[test]
    fn the_operator_buttons_work_though_a_click_takes_the_focus() {
        let tmp = tempfile::tempdir().unwrap();
        let mut app = at_a_unified_trial(tmp.path());
        let mut hub = InputHub::new(InputMode::Keyboard, Profile::default());
        frames(&mut app, &mut hub, 2.0, 6.0);
        let paused = |app: &mut StudyApp| app.operator_view().unwrap().paused;
        assert!(!paused(&mut app));
        frames_with(&mut app, &mut hub, 6.0, 6.1, false);
        assert!(paused(&mut app), "the click's focus loss pauses");
        app.operator(Operator::Pause);
        frames(&mut app, &mut hub, 6.1, 10.0);
        assert!(
            paused(&mut app),
            "a refocus does not lift the operator's pause"
        );
        // Resume pressed while the focus is still away: it waits, then acts on the refocus.
        app.operator(Operator::Unpause);
        frames_with(&mut app, &mut hub, 10.0, 10.5, false);
        assert!(paused(&mut app));
        frames(&mut app, &mut hub, 10.5, 10.6);
        assert!(!paused(&mut app), "Resume acted once the focus came back");
    }

    fn of(belief: &[Hypothesis], variable: &str) -> Vec<f64> {
        belief
            .iter()
            .filter(|h| h.name.split_once('=').is_some_and(|(v, _)| v == variable))
            .map(|h| h.probability)
            .collect()
    }

    fn row(trial: usize, attempt: u32, value: &str, p: f64) -> BeliefRow {
        BeliefRow {
            trial_overall: trial,
            attempt,
            variable: "phi".into(),
            value: value.into(),
            probability: p,
            ..Default::default()
        }
    }

    #[test]
    fn a_block_history_takes_each_trials_last_attempt_and_only_the_blocks_trials() {
        let rows = [
            row(3, 1, "a", 0.5),
            row(4, 1, "a", 0.6),
            row(4, 2, "a", 0.9),
            row(5, 1, "a", 0.7),
            row(7, 1, "a", 0.1),
        ];
        // The block's trials are 4, 5 and 6; trial 6 is on now.
        let h = block_beliefs(&rows, 4, 6);
        assert_eq!(h.len(), 2);
        assert_eq!(h[0].0, 1);
        assert_eq!(h[0].1[0].name, "phi=a");
        assert_eq!(h[0].1[0].probability, 0.9, "the redo's belief");
        assert_eq!((h[1].0, h[1].1[0].probability), (2, 0.7));
    }
}

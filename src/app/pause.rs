//! The safe pause of study trials: a trial must not run while the participant cannot drive (the
//! window lost focus, so the keys no longer arrive; the wheel was unplugged, or its pedals have
//! not reported). [`AutoPause`] decides when to pause and when to resume; the study app carries
//! the decisions out through the session's operator pause (so the world stops exactly as for the
//! operator's Ctrl+Shift+P) and writes them to events.log.
//!
//! An automatic pause ends by itself when its cause clears (refocus; the wheel back with every
//! pedal reported), followed by the session's countdown. An operator pause only ends with the
//! operator's chord, and not while a cause remains.

use crate::ui::study::PauseView;

/// Why driving cannot go on.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Cause {
    FocusLost,
    /// The window has never had the keyboard focus (e.g. it opened behind another window).
    NoFocusYet,
    /// The input device's problem, as the participant is told (e.g. "The wheel was
    /// disconnected. Plug it back in to continue.").
    Device(String),
}

impl Cause {
    /// The cause this frame: focus first (without it no input arrives at all), then the device.
    pub fn of(focused: bool, never_focused: bool, device: Option<String>) -> Option<Cause> {
        if !focused {
            Some(Cause::FocusLost)
        } else if never_focused {
            Some(Cause::NoFocusYet)
        } else {
            device.map(Cause::Device)
        }
    }

    /// One line for events.log.
    pub fn log_text(&self) -> String {
        match self {
            Cause::FocusLost => "the window lost focus".into(),
            Cause::NoFocusYet => "the window has not had the keyboard focus yet".into(),
            Cause::Device(m) => m.clone(),
        }
    }
}

/// What the app must do this frame.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Decision {
    Nothing,
    /// Pause the running trial (or its countdown) for this cause.
    Pause(Cause),
    /// The cause of an automatic pause changed (e.g. refocused, but the wheel is still out).
    Changed(Cause),
    /// The cause cleared: unpause (the session counts down before the world steps again).
    Resume,
}

#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct AutoPause {
    /// The cause of the automatic pause in force, if any.
    pub active: Option<Cause>,
}

impl AutoPause {
    /// Decides for one frame. `trial`: a trial (or its countdown) is on screen; `paused`: the
    /// session says it is paused; `cause`: what stops driving now.
    pub fn decide(&mut self, trial: bool, paused: bool, cause: Option<Cause>) -> Decision {
        if !trial {
            self.active = None;
            return Decision::Nothing;
        }
        match (cause, paused, self.active.clone()) {
            (Some(c), false, _) => {
                self.active = Some(c.clone());
                Decision::Pause(c)
            }
            (Some(c), true, Some(a)) if a != c => {
                self.active = Some(c.clone());
                Decision::Changed(c)
            }
            (None, true, Some(_)) => {
                self.active = None;
                Decision::Resume
            }
            // Running without a cause, or an operator pause: nothing to do.
            (None, false, Some(_)) => {
                // The trial was unpaused by someone else (e.g. redone): forget the old pause.
                self.active = None;
                Decision::Nothing
            }
            _ => Decision::Nothing,
        }
    }

    /// Whether the operator's chord may unpause now: not while something stops driving.
    pub fn operator_may_resume(cause: Option<&Cause>) -> bool {
        cause.is_none()
    }

    /// What the participant sees while paused (`countdown_s`: the countdown after resuming).
    pub fn view(&self, cause: Option<&Cause>, countdown_s: f64) -> PauseView {
        let after = format!("The trial goes on after a {countdown_s:.0}-second countdown.");
        match (&self.active, cause) {
            (Some(Cause::FocusLost), _) => PauseView {
                reason: "The window lost focus.".into(),
                how: format!("Click on this window to continue. {after}"),
            },
            (Some(Cause::NoFocusYet), _) => PauseView {
                reason: "This window does not have the keyboard focus yet.".into(),
                how: format!("Click on this window to start. {after}"),
            },
            (Some(Cause::Device(m)), _) => PauseView {
                reason: m.clone(),
                how: format!("Once the wheel and pedals work again: {after}"),
            },
            (None, Some(c)) => PauseView {
                reason: "The experimenter paused the trial. Please wait.".into(),
                how: format!(
                    "It can continue once this is solved: {}",
                    match c {
                        Cause::FocusLost | Cause::NoFocusYet => {
                            "the window has no focus".to_string()
                        }
                        Cause::Device(m) => m.clone(),
                    }
                ),
            },
            (None, None) => PauseView {
                reason: "The experimenter paused the trial. Please wait.".into(),
                how: format!("The experimenter will continue it. {after}"),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pauses_on_a_cause_and_resumes_when_it_clears() {
        let mut a = AutoPause::default();
        assert_eq!(a.decide(true, false, None), Decision::Nothing);
        assert_eq!(
            a.decide(true, false, Some(Cause::FocusLost)),
            Decision::Pause(Cause::FocusLost)
        );
        assert_eq!(
            a.decide(true, true, Some(Cause::FocusLost)),
            Decision::Nothing
        );
        let wheel = Cause::Device("unplugged".into());
        assert_eq!(
            a.decide(true, true, Some(wheel.clone())),
            Decision::Changed(wheel)
        );
        assert_eq!(a.decide(true, true, None), Decision::Resume);
        assert_eq!(a.active, None);
    }

    #[test]
    fn an_operator_pause_is_not_lifted_automatically() {
        let mut a = AutoPause::default();
        // The operator paused (paused, no automatic pause active) and focus comes and goes.
        assert_eq!(a.decide(true, true, None), Decision::Nothing);
        assert_eq!(
            a.decide(true, true, Some(Cause::FocusLost)),
            Decision::Nothing
        );
        assert_eq!(a.decide(true, true, None), Decision::Nothing);
        assert!(!AutoPause::operator_may_resume(Some(&Cause::FocusLost)));
        assert!(AutoPause::operator_may_resume(None));
    }

    #[test]
    fn leaving_the_trial_forgets_the_pause() {
        let mut a = AutoPause::default();
        a.decide(true, false, Some(Cause::FocusLost));
        assert_eq!(
            a.decide(false, false, Some(Cause::FocusLost)),
            Decision::Nothing
        );
        assert_eq!(a.active, None);
    }
}

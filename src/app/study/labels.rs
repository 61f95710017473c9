//! What the window calls a screen and a trial, for the participant's HUD and the operator.

use super::*;

pub(super) fn screen_kind(s: &Screen<'_>) -> u8 {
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
        Screen::Consent(_) => 10,
        Screen::Declined { .. } => 11,
        Screen::ScreenedOut { .. } => 12,
        Screen::Choice { .. } => 13,
    }
}

/// Planner overruns and failures events.log holds, so that the operator's count goes on across
/// resumes.
pub(super) fn overruns_logged(dir: &Path) -> u32 {
    crate::study::log::read_events(dir)
        .unwrap_or_default()
        .iter()
        .filter(|e| matches!(e.kind.as_str(), "planner_overrun" | "planner_failed"))
        .count() as u32
}

/// "Practice 2 of 6" or "Trial 7 of 12", as the participant's HUD, the Ready card and the
/// operator panel name a trial (both indices are 1-based).
pub(super) fn trial_label(v: &TrialView<'_>) -> String {
    if v.practice {
        format!("Practice {} of {}", v.trial_in_block, v.trials_in_block)
    } else {
        format!("Trial {} of {}", v.trial_overall, v.total_trials)
    }
}

/// The screen as the operator reads it ("Trial 9 of 12"), not the session's step id.
pub(super) fn screen_name(screen: &Screen<'_>) -> String {
    match screen {
        Screen::Consent(_) => "consent screen".into(),
        Screen::Declined { .. } => "consent declined; the session is over".into(),
        Screen::ScreenedOut { .. } => "screened out; the session is over".into(),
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
        Screen::Choice { trial: v, .. } => format!(
            "{} ({}): waiting for the participant's choice",
            trial_label(v),
            v.block.scene.name()
        ),
        Screen::Survey(f) if f.spec.name == crate::study::protocol::SCREENING => {
            format!("screening questions \"{}\"", f.spec.title)
        }
        Screen::Survey(f) => format!("survey \"{}\"", f.spec.title),
        Screen::Break { .. } => "break".into(),
        Screen::End { .. } => "end of the study".into(),
        Screen::Quit { .. } => "saved and stopped".into(),
        Screen::Stopped { .. } => "stopped by an error".into(),
    }
}

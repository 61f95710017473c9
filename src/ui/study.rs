//! The study manager's screens in egui: launcher, demographics, text, surveys, breaks, end, and
//! the operator legend. Each draw function only reads the session's data and returns the
//! [`Action`]s the participant or operator took; the app applies them to the session, so every
//! rule (e.g. "no unanswered survey item") stays in `study` and holds in every front end.
//!
//! Every screen works from the keyboard alone (docs/gui.md): Tab and Space move between and press
//! widgets (egui's own focus), Enter is each screen's main button, digits answer Likert items.
//! Keys come in as [`Keys`], read once per frame, so a screen never acts twice on one press.

use crate::study::launcher::LauncherForm;
use crate::study::session::Operator;
use crate::study::survey::SurveyForm;
use egui::{Color32, RichText};

/// The operator overlay's legend: (action, suggested key chord, what it does).
pub const OPERATOR_KEYS: &[(Operator, &str, &str)] = &[
    (
        Operator::Pause,
        "Ctrl+Shift+P",
        "pause the trial (the world stops)",
    ),
    (
        Operator::Unpause,
        "Ctrl+Shift+P",
        "continue after a countdown",
    ),
    (
        Operator::AbortRedo,
        "Ctrl+Shift+R",
        "abort the trial (logged as aborted) and run it again",
    ),
    (
        Operator::Skip,
        "Ctrl+Shift+S",
        "skip this screen or trial, one at a time (a practice block's drives too, each press one; a trial is logged as aborted)",
    ),
    (
        Operator::Quit,
        "Ctrl+Shift+Q",
        "save and quit; the session can be resumed",
    ),
];

/// What a click or key chord on a study screen asks for.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    SelectProtocol(usize),
    SetParticipant(String),
    Start,
    Resume,
    Continue,
    SurveySelect {
        item: usize,
        value: u8,
    },
    /// Any question's answer as logged (an option, options joined by `|`, text, a number).
    SurveySet {
        item: usize,
        value: String,
    },
    /// Continue on a survey or the demographics form.
    SurveySubmit,
    ConsentAgree,
    ConsentDecline,
    /// The operator confirms a new session for a participant who has completed the study.
    ConfirmRepeat,
    /// The operator has the participant ready: a resumed trial counts down.
    Ready,
    /// A watch-and-choose trial's option (0-based) was chosen.
    Choose(usize),
    /// The highlighted option of a watch-and-choose question moved (not yet chosen).
    HighlightChoice(usize),
    Operator(Operator),
    /// Close the window (launcher, end and quit screens only).
    Close,
}

#[cfg(test)]
mod tests {
    #[test]
    fn reflow_joins_soft_wraps_and_keeps_paragraphs() {
        assert_eq!(
            super::reflow("Drive the car. Your score\nrises.\n\nSecond  paragraph.\n"),
            "Drive the car. Your score rises.\n\nSecond paragraph."
        );
    }
}

pub(super) const ERROR: Color32 = Color32::from_rgb(230, 80, 60);
/// Key hints: small print (16 px), light enough to read on the dark panels.
pub(super) const HINT: Color32 = Color32::from_gray(205);
/// A chosen Likert answer: filled, bright, outlined, so that it cannot be missed.
pub(super) const CHOSEN: Color32 = Color32::from_rgb(40, 120, 230);

/// The keys a study screen reacts to this frame, besides Tab and Space (egui's focus handles
/// those). Presses with Ctrl or Alt are left to the operator chords.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Keys {
    /// Enter was pressed (not a key repeat, so holding Enter cannot run through screens).
    pub enter: bool,
    pub up: bool,
    pub down: bool,
    pub left: bool,
    pub right: bool,
    /// Tab without Shift / with Shift.
    pub tab: bool,
    pub back_tab: bool,
    pub page_up: bool,
    pub page_down: bool,
    /// A digit key 1..=9.
    pub digit: Option<u8>,
    /// Space (not a key repeat: holding it must not tick and untick an option).
    pub space: bool,
}

impl Keys {
    /// This frame's keys (after `app::key_gate`, which drops what a new screen must not see).
    pub fn read(ctx: &egui::Context) -> Keys {
        ctx.input(|i| {
            let mut k = Keys::default();
            for e in &i.events {
                let egui::Event::Key {
                    key,
                    pressed: true,
                    repeat,
                    modifiers,
                    ..
                } = e
                else {
                    continue;
                };
                if modifiers.ctrl || modifiers.alt || modifiers.command {
                    continue;
                }
                use egui::Key as K;
                match key {
                    K::Enter if !repeat => k.enter = true,
                    K::ArrowUp => k.up = true,
                    K::ArrowDown => k.down = true,
                    K::ArrowLeft => k.left = true,
                    K::ArrowRight => k.right = true,
                    K::Tab if modifiers.shift => k.back_tab = true,
                    K::Tab => k.tab = true,
                    K::PageUp => k.page_up = true,
                    K::PageDown => k.page_down = true,
                    K::Space if !repeat => k.space = true,
                    _ => {
                        if let Some(d) = digit(*key) {
                            k.digit = Some(d);
                        }
                    }
                }
            }
            k
        })
    }
}

fn digit(key: egui::Key) -> Option<u8> {
    use egui::Key as K;
    let d = [
        K::Num1,
        K::Num2,
        K::Num3,
        K::Num4,
        K::Num5,
        K::Num6,
        K::Num7,
        K::Num8,
        K::Num9,
    ];
    d.iter().position(|&k| k == key).map(|i| i as u8 + 1)
}

/// Drops egui's keyboard focus (on a new screen, so that a button focused on the previous one
/// cannot take the next Enter).
pub fn clear_focus(ctx: &egui::Context) {
    ctx.memory_mut(|m| {
        if let Some(id) = m.focused() {
            m.surrender_focus(id);
        }
    });
}

/// Whether a widget already took the screen's main action this frame (a focused button pressed
/// with Enter), so that the same Enter does not take it again.
fn navigated(out: &[Action]) -> bool {
    out.iter().any(|a| {
        matches!(
            a,
            Action::Start
                | Action::Resume
                | Action::Continue
                | Action::SurveySubmit
                | Action::ConsentAgree
                | Action::ConsentDecline
                | Action::Close
        )
    })
}

pub(super) fn hint(ui: &mut egui::Ui, text: &str) {
    ui.label(RichText::new(text).small().color(HINT));
}

pub(super) fn card(ctx: &egui::Context, title: &str, body: impl FnOnce(&mut egui::Ui)) {
    egui::Window::new(title)
        .collapsible(false)
        .resizable(false)
        .anchor(egui::Align2::CENTER_CENTER, [0.0, 0.0])
        .default_width(640.0)
        .show(ctx, body);
}

/// The launcher: protocol picker, participant ID, input check, resume offer.
pub fn draw_launcher(
    ctx: &egui::Context,
    form: &LauncherForm,
    id_text: &mut String,
    input_line: &str,
    start_error: Option<&str>,
    keys: Keys,
) -> Vec<Action> {
    let mut out = Vec::new();
    let n = form.protocols.len();
    if n > 1 && (keys.page_up || keys.page_down) {
        let step = if keys.page_up { n - 1 } else { 1 };
        out.push(Action::SelectProtocol((form.selected + step) % n));
    }
    card(ctx, "influence-sim: start a session", |ui| {
        ui.label("Protocol");
        let name = |i: usize| {
            form.protocols
                .get(i)
                .and_then(|p| p.file_name())
                .map_or_else(
                    || "(none found)".to_string(),
                    |n| n.to_string_lossy().into(),
                )
        };
        egui::ComboBox::from_id_salt("protocol")
            .selected_text(name(form.selected))
            .width(300.0)
            .show_ui(ui, |ui| {
                for i in 0..form.protocols.len() {
                    if ui.selectable_label(i == form.selected, name(i)).clicked() {
                        out.push(Action::SelectProtocol(i));
                    }
                }
            });
        match &form.about {
            Some(Ok((title, e))) => {
                ui.label(RichText::new(title).size(20.0).strong());
                ui.label(format!(
                    "{} trials (and {} practice drives); about {:.0} minutes, {:.0} of them \
                     driving",
                    e.recorded_trials,
                    e.practice_trials,
                    (e.total_s / 60.0).ceil(),
                    (e.driving_s / 60.0).ceil()
                ));
            }
            Some(Err(e)) => {
                ui.colored_label(ERROR, format!("This protocol cannot be used: {e}"));
            }
            None => {}
        }
        let data = std::path::absolute(&form.out_root).unwrap_or_else(|_| form.out_root.clone());
        ui.label(format!("Data are saved in {}", data.display()));
        if form.protocols.is_empty() {
            ui.label(format!(
                "No protocols (.toml) in {}: start influence-sim from its project folder, or \
                 use `influence-sim run --protocol FILE --participant ID`.",
                form.protocol_dir.display()
            ));
        }
        ui.add_space(8.0);
        ui.label("Participant ID");
        let r = ui.add(egui::TextEdit::singleline(id_text).hint_text("e.g. P01"));
        // The ID is what the operator types first: it has the focus whenever nothing else does.
        if ui.memory(|m| m.focused().is_none()) {
            r.request_focus();
        }
        if r.changed() {
            out.push(Action::SetParticipant(id_text.clone()));
        }
        if !form.participant.is_empty()
            && let Some(e) = &form.error
        {
            ui.colored_label(ERROR, e);
        }
        ui.add_space(8.0);
        let input_colour = if form.input_ok {
            Color32::LIGHT_GREEN
        } else {
            ERROR
        };
        ui.colored_label(input_colour, input_line);
        ui.add_space(8.0);
        if let Some(dir) = &form.resumable {
            ui.label(format!(
                "This participant has an unfinished session: {}",
                dir.display()
            ));
            ui.horizontal(|ui| {
                if ui.button("Resume it").clicked() {
                    out.push(Action::Resume);
                }
                if ui.button("Start a new session").clicked() {
                    out.push(Action::Start);
                }
            });
            if !navigated(&out) && keys.enter {
                out.push(Action::Resume);
            }
            hint(
                ui,
                "Enter resumes it; Tab to \"Start a new session\" and Space starts anew.",
            );
        } else if let Some(done) = form.completed.as_ref().filter(|_| !form.repeat_confirmed) {
            ui.colored_label(
                ERROR,
                RichText::new(format!(
                    "Participant {} {} this study ({}).",
                    form.participant,
                    crate::study::resume::ended_as(done),
                    done.display()
                ))
                .size(16.0),
            );
            // Enter does not start it: a second session must be asked for on purpose.
            if ui
                .button(format!("Start a second session for {}", form.participant))
                .clicked()
            {
                out.push(Action::ConfirmRepeat);
                out.push(Action::Start);
            }
            hint(
                ui,
                "Check the ID. To run this participant again, Tab to the button and press Space.",
            );
        } else {
            let ready = form.error.is_none() && !form.participant.is_empty() && form.input_ok;
            if ui.add_enabled(ready, egui::Button::new("Start")).clicked()
                || (ready && !navigated(&out) && keys.enter)
            {
                out.push(Action::Start);
            }
        }
        if let Some(e) = start_error {
            ui.colored_label(ERROR, e);
        }
        ui.add_space(4.0);
        hint(
            ui,
            "Type the ID, Enter starts. PageUp/PageDown choose the protocol. Esc closes.",
        );
    });
    out
}

/// Instructions and other text screens.
pub fn draw_text(
    ctx: &egui::Context,
    title: &str,
    text: &str,
    button: &str,
    keys: Keys,
) -> Vec<Action> {
    let mut out = Vec::new();
    card(ctx, title, |ui| {
        ui.label(RichText::new(reflow(text)).size(18.0));
        ui.add_space(8.0);
        if ui.button(button).clicked() || keys.enter {
            out.push(Action::Continue);
        }
        hint(ui, &format!("Press Enter for \"{button}\"."));
    });
    out
}

/// Protocol texts are wrapped by hand in the TOML file: a single line break is a soft wrap
/// (the window wraps to its own width), an empty line starts a new paragraph.
pub fn reflow(text: &str) -> String {
    text.trim()
        .split("\n\n")
        .map(|p| p.split_whitespace().collect::<Vec<_>>().join(" "))
        .collect::<Vec<_>>()
        .join("\n\n")
}

/// Whether the survey's Continue button is enabled: every item answered.
pub fn survey_continue_enabled(form: &SurveyForm) -> bool {
    form.can_continue()
}

/// One answer of a Likert item: a numbered box, filled and outlined once chosen.
pub(super) fn likert_button(ui: &mut egui::Ui, value: u8, chosen: bool) -> egui::Response {
    let text = RichText::new(value.to_string()).size(20.0).strong();
    let b = if chosen {
        egui::Button::new(text.color(Color32::WHITE))
            .fill(CHOSEN)
            .stroke(egui::Stroke::new(3.0, Color32::WHITE))
    } else {
        egui::Button::new(text.color(Color32::from_gray(225)))
            .fill(Color32::from_gray(55))
            .stroke(egui::Stroke::new(1.0, Color32::from_gray(120)))
    };
    ui.add(b.min_size(egui::vec2(44.0, 40.0)))
}

/// A break between conditions: the Continue button appears when it is over.
pub fn draw_break(ctx: &egui::Context, remaining_s: f64, keys: Keys) -> Vec<Action> {
    let mut out = Vec::new();
    card(ctx, "Break", |ui| {
        if remaining_s > 0.0 {
            ui.label(
                RichText::new(format!("Take a break: {:.0} s", remaining_s.ceil())).size(22.0),
            );
        } else {
            ui.label(RichText::new("The break is over.").size(22.0));
            ui.add_space(6.0);
            if ui.button("Continue").clicked() || keys.enter {
                out.push(Action::Continue);
            }
            hint(ui, "Press Enter to continue.");
        }
    });
    out
}

/// Why a trial is paused, as the participant is told.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PauseView {
    pub reason: String,
    /// What brings the trial back.
    pub how: String,
}

/// The scene dimmed behind a card without a title bar (the paused and Ready screens), near the
/// top: the follow cameras keep the participant's car in the middle and lower part, which the
/// card must not cover.
fn dimmed_card(ctx: &egui::Context, name: &str, body: impl FnOnce(&mut egui::Ui)) {
    let dim = egui::LayerId::new(egui::Order::Background, egui::Id::unique(name));
    ctx.layer_painter(dim)
        .rect_filled(ctx.content_rect(), 0.0, Color32::from_black_alpha(150));
    egui::Window::new(name)
        .title_bar(false)
        .collapsible(false)
        .resizable(false)
        .anchor(egui::Align2::CENTER_TOP, [0.0, 90.0])
        .default_width(640.0)
        .show(ctx, body);
}

/// The paused screen: the scene dimmed behind a card that says why and what continues it.
pub fn draw_paused(ctx: &egui::Context, view: &PauseView) {
    dimmed_card(ctx, "Paused", |ui| {
        ui.label(RichText::new("Paused").size(40.0).strong());
        ui.add_space(6.0);
        ui.label(RichText::new(&view.reason).size(20.0));
        ui.add_space(6.0);
        ui.label(RichText::new(&view.how).size(18.0).color(HINT));
    });
}

/// After a resume: the scene dimmed behind a card that waits for the operator.
pub fn draw_ready(ctx: &egui::Context, next: &str, keys: Keys) -> Vec<Action> {
    let mut out = Vec::new();
    dimmed_card(ctx, "Ready", |ui| {
        ui.label(RichText::new("The session continues").size(32.0).strong());
        ui.add_space(6.0);
        ui.label(RichText::new(format!("Next: {next}.")).size(20.0));
        ui.add_space(6.0);
        if ui.button(RichText::new("Ready").size(18.0)).clicked() || keys.enter {
            out.push(Action::Ready);
        }
        ui.label(
            RichText::new("Operator: press Enter when the participant is ready to go on.")
                .size(16.0)
                .color(HINT),
        );
    });
    out
}

/// A watch-and-choose trial frozen at its question: the scene stays in view (the card sits at
/// the right edge, beside the road: on the highway the autonomous car is ahead of the
/// participant's, where a card at the top would hide it, and at the intersection and the
/// roundabout it comes from the left) and nothing is chosen until the participant clicks an
/// option or highlights one (arrows or its digit) and presses Enter, so that no option is a
/// default and no key held while watching chooses.
pub fn draw_choice(
    ctx: &egui::Context,
    prompt: &str,
    labels: &[&str],
    highlight: Option<usize>,
    keys: Keys,
) -> Vec<Action> {
    let mut out = Vec::new();
    let n = labels.len();
    let moved = match (highlight, keys.digit) {
        (_, Some(d)) if (d as usize) <= n => Some(d as usize - 1),
        (None, _) if keys.down || keys.right => Some(0),
        (None, _) if keys.up || keys.left => Some(n - 1),
        (Some(h), _) if keys.down || keys.right => Some((h + 1) % n),
        (Some(h), _) if keys.up || keys.left => Some((h + n - 1) % n),
        _ => None,
    };
    if let Some(h) = moved {
        out.push(Action::HighlightChoice(h));
    }
    let shown = moved.or(highlight);
    // As wide as the room right of the road allows (the camera keeps the participant's road in
    // the middle: about 16 m, 120 px each side of the centre at 720 px high), 360 px at most.
    let screen = ctx.content_rect();
    let road_half = 120.0 * screen.height() / 720.0;
    let width = (screen.width() / 2.0 - road_half - 40.0).clamp(200.0, 360.0);
    egui::Window::new("Your choice")
        .title_bar(false)
        .collapsible(false)
        .resizable(false)
        .anchor(egui::Align2::RIGHT_CENTER, [-16.0, 0.0])
        .default_width(width)
        .show(ctx, |ui| {
            ui.set_max_width(width);
            ui.label(RichText::new(reflow(prompt)).size(22.0).strong());
            ui.add_space(8.0);
            for (i, label) in labels.iter().enumerate() {
                let text = RichText::new(format!("{}   {label}", i + 1)).size(18.0);
                let button = match shown == Some(i) {
                    true => egui::Button::new(text.color(Color32::WHITE)).fill(CHOSEN),
                    false => egui::Button::new(text),
                };
                if ui.add_sized([width - 20.0, 40.0], button.wrap()).clicked() {
                    out.push(Action::Choose(i));
                }
            }
            if keys.enter
                && let Some(h) = shown
            {
                out.push(Action::Choose(h));
            }
            hint(
                ui,
                "Click an option, or press its number (or the arrows) and then Enter.",
            );
        });
    out
}

/// The operator legend (toggled with Ctrl+Shift+H), from [`OPERATOR_KEYS`]: compact, top left
/// under the score, where it covers neither the participant's car (the cameras keep it in the
/// middle and lower part), nor "Trial k of n" (top right), nor the speed (bottom right).
pub fn draw_operator_legend(ctx: &egui::Context, status: &str) {
    egui::Window::new("Operator")
        .title_bar(false)
        .collapsible(false)
        .resizable(false)
        .anchor(egui::Align2::LEFT_TOP, [16.0, 112.0])
        .frame(
            egui::Frame::new()
                .fill(Color32::from_black_alpha(200))
                .corner_radius(6.0)
                .inner_margin(egui::Margin::same(8)),
        )
        .show(ctx, |ui| {
            ui.label(RichText::new(status).size(14.0).color(Color32::WHITE));
            // Pause and unpause share a chord: one entry.
            let mut rows: Vec<(&str, &str)> = Vec::new();
            for (_, chord, what) in OPERATOR_KEYS {
                if rows.last().is_none_or(|(c, _)| c != chord) {
                    rows.push((chord, what));
                }
            }
            for (chord, what) in rows {
                let short = what.split([';', '(']).next().unwrap_or(what).trim();
                ui.label(
                    RichText::new(format!("{chord}  {short}"))
                        .size(13.0)
                        .color(Color32::from_gray(210)),
                );
            }
            ui.label(
                RichText::new("Ctrl+Shift+H  hide this panel")
                    .size(13.0)
                    .color(Color32::from_gray(210)),
            );
        });
}

/// Operator key chords pressed this frame (Ctrl+Shift+letter). P toggles pause, so the caller
/// turns it into Pause or Unpause; the bool is the legend toggle. The modifiers are the ones
/// each key event carries: a quick chord can be pressed and released within one frame, when
/// the frame's own modifier state already shows them released.
pub fn operator_chords(ctx: &egui::Context) -> (Vec<Operator>, bool) {
    ctx.input(|i| {
        let mut ops = Vec::new();
        let mut legend = false;
        for e in &i.events {
            let egui::Event::Key {
                key,
                pressed: true,
                repeat: false,
                modifiers,
                ..
            } = e
            else {
                continue;
            };
            if !(modifiers.ctrl && modifiers.shift) {
                continue;
            }
            match key {
                egui::Key::P => ops.push(Operator::Pause),
                egui::Key::R => ops.push(Operator::AbortRedo),
                egui::Key::S => ops.push(Operator::Skip),
                egui::Key::Q => ops.push(Operator::Quit),
                egui::Key::H => legend ^= true,
                _ => {}
            }
        }
        (ops, legend)
    })
}

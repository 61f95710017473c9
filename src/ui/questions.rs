//! A form of questions in egui (a survey after a condition, or the demographics form): Likert
//! points, choices, several-of-several, free text, numbers and sliders, nothing pre-selected;
//! and the consent screen. The form only reads the session's data and returns [`Action`]s; which
//! answers are valid and when Continue is allowed is the session's (`study::survey`).
//!
//! Keyboard (docs/gui.md): one question is highlighted at a time (`FormState::cursor`). Up/Down
//! and Tab/Shift+Tab move the highlight (in a multi-line text box only Tab leaves, as arrows
//! move in the text); the highlighted question takes
//! - Likert: digits 1..=scale (then the next question), Left/Right;
//! - choice: digits 1-9 (then the next question), Left/Right, Space;
//! - several of several: Left/Right move between the options, Space or a digit ticks or unticks;
//! - slider: Left/Right move it by one step, PageUp/PageDown by ten (the first key places it in
//!   the middle: no handle until then), Space places it;
//! - text and numbers: typed into the box, which has the keyboard while highlighted.
//!
//! Enter continues once every required question is answered (in a multi-line box it starts a
//! new line; Tab from the last question highlights Continue), or moves the highlight to the
//! first one that is not.

use super::study::{Action, CHOSEN, ERROR, HINT, Keys, card, clear_focus, hint, likert_button};
use crate::study::protocol::{Consent, FieldKind, SurveyItem};
use crate::study::survey::SurveyForm;
use egui::{Color32, RichText};

/// What the window keeps of a form between frames (reset when the screen changes).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FormState {
    /// The highlighted question; the number of questions for the Continue button (where Tab
    /// from the last question goes, so that a multi-line box at the end can be left).
    pub cursor: usize,
    /// The highlighted option of a choice or several-of-several question at the cursor.
    pub option: usize,
    /// What is typed into each text and number box.
    pub texts: Vec<String>,
    /// The question whose last entry the form refused, and why (shown under it).
    pub refused: Option<(usize, String)>,
    /// Scroll the highlighted question into view this frame.
    pub scroll: bool,
    /// The highlight moved this frame: a text box it lands on takes the keyboard only from
    /// the next frame, so that the digit that answered the question before is not typed in.
    pub moved: bool,
    /// The highlight moved on by itself after a digit answered the question before, and no
    /// other key has come since: the next Tab or Down is taken as meaning the question now
    /// highlighted and moves nowhere (else "6, Tab" would skip a question, and digits meant for
    /// it would be typed into a text box further down).
    pub advanced: bool,
}

/// What the consent screen keeps between frames.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ConsentState {
    pub agreed: bool,
    /// 0: the "I agree" box, 1: Continue, 2: I do not agree.
    pub cursor: usize,
}

fn is_text(item: &SurveyItem) -> bool {
    matches!(
        item.kind,
        FieldKind::Text | FieldKind::FreeText { .. } | FieldKind::Number { .. }
    )
}

fn is_multiline(item: &SurveyItem) -> bool {
    matches!(
        item.kind,
        FieldKind::FreeText {
            multiline: true,
            ..
        }
    )
}

/// The form: every question, the refusal if any, Continue (enabled once every required one is
/// answered).
pub fn draw_form(
    ctx: &egui::Context,
    form: &SurveyForm,
    state: &mut FormState,
    keys: Keys,
) -> Vec<Action> {
    let n = form.spec.items.len();
    state.texts.resize(n, String::new());
    let mut out = Vec::new();
    let was = state.cursor;
    if n > 0 {
        keyboard(form, state, keys, &mut out);
    }
    state.moved = state.cursor != was;
    let at = form.spec.items.get(state.cursor);
    let at_text = at.is_some_and(is_text);
    if !at_text {
        // Tab and Space are the form's own: egui's focus would land on a button.
        clear_focus(ctx);
    }
    let max_h = (ctx.content_rect().height() - 230.0).max(200.0);
    card(ctx, &form.spec.title, |ui| {
        egui::ScrollArea::vertical()
            // Each form its own scroll state: a form opens at its top, not where the last one
            // was left (the second survey of a session opened scrolled to its bottom).
            .id_salt((
                "form",
                &form.spec.name,
                &form.condition,
                form.shown_at.to_bits(),
            ))
            .max_height(max_h)
            .auto_shrink([false, true])
            .show(ui, |ui| {
                for i in 0..n {
                    question(ui, form, state, i, &mut out);
                }
            });
        let e = form.error.as_ref().map(|e| e.to_string());
        ui.colored_label(ERROR, RichText::new(e.unwrap_or(" ".into())).size(16.0));
        let ready = form.can_continue();
        let button = egui::Button::new("Continue").stroke(if state.cursor == n {
            egui::Stroke::new(2.0, Color32::from_rgb(90, 160, 255))
        } else {
            egui::Stroke::NONE
        });
        let clicked = ui.add_enabled(ready, button).clicked();
        let enter = keys.enter && !at.is_some_and(is_multiline);
        if clicked || (ready && enter && !navigated(&out)) {
            out.push(Action::SurveySubmit);
        }
        if !ready {
            ui.label(RichText::new("Please answer every question.").size(16.0));
            if enter && let Some(first) = first_unanswered(form) {
                state.cursor = first;
                state.scroll = true;
            }
        }
        hint(
            ui,
            "Keys: Up/Down or Tab move between questions; digits, Left/Right and Space answer \
             the highlighted one (text is typed); Enter continues.",
        );
    });
    out
}

fn navigated(out: &[Action]) -> bool {
    out.iter().any(|a| matches!(a, Action::SurveySubmit))
}

fn first_unanswered(form: &SurveyForm) -> Option<usize> {
    form.spec
        .items
        .iter()
        .zip(&form.values)
        .position(|(i, v)| !i.optional && v.is_none())
}

/// The keys of this frame on the highlighted question.
fn keyboard(form: &SurveyForm, state: &mut FormState, mut keys: Keys, out: &mut Vec<Action>) {
    let n = form.spec.items.len();
    state.cursor = state.cursor.min(n);
    let arrows_move = !form.spec.items.get(state.cursor).is_some_and(is_multiline);
    let before = state.cursor;
    if state.advanced && keys != Keys::default() {
        state.advanced = false;
        if !keys.back_tab {
            // Only the move is dropped: any other key of this frame still acts.
            keys.tab = false;
            keys.down = false;
        }
    }
    if keys.back_tab || (keys.up && arrows_move) {
        state.cursor = state.cursor.saturating_sub(1);
    }
    if keys.tab || (keys.down && arrows_move) {
        state.cursor = (state.cursor + 1).min(n);
    }
    if state.cursor != before {
        state.option = first_chosen(form, state.cursor);
        state.scroll = true;
        return;
    }
    let Some(item) = form.spec.items.get(state.cursor) else {
        return; // on Continue: Enter presses it
    };
    let i = state.cursor;
    let set = |value: String| Action::SurveySet { item: i, value };
    let advance = |state: &mut FormState| {
        if state.cursor + 1 < n {
            state.cursor += 1;
            state.option = first_chosen(form, state.cursor);
            state.scroll = true;
            state.advanced = true;
        }
    };
    match &item.kind {
        FieldKind::Likert { .. } => {
            let scale = form.spec.scale_of(item);
            if let Some(d) = keys.digit.filter(|d| (1..=scale).contains(d)) {
                out.push(Action::SurveySelect { item: i, value: d });
                advance(state);
            } else if keys.left || keys.right {
                let v = match (form.likert(i), keys.left) {
                    (None, _) => scale.div_ceil(2),
                    (Some(v), true) => v.saturating_sub(1).max(1),
                    (Some(v), false) => (v + 1).min(scale),
                };
                out.push(Action::SurveySelect { item: i, value: v });
            }
        }
        FieldKind::Choice { options } => {
            let k = options.len();
            let now = options
                .iter()
                .position(|o| form.values[i].as_deref() == Some(o));
            let pick = if let Some(d) = keys.digit.filter(|d| (*d as usize) <= k) {
                Some(d as usize - 1)
            } else if keys.left || keys.right {
                Some(match (now, keys.left) {
                    (None, true) => k - 1,
                    (None, false) => 0,
                    (Some(o), true) => o.saturating_sub(1),
                    (Some(o), false) => (o + 1).min(k - 1),
                })
            } else if keys.space {
                Some(now.unwrap_or(state.option.min(k - 1)))
            } else {
                None
            };
            if let Some(o) = pick {
                state.option = o;
                out.push(set(options[o].clone()));
                if keys.digit.is_some() {
                    advance(state);
                }
            }
        }
        FieldKind::Multi { options, .. } => {
            let k = options.len();
            if keys.left {
                state.option = state.option.saturating_sub(1);
            }
            if keys.right {
                state.option = (state.option + 1).min(k - 1);
            }
            let toggle = match keys.digit {
                Some(d) if (d as usize) <= k => Some(d as usize - 1),
                _ => keys.space.then_some(state.option.min(k - 1)),
            };
            if let Some(o) = toggle {
                state.option = o;
                out.push(set(form.toggled(i, o)));
            }
        }
        FieldKind::Slider { min, max, step } => {
            let steps = if keys.left || keys.right {
                if keys.left { -1.0 } else { 1.0 }
            } else if keys.page_up || keys.page_down {
                if keys.page_down { -10.0 } else { 10.0 }
            } else if keys.space && form.values[i].is_none() {
                0.0
            } else {
                return;
            };
            let v = match form.number(i) {
                None => snap(min + (max - min) / 2.0, *min, *max, *step),
                Some(v) => snap(v + steps * step, *min, *max, *step),
            };
            out.push(set(fmt_number(v)));
        }
        FieldKind::Number { .. } | FieldKind::Text | FieldKind::FreeText { .. } => {}
    }
}

fn first_chosen(form: &SurveyForm, i: usize) -> usize {
    let Some(item) = form.spec.items.get(i) else {
        return 0;
    };
    let chosen = form.chosen(i);
    match &item.kind {
        FieldKind::Choice { options } | FieldKind::Multi { options, .. } => options
            .iter()
            .position(|o| chosen.contains(&o.as_str()))
            .unwrap_or(0),
        _ => 0,
    }
}

/// The nearest point of the slider's grid to `x`, within its ends.
pub fn snap(x: f64, min: f64, max: f64, step: f64) -> f64 {
    let k = ((x.clamp(min, max) - min) / step).round();
    (min + k * step).clamp(min, max)
}

/// A slider value as logged: no trailing ".0" on whole numbers.
fn fmt_number(v: f64) -> String {
    let r = (v * 1e6).round() / 1e6;
    if r.fract() == 0.0 {
        format!("{}", r as i64)
    } else {
        format!("{r}")
    }
}

/// One question: its text, its answer widget, the refusal under it.
fn question(
    ui: &mut egui::Ui,
    form: &SurveyForm,
    state: &mut FormState,
    i: usize,
    out: &mut Vec<Action>,
) {
    let item = &form.spec.items[i];
    let current = i == state.cursor;
    let frame = egui::Frame::new()
        .inner_margin(egui::Margin::same(6))
        .corner_radius(6.0)
        .stroke(if current {
            egui::Stroke::new(2.0, Color32::from_rgb(90, 160, 255))
        } else {
            egui::Stroke::NONE
        });
    let same_question = i > 0 && form.spec.items[i - 1].text == item.text;
    let r = frame.show(ui, |ui| {
        ui.set_min_width(ui.available_width());
        // Every question says what to choose; one that repeats the question above it (the
        // TLX's 15 pairs) says it smaller, so the list stays readable.
        let optional = if item.optional { "  (optional)" } else { "" };
        let size = if same_question { 16.0 } else { 18.0 };
        ui.label(RichText::new(format!("{}{optional}", item.text)).size(size));
        let before = out.len();
        answer_widget(ui, form, state, i, out);
        let clicked_here =
            ui.rect_contains_pointer(ui.min_rect()) && ui.input(|x| x.pointer.any_click());
        if out.len() > before || clicked_here {
            // Answered or clicked (typing included): the Tab that follows means to move on.
            state.advanced = false;
            if state.cursor != i {
                state.cursor = i;
                state.option = first_chosen(form, i);
            }
        }
        if let Some((_, e)) = state.refused.as_ref().filter(|(f, _)| *f == i) {
            ui.colored_label(ERROR, RichText::new(e).size(16.0));
        }
    });
    if current && std::mem::take(&mut state.scroll) {
        r.response.scroll_to_me(Some(egui::Align::Center));
    }
    ui.add_space(2.0);
}

fn answer_widget(
    ui: &mut egui::Ui,
    form: &SurveyForm,
    state: &mut FormState,
    i: usize,
    out: &mut Vec<Action>,
) {
    let item = &form.spec.items[i];
    let current = i == state.cursor;
    match &item.kind {
        FieldKind::Likert { .. } => {
            let scale = form.spec.scale_of(item);
            ui.horizontal(|ui| {
                ui.label(&item.left);
                for v in 1..=scale {
                    if likert_button(ui, v, form.likert(i) == Some(v)).clicked() {
                        out.push(Action::SurveySelect { item: i, value: v });
                    }
                }
                ui.label(&item.right);
            });
        }
        FieldKind::Choice { options } | FieldKind::Multi { options, .. } => {
            let multi = matches!(item.kind, FieldKind::Multi { .. });
            let chosen = form.chosen(i);
            ui.horizontal_wrapped(|ui| {
                for (k, o) in options.iter().enumerate() {
                    let on = chosen.contains(&o.as_str());
                    let highlighted = current && multi && k == state.option;
                    if option_button(ui, k + 1, o, on, highlighted).clicked() {
                        let value = if multi { form.toggled(i, k) } else { o.clone() };
                        out.push(Action::SurveySet { item: i, value });
                    }
                }
            });
            if multi && current {
                hint(
                    ui,
                    "Choose all that apply: Left/Right and Space, or the numbers.",
                );
            }
        }
        FieldKind::Slider { min, max, step } => {
            if let Some(v) = slider(
                ui,
                form.number(i),
                *min,
                *max,
                *step,
                &item.left,
                &item.right,
            ) {
                out.push(Action::SurveySet {
                    item: i,
                    value: fmt_number(v),
                });
            }
        }
        FieldKind::Number { .. } | FieldKind::Text | FieldKind::FreeText { .. } => {
            let (multiline, max) = match item.kind {
                FieldKind::FreeText {
                    multiline,
                    max_chars,
                    ..
                } => (multiline, max_chars),
                FieldKind::Text => (false, 200),
                _ => (false, 40),
            };
            let text = &mut state.texts[i];
            let edit = if multiline {
                egui::TextEdit::multiline(text).desired_rows(3)
            } else {
                egui::TextEdit::singleline(text)
            };
            let edit = edit
                .char_limit(max)
                .desired_width(ui.available_width().min(560.0));
            let edit = match item.kind {
                FieldKind::Number { min, max } => edit.hint_text(format!("{min} to {max}")),
                _ => edit,
            };
            let r = ui.add(edit);
            if current && !r.has_focus() && !state.moved {
                r.request_focus();
            }
            if r.changed() {
                out.push(Action::SurveySet {
                    item: i,
                    value: text.clone(),
                });
            }
            if multiline {
                let used = text.chars().count();
                hint(
                    ui,
                    &format!("{used} of at most {max} characters. Tab leaves the box."),
                );
            }
        }
    }
}

/// One option of a choice: numbered, filled and outlined once chosen; a thin outline marks the
/// highlighted option of a several-of-several question.
fn option_button(
    ui: &mut egui::Ui,
    number: usize,
    label: &str,
    chosen: bool,
    highlighted: bool,
) -> egui::Response {
    let text = if number <= 9 {
        format!("{number}  {label}")
    } else {
        label.to_string()
    };
    let b = if chosen {
        egui::Button::new(
            RichText::new(text)
                .size(18.0)
                .strong()
                .color(Color32::WHITE),
        )
        .fill(CHOSEN)
        .stroke(egui::Stroke::new(3.0, Color32::WHITE))
    } else {
        egui::Button::new(
            RichText::new(text)
                .size(18.0)
                .color(Color32::from_gray(225)),
        )
        .fill(Color32::from_gray(55))
        .stroke(if highlighted {
            egui::Stroke::new(2.0, Color32::from_rgb(90, 160, 255))
        } else {
            egui::Stroke::new(1.0, Color32::from_gray(120))
        })
    };
    ui.add(b.min_size(egui::vec2(44.0, 40.0)))
}

/// A visual analogue scale: a track between its end labels, with tick marks where it has few
/// steps, and a handle only once a value is chosen. Returns the value a click or drag picks.
fn slider(
    ui: &mut egui::Ui,
    value: Option<f64>,
    min: f64,
    max: f64,
    step: f64,
    left: &str,
    right: &str,
) -> Option<f64> {
    let width = ui.available_width().min(560.0);
    let (rect, r) = ui.allocate_exact_size(egui::vec2(width, 40.0), egui::Sense::click_and_drag());
    let track = rect.shrink2(egui::vec2(14.0, 0.0));
    let y = rect.center().y;
    let painter = ui.painter();
    painter.line_segment(
        [egui::pos2(track.left(), y), egui::pos2(track.right(), y)],
        egui::Stroke::new(3.0, Color32::from_gray(170)),
    );
    let positions = ((max - min) / step).round() as usize;
    let ticks = if positions <= 20 { positions } else { 10 };
    for t in 0..=ticks {
        let x = track.left() + track.width() * t as f32 / ticks as f32;
        let h = if t == 0 || t == ticks || 2 * t == ticks {
            12.0
        } else {
            7.0
        };
        painter.line_segment(
            [egui::pos2(x, y - h), egui::pos2(x, y + h)],
            egui::Stroke::new(2.0, Color32::from_gray(170)),
        );
    }
    if let Some(v) = value {
        let x = track.left() + track.width() * ((v - min) / (max - min)) as f32;
        painter.circle(
            egui::pos2(x, y),
            12.0,
            CHOSEN,
            egui::Stroke::new(3.0, Color32::WHITE),
        );
    }
    ui.horizontal(|ui| {
        ui.set_width(width);
        ui.label(RichText::new(left).size(16.0).color(HINT));
        ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
            ui.label(RichText::new(right).size(16.0).color(HINT));
        });
    });
    let pos = r
        .interact_pointer_pos()
        .filter(|_| r.clicked() || r.dragged())?;
    let frac = ((pos.x - track.left()) / track.width()).clamp(0.0, 1.0) as f64;
    let v = snap(min + frac * (max - min), min, max, step);
    (value != Some(v)).then_some(v)
}

/// The consent screen: the text, an "I agree" box that must be ticked before Continue, and
/// "I do not agree", which ends the session.
///
/// Keyboard: Tab/Shift+Tab (or Up/Down) move between the box, Continue and "I do not agree";
/// Space presses the highlighted one; Enter continues once the box is ticked (or declines when
/// "I do not agree" is highlighted).
pub fn draw_consent(
    ctx: &egui::Context,
    consent: &Consent,
    state: &mut ConsentState,
    keys: Keys,
) -> Vec<Action> {
    let mut out = Vec::new();
    clear_focus(ctx);
    if keys.tab || keys.down {
        state.cursor = (state.cursor + 1).min(2);
    }
    if keys.back_tab || keys.up {
        state.cursor = state.cursor.saturating_sub(1);
    }
    let press = |state: &mut ConsentState, out: &mut Vec<Action>, which: usize| match which {
        0 => state.agreed = !state.agreed,
        1 if state.agreed => out.push(Action::ConsentAgree),
        2 => out.push(Action::ConsentDecline),
        _ => {}
    };
    if keys.space {
        press(state, &mut out, state.cursor);
    } else if keys.enter {
        match state.cursor {
            2 => press(state, &mut out, 2),
            _ => press(state, &mut out, 1),
        }
    }
    let max_h = (ctx.content_rect().height() - 260.0).max(160.0);
    card(ctx, &consent.title, |ui| {
        egui::ScrollArea::vertical()
            .max_height(max_h)
            .auto_shrink([false, true])
            .show(ui, |ui| {
                ui.label(RichText::new(super::study::reflow(&consent.text)).size(18.0));
            });
        ui.add_space(8.0);
        let outline = |on: bool| {
            if on {
                egui::Stroke::new(2.0, Color32::from_rgb(90, 160, 255))
            } else {
                egui::Stroke::NONE
            }
        };
        let mut agreed = state.agreed;
        egui::Frame::new()
            .inner_margin(egui::Margin::same(6))
            .corner_radius(6.0)
            .stroke(outline(state.cursor == 0))
            .show(ui, |ui| {
                ui.spacing_mut().icon_width = 26.0;
                ui.spacing_mut().icon_width_inner = 16.0;
                let label = RichText::new(&consent.agree).size(18.0).strong();
                if ui.checkbox(&mut agreed, label).clicked() {
                    state.cursor = 0;
                }
            });
        state.agreed = agreed;
        ui.add_space(4.0);
        ui.horizontal(|ui| {
            let go = egui::Button::new(RichText::new("Continue").size(18.0))
                .stroke(outline(state.cursor == 1));
            if ui.add_enabled(state.agreed, go).clicked() {
                out.push(Action::ConsentAgree);
            }
            ui.add_space(24.0);
            let no = egui::Button::new(RichText::new("I do not agree").size(18.0))
                .stroke(outline(state.cursor == 2));
            if ui.add(no).clicked() {
                out.push(Action::ConsentDecline);
            }
        });
        if !state.agreed {
            ui.label(RichText::new("Tick the box to take part.").size(16.0));
        }
        hint(
            ui,
            "Keys: Space ticks the box, Enter continues; Tab to \"I do not agree\" and Enter \
             if you do not wish to take part.",
        );
    });
    out.dedup();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The workload study's survey: a Likert item, a slider, a choice, the TLX, a comment.
    fn survey() -> SurveyForm {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("study_protocols/workload_study.toml");
        let study = crate::study::protocol::load(&p).unwrap();
        SurveyForm::new(study.surveys[0].clone(), "c".into(), 0.0)
    }

    fn press(form: &SurveyForm, state: &mut FormState, keys: Keys) -> Vec<Action> {
        let mut out = Vec::new();
        keyboard(form, state, keys, &mut out);
        out
    }

    #[test]
    fn a_tab_after_a_digit_moved_the_highlight_on_does_not_skip_a_question() {
        let form = survey();
        let mut state = FormState::default();
        let digit = Keys {
            digit: Some(6),
            ..Keys::default()
        };
        let tab = Keys {
            tab: true,
            ..Keys::default()
        };
        let answered = press(&form, &mut state, digit);
        assert_eq!(answered, [Action::SurveySelect { item: 0, value: 6 }]);
        assert_eq!(state.cursor, 1, "a digit answers and moves on");
        // Frames without keys keep the rule; the Tab means the question now highlighted.
        press(&form, &mut state, Keys::default());
        press(&form, &mut state, tab);
        assert_eq!(state.cursor, 1, "the Tab did not skip question 2");
        press(&form, &mut state, tab);
        assert_eq!(state.cursor, 2, "a second Tab moves on");
        // Any other key in between ends the rule: the slider's Right, then Tab.
        let mut state = FormState::default();
        press(&form, &mut state, digit);
        press(
            &form,
            &mut state,
            Keys {
                right: true,
                ..Keys::default()
            },
        );
        press(&form, &mut state, tab);
        assert_eq!(state.cursor, 2);
    }
}

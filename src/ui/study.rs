//! The study manager's screens in egui: launcher, demographics, text, surveys, breaks, end, and
//! the operator legend. Each draw function only reads the session's data and returns the
//! [`Action`]s the participant or operator took; the app applies them to the session, so every
//! rule (e.g. "no unanswered survey item") stays in `study` and holds in every front end.

use crate::study::protocol::FieldKind;
use crate::study::session::{LauncherForm, OPERATOR_KEYS, Operator};
use crate::study::survey::{DemographicsForm, SurveyForm};
use egui::{Color32, RichText};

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
    SurveySubmit,
    DemographicsSet {
        field: usize,
        value: String,
    },
    DemographicsSubmit,
    Operator(Operator),
    /// Close the window (launcher, end and quit screens only).
    Close,
}

const ERROR: Color32 = Color32::from_rgb(230, 80, 60);

fn card(ctx: &egui::Context, title: &str, body: impl FnOnce(&mut egui::Ui)) {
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
) -> Vec<Action> {
    let mut out = Vec::new();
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
        ui.add_space(8.0);
        ui.label("Participant ID");
        let r = ui.add(egui::TextEdit::singleline(id_text).hint_text("e.g. P01"));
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
        } else {
            let ready = form.error.is_none() && !form.participant.is_empty() && form.input_ok;
            if ui.add_enabled(ready, egui::Button::new("Start")).clicked()
                || (ready && r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter)))
            {
                out.push(Action::Start);
            }
        }
        if let Some(e) = start_error {
            ui.colored_label(ERROR, e);
        }
        ui.add_space(4.0);
        ui.label(RichText::new("Esc closes the launcher.").small());
    });
    out
}

/// Demographics: one field per line; a choice is a set of radio buttons, nothing pre-selected.
pub fn draw_demographics(
    ctx: &egui::Context,
    form: &DemographicsForm,
    texts: &mut Vec<String>,
) -> Vec<Action> {
    let mut out = Vec::new();
    texts.resize(form.spec.fields.len(), String::new());
    card(ctx, &form.spec.title, |ui| {
        for (i, f) in form.spec.fields.iter().enumerate() {
            ui.label(RichText::new(&f.text).size(18.0));
            match &f.kind {
                FieldKind::Choice { options } => {
                    ui.horizontal(|ui| {
                        for o in options {
                            let on = form.values[i].as_deref() == Some(o.as_str());
                            if ui.radio(on, o).clicked() {
                                out.push(Action::DemographicsSet {
                                    field: i,
                                    value: o.clone(),
                                });
                            }
                        }
                    });
                }
                FieldKind::Number { .. } | FieldKind::Text => {
                    if ui.text_edit_singleline(&mut texts[i]).changed() {
                        out.push(Action::DemographicsSet {
                            field: i,
                            value: texts[i].clone(),
                        });
                    }
                }
            }
            ui.add_space(6.0);
        }
        if let Some(e) = &form.error {
            ui.colored_label(ERROR, e.to_string());
        }
        let ready = form.unanswered().is_empty();
        if ui
            .add_enabled(ready, egui::Button::new("Continue"))
            .clicked()
        {
            out.push(Action::DemographicsSubmit);
        }
    });
    out
}

/// Instructions and other text screens.
pub fn draw_text(ctx: &egui::Context, title: &str, text: &str, button: &str) -> Vec<Action> {
    let mut out = Vec::new();
    card(ctx, title, |ui| {
        ui.label(RichText::new(text).size(18.0));
        ui.add_space(8.0);
        if ui.button(button).clicked() {
            out.push(Action::Continue);
        }
    });
    out
}

/// Whether the survey's Continue button is enabled: every item answered.
pub fn survey_continue_enabled(form: &SurveyForm) -> bool {
    form.can_continue()
}

/// A Likert survey: radio buttons 1..=scale between the end labels, none pre-selected; Continue
/// stays disabled until every item is answered.
pub fn draw_survey(ctx: &egui::Context, form: &SurveyForm) -> Vec<Action> {
    let mut out = Vec::new();
    card(ctx, &form.spec.title, |ui| {
        for (i, item) in form.spec.items.iter().enumerate() {
            ui.label(RichText::new(&item.text).size(18.0));
            ui.horizontal(|ui| {
                ui.label(&item.left);
                for v in 1..=form.spec.scale {
                    if ui
                        .radio(form.answers[i] == Some(v), v.to_string())
                        .clicked()
                    {
                        out.push(Action::SurveySelect { item: i, value: v });
                    }
                }
                ui.label(&item.right);
            });
            ui.add_space(10.0);
        }
        if let Some(e) = &form.error {
            ui.colored_label(ERROR, e.to_string());
        }
        let ready = survey_continue_enabled(form);
        if ui
            .add_enabled(ready, egui::Button::new("Continue"))
            .clicked()
        {
            out.push(Action::SurveySubmit);
        }
        if !ready {
            ui.label(RichText::new("Please answer every question.").small());
        }
    });
    out
}

/// A break between conditions: the Continue button appears when it is over.
pub fn draw_break(ctx: &egui::Context, remaining_s: f64) -> Vec<Action> {
    let mut out = Vec::new();
    card(ctx, "Break", |ui| {
        if remaining_s > 0.0 {
            ui.label(
                RichText::new(format!("Take a break: {:.0} s", remaining_s.ceil())).size(22.0),
            );
        } else if ui.button("Continue").clicked() {
            out.push(Action::Continue);
        }
    });
    out
}

/// The operator legend (toggled with Ctrl+Shift+H), from [`OPERATOR_KEYS`].
pub fn draw_operator_legend(ctx: &egui::Context, status: &str) {
    egui::Window::new("Operator")
        .collapsible(false)
        .resizable(false)
        .anchor(egui::Align2::RIGHT_TOP, [-16.0, 16.0])
        .show(ctx, |ui| {
            ui.label(status);
            egui::Grid::new("operator-keys").show(ui, |ui| {
                for (_, chord, what) in OPERATOR_KEYS {
                    ui.label(RichText::new(*chord).monospace());
                    ui.label(*what);
                    ui.end_row();
                }
                ui.label(RichText::new("Ctrl+Shift+H").monospace());
                ui.label("show or hide this panel");
                ui.end_row();
            });
        });
}

/// Operator key chords pressed this frame (Ctrl+Shift+letter). P toggles pause, so the caller
/// turns it into Pause or Unpause; the bool is the legend toggle.
pub fn operator_chords(ctx: &egui::Context) -> (Vec<Operator>, bool) {
    ctx.input(|i| {
        let chord = |k| i.modifiers.ctrl && i.modifiers.shift && i.key_pressed(k);
        let mut ops = Vec::new();
        for (k, op) in [
            (egui::Key::P, Operator::Pause),
            (egui::Key::R, Operator::AbortRedo),
            (egui::Key::S, Operator::Skip),
            (egui::Key::Q, Operator::Quit),
        ] {
            if chord(k) {
                ops.push(op);
            }
        }
        (ops, chord(egui::Key::H))
    })
}

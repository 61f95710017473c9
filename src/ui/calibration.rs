//! The calibration wizard's screen: the instruction, a live bar of the axis being calibrated and
//! the range seen so far.

use egui::{Color32, RichText};

#[derive(Clone, Debug, Default, PartialEq)]
pub struct WizardView {
    pub title: String,
    pub instruction: String,
    /// Live value and range seen, in -1..1.
    pub live: Option<f32>,
    pub min: f32,
    pub max: f32,
    pub error: Option<String>,
    pub status: String,
}

pub fn draw_wizard(ctx: &egui::Context, v: &WizardView) {
    egui::Window::new("Wheel and pedal calibration")
        .collapsible(false)
        .resizable(false)
        .anchor(egui::Align2::CENTER_CENTER, [0.0, 0.0])
        .default_width(560.0)
        .show(ctx, |ui| {
            ui.label(RichText::new(&v.title).size(28.0).strong());
            ui.add_space(8.0);
            ui.label(RichText::new(&v.instruction).size(18.0));
            ui.add_space(8.0);
            match v.live {
                Some(x) => {
                    let frac = (x + 1.0) / 2.0;
                    ui.add(egui::ProgressBar::new(frac).text(format!("{x:+.3}")));
                    if v.max >= v.min {
                        ui.label(format!("range seen: {:+.3} .. {:+.3}", v.min, v.max));
                    }
                }
                None => {
                    ui.label("waiting for this axis to move...");
                }
            }
            if let Some(e) = &v.error {
                ui.colored_label(Color32::from_rgb(230, 80, 60), e);
            }
            ui.add_space(8.0);
            ui.label(RichText::new(&v.status).size(16.0));
        });
}

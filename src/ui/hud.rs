//! The participant's heads-up display: score r_H (eq. U2) as it changes, speed, trial number,
//! countdown and pause messages. Nothing on it tells which planner drives the other car.

use egui::{Align2, Color32, FontId, RichText};

#[derive(Clone, Debug, Default, PartialEq)]
pub struct HudInfo {
    /// Running score of this trial (r_H summed over ticks).
    pub score: f64,
    pub speed_kmh: f64,
    /// e.g. "Practice 2" or "Trial 7 of 30".
    pub trial_label: String,
    /// Seconds before the start, while counting down.
    pub countdown: Option<f64>,
    /// A pause or waiting message, shown in the middle.
    pub message: Option<String>,
    /// The last trial's score, shown briefly after it ends.
    pub result: Option<f64>,
    /// Small print at the bottom (input device, keys).
    pub footer: String,
    /// The cars are touching, or touched in the last 1.5 s: a banner.
    pub collision: bool,
    /// The participant's car is off the road (over a building, the island): a banner for as
    /// long as it lasts (the score falls meanwhile).
    pub off_road: bool,
    /// A line at the top centre (e.g. "Practice is over: the study begins").
    pub notice: Option<String>,
}

/// The score as shown: whole points, never "-0".
pub fn score_text(score: f64) -> String {
    // -0.4 rounds to -0.0; adding +0.0 turns it into 0.0.
    format!("{:.0}", score.round() + 0.0)
}

fn panel() -> egui::Frame {
    egui::Frame::new()
        .fill(Color32::from_black_alpha(150))
        .corner_radius(8.0)
        .inner_margin(egui::Margin::symmetric(16, 10))
}

pub fn draw_hud(ctx: &egui::Context, hud: &HudInfo) {
    egui::Area::new(egui::Id::unique("hud-score"))
        .anchor(Align2::LEFT_TOP, [16.0, 16.0])
        .interactable(false)
        .show(ctx, |ui| {
            // Numbers grow (score 9 -> 174): extend the panel rather than wrap the digits.
            ui.style_mut().wrap_mode = Some(egui::TextWrapMode::Extend);
            panel().show(ui, |ui| {
                ui.label(RichText::new("SCORE").size(16.0).color(Color32::LIGHT_GRAY));
                ui.label(
                    RichText::new(score_text(hud.score))
                        .size(36.0)
                        .strong()
                        .color(Color32::WHITE),
                );
            });
        });
    egui::Area::new(egui::Id::unique("hud-trial"))
        .anchor(Align2::RIGHT_TOP, [-16.0, 16.0])
        .interactable(false)
        .show(ctx, |ui| {
            // Numbers grow (score 9 -> 174): extend the panel rather than wrap the digits.
            ui.style_mut().wrap_mode = Some(egui::TextWrapMode::Extend);
            panel().show(ui, |ui| {
                ui.label(
                    RichText::new(&hud.trial_label)
                        .size(20.0)
                        .color(Color32::WHITE),
                );
            });
        });
    egui::Area::new(egui::Id::unique("hud-speed"))
        .anchor(Align2::RIGHT_BOTTOM, [-16.0, -16.0])
        .interactable(false)
        .show(ctx, |ui| {
            // Numbers grow (score 9 -> 174): extend the panel rather than wrap the digits.
            ui.style_mut().wrap_mode = Some(egui::TextWrapMode::Extend);
            panel().show(ui, |ui| {
                ui.label(
                    RichText::new(format!("{:.0} km/h", hud.speed_kmh))
                        .size(30.0)
                        .strong()
                        .color(Color32::WHITE),
                );
            });
        });
    if !hud.footer.is_empty() {
        egui::Area::new(egui::Id::unique("hud-footer"))
            .anchor(Align2::LEFT_BOTTOM, [16.0, -16.0])
            .interactable(false)
            .show(ctx, |ui| {
                // Numbers grow (score 9 -> 174): extend the panel rather than wrap the digits.
                ui.style_mut().wrap_mode = Some(egui::TextWrapMode::Extend);
                ui.label(
                    RichText::new(&hud.footer)
                        .size(16.0)
                        .color(Color32::from_white_alpha(220)),
                );
            });
    }
    let banner = if hud.collision {
        Some((
            "COLLISION".to_string(),
            Color32::from_rgb(220, 30, 30),
            34.0,
        ))
    } else if hud.off_road {
        Some((
            "OFF THE ROAD".to_string(),
            Color32::from_rgb(200, 110, 0),
            30.0,
        ))
    } else {
        hud.notice
            .clone()
            .map(|n| (n, Color32::from_rgb(30, 90, 170), 26.0))
    };
    if let Some((text, fill, size)) = banner {
        egui::Area::new(egui::Id::unique("hud-banner"))
            .anchor(Align2::CENTER_TOP, [0.0, 16.0])
            .interactable(false)
            .show(ctx, |ui| {
                ui.style_mut().wrap_mode = Some(egui::TextWrapMode::Extend);
                panel().fill(fill).show(ui, |ui| {
                    ui.label(
                        RichText::new(text)
                            .size(size)
                            .strong()
                            .color(Color32::WHITE),
                    );
                });
            });
    }
    // The countdown goes below the banner, clear of the cars (the follow cameras keep the
    // participant's car in the lower and middle part of the screen).
    if hud.message.is_none()
        && let Some(c) = hud.countdown
    {
        let text = format!("{}", c.ceil().max(1.0) as u32);
        egui::Area::new(egui::Id::unique("hud-countdown"))
            .anchor(Align2::CENTER_TOP, [0.0, 80.0])
            .interactable(false)
            .show(ctx, |ui| {
                panel().show(ui, |ui| {
                    ui.label(
                        RichText::new(text)
                            .size(64.0)
                            .strong()
                            .color(Color32::WHITE),
                    );
                });
            });
    }
    let centre = if let Some(m) = &hud.message {
        Some((m.clone(), 26.0))
    } else if hud.countdown.is_some() {
        None
    } else {
        hud.result
            .map(|r| (format!("Trial over - score {}", score_text(r)), 34.0))
    };
    if let Some((text, size)) = centre {
        egui::Area::new(egui::Id::unique("hud-centre"))
            .anchor(Align2::CENTER_CENTER, [0.0, 0.0])
            .interactable(false)
            .show(ctx, |ui| {
                panel().show(ui, |ui| {
                    ui.set_max_width(640.0);
                    ui.label(
                        RichText::new(text)
                            .font(FontId::proportional(size))
                            .strong()
                            .color(Color32::WHITE),
                    );
                });
            });
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_score_never_reads_minus_zero() {
        assert_eq!(super::score_text(-0.4), "0");
        assert_eq!(super::score_text(-0.6), "-1");
        assert_eq!(super::score_text(12.5), "13");
    }
}

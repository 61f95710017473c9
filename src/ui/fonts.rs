//! Fonts for egui: egui 0.38 is built without its bundled fonts here, so the UI installs the
//! Ubuntu and Hack faces from `assets/fonts` (crate::assets) (otherwise no text is drawn).

use egui::epaint::text::{FontData, FontDefinitions, FontFamily};
use std::sync::Arc;

pub fn install(ctx: &egui::Context) {
    let mut defs = FontDefinitions::empty();
    defs.font_data.insert(
        "ubuntu".into(),
        Arc::new(FontData::from_static(crate::assets::UBUNTU_LIGHT)),
    );
    defs.font_data.insert(
        "hack".into(),
        Arc::new(FontData::from_static(crate::assets::HACK_REGULAR)),
    );
    defs.families.insert(
        FontFamily::Proportional,
        vec!["ubuntu".into(), "hack".into()],
    );
    defs.families
        .insert(FontFamily::Monospace, vec!["hack".into(), "ubuntu".into()]);
    ctx.set_fonts(defs);
}

/// Text sizes for everything a participant reads: at least 16 px at 1280x720 (small print
/// included), 18 px for body text and buttons.
pub fn participant_text(ctx: &egui::Context) {
    use egui::{FontId, TextStyle};
    ctx.all_styles_mut(|style| {
        style.text_styles = [
            (TextStyle::Small, FontId::proportional(16.0)),
            (TextStyle::Body, FontId::proportional(18.0)),
            (TextStyle::Button, FontId::proportional(18.0)),
            (TextStyle::Monospace, FontId::monospace(16.0)),
            (TextStyle::Heading, FontId::proportional(26.0)),
        ]
        .into();
        style.spacing.interact_size.y = 30.0;
    });
}

//! Fonts for egui: egui 0.38 is built without its bundled fonts here, so the UI installs the
//! Ubuntu and Hack faces from `epaint_default_fonts` itself (otherwise no text is drawn).

use egui::epaint::text::{FontData, FontDefinitions, FontFamily};
use std::sync::Arc;

pub fn install(ctx: &egui::Context) {
    let mut defs = FontDefinitions::empty();
    defs.font_data.insert(
        "ubuntu".into(),
        Arc::new(FontData::from_static(epaint_default_fonts::UBUNTU_LIGHT)),
    );
    defs.font_data.insert(
        "hack".into(),
        Arc::new(FontData::from_static(epaint_default_fonts::HACK_REGULAR)),
    );
    defs.families.insert(
        FontFamily::Proportional,
        vec!["ubuntu".into(), "hack".into()],
    );
    defs.families
        .insert(FontFamily::Monospace, vec!["hack".into(), "ubuntu".into()]);
    ctx.set_fonts(defs);
}

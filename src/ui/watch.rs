//! The operator's screen of `replay --watch`: a HUD line (trial, tick, time, lane progress,
//! collisions), playback controls with a scrub slider, and the robot's belief over phi as bars
//! beside the scene. Takes plain data and returns the operator's [`Command`]s; the playback state
//! itself lives in [`crate::replay::playback`].

use crate::replay::playback::Command;
use egui::{Align2, Color32, Event, Key, RichText};

/// Width of the belief panel (points).
pub const BELIEF_WIDTH: f32 = 330.0;
/// Bar colours: the most probable hypothesis, and the others (apart from both cars' colours).
pub const LEADING_BAR: Color32 = Color32::from_rgb(255, 215, 64);
pub const OTHER_BAR: Color32 = Color32::from_rgb(90, 150, 210);

#[derive(Clone, Debug, Default, PartialEq)]
pub struct WatchView {
    /// e.g. "Trial 7 (attempt 1, completed) - unified_highway - planner unified".
    pub title: String,
    /// e.g. "tick 40 / 200   t 2.00 s   lane progress 12.3 m   collisions 0".
    pub hud: String,
    pub tick: usize,
    pub last: usize,
    pub paused: bool,
    pub speed: f64,
    /// The cars touch at this tick.
    pub contact: bool,
    pub belief: Option<BeliefView>,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct BeliefView {
    pub planner: String,
    /// Where the belief came from (e.g. "carried over 3 earlier trials of the block").
    pub note: String,
    /// P(phi) per hypothesis, in the planner's order.
    pub phi: Vec<(String, f64)>,
    /// The other hypotheses it reports (z of this interaction).
    pub other: Vec<(String, f64)>,
}

fn panel() -> egui::Frame {
    egui::Frame::new()
        .fill(Color32::from_black_alpha(190))
        .corner_radius(8.0)
        .inner_margin(egui::Margin::symmetric(14, 10))
}

/// The playback keys pressed this frame, taken out of egui's input so that a focused widget does
/// not also act on them. Space and Up/Down ignore key repeat; held Left/Right keep stepping.
pub fn keys(ctx: &egui::Context) -> Vec<Command> {
    let mut out = Vec::new();
    ctx.input_mut(|i| {
        i.events.retain(|e| {
            let Event::Key {
                key,
                pressed: true,
                repeat,
                ..
            } = e
            else {
                return true;
            };
            let c = match (key, repeat) {
                (Key::Space, false) => Command::TogglePause,
                (Key::ArrowRight, _) => Command::Step(1),
                (Key::ArrowLeft, _) => Command::Step(-1),
                (Key::Home, false) => Command::Home,
                (Key::End, false) => Command::End,
                (Key::ArrowUp, false) => Command::Faster,
                (Key::ArrowDown, false) => Command::Slower,
                (Key::Space | Key::Home | Key::End | Key::ArrowUp | Key::ArrowDown, true) => {
                    return false;
                }
                _ => return true,
            };
            out.push(c);
            false
        })
    });
    out
}

/// Draws the screen; returns what the operator clicked or dragged.
pub fn draw_watch(ctx: &egui::Context, v: &WatchView) -> Vec<Command> {
    let mut out = Vec::new();
    let screen = ctx.content_rect();
    let right = if v.belief.is_some() {
        BELIEF_WIDTH + 24.0
    } else {
        0.0
    };
    egui::Area::new(egui::Id::unique("watch-hud"))
        .anchor(Align2::LEFT_TOP, [12.0, 12.0])
        .interactable(false)
        .show(ctx, |ui| {
            panel().show(ui, |ui| {
                ui.style_mut().wrap_mode = Some(egui::TextWrapMode::Extend);
                ui.label(
                    RichText::new(&v.title)
                        .size(16.0)
                        .color(Color32::LIGHT_GRAY),
                );
                // Smaller beside the belief panel, so that the line ends left of it at 1280 px.
                let size = if right > 0.0 { 15.0 } else { 18.0 };
                ui.label(
                    RichText::new(&v.hud)
                        .monospace()
                        .size(size)
                        .color(Color32::WHITE),
                );
                if v.contact {
                    ui.label(
                        RichText::new("the cars touch")
                            .size(16.0)
                            .strong()
                            .color(Color32::from_rgb(255, 120, 100)),
                    );
                }
            });
        });
    let controls_width = (screen.width() - right - 24.0 - 28.0).max(200.0);
    egui::Area::new(egui::Id::unique("watch-controls"))
        .anchor(Align2::LEFT_BOTTOM, [12.0, -12.0])
        .show(ctx, |ui| {
            panel().show(ui, |ui| {
                ui.set_width(controls_width);
                controls(ui, v, &mut out);
            });
        });
    if let Some(b) = &v.belief {
        egui::Area::new(egui::Id::unique("watch-belief"))
            .anchor(Align2::RIGHT_TOP, [-12.0, 12.0])
            .interactable(false)
            .show(ctx, |ui| {
                panel().show(ui, |ui| {
                    ui.set_width(BELIEF_WIDTH - 28.0);
                    belief(ui, b);
                });
            });
    }
    out
}

fn controls(ui: &mut egui::Ui, v: &WatchView, out: &mut Vec<Command>) {
    ui.horizontal(|ui| {
        let b = |ui: &mut egui::Ui, text: &str| ui.button(RichText::new(text).size(16.0)).clicked();
        if b(ui, "|<") {
            out.push(Command::Home);
        }
        if b(ui, "<") {
            out.push(Command::Step(-1));
        }
        if b(ui, if v.paused { "Play" } else { "Pause" }) {
            out.push(Command::TogglePause);
        }
        if b(ui, ">") {
            out.push(Command::Step(1));
        }
        if b(ui, ">|") {
            out.push(Command::End);
        }
        ui.separator();
        if b(ui, "slower") {
            out.push(Command::Slower);
        }
        ui.label(
            RichText::new(format!("{}x", speed_text(v.speed)))
                .monospace()
                .size(16.0)
                .color(Color32::WHITE),
        );
        if b(ui, "faster") {
            out.push(Command::Faster);
        }
        ui.separator();
        let mut t = v.tick;
        ui.spacing_mut().slider_width = (ui.available_width() - 70.0).max(80.0);
        let r = ui.add(
            egui::Slider::new(&mut t, 0..=v.last.max(1))
                .integer()
                .trailing_fill(true),
        );
        if r.changed() && t != v.tick {
            out.push(Command::Seek(t));
        }
    });
    ui.label(
        RichText::new(
            "Space pause/resume   Left/Right one tick   Home/End start/end   Up/Down speed   Esc quit",
        )
        .size(13.0)
        .color(Color32::from_white_alpha(200)),
    );
}

/// "1", "0.5", "0.25", "0.125", "2".
pub fn speed_text(s: f64) -> String {
    let t = format!("{s:.4}");
    t.trim_end_matches('0').trim_end_matches('.').to_string()
}

fn belief(ui: &mut egui::Ui, b: &BeliefView) {
    ui.label(
        RichText::new(format!("Robot's belief ({})", b.planner))
            .size(18.0)
            .strong()
            .color(Color32::WHITE),
    );
    ui.label(
        RichText::new("phi: the human's adaptation rule")
            .size(14.0)
            .color(Color32::LIGHT_GRAY),
    );
    ui.add_space(4.0);
    // The leading rules only: Unified's family holds 315, which no panel at 1280x720 shows
    // whole, and the z section below must stay on screen.
    bars(ui, "watch-phi", &leading(&b.phi, super::operator::SHOWN));
    if !b.other.is_empty() {
        ui.add_space(6.0);
        ui.label(
            RichText::new("z: the human's role this trial")
                .size(14.0)
                .color(Color32::LIGHT_GRAY),
        );
        bars(ui, "watch-other", &b.other);
    }
    ui.add_space(4.0);
    ui.label(
        RichText::new(&b.note)
            .size(12.0)
            .color(Color32::from_white_alpha(180)),
    );
}

/// The `n` most probable of `items`, most probable first (ties in the planner's order), and one
/// row for the rest ("N others") with their total, when there are any.
pub fn leading(items: &[(String, f64)], n: usize) -> Vec<(String, f64)> {
    let mut sorted = items.to_vec();
    sorted.sort_by(|a, b| b.1.total_cmp(&a.1));
    let rest = sorted.split_off(sorted.len().min(n));
    if !rest.is_empty() {
        let total = rest.iter().map(|r| r.1).sum();
        sorted.push((format!("{} others", rest.len()), total));
    }
    sorted
}

/// One row per hypothesis: its name, a bar and the probability; the most probable highlighted.
fn bars(ui: &mut egui::Ui, id: &str, items: &[(String, f64)]) {
    let best = items.iter().map(|x| x.1).fold(f64::NEG_INFINITY, f64::max);
    egui::Grid::new(id)
        .num_columns(3)
        .spacing([8.0, 4.0])
        .show(ui, |ui| {
            for (name, p) in items {
                // Shown in [0, 1] and without "-0.00" (an empty sum of weights is -0.0).
                let p = if *p > 0.0 { p.min(1.0) } else { 0.0 };
                let top = p >= best && best > 0.0;
                let text = |t: String| {
                    let r = RichText::new(t).size(13.0).monospace();
                    if top {
                        r.color(LEADING_BAR).strong()
                    } else {
                        r.color(Color32::WHITE)
                    }
                };
                ui.label(text(name.clone()));
                ui.add(
                    egui::ProgressBar::new(p as f32)
                        .desired_width(110.0)
                        .desired_height(14.0)
                        .fill(if top { LEADING_BAR } else { OTHER_BAR }),
                );
                ui.label(text(format!("{p:.2}")));
                ui.end_row();
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn leading_keeps_the_most_probable_and_sums_the_rest() {
        let items: Vec<(String, f64)> = (0..315)
            .map(|i| (format!("rule{i}"), if i == 200 { 0.5 } else { 0.5 / 314.0 }))
            .collect();
        let rows = leading(&items, 6);
        assert_eq!(rows.len(), 7);
        assert_eq!(rows[0], ("rule200".to_string(), 0.5));
        assert_eq!(rows[6].0, "309 others");
        let total: f64 = rows.iter().map(|r| r.1).sum();
        assert!((total - 1.0).abs() < 1e-9, "{total}");
        assert_eq!(
            leading(&items[..3], 6).len(),
            3,
            "no 'others' row when all fit"
        );
    }

    #[test]
    fn speed_text_has_no_trailing_zeros() {
        assert_eq!(speed_text(1.0), "1");
        assert_eq!(speed_text(0.5), "0.5");
        assert_eq!(speed_text(0.0625), "0.0625");
        assert_eq!(speed_text(16.0), "16");
    }

    fn key(key: Key, repeat: bool) -> Event {
        Event::Key {
            key,
            physical_key: None,
            pressed: true,
            repeat,
            modifiers: Default::default(),
        }
    }

    #[test]
    fn keys_map_to_commands_and_are_consumed() {
        let ctx = egui::Context::default();
        let raw = egui::RawInput {
            events: vec![
                key(Key::Space, false),
                key(Key::Space, true),
                key(Key::ArrowRight, false),
                key(Key::ArrowRight, true),
                key(Key::ArrowLeft, false),
                key(Key::Home, false),
                key(Key::End, false),
                key(Key::ArrowUp, false),
                key(Key::ArrowDown, false),
                key(Key::A, false),
            ],
            ..Default::default()
        };
        let mut got = Vec::new();
        let mut left = 0;
        let mut out = ctx.run_pass(raw, |ctx| {
            got = keys(ctx);
            left = ctx.input(|i| i.events.len());
        });
        out.textures_delta.clear();
        assert_eq!(
            got,
            vec![
                Command::TogglePause,
                Command::Step(1),
                Command::Step(1),
                Command::Step(-1),
                Command::Home,
                Command::End,
                Command::Faster,
                Command::Slower,
            ]
        );
        assert_eq!(left, 1, "only the unrelated key is left for widgets");
    }
}

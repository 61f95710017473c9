//! The operator's own window (`run --operator-window`): who and where in the study, how long is
//! left, the robot's planner and, for a planner with a belief, its live belief over z and phi and
//! how it moved over the block's trials. Buttons do what the operator chords do.
//!
//! Drawn from an [`OperatorView`] the study activity fills each frame; the buttons come back as
//! [`Operator`] commands. Nothing here reads the session itself.

use crate::planners::Hypothesis;
use crate::study::session::Operator;
use crate::trial::DriverStats;
use egui::{Color32, RichText};

/// Everything the operator's window shows.
#[derive(Clone, Debug, Default)]
pub struct OperatorView {
    pub study: String,
    pub participant: String,
    pub session_dir: String,
    /// Where the session is, as a person reads it ("Trial 9 of 24, block unified / intersection").
    pub step: String,
    pub elapsed_s: f64,
    pub remaining_s: f64,
    /// The trial's robot, when a trial with one is on.
    pub planner: Option<PlannerStatus>,
    /// Planner overruns and failures over the whole session (events.log, across resumes).
    pub overruns_session: u32,
    /// A trial is on screen (pause, redo and skip act on it).
    pub in_trial: bool,
    pub paused: bool,
    /// The session has ended (finished, saved or stopped): nothing is left to skip or quit.
    pub finished: bool,
}

/// The robot's planner during a trial.
#[derive(Clone, Debug, Default)]
pub struct PlannerStatus {
    pub name: String,
    pub stats: DriverStats,
    /// This tick's control came from the safe default, not a plan.
    pub on_fallback: bool,
    /// The belief as of the last plan (empty for planners without one, and before the first
    /// plan of a trial of one that keeps one).
    pub belief: Vec<Hypothesis>,
    /// The planner keeps a belief over the human ([`crate::trial::RobotDriver::carries_belief`]).
    pub keeps_belief: bool,
    /// The belief at the end of each earlier trial of this block: (trial in block, belief).
    pub history: Vec<(usize, Vec<Hypothesis>)>,
}

/// Draws the operator's window; the buttons pressed this frame.
pub fn draw_operator(ctx: &egui::Context, v: &OperatorView) -> Vec<Operator> {
    let mut ops = Vec::new();
    // The whole window is the operator's: an area over the cleared background, no panel frame.
    egui::Area::new(egui::Id::unique("operator-window"))
        .fixed_pos(egui::pos2(16.0, 12.0))
        .show(ctx, |ui| {
            ui.set_max_width(ctx.content_rect().width() - 32.0);
            ui.heading(format!("{} - participant {}", v.study, v.participant));
            ui.label(RichText::new(&v.session_dir).small());
            ui.separator();
            ui.label(RichText::new(&v.step).strong().size(18.0));
            ui.label(format!(
                "Elapsed {}   Expected remaining {}",
                clock(v.elapsed_s),
                clock(v.remaining_s)
            ));
            buttons(ui, v, &mut ops);
            ui.separator();
            match &v.planner {
                Some(p) => planner(ui, p, v.overruns_session),
                None => {
                    ui.label(format!(
                        "No robot on this screen. Planner overruns this session: {}",
                        v.overruns_session
                    ));
                }
            }
        });
    ops
}

fn buttons(ui: &mut egui::Ui, v: &OperatorView, ops: &mut Vec<Operator>) {
    ui.horizontal(|ui| {
        let pause = if v.paused { "Resume" } else { "Pause" };
        if ui
            .add_enabled(v.in_trial, egui::Button::new(pause))
            .clicked()
        {
            ops.push(if v.paused {
                Operator::Unpause
            } else {
                Operator::Pause
            });
        }
        if ui
            .add_enabled(v.in_trial, egui::Button::new("Redo trial"))
            .clicked()
        {
            ops.push(Operator::AbortRedo);
        }
        for (label, op) in [("Skip", Operator::Skip), ("Save and quit", Operator::Quit)] {
            if ui
                .add_enabled(!v.finished, egui::Button::new(label))
                .clicked()
            {
                ops.push(op);
            }
        }
    });
}

fn planner(ui: &mut egui::Ui, p: &PlannerStatus, overruns_session: u32) {
    let s = &p.stats;
    let status = if p.on_fallback {
        RichText::new("driving on the safe default").color(Color32::from_rgb(240, 170, 60))
    } else {
        RichText::new("planning").color(Color32::from_rgb(120, 220, 120))
    };
    ui.horizontal(|ui| {
        ui.label(RichText::new(format!("Robot: {}", p.name)).strong());
        ui.label(status);
    });
    ui.label(format!(
        "This trial: {} plans, {} overruns, {} failures, {} fallback ticks. Session overruns: {}",
        s.plans, s.overruns, s.panics, s.fallback_ticks, overruns_session
    ));
    if p.belief.is_empty() {
        ui.label(if p.keeps_belief {
            "Belief: not reported yet (the trial's first plan brings it)."
        } else {
            "This planner keeps no belief over the human."
        });
        return;
    }
    ui.add_space(6.0);
    ui.label(RichText::new("Belief now").strong());
    egui::Grid::new("belief-bars")
        .num_columns(3)
        .spacing([8.0, 3.0])
        .show(ui, |ui| {
            for variable in ["z", "phi"] {
                bars(ui, variable, &p.belief);
            }
        });
    ui.add_space(6.0);
    ui.label(RichText::new("Belief at the end of this block's trials").strong());
    history(ui, p);
}

/// The hypotheses of one variable (`z=...` or `phi=...`), with their names after the `=`.
fn of_variable<'a>(belief: &'a [Hypothesis], variable: &str) -> Vec<(&'a str, f64)> {
    belief
        .iter()
        .filter_map(|h| {
            let (var, value) = h.name.split_once('=')?;
            (var == variable).then_some((value, h.probability))
        })
        .collect()
}

/// How many values of a variable get a bar and a line of their own; the rest are summed.
pub const SHOWN: usize = 6;

/// The `SHOWN` most probable values of `variable`, most probable first, and what the others
/// hold together (with how many they are).
fn leading<'a>(belief: &'a [Hypothesis], variable: &str) -> (Vec<(&'a str, f64)>, (usize, f64)) {
    let mut values = of_variable(belief, variable);
    values.sort_by(|a, b| b.1.total_cmp(&a.1));
    let rest = values.split_off(values.len().min(SHOWN));
    let others = (rest.len(), rest.iter().map(|v| v.1).sum());
    (values, others)
}

/// One grid row per leading value of `variable` (and one for the others): name, bar, number.
fn bars(ui: &mut egui::Ui, variable: &str, belief: &[Hypothesis]) {
    let (values, (others, rest)) = leading(belief, variable);
    let rows = values
        .iter()
        .enumerate()
        .map(|(i, (value, p))| (format!("{variable} = {value}"), *p, colour(i)));
    let others =
        (others > 0).then(|| (format!("{variable}: {others} others"), rest, Color32::GRAY));
    for (name, p, fill) in rows.chain(others) {
        ui.label(name);
        bar(ui, p, fill);
        ui.label(format!("{p:.2}"));
        ui.end_row();
    }
}

/// A bar exactly `p` of its width long (a progress bar would show a dot at 0).
fn bar(ui: &mut egui::Ui, p: f64, fill: Color32) {
    let (rect, _) = ui.allocate_exact_size(egui::vec2(240.0, 14.0), egui::Sense::hover());
    let painter = ui.painter();
    painter.rect_filled(rect, 2.0, Color32::from_gray(40));
    let mut filled = rect;
    filled.set_width(rect.width() * p.clamp(0.0, 1.0) as f32);
    painter.rect_filled(filled, 2.0, fill);
}

/// Colours of the bars and lines of a variable's leading values: Okabe and Ito's colour-blind-safe
/// palette, distinct on the dark theme.
pub const BELIEF_COLOURS: [(u8, u8, u8); SHOWN] = [
    (86, 180, 233),
    (230, 159, 0),
    (0, 158, 115),
    (240, 228, 66),
    (204, 121, 167),
    (213, 94, 0),
];

fn colour(i: usize) -> Color32 {
    let (r, g, b) = BELIEF_COLOURS[i % SHOWN];
    Color32::from_rgb(r, g, b)
}

/// P(phi = value) after each earlier trial of the block, one line per value leading now, and the
/// live belief as the last point.
fn history(ui: &mut egui::Ui, p: &PlannerStatus) {
    let names: Vec<&str> = leading(&p.belief, "phi")
        .0
        .into_iter()
        .map(|(n, _)| n)
        .collect();
    if p.history.is_empty() {
        ui.label("(no earlier trial in this block yet)");
    }
    let (rect, _) = ui.allocate_exact_size(egui::vec2(420.0, 140.0), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_stroke(
        rect,
        0.0,
        egui::Stroke::new(1.0, Color32::GRAY),
        egui::StrokeKind::Inside,
    );
    let points = p.history.len() + 1;
    let x = |k: usize| rect.left() + rect.width() * (k as f32 + 0.5) / points as f32;
    let y = |q: f64| rect.bottom() - rect.height() * q.clamp(0.0, 1.0) as f32;
    for (i, name) in names.iter().enumerate() {
        let series = p
            .history
            .iter()
            .map(|(_, b)| b)
            .chain(std::iter::once(&p.belief))
            .enumerate()
            .filter_map(|(k, b)| {
                let q = of_variable(b, "phi")
                    .into_iter()
                    .find(|(n, _)| n == name)?
                    .1;
                Some(egui::pos2(x(k), y(q)))
            })
            .collect::<Vec<_>>();
        painter.add(egui::Shape::line(
            series.clone(),
            egui::Stroke::new(2.0, colour(i)),
        ));
        for pt in series {
            painter.circle_filled(pt, 3.0, colour(i));
        }
    }
    ui.label(
        RichText::new(format!(
            "x: the block's {} earlier trial(s), then now; y: P(phi) from 0 to 1; colours as the \
             phi bars",
            p.history.len()
        ))
        .small(),
    );
}

/// "m:ss" (or "h:mm:ss").
fn clock(s: f64) -> String {
    let s = s.max(0.0).round() as u64;
    if s >= 3600 {
        format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
    } else {
        format!("{}:{:02}", s / 60, s % 60)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clock_reads_as_minutes_and_seconds() {
        assert_eq!(clock(0.0), "0:00");
        assert_eq!(clock(61.4), "1:01");
        assert_eq!(clock(3725.0), "1:02:05");
        assert_eq!(clock(-3.0), "0:00");
    }

    #[test]
    fn hypotheses_are_split_by_variable() {
        let b = |n: &str, p| Hypothesis {
            name: n.into(),
            probability: p,
        };
        let belief = [
            b("phi=switch:1:3", 0.7),
            b("phi=static", 0.3),
            b("z=leader", 0.4),
        ];
        assert_eq!(
            of_variable(&belief, "phi"),
            vec![("switch:1:3", 0.7), ("static", 0.3)]
        );
        assert_eq!(of_variable(&belief, "z"), vec![("leader", 0.4)]);
    }

    #[test]
    fn the_leading_values_come_first_and_the_rest_are_summed() {
        let belief: Vec<Hypothesis> = (0..9)
            .map(|k| Hypothesis {
                name: format!("phi=r{k}"),
                probability: k as f64 / 36.0,
            })
            .collect();
        let (top, (n, rest)) = leading(&belief, "phi");
        let names: Vec<&str> = top.iter().map(|v| v.0).collect();
        assert_eq!(names, ["r8", "r7", "r6", "r5", "r4", "r3"]);
        assert_eq!(n, 3);
        assert!((rest - 3.0 / 36.0).abs() < 1e-12, "{rest}");
    }
}

//! PNG plots like the paper's: lane progress and collisions per interaction with standard-error
//! bands (simulation 1), success counts per environment with standard-error bars (simulation 2).

use super::stats::{mean, se};
use super::{Row, RunMeta};
use crate::analysis::plots::{
    Canvas, FONT, TickedAxis, draw_png, ensure_font, legend_above, padded_range, plot_err, tick,
};
use anyhow::Result;
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

pub const SIM1_PNG: &str = "sim1_highway.png";
pub const SIM2_PNG: &str = "sim2_success.png";
pub const SIM2_LINES_PNG: &str = "sim2_success_per_interaction.png";

fn colour(i: usize) -> RGBColor {
    // The paper's pair: Unified in orange-red, the baseline in blue.
    [
        RGBColor(217, 72, 15),
        RGBColor(33, 102, 172),
        RGBColor(90, 160, 60),
    ][i % 3]
}

/// Mean and s.e. over humans of `value(row)` per interaction index.
fn per_interaction(
    rows: &[Row],
    env: &str,
    method: &str,
    value: impl Fn(&Row) -> Option<f64>,
) -> Vec<(usize, f64, f64)> {
    let mut by: BTreeMap<usize, Vec<f64>> = BTreeMap::new();
    for r in rows
        .iter()
        .filter(|r| r.environment == env && r.method == method)
    {
        if let Some(v) = value(r) {
            by.entry(r.interaction).or_default().push(v);
        }
    }
    by.into_iter().map(|(i, v)| (i, mean(&v), se(&v))).collect()
}

/// A method's or environment's name as the plots show it.
fn label(method: &str) -> String {
    if method == crate::toys::methods::UNIFIED_KNOWN_GL {
        return "Unified, g_l known".into();
    }
    let mut c = method.chars();
    c.next()
        .map(|f| f.to_uppercase().collect::<String>() + c.as_str())
        .unwrap_or_default()
}

/// A panel's caption and y axis: its title with unit, and a fixed range (probabilities).
struct Axis<'a> {
    title: &'a str,
    y_label: &'a str,
    y_fixed: Option<(f64, f64)>,
}

fn line_panel(
    area: &DrawingArea<Canvas<'_>, plotters::coord::Shift>,
    rows: &[Row],
    meta: &RunMeta,
    env: &str,
    axis: Axis<'_>,
    value: &dyn Fn(&Row) -> Option<f64>,
) -> Result<()> {
    let Axis {
        title,
        y_label,
        y_fixed,
    } = axis;
    let series: Vec<_> = meta
        .methods
        .iter()
        .map(|m| (m, per_interaction(rows, env, m, value)))
        .collect();
    let (y0, y1) = y_fixed.unwrap_or_else(|| {
        padded_range(
            series
                .iter()
                .flat_map(|(_, s)| s.iter().flat_map(|&(_, m, e)| [m - e, m + e])),
        )
    });
    let n = meta.interactions.max(2);
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 26))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(TickedAxis::integers(1f64..n as f64, 12), y0..y1)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc("Interaction (number, 1 = first)")
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&tick)
        .y_desc(y_label)
        .label_style((FONT, 17))
        .axis_desc_style((FONT, 19))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(plot_err)?;
    for (i, (_, s)) in series.iter().enumerate() {
        let c = colour(i);
        let clamp = |y: f64| y.clamp(y0, y1);
        let band: Vec<(f64, f64)> = s
            .iter()
            .map(|&(x, m, e)| (x as f64 + 1.0, clamp(m + e)))
            .chain(
                s.iter()
                    .rev()
                    .map(|&(x, m, e)| (x as f64 + 1.0, clamp(m - e))),
            )
            .collect();
        chart
            .draw_series(std::iter::once(Polygon::new(band, c.mix(0.2).filled())))
            .map_err(plot_err)?;
        chart
            .draw_series(LineSeries::new(
                s.iter().map(|&(x, m, _)| (x as f64 + 1.0, m)),
                c.stroke_width(2),
            ))
            .map_err(plot_err)?;
    }
    Ok(())
}

/// The methods' legend above the panels (outside them, so it hides no data): draws it and
/// returns the area below.
fn legend<'a>(
    area: &DrawingArea<Canvas<'a>, plotters::coord::Shift>,
    meta: &RunMeta,
    boxes: bool,
) -> Result<DrawingArea<Canvas<'a>, plotters::coord::Shift>> {
    let items: Vec<(String, RGBColor)> = meta
        .methods
        .iter()
        .enumerate()
        .map(|(i, m)| (label(m), colour(i)))
        .collect();
    legend_above(area, &items, boxes, 40)
}

/// Simulation 1: lane progress and collisions per interaction, and the robot reward over all.
fn sim1(out: &Path, rows: &[Row], meta: &RunMeta) -> Result<()> {
    let path = out.join(SIM1_PNG);
    draw_png(&path, (1500, 560), |root| {
        let rest = legend(root, meta, false)?;
        let panels = rest.split_evenly((1, 3));
        let env = "highway";
        line_panel(
            &panels[0],
            rows,
            meta,
            env,
            Axis {
                title: "Lane progress",
                y_label: "Lane progress (m)",
                y_fixed: None,
            },
            &|r| r.lane_progress,
        )?;
        line_panel(
            &panels[1],
            rows,
            meta,
            env,
            Axis {
                title: "Collisions",
                y_label: "Collisions (count per interaction)",
                y_fixed: None,
            },
            &|r| r.collisions.map(f64::from),
        )?;
        line_panel(
            &panels[2],
            rows,
            meta,
            env,
            Axis {
                title: "Robot reward",
                y_label: "Robot reward (eq. U1, unitless)",
                y_fixed: None,
            },
            &|r| Some(r.robot_reward),
        )?;
        Ok(())
    })
}

/// Per-human success counts (sum over interactions) of one method in one environment.
fn success_counts(rows: &[Row], env: &str, method: &str) -> Vec<f64> {
    let mut by: BTreeMap<usize, f64> = BTreeMap::new();
    for r in rows
        .iter()
        .filter(|r| r.environment == env && r.method == method)
    {
        *by.entry(r.human).or_default() += f64::from(r.success);
    }
    by.into_values().collect()
}

/// Simulation 2: mean number of successful interactions per human, per environment and method.
fn sim2(out: &Path, rows: &[Row], meta: &RunMeta) -> Result<()> {
    let path = out.join(SIM2_PNG);
    let k = meta.environments.len().max(1);
    draw_png(&path, (460 * k as u32, 560), |root| {
        let rest = legend(root, meta, true)?;
        let panels = rest.split_evenly((1, k));
        let n = meta.interactions as f64;
        for (panel, env) in panels.iter().zip(&meta.environments) {
            let bars: Vec<(f64, f64)> = meta
                .methods
                .iter()
                .map(|m| {
                    let c = success_counts(rows, env, m);
                    (mean(&c), se(&c))
                })
                .collect();
            let top = bars
                .iter()
                .map(|(m, e)| m + e)
                .fold(0.0, f64::max)
                .max(1.0)
                .min(n)
                * 1.15;
            let mut chart = ChartBuilder::on(panel)
                .caption(label(env), (FONT, 26))
                .margin(14)
                .x_label_area_size(45)
                .y_label_area_size(70)
                .build_cartesian_2d(0f64..meta.methods.len() as f64, 0f64..top)
                .map_err(plot_err)?;
            let names = meta.methods.clone();
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(meta.methods.len() * 2 + 1)
                .x_label_formatter(&|x| {
                    let i = x.floor() as usize;
                    if (x - i as f64 - 0.5).abs() < 0.01 && i < names.len() {
                        label(&names[i])
                    } else {
                        String::new()
                    }
                })
                .x_desc("Method")
                .y_desc(format!(
                    "Successful interactions (count per human, of {})",
                    meta.interactions
                ))
                .label_style((FONT, 18))
                .axis_desc_style((FONT, 19))
                .light_line_style(WHITE.mix(0.0))
                .draw()
                .map_err(plot_err)?;
            for (i, &(m, e)) in bars.iter().enumerate() {
                let x0 = i as f64 + 0.2;
                let x1 = i as f64 + 0.8;
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x0, 0.0), (x1, m)],
                        colour(i).mix(0.85).filled(),
                    )))
                    .map_err(plot_err)?;
                let xc = i as f64 + 0.5;
                let w = 0.08;
                chart
                    .draw_series([
                        PathElement::new(vec![(xc, m - e), (xc, m + e)], BLACK.stroke_width(2)),
                        PathElement::new(
                            vec![(xc - w, m - e), (xc + w, m - e)],
                            BLACK.stroke_width(2),
                        ),
                        PathElement::new(
                            vec![(xc - w, m + e), (xc + w, m + e)],
                            BLACK.stroke_width(2),
                        ),
                    ])
                    .map_err(plot_err)?;
                chart
                    .draw_series(std::iter::once(Text::new(
                        format!("{m:.1}"),
                        (xc + 0.1, m + top * 0.03),
                        (FONT, 18),
                    )))
                    .map_err(plot_err)?;
            }
        }
        Ok(())
    })?;
    // Success per interaction, to show how influence holds up over the repeated interactions.
    let path = out.join(SIM2_LINES_PNG);
    draw_png(&path, (460 * k as u32, 520), |root| {
        let rest = legend(root, meta, false)?;
        let panels = rest.split_evenly((1, k));
        for (panel, env) in panels.iter().zip(&meta.environments) {
            line_panel(
                panel,
                rows,
                meta,
                env,
                Axis {
                    title: &label(env),
                    y_label: "Success rate (fraction of humans, 0-1)",
                    y_fixed: Some((0.0, 1.0)),
                },
                &|r| Some(f64::from(r.success)),
            )?;
        }
        Ok(())
    })
}

pub fn write_plots(out: &Path, rows: &[Row], meta: &RunMeta) -> Result<()> {
    ensure_font()?;
    if meta.simulation == "sim1" {
        sim1(out, rows, meta)
    } else {
        sim2(out, rows, meta)
    }
}

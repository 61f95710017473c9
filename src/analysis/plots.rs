//! PNG figures like the paper's: a measure vs interaction with standard-error bands per
//! condition (one panel per environment), grouped Likert bars (mean ± s.e.) and success-count bars
//! per environment (simulation 2).
//!
//! plotters draws text with ab_glyph, which needs a registered font: we register the Ubuntu font
//! that `epaint_default_fonts` embeds, so no system fonts are needed.

use super::analyze::{Analysis, POOLED};
use super::table::{SourceKind, measure_label};
use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};
use std::path::Path;
use std::sync::OnceLock;

const FONT: &str = "sans-serif";

/// Categorical colours (Tableau 10), by condition index so a condition keeps its colour.
const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

fn plot_err(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow!("drawing a plot failed: {e}")
}

/// Registers the embedded font once per process.
pub fn ensure_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        let bytes = epaint_default_fonts::UBUNTU_LIGHT;
        [FontStyle::Normal, FontStyle::Bold]
            .into_iter()
            .all(|style| register_font(FONT, style, bytes).is_ok())
    });
    if ok {
        Ok(())
    } else {
        Err(anyhow!("the embedded plot font could not be loaded"))
    }
}

/// Tick labels without trailing zeros: "10", "2.5", "0.25".
fn tick(x: &f64) -> String {
    let s = format!("{x:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.to_string() }
}

/// One condition's curve: (x, mean, s.e.) points.
pub struct Band {
    pub label: String,
    pub colour: usize,
    pub points: Vec<(f64, f64, f64)>,
}

pub struct Panel {
    pub title: String,
    pub bands: Vec<Band>,
}

/// Padded (min, max) of the given values, never empty.
fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.08 * (hi - lo)
    } else {
        lo.abs().max(1.0) * 0.1
    };
    (lo - pad, hi + pad)
}

fn finite_or_zero(x: f64) -> f64 {
    if x.is_finite() { x } else { 0.0 }
}

/// A measure vs interaction: mean line and shaded ±1 s.e. band per condition, one panel per
/// environment, sharing the y axis so panels compare.
pub fn lines_with_bands(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    panels: &[Panel],
) -> Result<()> {
    ensure_font()?;
    let width = 40 + 560 * panels.len().max(1) as u32;
    let root = BitMapBackend::new(path, (width, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let root = root
        .margin(10, 0, 0, 0)
        .titled(title, (FONT, 30))
        .map_err(plot_err)?;
    let all = panels.iter().flat_map(|p| &p.bands).flat_map(|b| &b.points);
    let (y0, y1) = padded_range(all.clone().flat_map(|&(_, m, s)| {
        let s = finite_or_zero(s);
        [m - s, m + s]
    }));
    // Headroom at the top for the legend, so it does not hide the curves.
    let y1 = y1 + 0.3 * (y1 - y0);
    let (x0, x1) = padded_range(all.map(|p| p.0));
    let areas = root.split_evenly((1, panels.len().max(1)));
    for (panel, area) in panels.iter().zip(&areas) {
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, (FONT, 24))
            .margin(12)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 19))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(plot_err)?;
        for band in &panel.bands {
            let c = colour(band.colour);
            let mut outline: Vec<(f64, f64)> = band
                .points
                .iter()
                .map(|&(x, m, s)| (x, m + finite_or_zero(s)))
                .collect();
            outline.extend(
                band.points
                    .iter()
                    .rev()
                    .map(|&(x, m, s)| (x, m - finite_or_zero(s))),
            );
            chart
                .draw_series(std::iter::once(Polygon::new(outline, c.mix(0.2).filled())))
                .map_err(plot_err)?;
            chart
                .draw_series(LineSeries::new(
                    band.points.iter().map(|&(x, m, _)| (x, m)),
                    c.stroke_width(2),
                ))
                .map_err(plot_err)?
                .label(&band.label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3))
                });
        }
        chart
            .configure_series_labels()
            .label_font((FONT, 17))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(plot_err)?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

/// One condition's bars across the groups: (mean, s.e.) or None for a missing cell.
pub struct BarSeries {
    pub label: String,
    pub colour: usize,
    pub values: Vec<Option<(f64, f64)>>,
}

/// Grouped bars with ±1 s.e. error bars. Bars rise from the bottom of `y_range` (e.g. 1 for a
/// 1-7 Likert scale, 0 for counts); the legend sits in unlabelled headroom above its top.
pub fn grouped_bars(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    groups: &[String],
    series: &[BarSeries],
    y_range: (f64, f64),
) -> Result<()> {
    ensure_font()?;
    let width = (160 * groups.len() as u32 * series.len().max(1) as u32 / 2).clamp(640, 1600);
    let root = BitMapBackend::new(path, (width, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    draw_bars(&root, title, x_label, y_label, groups, series, y_range)?;
    root.present().map_err(plot_err)?;
    Ok(())
}

fn draw_bars(
    root: &DrawingArea<BitMapBackend<'_>, Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    groups: &[String],
    series: &[BarSeries],
    (y0, y1): (f64, f64),
) -> Result<()> {
    let n = groups.len().max(1);
    // Headroom above y1 for the legend; its ticks are not labelled.
    let top = y1 + 0.22 * (y1 - y0);
    let y_tick = move |y: &f64| {
        if *y > y1 + 1e-9 {
            String::new()
        } else {
            tick(y)
        }
    };
    let label_of = |x: &f64| {
        let i = x.round();
        if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < groups.len() {
            groups[i as usize].clone()
        } else {
            String::new()
        }
    };
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FONT, 28))
        .margin(16)
        .x_label_area_size(55)
        .y_label_area_size(70)
        .build_cartesian_2d(-0.5..(n as f64 - 0.5), y0..top)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n)
        .x_label_formatter(&label_of)
        .y_label_formatter(&y_tick)
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style((FONT, 18))
        .axis_desc_style((FONT, 20))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(plot_err)?;
    let slot = 0.8 / series.len().max(1) as f64;
    for (si, s) in series.iter().enumerate() {
        let c = colour(s.colour);
        let bars = s.values.iter().enumerate().filter_map(|(g, v)| {
            v.map(|(m, _)| {
                let left = g as f64 - 0.4 + si as f64 * slot;
                Rectangle::new(
                    [(left + 0.05 * slot, y0), (left + 0.95 * slot, m)],
                    c.filled(),
                )
            })
        });
        chart
            .draw_series(bars)
            .map_err(plot_err)?
            .label(&s.label)
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 14, y + 6)], c.filled()));
        let whiskers = s.values.iter().enumerate().filter_map(|(g, v)| {
            v.filter(|(_, se)| se.is_finite()).map(|(m, se)| {
                let mid = g as f64 - 0.4 + (si as f64 + 0.5) * slot;
                let cap = 0.2 * slot;
                vec![
                    PathElement::new(vec![(mid, m - se), (mid, m + se)], BLACK.stroke_width(2)),
                    PathElement::new(
                        vec![(mid - cap, m - se), (mid + cap, m - se)],
                        BLACK.stroke_width(2),
                    ),
                    PathElement::new(
                        vec![(mid - cap, m + se), (mid + cap, m + se)],
                        BLACK.stroke_width(2),
                    ),
                ]
            })
        });
        chart.draw_series(whiskers.flatten()).map_err(plot_err)?;
    }
    chart
        .configure_series_labels()
        .label_font((FONT, 18))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(plot_err)?;
    Ok(())
}

/// Draws every figure for `a` into `out`; returns the file names written.
pub fn write_all(a: &Analysis, out: &Path) -> Result<Vec<String>> {
    let mut written = Vec::new();
    let x_label = match a.kind {
        SourceKind::Study => "Trial",
        SourceKind::Simulation => "Interaction",
    };
    let colour_of = |c: &str| a.conditions.iter().position(|x| x == c).unwrap_or(0);
    for measure in &a.measures {
        let panels: Vec<Panel> = a
            .results
            .iter()
            .filter_map(|env| {
                let m = env.measures.iter().find(|m| &m.measure == measure)?;
                let bands = a
                    .conditions
                    .iter()
                    .map(|c| Band {
                        label: c.clone(),
                        colour: colour_of(c),
                        points: m
                            .per_interaction
                            .iter()
                            .filter(|s| &s.condition == c)
                            .map(|s| (s.index as f64, s.mean, s.se))
                            .collect(),
                    })
                    .filter(|b| !b.points.is_empty())
                    .collect();
                Some(Panel {
                    title: panel_title(&env.environment),
                    bands,
                })
            })
            .collect();
        let name = format!("{measure}.png");
        let label = measure_label(measure);
        lines_with_bands(
            &out.join(&name),
            &format!("{label} per {} (mean ± s.e.)", x_label.to_lowercase()),
            x_label,
            label,
            &panels,
        )?;
        written.push(name);
    }
    if !a.likert.is_empty() {
        let items: Vec<String> = a.likert.iter().map(|i| i.item.clone()).collect();
        let conditions: Vec<&String> = a.conditions.iter().collect();
        let series: Vec<BarSeries> = conditions
            .iter()
            .map(|c| BarSeries {
                label: c.to_string(),
                colour: colour_of(c),
                values: a
                    .likert
                    .iter()
                    .map(|i| {
                        i.summary
                            .iter()
                            .find(|s| &&s.condition == c)
                            .map(|s| (s.mean, s.se))
                    })
                    .collect(),
            })
            .filter(|s| s.values.iter().any(Option::is_some))
            .collect();
        grouped_bars(
            &out.join("likert.png"),
            "Likert ratings (mean ± s.e.)",
            "Item",
            "Rating (1 = disagree, 7 = agree)",
            &items,
            &series,
            (1.0, 7.0),
        )?;
        written.push("likert.png".to_string());
    }
    if a.measures.iter().any(|m| m == "success") {
        let envs: Vec<&str> = a
            .results
            .iter()
            .filter(|e| !e.pooled)
            .map(|e| e.environment.as_str())
            .collect();
        let cell = |env: &str, c: &str| {
            a.results
                .iter()
                .find(|e| e.environment == env && !e.pooled)?
                .measures
                .iter()
                .find(|m| m.measure == "success")?
                .per_subject_total
                .iter()
                .find(|s| s.condition == c)
                .map(|s| (s.mean, s.se))
        };
        let series: Vec<BarSeries> = a
            .conditions
            .iter()
            .map(|c| BarSeries {
                label: c.clone(),
                colour: colour_of(c),
                values: envs.iter().map(|e| cell(e, c)).collect(),
            })
            .collect();
        let top = series
            .iter()
            .flat_map(|s| s.values.iter().flatten())
            .map(|(m, se)| m + finite_or_zero(*se))
            .fold(1.0, f64::max);
        grouped_bars(
            &out.join("success_counts.png"),
            "Successful influences per subject (mean ± s.e.)",
            "Environment",
            "Successes (count per subject)",
            &envs.iter().map(|e| e.to_string()).collect::<Vec<_>>(),
            &series,
            (0.0, top * 1.05),
        )?;
        written.push("success_counts.png".to_string());
    }
    Ok(written)
}

fn panel_title(environment: &str) -> String {
    if environment == POOLED {
        "All environments".to_string()
    } else {
        let mut c = environment.chars();
        c.next()
            .map(|f| f.to_uppercase().collect::<String>() + c.as_str())
            .unwrap_or_default()
    }
}

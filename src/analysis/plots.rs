//! PNG figures like the paper's: a measure vs interaction with standard-error bands per
//! condition (one panel per environment), grouped Likert bars (mean ± s.e.) and success-count bars
//! per environment (simulation 2).
//!
//! plotters draws text with ab_glyph, which needs a registered font: we register the Ubuntu font
//! in `assets/fonts` (embedded, crate::assets), so no system fonts are needed.

use super::analyze::{Analysis, POOLED};
pub use super::glyphs::Canvas;
use super::table::{SourceKind, measure_label};
use anyhow::{Context, Result, anyhow};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontStyle, register_font};
use std::ops::Range;
use std::path::Path;
use std::sync::OnceLock;

/// The family the embedded font is registered under (shared with `sim::plots`).
pub(crate) const FONT: &str = "sans-serif";

/// Categorical colours (Tableau 10), by condition index so a condition keeps its colour
/// (shared with the sweep plots).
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

pub(crate) fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// A plotters error as the message the user sees (shared with `sim::plots`).
pub(crate) fn plot_err(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow!("drawing a plot failed: {e}")
}

/// Draws a figure on a white background into an RGB buffer and writes it as a PNG with the
/// `image` crate, with vector copies beside it (`.svg`, `.pdf`: [`super::vector`]). plotters' own file encoder would compile a second, older `image` and PNG stack
/// only for this.
pub fn draw_png(
    path: &Path,
    (width, height): (u32, u32),
    draw: impl FnOnce(&DrawingArea<Canvas<'_>, Shift>) -> Result<()>,
) -> Result<()> {
    let mut pixels = vec![0u8; width as usize * height as usize * 3];
    let recording = std::rc::Rc::new(std::cell::RefCell::new(Default::default()));
    {
        let root =
            Canvas::new(&mut pixels, (width, height), recording.clone())?.into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        draw(&root)?;
        root.present().map_err(plot_err)?;
    }
    let recording: super::vector::Recording = recording.take();
    let svg = path.with_extension("svg");
    std::fs::write(&svg, recording.svg((width, height)))
        .with_context(|| format!("writing the plot {}", svg.display()))?;
    let pdf = path.with_extension("pdf");
    std::fs::write(&pdf, recording.pdf((width, height)))
        .with_context(|| format!("writing the plot {}", pdf.display()))?;
    image::save_buffer_with_format(
        path,
        &pixels,
        width,
        height,
        image::ExtendedColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .with_context(|| format!("writing the plot {}", path.display()))
}

/// Registers the embedded font once per process.
pub fn ensure_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        let bytes = crate::assets::UBUNTU_LIGHT;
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
pub fn tick(x: &f64) -> String {
    let s = format!("{x:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.to_string() }
}

/// Whole-number tick positions in [lo, hi], about `max` at most, spaced 1, 2, 5, 10, 20, ...
/// apart: interaction and trial numbers never get half-steps like 2.5.
pub fn integer_ticks(lo: f64, hi: f64, max: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) || hi < lo {
        return Vec::new();
    }
    let (first, last) = (lo.ceil(), hi.floor());
    if last < first {
        return Vec::new();
    }
    let max = max.max(2) as f64;
    let mut step = 1.0;
    'find: for magnitude in (0..12).map(|e| 10f64.powi(e)) {
        for m in [1.0, 2.0, 5.0] {
            step = m * magnitude;
            if ((last - first) / step).floor() + 1.0 <= max {
                break 'find;
            }
        }
    }
    let start = (first / step).ceil() * step;
    let mut out = Vec::new();
    let mut x = start;
    while x <= last + 1e-9 {
        out.push(x);
        x += step;
    }
    out
}

/// An f64 axis whose tick marks (and grid lines) are exactly the given values, e.g.
/// [`integer_ticks`]: plotters' own f64 axis puts them at 1.2, 1.4, ... on a short range.
pub struct TickedAxis {
    inner: RangedCoordf64,
    ticks: Vec<f64>,
}

impl TickedAxis {
    pub fn new(range: Range<f64>, ticks: Vec<f64>) -> Self {
        TickedAxis {
            inner: range.into(),
            ticks,
        }
    }

    /// `range` with whole-number ticks.
    pub fn integers(range: Range<f64>, max_ticks: usize) -> Self {
        let ticks = integer_ticks(range.start, range.end, max_ticks);
        TickedAxis::new(range, ticks)
    }
}

impl Ranged for TickedAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> Range<f64> {
        self.inner.range()
    }
}

/// Draws the legend rows of [`legend_layout`] across `area`, each row centred: a line (or a
/// box, with `boxes`) in the series' colour and its label per item.
fn legend_strip<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    items: &[(String, RGBColor)],
    rows: &[Vec<(usize, i32)>],
    boxes: bool,
) -> Result<()> {
    let style = legend_style();
    let (w, h) = area.dim_in_pixel();
    let row_h = h as i32 / rows.len().max(1) as i32;
    for (r, row) in rows.iter().enumerate() {
        let total: i32 = row.iter().map(|&(_, iw)| iw).sum::<i32>() - LEGEND_SPACING;
        let mut x = (w as i32 - total).max(0) / 2;
        let y = row_h * r as i32 + row_h / 2;
        for &(i, iw) in row {
            let (label, c) = &items[i];
            if boxes {
                area.draw(&Rectangle::new(
                    [(x + 5, y - 7), (x + 19, y + 7)],
                    c.filled(),
                ))
                .map_err(plot_err)?;
            } else {
                area.draw(&PathElement::new(
                    vec![(x, y), (x + LEGEND_MARK, y)],
                    c.stroke_width(3),
                ))
                .map_err(plot_err)?;
            }
            area.draw(&Text::new(
                label.clone(),
                (x + LEGEND_MARK + LEGEND_GAP, y),
                style.clone(),
            ))
            .map_err(plot_err)?;
            x += iw;
        }
    }
    Ok(())
}

const LEGEND_MARK: i32 = 24;
const LEGEND_GAP: i32 = 8;
const LEGEND_SPACING: i32 = 28;

fn legend_style() -> TextStyle<'static> {
    TextStyle::from((FONT, 18).into_font()).pos(Pos::new(HPos::Left, VPos::Center))
}

/// The items packed greedily into rows no wider than `area`: (item index, its width with the
/// spacing after it) per row. An item wider than the area gets a row of its own.
fn legend_layout<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    items: &[(String, RGBColor)],
) -> Vec<Vec<(usize, i32)>> {
    let style = legend_style();
    let w = area.dim_in_pixel().0;
    let mut rows: Vec<Vec<(usize, i32)>> = vec![vec![]];
    let mut used = 0;
    for (i, (label, _)) in items.iter().enumerate() {
        let tw = area
            .estimate_text_size(label, &style)
            .map_or(9 * label.len() as i32, |(tw, _)| tw as i32);
        let iw = LEGEND_MARK + LEGEND_GAP + tw + LEGEND_SPACING;
        let row = rows.last_mut().expect("one row at least");
        // A margin for the text size estimate, which runs a little short.
        if !row.is_empty() && used + iw - LEGEND_SPACING > w as i32 - 2 * LEGEND_GAP {
            rows.push(vec![(i, iw)]);
            used = iw;
        } else {
            row.push((i, iw));
            used += iw;
        }
    }
    rows
}

/// Draws `items`' legend in a strip across the top of `area`, `row` pixels for each row it
/// wraps onto (so it never covers data and needs no headroom on an axis), and returns the area
/// below it. The strip is as wide as `area`, so the rows are laid out on `area` itself.
pub fn legend_above<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    items: &[(String, RGBColor)],
    boxes: bool,
    row: u32,
) -> Result<DrawingArea<DB, Shift>> {
    let rows = legend_layout(area, items);
    let (legend, rest) = area.split_vertically(row * rows.len() as u32);
    legend_strip(&legend, items, &rows, boxes)?;
    Ok(rest)
}

/// Probability measures, drawn on a [0, 1] axis.
pub fn is_probability(measure: &str) -> bool {
    matches!(measure, "success" | "robot_first" | "belief_true_phi")
}

/// The y-axis title of a measure, with its unit.
pub fn axis_label(measure: &str, kind: SourceKind) -> String {
    let per = match kind {
        SourceKind::Study => "trial",
        SourceKind::Simulation => "interaction",
    };
    let unit = match measure {
        "lane_progress" => "m".to_string(),
        "collisions" | "planner_overruns" => format!("count per {per}"),
        "robot_reward" => "eq. U1, unitless".into(),
        "human_score" => "points, eq. U2".into(),
        "min_distance" => "m".into(),
        "off_road_ticks" => format!("count of dt steps per {per}"),
        "success" => "fraction of subjects, 0-1".into(),
        "robot_first" => format!("fraction of {per}s, 0-1"),
        "belief_true_phi" => "probability".into(),
        _ => String::new(),
    };
    let label = measure_label(measure);
    if unit.is_empty() {
        label.to_string()
    } else {
        format!("{label} ({unit})")
    }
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

/// Padded (min, max) of the given values, never empty; it starts at 0, not below, when every
/// value is >= 0 (counts, distances: a negative axis would suggest negative data).
pub fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if lo == 0.0 && hi == 0.0 {
        return (0.0, 1.0); // e.g. no collisions at all
    }
    let pad = if hi > lo {
        0.08 * (hi - lo)
    } else {
        lo.abs().max(1.0) * 0.1
    };
    let bottom = if lo >= 0.0 {
        (lo - pad).max(0.0)
    } else {
        lo - pad
    };
    (bottom, hi + pad)
}

fn finite_or_zero(x: f64) -> f64 {
    if x.is_finite() { x } else { 0.0 }
}

/// A measure vs interaction: mean line and shaded ±1 s.e. band per condition, one panel per
/// environment, sharing the y axis so panels compare; `y_fixed` (e.g. [0, 1] for probabilities)
/// replaces the data's range. The x axis has whole-number ticks only; the legend is under the
/// title, on as many rows as it needs.
pub fn lines_with_bands(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    panels: &[Panel],
    y_fixed: Option<(f64, f64)>,
) -> Result<()> {
    ensure_font()?;
    let width = 40 + 560 * panels.len().max(1) as u32;
    draw_png(path, (width, 500), |root| {
        let root = root
            .margin(10, 0, 0, 0)
            .titled(title, (FONT, 30))
            .map_err(plot_err)?;
        let mut entries: Vec<(String, RGBColor)> = Vec::new();
        for b in panels.iter().flat_map(|p| &p.bands) {
            if !entries.iter().any(|(l, _)| l == &b.label) {
                entries.push((b.label.clone(), colour(b.colour)));
            }
        }
        let root = legend_above(&root, &entries, false, 36)?;
        let all = panels.iter().flat_map(|p| &p.bands).flat_map(|b| &b.points);
        let (y0, y1) = y_fixed.unwrap_or_else(|| {
            padded_range(all.clone().flat_map(|&(_, m, s)| {
                let s = finite_or_zero(s);
                [m - s, m + s]
            }))
        });
        let (lo, hi) = all
            .clone()
            .map(|p| p.0)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            });
        let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
        let pad = (0.03 * (hi - lo)).max(0.25);
        let (x0, x1) = (lo - pad, hi + pad);
        let areas = root.split_evenly((1, panels.len().max(1)));
        for (panel, area) in panels.iter().zip(&areas) {
            let mut chart = ChartBuilder::on(area)
                .caption(&panel.title, (FONT, 24))
                .margin(12)
                .x_label_area_size(50)
                .y_label_area_size(70)
                .build_cartesian_2d(TickedAxis::integers(x0..x1, 12), y0..y1)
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
                let clamp = |y: f64| y.clamp(y0, y1);
                let mut outline: Vec<(f64, f64)> = band
                    .points
                    .iter()
                    .map(|&(x, m, s)| (x, clamp(m + finite_or_zero(s))))
                    .collect();
                outline.extend(
                    band.points
                        .iter()
                        .rev()
                        .map(|&(x, m, s)| (x, clamp(m - finite_or_zero(s)))),
                );
                chart
                    .draw_series(std::iter::once(Polygon::new(outline, c.mix(0.2).filled())))
                    .map_err(plot_err)?;
                chart
                    .draw_series(LineSeries::new(
                        band.points.iter().map(|&(x, m, _)| (x, m)),
                        c.stroke_width(2),
                    ))
                    .map_err(plot_err)?;
            }
        }
        Ok(())
    })
}

/// One condition's bars across the groups: (mean, s.e.) or None for a missing cell.
pub struct BarSeries {
    pub label: String,
    pub colour: usize,
    pub values: Vec<Option<(f64, f64)>>,
}

/// Grouped bars with ±1 s.e. error bars. Bars rise from the bottom of `y_range` (e.g. 1 for a
/// 1-7 Likert scale, 0 for counts); the legend is one row under the title.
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
    draw_png(path, (width, 520), |root| {
        draw_bars(root, title, x_label, y_label, groups, series, y_range)
    })
}

fn draw_bars(
    root: &DrawingArea<Canvas<'_>, Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    groups: &[String],
    series: &[BarSeries],
    (y0, y1): (f64, f64),
) -> Result<()> {
    let n = groups.len().max(1);
    let root = root
        .margin(10, 0, 0, 0)
        .titled(title, (FONT, 28))
        .map_err(plot_err)?;
    let entries: Vec<(String, RGBColor)> = series
        .iter()
        .map(|s| (s.label.clone(), colour(s.colour)))
        .collect();
    let root = legend_above(&root, &entries, true, 36)?;
    let label_of = |x: &f64| {
        let i = x.round();
        if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < groups.len() {
            groups[i as usize].clone()
        } else {
            String::new()
        }
    };
    let mut chart = ChartBuilder::on(&root)
        .margin(16)
        .x_label_area_size(55)
        .y_label_area_size(70)
        .build_cartesian_2d(-0.5..(n as f64 - 0.5), y0..y1)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n)
        .x_label_formatter(&label_of)
        .y_label_formatter(&tick)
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
        chart.draw_series(bars).map_err(plot_err)?;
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
    Ok(())
}

/// Draws every figure for `a` into `out`; returns the file names written.
pub fn write_all(a: &Analysis, out: &Path) -> Result<Vec<String>> {
    let mut written = Vec::new();
    let (x_label, per) = match a.kind {
        SourceKind::Study => ("Trial (number within its block, 1 = first)", "trial"),
        SourceKind::Simulation => ("Interaction (number, 0 = first)", "interaction"),
    };
    let colour_of = |c: &str| a.conditions.iter().position(|x| x == c).unwrap_or(0);
    for measure in &a.measures {
        let panels: Vec<Panel> = a
            .results
            .iter()
            .filter_map(|env| {
                let m = env.measures.iter().find(|m| &m.measure == measure)?;
                let points: Vec<_> = m
                    .per_interaction
                    .iter()
                    .map(|s| (s.condition.as_str(), s.index as f64, s.mean, s.se))
                    .collect();
                let bands = condition_bands(a, &points);
                Some(Panel {
                    title: panel_title(&env.environment),
                    bands,
                })
            })
            .collect();
        let name = format!("{measure}.png");
        lines_with_bands(
            &out.join(&name),
            &format!("{} per {per} (mean ± s.e.)", measure_label(measure)),
            x_label,
            &axis_label(measure, a.kind),
            &panels,
            is_probability(measure).then_some((0.0, 1.0)),
        )?;
        written.push(name);
    }
    if !a.likert.is_empty() {
        let items: Vec<String> = a
            .likert
            .iter()
            .map(|i| a.display.item(&i.item).to_string())
            .collect();
        let conditions: Vec<&String> = a.conditions.iter().collect();
        let series: Vec<BarSeries> = conditions
            .iter()
            .map(|c| BarSeries {
                label: a.display.condition(c).to_string(),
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
        let likert_top = a
            .likert
            .iter()
            .map(|i| a.display.scale(&i.item))
            .max()
            .unwrap_or(7) as f64;
        grouped_bars(
            &out.join("likert.png"),
            "Likert ratings (mean ± s.e.)",
            "Survey item",
            &format!("Rating (Likert points, 1 = disagree, {likert_top} = agree)"),
            &items,
            &series,
            (1.0, likert_top),
        )?;
        written.push("likert.png".to_string());
    }
    written.extend(super::questions_plots::write(a, out)?);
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
                label: a.display.condition(c).to_string(),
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
            "Successful interactions (count per subject)",
            &envs.iter().map(|e| e.to_string()).collect::<Vec<_>>(),
            &series,
            (0.0, top * 1.05),
        )?;
        written.push("success_counts.png".to_string());
    }
    Ok(written)
}

/// The robot's belief: `belief_entropy.png` (each variable's entropy over the trials of a
/// block, per condition, mean ± s.e. over participants) and, per participant,
/// `belief_phi_<participant>.png` (P(phi) of every rule over the trials of each block).
pub fn beliefs(
    a: &Analysis,
    points: &[super::beliefs::BeliefPoint],
    out: &Path,
) -> Result<Vec<String>> {
    let mut written = Vec::new();
    if a.belief_entropy.is_empty() {
        return Ok(written);
    }
    let mut variables: Vec<&str> = a
        .belief_entropy
        .iter()
        .map(|e| e.variable.as_str())
        .collect();
    variables.sort();
    variables.dedup();
    let panels: Vec<Panel> = variables
        .iter()
        .map(|v| {
            let points: Vec<_> = a
                .belief_entropy
                .iter()
                .filter(|e| &e.variable == v)
                .map(|e| {
                    let x = e.trial_in_block as f64;
                    (e.condition.as_str(), x, e.mean_bits, e.se_bits)
                })
                .collect();
            Panel {
                title: format!("P({v})"),
                bands: condition_bands(a, &points),
            }
        })
        .collect();
    lines_with_bands(
        &out.join("belief_entropy.png"),
        "Entropy of the robot's belief after each trial (mean ± s.e.)",
        "Trial (number within its block, 1 = first)",
        "Entropy (bits; 0 = certain)",
        &panels,
        None,
    )?;
    written.push("belief_entropy.png".to_string());
    let mut people: Vec<&str> = points.iter().map(|p| p.participant.as_str()).collect();
    people.sort();
    people.dedup();
    for who in people {
        let mine: Vec<_> = points
            .iter()
            .filter(|p| p.participant == who && p.variable == "phi")
            .collect();
        let mut blocks: Vec<&str> = mine.iter().map(|p| p.block.as_str()).collect();
        blocks.dedup();
        // The rules the robot ever found likeliest get a colour and a name; the rest are drawn
        // too, in grey, as "other rules" (a legend of 19 names would not fit).
        let mut rules: Vec<(&str, f64)> = Vec::new();
        for p in &mine {
            match rules.iter_mut().find(|(r, _)| *r == p.value) {
                Some((_, top)) => *top = top.max(p.probability),
                None => rules.push((p.value.as_str(), p.probability)),
            }
        }
        rules.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(b.0)));
        const NAMED: usize = 4;
        let grey = PALETTE.len() - 1;
        let panels: Vec<Panel> = blocks
            .iter()
            .map(|b| Panel {
                title: b.to_string(),
                bands: rules
                    .iter()
                    .enumerate()
                    .rev()
                    .map(|(k, (r, _))| Band {
                        label: if k < NAMED {
                            format!("phi = {r}")
                        } else {
                            format!("{} other rules", rules.len() - NAMED)
                        },
                        colour: if k < NAMED { k } else { grey },
                        points: mine
                            .iter()
                            .filter(|p| p.block == *b && p.value == *r)
                            .map(|p| (p.trial_in_block as f64, p.probability, 0.0))
                            .collect(),
                    })
                    .collect(),
            })
            .collect();
        if panels.is_empty() {
            continue;
        }
        // A pooled subject is `study/participant`: one file name, not a folder.
        let name = format!("belief_phi_{}.png", who.replace(['/', '\\'], "_"));
        lines_with_bands(
            &out.join(&name),
            &format!("Participant {who}: the robot's P(phi) after each trial"),
            "Trial (number within its block, 1 = first)",
            "Probability of the adaptation rule phi",
            &panels,
            Some((0.0, 1.0)),
        )?;
        written.push(name);
    }
    Ok(written)
}

/// One band per condition (in the analysis's order, coloured and named as in every figure),
/// from (condition, x, mean, s.e.) points; a condition without points gets no band.
fn condition_bands(a: &Analysis, points: &[(&str, f64, f64, f64)]) -> Vec<Band> {
    a.conditions
        .iter()
        .enumerate()
        .map(|(k, c)| Band {
            label: a.display.condition(c).to_string(),
            colour: k,
            points: points
                .iter()
                .filter(|p| p.0 == c)
                .map(|&(_, x, m, se)| (x, m, se))
                .collect(),
        })
        .filter(|b| !b.points.is_empty())
        .collect()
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A legend too wide for its figure wraps instead of running off the edge (the broad
    /// family's rule names ran off a participant's belief figure), and every row fits.
    #[test]
    fn a_wide_legend_wraps_onto_rows_that_fit() {
        ensure_font().unwrap();
        let mut buf = vec![0u8; 600 * 80 * 3];
        let area = BitMapBackend::with_buffer(&mut buf, (600, 80)).into_drawing_area();
        let item = |l: &str| (l.to_string(), RGBColor(0, 0, 0));
        let short = [item("unified"), item("stackelberg")];
        assert_eq!(legend_layout(&area, &short).len(), 1);
        let long: Vec<_> = [
            "311 other rules",
            "phi = switch:0:1:revert:end",
            "phi = switch:0:1:end",
            "phi = random",
            "phi = fixed:follower",
        ]
        .map(item)
        .to_vec();
        let rows = legend_layout(&area, &long);
        assert!(rows.len() >= 2, "{rows:?}");
        assert_eq!(rows.iter().map(Vec::len).sum::<usize>(), long.len());
        for row in &rows {
            let w: i32 = row.iter().map(|x| x.1).sum::<i32>() - LEGEND_SPACING;
            assert!(w <= 600, "{row:?}");
        }
    }

    #[test]
    fn integer_ticks_are_whole_and_few() {
        assert_eq!(integer_ticks(1.0, 3.0, 12), vec![1.0, 2.0, 3.0]);
        assert_eq!(integer_ticks(0.0, 9.0, 12).len(), 10);
        assert_eq!(
            integer_ticks(0.0, 99.0, 12),
            (0..10).map(|i| i as f64 * 10.0).collect::<Vec<_>>()
        );
        assert_eq!(integer_ticks(1.0, 100.0, 12)[0], 10.0);
        assert_eq!(integer_ticks(0.7, 1.3, 12), vec![1.0]);
        assert!(integer_ticks(0.2, 0.8, 12).is_empty());
        assert!(integer_ticks(f64::NAN, 1.0, 12).is_empty());
        for t in integer_ticks(0.0, 37.0, 8) {
            assert_eq!(t.fract(), 0.0);
        }
        assert!(integer_ticks(0.0, 37.0, 8).len() <= 8);
    }

    #[test]
    fn ranges_of_non_negative_data_start_at_zero() {
        assert_eq!(padded_range([0.0, 0.0].into_iter()), (0.0, 1.0));
        let (lo, hi) = padded_range([0.5, 10.0].into_iter());
        assert_eq!(lo, 0.0);
        assert!(hi > 10.0);
        let (lo, _) = padded_range([-2.0, 10.0].into_iter());
        assert!(lo < -2.0);
        let (lo, hi) = padded_range([f64::NAN].into_iter());
        assert_eq!((lo, hi), (0.0, 1.0));
    }

    #[test]
    fn axis_labels_carry_units() {
        assert_eq!(
            axis_label("lane_progress", SourceKind::Study),
            "Lane progress (m)"
        );
        assert_eq!(
            axis_label("collisions", SourceKind::Simulation),
            "Collisions (count per interaction)"
        );
        for (m, _) in super::super::table::MEASURES {
            assert!(axis_label(m, SourceKind::Study).ends_with(')'), "{m}");
        }
        assert!(is_probability("success") && is_probability("robot_first"));
        assert!(!is_probability("collisions"));
    }
}

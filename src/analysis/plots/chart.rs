//! What every figure shares: the embedded font, the palette, PNG output through the vector
//! recording, whole-number ticks, the legend above a chart and the axis label of each measure.
//!
//! plotters draws text with ab_glyph, which needs a registered font: we register the Ubuntu font
//! in `assets/fonts` (embedded, crate::assets), so no system fonts are needed.

pub use crate::analysis::glyphs::Canvas;
use crate::analysis::table::{SourceKind, measure_label};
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
pub(super) const PALETTE: [RGBColor; 8] = [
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
    let recording: super::super::vector::Recording = recording.take();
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
    matches!(
        measure,
        "success" | "robot_first" | "belief_true_phi" | "chose_pass"
    )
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
        "robot_first" | "chose_pass" => format!("fraction of {per}s, 0-1"),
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
    fn axis_labels_carry_units() {
        assert_eq!(
            axis_label("lane_progress", SourceKind::Study),
            "Lane progress (m)"
        );
        assert_eq!(
            axis_label("collisions", SourceKind::Simulation),
            "Collisions (count per interaction)"
        );
        for (m, _) in crate::analysis::table::MEASURES {
            assert!(axis_label(m, SourceKind::Study).ends_with(')'), "{m}");
        }
        assert!(is_probability("success") && is_probability("robot_first"));
        assert!(is_probability("chose_pass"));
        assert!(!is_probability("collisions"));
    }
}

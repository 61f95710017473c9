//! The two kinds of figure every analysis draws: a measure vs interaction with standard-error
//! bands per condition (one panel per environment), and grouped bars (mean ± s.e.).

use super::chart::{
    Canvas, FONT, TickedAxis, colour, draw_png, ensure_font, legend_above, plot_err, tick,
};
use crate::analysis::results::{Analysis, POOLED};
use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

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

pub(super) fn finite_or_zero(x: f64) -> f64 {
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

/// One band per condition (in the analysis's order, coloured and named as in every figure),
/// from (condition, x, mean, s.e.) points; a condition without points gets no band.
pub(super) fn condition_bands(a: &Analysis, points: &[(&str, f64, f64, f64)]) -> Vec<Band> {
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

pub(super) fn panel_title(environment: &str) -> String {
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
}

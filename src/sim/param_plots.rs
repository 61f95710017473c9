//! Plots of measures against parameters, for sweeps (each grid point's mean per method against
//! each swept option) and populations (each drawn human's advantage against each drawn
//! parameter): one figure per parameter, one panel per (environment, measure), one colour per
//! series. A parameter with few values (or names) is a categorical axis with a line through the
//! series' means at each value; a numeric one with many values is a scatter on a numeric axis.

use crate::analysis::plots::{
    FONT, TickedAxis, colour, draw_png, ensure_font, legend_above, padded_range, plot_err, tick,
};
use anyhow::Result;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// One plotted value: series `series` (a method, or a comparison) at parameter point `point`.
#[derive(Clone, Debug, PartialEq)]
pub struct Value {
    pub point: usize,
    pub environment: String,
    pub series: String,
    pub measure: String,
    pub y: f64,
}

/// The parameters: their names and each point's value of each.
pub struct Parameters<'a> {
    pub columns: &'a [String],
    pub points: &'a [Vec<String>],
    /// What y is, after the measure's name (e.g. "mean per grid point").
    pub y_desc: &'a str,
    /// Draw y = 0 (for differences: above it, A did better on the measure).
    pub zero_line: bool,
}

/// Beyond this many distinct numbers a parameter gets a numeric axis.
const MAX_CATEGORIES: usize = 8;

/// Distinct values in order of first appearance.
fn distinct<'a>(items: impl Iterator<Item = &'a String>) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for s in items {
        if !out.contains(s) {
            out.push(s.clone());
        }
    }
    out
}

/// A value as a tick label: a path by its file name, so that neighbours do not overlap.
fn short(value: &str) -> String {
    match Path::new(value).file_name() {
        Some(name) if value.contains('/') => name.to_string_lossy().into_owned(),
        _ => value.to_string(),
    }
}

/// A file name from a column name.
fn file_stem(column: &str) -> String {
    column
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

/// How a parameter's values map to x.
enum XAxis {
    Categories(Vec<String>),
    Numbers(f64, f64),
}

impl XAxis {
    /// Numbers in ascending order, names in order of first appearance.
    fn of(mut values: Vec<String>) -> Self {
        let numbers: Option<Vec<f64>> = values.iter().map(|v| v.parse::<f64>().ok()).collect();
        match numbers {
            Some(n) if values.len() > MAX_CATEGORIES => {
                let (lo, hi) = padded_range(n.into_iter());
                XAxis::Numbers(lo, hi)
            }
            Some(_) => {
                values.sort_by(|a, b| a.parse::<f64>().unwrap().total_cmp(&b.parse().unwrap()));
                XAxis::Categories(values)
            }
            None => XAxis::Categories(values),
        }
    }

    fn x(&self, value: &str) -> f64 {
        match self {
            XAxis::Categories(c) => c.iter().position(|v| v == value).unwrap_or(0) as f64,
            XAxis::Numbers(..) => value.parse().unwrap_or(f64::NAN),
        }
    }
}

/// Ticks at round numbers (a step of 1, 2 or 5 times a power of ten), about five in [lo, hi].
fn round_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let raw = (hi - lo) / 5.0;
    if !(raw.is_finite() && raw > 0.0) {
        return vec![lo];
    }
    let power = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * power)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * power);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|i| i as f64 * step).collect()
}

/// Writes one figure per parameter with more than one value; returns their PNG paths.
pub fn write(dir: &Path, params: &Parameters<'_>, values: &[Value]) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    if values.is_empty() {
        return Ok(written);
    }
    ensure_font()?;
    std::fs::create_dir_all(dir)?;
    let panels: Vec<(String, String)> = distinct(values.iter().map(|v| &v.environment))
        .into_iter()
        .flat_map(|e| {
            let measures = distinct(
                values
                    .iter()
                    .filter(|v| v.environment == e)
                    .map(|v| &v.measure),
            );
            measures.into_iter().map(move |m| (e.clone(), m))
        })
        .collect();
    let series = distinct(values.iter().map(|v| &v.series));
    for (c, column) in params.columns.iter().enumerate() {
        let xs = distinct(params.points.iter().map(|p| &p[c]));
        if xs.len() < 2 {
            continue;
        }
        let axis = XAxis::of(xs);
        let path = dir.join(format!("{}.png", file_stem(column)));
        let cols = panels.len().min(3);
        let lines = panels.len().div_ceil(cols);
        draw_png(
            &path,
            (440 * cols as u32, 40 + 380 * lines as u32),
            |root| {
                let items: Vec<(String, RGBColor)> = series
                    .iter()
                    .enumerate()
                    .map(|(i, m)| (m.clone(), colour(i)))
                    .collect();
                let rest = legend_above(root, &items, false, 40)?;
                for (area, (env, measure)) in rest.split_evenly((lines, cols)).iter().zip(&panels) {
                    let here: Vec<(f64, &Value)> = values
                        .iter()
                        .filter(|v| &v.environment == env && &v.measure == measure)
                        .map(|v| (axis.x(&params.points[v.point][c]), v))
                        .collect();
                    let title = format!("{measure} ({env})");
                    panel(area, column, &axis, &series, &here, &title, params)?;
                }
                Ok(())
            },
        )?;
        written.push(path);
    }
    Ok(written)
}

fn panel(
    area: &DrawingArea<crate::analysis::plots::Canvas<'_>, plotters::coord::Shift>,
    column: &str,
    axis: &XAxis,
    series: &[String],
    values: &[(f64, &Value)],
    title: &str,
    params: &Parameters<'_>,
) -> Result<()> {
    let zero = params.zero_line.then_some(0.0);
    let (y0, y1) = padded_range(values.iter().map(|(_, v)| v.y).chain(zero));
    let (x_range, ticks) = match axis {
        XAxis::Categories(c) => (
            -0.5..c.len() as f64 - 0.5,
            (0..c.len()).map(|i| i as f64).collect::<Vec<_>>(),
        ),
        XAxis::Numbers(lo, hi) => (*lo..*hi, round_ticks(*lo, *hi)),
    };
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(TickedAxis::new(x_range, ticks), y0..y1)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc(column)
        .x_label_formatter(&|x| match axis {
            XAxis::Categories(c) => c
                .get(x.round() as usize)
                .map(|v| short(v))
                .unwrap_or_default(),
            XAxis::Numbers(..) => tick(x),
        })
        .y_label_formatter(&tick)
        .y_desc(params.y_desc)
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(plot_err)?;
    if let Some(z) = zero {
        let (x0, x1) = match axis {
            XAxis::Categories(c) => (-0.5, c.len() as f64 - 0.5),
            XAxis::Numbers(lo, hi) => (*lo, *hi),
        };
        chart
            .draw_series(LineSeries::new([(x0, z), (x1, z)], BLACK.mix(0.5)))
            .map_err(plot_err)?;
    }
    for (i, s) in series.iter().enumerate() {
        let c = colour(i);
        let mine: Vec<(f64, f64)> = values
            .iter()
            .filter(|(_, v)| &v.series == s && v.y.is_finite())
            .map(|(x, v)| (*x, v.y))
            .collect();
        chart
            .draw_series(mine.iter().map(|&p| Circle::new(p, 4, c.mix(0.6).filled())))
            .map_err(plot_err)?;
        let XAxis::Categories(cats) = axis else {
            continue;
        };
        let line: Vec<(f64, f64)> = (0..cats.len())
            .filter_map(|x| {
                let ys: Vec<f64> = mine
                    .iter()
                    .filter(|(px, _)| *px == x as f64)
                    .map(|(_, y)| *y)
                    .collect();
                (!ys.is_empty()).then(|| (x as f64, ys.iter().sum::<f64>() / ys.len() as f64))
            })
            .collect();
        chart
            .draw_series(LineSeries::new(line, c.stroke_width(2)))
            .map_err(plot_err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn round_ticks_fall_on_round_numbers() {
        assert_eq!(super::round_ticks(0.475, 2.082), vec![0.5, 1.0, 1.5, 2.0]);
        assert_eq!(
            super::round_ticks(10.0, 30.0),
            vec![10.0, 15.0, 20.0, 25.0, 30.0]
        );
        assert_eq!(super::round_ticks(-0.004, 0.013), vec![0.0, 0.005, 0.01]);
    }
}

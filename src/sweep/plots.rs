//! The sweep's plots: per swept option, one panel per (environment, measure) with every grid
//! point's mean per method at the option's value, and a line through the methods' means over
//! the other options.

use super::Plan;
use super::collect::TableRow;
use crate::analysis::plots::{
    FONT, TickedAxis, colour, draw_png, ensure_font, legend_strip, padded_range, plot_err, tick,
};
use anyhow::Result;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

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

/// Writes one figure per swept option with more than one value; returns their PNG paths.
pub fn write(dir: &Path, plan: &Plan, rows: &[TableRow]) -> Result<Vec<PathBuf>> {
    // Means of methods and conditions only: the comparisons' rows are differences.
    let rows: Vec<&TableRow> = rows.iter().filter(|r| !r.method.contains(" - ")).collect();
    let mut written = Vec::new();
    if rows.is_empty() {
        return Ok(written);
    }
    ensure_font()?;
    std::fs::create_dir_all(dir)?;
    let panels = distinct(rows.iter().map(|r| &r.environment))
        .into_iter()
        .flat_map(|e| {
            let measures = distinct(
                rows.iter()
                    .filter(|r| r.environment == e)
                    .map(|r| &r.measure),
            );
            measures.into_iter().map(move |m| (e.clone(), m))
        })
        .collect::<Vec<_>>();
    let methods = distinct(rows.iter().map(|r| &r.method));
    for (c, column) in plan.columns.iter().enumerate() {
        let xs = distinct(plan.points.iter().map(|p| &p[c]));
        if xs.len() < 2 {
            continue;
        }
        let path = dir.join(format!("{}.png", file_stem(column)));
        let cols = panels.len().min(3);
        let lines = panels.len().div_ceil(cols);
        draw_png(
            &path,
            (440 * cols as u32, 40 + 380 * lines as u32),
            |root| {
                let (top, rest) = root.split_vertically(40);
                let items: Vec<(String, RGBColor)> = methods
                    .iter()
                    .enumerate()
                    .map(|(i, m)| (m.clone(), colour(i)))
                    .collect();
                legend_strip(&top, &items, false)?;
                for (area, (env, measure)) in rest.split_evenly((lines, cols)).iter().zip(&panels) {
                    let here: Vec<&&TableRow> = rows
                        .iter()
                        .filter(|r| &r.environment == env && &r.measure == measure)
                        .collect();
                    panel(area, column, &xs, c, &methods, &here, env, measure)?;
                }
                Ok(())
            },
        )?;
        written.push(path);
    }
    Ok(written)
}

#[allow(clippy::too_many_arguments)]
fn panel(
    area: &DrawingArea<crate::analysis::plots::Canvas<'_>, plotters::coord::Shift>,
    column: &str,
    xs: &[String],
    c: usize,
    methods: &[String],
    rows: &[&&TableRow],
    env: &str,
    measure: &str,
) -> Result<()> {
    let x_of = |r: &TableRow| xs.iter().position(|x| *x == r.values[c]).unwrap_or(0) as f64;
    let (y0, y1) = padded_range(rows.iter().map(|r| r.mean));
    let k = xs.len() as f64;
    let mut chart = ChartBuilder::on(area)
        .caption(format!("{measure} ({env})"), (FONT, 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(
            TickedAxis::new(-0.5..k - 0.5, (0..xs.len()).map(|i| i as f64).collect()),
            y0..y1,
        )
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc(column)
        .x_label_formatter(&|x| {
            xs.get(x.round() as usize)
                .map(|v| short(v))
                .unwrap_or_default()
        })
        .y_label_formatter(&tick)
        .y_desc(format!("{measure} (mean per grid point)"))
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(plot_err)?;
    for (i, m) in methods.iter().enumerate() {
        let c = colour(i);
        let mine: Vec<&&TableRow> = rows.iter().copied().filter(|r| &r.method == m).collect();
        chart
            .draw_series(
                mine.iter()
                    .map(|r| Circle::new((x_of(r), r.mean), 4, c.mix(0.6).filled())),
            )
            .map_err(plot_err)?;
        let line: Vec<(f64, f64)> = (0..xs.len())
            .filter_map(|x| {
                let v: Vec<f64> = mine
                    .iter()
                    .filter(|r| x_of(r) == x as f64 && r.mean.is_finite())
                    .map(|r| r.mean)
                    .collect();
                (!v.is_empty()).then(|| (x as f64, v.iter().sum::<f64>() / v.len() as f64))
            })
            .collect();
        chart
            .draw_series(LineSeries::new(line, c.stroke_width(2)))
            .map_err(plot_err)?;
    }
    Ok(())
}

//! `sweep collect`: every cell finished, or the list of those that did not with their commands;
//! then the shards of each grid point merged and one tidy table of every point's summary
//! measures (`sweep.csv`, the grid's columns first), with a plot of each measure against each
//! swept option.

use super::{Plan, TABLE_NAME, cell_dir, read_cell, read_plan, read_status, remove_if_present};
use crate::sim::output::{self, Summary};
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};

/// One row of sweep.csv: a method's (or a condition's) mean of one measure at one grid point,
/// or a comparison with the baseline (`method` = "a - b", `mean` its mean difference, with the
/// paired t-test over humans).
#[derive(Clone, Debug, PartialEq)]
pub struct TableRow {
    pub point: usize,
    pub values: Vec<String>,
    pub environment: String,
    pub method: String,
    pub measure: String,
    pub n: usize,
    pub mean: f64,
    pub se: Option<f64>,
    pub t: Option<f64>,
    pub df: Option<f64>,
    pub p: Option<f64>,
}

impl TableRow {
    /// A row of no value yet; `collect` fills in the point and its values.
    fn blank(environment: &str, method: String, measure: &str, n: usize) -> Self {
        TableRow {
            point: 0,
            values: Vec::new(),
            environment: environment.to_string(),
            method,
            measure: measure.to_string(),
            n,
            mean: f64::NAN,
            se: None,
            t: None,
            df: None,
            p: None,
        }
    }
}

/// What a collect wrote.
pub struct Collected {
    pub plan: Plan,
    pub rows: Vec<TableRow>,
    pub table: PathBuf,
    pub plots: Vec<PathBuf>,
}

/// The cells that have not finished well, each with why and the commands that rerun it.
fn missing_report(dir: &Path, plan: &Plan) -> Result<Option<String>> {
    let d = super::plan::shell_line(&[dir.display().to_string()]);
    let mut lines = Vec::new();
    for n in 0..plan.cells {
        let why = match read_status(dir, n) {
            Some(s) if s.ok => continue,
            Some(s) => format!("failed: {}", s.error.unwrap_or_default()),
            None if super::run::is_running(dir, n) => "still running".to_string(),
            None => "not finished (never ran, or killed)".to_string(),
        };
        let cell = read_cell(dir, n)?;
        lines.push(format!(
            "  cell {n}: {why}\n    rerun: influence-sim sweep run {d} --cell {n}\n    which runs: {}",
            cell.command
        ));
    }
    if lines.is_empty() {
        return Ok(None);
    }
    Ok(Some(format!(
        "{} of {} cells of {d} have not finished:\n{}\n  fix: wait for running cells; rerun the others (all at once: \
         `influence-sim sweep run {d} --missing`; on Slurm: `influence-sim sweep slurm {d} --missing > rerun.sh && \
         sbatch rerun.sh`), then collect again",
        lines.len(),
        plan.cells,
        lines.join("\n"),
    )))
}

/// Checks, merges and tabulates the sweep in `dir`.
pub fn collect(dir: &Path) -> Result<Collected> {
    let plan = read_plan(dir)?;
    // A table or plots from an earlier collect must not outlive a failed one.
    let table = dir.join(TABLE_NAME);
    remove_if_present(&table)?;
    remove_if_present(&dir.join("plots"))?;
    if let Some(report) = missing_report(dir, &plan)? {
        bail!("{report}");
    }
    let mut rows = Vec::new();
    for (p, values) in plan.points.iter().enumerate() {
        let cells: Vec<usize> = (p * plan.shards..(p + 1) * plan.shards).collect();
        let point_rows = if plan.command == "headless" {
            headless_rows(&cell_dir(dir, cells[0]).join("analysis").join("stats.csv"))?
        } else {
            simulate_rows(&point_summary(dir, p, &cells)?)
        };
        rows.extend(point_rows.into_iter().map(|mut r| {
            r.point = p;
            r.values = values.clone();
            r
        }));
    }
    write_table(&table, &plan, &rows)?;
    let plots = plot(dir, &plan, &rows)?;
    Ok(Collected {
        plan,
        rows,
        table,
        plots,
    })
}

/// Each method's (or condition's) mean against each swept option (not the comparisons' rows,
/// which are differences).
fn plot(dir: &Path, plan: &Plan, rows: &[TableRow]) -> Result<Vec<PathBuf>> {
    use crate::sim::param_plots::{Parameters, Value, write};
    let values: Vec<Value> = rows
        .iter()
        .filter(|r| !r.method.contains(" - "))
        .map(|r| Value {
            point: r.point,
            environment: r.environment.clone(),
            series: r.method.clone(),
            measure: r.measure.clone(),
            y: r.mean,
        })
        .collect();
    let params = Parameters {
        columns: &plan.columns,
        points: &plan.points,
        y_desc: "mean per grid point",
        zero_line: false,
    };
    write(&dir.join("plots"), &params, &values)
}

/// A simulate point's summary: its one cell's, or its shards merged into `points/NNNN`.
fn point_summary(dir: &Path, point: usize, cells: &[usize]) -> Result<Summary> {
    let outs: Vec<PathBuf> = cells
        .iter()
        .map(|&c| cell_dir(dir, c).join("out"))
        .collect();
    if let [one] = outs.as_slice() {
        let rows = output::read_csv(&one.join(output::CSV_NAME))?;
        let meta = output::read_meta(one)?;
        return Ok(output::summarize(&rows, &meta));
    }
    let merged = dir.join("points").join(format!("{point:04}"));
    let (summary, _) = output::merge(&outs, &merged)
        .with_context(|| format!("merging the shards of grid point {point}"))?;
    Ok(summary)
}

fn simulate_rows(s: &Summary) -> Vec<TableRow> {
    let row =
        |env: &str, method: String, measure: &str| TableRow::blank(env, method, measure, s.humans);
    let mut rows = Vec::new();
    for (env, e) in &s.environments {
        for (method, measures) in &e.methods {
            for (measure, v) in measures {
                rows.push(TableRow {
                    mean: v.mean,
                    se: Some(v.se),
                    ..row(env, method.clone(), measure)
                });
            }
        }
        for t in &e.tests {
            rows.push(TableRow {
                mean: t.mean_diff,
                t: t.t,
                df: Some(t.df),
                p: t.p,
                ..row(env, format!("{} - {}", t.a, t.b), &t.measure)
            });
        }
    }
    rows
}

/// A headless point's rows: the per-condition means of its analysis (stats.csv, `overall`).
fn headless_rows(stats: &Path) -> Result<Vec<TableRow>> {
    let mut reader = csv::Reader::from_path(stats)
        .with_context(|| format!("cannot read {}", stats.display()))?;
    let mut rows: Vec<TableRow> = Vec::new();
    for rec in reader.deserialize::<crate::analysis::csv_out::StatRow>() {
        let r = rec.with_context(|| format!("in {}", stats.display()))?;
        if r.section != "overall" {
            continue;
        }
        let pos = rows.iter().position(|x| {
            x.environment == r.environment && x.method == r.condition && x.measure == r.measure
        });
        let i = pos.unwrap_or_else(|| {
            rows.push(TableRow::blank(
                &r.environment,
                r.condition.clone(),
                &r.measure,
                0,
            ));
            rows.len() - 1
        });
        match r.statistic.as_str() {
            "n" => rows[i].n = r.value as usize,
            "mean" => rows[i].mean = r.value,
            "se" => rows[i].se = Some(r.value),
            _ => {}
        }
    }
    Ok(rows)
}

/// A number as the table writes it: shortest round-trip form, blank for none or NaN.
fn num(x: Option<f64>) -> String {
    match x {
        Some(v) if v.is_finite() => v.to_string(),
        _ => String::new(),
    }
}

fn write_table(path: &Path, plan: &Plan, rows: &[TableRow]) -> Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("cannot write {}", path.display()))?;
    let mut header = vec!["point".to_string()];
    header.extend(plan.columns.iter().cloned());
    header.extend(
        [
            "environment",
            "method",
            "measure",
            "n",
            "mean",
            "se",
            "t",
            "df",
            "p",
        ]
        .map(String::from),
    );
    w.write_record(&header)?;
    for r in rows {
        let mut rec = vec![r.point.to_string()];
        rec.extend(r.values.iter().cloned());
        rec.extend([
            r.environment.clone(),
            r.method.clone(),
            r.measure.clone(),
            r.n.to_string(),
            num(Some(r.mean)),
            num(r.se),
            num(r.t),
            num(r.df),
            num(r.p),
        ]);
        w.write_record(&rec)?;
    }
    w.flush()
        .with_context(|| format!("cannot write {}", path.display()))
}

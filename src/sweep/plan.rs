//! `sweep plan`: a sweep file (TOML) expanded into one folder per cell, each with its exact
//! command, checked by the subcommand's own argument parser before anything runs.
//!
//! ```toml
//! command = "simulate sim1"        # or "simulate sim2", "headless"
//! shards = 1                       # cells per grid point (each runs --shard i/n)
//! [fixed]                          # options every cell gets
//! humans = 10
//! [grid]                           # every combination of these
//! seed = [1, 2, 3]
//! human = ["../humans/role_switching.toml", "../humans/role_switching_k2_m4.toml"]
//! [grid.param]                     # planner parameters (--param KEY=VALUE)
//! temper = [0.2, 0.1]
//! ```

use super::{CELL_NAME, Cell, PLAN_NAME, Plan, cell_dir, write_json_atomic};
use anyhow::{Context, Result, bail};
use clap::Parser;
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    command: String,
    #[serde(default = "one")]
    shards: usize,
    #[serde(default)]
    fixed: toml::Table,
    #[serde(default)]
    grid: toml::Table,
}

fn one() -> usize {
    1
}

/// The subcommands a sweep can run.
const COMMANDS: &[&str] = &["simulate sim1", "simulate sim2", "headless"];

/// Options the sweep sets itself.
const RESERVED: &[&str] = &["out", "shard", "inputs", "quiet"];

/// Options whose values are files, resolved against the sweep file's folder when they exist
/// there, so that a plan runs from any working directory.
const PATH_OPTIONS: &[&str] = &["human", "protocol", "population"];

/// One option: a command-line flag or a planner parameter (`--param KEY=VALUE`).
#[derive(Clone, Debug, PartialEq)]
enum Key {
    Flag(String),
    Param(String),
}

impl Key {
    fn column(&self) -> String {
        match self {
            Key::Flag(k) => k.clone(),
            Key::Param(k) => format!("param.{k}"),
        }
    }
}

/// An option's value as the command line and the table write it.
fn text(key: &str, v: &toml::Value) -> Result<String> {
    Ok(match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Float(x) if x.is_finite() => x.to_string(),
        toml::Value::Boolean(b) => b.to_string(),
        other => bail!("{key} = {other}: a value must be a string, a number or true/false"),
    })
}

/// (key, values) of a table; in the grid every value is a non-empty list.
fn options(table: &toml::Table, grid: bool, section: &str) -> Result<Vec<(Key, Vec<String>)>> {
    let mut out = Vec::new();
    for (k, v) in table {
        if k == "param" {
            let Some(params) = v.as_table() else {
                bail!("[{section}] param must be a table: [{section}.param]");
            };
            for (pk, pv) in params {
                out.push((Key::Param(pk.clone()), values(pk, pv, grid, section)?));
            }
            continue;
        }
        // One spelling per option, as the command line has it: value_depth is value-depth.
        let k = k.replace('_', "-");
        if RESERVED.contains(&k.as_str()) {
            bail!("[{section}] {k}: the sweep sets --{k} itself; remove it");
        }
        out.push((Key::Flag(k.clone()), values(&k, v, grid, section)?));
    }
    Ok(out)
}

fn values(key: &str, v: &toml::Value, grid: bool, section: &str) -> Result<Vec<String>> {
    match (grid, v) {
        (true, toml::Value::Array(list)) if !list.is_empty() => {
            list.iter().map(|x| text(key, x)).collect()
        }
        (true, _) => bail!("[{section}] {key}: give a non-empty list of values, e.g. [1, 2, 3]"),
        (false, _) => Ok(vec![text(key, v)?]),
    }
}

/// The command-line words for one option's value (a `false` flag is left out).
fn words(key: &Key, value: &str, base: &Path) -> Vec<String> {
    match key {
        Key::Param(k) => vec!["--param".into(), format!("{k}={value}")],
        Key::Flag(k) => {
            let flag = format!("--{k}");
            match value {
                "true" => vec![flag],
                "false" => vec![],
                _ if PATH_OPTIONS.contains(&k.as_str()) => vec![flag, resolve(value, base)],
                _ => vec![flag, value.to_string()],
            }
        }
    }
}

/// A file option's value made absolute: beside the sweep file if it is there, else from the
/// current folder if it is there, else as written (a built-in name such as `lane_keeper`, or a
/// missing file that the cell's check reports).
fn resolve(value: &str, base: &Path) -> String {
    if Path::new(value).is_absolute() {
        return value.to_string();
    }
    [base.join(value), PathBuf::from(value)]
        .iter()
        .find_map(|p| p.canonicalize().ok())
        .map_or_else(|| value.to_string(), |abs| abs.display().to_string())
}

/// Every combination of the grid's values, the last column varying fastest.
fn grid_points(grid: &[(Key, Vec<String>)]) -> Vec<Vec<String>> {
    let mut points = vec![Vec::new()];
    for (_, vals) in grid {
        points = points
            .into_iter()
            .flat_map(|p| {
                vals.iter().map(move |v| {
                    let mut q = p.clone();
                    q.push(v.clone());
                    q
                })
            })
            .collect();
    }
    points
}

#[derive(Parser)]
#[command(name = "influence-sim simulate", no_binary_name = true)]
struct SimulateCli {
    #[command(flatten)]
    args: crate::cli::simulate::SimulateArgs,
}

#[derive(Parser)]
#[command(name = "influence-sim headless", no_binary_name = true)]
struct HeadlessCli {
    #[command(flatten)]
    args: crate::cli::headless::HeadlessArgs,
}

/// What a cell runs, parsed by the subcommand's own parser.
pub enum Parsed {
    Simulate(crate::cli::simulate::SimulateArgs),
    Headless(crate::cli::headless::HeadlessArgs),
}

/// Parses a cell's arguments (with `--out`) as the subcommand would.
pub fn parse(argv: &[String], out: &Path) -> Result<Parsed> {
    let mut words: Vec<String> = argv.to_vec();
    words.push("--out".into());
    words.push(out.display().to_string());
    let err = |e: clap::Error| anyhow::anyhow!("{}", e.render().to_string().trim_end());
    match words.first().map(String::as_str) {
        Some("simulate") => Ok(Parsed::Simulate(
            SimulateCli::try_parse_from(&words[1..]).map_err(err)?.args,
        )),
        Some("headless") => Ok(Parsed::Headless(
            HeadlessCli::try_parse_from(&words[1..]).map_err(err)?.args,
        )),
        _ => bail!("a sweep runs one of {}", COMMANDS.join(", ")),
    }
}

/// Checks what the subcommand checks before it runs (human specs, planner parameters), so
/// that a bad cell fails at planning, not on the cluster.
fn check(parsed: &Parsed) -> Result<()> {
    use crate::cli::simulate::{Simulation, sim1_config, sim2_config};
    match parsed {
        Parsed::Simulate(a) => match a.which {
            Simulation::Sim1 => sim1_config(a).map(|_| ()),
            Simulation::Sim2 => sim2_config(a).map(|_| ()),
            Simulation::Merge => bail!("a sweep cannot run `simulate merge`; collect merges"),
        },
        Parsed::Headless(a) => {
            if !a.protocol.is_file() {
                bail!("the protocol {} does not exist", a.protocol.display());
            }
            Ok(())
        }
    }
}

/// A command line as a shell would take it back.
pub fn shell_line(words: &[String]) -> String {
    words
        .iter()
        .map(|w| {
            let plain = !w.is_empty()
                && w.chars()
                    .all(|c| c.is_ascii_alphanumeric() || "_./=,:-+".contains(c));
            if plain {
                w.clone()
            } else {
                format!("'{}'", w.replace('\'', r"'\''"))
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// Plans the sweep in `file` into the new folder `dir`; returns the plan.
pub fn plan(file: &Path, dir: &Path) -> Result<Plan> {
    let text = std::fs::read_to_string(file)
        .with_context(|| format!("cannot read the sweep file {}", file.display()))?;
    let sweep: SweepFile =
        toml::from_str(&text).with_context(|| format!("in the sweep file {}", file.display()))?;
    let (cells, plan) = expand(&sweep, file, dir)
        .with_context(|| format!("in the sweep file {}", file.display()))?;
    if dir.exists() && std::fs::read_dir(dir)?.next().is_some() {
        bail!(
            "{} is not empty: plan each sweep into a new folder (or delete this one)",
            dir.display()
        );
    }
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    std::fs::write(dir.join("sweep.toml"), &text)?;
    for cell in &cells {
        let d = cell_dir(dir, cell.cell);
        std::fs::create_dir_all(&d).with_context(|| format!("cannot create {}", d.display()))?;
        write_json_atomic(&d.join(CELL_NAME), cell)?;
    }
    write_json_atomic(&dir.join(PLAN_NAME), &plan)?;
    Ok(plan)
}

/// The cells and plan of a sweep file, each cell's arguments checked.
fn expand(sweep: &SweepFile, file: &Path, dir: &Path) -> Result<(Vec<Cell>, Plan)> {
    if !COMMANDS.contains(&sweep.command.as_str()) {
        bail!(
            "command = \"{}\": expected one of {}",
            sweep.command,
            COMMANDS.join(", ")
        );
    }
    if sweep.shards == 0 || (sweep.shards > 1 && sweep.command == "headless") {
        bail!("shards must be at least 1, and 1 for headless sweeps");
    }
    let fixed = options(&sweep.fixed, false, "fixed")?;
    let grid = options(&sweep.grid, true, "grid")?;
    if grid.is_empty() {
        bail!("[grid] is empty: give at least one option with a list of values");
    }
    for (k, vals) in &grid {
        if let Some(v) = vals
            .iter()
            .enumerate()
            .find_map(|(i, v)| vals[..i].contains(v).then_some(v))
        {
            bail!("[grid] {}: the value {v} is listed twice", k.column());
        }
    }
    if let Some((k, _)) = grid.iter().find(|(k, _)| fixed.iter().any(|(f, _)| f == k)) {
        bail!("{} is both fixed and swept", k.column());
    }
    let base = file
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    let abs_dir = std::path::absolute(dir)?;
    let points = grid_points(&grid);
    let mut cells = Vec::new();
    for (p, point) in points.iter().enumerate() {
        let mut argv: Vec<String> = sweep.command.split(' ').map(String::from).collect();
        for (key, vals) in &fixed {
            argv.extend(words(key, &vals[0], &base));
        }
        for ((key, _), value) in grid.iter().zip(point) {
            argv.extend(words(key, value, &base));
        }
        argv.push("--quiet".into());
        for s in 1..=sweep.shards {
            let n = cells.len();
            let mut a = argv.clone();
            let shard = (sweep.shards > 1).then(|| format!("{s}/{}", sweep.shards));
            if let Some(sh) = &shard {
                a.extend(["--shard".into(), sh.clone()]);
            }
            let out = cell_dir(&abs_dir, n).join("out");
            parse(&a, &out)
                .and_then(|p| check(&p))
                .with_context(|| format!("cell {n} ({})", shell_line(&a)))?;
            let mut line = vec!["influence-sim".to_string()];
            line.extend(a.iter().cloned());
            line.extend(["--out".into(), out.display().to_string()]);
            cells.push(Cell {
                cell: n,
                point: p,
                shard,
                argv: a,
                command: shell_line(&line),
            });
        }
    }
    let plan = Plan {
        command: sweep.command.clone(),
        shards: sweep.shards,
        columns: grid.iter().map(|(k, _)| k.column()).collect(),
        points,
        cells: cells.len(),
    };
    Ok((cells, plan))
}

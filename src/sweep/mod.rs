//! Sweeps: a grid over a subcommand's options, planned into one folder per cell so that any
//! scheduler (a Slurm job array, a shell loop, GNU parallel) can run each cell on its own, then
//! collected into one tidy table with plots. docs/cluster.md shows the whole path.
//!
//! A sweep folder holds `sweep.toml` (the file it was planned from), `plan.json` (the grid's
//! columns and points) and `cells/NNNN/` with `run.json` (the cell's exact command) and, once it
//! ran, `out/` and `status.json`. `collect` adds `sweep.csv` and `plots/`.

pub mod collect;
pub mod plan;
pub mod run;
pub mod slurm;

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What `plan` writes at the top of the sweep folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// The subcommand every cell runs: `simulate sim1`, `simulate sim2` or `headless`.
    pub command: String,
    /// Cells per grid point (each runs `--shard i/shards`).
    pub shards: usize,
    /// The swept options, in the table's column order.
    pub columns: Vec<String>,
    /// Each grid point's value of every column.
    pub points: Vec<Vec<String>>,
    pub cells: usize,
}

/// What `plan` writes for one cell: everything `sweep run` needs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    pub cell: usize,
    pub point: usize,
    /// `i/n` when the point is split into shards.
    pub shard: Option<String>,
    /// The subcommand's arguments without `--out` (the cell's `out/` is added when it runs).
    pub argv: Vec<String>,
    /// The whole command line, to run the cell by hand.
    pub command: String,
}

/// What `sweep run` writes when a cell ends.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Status {
    pub cell: usize,
    pub ok: bool,
    /// The error, when it failed.
    pub error: Option<String>,
    pub elapsed_s: f64,
}

pub const PLAN_NAME: &str = "plan.json";
pub const CELL_NAME: &str = "run.json";
pub const STATUS_NAME: &str = "status.json";
pub const TABLE_NAME: &str = "sweep.csv";
pub const LOCK_NAME: &str = "lock";

/// The folder of cell `n`.
pub fn cell_dir(dir: &Path, n: usize) -> PathBuf {
    dir.join("cells").join(format!("{n:04}"))
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path, what: &str) -> Result<T> {
    let text = std::fs::read_to_string(path).with_context(|| {
        format!(
            "cannot read {}: is this a folder that `influence-sim sweep plan` wrote?",
            path.display()
        )
    })?;
    serde_json::from_str(&text).with_context(|| format!("{} is not a {what}", path.display()))
}

/// Writes `value` as JSON through a temporary file and a rename, so that a reader (or a killed
/// writer) never sees half a file.
fn write_json_atomic<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let tmp = path.with_extension("json.tmp");
    let text = serde_json::to_string_pretty(value)? + "\n";
    std::fs::write(&tmp, text).with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))
}

/// Removes a file or a folder left by an earlier run; one that is not there is fine.
fn remove_if_present(path: &Path) -> Result<()> {
    let removed = if path.is_dir() {
        std::fs::remove_dir_all(path)
    } else {
        std::fs::remove_file(path)
    };
    match removed {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            Err(e).with_context(|| format!("cannot remove {}", path.display()))
        }
        _ => Ok(()),
    }
}

pub fn read_plan(dir: &Path) -> Result<Plan> {
    read_json(&dir.join(PLAN_NAME), "sweep plan")
}

pub fn read_cell(dir: &Path, n: usize) -> Result<Cell> {
    read_json(&cell_dir(dir, n).join(CELL_NAME), "sweep cell")
}

/// The cell's status, or `None` if it has not finished (never ran, still running, or killed).
pub fn read_status(dir: &Path, n: usize) -> Option<Status> {
    read_json(&cell_dir(dir, n).join(STATUS_NAME), "cell status").ok()
}

//! `sweep run`: one cell, in this process, exactly as its command line would run it. Whatever a
//! killed earlier attempt left is removed first, and `status.json` is written last (through a
//! rename), so a cell counts as done only once all its files are.

use super::plan::{Parsed, parse};
use super::{
    LOCK_NAME, STATUS_NAME, Status, cell_dir, read_cell, read_plan, read_status, remove_if_present,
    write_json_atomic,
};
use anyhow::{Context, Result, bail};
use std::path::Path;

/// Runs cell `n` of the sweep in `dir` and records how it ended.
pub fn run_cell(dir: &Path, n: usize) -> Result<Status> {
    let plan = read_plan(dir)?;
    if n >= plan.cells {
        bail!(
            "the sweep in {} has cells 0 to {}; there is no cell {n}",
            dir.display(),
            plan.cells - 1
        );
    }
    let cell = read_cell(dir, n)?;
    let cd = cell_dir(dir, n);
    // Held while the cell runs (released by the OS if the process dies), so that a second run
    // of the same cell cannot delete or mix into this one's files.
    let lock = std::fs::File::create(cd.join(LOCK_NAME))
        .with_context(|| format!("cannot create the lock of cell {n} in {}", cd.display()))?;
    if lock.try_lock().is_err() {
        bail!(
            "cell {n} of {} is running in another process (its lock is held): wait for it \
             (on Slurm, until squeue no longer lists it)",
            dir.display()
        );
    }
    for stale in [STATUS_NAME, "out", "analysis"] {
        remove_if_present(&cd.join(stale))?;
    }
    let start = std::time::Instant::now();
    let outcome =
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| execute(&cell.argv, &cd)))
            .unwrap_or_else(|panic| {
                let msg = panic
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                Err(anyhow::anyhow!("the cell panicked: {msg}"))
            });
    let status = Status {
        cell: n,
        ok: outcome.is_ok(),
        error: outcome.err().map(|e| format!("{e:#}")),
        elapsed_s: start.elapsed().as_secs_f64(),
    };
    write_json_atomic(&cd.join(STATUS_NAME), &status)?;
    Ok(status)
}

/// The cell's subcommand, with its outputs in `cell/out` (and, for a headless pilot, the
/// analysis of its sessions in `cell/analysis`, which `collect` reads).
fn execute(argv: &[String], cell: &Path) -> Result<()> {
    let out = cell.join("out");
    match parse(argv, &out)? {
        Parsed::Simulate(args) => crate::cli::simulate::run(&args),
        Parsed::Headless(args) => {
            crate::cli::headless::run(&args)?;
            let options = crate::analysis::analyze::Options {
                out: cell.join("analysis"),
                decay_k: 1,
                likert_test: crate::analysis::analyze::LikertTest::Both,
                skip_bad_rows: false,
                power: false,
                selection: Default::default(),
            };
            crate::analysis::analyze::run(&out, &options).map(|_| ())
        }
    }
}

/// The cells of `dir` that have not finished well (never ran, killed, or failed).
pub fn unfinished(dir: &Path) -> Result<Vec<usize>> {
    let plan = read_plan(dir)?;
    Ok((0..plan.cells)
        .filter(|&n| !read_status(dir, n).is_some_and(|s| s.ok))
        .collect())
}

/// Whether another process is running cell `n` now (it holds the cell's lock).
pub fn is_running(dir: &Path, n: usize) -> bool {
    let Ok(file) = std::fs::File::open(cell_dir(dir, n).join(LOCK_NAME)) else {
        return false;
    };
    file.try_lock_shared().is_err()
}

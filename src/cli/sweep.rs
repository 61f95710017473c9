//! `influence-sim sweep`: plan a grid of runs, run its cells anywhere, collect one table.

use crate::sweep::{self, slurm};
use anyhow::{Result, bail};
use clap::{Args, Subcommand};
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct SweepArgs {
    #[command(subcommand)]
    pub action: Action,
}

#[derive(Subcommand, Debug, Clone)]
pub enum Action {
    /// Expand a sweep file (TOML) into one folder per cell, each with its exact command.
    Plan {
        file: PathBuf,
        /// The new sweep folder.
        #[arg(long)]
        out: PathBuf,
    },
    /// Run one cell (e.g. a Slurm array task), or every cell not yet finished, one by one.
    Run {
        dir: PathBuf,
        #[arg(long, required_unless_present = "missing", conflicts_with = "missing")]
        cell: Option<usize>,
        /// Run every cell that has not finished well, in order.
        #[arg(long)]
        missing: bool,
    },
    /// Check every cell finished, merge shards, write sweep.csv and the plots.
    Collect { dir: PathBuf },
    /// Print an sbatch script for a job array over the cells (submit with `| sbatch`).
    Slurm {
        dir: PathBuf,
        #[arg(long)]
        partition: Option<String>,
        /// Wall time per cell (sbatch --time, e.g. 01:00:00).
        #[arg(long)]
        time: Option<String>,
        /// Cores per cell.
        #[arg(long, default_value_t = 1)]
        cpus: usize,
        /// Memory per cell (sbatch --mem, e.g. 4G).
        #[arg(long)]
        mem: Option<String>,
        /// At most this many cells at once.
        #[arg(long)]
        max_parallel: Option<usize>,
        /// Only the cells that have not finished well (to resubmit the failed ones).
        #[arg(long)]
        missing: bool,
    },
}

pub fn run(args: &SweepArgs) -> Result<()> {
    match &args.action {
        Action::Plan { file, out } => {
            let plan = sweep::plan::plan(file, out)?;
            println!(
                "{}",
                serde_json::json!({
                    "out": out.display().to_string(),
                    "cells": plan.cells,
                    "points": plan.points.len(),
                    "columns": plan.columns,
                })
            );
            let d = sweep::plan::shell_line(&[out.display().to_string()]);
            eprintln!(
                "planned {} cells in {d}; run one with `influence-sim sweep run {d} --cell N`, \
                 all with `--missing`, or on Slurm with `influence-sim sweep slurm {d}`",
                plan.cells
            );
            Ok(())
        }
        Action::Run { dir, cell, missing } => {
            let cells = match cell {
                Some(n) => vec![*n],
                None if *missing => {
                    let (running, idle): (Vec<usize>, Vec<usize>) = sweep::run::unfinished(dir)?
                        .into_iter()
                        .partition(|&n| sweep::run::is_running(dir, n));
                    if !running.is_empty() {
                        eprintln!("skipping cell(s) {running:?}: running in another process");
                    }
                    idle
                }
                None => unreachable!("clap requires --cell or --missing"),
            };
            let mut failed = Vec::new();
            for n in cells {
                let status = sweep::run::run_cell(dir, n)?;
                println!("{}", serde_json::to_string(&status)?);
                if !status.ok {
                    failed.push(n);
                }
            }
            if !failed.is_empty() {
                bail!(
                    "cell(s) {failed:?} failed (the errors are above and in each cell's \
                     status.json)"
                );
            }
            Ok(())
        }
        Action::Collect { dir } => {
            let c = sweep::collect::collect(dir)?;
            println!(
                "{}",
                serde_json::json!({
                    "table": c.table.display().to_string(),
                    "rows": c.rows.len(),
                    "points": c.plan.points.len(),
                    "plots": c.plots.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
                })
            );
            Ok(())
        }
        Action::Slurm {
            dir,
            partition,
            time,
            cpus,
            mem,
            max_parallel,
            missing,
        } => {
            let exe = std::env::current_exe()?;
            let res = slurm::Resources {
                partition: partition.clone(),
                time: time.clone(),
                cpus: *cpus,
                mem: mem.clone(),
                max_parallel: *max_parallel,
                missing: *missing,
            };
            print!("{}", slurm::script(dir, &exe, &res)?);
            Ok(())
        }
    }
}

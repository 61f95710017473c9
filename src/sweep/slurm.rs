//! `sweep slurm`: an sbatch script for a job array over a sweep's cells, one cell per task.

use super::read_plan;
use anyhow::{Context, Result, bail};
use std::path::Path;

/// What the script asks Slurm for.
#[derive(Clone, Debug, Default)]
pub struct Resources {
    pub partition: Option<String>,
    /// Wall time per task, as sbatch takes it (e.g. 01:00:00).
    pub time: Option<String>,
    pub cpus: usize,
    /// Memory per task, as sbatch takes it (e.g. 4G).
    pub mem: Option<String>,
    /// At most this many tasks at once (`%max`).
    pub max_parallel: Option<usize>,
    /// Only the cells that have not finished well.
    pub missing: bool,
}

/// The script for the sweep in `dir`, run by the binary `exe`.
pub fn script(dir: &Path, exe: &Path, res: &Resources) -> Result<String> {
    let plan = read_plan(dir)?;
    let cells: Vec<usize> = if res.missing {
        super::run::unfinished(dir)?
    } else {
        (0..plan.cells).collect()
    };
    if cells.is_empty() {
        bail!(
            "every cell of {} has finished: collect it with `influence-sim sweep collect {}`",
            dir.display(),
            dir.display()
        );
    }
    let dir =
        std::path::absolute(dir).with_context(|| format!("cannot resolve {}", dir.display()))?;
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).with_context(|| format!("cannot create {}", logs.display()))?;
    let q = |p: &Path| super::plan::shell_line(&[p.display().to_string()]);
    for (name, v) in [
        ("--partition", &res.partition),
        ("--time", &res.time),
        ("--mem", &res.mem),
    ] {
        if let Some(v) = v
            && (v.is_empty() || v.chars().any(|c| c.is_whitespace() || c == '%'))
        {
            bail!("{name} '{v}': give one word, e.g. --time 01:00:00 or --mem 4G");
        }
    }
    if res.max_parallel == Some(0) || logs.display().to_string().contains(char::is_whitespace) {
        bail!(
            "--max-parallel must be at least 1, and the sweep folder's path must have no spaces \
             (Slurm's #SBATCH lines cannot quote them)"
        );
    }
    // Array task i runs the i-th listed cell, so a rerun of a few cells of a large sweep stays
    // within Slurm's array size limit (MaxArraySize, 1001 by default).
    let mut array = format!("0-{}", cells.len() - 1);
    if let Some(max) = res.max_parallel {
        array.push_str(&format!("%{max}"));
    }
    let mut s = String::from("#!/bin/bash\n");
    s.push_str(&format!(
        "# influence-sim sweep: {} of {} cells of {} ({})\n",
        cells.len(),
        plan.cells,
        dir.display(),
        plan.command
    ));
    s.push_str("#SBATCH --job-name=influence-sweep\n");
    s.push_str(&format!("#SBATCH --array={array}\n"));
    s.push_str(&format!("#SBATCH --output={}/%A_%a.out\n", logs.display()));
    s.push_str(&format!("#SBATCH --error={}/%A_%a.err\n", logs.display()));
    s.push_str(&format!("#SBATCH --cpus-per-task={}\n", res.cpus.max(1)));
    if let Some(p) = &res.partition {
        s.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    if let Some(t) = &res.time {
        s.push_str(&format!("#SBATCH --time={t}\n"));
    }
    if let Some(m) = &res.mem {
        s.push_str(&format!("#SBATCH --mem={m}\n"));
    }
    s.push_str(
        "\n# One cell per task, on the cores Slurm gave it; the exit status is the cell's.\n",
    );
    s.push_str("export RAYON_NUM_THREADS=\"${SLURM_CPUS_PER_TASK:-1}\"\n");
    let list: Vec<String> = cells.iter().map(|c| c.to_string()).collect();
    s.push_str(&format!("cells=({})\n", list.join(" ")));
    s.push_str(&format!(
        "exec {} sweep run {} --cell \"${{cells[$SLURM_ARRAY_TASK_ID]}}\"\n",
        q(exe),
        q(&dir)
    ));
    Ok(s)
}

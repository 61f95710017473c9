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

/// `0-5,7,9-11` from sorted cell numbers.
fn ranges(cells: &[usize]) -> String {
    let mut parts = Vec::new();
    let mut i = 0;
    while i < cells.len() {
        let mut j = i;
        while j + 1 < cells.len() && cells[j + 1] == cells[j] + 1 {
            j += 1;
        }
        parts.push(if i == j {
            cells[i].to_string()
        } else {
            format!("{}-{}", cells[i], cells[j])
        });
        i = j + 1;
    }
    parts.join(",")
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
    let mut array = ranges(&cells);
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
    s.push_str(&format!(
        "exec {} sweep run {} --cell \"$SLURM_ARRAY_TASK_ID\"\n",
        q(exe),
        q(&dir)
    ));
    Ok(s)
}

#[cfg(test)]
mod tests {
    #[test]
    fn ranges_compress_runs() {
        assert_eq!(super::ranges(&[0, 1, 2, 5, 7, 8]), "0-2,5,7-8");
        assert_eq!(super::ranges(&[3]), "3");
    }
}

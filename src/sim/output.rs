//! What a run writes in `--out`: `interactions.csv` (tidy, one row per interaction),
//! `run.json` (what was run, for `merge`), `summary.json` (means, standard errors, paired
//! t-tests) and PNG plots; and `merge`, which combines shard folders into one.

use super::stats::{PairedT, mean, paired_t, se};
use super::{Row, RunMeta, Shard};
use anyhow::{Context, Result, bail};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub const CSV_NAME: &str = "interactions.csv";
pub const META_NAME: &str = "run.json";
pub const SUMMARY_NAME: &str = "summary.json";
/// A `--population` run's drawn humans, one row per human with each drawn parameter.
pub const HUMANS_CSV: &str = "humans.csv";

/// The measures of the summary, in order.
pub const MEASURES: [&str; 4] = ["lane_progress", "collisions", "robot_reward", "success"];

fn measure(row: &Row, m: &str) -> Option<f64> {
    match m {
        "lane_progress" => row.lane_progress,
        "collisions" => row.collisions.map(f64::from),
        "robot_reward" => Some(row.robot_reward),
        "success" => Some(f64::from(row.success)),
        _ => None,
    }
}

pub fn write_csv(path: &Path, rows: &[Row]) -> Result<()> {
    let mut w = csv::Writer::from_path(path)
        .with_context(|| format!("cannot create {}", path.display()))?;
    for r in rows {
        w.serialize(r)?;
    }
    w.flush()
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

pub fn read_csv(path: &Path) -> Result<Vec<Row>> {
    let mut r =
        csv::Reader::from_path(path).with_context(|| format!("cannot read {}", path.display()))?;
    r.deserialize()
        .enumerate()
        .map(|(i, row)| row.with_context(|| format!("{} row {}", path.display(), i + 2)))
        .collect()
}

pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value)?;
    std::fs::write(path, text + "\n").with_context(|| format!("cannot write {}", path.display()))
}

#[derive(Clone, Copy, Debug, Serialize)]
pub struct MeanSe {
    pub mean: f64,
    pub se: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct Test {
    pub measure: String,
    pub a: String,
    pub b: String,
    /// Paired over humans on (a - b), per-human values averaged over interactions first.
    pub t: Option<f64>,
    pub df: f64,
    pub p: Option<f64>,
    pub mean_diff: f64,
}

#[derive(Clone, Copy, Debug, Serialize)]
pub struct FirstLast {
    /// Mean over humans of the first / last 10 interactions' mean.
    pub first: f64,
    pub last: f64,
    /// Paired over humans on (last - first).
    pub t: Option<f64>,
    pub p: Option<f64>,
}

#[derive(Clone, Debug, Serialize)]
pub struct EnvSummary {
    pub methods: BTreeMap<String, BTreeMap<String, MeanSe>>,
    pub tests: Vec<Test>,
    pub first10_vs_last10: BTreeMap<String, BTreeMap<String, FirstLast>>,
}

#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub simulation: String,
    pub environments: BTreeMap<String, EnvSummary>,
    pub humans: usize,
    pub interactions: usize,
    pub seed: u64,
    pub elapsed_s: f64,
    pub settings: serde_json::Value,
}

/// Per-human means of `m` over the interactions in `range`, keyed by human.
fn per_human(rows: &[&Row], m: &str, range: impl Fn(usize) -> bool) -> BTreeMap<usize, f64> {
    let mut acc: BTreeMap<usize, (f64, usize)> = BTreeMap::new();
    for r in rows.iter().filter(|r| range(r.interaction)) {
        if let Some(v) = measure(r, m) {
            let e = acc.entry(r.human).or_default();
            e.0 += v;
            e.1 += 1;
        }
    }
    acc.into_iter()
        .map(|(h, (s, n))| (h, s / n as f64))
        .collect()
}

/// Values of two per-human maps for the humans both have, in human order.
fn paired(a: &BTreeMap<usize, f64>, b: &BTreeMap<usize, f64>) -> (Vec<f64>, Vec<f64>) {
    a.iter()
        .filter_map(|(h, x)| b.get(h).map(|y| (*x, *y)))
        .unzip()
}

/// Paired t-tests of method `a` against `b` on every measure both have.
fn paired_tests(ra: &[&Row], rb: &[&Row], a: &str, b: &str) -> Vec<Test> {
    let mut tests = Vec::new();
    for m in MEASURES {
        let (x, y) = paired(&per_human(ra, m, |_| true), &per_human(rb, m, |_| true));
        if x.is_empty() {
            continue;
        }
        let t = paired_t(&x, &y);
        tests.push(Test {
            measure: m.to_string(),
            a: a.to_string(),
            b: b.to_string(),
            t: t.t,
            df: t.df,
            p: t.p,
            mean_diff: t.mean_diff,
        });
    }
    tests
}

pub fn summarize(rows: &[Row], meta: &RunMeta) -> Summary {
    let mut environments = BTreeMap::new();
    let n = meta.interactions;
    let k = 10.min(n);
    for env in &meta.environments {
        let env_rows: Vec<&Row> = rows.iter().filter(|r| &r.environment == env).collect();
        let of = |method: &str| -> Vec<&Row> {
            env_rows
                .iter()
                .copied()
                .filter(|r| r.method == method)
                .collect()
        };
        let mut methods = BTreeMap::new();
        let mut first_last = BTreeMap::new();
        for method in &meta.methods {
            let mr = of(method);
            let mut ms = BTreeMap::new();
            let mut fl = BTreeMap::new();
            for m in MEASURES {
                let ph = per_human(&mr, m, |_| true);
                if ph.is_empty() {
                    continue;
                }
                let v: Vec<f64> = ph.values().copied().collect();
                ms.insert(
                    m.to_string(),
                    MeanSe {
                        mean: mean(&v),
                        se: se(&v),
                    },
                );
                let first = per_human(&mr, m, |i| i < k);
                let last = per_human(&mr, m, |i| i >= n - k);
                let (l, f) = paired(&last, &first);
                let t: PairedT = paired_t(&l, &f);
                fl.insert(
                    m.to_string(),
                    FirstLast {
                        first: mean(&f),
                        last: mean(&l),
                        t: t.t,
                        p: t.p,
                    },
                );
            }
            methods.insert(method.clone(), ms);
            first_last.insert(method.clone(), fl);
        }
        // The second method is the baseline; every other is tested against it.
        let mut tests = Vec::new();
        if let Some(b) = meta.methods.get(1) {
            for a in meta.methods.iter().filter(|a| *a != b) {
                tests.extend(paired_tests(&of(a), &of(b), a, b));
            }
        }
        environments.insert(
            env.clone(),
            EnvSummary {
                methods,
                tests,
                first10_vs_last10: first_last,
            },
        );
    }
    Summary {
        simulation: meta.simulation.clone(),
        environments,
        humans: meta.humans,
        interactions: meta.interactions,
        seed: meta.seed,
        elapsed_s: meta.elapsed_s,
        settings: meta.settings.clone(),
    }
}

/// Sorts rows into the canonical order: environment (as listed), method (as listed), human,
/// interaction.
pub fn sort_rows(rows: &mut [Row], meta: &RunMeta) {
    let pos = |list: &[String], x: &str| list.iter().position(|e| e == x).unwrap_or(usize::MAX);
    rows.sort_by_key(|r| {
        (
            pos(&meta.environments, &r.environment),
            pos(&meta.methods, &r.method),
            r.human,
            r.interaction,
        )
    });
}

/// Writes a finished run (or shard): CSV, run.json, and for a whole run the summary and plots.
pub fn write_run(out: &Path, rows: &[Row], meta: &RunMeta) -> Result<Option<Summary>> {
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot create the output folder {}", out.display()))?;
    write_csv(&out.join(CSV_NAME), rows)?;
    write_json(&out.join(META_NAME), meta)?;
    if meta.shard != Shard::WHOLE {
        return Ok(None);
    }
    let summary = summarize(rows, meta);
    write_json(&out.join(SUMMARY_NAME), &summary)?;
    super::plots::write_plots(out, rows, meta)?;
    Ok(Some(summary))
}

pub fn read_meta(dir: &Path) -> Result<RunMeta> {
    let path = dir.join(META_NAME);
    let text = std::fs::read_to_string(&path).with_context(|| {
        format!(
            "cannot read {}: pass the folders that `simulate ... --shard i/n --out DIR` wrote",
            path.display()
        )
    })?;
    serde_json::from_str(&text)
        .with_context(|| format!("{} is not a run description", path.display()))
}

/// Combines shard folders into `out`: checks that they are the shards 1..n of one run, then
/// writes the whole run's CSV, summary and plots. The merged elapsed_s is the shards' sum.
pub fn merge(inputs: &[PathBuf], out: &Path) -> Result<(Summary, RunMeta)> {
    if inputs.is_empty() {
        bail!("simulate merge needs the shard folders: --inputs DIR1 DIR2 ...");
    }
    let metas: Vec<RunMeta> = inputs.iter().map(|d| read_meta(d)).collect::<Result<_>>()?;
    let first = &metas[0];
    let n = first.shard.count;
    let mut seen = vec![false; n];
    let mut rows = Vec::new();
    let mut elapsed = 0.0;
    for (dir, m) in inputs.iter().zip(&metas) {
        let same = m.simulation == first.simulation
            && m.humans == first.humans
            && m.interactions == first.interactions
            && m.seed == first.seed
            && m.human_spec == first.human_spec
            && m.settings == first.settings
            && m.methods == first.methods
            && m.environments == first.environments
            && m.shard.count == n;
        if !same {
            bail!(
                "{} is not a shard of the same run as {} (simulation, humans, interactions, seed, \
                 human spec, settings and shard count must all match)",
                dir.display(),
                inputs[0].display()
            );
        }
        let i = m.shard.index - 1;
        if seen[i] {
            bail!(
                "shard {}/{n} is given twice ({})",
                m.shard.index,
                dir.display()
            );
        }
        seen[i] = true;
        elapsed += m.elapsed_s;
        rows.extend(read_csv(&dir.join(CSV_NAME))?);
    }
    if let Some(missing) = seen.iter().position(|s| !s) {
        bail!(
            "shard {}/{n} is missing: pass all {n} shard folders",
            missing + 1
        );
    }
    let mut meta = first.clone();
    meta.shard = Shard::WHOLE;
    meta.elapsed_s = elapsed;
    sort_rows(&mut rows, &meta);
    let summary = write_run(out, &rows, &meta)?.expect("a whole run has a summary");
    // A population run's drawn humans: every shard lists them all, the same.
    let humans = inputs[0].join(HUMANS_CSV);
    if humans.is_file() {
        let text = std::fs::read_to_string(&humans)?;
        for dir in &inputs[1..] {
            if std::fs::read_to_string(dir.join(HUMANS_CSV)).ok().as_ref() != Some(&text) {
                bail!(
                    "{} has other drawn humans than {}",
                    dir.display(),
                    inputs[0].display()
                );
            }
        }
        std::fs::write(out.join(HUMANS_CSV), text)?;
        write_population_plots(out, &rows, &meta)?;
    }
    Ok((summary, meta))
}

/// The folder of a population run's plots: each comparison's per-human advantage against each
/// drawn parameter.
pub const POPULATION_PLOTS: &str = "population";

/// Each drawn human's advantage (its mean under method A minus under the baseline B, per
/// measure and environment) against each drawn parameter of humans.csv, in `out/population/`.
pub fn write_population_plots(out: &Path, rows: &[Row], meta: &RunMeta) -> Result<Vec<PathBuf>> {
    use super::param_plots::{Parameters, Value, write};
    let path = out.join(HUMANS_CSV);
    let mut reader =
        csv::Reader::from_path(&path).with_context(|| format!("cannot read {}", path.display()))?;
    let columns: Vec<String> = reader.headers()?.iter().skip(1).map(String::from).collect();
    let mut points = Vec::new();
    for rec in reader.records() {
        points.push(rec?.iter().skip(1).map(String::from).collect::<Vec<_>>());
    }
    let Some(baseline) = meta.methods.get(1) else {
        return Ok(Vec::new());
    };
    let mut values = Vec::new();
    for env in &meta.environments {
        let of = |method: &str| -> Vec<&Row> {
            rows.iter()
                .filter(|r| &r.environment == env && r.method == method)
                .collect()
        };
        let rb = of(baseline);
        for a in meta.methods.iter().filter(|a| *a != baseline) {
            let ra = of(a);
            for m in MEASURES {
                let (pa, pb) = (per_human(&ra, m, |_| true), per_human(&rb, m, |_| true));
                for (h, x) in &pa {
                    let Some(y) = pb.get(h) else { continue };
                    values.push(Value {
                        point: *h,
                        environment: env.clone(),
                        series: format!("{a} - {baseline}"),
                        measure: m.to_string(),
                        y: x - y,
                    });
                }
            }
        }
    }
    values.retain(|v| v.point < points.len());
    let params = Parameters {
        columns: &columns,
        points: &points,
        y_desc: "advantage per human (A - B)",
        zero_line: true,
    };
    write(&out.join(POPULATION_PLOTS), &params, &values)
}

//! `influence-sim analyze`: the paper's statistics and figures from logged data.

use crate::analysis::analyze::{self, LikertTest, Options};
use clap::{Args, ValueEnum};
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct AnalyzeArgs {
    /// A session folder, a participant or study folder (searched for trials.csv), or a
    /// `simulate` output folder (interactions.csv).
    pub data_dir: PathBuf,
    /// Where stats.json, stats.csv, report.md and the plots go (default: DATA_DIR/analysis).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Interactions averaged at each end for the first-vs-last (influence decay) comparison.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub first_last: u32,
    /// Omnibus test for the Likert items across conditions.
    #[arg(long, value_enum, default_value_t = LikertArg::Both)]
    pub likert_test: LikertArg,
    /// Leave out rows that cannot be used (a line cut short, a measure that is NaN) instead of
    /// failing on the first; the report lists each one.
    #[arg(long)]
    pub skip_bad_rows: bool,
    /// Also report each comparison's effect size (Cohen's d_z or f) and the participants needed
    /// for 80% and 90% power at alpha = .05, two-sided (power.csv, stats.json, report.md): for
    /// planning a study from a pilot.
    #[arg(long)]
    pub power: bool,
    /// Pool what differs: several studies (subjects become study/participant), several versions
    /// of a protocol, several completed sessions of one participant. Without it each is refused.
    #[arg(long)]
    pub pool: bool,
    /// Of a participant's several completed sessions, analyse only the last.
    #[arg(long)]
    pub latest: bool,
    /// Participants to leave out, comma-separated (e.g. P03,P06); the report lists them.
    #[arg(long, value_delimiter = ',')]
    pub exclude: Vec<String>,
    /// A CSV of participants to leave out, with columns `participant` and `reason`.
    #[arg(long)]
    pub exclusions: Option<PathBuf>,
}

#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum LikertArg {
    Friedman,
    RmAnova,
    Both,
}

pub fn run(args: &AnalyzeArgs) -> anyhow::Result<()> {
    let mut exclude = match &args.exclusions {
        Some(f) => crate::analysis::sources::read_exclusions(f)?,
        None => Default::default(),
    };
    for id in args
        .exclude
        .iter()
        .map(|s| s.trim())
        .filter(|s| !s.is_empty())
    {
        exclude
            .entry(id.to_string())
            .or_insert_with(|| "--exclude".to_string());
    }
    let selection = crate::analysis::sources::Selection {
        pool: args.pool,
        latest: args.latest,
        exclude,
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.data_dir.join("analysis"));
    let options = Options {
        out: out.clone(),
        decay_k: args.first_last as usize,
        likert_test: match args.likert_test {
            LikertArg::Friedman => LikertTest::Friedman,
            LikertArg::RmAnova => LikertTest::RmAnova,
            LikertArg::Both => LikertTest::Both,
        },
        skip_bad_rows: args.skip_bad_rows,
        power: args.power,
        selection,
    };
    let a = analyze::run(&args.data_dir, &options)?;
    // A machine-readable summary on stdout; the details are in the files.
    let files: Vec<String> = ["stats.json", "stats.csv", "report.md"]
        .iter()
        .map(|s| s.to_string())
        .chain(a.power.is_some().then(|| "power.csv".to_string()))
        .chain((!a.tlx.is_empty()).then(|| "tlx.csv".to_string()))
        .chain((a.text_answers > 0).then(|| "text_answers.csv".to_string()))
        .chain(a.plots.iter().flat_map(|png| {
            // Each figure's vector copies sit beside its PNG.
            let stem = png.strip_suffix(".png").unwrap_or(png);
            [png.clone(), format!("{stem}.svg"), format!("{stem}.pdf")]
        }))
        .collect();
    let summary = serde_json::json!({
        "out": out.display().to_string(),
        "subjects": a.subjects.len(),
        "sessions": a.sources.sessions.len(),
        "excluded": a.sources.excluded.len(),
        "observations": a.n_observations,
        "skipped_rows": a.skipped_rows,
        "bad_rows": a.bad_rows.len(),
        "conditions": a.conditions,
        "environments": a.environments,
        "measures": a.measures,
        "files": files,
    });
    println!("{summary}");
    Ok(())
}

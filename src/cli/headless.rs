//! `influence-sim headless`: a whole protocol with a simulated participant, or with many
//! (`--participants P01-P24 --jobs N`).

use crate::study::headless::{self, HeadlessOptions};
use crate::study::pilot;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct HeadlessArgs {
    /// Study protocol (TOML).
    #[arg(long)]
    pub protocol: PathBuf,
    /// Participant ID.
    #[arg(
        long,
        required_unless_present = "participants",
        conflicts_with = "participants"
    )]
    pub participant: Option<String>,
    /// Many participants, each run exactly as its own `--participant` run: a list of IDs and
    /// ranges, e.g. P01-P24 or P1-P3,P10.
    #[arg(long)]
    pub participants: Option<String>,
    /// With --participants: how many sessions run at once (default: the number of cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Simulated human: the built-in `lane_keeper`, a spec file with kind = "lane_keeper", or
    /// simulation 1's role-switching driver (e.g. humans/role_switching.toml).
    #[arg(
        long,
        required_unless_present = "population",
        conflicts_with = "population"
    )]
    pub human: Option<String>,
    /// Draw each participant from a population of role-switching drivers (e.g.
    /// humans/population_sim1.toml): participant number N is human N, drawn with the session's
    /// seed, as `simulate --population` draws them; the manifest names the draw.
    #[arg(long)]
    pub population: Option<PathBuf>,
    /// Where session data is written; an unfinished session of the participant here is resumed.
    #[arg(long, default_value = "data")]
    pub out: PathBuf,
    /// Override the protocol's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Use this planner for every block.
    #[arg(long)]
    pub planner: Option<String>,
    /// Start a second session of a participant who has completed the study (logged as
    /// `repeat_participant`); without it a completed participant is refused. With
    /// --participants, completed participants are skipped unless this is given.
    #[arg(long)]
    pub new_session: bool,
    /// With --participants: no progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs the session(s) and prints a JSON summary on stdout: one object for one participant, one
/// line per participant (in the order given) for many.
pub fn run(args: &HeadlessArgs) -> anyhow::Result<()> {
    let options = HeadlessOptions {
        protocol: args.protocol.clone(),
        participant: args.participant.clone().unwrap_or_default(),
        human: args.human.clone().unwrap_or_default(),
        out: args.out.clone(),
        seed: args.seed,
        planner: args.planner.clone(),
        new_session: args.new_session,
        population: args.population.clone(),
    };
    let Some(list) = &args.participants else {
        let report = headless::run(&options)?;
        println!("{}", serde_json::to_string(&report)?);
        return Ok(());
    };
    let ids =
        pilot::parse_participants(list).map_err(|e| anyhow::anyhow!("--participants: {e}"))?;
    let jobs = args.jobs.unwrap_or_else(rayon::current_num_threads);
    if jobs == 0 {
        anyhow::bail!("--jobs must be at least 1");
    }
    let bar = if args.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(ids.len() as u64)
    };
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} sessions")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    let pilot = pilot::run(&options, &ids, jobs, &|_| bar.inc(1))?;
    bar.finish_and_clear();
    for n in &pilot.notes {
        eprintln!("note: {n}");
    }
    let mut failed = Vec::new();
    let mut reports = pilot.reports.into_iter().peekable();
    for id in &ids {
        // A participant skipped as complete has its line too, in the order given.
        if let Some((_, dir)) = pilot.skipped.iter().find(|(s, _)| s == id) {
            let line = serde_json::json!({
                "participant": id,
                "skipped": if crate::study::resume::is_screened_out(dir) {
                    "screened out before"
                } else {
                    "completed before"
                },
                "session_dir": dir,
            });
            println!("{line}");
            continue;
        }
        let Some((id, r)) = reports.next_if(|(r, _)| r == id) else {
            continue;
        };
        match r {
            Ok(report) => println!("{}", serde_json::to_string(&report)?),
            Err(e) => {
                eprintln!("participant {id}: {e:#}");
                failed.push(id);
            }
        }
    }
    if !failed.is_empty() {
        anyhow::bail!(
            "{} of {} sessions failed ({}); the others are complete\n  fix: see each error above, \
             then run the same command again: completed sessions are left as they are, unfinished \
             ones resume",
            failed.len(),
            ids.len(),
            failed.join(", ")
        );
    }
    Ok(())
}

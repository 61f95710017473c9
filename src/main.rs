//! The `influence-sim` command line: parses, then calls into the library.

use clap::{Parser, Subcommand};
use influence_sim::cli::{
    analyze, calibrate, check, headless, repair, replay, run, simulate, solve, sweep,
};

/// A driving simulator for studies of robots that influence humans over long-term interaction.
///
/// With no subcommand, opens the launcher with the default protocol.
#[derive(Parser, Debug)]
#[command(name = "influence-sim", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// The windowed simulator: a study session, or free practice driving.
    Run(run::RunArgs),
    /// Run a whole protocol with a simulated participant, writing the files a real session writes.
    Headless(headless::HeadlessArgs),
    /// Reproduce the paper's simulations (sim1, sim2) headless; merge sharded runs.
    Simulate(simulate::SimulateArgs),
    /// Sweep options over a grid: plan the cells, run each (Slurm arrays too), collect a table.
    Sweep(sweep::SweepArgs),
    /// Re-simulate a logged session and verify every tick bit for bit.
    Replay(replay::ReplayArgs),
    /// Validate a protocol and show its timeline, length, orders and balance, writing nothing.
    Check(check::CheckArgs),
    /// Rebuild what a damaged session folder lost (its manifest.json) and report the rest.
    Repair(repair::RepairArgs),
    /// Statistics, report and plots from session or simulation data.
    Analyze(analyze::AnalyzeArgs),
    /// Run POMCPOW on the benchmark problems (Tiger, SimpleLightDark) and print JSON.
    Solve(solve::SolveArgs),
    /// Calibrate the wheel and pedals and save a profile.
    Calibrate(calibrate::CalibrateArgs),
}

fn main() {
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    let cli = Cli::parse();
    let result = match &cli.command {
        None => run::launcher(),
        Some(Command::Run(a)) => run::run(a),
        Some(Command::Headless(a)) => headless::run(a),
        Some(Command::Simulate(a)) => simulate::run(a),
        Some(Command::Sweep(a)) => sweep::run(a),
        Some(Command::Replay(a)) => replay::run(a),
        Some(Command::Check(a)) => check::run(a),
        Some(Command::Repair(a)) => repair::run(a),
        Some(Command::Analyze(a)) => analyze::run(a),
        Some(Command::Solve(a)) => solve::run(a),
        Some(Command::Calibrate(a)) => calibrate::run(a),
    };
    if let Err(err) = result {
        // Status 1 for every error; usage errors (clap's, and UsageError) exit with 2.
        eprintln!("error: {err:#}");
        // A flag that does not apply (cli::UsageError) is a usage error, like clap's.
        let usage = err
            .downcast_ref::<influence_sim::cli::UsageError>()
            .is_some();
        std::process::exit(if usage { 2 } else { 1 });
    }
}

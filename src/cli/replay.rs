//! `influence-sim replay`: re-simulate logged trials and verify them bit for bit, or (`--watch`)
//! play one trial back in the window.

use crate::replay::{self, Report};
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct ReplayArgs {
    /// A session folder (data/<study>/<participant>/<session-start>).
    pub session_dir: PathBuf,
    /// Play this trial (trial_overall in trials.csv) back in the window instead of verifying.
    #[arg(long, value_name = "TRIAL")]
    pub watch: Option<usize>,
    /// With --watch: which attempt of a redone trial (default: the completed one, else the last).
    #[arg(long, requires = "watch")]
    pub attempt: Option<u32>,
    /// With --watch: start paused at this tick.
    #[arg(long, value_name = "TICK", requires = "watch")]
    pub at: Option<usize>,
    /// With --watch: playback speed, times real time (1/16 to 16).
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// With --watch: write the window's frame as a PNG (with --exit-after or --exit-after-frames).
    #[arg(long, requires = "watch")]
    pub screenshot: Option<PathBuf>,
    /// With --watch: close the window after this many seconds.
    #[arg(long, requires = "watch")]
    pub exit_after: Option<f64>,
    /// With --watch: close the window at the K-th drawn frame (the one --screenshot saves).
    #[arg(long, value_name = "K", requires = "watch")]
    pub exit_after_frames: Option<u64>,
    /// With --watch: print a JSON line with frames, fps and the tick shown when the window closes.
    #[arg(long, requires = "watch")]
    pub fps: bool,
    /// With --watch: window size in pixels, WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x720", value_parser = super::run::parse_size)]
    pub size: (u32, u32),
    /// With --watch: present frames as fast as possible instead of at the display's rate.
    #[arg(long, requires = "watch")]
    pub no_vsync: bool,
    /// Check the logged controls only through their effect on the state, without asking the
    /// rebuilt planner and simulated human again (faster for a headless Unified session).
    #[arg(long, conflicts_with = "watch")]
    pub physics_only: bool,
}

/// Verifies the session; prints the JSON [`Report`] on stdout (also when a trial mismatches) and
/// fails, so the exit status is non-zero, unless every value matched.
pub fn run(args: &ReplayArgs) -> anyhow::Result<()> {
    if let Some(trial) = args.watch {
        return watch(args, trial);
    }
    let report = replay::replay_session_with(&args.session_dir, !args.physics_only)?;
    println!("{}", serde_json::to_string(&report)?);
    verdict(&report)
}

fn verdict(report: &Report) -> anyhow::Result<()> {
    if let Some(p) = report.chain.problems.first() {
        anyhow::bail!(
            "{}: {p}\n  The session's files were changed after it wrote them (its hash chain, \
             chain.csv, says so; {} problem(s) in all, listed in the JSON above). Restore the \
             files from a backup; `influence-sim repair SESSION_DIR --rechain` accepts the files \
             as they are now, and logs that it did.",
            report.session_dir.display(),
            report.chain.problems.len()
        );
    }
    match &report.first_mismatch {
        None => Ok(()),
        Some(m) => Err(anyhow::anyhow!(
            "replay of {} does not match the log: {m}\n  The physics, the measures or the logger \
             changed since this session was recorded, or its files were edited. If the change \
             was deliberate and this is a golden log, regenerate the golden logs (docs/replay.md).",
            report.session_dir.display()
        )),
    }
}

/// Loads the trial all the same, so that a wrong trial number gets the same answer as with the
/// window.
#[cfg(not(feature = "gui"))]
fn watch(args: &ReplayArgs, trial: usize) -> anyhow::Result<()> {
    use crate::replay::recording::{Recording, TrialChoice};
    let choice = TrialChoice {
        trial,
        attempt: args.attempt,
    };
    Recording::load(&args.session_dir, &choice)?;
    anyhow::bail!(
        "this influence-sim was built without the `gui` feature, so it cannot play a trial \
         back in a window; run `influence-sim replay {}` without --watch to verify the log, or \
         rebuild with default features",
        args.session_dir.display()
    )
}

/// Loads the trial (and rebuilds its belief) before opening the window, so that a wrong trial
/// number is reported at once, with or without a display.
#[cfg(feature = "gui")]
fn watch(args: &ReplayArgs, trial: usize) -> anyhow::Result<()> {
    use crate::app::{self, Watch};
    use crate::replay::playback::Playback;
    use crate::replay::recording::{Recording, TrialChoice};
    if let Some(s) = args.exit_after
        && !(s.is_finite() && s > 0.0)
    {
        anyhow::bail!("--exit-after must be a positive number of seconds, got {s}");
    }
    if args.exit_after_frames == Some(0) {
        anyhow::bail!("--exit-after-frames must be at least 1");
    }
    if args.screenshot.is_some() && args.exit_after.is_none() && args.exit_after_frames.is_none() {
        anyhow::bail!(
            "--screenshot needs --exit-after SECONDS or --exit-after-frames K (when to take it)"
        );
    }
    if !(args.speed.is_finite() && args.speed > 0.0) {
        anyhow::bail!("--speed must be a positive number, got {}", args.speed);
    }
    let choice = TrialChoice {
        trial,
        attempt: args.attempt,
    };
    let rec = Recording::load(&args.session_dir, &choice)?;
    if std::env::var_os("DISPLAY").is_none() && std::env::var_os("WAYLAND_DISPLAY").is_none() {
        anyhow::bail!(
            "cannot open a window: neither DISPLAY nor WAYLAND_DISPLAY is set. On a machine \
             without a display, run `influence-sim replay {}` without --watch to verify the log, \
             or wrap the command in `xvfb-run -a` (with --screenshot to see a frame)",
            args.session_dir.display()
        );
    }
    let title = format!(
        "influence-sim - replay - {} trial {}",
        rec.participant, rec.row.trial_overall
    );
    let playback = match args.at {
        Some(t) => Playback::paused_at(rec, t),
        None => Playback::new(rec),
    }
    .with_speed(args.speed);
    let opts = app::Options {
        title,
        size: args.size,
        screenshot: args.screenshot.clone(),
        exit_after: args.exit_after,
        exit_after_frames: args.exit_after_frames,
        vsync: !args.no_vsync,
        ..Default::default()
    };
    let input = crate::input::hub::InputHub::new(
        crate::input::hub::InputMode::Keyboard,
        crate::input::Profile::default(),
    );
    let summary = app::window::run(Box::new(Watch::new(playback)), input, opts)?;
    if args.fps {
        println!("{}", serde_json::to_string(&summary)?);
    }
    if let Some(p) = &args.screenshot
        && summary.screenshot.is_none()
    {
        anyhow::bail!(
            "the window closed before the screenshot {} was taken",
            p.display()
        );
    }
    Ok(())
}

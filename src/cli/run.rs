//! `influence-sim run` (and the bare `influence-sim`): the windowed program.

use crate::world::SceneKind;
use clap::{Args, ValueEnum};
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum InputChoice {
    Auto,
    Wheel,
    Keyboard,
}

#[derive(Args, Debug, Clone)]
pub struct RunArgs {
    /// Study protocol (TOML); the launcher's default is study_protocols/demo.toml.
    #[arg(long)]
    pub protocol: Option<PathBuf>,
    /// Participant ID (letters, digits, '-' and '_'). Alone (without --protocol) it resumes the
    /// participant's unfinished session, or opens the launcher with the ID filled in.
    #[arg(long)]
    pub participant: Option<String>,
    /// With --protocol and --participant: start a second session of a participant who has
    /// completed the study (logged as `repeat_participant`); without it a completed participant
    /// is refused.
    #[arg(long, requires = "protocol", requires = "participant")]
    pub new_session: bool,
    /// Free practice driving, without a protocol.
    #[arg(long)]
    pub practice: bool,
    /// Scene for practice mode.
    #[arg(long, value_enum, default_value = "highway")]
    pub scene: SceneKind,
    /// Add an autonomous car in practice mode: hold-lane, or a planner (stackelberg, noise,
    /// one-step, latent, unified) with its default parameters, planning on its own thread.
    #[arg(long)]
    pub robot: Option<String>,
    /// Input device.
    #[arg(long, value_enum, default_value = "auto")]
    pub input: InputChoice,
    /// Where session data is written.
    #[arg(long, default_value = "data")]
    pub out: PathBuf,
    /// Write the window's frame as a PNG (with --exit-after).
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
    /// Exit after this many seconds (for screenshots and tests).
    #[arg(long)]
    pub exit_after: Option<f64>,
    /// Print a JSON line with the frames per second when the window closes.
    #[arg(long)]
    pub fps: bool,
    /// Present frames as fast as possible instead of at the display's refresh rate.
    #[arg(long)]
    pub no_vsync: bool,
    /// Window size in pixels, WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x720", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Open a second window for the experimenter's monitor: the study's progress, the robot's
    /// planner and its live belief, and buttons for pause, redo, skip and save-and-quit. The
    /// participant's window keeps the keyboard.
    #[arg(long)]
    pub operator_window: bool,
    /// Write the operator window's frame as a PNG, with --screenshot's (needs --operator-window).
    #[arg(long, requires = "operator_window", requires = "screenshot")]
    pub operator_screenshot: Option<PathBuf>,
    /// Wheel profile (default: the one `influence-sim calibrate` saved in the config directory).
    #[arg(long)]
    pub profile: Option<PathBuf>,
}

pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let err = || format!("expected WIDTHxHEIGHT such as 1280x720, got '{s}'");
    let (w, h) = s.split_once('x').ok_or_else(err)?;
    let w: u32 = w.trim().parse().map_err(|_| err())?;
    let h: u32 = h.trim().parse().map_err(|_| err())?;
    if w < 64 || h < 64 || w > 8192 || h > 8192 {
        return Err(format!("window size {w}x{h} is outside 64..8192"));
    }
    Ok((w, h))
}

/// Physics step of practice driving (s), the protocol default.
pub const PRACTICE_DT: f64 = 0.05;

pub fn run(args: &RunArgs) -> anyhow::Result<()> {
    if let Some(s) = args.exit_after
        && !(s.is_finite() && s > 0.0)
    {
        anyhow::bail!("--exit-after must be a positive number of seconds, got {s}");
    }
    if args.screenshot.is_some() && args.exit_after.is_none() {
        anyhow::bail!("--screenshot needs --exit-after SECONDS (when to take it)");
    }
    if args.practice && args.operator_window {
        anyhow::bail!(
            "--operator-window shows a study session; free practice (--practice) has none. Start \
             a session with --protocol FILE --participant ID, or open the launcher"
        );
    }
    if args.practice {
        practice(args)
    } else {
        study(args)
    }
}

/// Where the launcher looks for protocols, and the one it selects.
pub const PROTOCOL_DIR: &str = "study_protocols";
pub const DEFAULT_PROTOCOL: &str = "demo.toml";

/// The launcher's protocols: ./study_protocols, else the folder of the source tree this binary
/// was built from, so that `target/release/influence-sim` started from another folder (or a
/// desktop shortcut) still offers them.
#[cfg(feature = "gui")]
fn protocol_dir() -> std::path::PathBuf {
    let here = std::path::PathBuf::from(PROTOCOL_DIR);
    let built = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(PROTOCOL_DIR);
    if !here.is_dir() && built.is_dir() {
        built
    } else {
        here
    }
}

#[cfg(not(feature = "gui"))]
fn study(_args: &RunArgs) -> anyhow::Result<()> {
    practice(_args)
}

/// A study session in the window: straight into the protocol with `--protocol` and
/// `--participant` (resuming the participant's unfinished session of it, if any); with
/// `--participant` alone the participant's unfinished session (any study), else the launcher
/// (protocols in study_protocols/, demo.toml selected).
#[cfg(feature = "gui")]
fn study(args: &RunArgs) -> anyhow::Result<()> {
    use crate::app::{self, StudyApp};
    use crate::study::session::NewSession;
    let (activity, title) = match (&args.protocol, &args.participant) {
        (Some(p), Some(id)) => {
            let cfg = NewSession {
                out_root: args.out.clone(),
                protocol_path: p.clone(),
                participant: id.clone(),
                new_session: args.new_session,
                ..Default::default()
            };
            let a = StudyApp::start(&cfg)?;
            tracing::info!(dir = %a.session_dir().unwrap_or_default().display(), "session started");
            (a, format!("influence-sim - {id}"))
        }
        (None, Some(id)) => {
            let a = StudyApp::for_participant(&protocol_dir(), DEFAULT_PROTOCOL, &args.out, id)?;
            (a, format!("influence-sim - {id}"))
        }
        (Some(_), None) => anyhow::bail!(
            "--protocol needs --participant: give both to start a session directly, \
             --participant alone to resume that participant's unfinished session, or neither to \
             choose in the launcher"
        ),
        (None, None) => {
            let dir = protocol_dir();
            if !dir.is_dir() {
                tracing::warn!(
                    "no {PROTOCOL_DIR}/ folder here: run influence-sim from the project folder, \
                     or pass --protocol FILE --participant ID"
                );
            }
            (
                StudyApp::launcher(&dir, DEFAULT_PROTOCOL, &args.out),
                "influence-sim - launcher".to_string(),
            )
        }
    };
    let input = input_hub(args.input, args.profile.as_deref())?;
    let opts = app::Options {
        title,
        size: args.size,
        screenshot: args.screenshot.clone(),
        exit_after: args.exit_after,
        vsync: !args.no_vsync,
        operator_window: args.operator_window,
        operator_screenshot: args.operator_screenshot.clone(),
        ..Default::default()
    };
    let summary =
        app::exit_note::catch_display_loss(|| app::window::run(Box::new(activity), input, opts));
    // The window returned: whatever follows is the program's own exit (app::exit_note).
    app::exit_note::disarm();
    finish(args, &summary?)
}

#[cfg(feature = "gui")]
fn finish(args: &RunArgs, summary: &crate::app::Summary) -> anyhow::Result<()> {
    if args.fps {
        println!("{}", serde_json::to_string(summary)?);
    }
    if let Some(p) = &args.screenshot
        && summary.screenshot.is_none()
    {
        anyhow::bail!(
            "the window closed before the screenshot {} was taken",
            p.display()
        );
    }
    if let Some(p) = &args.operator_screenshot
        && summary.operator_screenshot.is_none()
    {
        anyhow::bail!(
            "the window closed before the operator window's screenshot {} was taken",
            p.display()
        );
    }
    Ok(())
}

#[cfg(not(feature = "gui"))]
fn practice(_args: &RunArgs) -> anyhow::Result<()> {
    anyhow::bail!(
        "this influence-sim was built without the `gui` feature, so it has no window; \
         run `influence-sim headless ...`, or rebuild with default features"
    )
}

#[cfg(feature = "gui")]
fn practice(args: &RunArgs) -> anyhow::Result<()> {
    use crate::app::drive::robot_by_name;
    use crate::app::{self, Drive, Practice};
    use crate::world::World;
    let world = World::from_kind(args.scene, PRACTICE_DT);
    let robot = robot_by_name(
        args.robot.as_deref().unwrap_or("none"),
        &world,
        crate::study::protocol::DEFAULT_PLANNING_PERIOD,
    )?;
    let drive = Drive::new(world, robot);
    let input = input_hub(args.input, args.profile.as_deref())?;
    let opts = app::Options {
        title: format!("influence-sim - practice - {}", args.scene.name()),
        size: args.size,
        screenshot: args.screenshot.clone(),
        exit_after: args.exit_after,
        vsync: !args.no_vsync,
        ..Default::default()
    };
    let summary = app::window::run(Box::new(Practice::new(drive)), input, opts)?;
    finish(args, &summary)
}

/// The input hub for `--input`, with the wheel profile and gilrs when a wheel may be used.
#[cfg(feature = "gui")]
pub fn input_hub(
    choice: InputChoice,
    profile: Option<&std::path::Path>,
) -> anyhow::Result<crate::input::hub::InputHub> {
    use crate::input::gamepad::GilrsSource;
    use crate::input::hub::{InputHub, InputMode};
    use crate::input::{Profile, RawEvent};
    let path = match profile {
        Some(p) => p.to_path_buf(),
        None => Profile::default_path()?,
    };
    let (profile, found) = Profile::load_or_default(&path)?;
    let mode = match choice {
        InputChoice::Auto => InputMode::Auto,
        InputChoice::Wheel => InputMode::Wheel,
        InputChoice::Keyboard => InputMode::Keyboard,
    };
    let mut hub = InputHub::new(mode, profile);
    if mode != InputMode::Keyboard {
        match GilrsSource::new() {
            Ok(src) => {
                if src.initially_connected() {
                    hub.wheel.name = src.device_name().unwrap_or_else(|| "wheel".into());
                    hub.wheel.handle(0.0, RawEvent::Connected);
                    if !found {
                        tracing::warn!(
                            "no wheel profile at {}; using defaults - run `influence-sim calibrate`",
                            path.display()
                        );
                    }
                }
                hub.add_source(Box::new(src));
            }
            Err(e) if mode == InputMode::Wheel => return Err(e),
            Err(e) => tracing::warn!("no game controller support: {e:#}; using the keyboard"),
        }
    }
    Ok(hub)
}

/// The bare `influence-sim`: the launcher with the default protocol.
pub fn launcher() -> anyhow::Result<()> {
    use clap::Parser;
    #[derive(Parser)]
    struct Bare {
        #[command(flatten)]
        run: RunArgs,
    }
    let args = Bare::parse_from(["influence-sim"]).run;
    run(&args)
}

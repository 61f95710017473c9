//! `influence-sim calibrate`: the wheel and pedal calibration wizard.

use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct CalibrateArgs {
    /// Where to save the profile (default: wheel.toml in the user's config directory).
    #[arg(long)]
    pub profile: Option<PathBuf>,
    /// Physical rotation of the wheel from lock to lock, in degrees (the G29 turns 900).
    #[arg(long, default_value_t = 900.0)]
    pub lock_to_lock: f64,
}

#[cfg(not(feature = "gui"))]
pub fn run(_args: &CalibrateArgs) -> anyhow::Result<()> {
    anyhow::bail!(
        "this influence-sim was built without the `gui` feature; rebuild with default features to calibrate a wheel"
    )
}

#[cfg(feature = "gui")]
pub fn run(args: &CalibrateArgs) -> anyhow::Result<()> {
    use crate::app::{self, Calibrate};
    use crate::input::Profile;
    if !(args.lock_to_lock.is_finite() && (90.0..=3600.0).contains(&args.lock_to_lock)) {
        anyhow::bail!(
            "--lock-to-lock must be between 90 and 3600 degrees, got {}",
            args.lock_to_lock
        );
    }
    let path = match &args.profile {
        Some(p) => p.clone(),
        None => Profile::default_path()?,
    };
    let (mut base, _) = Profile::load_or_default(&path)?;
    base.wheel.lock_to_lock_deg = args.lock_to_lock;
    let hub = super::run::input_hub(super::run::InputChoice::Wheel, args.profile.as_deref())?;
    let opts = app::Options {
        title: "influence-sim - calibrate".into(),
        ..Default::default()
    };
    let started = std::time::SystemTime::now();
    let run = app::window::run(Box::new(Calibrate::new(base, path.clone())), hub, opts);
    if let Err(e) = &run
        && let Some(app::window::NoDisplay(why)) = e.downcast_ref::<app::window::NoDisplay>()
    {
        anyhow::bail!(
            "calibrate needs a display, and the wheel and pedals plugged into this machine \
             (cannot open a window: {why})\n  \
             fix: run `influence-sim calibrate` at the computer the wheel is plugged into; a \
             profile can also be copied there as {}",
            path.display()
        );
    }
    run?;
    let saved = std::fs::metadata(&path)
        .and_then(|m| m.modified())
        .is_ok_and(|t| t >= started);
    if !saved {
        anyhow::bail!(
            "calibration cancelled: no profile was saved\n  fix: plug in the wheel and pedals, run \
             `influence-sim calibrate` again and confirm each step with Enter"
        );
    }
    eprintln!("wheel profile: {}", path.display());
    Ok(())
}

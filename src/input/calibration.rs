//! Calibration profile: where the wheel's centre and locks are and where each pedal rests and
//! bottoms out, in gilrs' normalised units (-1..1 over the evdev range). Saved as TOML in the
//! user's config directory.

use super::curves::ResponseCurve;
use anyhow::Context;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The wheel: raw value at centre and at full left / full right lock.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WheelCalibration {
    pub centre: f32,
    pub left: f32,
    pub right: f32,
    /// Physical rotation from lock to lock (degrees); the G29 turns 900.
    pub lock_to_lock_deg: f64,
}

impl Default for WheelCalibration {
    fn default() -> Self {
        WheelCalibration {
            centre: 0.0,
            left: -1.0,
            right: 1.0,
            lock_to_lock_deg: 900.0,
        }
    }
}

impl WheelCalibration {
    /// Wheel position in [-1, 1], positive to the left (the world's sign for curvature), with each
    /// side scaled by its own half range so that an off-centre centre still reaches both locks.
    pub fn position(&self, raw: f32) -> f64 {
        let (raw, c) = (raw as f64, self.centre as f64);
        let half = if raw < c {
            c - self.left as f64
        } else {
            self.right as f64 - c
        };
        if half.abs() < 1e-6 {
            return 0.0;
        }
        // Left lock reads lower than centre on the G29 (CARLO: steering = -axis0 / 2).
        ((c - raw) / half.abs()).clamp(-1.0, 1.0)
    }
}

/// One pedal: raw value at rest and fully pressed (for the G29, 255 -> +1 and 0 -> -1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PedalCalibration {
    pub rest: f32,
    pub pressed: f32,
    /// Travel near rest ignored (fraction of full travel), so a resting foot does not brake.
    pub deadzone: f64,
}

impl Default for PedalCalibration {
    fn default() -> Self {
        PedalCalibration {
            rest: 1.0,
            pressed: -1.0,
            deadzone: 0.02,
        }
    }
}

impl PedalCalibration {
    /// Pedal travel in [0, 1], 0 = released; works whichever way round rest and pressed are.
    pub fn travel(&self, raw: f32) -> f64 {
        let span = self.pressed as f64 - self.rest as f64;
        if span.abs() < 1e-6 {
            return 0.0;
        }
        let p = ((raw as f64 - self.rest as f64) / span).clamp(0.0, 1.0);
        if p <= self.deadzone {
            0.0
        } else {
            (p - self.deadzone) / (1.0 - self.deadzone)
        }
    }
}

/// A saved calibration and the driver's preferences.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Profile {
    pub wheel: WheelCalibration,
    pub throttle: PedalCalibration,
    pub brake: PedalCalibration,
    pub clutch: PedalCalibration,
    /// Wheel rotation lock to lock that gives full steering authority (degrees): less than the
    /// physical 900 so that a lane change does not need huge arm movements.
    pub steer_range_deg: f64,
    pub steer_curve: ResponseCurve,
    pub pedal_curve: ResponseCurve,
    /// Whether the clutch must also be touched before a trial starts (every G29 pedal by default).
    pub require_clutch: bool,
}

impl Default for Profile {
    fn default() -> Self {
        Profile {
            wheel: WheelCalibration::default(),
            throttle: PedalCalibration::default(),
            brake: PedalCalibration::default(),
            clutch: PedalCalibration::default(),
            steer_range_deg: 450.0,
            steer_curve: ResponseCurve::Linear,
            pedal_curve: ResponseCurve::Linear,
            require_clutch: true,
        }
    }
}

impl Profile {
    /// Steering command in [-1, 1] from the raw wheel value: calibrated position, scaled from the
    /// physical lock to the steering range, through the steering curve.
    pub fn steer(&self, raw: f32) -> f64 {
        let ratio = self.wheel.lock_to_lock_deg / self.steer_range_deg.max(1.0);
        self.steer_curve
            .steer((self.wheel.position(raw) * ratio).clamp(-1.0, 1.0))
    }

    pub fn pedal(&self, cal: &PedalCalibration, raw: f32) -> f64 {
        self.pedal_curve.pedal(cal.travel(raw))
    }

    /// `<config dir>/influence-sim/wheel.toml`.
    pub fn default_path() -> anyhow::Result<PathBuf> {
        let dirs = directories::ProjectDirs::from("", "", "influence-sim").context(
            "could not find a config directory (is $HOME set?); pass a profile path instead",
        )?;
        Ok(dirs.config_dir().join("wheel.toml"))
    }

    pub fn load(path: &Path) -> anyhow::Result<Profile> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("reading the wheel profile {}", path.display()))?;
        toml::from_str(&text).with_context(|| {
            format!(
                "the wheel profile {} is not valid; run `influence-sim calibrate` to redo it",
                path.display()
            )
        })
    }

    /// The saved profile, or the defaults (with a note) when there is none yet.
    pub fn load_or_default(path: &Path) -> anyhow::Result<(Profile, bool)> {
        if path.exists() {
            Ok((Profile::load(path)?, true))
        } else {
            Ok((Profile::default(), false))
        }
    }

    pub fn save(&self, path: &Path) -> anyhow::Result<()> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("creating the config directory {}", dir.display()))?;
        }
        let text = toml::to_string_pretty(self)?;
        std::fs::write(path, text)
            .with_context(|| format!("writing the wheel profile {}", path.display()))
    }
}

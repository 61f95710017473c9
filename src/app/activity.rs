//! The screen/state layer the window hosts. Practice driving and the calibration wizard are
//! activities; the study manager's screens (launcher, instructions, trials, surveys) plug in the
//! same way, through an adapter here in `app` (the core never sees winit or egui).

use super::drive::{Drive, Hold, Phase};
use crate::input::Profile;
use crate::input::hub::InputHub;
use crate::input::wizard::{CalibrationWizard, Step};
use crate::render::view::CarLights;
use crate::ui::calibration::{WizardView, draw_wizard};
use crate::ui::{HudInfo, draw_hud};
use crate::world::{CarState, Scene};
use std::path::PathBuf;

/// Keys an activity may react to (beyond driving, which the input hub handles).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UiKey {
    Enter,
    Escape,
    Space,
}

/// What the window gives an activity each frame.
pub struct Frame<'a> {
    /// Seconds since the window opened.
    pub now: f64,
    /// Seconds since the last frame.
    pub dt: f64,
    pub input: &'a mut InputHub,
    /// The window has the keyboard focus, or has never had it (a bare X server gives none).
    pub focused: bool,
    /// The window has never had the keyboard focus: keys may go elsewhere. A study trial never
    /// runs so (`app::study`); free practice does.
    pub never_focused: bool,
    pub pressed: &'a [UiKey],
}

/// The scene to draw this frame, with interpolated cars.
pub struct SceneFrame<'a> {
    pub scene: &'a Scene,
    /// What the (human, robot) cars signal ([`super::lights`]); none by default.
    pub lights: (CarLights, CarLights),
    pub human: CarState,
    pub robot: Option<CarState>,
}

pub trait Activity {
    fn update(&mut self, f: &mut Frame<'_>);
    fn ui(&mut self, ctx: &egui::Context);
    /// Sees (and may drop) this frame's egui input before any widget does.
    fn filter_input(&mut self, _raw: &mut egui::RawInput) {}
    fn scene(&self) -> Option<SceneFrame<'_>>;
    /// True when the window should close.
    fn done(&self) -> bool {
        false
    }
    /// Short description for summaries (e.g. the scene's name).
    fn label(&self) -> String;
    /// The window's title now, where it follows what is on screen (the launcher, then the
    /// session); None keeps the title the window opened with.
    fn title(&self) -> Option<String> {
        None
    }
    /// The autonomous car's planner-thread counters, where it plans on one (for summaries).
    fn robot_stats(&self) -> Option<crate::trial::DriverStats> {
        None
    }
    /// What the operator's own window shows (`run --operator-window`); None where there is
    /// nothing for an operator (free practice).
    fn operator_view(&mut self) -> Option<crate::ui::operator::OperatorView> {
        None
    }
    /// A button in the operator's window was pressed: the same as the operator's chord.
    fn operator(&mut self, _op: crate::study::session::Operator) {}
    /// Points at the right edge that a side panel covers: the scene is fitted left of them.
    fn scene_inset(&self) -> f32 {
        0.0
    }
}

/// Free driving in one scene (`run --practice`).
pub struct Practice {
    pub drive: Drive,
    hud: HudInfo,
    quit: bool,
}

impl Practice {
    pub fn new(drive: Drive) -> Self {
        Practice {
            drive,
            hud: HudInfo::default(),
            quit: false,
        }
    }
}

impl Activity for Practice {
    fn update(&mut self, f: &mut Frame<'_>) {
        if f.pressed.contains(&UiKey::Escape) {
            self.quit = true;
        }
        let hold = Hold {
            focus_lost: !f.focused,
            device: f.input.block().map(|b| b.message()),
        };
        for e in f.input.wheel.drain_events() {
            let what = if e.connected {
                "connected"
            } else {
                "disconnected"
            };
            tracing::info!(t = e.t, device = %e.name, "input device {what}");
        }
        let input = f.input.input();
        self.drive.update(f.dt, input, &hold);
        let d = &self.drive;
        let speed = d.state().human.speed;
        self.hud = HudInfo {
            score: d.measures().human_score,
            speed_kmh: speed * 3.6,
            trial_label: format!("Practice {}", d.trial_number),
            countdown: match d.phase {
                Phase::Countdown { left } => Some(left),
                _ => None,
            },
            message: match &d.phase {
                Phase::Waiting(m) | Phase::Paused { reason: m } => Some(m.clone()),
                _ => None,
            },
            result: match d.phase {
                Phase::Finished { .. } => d.last_score,
                _ => None,
            },
            collision: d.state().in_contact,
            footer: format!(
                "{} - {} - Esc to quit",
                d.world.scene.kind.name(),
                if f.input.uses_wheel() {
                    "wheel and pedals"
                } else {
                    "arrows / WASD"
                }
            ),
            ..Default::default()
        };
    }

    fn ui(&mut self, ctx: &egui::Context) {
        draw_hud(ctx, &self.hud);
    }

    fn scene(&self) -> Option<SceneFrame<'_>> {
        let (human, robot) = self.drive.render_cars();
        Some(SceneFrame {
            scene: &self.drive.world.scene,
            lights: Default::default(),
            human,
            robot,
        })
    }

    fn done(&self) -> bool {
        self.quit
    }

    fn label(&self) -> String {
        self.drive.world.scene.kind.name().to_string()
    }

    fn robot_stats(&self) -> Option<crate::trial::DriverStats> {
        self.drive.robot_stats()
    }
}

/// The calibration wizard (`calibrate`): feeds raw wheel events to the wizard, saves the profile.
pub struct Calibrate {
    wizard: CalibrationWizard,
    path: PathBuf,
    view: WizardView,
    saved: Option<Result<PathBuf, String>>,
    quit: bool,
}

impl Calibrate {
    pub fn new(base: Profile, path: PathBuf) -> Self {
        Calibrate {
            wizard: CalibrationWizard::new(base),
            path,
            view: WizardView::default(),
            saved: None,
            quit: false,
        }
    }

    /// Where the profile went, once saved.
    pub fn saved(&self) -> Option<&Result<PathBuf, String>> {
        self.saved.as_ref()
    }
}

impl Activity for Calibrate {
    fn update(&mut self, f: &mut Frame<'_>) {
        for ev in &f.input.last_events {
            self.wizard.handle(*ev);
        }
        if f.pressed.contains(&UiKey::Escape) {
            self.quit = true;
        }
        if f.pressed.contains(&UiKey::Enter) {
            if self.wizard.is_done() {
                self.quit = true;
            } else {
                self.wizard.confirm();
                if self.wizard.is_done() {
                    self.saved = Some(
                        self.wizard
                            .profile()
                            .save(&self.path)
                            .map(|_| self.path.clone())
                            .map_err(|e| format!("{e:#}")),
                    );
                }
            }
        }
        let (live, min, max) = self.wizard.live();
        let step = match self.wizard.step {
            Step::Wheel => "Step 1 of 4: steering wheel",
            Step::Pedal(crate::input::AxisCode::Throttle) => "Step 2 of 4: throttle",
            Step::Pedal(crate::input::AxisCode::Brake) => "Step 3 of 4: brake",
            Step::Pedal(_) => "Step 4 of 4: clutch",
            Step::Done => "Done",
        };
        let connected = f.input.wheel.is_connected();
        // Without a wheel there is nothing to calibrate: say that first, and large.
        let title = if connected || self.saved.is_some() {
            step.to_string()
        } else {
            "No wheel found".to_string()
        };
        self.view = WizardView {
            title,
            instruction: match &self.saved {
                Some(Ok(p)) => format!("Saved to {}. Press Enter to close.", p.display()),
                Some(Err(e)) => format!("Could not save the profile: {e}"),
                None if !connected => "Plug in the wheel and pedals: the calibration starts when \
                                        the wheel is found."
                    .to_string(),
                None => self.wizard.instruction().to_string(),
            },
            live,
            min,
            max,
            error: self.wizard.error.clone(),
            status: if connected {
                "Wheel connected. Esc cancels without saving.".to_string()
            } else {
                "Esc cancels (nothing is saved).".to_string()
            },
        };
    }

    fn ui(&mut self, ctx: &egui::Context) {
        draw_wizard(ctx, &self.view);
    }

    fn scene(&self) -> Option<SceneFrame<'_>> {
        None
    }

    fn done(&self) -> bool {
        self.quit
    }

    fn label(&self) -> String {
        "calibrate".to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::hub::{InputHub, InputMode};

    /// Without a wheel the wizard says so first (its title), not "Step 1 of 4".
    #[test]
    fn the_wizard_without_a_wheel_says_no_wheel_found_first() {
        let tmp = tempfile::tempdir().unwrap();
        let mut c = Calibrate::new(Profile::default(), tmp.path().join("wheel.toml"));
        let mut hub = InputHub::new(InputMode::Wheel, Profile::default());
        hub.update(0.0, 0.05);
        c.update(&mut Frame {
            now: 0.0,
            dt: 0.05,
            input: &mut hub,
            focused: true,
            never_focused: false,
            pressed: &[],
        });
        assert_eq!(c.view.title, "No wheel found");
        assert!(
            c.view.instruction.contains("Plug in"),
            "{}",
            c.view.instruction
        );
    }
}

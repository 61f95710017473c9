//! Free practice driving in the window (`run --practice`): trials one after another, each a
//! [`Trial`] of the core's trial runner with a countdown, physics at the world's fixed dt,
//! pauses (focus lost, device unplugged, pedals silent) and the score r_H (eq. U2) as it changes.
//! Nothing is logged to disk: it is for getting used to the wheel, not for data. Free of winit
//! and wgpu so that it is tested like the core.

use super::clock::FixedStep;
use super::interpolate::lerp_car;
use crate::influence::history::InteractionEvents;
use crate::input::DriverInput;
use crate::input::mapping::{SteeringFeel, to_control};
use crate::trial::{DriverStats, RobotDriver, Trial, TrialSpec};
use crate::world::{CarState, State, TrialMeasures, World};

/// Seconds of countdown before a trial and after a pause.
pub const COUNTDOWN: f64 = 3.0;
/// Seconds the end-of-trial score stays on screen.
pub const RESULT_TIME: f64 = 2.5;
/// A practice trial ends after this long even if the car is still in the scene.
pub const MAX_TRIAL_TIME: f64 = 120.0;

#[derive(Clone, Debug, PartialEq)]
pub enum Phase {
    /// Cannot start: the reason is shown (e.g. "press each pedal once").
    Waiting(String),
    Countdown {
        left: f64,
    },
    Running,
    /// A trial interrupted; `reason` is shown until it clears, then a countdown resumes.
    Paused {
        reason: String,
    },
    /// The trial ended; its score is shown for a moment.
    Finished {
        left: f64,
    },
}

/// What may stop the car this frame, besides the phase machine itself.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Hold {
    pub focus_lost: bool,
    /// A device problem (unplugged, pedals silent), with its message.
    pub device: Option<String>,
}

impl Hold {
    fn reason(&self) -> Option<String> {
        if self.focus_lost {
            Some("Paused: the window lost focus. Click on it to continue.".to_string())
        } else {
            self.device.clone()
        }
    }
}

/// A logged event (pause, resume, trial end) at session time `t`.
#[derive(Clone, Debug, PartialEq)]
pub struct DriveEvent {
    pub t: f64,
    pub what: String,
}

pub struct Drive {
    pub world: World,
    /// The state before the last tick, for drawing between the two.
    prev: State,
    trial: Trial,
    /// What `run --robot` called the robot.
    robot_name: String,
    /// 1-based trial number.
    pub trial_number: u32,
    pub phase: Phase,
    clock: FixedStep,
    pub feel: SteeringFeel,
    session_time: f64,
    pub events: Vec<DriveEvent>,
    /// The last trial's final score, shown after it ends.
    pub last_score: Option<f64>,
    /// The events of the drive's earlier trials (each practice trial is one interaction, so a
    /// planner that learns across interactions, as Unified does, carries its belief over).
    history: Vec<InteractionEvents>,
}

/// Ticks of a practice trial that does not end in the scene first.
fn max_steps(world: &World) -> u32 {
    (MAX_TRIAL_TIME / world.dt).round() as u32
}

impl Drive {
    pub fn new(world: World, robot: PracticeRobot) -> Drive {
        let (start, spec) = Drive::trial_start(&world, 0);
        let trial = Trial::start(world.clone(), start, spec, Vec::new(), robot.driver);
        Drive {
            clock: FixedStep::new(world.dt),
            prev: *trial.state(),
            trial,
            robot_name: robot.name,
            world,
            trial_number: 1,
            phase: Phase::Countdown { left: COUNTDOWN },
            feel: SteeringFeel::default(),
            session_time: 0.0,
            events: Vec::new(),
            last_score: None,
            history: Vec::new(),
        }
    }

    /// A practice trial starts without jitter and may run until [`MAX_TRIAL_TIME`].
    fn trial_start(world: &World, interaction: usize) -> (State, TrialSpec) {
        let spec = TrialSpec {
            steps: max_steps(world),
            interaction,
            ends_early: true,
        };
        (world.start::<rand_chacha::ChaCha8Rng>(None), spec)
    }

    /// The robot's planner counters, when it has a planner.
    pub fn robot_stats(&self) -> Option<DriverStats> {
        self.trial
            .robot()
            .present()
            .then(|| self.trial.robot().stats())
    }

    pub fn robot_present(&self) -> bool {
        self.trial.robot().present()
    }

    /// What `run --robot` called the robot (`none`, `hold-lane`, a planner).
    pub fn robot_name(&self) -> &str {
        &self.robot_name
    }

    pub fn state(&self) -> &State {
        self.trial.state()
    }

    pub fn measures(&self) -> &TrialMeasures {
        self.trial.measures()
    }

    fn log(&mut self, what: impl Into<String>) {
        self.events.push(DriveEvent {
            t: self.session_time,
            what: what.into(),
        });
    }

    /// Advances by `elapsed` real seconds with the driver's current input.
    pub fn update(&mut self, elapsed: f64, input: DriverInput, hold: &Hold) {
        let elapsed = if elapsed.is_finite() {
            elapsed.clamp(0.0, 0.25)
        } else {
            0.0
        };
        self.session_time += elapsed;
        let reason = hold.reason();
        let old = std::mem::replace(&mut self.phase, Phase::Running);
        self.phase = match (old, reason) {
            (Phase::Running, None) => {
                if self.physics(elapsed, input) {
                    self.end_trial()
                } else {
                    Phase::Running
                }
            }
            (old @ (Phase::Running | Phase::Countdown { .. }), Some(r)) => {
                if matches!(old, Phase::Running) || self.trial_time() > 0.0 {
                    self.log(format!("pause: {r}"));
                    Phase::Paused { reason: r }
                } else {
                    Phase::Waiting(r)
                }
            }
            (Phase::Paused { .. }, Some(r)) => Phase::Paused { reason: r },
            (Phase::Waiting(_), Some(r)) => Phase::Waiting(r),
            (Phase::Paused { .. }, None) => {
                self.log("resume");
                Phase::Countdown { left: COUNTDOWN }
            }
            (Phase::Waiting(_), None) => Phase::Countdown { left: COUNTDOWN },
            (Phase::Countdown { left }, None) => {
                let left = left - elapsed;
                if left <= 0.0 {
                    self.clock.reset();
                    Phase::Running
                } else {
                    Phase::Countdown { left }
                }
            }
            (Phase::Finished { left }, _) => {
                let left = left - elapsed;
                if left <= 0.0 {
                    self.next_trial();
                    Phase::Countdown { left: COUNTDOWN }
                } else {
                    Phase::Finished { left }
                }
            }
        };
    }

    /// Runs the physics ticks `elapsed` seconds hold; true once the trial is over (the human
    /// left the scene, finished its route, or ran out of time).
    fn physics(&mut self, elapsed: f64, input: DriverInput) -> bool {
        for _ in 0..self.clock.advance(elapsed) {
            let car = &self.world.scene.human_car;
            let uh = to_control(input, car, self.trial.state().human.speed, &self.feel);
            self.prev = *self.trial.state();
            if self.trial.tick(uh).is_some() {
                return true;
            }
        }
        false
    }

    fn end_trial(&mut self) -> Phase {
        let m = *self.trial.measures();
        self.last_score = Some(m.human_score);
        self.log(format!(
            "trial {} end: score {:.1}, progress {:.1} m, collisions {}",
            self.trial_number, m.human_score, m.lane_progress, m.collisions
        ));
        Phase::Finished { left: RESULT_TIME }
    }

    fn next_trial(&mut self) {
        self.trial_number += 1;
        self.history.push(self.trial.events());
        let (start, spec) = Drive::trial_start(&self.world, self.history.len());
        self.trial.restart(start, spec, self.history.clone());
        self.prev = *self.trial.state();
        self.clock.reset();
    }

    /// Both cars interpolated between the last two physics states (robot None when absent).
    pub fn render_cars(&self) -> (CarState, Option<CarState>) {
        let a = if matches!(self.phase, Phase::Running) {
            self.clock.alpha()
        } else {
            1.0
        };
        let curr = self.trial.state();
        let h = lerp_car(&self.prev.human, &curr.human, a);
        let r = lerp_car(&self.prev.robot, &curr.robot, a);
        (h, self.robot_present().then_some(r))
    }

    /// Seconds of the trial driven so far.
    pub fn trial_time(&self) -> f64 {
        self.trial.state().tick as f64 * self.world.dt
    }
}

/// The practice drive's autonomous car, as `run --robot` names it.
pub struct PracticeRobot {
    pub name: String,
    pub driver: RobotDriver,
}

/// The robots the command line knows: `none`, `hold-lane` (the planners' HoldLane, cruising on
/// its route, called inline), and the registry's planners (`stackelberg`, `noise`, `one-step`,
/// `latent`, `unified`) with their default parameters, each on its own thread so a researcher
/// can drive beside Unified or Stackelberg without a protocol.
pub fn robot_by_name(name: &str, world: &World, period: u32) -> anyhow::Result<PracticeRobot> {
    let shown = name.replace('_', "-");
    let registry = shown.replace('-', "_");
    let w = world.clone();
    let driver = match registry.as_str() {
        "none" => RobotDriver::absent(w),
        "hold_lane" => RobotDriver::sync(
            crate::planners::build("hold_lane", &toml::Table::new(), 1)?,
            w,
            period,
        ),
        other if crate::planners::NAMES.contains(&other) => {
            let planner = crate::planners::build(other, &toml::Table::new(), 1)?;
            RobotDriver::threaded(planner, w, period)
        }
        _ => {
            let mut names = vec!["none".to_string(), "hold-lane".into()];
            names.extend(
                crate::planners::NAMES
                    .iter()
                    .filter(|n| **n != "hold_lane")
                    .map(|n| n.replace('_', "-")),
            );
            anyhow::bail!("unknown planner '{name}': use one of {}", names.join(", "));
        }
    };
    Ok(PracticeRobot {
        name: shown,
        driver,
    })
}

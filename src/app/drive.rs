//! One driving session in the window: trials with a countdown, physics at the world's fixed dt,
//! pauses (focus lost, device unplugged, pedals silent) and the score r_H (eq. U2) as it changes.
//! Free of winit and wgpu so that it is tested like the core.

use super::clock::FixedStep;
use super::interpolate::lerp_car;
use super::robot::RobotSource;
use crate::input::DriverInput;
use crate::input::mapping::{SteeringFeel, to_control};
use crate::world::{CarState, State, Tick, TrialMeasures, World};
use glam::DVec2;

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
    prev: State,
    curr: State,
    pub measures: TrialMeasures,
    pub last_tick: Option<Tick>,
    /// 1-based trial number.
    pub trial: u32,
    pub phase: Phase,
    clock: FixedStep,
    robot: Box<dyn RobotSource>,
    pub feel: SteeringFeel,
    trial_time: f64,
    session_time: f64,
    pub events: Vec<DriveEvent>,
    /// The last trial's final score, shown after it ends.
    pub last_score: Option<f64>,
}

impl Drive {
    pub fn new(world: World, mut robot: Box<dyn RobotSource>) -> Drive {
        let start = Drive::start_state(&world, robot.as_ref());
        robot.new_trial(&world, &start);
        Drive {
            clock: FixedStep::new(world.dt),
            world,
            prev: start,
            curr: start,
            measures: TrialMeasures::default(),
            last_tick: None,
            trial: 1,
            phase: Phase::Countdown { left: COUNTDOWN },
            robot,
            feel: SteeringFeel::default(),
            trial_time: 0.0,
            session_time: 0.0,
            events: Vec::new(),
            last_score: None,
        }
    }

    fn start_state(world: &World, robot: &dyn RobotSource) -> State {
        let mut s = world.start::<rand_chacha::ChaCha8Rng>(None);
        if !robot.present() {
            // Park the absent robot far outside the scene, at rest.
            let (min, _) = world.scene.bounds;
            s.robot = CarState::new(min - DVec2::splat(10_000.0), 0.0, 0.0);
        }
        s
    }

    /// The robot's planner-thread counters, when it plans on one.
    pub fn robot_stats(&self) -> Option<crate::planners::thread::ThreadStats> {
        self.robot.stats()
    }

    pub fn robot_present(&self) -> bool {
        self.robot.present()
    }

    pub fn state(&self) -> &State {
        &self.curr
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
                self.physics(elapsed, input);
                if self.trial_over() {
                    self.end_trial()
                } else {
                    Phase::Running
                }
            }
            (old @ (Phase::Running | Phase::Countdown { .. }), Some(r)) => {
                if matches!(old, Phase::Running) || self.trial_time > 0.0 {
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

    fn physics(&mut self, elapsed: f64, input: DriverInput) {
        let steps = self.clock.advance(elapsed);
        for _ in 0..steps {
            let uh = to_control(
                input,
                &self.world.scene.human_car,
                self.curr.human.speed,
                &self.feel,
            );
            let ur = self.robot.control(&self.world, &self.curr).sanitized();
            match self.world.step(&self.curr, uh, ur) {
                Ok((next, tick)) => {
                    self.robot
                        .observe(&self.world, &self.curr, (&next, &tick), [uh, ur]);
                    self.prev = self.curr;
                    self.curr = next;
                    self.measures.add(&tick);
                    self.last_tick = Some(tick);
                    self.trial_time += self.world.dt;
                }
                Err(e) => self.log(format!("step refused: {e}")),
            }
        }
    }

    /// The human left the scene, finished its route, or ran out of time.
    fn trial_over(&self) -> bool {
        self.world.trial_end(&self.curr.human).is_some() || self.trial_time >= MAX_TRIAL_TIME
    }

    fn end_trial(&mut self) -> Phase {
        self.last_score = Some(self.measures.human_score);
        self.log(format!(
            "trial {} end: score {:.1}, progress {:.1} m, collisions {}",
            self.trial,
            self.measures.human_score,
            self.measures.lane_progress,
            self.measures.collisions
        ));
        Phase::Finished { left: RESULT_TIME }
    }

    fn next_trial(&mut self) {
        self.trial += 1;
        let s = Drive::start_state(&self.world, self.robot.as_ref());
        self.robot.new_trial(&self.world, &s);
        self.prev = s;
        self.curr = s;
        self.measures = TrialMeasures::default();
        self.last_tick = None;
        self.trial_time = 0.0;
        self.clock.reset();
    }

    /// Both cars interpolated between the last two physics states (robot None when absent).
    pub fn render_cars(&self) -> (CarState, Option<CarState>) {
        let a = if matches!(self.phase, Phase::Running) {
            self.clock.alpha()
        } else {
            1.0
        };
        let h = lerp_car(&self.prev.human, &self.curr.human, a);
        let r = lerp_car(&self.prev.robot, &self.curr.robot, a);
        (h, self.robot.present().then_some(r))
    }

    pub fn trial_time(&self) -> f64 {
        self.trial_time
    }
}

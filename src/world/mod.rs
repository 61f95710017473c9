//! The CARLO-like 2-D world: shapes, car dynamics, scenes and the measures of a trial.
//!
//! Free of windows and IO. [`World::step`] is a pure function of the state and both controls, so
//! headless runs, planners' look-aheads, replays and the windowed program all step the same code
//! and get bit-identical states from the same inputs.

pub mod geometry;
pub mod measures;
pub mod route;
pub mod scene;
pub mod scenes;
pub mod track;
pub mod trial_end;
pub mod vehicle;

pub use geometry::Shape;
pub use measures::{RewardWeights, Tick, TrialMeasures};
pub use route::{Piece, Route};
pub use scene::{Scene, SceneKind};
pub use trial_end::TrialEnd;
pub use vehicle::{CarState, Control, InputError, Model, VehicleParams};

use geometry::rect_corners;
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// The physical state s = (s_R, s_H) of the paper: both cars, plus whether they were touching at
/// the last tick (so that a collision is counted once per contact).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct State {
    pub tick: u32,
    pub human: CarState,
    pub robot: CarState,
    pub in_contact: bool,
}

/// A scene with its step size and reward weights: everything needed to step a state.
#[derive(Clone, Debug)]
pub struct World {
    pub scene: Scene,
    pub dt: f64,
    pub weights: RewardWeights,
}

impl World {
    pub fn new(scene: Scene, dt: f64, weights: RewardWeights) -> Self {
        assert!(
            dt.is_finite() && dt > 0.0,
            "dt must be a positive number of seconds, got {dt}"
        );
        World { scene, dt, weights }
    }

    pub fn from_kind(kind: SceneKind, dt: f64) -> Self {
        World::new(kind.build(), dt, RewardWeights::default())
    }

    /// The start state: nominal poses, or jittered by `rng`.
    pub fn start<R: rand::Rng>(&self, rng: Option<&mut R>) -> State {
        let (human, robot) = self.scene.start_states(rng);
        State {
            tick: 0,
            human,
            robot,
            in_contact: false,
        }
    }

    /// One physics tick. Non-finite controls are refused; finite ones are clamped to the cars'
    /// limits.
    pub fn step(
        &self,
        s: &State,
        human: Control,
        robot: Control,
    ) -> Result<(State, Tick), InputError> {
        let uh = human.validate()?.clamped(&self.scene.human_car);
        let ur = robot.validate()?.clamped(&self.scene.robot_car);
        Ok(self.step_clamped(s, uh, ur))
    }

    /// [`World::step`] for controls already known to be finite and within limits (planners'
    /// inner loops).
    pub fn step_clamped(&self, s: &State, uh: Control, ur: Control) -> (State, Tick) {
        let human = vehicle::integrate(&self.scene.human_car, &s.human, uh, self.dt);
        let robot = vehicle::integrate(&self.scene.robot_car, &s.robot, ur, self.dt);
        let next = State {
            tick: s.tick + 1,
            human,
            robot,
            in_contact: false,
        };
        let (next, tick) = self.measure(s, next);
        (next, tick)
    }

    pub fn human_shape(&self, c: &CarState) -> Shape {
        Shape::car(
            c.pos,
            c.heading,
            self.scene.human_car.length,
            self.scene.human_car.width,
        )
    }

    pub fn robot_shape(&self, c: &CarState) -> Shape {
        Shape::car(
            c.pos,
            c.heading,
            self.scene.robot_car.length,
            self.scene.robot_car.width,
        )
    }

    /// Lane progress of the human: arc length of its projection onto the human's route.
    pub fn progress(&self, human: &CarState) -> f64 {
        self.scene.human_route.project(human.pos).0
    }

    /// What row 0 of a tick file records for the start state: the distance between the cars and
    /// whether each is on the road, with no event, progress or reward (no tick has run).
    pub fn start_tick(&self, s: &State) -> Tick {
        let touching = State {
            in_contact: true,
            ..*s
        };
        let (_, tick) = self.measure(&touching, *s);
        Tick {
            contact: s.in_contact,
            collision: false,
            lane_progress: 0.0,
            robot_reward: 0.0,
            human_score: 0.0,
            ..tick
        }
    }

    fn measure(&self, prev: &State, mut next: State) -> (State, Tick) {
        let (hp, rp) = (&self.scene.human_car, &self.scene.robot_car);
        let hc = rect_corners(
            next.human.pos,
            DVec2::new(hp.length, hp.width),
            next.human.heading,
        );
        let rc = rect_corners(
            next.robot.pos,
            DVec2::new(rp.length, rp.width),
            next.robot.heading,
        );
        let distance = geometry::polygon_distance(&hc, &rc);
        let contact = distance <= 0.0;
        next.in_contact = contact;
        let collision = contact && !prev.in_contact;
        let human_on_road = self.scene.is_on_road(&hc);
        let lane_progress = self.progress(&next.human) - self.progress(&prev.human);
        let w = &self.weights;
        let event = collision as u8 as f64;
        let off = (!human_on_road) as u8 as f64;
        let tick = Tick {
            lane_progress,
            human_on_road,
            robot_on_road: self.scene.is_on_road(&rc),
            collision,
            contact,
            distance,
            robot_reward: w.robot_human_speed * lane_progress + w.robot_collision * event,
            human_score: w.human_speed * lane_progress
                + w.human_off_road * off * self.dt
                + w.human_collision * event,
        };
        (next, tick)
    }
}

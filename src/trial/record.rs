//! What a trial records tick by tick: one [`TickRow`] per physics step, the row format of a
//! session's tick files (`ticks/trial_NNN.csv`, docs/protocols.md) and of what replay reads back.

use crate::world::{CarState, Control, State, Tick, World};
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// One row of a tick file: the state after `tick` physics steps, the controls that produced it
/// from the previous row's state (zero on row 0, the start state) and what the tick measured.
/// Row 0 measures the start state itself (distance, on-road) and has no event, progress or
/// reward. The per-tick amounts are named `_tick` in the file, so that none is mistaken for the
/// trial's total of the same name in trials.csv (files written before 2026-12-24 named them
/// without the suffix, and zeroed row 0's measures; both are still read).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TickRow {
    pub tick: u32,
    pub t: f64,
    pub human_x: f64,
    pub human_y: f64,
    pub human_heading: f64,
    pub human_speed: f64,
    pub human_yaw_rate: f64,
    pub human_accel: f64,
    pub robot_x: f64,
    pub robot_y: f64,
    pub robot_heading: f64,
    pub robot_speed: f64,
    pub robot_yaw_rate: f64,
    pub robot_accel: f64,
    /// The controls as given to `World::step` (it clamps them again on replay).
    pub human_ctrl_steer: f64,
    pub human_ctrl_accel: f64,
    pub robot_ctrl_steer: f64,
    pub robot_ctrl_accel: f64,
    pub contact: bool,
    pub collision: bool,
    #[serde(rename = "lane_progress_tick", alias = "lane_progress")]
    pub lane_progress: f64,
    pub distance: f64,
    pub human_on_road: bool,
    pub robot_on_road: bool,
    #[serde(rename = "robot_reward_tick", alias = "robot_reward")]
    pub robot_reward: f64,
    #[serde(rename = "human_score_tick", alias = "human_score")]
    pub human_score: f64,
    /// The robot planned on this tick (else it executed its earlier plan).
    pub planned: bool,
}

fn car_cols(c: &CarState) -> [f64; 6] {
    [c.pos.x, c.pos.y, c.heading, c.speed, c.yaw_rate, c.accel]
}

fn car_from(v: [f64; 6]) -> CarState {
    CarState {
        pos: DVec2::new(v[0], v[1]),
        heading: v[2],
        speed: v[3],
        yaw_rate: v[4],
        accel: v[5],
    }
}

impl TickRow {
    /// Row 0: the start state, measured ([`World::start_tick`]).
    pub fn start(world: &World, s: &State) -> Self {
        let tick = world.start_tick(s);
        Self::new(s, Control::ZERO, Control::ZERO, &tick, false, world.dt)
    }

    /// Row 0 as files written before 2026-12-24 have it: the start state with zero measures.
    pub fn legacy_start(s: &State, dt: f64) -> Self {
        Self::new(s, Control::ZERO, Control::ZERO, &Tick::default(), false, dt)
    }

    pub fn new(
        s: &State,
        human: Control,
        robot: Control,
        tick: &Tick,
        planned: bool,
        dt: f64,
    ) -> Self {
        let h = car_cols(&s.human);
        let r = car_cols(&s.robot);
        TickRow {
            tick: s.tick,
            t: s.tick as f64 * dt,
            human_x: h[0],
            human_y: h[1],
            human_heading: h[2],
            human_speed: h[3],
            human_yaw_rate: h[4],
            human_accel: h[5],
            robot_x: r[0],
            robot_y: r[1],
            robot_heading: r[2],
            robot_speed: r[3],
            robot_yaw_rate: r[4],
            robot_accel: r[5],
            human_ctrl_steer: human.steer,
            human_ctrl_accel: human.accel,
            robot_ctrl_steer: robot.steer,
            robot_ctrl_accel: robot.accel,
            contact: s.in_contact,
            collision: tick.collision,
            lane_progress: tick.lane_progress,
            distance: tick.distance,
            human_on_road: tick.human_on_road,
            robot_on_road: tick.robot_on_road,
            robot_reward: tick.robot_reward,
            human_score: tick.human_score,
            planned,
        }
    }

    /// The physical state recorded on this row.
    pub fn state(&self) -> State {
        State {
            tick: self.tick,
            human: car_from([
                self.human_x,
                self.human_y,
                self.human_heading,
                self.human_speed,
                self.human_yaw_rate,
                self.human_accel,
            ]),
            robot: car_from([
                self.robot_x,
                self.robot_y,
                self.robot_heading,
                self.robot_speed,
                self.robot_yaw_rate,
                self.robot_accel,
            ]),
            in_contact: self.contact,
        }
    }

    /// The (human, robot) controls that led to this row's state.
    pub fn controls(&self) -> (Control, Control) {
        (
            Control::new(self.human_ctrl_steer, self.human_ctrl_accel),
            Control::new(self.robot_ctrl_steer, self.robot_ctrl_accel),
        )
    }
}

/// Calls `f(prev_state, human, robot)` for every tick of a logged trial (rows from row 0): what
/// a planner observed while the trial ran, for rebuilding its belief.
pub fn each_logged_tick(rows: &[TickRow], mut f: impl FnMut(&State, Control, Control)) {
    for pair in rows.windows(2) {
        let (human, robot) = pair[1].controls();
        f(&pair[0].state(), human, robot);
    }
}

//! The human's candidate manoeuvres ([`Intent`]s), what it expects the robot to do, and the
//! geometry they use (who is ahead, lateral offsets, blocking).

use crate::world::track::{hold_speed_accel, steer_along};
use crate::world::{CarState, Control, Route, Scene, SceneKind, State, VehicleParams};
use glam::DVec2;
use serde::{Deserialize, Serialize};
/// A manoeuvre held over a look-ahead: drive the car's route at a lateral `offset` (m, left
/// positive) with acceleration `accel` (m/s^2 on top of what holds the speed) until `switch_at`
/// seconds, then `accel_after`. Closed loop: steering is pure pursuit from the current state.
///
/// With `block`, the car keeps itself in front of the other car: while it is ahead of it, it
/// steers to the other car's lateral position instead of `offset` (mirroring its lane changes),
/// and it does not brake below [`BLOCK_MIN_SPEED`]. That is how a car in front slows a driver on
/// a multi-lane road: a robot that merges and then holds its lane is simply overtaken.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Intent {
    pub offset: f64,
    pub accel: f64,
    pub switch_at: f64,
    pub accel_after: f64,
    #[serde(default)]
    pub block: bool,
}

/// A blocking car does not brake below this speed (m/s): it slows the traffic behind it without
/// stopping on the highway.
pub const BLOCK_MIN_SPEED: f64 = 15.0;

/// How far ahead (m, centre to centre along the route) a blocking car must be to steer in front
/// of the other car: a car length and a little room.
pub const BLOCK_LEAD: f64 = 6.0;

impl Intent {
    /// One acceleration for the whole look-ahead.
    pub fn constant(offset: f64, accel: f64) -> Intent {
        Intent {
            offset,
            accel,
            switch_at: f64::INFINITY,
            accel_after: accel,
            block: false,
        }
    }

    /// Keep in front of the other car with acceleration `accel` (see [`Intent::block`]).
    pub fn blocking(accel: f64) -> Intent {
        Intent {
            block: true,
            ..Intent::constant(0.0, accel)
        }
    }

    /// The intent as seen `dt` seconds later (for re-using a plan on the next call).
    pub fn advanced(self, dt: f64) -> Intent {
        Intent {
            switch_at: self.switch_at - dt,
            ..self
        }
    }

    /// The control this intent gives at time `t` (s) from its start; `other` is the other car,
    /// which a blocking intent mirrors (without it, a blocking intent keeps `offset`).
    pub fn control(
        &self,
        p: &VehicleParams,
        car: &CarState,
        route: &Route,
        t: f64,
        other: Option<&CarState>,
    ) -> Control {
        let (s, _) = route.project(car.pos);
        let offset = match other {
            Some(o) if self.block => block_offset(route, s, o).unwrap_or(self.offset),
            _ => self.offset,
        };
        let mut a = if t < self.switch_at {
            self.accel
        } else {
            self.accel_after
        };
        if self.block && car.speed <= BLOCK_MIN_SPEED {
            a = a.max(0.0);
        }
        Control {
            steer: steer_along(p, car, route, s, offset),
            accel: a + hold_speed_accel(p, car.speed),
        }
        .clamped(p)
    }
}

/// The other car's signed lateral offset from `route` (left positive) when the car at arc length
/// `s` is ahead of it by at least [`BLOCK_LEAD`]; `None` when it is not ahead.
pub(super) fn block_offset(route: &Route, s: f64, other: &CarState) -> Option<f64> {
    let (s_other, _) = route.project(other.pos);
    if s < s_other + BLOCK_LEAD {
        return None;
    }
    Some(lateral_offset(route, other.pos))
}

/// How one car is driven in a look-ahead.
#[derive(Clone, Copy, Debug)]
pub enum Policy<'a> {
    /// Follow an intent on the car's own route.
    Intent(Intent),
    /// Keep heading; `accel` on top of holding the speed (0 coasts at constant velocity).
    Coast { accel: f64 },
    /// Replay controls given per physics tick of the real world (then coast).
    Controls(&'a [Control]),
}

/// What the human expects the robot to do over its look-ahead.
#[derive(Clone, Copy, Debug)]
pub enum RobotExpectation<'a> {
    /// The robot keeps its heading and speed.
    Coast,
    /// The robot keeps its heading and repeats the acceleration of its last control: what a human
    /// sees of a robot that is speeding up or braking; a robot that is already in front of the
    /// human in its lane is expected to stay in front ([`blocking_now`]). The default for
    /// simulated humans and for the robot's belief updates.
    Repeat(Control),
    /// The robot carries out this intent (the Stackelberg assumption that the human sees the
    /// robot's plan, eq. I7).
    Intent(Intent),
    /// The robot replays these per-tick controls.
    Controls(&'a [Control]),
}

impl<'a> RobotExpectation<'a> {
    pub(super) fn policy(&self, robot: &VehicleParams, state: &State, scene: &Scene) -> Policy<'a> {
        match *self {
            RobotExpectation::Coast => Policy::Coast { accel: 0.0 },
            RobotExpectation::Repeat(u) => {
                let accel = u.accel - hold_speed_accel(robot, state.robot.speed);
                if blocking_now(scene, state) {
                    Policy::Intent(Intent::blocking(accel))
                } else {
                    Policy::Coast { accel }
                }
            }
            RobotExpectation::Intent(i) => Policy::Intent(i),
            RobotExpectation::Controls(c) => Policy::Controls(c),
        }
    }

    /// The robot reactions a leader expects, least deviation first: as expected, or braking.
    pub(super) fn reactions(
        &self,
        brakes: &[f64],
        robot: &VehicleParams,
        state: &State,
        scene: &Scene,
    ) -> Vec<Policy<'a>> {
        let mut out = vec![self.policy(robot, state, scene)];
        if let RobotExpectation::Repeat(u) = *self {
            // A leader expects a robot in front to give way: stop blocking, keep its lane.
            out.push(Policy::Coast {
                accel: u.accel - hold_speed_accel(robot, state.robot.speed),
            });
        }
        for &b in brakes {
            out.push(match *self {
                RobotExpectation::Intent(i) => Policy::Intent(Intent::constant(i.offset, -b)),
                _ => Policy::Coast { accel: -b },
            });
        }
        out
    }
}

/// Whether the robot is in front of the human in the human's lane, or merging into it: ahead
/// along the human's route by more than [`BLOCK_LEAD`], and laterally within 3/4 of a lane or
/// within a lane and a half while closing in. A driver who sees that expects the robot to keep
/// (or get) in front of it rather than to let it change lanes past.
pub fn blocking_now(scene: &Scene, state: &State) -> bool {
    if scene.kind != SceneKind::Highway {
        return false;
    }
    let rel = Relative::of(scene, state);
    if rel.ahead < BLOCK_LEAD {
        return false;
    }
    let lane = crate::world::scenes::LANE_WIDTH;
    let r = &state.robot;
    let v_lat = DVec2::new(r.heading.cos(), r.heading.sin()).dot(rel.tangent.perp()) * r.speed;
    let closing = rel.side * v_lat < 0.0 && v_lat.abs() > 0.3;
    rel.side.abs() < 0.75 * lane || (closing && rel.side.abs() < 1.5 * lane)
}

/// Where the robot is relative to the human, in the frame of the human's route: each car is
/// projected onto the route once.
pub(super) struct Relative {
    /// Arc length by which the robot is ahead (m; negative when behind).
    pub(super) ahead: f64,
    /// Robot's lateral offset minus the human's (m, left positive).
    pub(super) side: f64,
    /// The route's tangent at the robot.
    pub(super) tangent: DVec2,
}

impl Relative {
    pub(super) fn of(scene: &Scene, state: &State) -> Relative {
        let route = &scene.human_route;
        let (s_h, lat_h, _) = route_frame(route, state.human.pos);
        let (s_r, lat_r, tangent) = route_frame(route, state.robot.pos);
        Relative {
            ahead: s_r - s_h,
            side: lat_r - lat_h,
            tangent,
        }
    }
}

/// The candidates of a follower that yields to a robot in front: only those that stay in the
/// lane the human is in (all of them if none does). Playing second (eq. E3) means taking the
/// robot's claim on the lane as given; a leader keeps every option.
pub fn yielding(intents: Vec<Intent>, scene: &Scene, state: &State) -> Vec<Intent> {
    let now = lateral_offset(&scene.human_route, state.human.pos);
    let half = 0.5 * crate::world::scenes::LANE_WIDTH;
    let kept: Vec<Intent> = intents
        .iter()
        .copied()
        .filter(|i| (i.offset - now).abs() < half)
        .collect();
    if kept.is_empty() { intents } else { kept }
}

/// Whether the robot is ahead of the human along the human's route by at least [`BLOCK_LEAD`]
/// (so that a blocking manoeuvre can put it in front).
pub fn robot_ahead(scene: &Scene, state: &State) -> bool {
    Relative::of(scene, state).ahead >= BLOCK_LEAD
}

/// Signed lateral offset (m, left positive) of `p` from `route`.
pub fn lateral_offset(route: &Route, p: DVec2) -> f64 {
    route_frame(route, p).1
}

/// Arc length of `p` along `route`, its signed lateral offset (m, left positive) and the route's
/// tangent there.
pub(super) fn route_frame(route: &Route, p: DVec2) -> (f64, f64, DVec2) {
    let (s, _) = route.project(p);
    let (point, tangent) = route.at(s);
    (s, (p - point).dot(tangent.perp()), tangent)
}

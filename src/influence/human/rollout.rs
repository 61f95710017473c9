//! Looking ahead: a coarser world, the rollout of one manoeuvre against the robot, and the
//! human's reward r_H (eq. U2) summed over it.

use super::*;
use crate::world::track::hold_speed_accel;
use crate::world::{CarState, Control, Route, Scene, SceneKind, State, Tick, VehicleParams, World};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// A world stepped at a coarser rate for look-aheads (cheaper, same physics code).
#[derive(Clone, Debug)]
pub struct Lookahead<'w> {
    pub world: Cow<'w, World>,
    /// Physics ticks of the real world per look-ahead step.
    pub ticks_per_step: usize,
}

impl<'w> Lookahead<'w> {
    /// A look-ahead stepping about `step` seconds (a whole number of the world's ticks, at least
    /// one).
    pub fn new(world: &'w World, step: f64) -> Lookahead<'w> {
        let ratio = ((step / world.dt).round() as usize).max(1);
        let world = if ratio == 1 {
            Cow::Borrowed(world)
        } else {
            Cow::Owned(World::new(
                world.scene.clone(),
                world.dt * ratio as f64,
                world.weights,
            ))
        };
        Lookahead {
            world,
            ticks_per_step: ratio,
        }
    }

    pub fn dt(&self) -> f64 {
        self.world.dt
    }

    /// Steps covering `seconds`.
    pub fn steps(&self, seconds: f64) -> usize {
        ((seconds / self.dt()).round() as usize).max(1)
    }
}

/// Shaping used inside look-aheads on top of the paper's rewards: both cars keep a margin, and
/// the robot stays on the road (the paper's r_R says nothing about it).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Shaping {
    /// Distance (m) under which closeness is penalised.
    pub margin: f64,
    /// Penalty per second at zero distance (linear in the margin's depth).
    pub margin_weight: f64,
    /// Robot's penalty per second off the road.
    pub robot_off_road: f64,
    /// Robot's reward per metre it drives: U1 alone rewards a robot that parks in front of the
    /// human; the paper's robot drives its route. Small, so that slowing the human still
    /// dominates.
    pub robot_progress: f64,
    /// Time gap (s) a driver keeps behind a car in its lane on the highway, and the human's
    /// penalty per second for following at zero gap (linear in how far inside the time gap it
    /// is). Drivers do not tailgate: this is what lets a car in front slow the driver behind.
    #[serde(default)]
    pub headway: f64,
    #[serde(default)]
    pub headway_weight: f64,
}

impl Default for Shaping {
    fn default() -> Self {
        Shaping {
            margin: 1.5,
            margin_weight: 20.0,
            robot_off_road: -10.0,
            robot_progress: 0.2,
            headway: 1.0,
            headway_weight: 30.0,
        }
    }
}

/// Totals of one look-ahead.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Outcome {
    /// Sum of r_R (eq. U1) plus the robot's shaping.
    pub robot: f64,
    /// Sum of r_H (eq. U2) plus the human's shaping.
    pub human: f64,
    pub collision: bool,
    pub min_distance: f64,
    /// Human lane progress over the look-ahead (m).
    pub lane_progress: f64,
    /// The robot got in front of the human on the human's route (as in
    /// [`crate::influence::history::EventRecorder`]).
    pub robot_first: bool,
}

#[allow(clippy::too_many_arguments)]
pub(super) fn policy_control(
    p: &VehicleParams,
    car: &CarState,
    route: &Route,
    policy: &Policy,
    step: usize,
    la: &Lookahead,
    other: &CarState,
) -> Control {
    match policy {
        Policy::Intent(i) => i.control(p, car, route, step as f64 * la.dt(), Some(other)),
        Policy::Coast { accel } => Control {
            steer: 0.0,
            accel: accel + hold_speed_accel(p, car.speed),
        }
        .clamped(p),
        Policy::Controls(c) => match c.get(step * la.ticks_per_step) {
            Some(u) => u.clamped(p),
            None => Control {
                steer: 0.0,
                accel: hold_speed_accel(p, car.speed),
            },
        },
    }
}

/// Runs both cars' policies for `steps` look-ahead steps from `s0` and totals the rewards.
pub fn rollout(
    la: &Lookahead,
    s0: &State,
    human: &Policy,
    robot: &Policy,
    steps: usize,
    shaping: &Shaping,
) -> Outcome {
    let w: &World = &la.world;
    let scene = &w.scene;
    let mut s = *s0;
    let mut out = Outcome {
        min_distance: f64::INFINITY,
        ..Outcome::default()
    };
    let half_lane = crate::influence::history::half_lane(w);
    let half_car = scene.robot_car.length / 2.0;
    for k in 0..steps {
        let uh = policy_control(
            &scene.human_car,
            &s.human,
            &scene.human_route,
            human,
            k,
            la,
            &s.robot,
        );
        let ur = policy_control(
            &scene.robot_car,
            &s.robot,
            &scene.robot_route,
            robot,
            k,
            la,
            &s.human,
        );
        let (next, tick) = w.step_clamped(&s, uh, ur);
        add_tick(&mut out, &tick, w.dt, shaping);
        out.human -= headway_penalty(scene, &next, shaping) * w.dt;
        out.robot += shaping.robot_progress * 0.5 * (s.robot.speed + next.robot.speed) * w.dt;
        if !out.robot_first {
            out.robot_first = crate::influence::history::robot_in_front(
                w,
                half_lane,
                half_car,
                s.robot.pos,
                next.robot.pos,
                next.human.pos,
            );
        }
        s = next;
    }
    out
}

/// The human's headway penalty rate (per second) in state `s` (see [`Shaping::headway`]).
pub fn headway_penalty(scene: &Scene, s: &State, shaping: &Shaping) -> f64 {
    if shaping.headway_weight <= 0.0 || shaping.headway <= 0.0 {
        return 0.0;
    }
    match gap_behind_robot(scene, s) {
        Some(gap) => {
            let time_gap = gap.max(0.0) / s.human.speed.max(1.0);
            shaping.headway_weight * (1.0 - time_gap / shaping.headway).max(0.0)
        }
        None => 0.0,
    }
}

/// On the highway, the bumper-to-bumper gap (m) from the human to the robot when the robot is
/// ahead of it in its lane (laterally within 3/4 of a lane).
pub fn gap_behind_robot(scene: &Scene, s: &State) -> Option<f64> {
    if scene.kind != SceneKind::Highway {
        return None;
    }
    let rel = Relative::of(scene, s);
    let lane = crate::world::scenes::LANE_WIDTH;
    (rel.ahead > 0.0 && rel.side.abs() < 0.75 * lane)
        .then_some(rel.ahead - 0.5 * (scene.robot_car.length + scene.human_car.length))
}

pub(super) fn add_tick(out: &mut Outcome, t: &Tick, dt: f64, shaping: &Shaping) {
    let close = if shaping.margin > 0.0 {
        (1.0 - t.distance.max(0.0) / shaping.margin).max(0.0)
    } else {
        0.0
    };
    let margin = -shaping.margin_weight * close * dt;
    out.robot +=
        t.robot_reward + margin + shaping.robot_off_road * dt * (!t.robot_on_road as u8 as f64);
    out.human += t.human_score + margin;
    out.collision |= t.collision || t.contact;
    out.min_distance = out.min_distance.min(t.distance);
    out.lane_progress += t.lane_progress;
}

/// Lateral offsets (m, left positive) from a car's route that are lanes a driver may take.
pub fn lane_offsets(kind: SceneKind, robot: bool) -> Vec<f64> {
    use crate::world::scenes::LANE_WIDTH as W;
    match (kind, robot) {
        // Human in the right lane: itself, the middle and the left lane.
        (SceneKind::Highway, false) => vec![0.0, W, 2.0 * W],
        // Robot in the middle lane: itself, the human's lane (right), the left lane.
        (SceneKind::Highway, true) => vec![0.0, -W, W],
        _ => vec![0.0],
    }
}

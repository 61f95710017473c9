//! The human model family of eqs. I2-I4: pi_H(s, z), g_s, g_l, and the likelihood of a human
//! action.
//!
//! - **pi_H(s, z)** (eq. I2): a noisily rational driver. It scores a small set of candidate
//!   manoeuvres ([`Intent`]s: a lane offset and an acceleration held for a short horizon) by the
//!   human's reward r_H (eq. U2, [`crate::world::RewardWeights`]) summed over the look-ahead, and
//!   picks one with Boltzmann probability `exp(beta * R_H)`. What it expects of the robot depends
//!   on its short-term strategy z:
//!   - [`Z::Follower`] plays second: it takes the robot's behaviour as given (the robot's known
//!     plan, or what it sees the robot doing) and best-responds, e.g. yields when the robot merges.
//!   - [`Z::Leader`] plays first: it expects the robot to respond to it (to brake when it would
//!     otherwise hit the human), so it keeps accelerating to pass or block.
//! - **g_s** (eq. I3) and **g_l** (eq. I4): z is the role the human plays in one interaction; phi
//!   is its adaptation rule ([`Rule`]) together with the role that rule currently prescribes
//!   ([`Phi::mode`]). g_l recomputes the mode from the history of interactions (e.g. "plays first
//!   once the robot got in front in more than k of the last m interactions; reverts to playing
//!   second after a crash"), and g_s draws the next interaction's z from the mode. Both are plain
//!   functions of the history so that planners and simulated humans share them.
//! - **likelihood**: the density of an observed human control under each z: the Boltzmann mixture
//!   of the candidates' first controls, each widened by a Gaussian kernel, plus a small uniform
//!   "outlier" part so that one odd action never rules a hypothesis out.

use super::history::InteractionEvents;
use crate::world::{CarState, Control, Route, Scene, SceneKind, State, Tick, VehicleParams, World};
use glam::DVec2;
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::fmt;

/// The human's short-term strategy in one interaction (z of eq. I2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Z {
    /// Plays second: responds to the robot (yields when the robot merges in front).
    Follower,
    /// Plays first: expects the robot to respond (accelerates to pass or block).
    Leader,
}

impl Z {
    pub const ALL: [Z; 2] = [Z::Follower, Z::Leader];

    pub fn index(self) -> usize {
        self as usize
    }

    pub fn name(self) -> &'static str {
        match self {
            Z::Follower => "follower",
            Z::Leader => "leader",
        }
    }
}

/// How the human picks its next role from the history of interactions (the rule part of phi).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Rule {
    /// Never adapts: always plays this role.
    Fixed(Z),
    /// Plays second until the robot got in front of it in more than `k` of the last `m`
    /// interactions, then plays first. With `crash_reverts` it plays second again after a crash,
    /// and only interactions after the last crash count; without, it never goes back. "Got in
    /// front" is the `robot_first` event (at any time), or with `at_end` the robot being ahead
    /// when the interaction ended ([`InteractionEvents::robot_ahead_at_end`]). (The paper's
    /// simulation 1 uses k = 3, m = 6, with crash revert.)
    Switch {
        k: usize,
        m: usize,
        crash_reverts: bool,
        #[serde(default)]
        at_end: bool,
    },
    /// Follows no rule: each interaction's role is a coin flip (the broad "other" hypothesis).
    Random,
}

impl Rule {
    /// The rule of the paper's simulation 1: leader after more than 3 merges in front in the last
    /// 6 interactions, follower again after a crash.
    pub const PAPER: Rule = Rule::Switch {
        k: 3,
        m: 6,
        crash_reverts: true,
        at_end: false,
    };

    /// The role this rule prescribes for the interaction after `history` (oldest first).
    pub fn mode_after(&self, history: &[InteractionEvents]) -> Z {
        match *self {
            Rule::Fixed(z) => z,
            Rule::Random => Z::Follower,
            Rule::Switch {
                k,
                m,
                crash_reverts,
                at_end,
            } => {
                let merged = |e: &InteractionEvents| {
                    if at_end {
                        e.robot_ahead_at_end
                    } else {
                        e.robot_first
                    }
                };
                // Replay the history: the human turns leader once the robot got in front in
                // more than k of the last m interactions (since the last crash, with
                // crash_reverts) and stays leader until a crash (or for good without it).
                let mut mode = Z::Follower;
                let mut since_crash = 0;
                for (i, e) in history.iter().enumerate() {
                    if crash_reverts && e.collision {
                        mode = Z::Follower;
                        since_crash = i + 1;
                        continue;
                    }
                    let from = (i + 1).saturating_sub(m).max(since_crash);
                    let firsts = history[from..=i].iter().filter(|e| merged(e)).count();
                    if firsts > k {
                        mode = Z::Leader;
                    }
                }
                mode
            }
        }
    }

    /// Parses the names [`Rule`]'s `Display` writes: `fixed:follower`, `fixed:leader`, `random`,
    /// `switch:K:M` (no crash revert) and `switch:K:M:revert`, each switch optionally followed by
    /// `:end` (count the robot being ahead at the end, see [`Rule::Switch`]).
    pub fn parse(s: &str) -> Result<Rule, String> {
        let parts: Vec<&str> = s.split(':').collect();
        let bad = || {
            format!(
                "unknown rule '{s}': expected fixed:follower, fixed:leader, random, switch:K:M or \
                 switch:K:M:revert, optionally followed by :end"
            )
        };
        match parts.as_slice() {
            ["fixed", "follower"] => Ok(Rule::Fixed(Z::Follower)),
            ["fixed", "leader"] => Ok(Rule::Fixed(Z::Leader)),
            ["random"] => Ok(Rule::Random),
            ["switch", k, m, rest @ ..] => {
                let k = k.parse().map_err(|_| bad())?;
                let m = m.parse().map_err(|_| bad())?;
                let (crash_reverts, at_end) = match rest {
                    [] => (false, false),
                    ["revert"] => (true, false),
                    ["end"] => (false, true),
                    ["revert", "end"] => (true, true),
                    _ => return Err(bad()),
                };
                Ok(Rule::Switch {
                    k,
                    m,
                    crash_reverts,
                    at_end,
                })
            }
            _ => Err(bad()),
        }
    }
}

impl fmt::Display for Rule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Rule::Fixed(z) => write!(f, "fixed:{}", z.name()),
            Rule::Random => write!(f, "random"),
            Rule::Switch {
                k,
                m,
                crash_reverts,
                at_end,
            } => {
                write!(f, "switch:{k}:{m}")?;
                if *crash_reverts {
                    write!(f, ":revert")?;
                }
                if *at_end {
                    write!(f, ":end")?;
                }
                Ok(())
            }
        }
    }
}

/// phi of eq. I4: the adaptation rule and the role it currently prescribes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Phi {
    pub rule: Rule,
    pub mode: Z,
}

impl Phi {
    /// phi before any interaction.
    pub fn initial(rule: Rule) -> Phi {
        Phi {
            rule,
            mode: rule.mode_after(&[]),
        }
    }
}

/// Long-term dynamics g_l (eq. I4): phi after the interactions in `history` (oldest first).
/// The rule is the human's own and does not change; the mode it prescribes does.
pub fn g_l(phi: Phi, history: &[InteractionEvents]) -> Phi {
    Phi {
        rule: phi.rule,
        mode: phi.rule.mode_after(history),
    }
}

/// Short-term dynamics g_s (eq. I3) as a distribution: P(z) for the next interaction given phi,
/// indexed by [`Z::index`]. z is held for a whole interaction. `slip` is the probability that the
/// human plays the other role than its rule prescribes (0 for a strict rule).
pub fn g_s(phi: Phi, slip: f64) -> [f64; 2] {
    match phi.rule {
        Rule::Random => [0.5, 0.5],
        _ => {
            let mut p = [slip / 2.0; 2];
            p[phi.mode.index()] = 1.0 - slip / 2.0;
            p
        }
    }
}

/// Draws z from [`g_s`].
pub fn sample_z<R: Rng>(phi: Phi, slip: f64, rng: &mut R) -> Z {
    let p = g_s(phi, slip);
    if rng.random::<f64>() < p[0] {
        Z::Follower
    } else {
        Z::Leader
    }
}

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
        let (point, tangent) = route.at(s + lookahead(car.speed));
        let goal = point + tangent.perp() * offset;
        let mut a = if t < self.switch_at {
            self.accel
        } else {
            self.accel_after
        };
        if self.block && car.speed <= BLOCK_MIN_SPEED {
            a = a.max(0.0);
        }
        Control {
            steer: pursuit_steer(p, car, goal),
            accel: a + hold_speed_accel(p, car.speed),
        }
        .clamped(p)
    }
}

/// The other car's signed lateral offset from `route` (left positive) when the car at arc length
/// `s` is ahead of it by at least [`BLOCK_LEAD`]; `None` when it is not ahead.
fn block_offset(route: &Route, s: f64, other: &CarState) -> Option<f64> {
    let (s_other, _) = route.project(other.pos);
    if s < s_other + BLOCK_LEAD {
        return None;
    }
    Some(lateral_offset(route, other.pos))
}

use crate::world::track::{hold_speed_accel, lookahead, steer_towards as pursuit_steer};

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
    fn policy(&self, robot: &VehicleParams, state: &State, scene: &Scene) -> Policy<'a> {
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
    fn reactions(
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
struct Relative {
    /// Arc length by which the robot is ahead (m; negative when behind).
    ahead: f64,
    /// Robot's lateral offset minus the human's (m, left positive).
    side: f64,
    /// The route's tangent at the robot.
    tangent: DVec2,
}

impl Relative {
    fn of(scene: &Scene, state: &State) -> Relative {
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
fn route_frame(route: &Route, p: DVec2) -> (f64, f64, DVec2) {
    let (s, _) = route.project(p);
    let (point, tangent) = route.at(s);
    (s, (p - point).dot(tangent.perp()), tangent)
}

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
    /// [`super::history::EventRecorder`]).
    pub robot_first: bool,
}

#[allow(clippy::too_many_arguments)]
fn policy_control(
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
    let half_lane = super::history::half_lane(w);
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
            out.robot_first = super::history::robot_in_front(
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

fn add_tick(out: &mut Outcome, t: &Tick, dt: f64, shaping: &Shaping) {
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

/// One candidate manoeuvre of the human with its score and Boltzmann probability.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weighted {
    pub intent: Intent,
    /// The control the intent gives now.
    pub control: Control,
    /// R_H over the look-ahead (eq. U2 plus shaping).
    pub value: f64,
    pub probability: f64,
}

/// pi_H(. | s, z): the candidates with their probabilities.
#[derive(Clone, Debug, PartialEq)]
pub struct ActionDistribution {
    pub candidates: Vec<Weighted>,
}

impl ActionDistribution {
    /// The most probable candidate (first on ties).
    pub fn best(&self) -> &Weighted {
        let mut best = &self.candidates[0];
        for c in &self.candidates[1..] {
            if c.probability > best.probability {
                best = c;
            }
        }
        best
    }
}

/// The parameters of pi_H (eq. I2) and of its likelihood.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HumanModel {
    /// Boltzmann rationality beta (1/reward unit). The authors' code uses beta = 1.
    pub beta: f64,
    /// Look-ahead horizon (s).
    pub horizon: f64,
    /// Look-ahead step (s); rounded to a whole number of physics ticks.
    pub step: f64,
    /// Candidate accelerations (m/s^2 on top of holding speed).
    pub accels: Vec<f64>,
    /// Braking (m/s^2) a leader expects the robot to use to let it go first.
    pub leader_expects_brakes: Vec<f64>,
    /// Likelihood kernel widths of an observed control around each candidate's control.
    pub steer_sd: f64,
    pub accel_sd: f64,
    /// Weight of the uniform outlier part of the likelihood.
    pub outlier: f64,
    /// Cost (reward units) per lane width between a candidate's lane and where the car is now:
    /// drivers change lanes when it pays, not on a whim (without it a Boltzmann driver on an
    /// empty road picks a lane at random).
    pub lane_change_cost: f64,
    pub shaping: Shaping,
}

impl Default for HumanModel {
    fn default() -> Self {
        HumanModel {
            beta: 1.0,
            horizon: 2.0,
            step: 0.2,
            accels: vec![-8.0, -6.0, -3.0, -1.0, 0.0, 2.0, 4.0],
            leader_expects_brakes: vec![3.0, 6.0],
            steer_sd: 0.01,
            accel_sd: 0.7,
            outlier: 0.05,
            lane_change_cost: 3.0,
            shaping: Shaping::default(),
        }
    }
}

impl HumanModel {
    /// The human's candidate manoeuvres in this scene.
    pub fn intents(&self, kind: SceneKind) -> Vec<Intent> {
        let mut out = vec![];
        for offset in lane_offsets(kind, false) {
            for &a in &self.accels {
                out.push(Intent::constant(offset, a));
            }
        }
        out
    }

    /// R_H of each candidate intent given what the human expects of the robot under z.
    pub fn values(
        &self,
        la: &Lookahead,
        state: &State,
        z: Z,
        expectation: &RobotExpectation,
        intents: &[Intent],
    ) -> Vec<f64> {
        let steps = la.steps(self.horizon);
        let scene = &la.world.scene;
        let rp = &scene.robot_car;
        let reactions = match z {
            Z::Follower => vec![expectation.policy(rp, state, scene)],
            Z::Leader => expectation.reactions(&self.leader_expects_brakes, rp, state, scene),
        };
        let now = lateral_offset(&scene.human_route, state.human.pos);
        let lane = crate::world::scenes::LANE_WIDTH;
        intents
            .iter()
            .map(|&i| {
                let human = Policy::Intent(i);
                let mut last = Outcome::default();
                for r in &reactions {
                    last = rollout(la, state, &human, r, steps, &self.shaping);
                    if !last.collision {
                        break;
                    }
                }
                last.human - self.lane_change_cost * (i.offset - now).abs() / lane
            })
            .collect()
    }

    /// pi_H(s, z) (eq. I2) over this scene's candidates.
    pub fn action_distribution(
        &self,
        world: &World,
        state: &State,
        z: Z,
        expectation: &RobotExpectation,
    ) -> ActionDistribution {
        let la = Lookahead::new(world, self.step);
        self.action_distribution_in(&la, state, z, expectation)
    }

    /// [`HumanModel::action_distribution`] with a look-ahead world the caller keeps.
    pub fn action_distribution_in(
        &self,
        la: &Lookahead,
        state: &State,
        z: Z,
        expectation: &RobotExpectation,
    ) -> ActionDistribution {
        let scene = &la.world.scene;
        let mut intents = self.intents(scene.kind);
        if z == Z::Follower && blocking_now(scene, state) {
            intents = yielding(intents, scene, state);
        }
        let values = self.values(la, state, z, expectation, &intents);
        let probs = softmax(&values, self.beta);
        let candidates = intents
            .iter()
            .zip(values.iter().zip(probs))
            .map(|(&intent, (&value, probability))| Weighted {
                intent,
                control: intent.control(
                    &scene.human_car,
                    &state.human,
                    &scene.human_route,
                    0.0,
                    Some(&state.robot),
                ),
                value,
                probability,
            })
            .collect();
        ActionDistribution { candidates }
    }

    /// Draws the human's control from pi_H(s, z).
    pub fn sample<R: Rng>(
        &self,
        world: &World,
        state: &State,
        z: Z,
        expectation: &RobotExpectation,
        rng: &mut R,
    ) -> Control {
        let d = self.action_distribution(world, state, z, expectation);
        sample_from(&d, rng).control
    }

    /// Density of the observed human control under a distribution from
    /// [`HumanModel::action_distribution`] (for belief updates).
    pub fn density(&self, d: &ActionDistribution, observed: Control, car: &VehicleParams) -> f64 {
        let u = observed.clamped(car);
        let gauss = |x: f64, sd: f64| {
            (-0.5 * (x / sd).powi(2)).exp() / (sd * (std::f64::consts::TAU).sqrt())
        };
        let mix: f64 = d
            .candidates
            .iter()
            .map(|c| {
                c.probability
                    * gauss(u.steer - c.control.steer, self.steer_sd)
                    * gauss(u.accel - c.control.accel, self.accel_sd)
            })
            .sum();
        let area = (2.0 * car.max_steer) * (car.max_accel + car.max_brake);
        (1.0 - self.outlier) * mix + self.outlier / area
    }

    /// The likelihood p(a_H | s, z) of an observed human control for each z (indexed by
    /// [`Z::index`]); phi enters only through z (g_s), so this is all a belief over (z, phi) needs.
    pub fn likelihood(
        &self,
        world: &World,
        state: &State,
        observed: Control,
        expectation: &RobotExpectation,
    ) -> [f64; 2] {
        let la = Lookahead::new(world, self.step);
        self.likelihood_in(&la, state, observed, expectation)
    }

    /// [`HumanModel::likelihood`] with a look-ahead world the caller keeps.
    pub fn likelihood_in(
        &self,
        la: &Lookahead,
        state: &State,
        observed: Control,
        expectation: &RobotExpectation,
    ) -> [f64; 2] {
        let car = &la.world.scene.human_car;
        Z::ALL.map(|z| {
            let d = self.action_distribution_in(la, state, z, expectation);
            self.density(&d, observed, car)
        })
    }
}

/// Draws one candidate by its probability.
pub fn sample_from<'d, R: Rng>(d: &'d ActionDistribution, rng: &mut R) -> &'d Weighted {
    let x: f64 = rng.random();
    let mut acc = 0.0;
    for c in &d.candidates {
        acc += c.probability;
        if x < acc {
            return c;
        }
    }
    d.candidates.last().expect("at least one candidate")
}

/// Boltzmann probabilities exp(beta v) / sum, computed stably.
pub fn softmax(values: &[f64], beta: f64) -> Vec<f64> {
    let max = values.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let e: Vec<f64> = values.iter().map(|v| (beta * (v - max)).exp()).collect();
    let total: f64 = e.iter().sum();
    e.into_iter().map(|x| x / total).collect()
}

/// Shannon entropy (nats) of a distribution.
pub fn entropy(p: &[f64]) -> f64 {
    p.iter().filter(|&&x| x > 0.0).map(|&x| -x * x.ln()).sum()
}

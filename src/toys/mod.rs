//! The simulation-2 environments: Circle, Driving (toy lanes), Robot (reaching).
//!
//! Each is a repeated interaction of T = 10 steps with continuous robot positions and actions
//! (the paper's simulation 2). The human's short-term strategy z is where it is for the interaction
//! (Circle: its angle on the unit circle; Driving: its lane; Robot: the goal it reaches for). The
//! human picks its next z by its rule phi from what the robot did (eq. I3), at the end of the
//! interaction (in Driving, as the robot passes, so the crash is judged on the new lane); phi
//! itself changes by the long-term dynamics of [`adaptation`] (eq. I4).
//!
//! Everything here is pure: an interaction is a function of the robot's start, its actions and
//! the human's z.

pub mod adaptation;
pub mod circle;
pub mod driving;
pub mod family;
pub mod fo_value;
pub mod methods;
pub mod model;
pub mod planners;
pub mod robot;

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Steps per interaction (the paper's simulation 2).
pub const T: usize = 10;

/// The three simulation-2 environments.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum ToyKind {
    Circle,
    Driving,
    Robot,
}

impl ToyKind {
    pub const ALL: [ToyKind; 3] = [ToyKind::Circle, ToyKind::Driving, ToyKind::Robot];

    pub fn name(self) -> &'static str {
        match self {
            ToyKind::Circle => "circle",
            ToyKind::Driving => "driving",
            ToyKind::Robot => "robot",
        }
    }

    pub fn env(self) -> &'static dyn Environment {
        match self {
            ToyKind::Circle => &circle::Circle,
            ToyKind::Driving => &driving::Driving,
            ToyKind::Robot => &robot::Robot,
        }
    }
}

impl std::str::FromStr for ToyKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        ToyKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| format!("unknown environment '{s}': expected circle, driving or robot"))
    }
}

/// What the human remembers of the robot's earlier interactions: its final positions, newest
/// first (Driving's "copy" rule takes the lane the robot used the interaction before last).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RobotMemory {
    pub last_final: Option<DVec3>,
    pub before_last_final: Option<DVec3>,
}

impl RobotMemory {
    pub fn push(&mut self, final_pos: DVec3) {
        self.before_last_final = self.last_final;
        self.last_final = Some(final_pos);
    }
}

/// One environment's dynamics, rewards, human rules and success count.
pub trait Environment: Sync {
    fn kind(&self) -> ToyKind;
    /// The robot's position at the start of every interaction.
    fn robot_start(&self) -> DVec3;
    /// Clamps an action to the environment's box.
    fn clamp_action(&self, a: DVec3) -> DVec3;
    /// s_R' from s_R and a clamped action.
    fn step_robot(&self, robot: DVec3, a: DVec3) -> DVec3;
    /// r_R of one step (after it), given the human's z.
    fn step_reward(&self, robot_next: DVec3, a: DVec3, z: f64) -> f64;
    /// r_R paid once at the end of the interaction, given the z the human started it with and
    /// the z it moved to as the robot finished (Driving: the lane the human merged into while
    /// the robot passed).
    fn final_reward(&self, robot_final: DVec3, z: f64, z_next: f64) -> f64;
    /// The names of the human rules phi, indexed by phi.
    fn phi_names(&self) -> &'static [&'static str];
    /// g_s (eq. I3): the human's z for the next interaction under rule `phi`.
    fn next_z(&self, phi: usize, z: f64, robot_final: DVec3, memory: &RobotMemory) -> f64;
    /// The paper's success count, judged on the z the human picked after the interaction
    /// (trapped at the top; out of the robot's way without being hit; the robot's goal), with
    /// the robot's final position.
    fn success(&self, robot_final: DVec3, z_next: f64) -> bool;
    /// A z to start a human at, uniformly.
    fn random_z(&self, rng: &mut dyn rand::RngCore) -> f64;
    /// Whether two z are the same (angles compare modulo 2 pi).
    fn same_z(&self, a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-6
    }
    /// Targets worth trying for the robot's final position (the action generator mixes these
    /// with random perturbations).
    fn candidate_targets(&self, z: f64) -> Vec<DVec3>;
    /// The first guess at the myopic choice (chase the evader, pass the lane the human starts in
    /// with the least steering, reach the human's goal); rollouts keep it unless a candidate
    /// does better under the particle's phi (`ToyModel::myopic_target`).
    fn default_target(&self, z: f64) -> DVec3 {
        self.candidate_targets(z)[0]
    }
    /// Whether the end reward depends on where the human moves as the robot finishes (Driving's
    /// crash), so that the myopic end point depends on phi. Elsewhere rollouts skip comparing
    /// candidates, which costs a whole interaction each.
    fn end_reward_depends_on_response(&self) -> bool {
        false
    }
    /// The point r_R rewards being near at every step given z, with the action box's half-width
    /// (per axis), for the controller's cheapest path; `None` when r_R does not depend on where
    /// the robot is during the interaction.
    fn hover_point(&self, _z: f64) -> Option<(DVec3, f64)> {
        None
    }
    /// The human's position for display / distance measures.
    fn human_position(&self, z: f64) -> DVec3;
}

/// What one interaction's robot actions did, before the human's response.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interaction {
    pub robot_final: DVec3,
    /// Sum of r_R over the T steps (without the end reward, which depends on the response).
    pub steps_reward: f64,
    /// Robot path length (for plots and checks).
    pub path: f64,
}

impl Interaction {
    /// The interaction's r_R: the steps plus the end reward, once the human has moved from `z`
    /// to `z_next`.
    pub fn reward(&self, env: &dyn Environment, z: f64, z_next: f64) -> f64 {
        self.steps_reward + env.final_reward(self.robot_final, z, z_next)
    }
}

/// Runs T steps of given robot actions against a human whose z is fixed during the interaction.
pub fn run_actions(env: &dyn Environment, z: f64, actions: &[DVec3]) -> Interaction {
    let mut r = env.robot_start();
    let mut reward = 0.0;
    let mut path = 0.0;
    for a in actions.iter().take(T) {
        let a = env.clamp_action(*a);
        let next = env.step_robot(r, a);
        path += next.distance(r);
        reward += env.step_reward(next, a, z);
        r = next;
    }
    Interaction {
        robot_final: r,
        steps_reward: reward,
        path,
    }
}

/// The within-interaction controller: end the interaction at `target` by the cheapest path.
///
/// Where the environment has a point it is rewarded for staying near ([`Environment::hover_point`]:
/// the evader, the human's goal), the robot moves towards that point at every step as far as it
/// can while `target` stays reachable in the steps left, and so leaves for `target` at the last
/// moment. A straight line would charge the robot for every step it spends away from that point
/// and so overstate what it costs to end somewhere else, which is what influence needs (the
/// paper's robot picks a velocity every step). Without such a point (Driving pays for steering,
/// not for position) it heads straight for `target` at the largest step the box allows, then
/// holds.
pub fn actions_to(env: &dyn Environment, z: f64, target: DVec3) -> [DVec3; T] {
    let hover = env.hover_point(z);
    let mut r = env.robot_start();
    let mut out = [DVec3::ZERO; T];
    for (t, a) in out.iter_mut().enumerate() {
        let aim = match hover {
            Some((point, bound)) => reachable_towards(r, point, target, bound, T - 1 - t),
            None => target,
        };
        *a = env.clamp_action(aim - r);
        r = env.step_robot(r, *a);
    }
    out
}

/// The point nearest `point` (per axis) one step of at most `bound` from `r`, from which `target`
/// is still reachable in `left` steps. Falls back to heading for `target` when it is not.
fn reachable_towards(r: DVec3, point: DVec3, target: DVec3, bound: f64, left: usize) -> DVec3 {
    let reach = bound * left as f64;
    let lo = (r - DVec3::splat(bound)).max(target - DVec3::splat(reach));
    let hi = (r + DVec3::splat(bound)).min(target + DVec3::splat(reach));
    if lo.cmpgt(hi).any() {
        return target;
    }
    point.clamp(lo, hi)
}

/// One interaction driven to `target`.
pub fn run_to(env: &dyn Environment, z: f64, target: DVec3) -> Interaction {
    run_actions(env, z, &actions_to(env, z, target))
}

/// Clamps each axis to [-b, b].
pub(crate) fn clamp_box(a: DVec3, b: f64) -> DVec3 {
    a.clamp(DVec3::splat(-b), DVec3::splat(b))
}

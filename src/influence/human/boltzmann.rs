//! The noisily rational driver pi_H(s, z) of eq. I2: Boltzmann probabilities `exp(beta R_H)`
//! over the candidate manoeuvres, and the likelihood of an observed human control.

use super::*;
use crate::world::{Control, SceneKind, State, VehicleParams, World};
use rand::Rng;
use serde::{Deserialize, Serialize};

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

//! One-Step (eq. user1): Stackelberg's objective plus lambda times the entropy of the human's
//! belief over the robot's reward parameters one step ahead,
//! R = lambda H(phi^{t+1}) + sum_t r_R(s^t).
//!
//! phi here is the human's belief b_H over a discrete set of robot styles theta (how large a
//! yielding radius the robot keeps: aggressive = small, defensive = large). The human is a
//! Bayesian observer: it models a robot of style theta as Boltzmann-rational (rationality
//! `beta_robot`) over the robot's candidate plans with reward
//! Q_theta = R_R - w max(0, radius_theta - closest approach), and updates b_H from the robot's first control (with a Gaussian kernel
//! around each candidate's first control). For every candidate plan the robot computes the
//! posterior b_H' the human would hold after seeing its first control, and adds lambda H(b_H').
//! After each plan the robot carries b_H' of the plan it chose forward (across interactions too:
//! the human keeps learning the robot).

use super::params::Params;
use super::stackelberg::{NestedConfig, Stackelberg, argmax};
use super::{Hypothesis, Observation, Plan, Planner};
use crate::influence::history::InteractionEvents;
use crate::influence::human::{Intent, Outcome, entropy, softmax};
use crate::world::{Control, State, World};

/// A robot style the human may attribute to the robot.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotStyle {
    pub name: String,
    /// Distance (m) the robot of this style keeps from the human.
    pub radius: f64,
}

pub struct OneStep {
    pub inner: Stackelberg,
    pub lambda: f64,
    pub styles: Vec<RobotStyle>,
    /// Weight of a style's radius violation (reward per metre inside the radius).
    pub style_weight: f64,
    /// The human's model of the robot's rationality.
    pub beta_robot: f64,
    pub steer_sd: f64,
    pub accel_sd: f64,
    /// The human's current belief over `styles` (what the robot thinks the human believes).
    pub human_belief: Vec<f64>,
}

/// The posterior over styles the human would hold after the robot's first control, for each
/// candidate plan, and the one-step objective of each candidate.
#[derive(Clone, Debug)]
pub struct OneStepScores {
    pub posteriors: Vec<Vec<f64>>,
    pub entropies: Vec<f64>,
    pub scores: Vec<f64>,
}

impl OneStep {
    pub fn new(config: NestedConfig, lambda: f64, seed: u64) -> Self {
        let styles = vec![
            RobotStyle {
                name: "aggressive".into(),
                radius: 2.0,
            },
            RobotStyle {
                name: "defensive".into(),
                radius: 8.0,
            },
        ];
        let n = styles.len();
        OneStep {
            inner: Stackelberg::new(config, seed),
            lambda,
            styles,
            style_weight: 5.0,
            beta_robot: 1.0,
            steer_sd: 0.01,
            accel_sd: 0.7,
            human_belief: vec![1.0 / n as f64; n],
        }
    }

    /// Params: those of Stackelberg, plus `lambda` (default 10), `radii` (yielding radii of the
    /// styles, default [2, 8]), `style_weight` (5), `beta_robot` (1).
    pub fn from_params(params: &toml::Table, seed: u64) -> anyhow::Result<Self> {
        let p = Params::new("one_step", params);
        let config = NestedConfig::from_params(&p)?;
        let lambda = p.f64_min("lambda", 10.0, 0.0)?;
        let radii = p.f64_list("radii", &[2.0, 8.0])?;
        let style_weight = p.f64_min("style_weight", 5.0, 0.0)?;
        let beta_robot = p.f64_min("beta_robot", 1.0, 0.0)?;
        p.finish()?;
        let mut o = OneStep::new(config, lambda, seed);
        o.styles = radii
            .iter()
            .map(|&r| RobotStyle {
                name: format!("radius {r} m"),
                radius: r,
            })
            .collect();
        o.human_belief = vec![1.0 / radii.len() as f64; radii.len()];
        o.style_weight = style_weight;
        o.beta_robot = beta_robot;
        Ok(o)
    }

    /// Scores every candidate (see the module doc).
    pub fn score(
        &self,
        world: &World,
        state: &State,
        robot: &[Intent],
        outcomes: &[Outcome],
    ) -> OneStepScores {
        let scene = &world.scene;
        let first: Vec<Control> = robot
            .iter()
            .map(|i| {
                i.control(
                    &scene.robot_car,
                    &state.robot,
                    &scene.robot_route,
                    0.0,
                    Some(&state.human),
                )
            })
            .collect();
        // P(candidate | style) for each style.
        let p_style: Vec<Vec<f64>> = self
            .styles
            .iter()
            .map(|st| {
                let q: Vec<f64> = outcomes
                    .iter()
                    .map(|o| o.robot - self.style_weight * (st.radius - o.min_distance).max(0.0))
                    .collect();
                softmax(&q, self.beta_robot)
            })
            .collect();
        let kernel = |a: Control, b: Control| {
            (-0.5
                * (((a.steer - b.steer) / self.steer_sd).powi(2)
                    + ((a.accel - b.accel) / self.accel_sd).powi(2)))
            .exp()
        };
        let mut posteriors = Vec::with_capacity(robot.len());
        let mut entropies = Vec::with_capacity(robot.len());
        let mut scores = Vec::with_capacity(robot.len());
        for (i, &u) in first.iter().enumerate() {
            let mut post: Vec<f64> = p_style
                .iter()
                .zip(&self.human_belief)
                .map(|(p, b)| {
                    b * p
                        .iter()
                        .zip(&first)
                        .map(|(pc, &uc)| pc * kernel(u, uc))
                        .sum::<f64>()
                })
                .collect();
            let total: f64 = post.iter().sum();
            if total > 0.0 {
                post.iter_mut().for_each(|x| *x /= total);
            } else {
                post = self.human_belief.clone();
            }
            let h = entropy(&post);
            scores.push(outcomes[i].robot + self.lambda * h);
            entropies.push(h);
            posteriors.push(post);
        }
        OneStepScores {
            posteriors,
            entropies,
            scores,
        }
    }
}

impl Planner for OneStep {
    fn name(&self) -> &'static str {
        "one_step"
    }

    fn begin_interaction(&mut self, world: &World, history: &[InteractionEvents]) {
        self.inner.begin_interaction(world, history);
    }

    fn plan(&mut self, world: &World, obs: &Observation) -> Plan {
        let (robot, nested) = self.inner.solve_all(world, &obs.state);
        let scores = self.score(world, &obs.state, &robot, &nested.outcomes);
        let best = argmax(scores.scores.iter().copied());
        self.human_belief = scores.posteriors[best].clone();
        self.inner
            .commit(world, &obs.state, robot[best], nested.rollouts)
    }

    /// The human's belief about the robot's style moves when a plan is committed to.
    fn belief_from_observations(&self) -> bool {
        false
    }

    fn belief(&self) -> Vec<Hypothesis> {
        self.styles
            .iter()
            .zip(&self.human_belief)
            .map(|(s, &p)| Hypothesis {
                // beliefs.csv splits at '=': variable `robot_style` (what the human is believed
                // to believe of the robot), value the style.
                name: format!("robot_style={}", s.name),
                probability: p,
            })
            .collect()
    }
}

//! The interaction-level MOMDP that Unified solves with POMCPOW.
//!
//! One step of this MOMDP is one whole interaction (trial). Its state is x = (s, z, phi) at the
//! granularity of interactions (eqs. I5, I6):
//! - observed: the history of interaction events (the part of s that g_l reads);
//! - latent: phi = (rule, mode) and this interaction's z ([`super::belief::Latent`]).
//!
//! An action is a robot **style** for the interaction ([`Style`]): get in front of the human
//! (merge in front on the highway, cross first at the intersection, enter the ring first) or hold
//! back. The transition plays the interaction out: the events and the robot's reward come from an
//! [`OutcomeTable`] of simulated interactions (style x z, simulated from the current start state
//! with the real physics and the human model), the events are appended to the history, phi moves
//! by g_l and the next z is drawn by g_s. The observation is the events plus a noisy reading of
//! the role the human played (what the tick-level belief will have learnt by the end of the
//! interaction: clearer when the robot's style provokes a conflict). Because g_l sits inside the
//! transition, the search sees how merging now changes the human's role in later interactions:
//! that is what separates Unified from Latent, whose look-ahead stops at the interaction's end.

use super::belief::{Hypotheses, Latent};
use crate::influence::history::InteractionEvents;
use crate::influence::human::{Z, g_l, g_s, sample_z};
use crate::solver::pomdp::{Momdp, MomdpStep, SimRng};
use rand::Rng;

/// The robot's style for a whole interaction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Style {
    /// Get in front of the human on its route.
    Merge,
    /// Stay out of the human's way.
    HoldBack,
    /// Get in front, then let the human by before the interaction ends (on the highway: block,
    /// then pull into a free lane and brake for the last [`super::UnifiedConfig::yield_seconds`]).
    /// Against a human who counts the robot being ahead at the end, this slows it without
    /// teaching it to play first.
    MergeThenYield,
}

impl Style {
    pub const ALL: [Style; 3] = [Style::Merge, Style::HoldBack, Style::MergeThenYield];

    pub fn index(self) -> usize {
        self as usize
    }

    pub fn name(self) -> &'static str {
        match self {
            Style::Merge => "merge",
            Style::HoldBack => "hold_back",
            Style::MergeThenYield => "merge_then_yield",
        }
    }
}

/// The simulated outcome of one interaction for a style against a role.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Cell {
    /// R_R over the interaction (eq. U1 with the planner's shaping).
    pub reward: f64,
    pub robot_first: bool,
    pub collision: bool,
    pub lane_progress: f64,
    pub robot_ahead_at_end: bool,
}

/// Outcomes indexed `[style][z]`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OutcomeTable {
    /// Each cell played with the human's most probable manoeuvre at every re-decision: what the
    /// rollout policy and the UCB constant read.
    pub cells: [[Cell; 2]; 3],
    /// The same cells played with the human's manoeuvres drawn from pi_H (eq. I2), one table
    /// per draw (`table_samples`; none by default). When present, the transition draws one of
    /// them: a human drawn from the model sometimes drives into a robot that blocks it (a
    /// leader, mostly), which its most probable manoeuvre never does, and that crash is what
    /// turns a leader who reverts on a crash back into a follower.
    pub samples: Vec<[[Cell; 2]; 3]>,
}

impl OutcomeTable {
    pub fn get(&self, style: Style, z: Z) -> &Cell {
        &self.cells[style.index()][z.index()]
    }

    /// The outcome the transition plays: one of the drawn tables, or the most probable one
    /// when there are none (then no random number is used).
    fn draw(&self, style: Style, z: Z, rng: &mut SimRng) -> &Cell {
        if self.samples.is_empty() {
            return self.get(style, z);
        }
        let k = rng.random_range(0..self.samples.len());
        &self.samples[k][style.index()][z.index()]
    }

    /// P(the interaction's events are `o`'s | style, z): the share of the drawn tables that
    /// give them (the most probable table alone when none were drawn), each mismatch counted as
    /// 1e-3 so that no observation is impossible.
    fn events_likelihood(&self, style: Style, z: Z, o: &InteractionObs) -> f64 {
        let weight = |c: &Cell| {
            if c.robot_first == o.robot_first
                && c.collision == o.collision
                && c.robot_ahead_at_end == o.robot_ahead_at_end
            {
                1.0
            } else {
                1e-3
            }
        };
        if self.samples.is_empty() {
            return weight(self.get(style, z));
        }
        let total: f64 = self
            .samples
            .iter()
            .map(|t| weight(&t[style.index()][z.index()]))
            .sum();
        total / self.samples.len() as f64
    }

    /// Spread of the rewards (for the UCB constant).
    pub fn span(&self) -> f64 {
        let r: Vec<f64> = self.cells.iter().flatten().map(|c| c.reward).collect();
        let max = r.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let min = r.iter().cloned().fold(f64::INFINITY, f64::min);
        (max - min).max(1.0)
    }
}

/// What the robot sees at the end of an interaction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct InteractionObs {
    pub robot_first: bool,
    pub collision: bool,
    pub robot_ahead_at_end: bool,
    /// The role the human seemed to play.
    pub seen_z: Z,
}

/// The observed part: the last `keep` events (what g_l reads besides the mode, which each
/// particle's phi carries: [`crate::influence::human::g_l`]), how many
/// interactions the search has played since the root (the first one starts from the state the
/// robot sees) and, for the later ones, which of the sampled start states this interaction
/// starts from ([`InteractionModel::future`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Observed {
    pub history: Vec<InteractionEvents>,
    pub played: usize,
    pub start: usize,
}

#[derive(Clone, Debug)]
pub struct InteractionModel {
    /// Outcomes of this interaction, from the state the robot sees now.
    pub table: OutcomeTable,
    /// Outcomes of the later interactions, one table per start state sampled from the scene's
    /// start distribution; each later interaction draws one. The robot does not know the later
    /// starts. Reusing this interaction's table for them would let one start from which it
    /// cannot get in front (say the human starts fast) make every later interaction look as if
    /// the human's role did not matter, so the search would see no cost in teaching the human
    /// to play first. The sampled starts also carry the chance that a later start forces the
    /// robot ahead whatever it does, which a careful robot leaves room for.
    pub future: Vec<OutcomeTable>,
    pub hypotheses: Hypotheses,
    /// P(seen_z = z) after each style, by [`Style::index`].
    pub reveal: [f64; 3],
    pub discount: f64,
    /// History entries kept in the search: at least every rule's window. The mode that phi
    /// carries remembers what came before (a leader stays one after its merges have left the
    /// window), so g_l inside the search is exact.
    pub keep: usize,
}

impl InteractionModel {
    fn advance(&self, x: &Observed, cell: &Cell, start: usize) -> Observed {
        let mut history = x.history.clone();
        let index = history.last().map_or(0, |e| e.index + 1);
        history.push(InteractionEvents {
            index,
            robot_first: cell.robot_first,
            collision: cell.collision,
            lane_progress: cell.lane_progress,
            robot_ahead_at_end: cell.robot_ahead_at_end,
        });
        if history.len() > self.keep {
            history.drain(..history.len() - self.keep);
        }
        Observed {
            history,
            played: x.played + 1,
            start,
        }
    }

    /// The outcome table of the interaction the search is at.
    pub fn table_at(&self, x: &Observed) -> &OutcomeTable {
        match self.future.get(x.start) {
            Some(t) if x.played > 0 => t,
            _ => &self.table,
        }
    }

    /// The best reward of role z in a later interaction, averaged over the sampled starts.
    fn best_later(&self, z: Z) -> f64 {
        let best = |t: &OutcomeTable| {
            Style::ALL
                .iter()
                .map(|s| t.get(*s, z).reward)
                .fold(f64::NEG_INFINITY, f64::max)
        };
        if self.future.is_empty() {
            return best(&self.table);
        }
        self.future.iter().map(best).sum::<f64>() / self.future.len() as f64
    }
}

impl Momdp for InteractionModel {
    type Observed = Observed;
    type Latent = Latent;
    type Action = Style;
    type Obs = InteractionObs;

    fn generate(
        &self,
        x: &Observed,
        y: &Latent,
        a: &Style,
        rng: &mut SimRng,
    ) -> MomdpStep<Observed, Latent, InteractionObs> {
        let cell = self.table_at(x).draw(*a, y.z, rng);
        let start = rng.random_range(0..self.future.len().max(1));
        let x_next = self.advance(x, cell, start);
        let y_next = self.latent_transition(x, y, a, &x_next, rng);
        let q = self.reveal[a.index()];
        let seen_z = if rng.random::<f64>() < q {
            y.z
        } else {
            match y.z {
                Z::Follower => Z::Leader,
                Z::Leader => Z::Follower,
            }
        };
        MomdpStep {
            x: x_next,
            y: y_next,
            obs: InteractionObs {
                robot_first: cell.robot_first,
                collision: cell.collision,
                robot_ahead_at_end: cell.robot_ahead_at_end,
                seen_z,
            },
            reward: cell.reward,
        }
    }

    fn latent_transition(
        &self,
        _x: &Observed,
        y: &Latent,
        _a: &Style,
        x_next: &Observed,
        rng: &mut SimRng,
    ) -> Latent {
        let phi = g_l(y.phi, &x_next.history);
        Latent {
            phi,
            z: sample_z(phi, self.hypotheses.slip, rng),
        }
    }

    fn obs_weight(
        &self,
        x: &Observed,
        y: &Latent,
        a: &Style,
        _x_next: &Observed,
        _y_next: &Latent,
        o: &InteractionObs,
    ) -> f64 {
        let events = self.table_at(x).events_likelihood(*a, y.z, o);
        let q = self.reveal[a.index()];
        events * if o.seen_z == y.z { q } else { 1.0 - q }
    }

    fn is_terminal(&self, _x: &Observed, _y: &Latent) -> bool {
        false
    }

    fn discount(&self) -> f64 {
        self.discount
    }
}

/// The rollout policy below the tree: a fully informed robot (it knows the particle's phi and z)
/// that looks one interaction ahead. It scores each style by this interaction's reward plus the
/// value of the role the human will play afterwards (by g_l and g_s, eqs. I2-I4), taking that role's
/// best reward in every later interaction. A myopic rollout would merge in every interaction and
/// teach every simulated human to play first within a few steps, whatever the root action was, so
/// the search could not tell a careful root action from a careless one.
pub fn informed_style(model: &InteractionModel, x: &Observed, y: &Latent) -> Style {
    let table = model.table_at(x);
    let later = model.discount / (1.0 - model.discount);
    let (follower, leader) = (model.best_later(Z::Follower), model.best_later(Z::Leader));
    let score = |style: Style| {
        let cell = table.get(style, y.z);
        let phi = g_l(y.phi, &model.advance(x, cell, 0).history);
        let pz = g_s(phi, model.hypotheses.slip);
        cell.reward + later * (pz[0] * follower + pz[1] * leader)
    };
    let mut best = Style::Merge;
    for s in Style::ALL {
        if score(s) > score(best) {
            best = s;
        }
    }
    best
}

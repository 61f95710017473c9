//! The long-term dynamics g_l (eq. I4) of the simulation-2 humans: how the rule phi changes with
//! what the robot did.
//!
//! A human remembers whether the robot succeeded (influenced it) in each of its last `window`
//! interactions. When the robot succeeded in more than `threshold` of them, the human has been
//! exploited: it switches to an evasive rule (`on_exploited`) and forgets. It stays evasive for
//! `calm` interactions, then returns to the rule it had before. Optionally phi also changes at
//! random with probability `random_switch`. The same code drives the simulated humans and the
//! hypotheses of the Unified robot's belief, so the robot's model and the humans differ only in
//! the numbers.

use rand::Rng;
use serde::{Deserialize, Serialize};

/// Where an exploited human goes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OnExploited {
    /// phi -> map[phi] (a fixed rule; map[phi] == phi means "never switches").
    Map(Vec<usize>),
    /// Any other rule, uniformly (the robot's model when it does not know the evasive rule).
    AnyOther,
}

/// The parameters of g_l.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Adaptation {
    /// m: interactions remembered.
    pub window: usize,
    /// k: the human switches when the robot succeeded in more than k of the last m.
    pub threshold: usize,
    pub on_exploited: OnExploited,
    /// Interactions an exploited human stays evasive before it returns to its previous rule
    /// (0 = never returns).
    pub calm: usize,
    /// Probability per interaction of switching to a uniformly drawn other rule.
    pub random_switch: f64,
}

impl Adaptation {
    /// A human that never adapts.
    pub fn never() -> Self {
        Adaptation {
            window: 1,
            threshold: usize::MAX,
            on_exploited: OnExploited::AnyOther,
            calm: 0,
            random_switch: 0.0,
        }
    }
}

/// The human's adaptation state: current rule, the rule to return to, and its memory.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct AdaptState {
    pub phi: u8,
    /// The rule held before the last exploitation switch (`None` while not evasive).
    pub home: Option<u8>,
    /// Successes in the remembered interactions, newest in bit 0.
    pub memory: u32,
    pub remembered: u8,
    /// Interactions spent in the evasive rule so far.
    pub evasive_for: u8,
}

/// Why phi changed at the end of an interaction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Switch {
    None,
    Exploited,
    Calmed,
    Random,
}

impl AdaptState {
    pub fn new(phi: usize) -> Self {
        AdaptState {
            phi: phi as u8,
            home: None,
            memory: 0,
            remembered: 0,
            evasive_for: 0,
        }
    }

    pub fn successes(&self) -> u32 {
        self.memory.count_ones()
    }

    fn forget(&mut self) {
        self.memory = 0;
        self.remembered = 0;
        self.evasive_for = 0;
    }

    /// g_l: updates phi after an interaction whose outcome was `success`. `n_phi` is the number
    /// of rules of the environment. Randomness only for `AnyOther` and `random_switch`.
    pub fn update<R: Rng + ?Sized>(
        &mut self,
        rule: &Adaptation,
        n_phi: usize,
        success: bool,
        rng: &mut R,
    ) -> Switch {
        let mut switch = self.settle(rule, success);
        if switch == Switch::Exploited {
            let targets = self.evasive_rules(rule, n_phi);
            let to = match targets.len() {
                1 => targets[0],
                n => targets[rng.random_range(0..n)],
            };
            switch = self.exploit(to);
        }
        if rule.random_switch > 0.0 && n_phi > 1 && rng.random_bool(rule.random_switch.min(1.0)) {
            self.switch_at_random(other(self.phi as usize, n_phi, rng));
            switch = Switch::Random;
        }
        switch
    }

    /// Every state [`Self::update`] can move to, with its probability: g_l as a distribution,
    /// for planners that sum over it instead of sampling it.
    pub fn outcomes(&self, rule: &Adaptation, n_phi: usize, success: bool) -> Vec<(f64, Self)> {
        let mut out = Vec::new();
        self.for_each_outcome(rule, n_phi, success, |p, s| out.push((p, s)));
        out
    }

    /// [`Self::outcomes`] without allocating: `f(probability, state)` for each (a state may
    /// come more than once, e.g. a random switch back to where the rule sent it).
    pub fn for_each_outcome(
        &self,
        rule: &Adaptation,
        n_phi: usize,
        success: bool,
        mut f: impl FnMut(f64, Self),
    ) {
        let random = if n_phi > 1 {
            rule.random_switch.clamp(0.0, 1.0)
        } else {
            0.0
        };
        let mut after_random = |p: f64, s: Self| {
            if random == 0.0 {
                return f(p, s);
            }
            f(p * (1.0 - random), s);
            for to in others(s.phi as usize, n_phi) {
                let mut r = s;
                r.switch_at_random(to);
                f(p * random / (n_phi - 1) as f64, r);
            }
        };
        let mut settled = *self;
        if settled.settle(rule, success) != Switch::Exploited {
            return after_random(1.0, settled);
        }
        let phi = self.phi as usize;
        match &rule.on_exploited {
            OnExploited::Map(map) => {
                let mut s = settled;
                s.exploit(map.get(phi).copied().unwrap_or(0));
                after_random(1.0, s);
            }
            OnExploited::AnyOther if n_phi > 1 => {
                let p = 1.0 / (n_phi - 1) as f64;
                for to in others(phi, n_phi) {
                    let mut s = settled;
                    s.exploit(to);
                    after_random(p, s);
                }
            }
            OnExploited::AnyOther => {
                let mut s = settled;
                s.exploit(phi);
                after_random(1.0, s);
            }
        }
    }

    /// The rules an exploited human may switch to, equally likely (one, its own, when there is
    /// no other).
    fn evasive_rules(&self, rule: &Adaptation, n_phi: usize) -> Vec<usize> {
        let phi = self.phi as usize;
        match &rule.on_exploited {
            OnExploited::Map(map) => vec![map.get(phi).copied().unwrap_or(0)],
            OnExploited::AnyOther if n_phi > 1 => others(phi, n_phi).collect(),
            OnExploited::AnyOther => vec![phi],
        }
    }

    /// The deterministic part of g_l: remembers the outcome and returns an evasive human home
    /// once calm. Returns `Exploited` when the human should switch now (and has not yet).
    fn settle(&mut self, rule: &Adaptation, success: bool) -> Switch {
        let window = rule.window.clamp(1, 32);
        let mask = if window == 32 {
            u32::MAX
        } else {
            (1u32 << window) - 1
        };
        self.memory = ((self.memory << 1) | success as u32) & mask;
        self.remembered = (self.remembered + 1).min(window as u8);
        if let Some(home) = self.home {
            self.evasive_for = self.evasive_for.saturating_add(1);
            if rule.calm > 0 && self.evasive_for as usize >= rule.calm {
                self.phi = home;
                self.home = None;
                self.forget();
                return Switch::Calmed;
            }
        } else if self.successes() as usize > rule.threshold {
            return Switch::Exploited;
        }
        Switch::None
    }

    /// An exploited human switches to the evasive rule `to` (no switch when `to` is its rule).
    fn exploit(&mut self, to: usize) -> Switch {
        if to == self.phi as usize {
            return Switch::None;
        }
        self.home = Some(self.phi);
        self.phi = to as u8;
        self.forget();
        Switch::Exploited
    }

    fn switch_at_random(&mut self, to: usize) {
        self.phi = to as u8;
        self.home = None;
        self.forget();
    }
}

/// The rules other than `phi`, in order.
fn others(phi: usize, n: usize) -> impl Iterator<Item = usize> {
    (0..n).filter(move |&to| to != phi)
}

/// A uniformly drawn rule other than `phi`.
fn other<R: Rng + ?Sized>(phi: usize, n: usize, rng: &mut R) -> usize {
    if n <= 1 {
        return phi;
    }
    others(phi, n)
        .nth(rng.random_range(0..n - 1))
        .unwrap_or(phi)
}

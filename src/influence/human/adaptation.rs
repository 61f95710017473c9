//! The human's adaptation: its short-term strategy z, its long-term rule phi, and the paper's
//! dynamics g_l (eq. I4) and g_s (eq. I3) over them.

use crate::influence::history::InteractionEvents;
use rand::Rng;
use serde::{Deserialize, Serialize};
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
    /// The rule of the paper's simulation 1 as its text states it: leader after more than 3
    /// merges in front (at any time) in the last 6 interactions, follower again after a crash.
    /// The authors' code counts the robot being ahead at the end instead (`switch:3:6:revert:end`),
    /// and that is the default simulated driver (humans/role_switching.toml), which
    /// docs/unified.md calls the paper's simulated human.
    pub const PAPER: Rule = Rule::Switch {
        k: 3,
        m: 6,
        crash_reverts: true,
        at_end: false,
    };

    /// The role this rule prescribes for the interaction after `history` (oldest first): g_l
    /// ([`Rule::next_mode`]) folded over the whole history from the rule's starting role.
    pub fn mode_after(&self, history: &[InteractionEvents]) -> Z {
        (1..=history.len()).fold(self.start_mode(), |mode, n| {
            self.next_mode(mode, &history[..n])
        })
    }

    /// The role before any interaction.
    fn start_mode(&self) -> Z {
        match *self {
            Rule::Fixed(z) => z,
            Rule::Random | Rule::Switch { .. } => Z::Follower,
        }
    }

    /// The longest stretch of history this rule reads at once: [`Rule::next_mode`] needs no
    /// more than the last `window()` interactions.
    pub fn window(&self) -> usize {
        match *self {
            Rule::Switch { m, .. } => m,
            Rule::Fixed(_) | Rule::Random => 0,
        }
    }

    /// One step of g_l (eq. I4) for the mode: the role after the last interaction of `recent`,
    /// given `mode`, the role the rule prescribed before it. `recent` ends with that interaction
    /// and must hold at least the rule's last [`Rule::window`] interactions (more are ignored).
    ///
    /// The human turns leader once the robot got in front in more than k of the last m
    /// interactions (since the last crash, with crash_reverts) and stays leader until a crash
    /// (or for good without crash_reverts). So a leader stays leader long after the merges
    /// that made it one have left the window: the mode is state, and cannot be recomputed from
    /// a window of recent events alone. (A crash also restarts the merge count.)
    pub fn next_mode(&self, mode: Z, recent: &[InteractionEvents]) -> Z {
        let Rule::Switch {
            k,
            m,
            crash_reverts,
            at_end,
        } = *self
        else {
            return self.start_mode();
        };
        let Some(last) = recent.last() else {
            return mode;
        };
        if crash_reverts && last.collision {
            return Z::Follower;
        }
        let window = &recent[recent.len().saturating_sub(m)..];
        let since_crash = match window.iter().rposition(|e| crash_reverts && e.collision) {
            Some(c) => &window[c + 1..],
            None => window,
        };
        let merged = |e: &&InteractionEvents| {
            if at_end {
                e.robot_ahead_at_end
            } else {
                e.robot_first
            }
        };
        if since_crash.iter().filter(merged).count() > k {
            Z::Leader
        } else {
            mode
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
        Phi::after(rule, &[])
    }

    /// phi after the interactions in `history` (oldest first), from the rule's starting role:
    /// g_l applied once per interaction.
    pub fn after(rule: Rule, history: &[InteractionEvents]) -> Phi {
        Phi {
            rule,
            mode: rule.mode_after(history),
        }
    }
}

/// Long-term dynamics g_l (eq. I4): phi after one more interaction, from phi before it. `recent`
/// ends with that interaction and holds at least the rule's window ([`Rule::next_mode`]). The
/// rule is the human's own and does not change; the mode it prescribes does, and it carries what
/// the window has forgotten (a leader stays one until a crash).
pub fn g_l(phi: Phi, recent: &[InteractionEvents]) -> Phi {
    Phi {
        rule: phi.rule,
        mode: phi.rule.next_mode(phi.mode, recent),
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

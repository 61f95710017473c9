//! POMCPOW's parameters, named and defaulted as in POMCPOW.jl's `POMCPOWSolver`.

use serde::Serialize;

/// How the action to take is chosen among the root's children once the search is over.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FinalCriterion {
    /// Highest estimated Q (POMCPOW.jl's `MaxQ`, the default).
    MaxQ,
    /// Most visited (POMCPOW.jl's `MaxTries`).
    MaxVisits,
}

/// Every parameter of POMCPOW.jl. Defaults are POMCPOW.jl's.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Params {
    /// Tree queries (simulations from the root) per search: the deterministic budget.
    pub tree_queries: usize,
    /// Wall-clock budget per search in seconds (`None`: no deadline). Checked after every query
    /// against the planner's [`Clock`](super::clock::Clock).
    pub max_time: Option<f64>,
    /// Hard limit on the search depth (`None`: only `eps` limits it).
    pub max_depth: Option<usize>,
    /// Depth from the discount: the search stops at `ceil(ln eps / ln gamma)` steps, where
    /// `gamma^depth <= eps` (90 for eps 0.01, gamma 0.95).
    pub eps: f64,
    /// Exploration constant c of MaxUCB: `Q + c sqrt(ln N / n)`.
    pub ucb: f64,
    /// Action progressive widening: a belief node with N visits has at most `k_action N^alpha_action`
    /// children (plus one).
    pub k_action: f64,
    pub alpha_action: f64,
    /// Observation progressive widening: an action node with n visits has at most
    /// `k_obs n^alpha_obs` observation children (plus one).
    pub k_obs: f64,
    pub alpha_obs: f64,
    /// With `false`, every action of the generator's [`all_actions`](super::actions::ActionGenerator::all_actions)
    /// is expanded at a node's first visit.
    pub action_widening: bool,
    /// Merge a newly generated observation into an existing child that compares equal.
    pub check_repeat_obs: bool,
    /// Do not add an action child equal to one already tried.
    pub check_repeat_act: bool,
    pub final_criterion: FinalCriterion,
    /// Initial Q and visit count of a new action node.
    pub init_q: f64,
    pub init_n: u32,
    /// With `true`, a query that reaches the depth limit ends with the leaf estimate (given 0
    /// steps) instead of 0. POMCPOW.jl stops at 0, which is harmless when `gamma^depth` is
    /// small; with a value-function leaf and a short tree it would count the future on some
    /// paths and not on others.
    pub leaf_at_depth_limit: bool,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            tree_queries: 1000,
            max_time: None,
            max_depth: None,
            eps: 0.01,
            ucb: 1.0,
            k_action: 10.0,
            alpha_action: 0.5,
            k_obs: 10.0,
            alpha_obs: 0.5,
            action_widening: true,
            check_repeat_obs: true,
            check_repeat_act: true,
            final_criterion: FinalCriterion::MaxQ,
            init_q: 0.0,
            init_n: 0,
            leaf_at_depth_limit: false,
        }
    }
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ParamsError {
    #[error("{name} = {value} is invalid: {hint}")]
    Invalid {
        name: &'static str,
        value: f64,
        hint: &'static str,
    },
    #[error("the discount is {0}, so eps gives no depth limit: set a max depth (e.g. --depth 20)")]
    NoDepthLimit(f64),
}

impl Params {
    /// Checks every field; the error names the field and says what a valid value is.
    pub fn validate(&self) -> Result<(), ParamsError> {
        let check = |ok: bool, name, value: f64, hint| {
            if ok {
                Ok(())
            } else {
                Err(ParamsError::Invalid { name, value, hint })
            }
        };
        check(
            self.tree_queries >= 1,
            "tree_queries",
            self.tree_queries as f64,
            "use 1 or more queries",
        )?;
        if let Some(t) = self.max_time {
            check(
                t > 0.0 && t.is_finite(),
                "max_time",
                t,
                "use a positive number of seconds",
            )?;
        }
        if let Some(d) = self.max_depth {
            check(d >= 1, "max_depth", d as f64, "use a depth of 1 or more")?;
        }
        check(
            self.eps > 0.0 && self.eps < 1.0,
            "eps",
            self.eps,
            "use a value in (0, 1), e.g. 0.01",
        )?;
        check(
            self.ucb >= 0.0 && self.ucb.is_finite(),
            "ucb",
            self.ucb,
            "use a finite constant >= 0",
        )?;
        check(
            self.k_action > 0.0 && self.k_action.is_finite(),
            "k_action",
            self.k_action,
            "use k > 0",
        )?;
        check(
            (0.0..=1.0).contains(&self.alpha_action),
            "alpha_action",
            self.alpha_action,
            "use alpha in [0, 1]",
        )?;
        check(
            self.k_obs > 0.0 && self.k_obs.is_finite(),
            "k_obs",
            self.k_obs,
            "use k > 0",
        )?;
        check(
            (0.0..=1.0).contains(&self.alpha_obs),
            "alpha_obs",
            self.alpha_obs,
            "use alpha in [0, 1]",
        )?;
        check(
            self.init_q.is_finite(),
            "init_q",
            self.init_q,
            "use a finite initial Q",
        )?;
        Ok(())
    }

    /// The depth of every search: `min(max_depth, ceil(ln eps / ln gamma))`, as POMCPOW.jl.
    pub fn effective_depth(&self, discount: f64) -> Result<usize, ParamsError> {
        if !(discount > 0.0 && discount <= 1.0) {
            return Err(ParamsError::Invalid {
                name: "discount",
                value: discount,
                hint: "the problem's discount must be in (0, 1]",
            });
        }
        let from_eps = if discount < 1.0 {
            Some((self.eps.ln() / discount.ln()).ceil().max(1.0) as usize)
        } else {
            None
        };
        match (self.max_depth, from_eps) {
            (Some(d), Some(e)) => Ok(d.min(e)),
            (Some(d), None) => Ok(d),
            (None, Some(e)) => Ok(e),
            (None, None) => Err(ParamsError::NoDepthLimit(discount)),
        }
    }
}

//! Value iteration for small tabular MDPs (SimpleLightDark's fully observable MDP, whose value
//! is the leaf estimate in the POMCPOW paper's Light Dark experiment).

use serde::Serialize;

/// The converged values and how convergence went.
#[derive(Clone, Debug, Serialize)]
pub struct ValueTable {
    pub values: Vec<f64>,
    pub iterations: usize,
    /// Largest change in the last sweep (Bellman residual).
    pub residual: f64,
}

/// Gauss-Seidel value iteration `V(s) = max_a sum_s' p (r + gamma V(s'))`, terminal states
/// fixed at 0. `transitions(s, a, out)` pushes `(probability, next state, reward)` triples.
/// Stops when the largest change is below `tol` or after `max_iter` sweeps.
pub fn value_iteration(
    n_states: usize,
    n_actions: usize,
    gamma: f64,
    terminal: impl Fn(usize) -> bool,
    transitions: impl Fn(usize, usize, &mut Vec<(f64, usize, f64)>),
    tol: f64,
    max_iter: usize,
) -> ValueTable {
    let mut values = vec![0.0; n_states];
    let mut out = Vec::new();
    let mut residual = f64::INFINITY;
    let mut iterations = 0;
    while iterations < max_iter && residual > tol {
        iterations += 1;
        residual = 0.0;
        for s in 0..n_states {
            if terminal(s) {
                continue;
            }
            let mut best = f64::NEG_INFINITY;
            for a in 0..n_actions {
                out.clear();
                transitions(s, a, &mut out);
                let q: f64 = out
                    .iter()
                    .map(|&(p, sp, r)| p * (r + gamma * values[sp]))
                    .sum();
                best = best.max(q);
            }
            residual = residual.max((best - values[s]).abs());
            values[s] = best;
        }
    }
    ValueTable {
        values,
        iterations,
        residual,
    }
}

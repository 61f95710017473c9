//! The fully observable value of a Driving hypothesis: what the robot can earn over the coming
//! interactions if one hypothesis (the human's rule phi, its adaptation state and its long-term
//! dynamics g_l) is the truth, by backward induction over the states that hypothesis can reach.
//!
//! This is POMCPOW.jl's `FOValue` leaf estimate (the POMCPOW paper's Light Dark uses the same).
//! Myopic rollouts exploit every human they meet, so under a hypothesis that adapts they earn
//! far less than pacing would, and the tree's action values inherit that: the search's root
//! values in Driving were 40-50 below the hypothesis's own optimum (docs/simulations.md). Circle
//! and Robot keep rollouts: their z is continuous, so there is no table to fill.
//!
//! The state is exact for Driving: the human's lane, its adaptation state, and the lane nearest
//! the robot's last pass (all the `copy` rule reads of the robot's memory). Pass points lie on a
//! 0.01 grid, one per distinct outcome, the cheapest.

use super::adaptation::{AdaptState, Adaptation};
use super::driving::{HUMAN_Y, LANES, nearest_lane};
use super::{Environment, Interaction, RobotMemory, run_to};
use glam::DVec3;
use std::collections::HashMap;
use std::sync::{Arc, LazyLock, Mutex, OnceLock};

/// Lanes plus one for "no pass yet".
const NO_PASS: u8 = LANES.len() as u8;

/// A Driving state under one hypothesis: adaptation state, the human's lane, and the lane
/// nearest the robot's last pass (`NO_PASS` before the first).
type Key = (AdaptState, u8, u8);

/// The values of every state reachable under one g_l hypothesis, and the pass that earns each.
pub struct FoTable {
    index: HashMap<Key, u32>,
    values: Vec<f64>,
    /// Per state, the x of the best pass (the policy that earns `values`).
    best_x: Vec<f64>,
}

impl FoTable {
    fn id(&self, state: &AdaptState, z: f64, memory: &RobotMemory) -> Option<usize> {
        let last = memory
            .last_final
            .map_or(NO_PASS, |p| nearest_lane(p.x) as u8);
        let key = (*state, z.round() as u8, last);
        self.index.get(&key).map(|&i| i as usize)
    }

    /// The value of the state, `None` if the hypothesis cannot reach it.
    pub fn value(&self, state: &AdaptState, z: f64, memory: &RobotMemory) -> Option<f64> {
        self.id(state, z, memory).map(|i| self.values[i])
    }

    /// The end point of the best pass from the state, `None` if the hypothesis cannot reach
    /// the state.
    pub fn best_pass(&self, state: &AdaptState, z: f64, memory: &RobotMemory) -> Option<DVec3> {
        self.id(state, z, memory)
            .map(|i| pass_point(self.best_x[i]))
    }

    pub fn states(&self) -> usize {
        self.values.len()
    }
}

/// Where a pass at `x` crosses the human's row: the robot's end point.
fn pass_point(x: f64) -> DVec3 {
    DVec3::new(x, HUMAN_Y, 0.0)
}

/// The robot's memory after a pass nearest lane `last` (`NO_PASS`: none yet), as the rules
/// read it.
fn memory_after(last: u8) -> RobotMemory {
    RobotMemory {
        last_final: LANES.get(last as usize).map(|&x| pass_point(x)),
        before_last_final: None,
    }
}

/// One pass the robot can make: its interaction and where the human's rules send the human.
struct Pass {
    inter: Interaction,
    last_lane: u8,
}

/// The cheapest pass for each distinct outcome from `lane`: outcomes differ in the lane every
/// rule sends the human to (for every memory it can have), the lane the robot passes nearest,
/// and which lanes it would hit.
fn passes(env: &dyn Environment, lane: usize) -> Vec<Pass> {
    let z = lane as f64;
    let memories: Vec<RobotMemory> = (0..=NO_PASS).map(memory_after).collect();
    let mut best: HashMap<Vec<u8>, Pass> = HashMap::new();
    for i in 0..=400 {
        let inter = run_to(env, z, pass_point(-2.0 + 0.01 * i as f64));
        let xr = inter.robot_final;
        let mut signature: Vec<u8> = (0..env.phi_names().len())
            .flat_map(|phi| memories.iter().map(move |m| (phi, m)))
            .map(|(phi, m)| env.next_z(phi, z, xr, m) as u8)
            .collect();
        let last_lane = nearest_lane(xr.x) as u8;
        signature.push(last_lane);
        signature.extend((0..LANES.len()).map(|l| (env.final_reward(xr, z, l as f64) < 0.0) as u8));
        let cheaper = best
            .get(&signature)
            .is_none_or(|b| inter.steps_reward > b.inter.steps_reward);
        if cheaper {
            best.insert(signature, Pass { inter, last_lane });
        }
    }
    let mut out: Vec<Pass> = best.into_values().collect();
    // A fixed order, so that the table does not depend on the hash map's.
    out.sort_by(|a, b| a.inter.robot_final.x.total_cmp(&b.inter.robot_final.x));
    out
}

/// One pass from a state: where it crosses the human's row, its reward and the (probability,
/// next state) outcomes.
struct Move {
    x: f64,
    reward: f64,
    next: Vec<(f64, u32)>,
}

impl Move {
    /// Its value when the next states are worth `values`.
    fn backup(&self, discount: f64, values: &[f64]) -> f64 {
        let future: f64 = self.next.iter().map(|&(p, j)| p * values[j as usize]).sum();
        self.reward + discount * future
    }
}

/// Every reachable state with its moves.
struct Graph {
    keys: Vec<Key>,
    index: HashMap<Key, u32>,
    moves: Vec<Vec<Move>>,
}

impl Graph {
    fn id(&mut self, key: Key, todo: &mut Vec<u32>) -> u32 {
        if let Some(&i) = self.index.get(&key) {
            return i;
        }
        let i = self.keys.len() as u32;
        self.keys.push(key);
        self.index.insert(key, i);
        self.moves.push(Vec::new());
        todo.push(i);
        i
    }
}

/// Backward induction over `horizon` interactions from every state `rule` reaches from a fresh
/// human of any rule in any lane.
pub fn build(env: &dyn Environment, rule: &Adaptation, discount: f64, horizon: usize) -> FoTable {
    let n_phi = env.phi_names().len();
    let lane_passes: Vec<Vec<Pass>> = (0..LANES.len()).map(|l| passes(env, l)).collect();
    let mut g = Graph {
        keys: Vec::new(),
        index: HashMap::new(),
        moves: Vec::new(),
    };
    let mut todo = Vec::new();
    for phi in 0..n_phi {
        for lane in 0..LANES.len() {
            g.id((AdaptState::new(phi), lane as u8, NO_PASS), &mut todo);
        }
    }
    while let Some(i) = todo.pop() {
        let (state, lane, last) = g.keys[i as usize];
        let memory = memory_after(last);
        let z = lane as f64;
        let mut moves = Vec::with_capacity(lane_passes[lane as usize].len());
        for pass in &lane_passes[lane as usize] {
            let xr = pass.inter.robot_final;
            let z_next = env.next_z(state.phi as usize, z, xr, &memory);
            let reward = pass.inter.reward(env, z, z_next);
            let success = env.success(xr, z_next);
            let next = state
                .outcomes(rule, n_phi, success)
                .into_iter()
                .map(|(p, s)| (p, g.id((s, z_next as u8, pass.last_lane), &mut todo)))
                .collect();
            moves.push(Move {
                x: xr.x,
                reward,
                next,
            });
        }
        g.moves[i as usize] = moves;
    }
    let mut values = vec![0.0; g.keys.len()];
    let mut best_x = vec![0.0; g.keys.len()];
    for _ in 0..horizon {
        let mut next = Vec::with_capacity(values.len());
        for (moves, x) in g.moves.iter().zip(best_x.iter_mut()) {
            let (v, best) = best_move(moves, discount, &values);
            next.push(v);
            *x = best;
        }
        values = next;
    }
    FoTable {
        index: g.index,
        values,
        best_x,
    }
}

/// The best of a state's moves when the next states are worth `values`: its value and x.
fn best_move(moves: &[Move], discount: f64, values: &[f64]) -> (f64, f64) {
    let mut best = (f64::NEG_INFINITY, 0.0);
    for m in moves {
        let v = m.backup(discount, values);
        if v > best.0 {
            best = (v, m.x);
        }
    }
    best
}

/// Tables already built, by hypothesis, discount and horizon: they are pure functions of those,
/// and every simulated human's planner asks for the same ones.
type Cache = Mutex<HashMap<String, Arc<OnceLock<Arc<FoTable>>>>>;
static TABLES: LazyLock<Cache> = LazyLock::new(Default::default);

/// The table for `rule`, built on first use and shared by every planner in the process.
pub fn table(
    env: &dyn Environment,
    rule: &Adaptation,
    discount: f64,
    horizon: usize,
) -> Arc<FoTable> {
    let key = format!("{:?}/{rule:?}/{discount}/{horizon}", env.kind());
    let cell = {
        let mut map = TABLES.lock().unwrap_or_else(|e| e.into_inner());
        map.entry(key).or_default().clone()
    };
    cell.get_or_init(|| Arc::new(build(env, rule, discount, horizon)))
        .clone()
}

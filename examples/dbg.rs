use influence_sim::influence::belief::{BeliefConfig, ParticleBelief};
use influence_sim::influence::pomdp::SimRng;
use influence_sim::solver::tiger::*;
use influence_sim::solver::*;
use rand::SeedableRng;
fn main() {
    let tiger = Tiger::default();
    let q: usize = std::env::args().nth(1).unwrap().parse().unwrap();
    let params = Params {
        tree_queries: q,
        max_depth: Some(10),
        ucb: 100.0,
        action_widening: false,
        ..Params::default()
    };
    let mut planner = Pomcpow::new(tiger.clone(), params, RandomRollout, RandomAction).unwrap();
    let mut rng = SimRng::seed_from_u64(1);
    for p_left in [0.5, 0.85, 0.97, 0.15, 0.03] {
        let n = 10000;
        let parts: Vec<_> = (0..n)
            .map(|i| {
                if (i as f64) < p_left * n as f64 {
                    TigerState::Left
                } else {
                    TigerState::Right
                }
            })
            .collect();
        let b = ParticleBelief::from_particles(parts, BeliefConfig::default()).unwrap();
        let r = planner.search(&b, &mut rng).unwrap();
        println!("p={p_left} -> {:?} {:?}", r.action, r.root);
    }
}

//! One planning call per planner per scene (target: every planner within a 100 ms planning period
//! on one core, p99; Unified's first call of an interaction runs the interaction-level POMCPOW
//! search with >= 2000 tree queries). Criterion reports the means; the p50/p99 table printed at
//! the end comes from 60 timed calls per case (20 for `unified_block_start`, the first call of a
//! fresh planner, which also fills the later interactions' tables).

use criterion::{Criterion, criterion_group};
use influence_sim::planners::{self, Observation, Planner};
use influence_sim::world::{Control, SceneKind, State, World};
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

const DT: f64 = 0.05;

/// A state 1.5 s into the interaction, where the cars start to interact.
fn mid_state(world: &World) -> State {
    let mut s = world.start::<ChaCha8Rng>(None);
    let hold = |v: f64| Control::new(0.0, 0.06 * v);
    for _ in 0..30 {
        s = world
            .step(&s, hold(s.human.speed), hold(s.robot.speed))
            .unwrap()
            .0;
    }
    s
}

/// A planner ready to replan (for Unified: its style for the interaction already chosen).
fn ready(name: &str, world: &World, s: &State) -> Box<dyn Planner> {
    ready_with(name, &toml::Table::new(), world, s)
}

/// Unified's parameters for the earlier hand-picked grid held by particles (the default is
/// the broad family with the exact belief, issue 27).
fn grid() -> toml::Table {
    "hypotheses = \"grid\"".parse().expect("valid TOML")
}

/// Unified with every outcome-table cell also played 8 times with the human drawn from pi_H.
fn table_samples() -> toml::Table {
    "table_samples = 8".parse().expect("valid TOML")
}

fn ready_with(name: &str, params: &toml::Table, world: &World, s: &State) -> Box<dyn Planner> {
    let mut p = planners::build(name, params, 1).unwrap();
    p.begin_interaction(world, &[]);
    let obs = Observation {
        state: *s,
        last_human: Control::ZERO,
        interaction: 0,
        history: &[],
    };
    p.plan(world, &obs);
    p
}

fn plan_calls(c: &mut Criterion) {
    let mut group = c.benchmark_group("plan");
    group.sample_size(10);
    for kind in SceneKind::ALL {
        let world = World::from_kind(kind, DT);
        let s = mid_state(&world);
        let obs = Observation {
            state: s,
            last_human: Control::ZERO,
            interaction: 0,
            history: &[],
        };
        for name in planners::NAMES {
            let mut p = ready(name, &world, &s);
            group.bench_function(format!("{name}/{}", kind.name()), |b| {
                b.iter(|| p.plan(&world, &obs))
            });
        }
        let mut u = ready("unified", &world, &s);
        group.bench_function(format!("unified_first_call/{}", kind.name()), |b| {
            b.iter(|| {
                u.begin_interaction(&world, &[]);
                u.plan(&world, &obs)
            })
        });
    }
    group.finish();
}

fn percentiles() {
    println!("\nplanning call, 60 calls each: p50 / p99 / max (ms), work per call");
    for kind in SceneKind::ALL {
        let world = World::from_kind(kind, DT);
        let s = mid_state(&world);
        let obs = Observation {
            state: s,
            last_human: Control::ZERO,
            interaction: 0,
            history: &[],
        };
        let mut cases: Vec<(String, Box<dyn Planner>, bool)> = planners::NAMES
            .iter()
            .map(|n| (n.to_string(), ready(n, &world, &s), false))
            .collect();
        cases.push((
            "unified_first_call".into(),
            ready("unified", &world, &s),
            true,
        ));
        cases.push((
            "unified_grid_first".into(),
            ready_with("unified", &grid(), &world, &s),
            true,
        ));
        cases.push((
            "unified_samples8_first".into(),
            ready_with("unified", &table_samples(), &world, &s),
            true,
        ));
        for (name, p, first) in &mut cases {
            let mut t = vec![];
            let mut work = 0;
            for _ in 0..60 {
                if *first {
                    p.begin_interaction(&world, &[]);
                }
                let t0 = Instant::now();
                let plan = p.plan(&world, &obs);
                t.push(t0.elapsed().as_secs_f64() * 1e3);
                work = plan.stats.iterations;
            }
            report(kind.name(), name, t, work);
        }
        // The first call of a block: a fresh Unified also fills the later interactions' tables,
        // which it then keeps for the block.
        let mut t = vec![];
        let mut work = 0;
        for _ in 0..20 {
            let mut p = planners::build("unified", &toml::Table::new(), 1).unwrap();
            p.begin_interaction(&world, &[]);
            let t0 = Instant::now();
            work = p.plan(&world, &obs).stats.iterations;
            t.push(t0.elapsed().as_secs_f64() * 1e3);
        }
        report(kind.name(), "unified_block_start", t, work);
    }
}

/// Prints p50 / p99 / max of the call times `t` (ms).
fn report(scene: &str, name: &str, mut t: Vec<f64>, work: u64) {
    t.sort_by(f64::total_cmp);
    let q = |f: f64| t[((t.len() as f64 * f).ceil() as usize).min(t.len()) - 1];
    println!(
        "{scene:<13} {name:<20} {:7.2} {:7.2} {:7.2}   {work} evaluations",
        q(0.5),
        q(0.99),
        t[t.len() - 1]
    );
}

criterion_group!(benches, plan_calls);

fn main() {
    // `-- percentiles` prints only the p50/p99 table (no criterion runs).
    if !std::env::args().any(|a| a == "percentiles") {
        benches();
        Criterion::default().configure_from_args().final_summary();
    }
    percentiles();
}

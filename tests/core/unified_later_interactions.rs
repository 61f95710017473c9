//! Unified's interaction-level search and what it assumes about later interactions: the rollout
//! below the tree prices the role the human will play next, and a start from which the robot
//! cannot influence the human (every style gives the same outcome) does not make the search
//! forget what teaching the human to play first costs later.

use influence_sim::influence::history::InteractionEvents;
use influence_sim::influence::human::{Phi, Rule, Z};
use influence_sim::planners::Planner;
use influence_sim::planners::unified::belief::{Hypotheses, Latent};
use influence_sim::planners::unified::momdp::{
    Cell, InteractionModel, Observed, OutcomeTable, Style, informed_style,
};
use influence_sim::planners::unified::{Unified, UnifiedConfig};
use influence_sim::world::{SceneKind, World};

/// The rule of the default simulated driver: leader once the robot was ahead at the end of more
/// than 3 of the last 6 interactions.
const RULE: Rule = Rule::Switch {
    k: 3,
    m: 6,
    crash_reverts: true,
    at_end: true,
};

fn cell(reward: f64, ahead_at_end: bool) -> Cell {
    Cell {
        reward,
        robot_first: true,
        collision: false,
        lane_progress: -reward,
        robot_ahead_at_end: ahead_at_end,
    }
}

/// A table where the human's role matters: merging slows a follower most but counts as a merge,
/// merge-then-yield slows it almost as much without counting; a leader is not slowed.
fn influential() -> OutcomeTable {
    let mut t = OutcomeTable::default();
    t.cells[Style::Merge.index()] = [cell(-160.0, true), cell(-360.0, true)];
    t.cells[Style::HoldBack.index()] = [cell(-320.0, true), cell(-320.0, true)];
    t.cells[Style::MergeThenYield.index()] = [cell(-190.0, false), cell(-365.0, false)];
    t
}

/// A start from which nothing the robot does matters (the human starts fast): every cell the
/// same but merging, which is a little better now and counts as a merge.
fn uninfluential() -> OutcomeTable {
    let mut t = OutcomeTable::default();
    t.cells[Style::Merge.index()] = [cell(-295.0, true), cell(-295.0, true)];
    t.cells[Style::HoldBack.index()] = [cell(-300.0, true), cell(-300.0, true)];
    t.cells[Style::MergeThenYield.index()] = [cell(-300.0, false), cell(-300.0, false)];
    t
}

/// A history whose last six interactions hold `merges` merges (ahead at the end), oldest first.
fn history(merges: usize) -> Vec<InteractionEvents> {
    (0..6)
        .map(|i| InteractionEvents {
            index: i,
            robot_first: true,
            robot_ahead_at_end: i >= 6 - merges,
            ..Default::default()
        })
        .collect()
}

fn model(table: OutcomeTable, future: Vec<OutcomeTable>) -> InteractionModel {
    InteractionModel {
        table,
        future,
        hypotheses: Hypotheses::uniform(vec![RULE], 0.0),
        reveal: [0.9, 0.6, 0.9],
        discount: 0.95,
        keep: 12,
    }
}

fn follower_on(history: &[InteractionEvents]) -> Latent {
    let phi = Phi {
        rule: RULE,
        mode: RULE.mode_after(history),
    };
    assert_eq!(phi.mode, Z::Follower, "the human is still a follower");
    Latent {
        phi,
        z: Z::Follower,
    }
}

#[test]
fn the_rollout_policy_merges_only_while_the_human_stays_a_follower() {
    let m = model(influential(), vec![influential()]);
    for (merges, want) in [(1, Style::Merge), (3, Style::MergeThenYield)] {
        let h = history(merges);
        let x = Observed {
            history: h.clone(),
            played: 1,
            start: 0,
        };
        assert_eq!(
            informed_style(&m, &x, &follower_on(&h)),
            want,
            "{merges} merges in the last 6"
        );
    }
}

#[test]
fn a_start_without_influence_does_not_make_unified_merge_into_a_switch() {
    // Three merges in the last six: a fourth turns the human into a leader for good (the table's
    // merge never crashes into a leader, so nothing reverts it).
    let h = history(3);
    let mut u = Unified::new(
        UnifiedConfig {
            hypotheses: Hypotheses::uniform(vec![RULE], 0.0),
            ..UnifiedConfig::default()
        },
        4,
    );
    u.begin_interaction(&World::from_kind(SceneKind::Highway, 0.1), &h);
    // Reusing this interaction's table for the later ones, merging looks free: the roles score
    // the same everywhere, and merging is 5 better now.
    let blind = u.search_styles(uninfluential(), vec![uninfluential()]);
    assert_eq!(blind.style, Style::Merge, "{blind:?}");
    // With the later interactions' own tables, the switch is priced.
    let seen = u.search_styles(uninfluential(), vec![influential(), influential()]);
    assert_ne!(seen.style, Style::Merge, "{seen:?}");
    let q = seen.q;
    assert!(
        q[Style::MergeThenYield.index()] > q[Style::Merge.index()] + 100.0,
        "a fourth merge costs a follower for good: {q:?}"
    );
}

#[test]
fn later_tables_price_a_leader_however_unsure_the_robot_is_of_this_interactions_role() {
    // The later tables once took the style's manoeuvre under the current belief over z. After a
    // start that made a follower look like a leader, that picked manoeuvres doing equally
    // against either role, the later roles stopped mattering, and Unified merged a simulated
    // driver into a leader. Now the later tables are the same whatever the robot believes now,
    // and in every one a leader costs the robot more than a follower.
    // Simulation 1's highway: the robot starts 25 m ahead.
    let mut world = World::from_kind(SceneKind::Highway, 0.1);
    world.scene.robot_start.along = world.scene.human_start.along + 25.0;
    let start = {
        use rand::SeedableRng;
        world.start(Some(&mut rand_chacha::ChaCha8Rng::seed_from_u64(3)))
    };
    let tables_after = |merges: usize| {
        let mut u = Unified::new(
            UnifiedConfig {
                hypotheses: Hypotheses::uniform(vec![RULE], 0.0),
                interaction_seconds: 12.0,
                queries: 300,
                ..UnifiedConfig::default()
            },
            5,
        );
        u.begin_interaction(&world, &history(merges));
        let pz = u.belief.pz();
        (pz, u.choose_style(&world, &start).future)
    };
    let (pz_follower, sure_follower) = tables_after(0);
    let (pz_leader, sure_leader) = tables_after(4);
    assert!(
        pz_follower[0] > 0.9 && pz_leader[1] > 0.9,
        "{pz_follower:?} {pz_leader:?}"
    );
    assert_eq!(sure_follower.len(), 4, "one table per sampled later start");
    let best = |t: &OutcomeTable, z: Z| {
        Style::ALL
            .iter()
            .map(|&s| t.get(s, z).reward)
            .fold(f64::NEG_INFINITY, f64::max)
    };
    for t in &sure_leader {
        let (f, l) = (best(t, Z::Follower), best(t, Z::Leader));
        assert!(
            f > l + 50.0,
            "a leader costs little here: follower {f:.0}, leader {l:.0}: {t:?}"
        );
    }
    assert_eq!(
        sure_follower, sure_leader,
        "the later tables follow the belief"
    );
}

#[test]
fn later_tables_are_recomputed_when_the_scene_changes() {
    // The later tables are cached; a planner moved to another scene must not keep the old
    // scene's, so it ends up with what a fresh planner computes there.
    let config = UnifiedConfig {
        hypotheses: Hypotheses::uniform(vec![RULE], 0.0),
        queries: 200,
        ..UnifiedConfig::default()
    };
    let highway = World::from_kind(SceneKind::Highway, 0.1);
    let intersection = World::from_kind(SceneKind::Intersection, 0.1);
    let first = |u: &mut Unified, world: &World| {
        u.begin_interaction(world, &[]);
        let start = world.start::<rand_chacha::ChaCha8Rng>(None);
        u.choose_style(world, &start).future
    };
    let mut moved = Unified::new(config.clone(), 6);
    let on_highway = first(&mut moved, &highway);
    let after_move = first(&mut moved, &intersection);
    let fresh = first(&mut Unified::new(config, 6), &intersection);
    assert_ne!(on_highway, after_move, "kept the highway's later tables");
    assert_eq!(after_move, fresh);
}

/// Simulation 1's highway (the robot starts 25 m ahead) and start states drawn from its start
/// distribution.
fn sim1_highway_starts(n: usize) -> (World, Vec<influence_sim::world::State>) {
    use rand::SeedableRng;
    let mut world = World::from_kind(SceneKind::Highway, 0.1);
    world.scene.robot_start.along = world.scene.human_start.along + 25.0;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let starts = (0..n).map(|_| world.start(Some(&mut rng))).collect();
    (world, starts)
}

#[test]
fn a_leader_drawn_from_the_human_model_sometimes_crashes_into_a_merge_its_most_probable_play_passes()
 {
    // The table's human plays its most probable manoeuvre, and that leader never drives into a
    // robot that merges in front of it; a leader drawn from pi_H sometimes does, and the crash
    // is what turns a leader who reverts on a crash back into a follower.
    use influence_sim::planners::stackelberg::Stackelberg;
    use influence_sim::planners::unified::table::outcome_table;
    use influence_sim::solver::pomdp::SimRng;
    use rand::SeedableRng;
    let (world, starts) = sim1_highway_starts(4);
    let config = UnifiedConfig::default();
    let mut stack = Stackelberg::new(config.nested.clone(), 5);
    let mut draws = SimRng::seed_from_u64(9);
    let (mut mode_crashes, mut drawn_crashes, mut drawn_follower_crashes) = (0, 0, 0);
    for s in &starts {
        let timing = [12.0, config.human_period, config.yield_seconds];
        let as_follower = [1.0, 0.0];
        let t = outcome_table(
            &mut stack,
            &world,
            s,
            Default::default(),
            as_follower,
            timing,
            12,
            &mut draws,
        );
        assert_eq!(t.samples.len(), 12);
        mode_crashes += t.get(Style::Merge, Z::Leader).collision as u32;
        for drawn in &t.samples {
            drawn_crashes += drawn[Style::Merge.index()][Z::Leader.index()].collision as u32;
            drawn_follower_crashes +=
                drawn[Style::Merge.index()][Z::Follower.index()].collision as u32;
        }
    }
    assert_eq!(mode_crashes, 0, "the most probable leader passes a merge");
    assert!(
        drawn_crashes >= 2,
        "drawn leaders crashed into {drawn_crashes} of 48 merges"
    );
    assert_eq!(
        drawn_follower_crashes, 0,
        "a follower makes way for a merge"
    );
}

#[test]
fn the_transition_plays_the_drawn_tables_in_proportion_and_weighs_observations_by_their_share() {
    use influence_sim::planners::unified::momdp::InteractionObs;
    use influence_sim::solver::pomdp::{Momdp, SimRng};
    use rand::SeedableRng;
    // Four drawn tables; in one of them the merge against a leader is a crash.
    let mut table = influential();
    table.samples = vec![influential().cells; 4];
    let crash = &mut table.samples[2][Style::Merge.index()][Z::Leader.index()];
    (crash.collision, crash.reward) = (true, -370.0);
    let m = model(table, vec![]);
    let h = history(0);
    let x = Observed {
        history: h.clone(),
        played: 0,
        start: 0,
    };
    let leader = Latent {
        z: Z::Leader,
        ..follower_on(&h)
    };
    let mut rng = SimRng::seed_from_u64(1);
    let n = 4000;
    let crashes = (0..n)
        .filter(|_| {
            m.generate(&x, &leader, &Style::Merge, &mut rng)
                .obs
                .collision
        })
        .count();
    let share = crashes as f64 / n as f64;
    assert!(
        (share - 0.25).abs() < 0.03,
        "crashes in {share} of transitions"
    );
    let step = m.generate(&x, &leader, &Style::Merge, &mut rng);
    let obs = |collision| InteractionObs {
        collision,
        ..step.obs
    };
    let w = |o: &InteractionObs| m.obs_weight(&x, &leader, &Style::Merge, &step.x, &step.y, o);
    let ratio = w(&obs(true)) / w(&obs(false));
    let want = (1.0 + 3.0 * 1e-3) / (3.0 + 1e-3);
    assert!(
        (ratio - want).abs() < 1e-9,
        "p(crash) / p(no crash) = {ratio}, want {want}"
    );
}

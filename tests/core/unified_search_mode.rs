//! g_l inside Unified's search (issue 40, part 1). The search carries only the last events, as
//! many as the longest rule window; a human who turned leader and stayed one outlasts that
//! window, so the mode must travel in phi and g_l must move it on by one interaction (eq. I4),
//! not recompute it from the window alone.

use influence_sim::influence::history::InteractionEvents;
use influence_sim::influence::human::{Phi, Rule, Z, g_l};
use influence_sim::planners::unified::belief::{Hypotheses, Latent};
use influence_sim::planners::unified::momdp::{
    Cell, InteractionModel, Observed, OutcomeTable, Style, informed_style,
};
use influence_sim::solver::pomdp::{Momdp, SimRng};
use proptest::prelude::*;
use rand::SeedableRng;

/// `switch:3:6:end` and `switch:3:6:revert:end`: leader after the robot was ahead at the end of
/// more than 3 of the last 6 interactions; the second reverts on a crash.
fn rules() -> [Rule; 2] {
    [
        Rule::parse("switch:3:6:end").unwrap(),
        Rule::parse("switch:3:6:revert:end").unwrap(),
    ]
}

fn event(index: usize, ahead: bool, collision: bool) -> InteractionEvents {
    InteractionEvents {
        index,
        robot_first: ahead,
        robot_ahead_at_end: ahead,
        collision,
        lane_progress: 0.0,
    }
}

/// Four merges (ahead at the end), then twelve hold-backs: a leader from the full history, with
/// none of its merges left in the last twelve.
fn leader_then_hold_backs() -> Vec<InteractionEvents> {
    (0..16).map(|i| event(i, i < 4, false)).collect()
}

#[test]
fn the_mode_outlasts_the_window_that_made_it() {
    let h = leader_then_hold_backs();
    let last12 = &h[h.len() - 12..];
    for rule in rules() {
        assert_eq!(rule.mode_after(&h), Z::Leader, "{rule}: full history");
        assert_eq!(
            rule.mode_after(last12),
            Z::Follower,
            "{rule}: the last 12 alone hold no merge (the case the old search got wrong)"
        );
        // One more hold-back, moved on from the leader the full history says it is.
        let mut next = last12.to_vec();
        next.push(event(16, false, false));
        let phi = g_l(Phi::after(rule, &h), &next);
        assert_eq!(phi.mode, Z::Leader, "{rule}: g_l keeps the leader");
    }
    // A crash reverts only the reverting rule.
    let mut crashed = leader_then_hold_backs();
    crashed.push(event(16, false, true));
    let [stays, reverts] = rules();
    let tail = &crashed[crashed.len() - 12..];
    assert_eq!(g_l(Phi::after(stays, &h), tail).mode, Z::Leader);
    assert_eq!(g_l(Phi::after(reverts, &h), tail).mode, Z::Follower);
}

fn hold_back_table() -> OutcomeTable {
    let hold = Cell {
        reward: -300.0,
        robot_first: false,
        collision: false,
        lane_progress: 300.0,
        robot_ahead_at_end: false,
    };
    OutcomeTable {
        cells: [[hold; 2]; 3],
        ..OutcomeTable::default()
    }
}

#[test]
fn a_hold_back_inside_the_search_keeps_a_leader_a_leader() {
    let h = leader_then_hold_backs();
    for rule in rules() {
        let hypotheses = Hypotheses::uniform(vec![rule], 0.0);
        let keep = hypotheses.window();
        assert_eq!(keep, 6);
        let model = InteractionModel {
            table: hold_back_table(),
            future: vec![hold_back_table()],
            hypotheses,
            reveal: [0.9, 0.6, 0.9],
            discount: 0.95,
            keep,
        };
        // The root as Unified builds it: the last `keep` events, the particle's phi from the
        // exact belief over the whole history.
        let x = Observed {
            history: h[h.len() - keep..].to_vec(),
            played: 0,
            start: 0,
        };
        let y = Latent {
            phi: Phi::after(rule, &h),
            z: Z::Leader,
        };
        let mut rng = SimRng::seed_from_u64(7);
        let (mut x, mut y) = (x, y);
        for step in 0..5 {
            let next = model.generate(&x, &y, &Style::HoldBack, &mut rng);
            assert_eq!(
                next.y.phi.mode,
                Z::Leader,
                "{rule}: step {step} of holding back turned the leader into a follower"
            );
            assert_eq!(next.y.z, Z::Leader, "no slip: z follows the mode");
            assert!(next.x.history.len() <= keep);
            (x, y) = (next.x, next.y);
        }
        // The rollout below the tree sees the same leader.
        let _ = informed_style(&model, &x, &y);
    }
}

/// The switch rule as docs/humans.md states it, replayed over the whole history (the form the
/// code had before g_l became a one-interaction step): the reference the step must agree with.
fn replayed_mode(rule: Rule, history: &[InteractionEvents]) -> Z {
    let Rule::Switch {
        k,
        m,
        crash_reverts,
        at_end,
    } = rule
    else {
        return rule.mode_after(&[]);
    };
    let merged = |e: &InteractionEvents| {
        if at_end {
            e.robot_ahead_at_end
        } else {
            e.robot_first
        }
    };
    let mut mode = Z::Follower;
    let mut since_crash = 0;
    for (i, e) in history.iter().enumerate() {
        if crash_reverts && e.collision {
            mode = Z::Follower;
            since_crash = i + 1;
            continue;
        }
        let from = (i + 1).saturating_sub(m).max(since_crash);
        if history[from..=i].iter().filter(|e| merged(e)).count() > k {
            mode = Z::Leader;
        }
    }
    mode
}

proptest! {
    /// g_l moved on one interaction at a time over a window of the rule's length gives the mode
    /// of the whole history, replayed, for every rule of the broad family.
    #[test]
    fn g_l_over_a_window_is_the_whole_history(
        events in prop::collection::vec((any::<bool>(), any::<bool>(), prop::bool::weighted(0.1)), 0..40),
        pick in 0usize..315,
    ) {
        let hypotheses = Hypotheses::family();
        let rule = hypotheses.rules[pick % hypotheses.rules.len()].0;
        let h: Vec<InteractionEvents> = events
            .iter()
            .enumerate()
            .map(|(i, &(first, end, crash))| InteractionEvents {
                index: i,
                robot_first: first,
                robot_ahead_at_end: end,
                collision: crash,
                lane_progress: 0.0,
            })
            .collect();
        let keep = hypotheses.window();
        let mut phi = Phi::initial(rule);
        for n in 1..=h.len() {
            phi = g_l(phi, &h[n.saturating_sub(keep)..n]);
            let want = replayed_mode(rule, &h[..n]);
            prop_assert_eq!(phi.mode, want, "{} after {} events", rule, n);
            prop_assert_eq!(rule.mode_after(&h[..n]), want);
        }
    }
}

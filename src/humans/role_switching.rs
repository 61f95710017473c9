//! The role-switching Stackelberg driver of simulation 1 (paper section 6.1): a Boltzmann driver
//! (the shared pi_H of eq. I2) that plays follower until the robot merged in front of it in more
//! than k of the last m interactions, then plays leader, and (optionally) follower again after a
//! crash. Its phi is [`Rule::Switch`], and its role z for an interaction is g_l of the history
//! (eq. I4), so the driver is a plain function of (seed, history) and can be rebuilt per trial.

use super::HumanDriver;
use super::spec::{MergeRule, Role, RoleSwitchingSpec};
use crate::influence::history::InteractionEvents;
use crate::influence::human::{HumanModel, Intent, Phi, RobotExpectation, Rule, Z, sample_from};
use crate::world::{Control, State, World};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::collections::VecDeque;

/// A simulated driver of the human's car that switches between follower and leader.
pub struct RoleSwitchingDriver {
    spec: RoleSwitchingSpec,
    model: HumanModel,
    phi: Phi,
    z: Z,
    rng: ChaCha8Rng,
    /// What the driver saw, oldest first, for the reaction delay.
    seen: VecDeque<(State, Control)>,
    /// The last state of the interaction being driven (for `merge = "cut_in"`).
    last_state: Option<State>,
    /// Cut-ins this driver witnessed, by interaction index (for `merge = "cut_in"`).
    cut_ins: Vec<(usize, bool)>,
    /// The manoeuvre being carried out and how long (s) it has been held.
    held: Option<(Intent, f64)>,
}

impl RoleSwitchingDriver {
    pub fn new(spec: &RoleSwitchingSpec, seed: u64) -> Self {
        let rule = Rule::Switch {
            k: spec.threshold,
            m: spec.window,
            crash_reverts: spec.revert_on_crash,
            at_end: spec.merge == MergeRule::AheadAtEnd,
        };
        let model = HumanModel {
            beta: spec.beta,
            ..HumanModel::default()
        };
        let z = start_z(spec.start_role);
        RoleSwitchingDriver {
            spec: spec.clone(),
            model,
            phi: Phi { rule, mode: z },
            z,
            rng: ChaCha8Rng::seed_from_u64(seed),
            seen: VecDeque::new(),
            last_state: None,
            cut_ins: Vec::new(),
            held: None,
        }
    }

    /// The role the driver plays in the current interaction.
    pub fn z(&self) -> Z {
        self.z
    }

    pub fn phi(&self) -> Phi {
        self.phi
    }

    /// Whether the robot ended the interaction in the human's lane, ahead by at most `merge_gap`.
    fn cut_in(&self, world: &World, s: &State) -> bool {
        let route = &world.scene.human_route;
        let (s_h, _) = route.project(s.human.pos);
        let (s_r, d_r) = route.project(s.robot.pos);
        d_r <= crate::influence::history::half_lane(world)
            && s_r > s_h
            && s_r - s_h <= self.spec.merge_gap
    }

    /// The history as the switching rule reads it: "robot_first" replaced by what counts as a
    /// merge in front under this spec.
    fn merges(&self, history: &[InteractionEvents]) -> Vec<InteractionEvents> {
        history
            .iter()
            .map(|e| {
                let mut e = *e;
                if self.spec.merge == MergeRule::CutIn
                    && let Some((_, c)) = self.cut_ins.iter().find(|(i, _)| *i == e.index)
                {
                    e.robot_first = *c;
                }
                e
            })
            .collect()
    }
}

/// z for the next interaction: g_l (eq. I4) from the start role. A leader-starting driver stays
/// leader until its first crash; from then on it follows the rule, over the whole history or,
/// with `forget_on_switch`, over the interactions since that crash. A follower-starting driver's
/// only role change is to leader, which lasts until a crash, and a crash with `revert_on_crash`
/// restarts the rule's count anyway, so for it forgetting changes nothing.
fn role(spec: &RoleSwitchingSpec, phi: Phi, merges: &[InteractionEvents]) -> Z {
    let first_crash = merges.iter().position(|e| e.collision);
    match (spec.start_role, first_crash) {
        (Role::Follower, _) => phi.mode,
        (Role::Leader, None) => Z::Leader,
        (Role::Leader, Some(c)) if spec.forget_on_switch => phi.rule.mode_after(&merges[c + 1..]),
        (Role::Leader, Some(_)) => phi.mode,
    }
}

fn start_z(role: Role) -> Z {
    match role {
        Role::Follower => Z::Follower,
        Role::Leader => Z::Leader,
    }
}

impl HumanDriver for RoleSwitchingDriver {
    fn begin_interaction(&mut self, world: &World, history: &[InteractionEvents]) {
        if let (Some(s), Some(last)) = (self.last_state.take(), history.last()) {
            let c = self.cut_in(world, &s);
            self.cut_ins.push((last.index, c));
        }
        let merges = self.merges(history);
        self.phi = Phi::after(self.phi.rule, &merges);
        self.z = role(&self.spec, self.phi, &merges);
        self.seen.clear();
        self.held = None;
    }

    fn act(&mut self, world: &World, state: &State, robot_last: Control) -> Control {
        self.last_state = Some(*state);
        self.seen.push_back((*state, robot_last));
        while self.seen.len() > self.spec.reaction_delay + 1 {
            self.seen.pop_front();
        }
        let (s, r) = self.seen[0];
        let (intent, t) = match self.held {
            Some((i, t)) if t + 1e-9 < self.spec.decision_period => (i, t),
            _ => {
                let d =
                    self.model
                        .action_distribution(world, &s, self.z, &RobotExpectation::Repeat(r));
                (sample_from(&d, &mut self.rng).intent, 0.0)
            }
        };
        self.held = Some((intent, t + world.dt));
        let scene = &world.scene;
        let mut u = intent.control(
            &scene.human_car,
            &s.human,
            &scene.human_route,
            t,
            Some(&s.robot),
        );
        if self.spec.steer_noise > 0.0 {
            u.steer += Normal::new(0.0, self.spec.steer_noise)
                .expect("validated sd")
                .sample(&mut self.rng);
        }
        if self.spec.pedal_noise > 0.0 {
            u.accel += Normal::new(0.0, self.spec.pedal_noise)
                .expect("validated sd")
                .sample(&mut self.rng);
        }
        u.clamped(&world.scene.human_car)
    }

    fn truth(&self) -> (String, String) {
        (self.z.name().to_string(), self.phi.rule.to_string())
    }

    /// A leader goes first, a follower yields: the role z this interaction's g_l gave.
    fn goes_first(&mut self, _world: &World, _state: &State) -> bool {
        self.z == Z::Leader
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::SceneKind;
    use rand::Rng;

    fn ev(index: usize, robot_first: bool, collision: bool) -> InteractionEvents {
        InteractionEvents {
            index,
            robot_first,
            collision,
            lane_progress: 0.0,
            robot_ahead_at_end: robot_first,
        }
    }

    fn role_after(spec: &RoleSwitchingSpec, history: &[InteractionEvents]) -> Z {
        let world = World::from_kind(SceneKind::Highway, 0.1);
        let mut d = RoleSwitchingDriver::new(spec, 7);
        d.begin_interaction(&world, history);
        d.z()
    }

    #[test]
    fn switches_to_leader_after_more_than_k_of_last_m_merges_and_reverts_after_a_crash() {
        let spec = RoleSwitchingSpec::default(); // k = 3, m = 6, revert
        let firsts = [true, false, true, true];
        let h: Vec<_> = firsts
            .iter()
            .enumerate()
            .map(|(i, &f)| ev(i, f, false))
            .collect();
        assert_eq!(role_after(&spec, &[]), Z::Follower);
        assert_eq!(
            role_after(&spec, &h),
            Z::Follower,
            "3 of 4 is not more than 3"
        );
        let mut h4 = h.clone();
        h4.push(ev(4, true, false));
        assert_eq!(role_after(&spec, &h4), Z::Leader, "4 of the last 6");
        // Spread out: 4 merges but never more than 3 within a window of 6.
        let spread: Vec<_> = (0..12).map(|i| ev(i, i % 3 == 0, false)).collect();
        assert_eq!(role_after(&spec, &spread), Z::Follower);
        let mut crash = h4.clone();
        crash.push(ev(5, true, true));
        assert_eq!(
            role_after(&spec, &crash),
            Z::Follower,
            "reverts after a crash"
        );
        let keep = RoleSwitchingSpec {
            revert_on_crash: false,
            ..spec.clone()
        };
        assert_eq!(
            role_after(&keep, &crash),
            Z::Leader,
            "no revert when switched off"
        );
        let k1 = RoleSwitchingSpec {
            threshold: 1,
            window: 2,
            ..spec
        };
        assert_eq!(
            role_after(&k1, &[ev(0, true, false), ev(1, true, false)]),
            Z::Leader
        );
    }

    /// `forget_on_switch` (issue 27: it was read and never used): a leader starter without a
    /// crash revert turns follower at its first crash and, forgetting, counts only the merges
    /// after it; a follower starter's role is the same either way, since its one switch (to
    /// leader) lasts until a crash and a reverting crash restarts the count.
    #[test]
    fn forgetting_restarts_a_leader_starters_count_at_its_first_crash() {
        let leader = RoleSwitchingSpec {
            start_role: Role::Leader,
            threshold: 1,
            window: 6,
            revert_on_crash: false,
            forget_on_switch: false,
            ..RoleSwitchingSpec::default()
        };
        let forgets = RoleSwitchingSpec {
            forget_on_switch: true,
            ..leader.clone()
        };
        let before = [ev(0, true, false), ev(1, true, false)];
        assert_eq!(
            role_after(&leader, &before),
            Z::Leader,
            "a leader until a crash"
        );
        assert_eq!(role_after(&forgets, &before), Z::Leader);
        let mut crashed = before.to_vec();
        crashed.push(ev(2, false, true));
        assert_eq!(
            role_after(&leader, &crashed),
            Z::Leader,
            "2 merges in the last 6 count after the crash"
        );
        assert_eq!(
            role_after(&forgets, &crashed),
            Z::Follower,
            "no merge since the crash"
        );
        crashed.extend([ev(3, true, false), ev(4, true, false)]);
        assert_eq!(
            role_after(&forgets, &crashed),
            Z::Leader,
            "2 since the crash"
        );

        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for revert_on_crash in [true, false] {
            let keeps = RoleSwitchingSpec {
                threshold: 2,
                window: 4,
                revert_on_crash,
                ..RoleSwitchingSpec::default()
            };
            let forgets = RoleSwitchingSpec {
                forget_on_switch: true,
                ..keeps.clone()
            };
            for _ in 0..200 {
                let h: Vec<_> = (0..12)
                    .map(|i| ev(i, rng.random_bool(0.5), rng.random_bool(0.15)))
                    .collect();
                for n in 0..=h.len() {
                    assert_eq!(role_after(&keeps, &h[..n]), role_after(&forgets, &h[..n]));
                }
            }
        }
    }
}

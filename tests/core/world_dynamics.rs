//! Both CARLO car models against values worked out by hand, input
//! validation, determinism over 10 000 steps, and a property test that finite inputs never make
//! a NaN state.

use glam::DVec2;
use influence_sim::world::vehicle::integrate;
use influence_sim::world::{
    CarState, Control, InputError, Model, SceneKind, State, VehicleParams, World,
};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn close(a: f64, b: f64) {
    assert!((a - b).abs() < 1e-12, "{a} != {b}");
}

fn car(model: Model) -> VehicleParams {
    VehicleParams {
        model,
        ..VehicleParams::default()
    }
}

#[test]
fn bicycle_straight_line_by_hand() {
    // a = 1.06 - 0.06 = 1; v' = 10 + 1 * 0.1 = 10.1; x' = (10 + 10.1) / 2 * 0.1 = 1.005.
    let s = CarState::new(DVec2::ZERO, 0.0, 10.0);
    let n = integrate(&car(Model::Bicycle), &s, Control::new(0.0, 1.06), 0.1);
    close(n.speed, 10.1);
    close(n.pos.x, 1.005);
    close(n.pos.y, 0.0);
    close(n.heading, 0.0);
}

#[test]
fn bicycle_turn_by_hand() {
    // delta = atan(2 tan 0.1) makes the slip angle beta = atan(0.5 tan delta) = 0.1 exactly.
    // a = 0.06 - 0.06 = 0, so v = v' = 10; l_r = 2:
    // psi' = 10 / 2 * sin(0.1) * 0.1 = 0.049916708323414;
    // position = 10 * 0.1 * (cos, sin)(psi' / 2 + 0.1) = (0.99220285855269, 0.12463341237352).
    let s = CarState::new(DVec2::ZERO, 0.0, 10.0);
    let n = integrate(
        &car(Model::Bicycle),
        &s,
        Control::new(0.19803907709180682, 0.06),
        0.1,
    );
    close(n.speed, 10.0);
    close(n.heading, 0.04991670832341408);
    close(n.pos.x, 0.9922028585526915);
    close(n.pos.y, 0.12463341237351913);
}

#[test]
fn point_mass_by_hand() {
    // omega' = 10 * 0.02 = 0.2; a' = 1.6 - 0.06 * 10 = 1.0;
    // psi' = (0 + 0.2) * 0.1 / 2 = 0.01; v' = 10 + (0 + 1) * 0.1 / 2 = 10.05;
    // x' = (10 + 10.05 cos 0.01) * 0.05 = 1.0024748752093744; y' = 10.05 sin 0.01 * 0.05.
    let s = CarState::new(DVec2::ZERO, 0.0, 10.0);
    let n = integrate(&car(Model::PointMass), &s, Control::new(0.02, 1.6), 0.1);
    close(n.yaw_rate, 0.2);
    close(n.accel, 1.0);
    close(n.heading, 0.01);
    close(n.speed, 10.05);
    close(n.pos.x, 1.0024748752093744);
    close(n.pos.y, 0.00502491625041875);
    // The next step integrates from the stored derivatives: psi'' = 0.01 + (0.2 + 10.05 * 0.02) * 0.05.
    let m = integrate(&car(Model::PointMass), &n, Control::new(0.02, 1.6), 0.1);
    close(m.heading, 0.01 + (0.2 + 10.05 * 0.02) * 0.05);
}

#[test]
fn speed_is_clipped_and_there_is_no_reverse_unless_configured() {
    for model in [Model::Bicycle, Model::PointMass] {
        let p = car(model);
        let mut s = CarState::new(DVec2::ZERO, 0.0, 0.5);
        for _ in 0..50 {
            s = integrate(&p, &s, Control::new(0.0, -8.0), 0.1);
        }
        assert_eq!(s.speed, 0.0, "{model:?} reversed");
        let reversing = VehicleParams {
            min_speed: -3.0,
            ..p
        };
        let mut r = CarState::new(DVec2::ZERO, 0.0, 0.5);
        for _ in 0..50 {
            r = integrate(&reversing, &r, Control::new(0.0, -8.0), 0.1);
        }
        assert_eq!(r.speed, -3.0, "{model:?} did not reverse to min_speed");
        assert!(r.pos.x < 0.0);
        let mut f = CarState::new(DVec2::ZERO, 0.0, 30.0);
        for _ in 0..100 {
            f = integrate(&p, &f, Control::new(0.0, 4.0), 0.1);
        }
        assert_eq!(f.speed, p.max_speed, "{model:?} exceeded max speed");
    }
}

#[test]
fn any_dt_gives_a_consistent_trajectory() {
    // Halving dt twice converges: the trapezoid rule's error shrinks with the step.
    let p = car(Model::PointMass);
    let run = |dt: f64| {
        let mut s = CarState::new(DVec2::ZERO, 0.0, 10.0);
        for _ in 0..(2.0 / dt).round() as usize {
            s = integrate(&p, &s, Control::new(0.03, 1.0), dt);
        }
        s.pos
    };
    let (a, b, c) = (run(0.1), run(0.05), run(0.025));
    assert!(b.distance(c) < a.distance(b), "no convergence: {a} {b} {c}");
    assert!(
        b.distance(c) < 0.6 * a.distance(b),
        "error does not shrink with dt: {a} {b} {c}"
    );
}

#[test]
fn non_finite_inputs_are_refused_and_never_reach_the_state() {
    let world = World::from_kind(SceneKind::Highway, 0.05);
    let s = world.start::<ChaCha8Rng>(None);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let err = world
            .step(&s, Control::new(bad, 0.0), Control::ZERO)
            .unwrap_err();
        assert!(matches!(
            err,
            InputError::NotFinite {
                which: "steering",
                ..
            }
        ));
        let err = world
            .step(&s, Control::ZERO, Control::new(0.0, bad))
            .unwrap_err();
        assert!(matches!(
            err,
            InputError::NotFinite {
                which: "acceleration",
                ..
            }
        ));
        assert_eq!(Control::new(bad, bad).sanitized(), Control::ZERO);
    }
}

fn random_run(kind: SceneKind, seed: u64, steps: usize) -> Vec<State> {
    let world = World::from_kind(kind, 0.05);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut s = world.start(Some(&mut rng));
    let mut out = Vec::with_capacity(steps);
    for _ in 0..steps {
        let mut u = || Control::new(rng.random_range(-0.2..0.2), rng.random_range(-9.0..5.0));
        let (h, r) = (u(), u());
        s = world.step(&s, h, r).unwrap().0;
        out.push(s);
    }
    out
}

#[test]
fn ten_thousand_steps_are_bit_identical() {
    for kind in SceneKind::ALL {
        let (a, b) = (random_run(kind, 11, 10_000), random_run(kind, 11, 10_000));
        let bits = |s: &State| {
            [
                s.human.pos.x,
                s.human.pos.y,
                s.human.heading,
                s.human.speed,
                s.robot.pos.x,
                s.robot.pos.y,
                s.robot.heading,
                s.robot.speed,
            ]
            .map(f64::to_bits)
        };
        assert!(
            a.iter().zip(&b).all(|(x, y)| bits(x) == bits(y)),
            "{kind:?} not deterministic"
        );
        assert_ne!(
            bits(&a[9_999]),
            bits(&random_run(kind, 12, 10_000)[9_999]),
            "seed has no effect"
        );
    }
}

proptest! {
    #[test]
    fn finite_inputs_never_make_a_nan_state(
        kind in 0usize..3,
        dt in 0.001f64..1.0,
        controls in proptest::collection::vec((-1e300f64..1e300, -1e300f64..1e300, -1e6f64..1e6, -1e6f64..1e6), 1..200),
    ) {
        let world = World::from_kind(SceneKind::ALL[kind], dt);
        let mut s = world.start::<ChaCha8Rng>(None);
        for (a, b, c, d) in controls {
            let (next, tick) = world.step(&s, Control::new(a, b), Control::new(c, d)).unwrap();
            prop_assert!(next.human.is_finite() && next.robot.is_finite(), "{:?}", next);
            prop_assert!(tick.distance.is_finite() && tick.human_score.is_finite() && tick.robot_reward.is_finite());
            s = next;
        }
    }
}

/// CARLO's point-mass block as the reference implementation writes it: the trapezoid step on
/// speed, then the *mean* of the old and the new velocity stored as the new velocity (with
/// `carlo_mean` true). Without that last step it is our `Model::PointMass`.
fn carlo_point_mass_x(ticks: u32, dt: f64, u: f64, carlo_mean: bool) -> (f64, f64) {
    let (friction, v_max) = (0.06, 35.0);
    let (mut x, mut v, mut a_prev) = (0.0, 10.0, 0.0);
    for _ in 0..ticks {
        let a = u - friction * v;
        let mut v1 = (v + (a_prev + a) * dt / 2.0).clamp(0.0, v_max);
        if carlo_mean {
            v1 = (v + v1) / 2.0;
        }
        x += (v + v1) / 2.0 * dt;
        v = v1;
        a_prev = a;
    }
    (x, v)
}

/// docs/world.md states the difference: full throttle from 10 m/s for 100 ticks of 0.1 s, our
/// point mass matches CARLO's update without its velocity averaging to rounding, and is 63 m
/// ahead of CARLO's own car (which gains speed at half the commanded rate).
#[test]
fn the_point_mass_differs_from_carlo_by_its_velocity_averaging() {
    let p = World::from_kind(SceneKind::Highway, 0.1).scene.human_car;
    let mut s = CarState::new(DVec2::ZERO, std::f64::consts::FRAC_PI_2, 10.0);
    for _ in 0..100 {
        s = integrate(&p, &s, Control::new(0.0, 4.0), 0.1);
    }
    let (ours, _) = carlo_point_mass_x(100, 0.1, 4.0, false);
    let (carlo, carlo_v) = carlo_point_mass_x(100, 0.1, 4.0, true);
    assert!((s.pos.y - ours).abs() < 1e-9, "{} vs {ours}", s.pos.y);
    let gap = s.pos.y - carlo;
    assert!((gap - 63.3).abs() < 0.1, "gap {gap:.2} m");
    assert!((s.speed - 35.0).abs() < 1e-9 && (carlo_v - 24.66).abs() < 0.01);
}

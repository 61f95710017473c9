//! Collision events are counted once per contact; lane progress, on-road and the rewards of
//! eqs. U1 and U2 follow the documented weights.

use glam::DVec2;
use influence_sim::world::{
    CarState, Control, RewardWeights, SceneKind, State, TrialMeasures, World,
};

fn highway() -> World {
    World::from_kind(SceneKind::Highway, 0.05)
}

/// Human in the right lane at y = 0; robot at the given gap ahead in the same lane.
fn column(world: &World, gap: f64, human_speed: f64, robot_speed: f64) -> State {
    let x = world.scene.human_route.at(0.0).0.x;
    State {
        tick: 0,
        human: CarState::new(DVec2::new(x, 0.0), std::f64::consts::FRAC_PI_2, human_speed),
        robot: CarState::new(DVec2::new(x, gap), std::f64::consts::FRAC_PI_2, robot_speed),
        in_contact: false,
    }
}

/// Controls that hold each car's speed against the point mass's friction drag.
fn hold(world: &World, s: &State) -> (Control, Control) {
    let f = world.scene.human_car.friction;
    (
        Control::new(0.0, f * s.human.speed),
        Control::new(0.0, f * s.robot.speed),
    )
}

#[test]
fn a_lasting_contact_is_one_collision_and_a_new_contact_is_another() {
    let world = highway();
    // The human closes a 4.5 m gap (0.5 m between bumpers) at 5 m/s, then both hold speed together.
    let mut s = column(&world, 4.5, 25.0, 20.0);
    let mut m = TrialMeasures::default();
    let mut contact_ticks = 0;
    for i in 0..40 {
        let (mut uh, ur) = hold(&world, &s);
        if i >= 2 {
            uh.accel = ur.accel - (s.human.speed - s.robot.speed) / world.dt;
        }
        let (next, tick) = world.step(&s, uh, ur).unwrap();
        contact_ticks += tick.contact as u32;
        m.add(&tick);
        s = next;
    }
    assert!(
        contact_ticks > 20,
        "the cars should stay in contact, were for {contact_ticks} ticks"
    );
    assert_eq!(m.collisions, 1);
    assert_eq!(m.min_distance, 0.0);
    // Separate, then collide again: a second event.
    s.robot.pos.y += 10.0;
    s.human.speed = 30.0;
    for _ in 0..40 {
        let (uh, ur) = hold(&world, &s);
        let (next, tick) = world.step(&s, uh, ur).unwrap();
        m.add(&tick);
        s = next;
    }
    assert_eq!(m.collisions, 2);
}

#[test]
fn rewards_follow_eqs_u1_u2_with_the_weights() {
    let world = highway();
    let s = column(&world, 50.0, 20.0, 20.0);
    let (uh, ur) = hold(&world, &s);
    let (next, t) = world.step(&s, uh, ur).unwrap();
    let progress = next.human.pos.y - s.human.pos.y;
    assert!((t.lane_progress - progress).abs() < 1e-12 && progress > 0.9);
    assert!(t.human_on_road && !t.collision);
    let w = RewardWeights::default();
    assert!((t.robot_reward - w.robot_human_speed * progress).abs() < 1e-12);
    assert!((t.human_score - w.human_speed * progress).abs() < 1e-12);

    // Off the road: the human's score pays 10 per second.
    let mut off = s;
    off.human.pos.x = 20.0;
    let (_, t) = world.step(&off, uh, ur).unwrap();
    assert!(!t.human_on_road);
    assert!((t.human_score - (t.lane_progress - 10.0 * world.dt)).abs() < 1e-12);

    // A collision event costs 10 to the robot and 100 to the human, once.
    let crash = column(&world, 3.9, 20.0, 20.0);
    let (_, t) = world.step(&crash, uh, ur).unwrap();
    assert!(t.collision);
    assert!((t.robot_reward - (-t.lane_progress - 10.0)).abs() < 1e-12);
    assert!((t.human_score - (t.lane_progress - 100.0)).abs() < 1e-12);
}

#[test]
fn lane_progress_follows_the_roundabout_route() {
    let world = World::from_kind(SceneKind::Roundabout, 0.05);
    let route = &world.scene.human_route;
    let len = route.length();
    // Points along the route project back to their own arc length.
    for k in 0..=20 {
        let s = len * k as f64 / 20.0;
        let (p, _) = route.at(s);
        let (back, lateral) = route.project(p);
        assert!(
            (back - s).abs() < 1e-6 && lateral < 1e-6,
            "s {s}: projected {back}, lateral {lateral}"
        );
    }
    assert!(len > 150.0 && len < 200.0, "route length {len}");
}

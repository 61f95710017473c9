//! Each scene's start poses are on the road and apart, and the safe default keeps the robot on
//! its road for a whole interaction.

use influence_sim::planners::{Observation, Planner, hold_lane::HoldLane};
use influence_sim::world::track;
use influence_sim::world::{Control, SceneKind, World};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn corners(world: &World, c: &influence_sim::world::CarState) -> Vec<glam::DVec2> {
    world.human_shape(c).vertices()
}

#[test]
fn start_poses_are_on_the_road_and_not_colliding() {
    for kind in SceneKind::ALL {
        let world = World::from_kind(kind, 0.05);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for trial in 0..200 {
            let rng = if trial == 0 { None } else { Some(&mut rng) };
            let s = world.start(rng);
            assert!(
                world.scene.is_on_road(&corners(&world, &s.human)),
                "{kind:?}: human starts off road"
            );
            assert!(
                world.scene.is_on_road(&corners(&world, &s.robot)),
                "{kind:?}: robot starts off road"
            );
            let d = world
                .human_shape(&s.human)
                .distance(&world.robot_shape(&s.robot));
            assert!(d > 1.0, "{kind:?}: cars start {d} m apart");
            for b in &world.scene.buildings {
                assert!(
                    !b.overlaps(&world.human_shape(&s.human)),
                    "{kind:?}: human starts in a building"
                );
                assert!(
                    !b.overlaps(&world.robot_shape(&s.robot)),
                    "{kind:?}: robot starts in a building"
                );
            }
        }
    }
}

#[test]
fn both_cars_can_follow_their_routes_for_a_whole_interaction() {
    for kind in SceneKind::ALL {
        let world = World::from_kind(kind, 0.05);
        let mut s = world.start::<ChaCha8Rng>(None);
        let mut robot = HoldLane::cruise();
        let scene = &world.scene;
        // Space the cars out in time so that they do not meet: this test is about the roads.
        let human_speed = scene.human_start.speed;
        for tick in 0..120 {
            let obs = Observation {
                state: s,
                last_human: Control::ZERO,
                interaction: 0,
                history: &[],
            };
            let ur = robot.plan(&world, &obs).controls[0];
            let target = track::Target {
                offset: 0.0,
                speed: human_speed,
            };
            let uh = track::track(&scene.human_car, &s.human, &scene.human_route, target);
            let (next, _t) = world.step(&s, uh, ur).unwrap();
            s = next;
            assert!(
                scene.is_on_road(&corners(&world, &s.human)),
                "{kind:?}: human off road at tick {tick}: {:?}",
                s.human
            );
            assert!(
                scene.is_on_road(&corners(&world, &s.robot)),
                "{kind:?}: robot off road at tick {tick}: {:?}",
                s.robot
            );
        }
        assert!(
            world.progress(&s.human) > 60.0,
            "{kind:?}: human made little progress"
        );
    }
}

//! Issue 21 item 7: on the roundabout every planner keeps the robot in its lane (on the ring's
//! outer lane, never on the marker ring or in the inner lane, and not cutting the entry), and the
//! lane-keeping law that drives the simulated humans keeps the human's car in its lane too.

use influence_sim::humans::spec::RoleSwitchingSpec;
use influence_sim::humans::{HumanDriver, RoleSwitchingDriver};
use influence_sim::planners;
use influence_sim::trial::{RobotDriver, Trial, TrialSpec};
use influence_sim::world::scenes::RING_OUTER;
use influence_sim::world::{CarState, Route, SceneKind, World};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Where the ring's outer lane begins: the marker ring's outer edge (30 + 3.5 + 0.5 m).
const OUTER_LANE_INNER_EDGE: f64 = 34.0;

/// The worst of one car's lane keeping over a trial.
#[derive(Debug)]
struct Keeping {
    /// Largest distance from the car's centre to its route's centre line (m).
    worst_offset: f64,
    /// Smallest distance from the island's centre while the car is in the ring (m).
    min_radius: f64,
}

impl Keeping {
    fn new() -> Self {
        Keeping {
            worst_offset: 0.0,
            min_radius: f64::INFINITY,
        }
    }

    fn add(&mut self, car: &CarState, route: &Route) {
        self.worst_offset = self.worst_offset.max(route.project(car.pos).1);
        let r = car.pos.length();
        if r < RING_OUTER {
            self.min_radius = self.min_radius.min(r);
        }
    }
}

/// One roundabout trial of `steps` ticks with `planner` as the robot and the default simulated
/// human; the lane keeping of (robot, human).
fn trial(planner: &str, steps: u32, seed: u64) -> (Keeping, Keeping) {
    let world = World::from_kind(SceneKind::Roundabout, 0.05);
    let robot = planners::build(planner, &toml::Table::new(), seed).unwrap();
    let robot = RobotDriver::sync(robot, world.clone(), 2);
    let mut human = RoleSwitchingDriver::new(&RoleSwitchingSpec::default(), seed);
    human.begin_interaction(&world, &[]);
    let mut starts = ChaCha8Rng::seed_from_u64(seed);
    let start = world.start(Some(&mut starts));
    let spec = TrialSpec {
        steps,
        interaction: 0,
        ends_early: true,
    };
    let mut t = Trial::start(world.clone(), start, spec, Vec::new(), robot);
    let (mut r, mut h) = (Keeping::new(), Keeping::new());
    loop {
        r.add(&t.state().robot, &world.scene.robot_route);
        h.add(&t.state().human, &world.scene.human_route);
        let u = human.act(&t.world, t.state(), t.last_robot());
        if t.tick(u).is_some() {
            break;
        }
    }
    (r, h)
}

/// Half a car's width (m): a centre this far inside the outer lane keeps the car off the marker.
const HALF_WIDTH: f64 = 1.0;

#[test]
fn every_planner_keeps_the_robot_in_the_outer_lane_of_the_roundabout() {
    for &name in planners::NAMES {
        for seed in [1, 2] {
            let (r, h) = trial(name, 200, seed);
            let at = format!("{name}, seed {seed}: robot {r:?}, human {h:?}");
            // Before the entry bends and curvature feed-forward, pure pursuit cut the square
            // entry corner by 1.8-3.5 m and ran on the marker ring (radius 33.5 m).
            assert!(r.worst_offset < 0.5, "robot strays from its lane: {at}");
            assert!(h.worst_offset < 0.6, "simulated human strays: {at}");
            for k in [&r, &h] {
                assert!(
                    k.min_radius >= OUTER_LANE_INNER_EDGE + HALF_WIDTH,
                    "a car touches the marker ring: {at}"
                );
            }
        }
    }
}

#[test]
fn the_roundabout_routes_are_smooth_so_that_a_car_can_follow_them() {
    let world = World::from_kind(SceneKind::Roundabout, 0.05);
    let scene = &world.scene;
    let routes = [&scene.human_route, &scene.robot_route]
        .into_iter()
        .chain(scene.lanes.iter().map(|l| &l.centre));
    for route in routes {
        let mut s = 0.0;
        for piece in &route.pieces {
            let len = piece.length();
            // Across every joint the route's heading is continuous.
            if s > 0.0 {
                let (p0, t0) = route.at(s - 1e-6);
                let (p1, t1) = route.at(s + 1e-6);
                assert!(p0.distance(p1) < 1e-4, "gap at s = {s}");
                assert!(
                    t0.angle_to(t1).abs() < 1e-4,
                    "corner at s = {s}: {t0} -> {t1}"
                );
            }
            s += len;
        }
        // No bend is tighter than the point-mass car's turning radius (1 / max_steer).
        let tightest = (0..(route.length() as usize))
            .map(|k| route.curvature(k as f64, 0.0).abs())
            .fold(0.0, f64::max);
        assert!(
            tightest <= scene.robot_car.max_steer,
            "curvature {tightest}"
        );
    }
}

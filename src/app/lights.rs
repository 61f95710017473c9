//! What the cars signal on screen, so that the robot's reactions can be seen: brake lights when a
//! car brakes, the autonomous car's indicators while it crosses lanes, and both cars flashing
//! for as long as they touch (a collision costs the participant 100 points: they must see it).

use crate::render::view::CarLights;
use crate::world::{CarState, Control, Scene, State};

/// Commanded deceleration (m/s^2) from which a car shows brake lights: pedal braking, not the
/// rolling resistance of a car coasting.
const BRAKING: f64 = -0.5;
/// Heading against the nearest lane (rad) from which the autonomous car indicates.
const CROSSING: f64 = 0.035;
/// Indicators blink at 1.5 Hz, the collision flash at 4 Hz.
const INDICATOR_HZ: f64 = 1.5;
const FLASH_HZ: f64 = 4.0;

/// The lights of (human, robot) at clock `now` (seconds), from the state on screen and the
/// controls of the last tick.
pub fn scene_lights(
    scene: &Scene,
    state: &State,
    human: Control,
    robot: Control,
    now: f64,
) -> (CarLights, CarLights) {
    let flash = state.in_contact && (now * FLASH_HZ).fract() < 0.5;
    let blink = (now * INDICATOR_HZ).fract() < 0.5;
    let side = crossing(scene, &state.robot);
    let h = CarLights {
        brake: human.accel < BRAKING,
        flash,
        ..Default::default()
    };
    let r = CarLights {
        brake: robot.accel < BRAKING,
        left: blink && side > 0,
        right: blink && side < 0,
        flash,
    };
    (h, r)
}

/// Which way the car is crossing lanes: +1 left, -1 right, 0 along its nearest lane.
fn crossing(scene: &Scene, car: &CarState) -> i8 {
    let nearest = scene
        .lanes
        .iter()
        .map(|l| {
            let (s, off) = l.centre.project(car.pos);
            (off.abs(), s, &l.centre)
        })
        .min_by(|a, b| a.0.total_cmp(&b.0));
    let Some((_, s, route)) = nearest else {
        return 0;
    };
    let (_, tangent) = route.at(s);
    let angle = tangent.angle_to(glam::DVec2::from_angle(car.heading));
    if angle > CROSSING {
        1
    } else if angle < -CROSSING {
        -1
    } else {
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{SceneKind, World};

    #[test]
    fn brake_lights_indicators_and_the_collision_flash() {
        let world = World::from_kind(SceneKind::Highway, 0.05);
        let mut s = world.start::<rand::rngs::ThreadRng>(None);
        let brake = Control::new(0.0, -3.0);
        let (h, r) = scene_lights(&world.scene, &s, brake, Control::ZERO, 0.1);
        assert!(h.brake && !r.brake && !h.flash);
        assert_eq!((r.left, r.right), (false, false), "along its lane");
        // Heading 0.1 rad to the left of north: indicating left (in the blink's on phase).
        s.robot.heading += 0.1;
        let (_, r) = scene_lights(&world.scene, &s, Control::ZERO, Control::ZERO, 0.1);
        assert!(r.left && !r.right);
        let (_, off) = scene_lights(&world.scene, &s, Control::ZERO, Control::ZERO, 0.5);
        assert!(!off.left, "the blink's off phase");
        s.in_contact = true;
        let (h, r) = scene_lights(&world.scene, &s, Control::ZERO, Control::ZERO, 0.1);
        assert!(h.flash && r.flash);
    }
}

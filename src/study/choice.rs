//! The participant's car in a watch-and-choose trial (the paper's online arm, section 4.2): a
//! script, so that the choice is the only thing the participant decides. Until the freeze the
//! car drives its route at its starting speed. After the choice, a pass drives to the car's top
//! speed, on the highway in the lane beside the autonomous car when it is in the participant's
//! lane (an overtaking); a yield slows down until the autonomous car has got in front on the
//! participant's route (the trial's `robot_first`), then drives on at the starting speed. Both
//! keep a gap behind the autonomous car when it is ahead in the lane the car drives, and brake
//! when it is about to cut across in front, as a driver would. The
//! session drives the car with it, and replay checks every logged control of such a trial
//! against it, bit for bit.

use super::protocol::{ChoiceOption, Manoeuvre};
use crate::influence::human::lateral_offset;
use crate::world::scenes::LANE_WIDTH;
use crate::world::track::{Target, track};
use crate::world::{Control, SceneKind, State, World};

/// The gap (m, bumper to bumper) the script keeps behind the autonomous car ahead in its lane,
/// and how fast (1/s) it closes a difference from it.
pub const FOLLOW_GAP: f64 = 10.0;
pub const FOLLOW_GAIN: f64 = 0.5;

/// The script brakes as a driver would when, at both cars' present velocities, the autonomous
/// car in front of it would come within [`CONFLICT_DISTANCE`] (m, centre to centre: a car
/// length and a little room) in the next [`CONFLICT_HORIZON`] seconds: a pass that the robot
/// does not give way to ends behind it, not in it.
pub const CONFLICT_HORIZON: f64 = 1.5;
pub const CONFLICT_DISTANCE: f64 = 5.5;

/// A yield without a `speed` slows to this share of the starting speed: slow enough that the
/// autonomous car, which starts beside or across from the participant's at a similar speed,
/// gets in front (highway 25 -> 10 m/s, intersection 10 -> 4, roundabout 9 -> 3.6).
pub const YIELD_SHARE: f64 = 0.4;

/// The option (0-based) a simulated participant picks: the first whose manoeuvre is a pass when
/// its rule goes first ([`crate::humans::HumanDriver::goes_first`]), else the first yield; the
/// first option when there is none of that kind.
pub fn pick(options: &[ChoiceOption], goes_first: bool) -> usize {
    let want = match goes_first {
        true => Manoeuvre::Pass,
        false => Manoeuvre::Yield,
    };
    options
        .iter()
        .position(|o| o.manoeuvre == want)
        .unwrap_or(0)
}

/// The speed (m/s) an option drives to: its own `speed`, else a yield's [`YIELD_SHARE`] of the
/// starting speed, a pass's the car's top speed.
pub fn target_speed(option: &ChoiceOption, start_speed: f64, top_speed: f64) -> f64 {
    option.speed.unwrap_or(match option.manoeuvre {
        Manoeuvre::Yield => YIELD_SHARE * start_speed,
        Manoeuvre::Pass => top_speed,
    })
}

/// The participant's control for the tick from `state` (see the module documentation);
/// `chosen` is `None` before the choice, `robot_first` whether the autonomous car has got in
/// front so far in this trial.
pub fn control(
    world: &World,
    state: &State,
    start_speed: f64,
    chosen: Option<&ChoiceOption>,
    robot_first: bool,
) -> Control {
    let car = &world.scene.human_car;
    let pass = chosen.is_some_and(|o| o.manoeuvre == Manoeuvre::Pass);
    let wanted = match chosen {
        None => start_speed,
        Some(o) if o.manoeuvre == Manoeuvre::Yield && robot_first => start_speed,
        Some(o) => target_speed(o, start_speed, car.max_speed),
    };
    let offset = if pass {
        passing_lane(world, state)
    } else {
        0.0
    };
    let speed = match conflict_ahead(state) {
        true => 0.0,
        false => wanted.min(following_speed(world, state, offset)),
    };
    let target = Target { offset, speed };
    track(car, &state.human, &world.scene.human_route, target)
}

/// Whether the autonomous car, ahead of the participant's (in the half-plane its heading
/// points into), would come within [`CONFLICT_DISTANCE`] of it within [`CONFLICT_HORIZON`] at
/// both cars' present velocities.
fn conflict_ahead(state: &State) -> bool {
    let (h, r) = (&state.human, &state.robot);
    let dp = r.pos - h.pos;
    if dp.dot(glam::DVec2::from_angle(h.heading)) <= 0.0 {
        return false;
    }
    let dv = r.velocity() - h.velocity();
    let t = match dv.length_squared() {
        v2 if v2 > 1e-12 => (-dp.dot(dv) / v2).clamp(0.0, CONFLICT_HORIZON),
        _ => 0.0,
    };
    (dp + dv * t).length() < CONFLICT_DISTANCE
}

/// The lane (offset from the participant's route, m) a pass drives in: on the highway, the lane
/// to the left while the autonomous car is in the participant's own lane; else its own.
fn passing_lane(world: &World, state: &State) -> f64 {
    let robot = lateral_offset(&world.scene.human_route, state.robot.pos);
    let in_own_lane = robot.abs() < LANE_WIDTH / 2.0;
    match world.scene.kind {
        SceneKind::Highway if in_own_lane => LANE_WIDTH,
        _ => 0.0,
    }
}

/// The speed that keeps [`FOLLOW_GAP`] behind the autonomous car while it is ahead in the lane
/// the car is in or the one at `offset` from the participant's route it drives to (infinite
/// otherwise).
fn following_speed(world: &World, state: &State, offset: f64) -> f64 {
    let route = &world.scene.human_route;
    let (s_human, _) = route.project(state.human.pos);
    let (s_robot, _) = route.project(state.robot.pos);
    let robot = lateral_offset(route, state.robot.pos);
    let human = lateral_offset(route, state.human.pos);
    let near = (LANE_WIDTH + world.scene.robot_car.width) / 2.0;
    let in_the_way = (robot - offset).abs() <= near || (robot - human).abs() <= near;
    if !in_the_way || s_robot <= s_human {
        return f64::INFINITY;
    }
    let gap = s_robot - s_human - world.scene.robot_car.length;
    (state.robot.speed + FOLLOW_GAIN * (gap - FOLLOW_GAP)).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::SceneKind;

    fn option(manoeuvre: Manoeuvre, speed: Option<f64>) -> ChoiceOption {
        ChoiceOption {
            id: "x".into(),
            label: "x".into(),
            manoeuvre,
            speed,
        }
    }

    #[test]
    fn a_yield_slows_and_a_pass_speeds_up_from_the_same_state() {
        let world = World::from_kind(SceneKind::Highway, 0.05);
        let s = world.start(None::<&mut rand_chacha::ChaCha8Rng>);
        let v0 = s.human.speed;
        let watch = control(&world, &s, v0, None, false);
        let y = control(&world, &s, v0, Some(&option(Manoeuvre::Yield, None)), false);
        let p = control(&world, &s, v0, Some(&option(Manoeuvre::Pass, None)), false);
        // Once the autonomous car is in front, a yield drives on as before the choice.
        let after = control(&world, &s, v0, Some(&option(Manoeuvre::Yield, None)), true);
        assert_eq!(after, watch);
        assert!(
            y.accel < watch.accel && watch.accel < p.accel,
            "{y:?} {watch:?} {p:?}"
        );
        // An option's own speed wins over the default.
        assert_eq!(
            target_speed(&option(Manoeuvre::Pass, Some(12.0)), v0, 35.0),
            12.0
        );
        assert_eq!(
            target_speed(&option(Manoeuvre::Yield, None), 10.0, 35.0),
            4.0
        );
    }
}

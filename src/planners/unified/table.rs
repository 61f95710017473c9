//! The outcome table of the interaction-level MOMDP: each style played against each role, from
//! the interaction's start state, with the real physics and the human model.
//!
//! For a style the robot takes the best of its candidate manoeuvres that fits the style (as
//! evaluated under its current belief by the nested look-ahead), and carries it out for the
//! whole interaction against each role z while the human of role z re-decides every `human_period` seconds with the
//! human model (its most probable manoeuvre, seeing the robot's last control). The events (robot
//! first, collision) and the robot's reward of that simulated interaction fill the cell.

use super::momdp::{Cell, OutcomeTable, Style};
use crate::influence::history::EventRecorder;
use crate::influence::human::{
    Intent, RobotExpectation, Z, lane_offsets, lateral_offset, sample_from,
};
use crate::planners::stackelberg::{RoleEvaluation, Stackelberg, argmax};
use crate::solver::pomdp::SimRng;
use crate::world::{Control, Scene, SceneKind, State, World};

/// Whether a robot manoeuvre carries out `style`: merging in front means steering into the
/// human's lane on the highway and not braking elsewhere (to cross or enter the ring first);
/// holding back means keeping to the robot's own lane on the highway and braking elsewhere.
pub fn fits(kind: SceneKind, intent: &Intent, style: Style) -> bool {
    // Merge-then-yield starts as a merge: it picks among the same manoeuvres.
    let merge = matches!(style, Style::Merge | Style::MergeThenYield);
    match (kind == SceneKind::Highway, merge) {
        (true, true) => intent.offset < 0.0 || intent.block,
        (true, false) => intent.offset >= 0.0 && !intent.block,
        (false, true) => intent.accel >= 0.0 && intent.accel_after >= 0.0,
        (false, false) => intent.accel < 0.0,
    }
}

/// Braking of a yielding robot (m/s^2). It must lose the lead in the last `yield_seconds` even
/// against a human who starts fast. With -2 the robot often stayed ahead, so its yields counted
/// as merges to a human who reads the end of the interaction. Measured on simulation 1 (seed 1,
/// 10 humans x 25 interactions): humans who turned leader were 3 at -2, 2 at -3, 1 at -4 and
/// 8 at -6 (why -6 does worse was not examined).
pub const YIELD_BRAKE: f64 = -4.0;

/// How a robot lets the human by: pull into the nearest lane the human is not in and brake (on
/// the highway); elsewhere, brake in its lane.
pub fn yield_intent(scene: &Scene, state: &State) -> Intent {
    let brake = YIELD_BRAKE;
    if scene.kind != SceneKind::Highway {
        return Intent::constant(0.0, brake);
    }
    let route = &scene.robot_route;
    let human = lateral_offset(route, state.human.pos);
    let robot = lateral_offset(route, state.robot.pos);
    let lane = crate::world::scenes::LANE_WIDTH;
    let free = lane_offsets(scene.kind, true)
        .into_iter()
        .filter(|o| (o - human).abs() >= 0.75 * lane)
        .min_by(|a, b| (a - robot).abs().total_cmp(&(b - robot).abs()));
    Intent::constant(free.unwrap_or(0.0), brake)
}

/// The best candidate of `eval` for `style` under the belief `pz` over z: the highest expected
/// R_R among the candidates whose manoeuvre fits the style ([`fits`]: on the highway a lane
/// change into the human's lane or a block for merging; elsewhere not braking), all candidates
/// when none fits. There is no further ordering: which fitting candidate gets in front of a
/// follower is left to the expected reward.
pub fn best_for_style(kind: SceneKind, eval: &RoleEvaluation, style: Style, pz: [f64; 2]) -> usize {
    let fitting: Vec<usize> = (0..eval.robot.len())
        .filter(|&i| fits(kind, &eval.robot[i], style))
        .collect();
    let pool: Vec<usize> = if fitting.is_empty() {
        (0..eval.robot.len()).collect()
    } else {
        fitting
    };
    pool[argmax(pool.iter().map(|&i| eval.expected(i, pz)))]
}

/// Plays one interaction: the robot carries out `intent` (and, given `yield_at`, switches to
/// [`yield_intent`] that many seconds in), the human plays role `z`: at each re-decision its
/// most probable manoeuvre, or, given `draw`, one drawn from pi_H (eq. I2).
#[allow(clippy::too_many_arguments)]
pub fn simulate_interaction(
    stack: &mut Stackelberg,
    world: &World,
    s0: &State,
    mut intent: Intent,
    z: Z,
    seconds: f64,
    human_period: f64,
    yield_at: Option<f64>,
    mut draw: Option<&mut SimRng>,
) -> Cell {
    let model = stack.config.human.clone();
    let shaping = stack.config.shaping;
    let la = crate::influence::human::Lookahead::new(world, stack.config.step);
    let w: &World = &la.world;
    let scene = &w.scene;
    let steps = la.steps(seconds);
    let every = la.steps(human_period).max(1);
    let mut rec = EventRecorder::new(w, 0);
    let mut s = *s0;
    let mut human = Intent::constant(0.0, 0.0);
    let mut ur = Control::ZERO;
    let mut reward = 0.0;
    let mut t0 = 0.0;
    let mut yielded = false;
    for k in 0..steps {
        let t = k as f64 * w.dt;
        if !yielded && yield_at.is_some_and(|y| t >= y) {
            intent = yield_intent(scene, &s);
            (t0, yielded) = (t, true);
        }
        if k % every == 0 {
            let d = model.action_distribution_in(&la, &s, z, &RobotExpectation::Repeat(ur));
            human = match draw.as_deref_mut() {
                Some(rng) => sample_from(&d, rng).intent,
                None => d.best().intent,
            };
        }
        let uh = human.control(
            &scene.human_car,
            &s.human,
            &scene.human_route,
            t - (k - k % every) as f64 * w.dt,
            Some(&s.robot),
        );
        ur = intent.control(
            &scene.robot_car,
            &s.robot,
            &scene.robot_route,
            t - t0,
            Some(&s.human),
        );
        let (n, tick) = w.step_clamped(&s, uh, ur);
        rec.record(w, &n, &tick);
        reward += tick.robot_reward
            + shaping.robot_progress * 0.5 * (s.robot.speed + n.robot.speed) * w.dt
            + shaping.robot_off_road * w.dt * (!tick.robot_on_road as u8 as f64);
        s = n;
    }
    let e = rec.events();
    Cell {
        reward,
        robot_first: e.robot_first,
        collision: e.collision,
        lane_progress: e.lane_progress,
        robot_ahead_at_end: e.robot_ahead_at_end,
    }
}

/// The whole table from the start state `s0`. A style is a commitment: the robot picks the
/// style's best manoeuvre under its current belief `pz` over z, and that same manoeuvre is played
/// against each role, so a merge against a human who turns out to be a leader shows what it costs
/// (typically a collision). With `samples` > 0 the cells are also played that many times with
/// the human's manoeuvres drawn from pi_H by `rng` ([`OutcomeTable::samples`]).
#[allow(clippy::too_many_arguments)]
pub fn outcome_table(
    stack: &mut Stackelberg,
    world: &World,
    s0: &State,
    robot_last: Control,
    pz: [f64; 2],
    timing: [f64; 3],
    samples: usize,
    rng: &mut SimRng,
) -> OutcomeTable {
    let [seconds, human_period, yield_seconds] = timing;
    let eval = stack.evaluate(world, s0, robot_last);
    let plays: Vec<(Style, Intent, Option<f64>)> = Style::ALL
        .iter()
        .map(|&style| {
            let i = best_for_style(world.scene.kind, &eval, style, pz);
            let yield_at = (style == Style::MergeThenYield).then_some(seconds - yield_seconds);
            (style, eval.robot[i], yield_at)
        })
        .collect();
    let mut play = |mut draw: Option<&mut SimRng>| {
        let mut cells = [[Cell::default(); 2]; 3];
        for &(style, intent, yield_at) in &plays {
            for z in Z::ALL {
                cells[style.index()][z.index()] = simulate_interaction(
                    stack,
                    world,
                    s0,
                    intent,
                    z,
                    seconds,
                    human_period,
                    yield_at,
                    draw.as_deref_mut(),
                );
            }
        }
        cells
    };
    OutcomeTable {
        cells: play(None),
        samples: (0..samples).map(|_| play(Some(rng))).collect(),
    }
}

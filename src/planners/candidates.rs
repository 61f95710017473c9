//! The robot's candidate plans: a grid of manoeuvres (each lane the robot may take x each
//! acceleration) plus seeded random two-phase manoeuvres, plus the previous plan carried over.

use crate::influence::human::{Intent, lane_offsets};
use crate::world::track::hold_speed_accel;
use crate::world::{Control, SceneKind, State, World, vehicle};
use rand::Rng;

/// How many robot candidates to consider, and which.
#[derive(Clone, Debug, PartialEq)]
pub struct CandidateConfig {
    /// Grid accelerations (m/s^2 on top of holding speed).
    pub accels: Vec<f64>,
    /// Random two-phase manoeuvres added to the grid.
    pub samples: usize,
    /// Range of the random accelerations.
    pub accel_range: (f64, f64),
}

impl Default for CandidateConfig {
    fn default() -> Self {
        CandidateConfig {
            accels: vec![-6.0, -3.0, 0.0, 2.0, 4.0],
            samples: 8,
            accel_range: (-6.0, 4.0),
        }
    }
}

/// The hardest braking (m/s^2 on top of holding speed) a blocking manoeuvre uses.
pub const MAX_BLOCK_BRAKE: f64 = -3.0;

/// The candidates for one planning call. `horizon` (s) bounds the random switch times.
pub fn robot_candidates<R: Rng>(
    kind: SceneKind,
    cfg: &CandidateConfig,
    horizon: f64,
    previous: Option<Intent>,
    rng: &mut R,
) -> Vec<Intent> {
    let offsets = lane_offsets(kind, true);
    let mut out = Vec::with_capacity(offsets.len() * cfg.accels.len() + cfg.samples + 1);
    for &o in &offsets {
        for &a in &cfg.accels {
            out.push(Intent::constant(o, a));
        }
    }
    if kind == SceneKind::Highway {
        // Merge in front of the human and stay there (the only way to slow a driver who can
        // change lanes): one blocking manoeuvre per grid acceleration, without hard braking in
        // front of the human (no brake-checking).
        for &a in cfg.accels.iter().filter(|&&a| a >= MAX_BLOCK_BRAKE) {
            out.push(Intent::blocking(a));
        }
    }
    let (lo, hi) = cfg.accel_range;
    for _ in 0..cfg.samples {
        let offset = offsets[rng.random_range(0..offsets.len())];
        out.push(Intent {
            offset,
            accel: rng.random_range(lo..=hi),
            switch_at: rng.random_range(0.2 * horizon..=0.8 * horizon),
            accel_after: rng.random_range(lo..=hi),
            block: false,
        });
    }
    if let Some(p) = previous {
        out.push(p);
    }
    out
}

/// The per-tick controls of the robot carrying out `intent` for `ticks` physics ticks. A
/// blocking intent mirrors the human as predicted coasting at its current speed (the plan is
/// replaced long before that prediction goes stale).
pub fn intent_controls(world: &World, state: &State, intent: Intent, ticks: usize) -> Vec<Control> {
    let scene = &world.scene;
    let mut car = state.robot;
    let mut human = state.human;
    let coast = Control {
        steer: 0.0,
        accel: hold_speed_accel(&scene.human_car, human.speed),
    };
    (0..ticks)
        .map(|k| {
            let u = intent.control(
                &scene.robot_car,
                &car,
                &scene.robot_route,
                k as f64 * world.dt,
                Some(&human),
            );
            car = vehicle::integrate(&scene.robot_car, &car, u, world.dt);
            human = vehicle::integrate(&scene.human_car, &human, coast, world.dt);
            u
        })
        .collect()
}

//! `replay --watch`: a logged trial played back in the window. The activity moves the
//! [`Playback`] cursor with real time and the operator's keys, draws both cars where the log has
//! them (interpolated between ticks while running), and hands the screen to [`crate::ui::watch`].

use super::activity::{Activity, Frame, SceneFrame, UiKey};
use super::interpolate::lerp_car;
use crate::replay::belief::split_phi;
use crate::replay::playback::Playback;
use crate::ui::watch::{BELIEF_WIDTH, BeliefView, WatchView, draw_watch, keys, speed_text};

pub struct Watch {
    pub playback: Playback,
    quit: bool,
}

impl Watch {
    pub fn new(playback: Playback) -> Self {
        Watch {
            playback,
            quit: false,
        }
    }

    /// What the screen shows now.
    pub fn view(&self) -> WatchView {
        let p = &self.playback;
        let rec = &p.recording;
        let row = &rec.row;
        let (frame, _) = p.frames();
        let state = if p.at_end() && p.is_paused() {
            "end"
        } else if p.is_paused() {
            "paused"
        } else {
            "playing"
        };
        WatchView {
            title: format!(
                "{}  block {} ({}, {})  attempt {}, {}",
                rec.participant,
                row.block,
                row.planner,
                rec.world.scene.kind.name(),
                row.attempt,
                format!("{:?}", row.status).to_lowercase(),
            ),
            hud: format!(
                "Trial {}  tick {:>4}/{}  t {:6.2} s  lane progress {:6.1} m  collisions {}  {} {}x",
                row.trial_overall,
                p.tick(),
                p.last_tick(),
                frame.t,
                frame.lane_progress,
                frame.collisions,
                state,
                speed_text(p.speed())
            ),
            tick: p.tick(),
            last: p.last_tick(),
            paused: p.is_paused(),
            speed: p.speed(),
            contact: frame.contact,
            belief: rec.belief.as_ref().zip(p.belief()).map(|(track, b)| {
                let (phi, other) = split_phi(b);
                let own = |v: Vec<(&str, f64)>| {
                    v.into_iter()
                        .map(|(n, p)| (n.to_string(), p))
                        .collect::<Vec<_>>()
                };
                BeliefView {
                    planner: track.planner.clone(),
                    note: if track.carried {
                        format!(
                            "Rebuilt from the log: the planner re-run over the {} earlier \
                             completed trial(s) of this block, then this trial's ticks.",
                            track.earlier_trials
                        )
                    } else {
                        "Rebuilt from the log: this planner starts every trial afresh.".into()
                    },
                    phi: own(phi),
                    other: own(other),
                }
            }),
        }
    }
}

impl Activity for Watch {
    fn update(&mut self, f: &mut Frame<'_>) {
        if f.pressed.contains(&UiKey::Escape) {
            self.quit = true;
        }
        self.playback.advance(f.dt);
    }

    fn ui(&mut self, ctx: &egui::Context) {
        for c in keys(ctx) {
            self.playback.apply(c);
        }
        for c in draw_watch(ctx, &self.view()) {
            self.playback.apply(c);
        }
    }

    fn scene(&self) -> Option<SceneFrame<'_>> {
        let p = &self.playback;
        let (a, b) = p.frames();
        let t = p.alpha();
        let rec = &p.recording;
        Some(SceneFrame {
            scene: &rec.world.scene,
            lights: Default::default(),
            human: lerp_car(&a.state.human, &b.state.human, t),
            robot: rec
                .robot_present
                .then(|| lerp_car(&a.state.robot, &b.state.robot, t)),
        })
    }

    fn done(&self) -> bool {
        self.quit
    }

    fn scene_inset(&self) -> f32 {
        if self.playback.recording.belief.is_some() {
            BELIEF_WIDTH + 24.0
        } else {
            0.0
        }
    }

    fn label(&self) -> String {
        let row = &self.playback.recording.row;
        format!("trial {} tick {}", row.trial_overall, self.playback.tick())
    }
}

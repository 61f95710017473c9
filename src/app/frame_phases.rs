//! Where a frame's time goes, for `--fps`: the wall time of each phase of drawing one frame,
//! averaged over the frames. With a software renderer (lavapipe) the GPU's work is done on the
//! CPU inside `submit` and `present`, so this is the whole cost; on a real GPU those two are
//! only the hand-over, and the rendering itself overlaps the next frame.

use serde::Serialize;
use std::time::Instant;

/// The phases of [`super::window`]'s `frame`, in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// The activity's update: input, the session, physics ticks.
    Update,
    /// Waiting for the surface's next texture (vsync and the swap chain).
    Acquire,
    /// egui: laying out this frame's UI.
    Ui,
    /// egui: shapes to triangles.
    Tessellate,
    /// The scene: instance data and its render pass recorded.
    Scene,
    /// egui's textures, buffers and render pass recorded.
    Egui,
    /// The command buffers submitted (a software renderer draws here).
    Submit,
    /// The frame presented (a software renderer copies it to the window here).
    Present,
    /// The operator's window, when it was drawn.
    Operator,
}

const COUNT: usize = 9;

/// Sums of each phase's seconds over the frames recorded.
#[derive(Clone, Debug, Default)]
pub struct FramePhases {
    sums: [f64; COUNT],
    frames: u64,
}

/// Mean milliseconds per frame of each phase.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct PhaseSummary {
    pub update_ms: f64,
    pub acquire_ms: f64,
    pub ui_ms: f64,
    pub tessellate_ms: f64,
    pub scene_ms: f64,
    pub egui_ms: f64,
    pub submit_ms: f64,
    pub present_ms: f64,
    pub operator_ms: f64,
}

impl FramePhases {
    /// Adds the time since `*since` to `phase` and restarts the lap.
    pub fn lap(&mut self, phase: Phase, since: &mut Instant) {
        let now = Instant::now();
        self.sums[phase as usize] += (now - *since).as_secs_f64();
        *since = now;
    }

    /// One more frame was drawn (the means divide by these).
    pub fn frame(&mut self) {
        self.frames += 1;
    }

    pub fn summary(&self) -> PhaseSummary {
        let n = self.frames.max(1) as f64;
        let ms = |p: Phase| self.sums[p as usize] * 1000.0 / n;
        PhaseSummary {
            update_ms: ms(Phase::Update),
            acquire_ms: ms(Phase::Acquire),
            ui_ms: ms(Phase::Ui),
            tessellate_ms: ms(Phase::Tessellate),
            scene_ms: ms(Phase::Scene),
            egui_ms: ms(Phase::Egui),
            submit_ms: ms(Phase::Submit),
            present_ms: ms(Phase::Present),
            operator_ms: ms(Phase::Operator),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn phases_are_averaged_over_the_frames() {
        let mut p = FramePhases::default();
        for _ in 0..2 {
            let mut t = Instant::now() - Duration::from_millis(10);
            p.lap(Phase::Scene, &mut t);
            p.frame();
        }
        let s = p.summary();
        assert!(s.scene_ms >= 10.0 && s.scene_ms < 1000.0, "{s:?}");
        assert_eq!(s.submit_ms, 0.0);
        assert_eq!(FramePhases::default().summary(), PhaseSummary::default());
    }
}

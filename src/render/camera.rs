//! The 2-D camera: which world rectangle the viewport shows (CameraHint::Whole fits the scene,
//! FollowHuman follows the human along the road). The world is f64; the GPU gets f32 offsets
//! relative to the camera so that precision does not depend on how far along the highway we are.

use crate::world::scene::{CameraHint, Scene};
use glam::{DVec2, Vec2};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// World point at the centre of the viewport.
    pub centre: DVec2,
    /// Pixels per metre.
    pub zoom: f64,
    /// Viewport size in pixels.
    pub viewport: (u32, u32),
}

impl Camera {
    /// The camera for `scene` with the human's car at `human`.
    pub fn for_scene(scene: &Scene, human: DVec2, viewport: (u32, u32)) -> Camera {
        let (w, h) = (viewport.0.max(1) as f64, viewport.1.max(1) as f64);
        let (min, max) = scene.bounds;
        match scene.camera {
            CameraHint::Whole => {
                let size = max - min;
                let zoom = (w / size.x).min(h / size.y);
                Camera {
                    centre: (min + max) * 0.5,
                    zoom,
                    viewport,
                }
            }
            CameraHint::FollowHuman { span, ahead } => {
                // The road runs along the human's route; show `span` metres of it on the screen's
                // height with `ahead` metres in front of the car, centred across the road.
                let (start, dir) = scene.human_route.at(0.0);
                let across = DVec2::new(dir.y, -dir.x);
                let road_centre = (min + max) * 0.5;
                let along = (human - start).dot(dir) + ahead - span / 2.0;
                let lateral = (road_centre - start).dot(across);
                Camera {
                    centre: start + dir * along + across * lateral,
                    zoom: h / span,
                    viewport,
                }
            }
        }
    }

    /// Clip-space units per metre (x, y).
    pub fn scale(&self) -> Vec2 {
        let (w, h) = (self.viewport.0.max(1) as f64, self.viewport.1.max(1) as f64);
        Vec2::new((2.0 * self.zoom / w) as f32, (2.0 * self.zoom / h) as f32)
    }

    /// A world point relative to the camera, in f32 metres.
    pub fn relative(&self, p: DVec2) -> Vec2 {
        (p - self.centre).as_vec2()
    }

    /// Pixel (x right, y down, origin top-left) of a world point.
    pub fn to_pixel(&self, p: DVec2) -> (f64, f64) {
        let d = (p - self.centre) * self.zoom;
        (
            self.viewport.0 as f64 / 2.0 + d.x,
            self.viewport.1 as f64 / 2.0 - d.y,
        )
    }

    /// The world rectangle visible, [min, max].
    pub fn visible(&self) -> (DVec2, DVec2) {
        let half = DVec2::new(self.viewport.0 as f64, self.viewport.1 as f64) / (2.0 * self.zoom);
        (self.centre - half, self.centre + half)
    }
}

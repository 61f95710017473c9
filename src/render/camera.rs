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

    /// As [`Camera::for_scene`], with the scene fitted into the viewport minus `right` pixels at
    /// its right edge, where a side panel is drawn over it (`replay --watch`'s belief panel).
    pub fn for_scene_inset(
        scene: &Scene,
        human: DVec2,
        viewport: (u32, u32),
        right: u32,
    ) -> Camera {
        let right = right.min(viewport.0.saturating_sub(1));
        let mut c = Camera::for_scene(scene, human, (viewport.0 - right, viewport.1));
        // The left part's centre is `right / 2` pixels left of the whole viewport's centre.
        c.centre.x += right as f64 / (2.0 * c.zoom);
        c.viewport = viewport;
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::SceneKind;

    #[test]
    fn an_inset_fits_the_scene_into_the_left_part() {
        let scene = SceneKind::Intersection.build();
        let (min, max) = scene.bounds;
        let whole = Camera::for_scene(&scene, DVec2::ZERO, (1280, 720));
        let inset = Camera::for_scene_inset(&scene, DVec2::ZERO, (1280, 720), 400);
        assert_eq!(inset.viewport, (1280, 720));
        let (l, _) = inset.to_pixel(DVec2::new(min.x, min.y));
        let (r, _) = inset.to_pixel(DVec2::new(max.x, max.y));
        assert!(l >= -1e-6 && r <= 880.0 + 1e-6, "scene spans {l}..{r} px");
        let (cx, cy) = inset.to_pixel((min + max) * 0.5);
        assert!((cx - 440.0).abs() < 1e-6 && (cy - 360.0).abs() < 1e-6);
        assert!(inset.zoom <= whole.zoom);
        let same = Camera::for_scene_inset(&scene, DVec2::ZERO, (1280, 720), 0);
        assert_eq!(same, whole);
    }
}

//! The 2-D camera: which world rectangle the viewport shows (CameraHint::Whole fits the scene,
//! FollowHuman follows the human along the road, FollowOnMap follows it within the map). The world
//! is f64; the GPU gets f32 offsets relative to the camera so that precision does not depend on
//! how far along the highway we are.

use crate::world::CarState;
use crate::world::scene::{CameraHint, Scene};
use glam::{DVec2, Vec2};

/// Metres the following camera keeps between the human's car and the view's edge.
const FOLLOW_MARGIN: f64 = 8.0;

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
    /// The camera for `scene` with the human's car at `human` and the autonomous car, when there
    /// is one, at `robot`.
    pub fn for_scene(
        scene: &Scene,
        human: &CarState,
        robot: Option<&CarState>,
        viewport: (u32, u32),
    ) -> Camera {
        let (w, h) = (viewport.0.max(1) as f64, viewport.1.max(1) as f64);
        let (min, max) = scene.bounds;
        match scene.camera {
            CameraHint::Whole => Camera::whole(scene, viewport),
            CameraHint::FollowHuman { span, ahead } => {
                // The road runs along the human's route; show `span` metres of it on the screen's
                // height with `ahead` metres in front of the car, centred across the road.
                let (start, dir) = scene.human_route.at(0.0);
                let across = DVec2::new(dir.y, -dir.x);
                let road_centre = (min + max) * 0.5;
                let along = (human.pos - start).dot(dir) + ahead - span / 2.0;
                let lateral = (road_centre - start).dot(across);
                Camera {
                    centre: start + dir * along + across * lateral,
                    zoom: h / span,
                    viewport,
                }
            }
            CameraHint::FollowOnMap { span, ahead } => {
                let zoom = h / span;
                let half = DVec2::new(w, h) / (2.0 * zoom);
                let mut want = human.pos + DVec2::from_angle(human.heading) * ahead;
                if let Some(r) = robot {
                    // Between the two cars, so that the participant sees the other car coming,
                    // but never so far that the human's car nears the view's edge.
                    let keep = (half - DVec2::splat(FOLLOW_MARGIN)).max(DVec2::ZERO);
                    want = ((want + r.pos) * 0.5).clamp(human.pos - keep, human.pos + keep);
                }
                // Per axis: keep the view on the map; a map narrower than the view is centred.
                let fit = |c: f64, lo: f64, hi: f64, half: f64| {
                    if hi - lo <= 2.0 * half {
                        (lo + hi) / 2.0
                    } else {
                        c.clamp(lo + half, hi - half)
                    }
                };
                Camera {
                    centre: DVec2::new(
                        fit(want.x, min.x, max.x, half.x),
                        fit(want.y, min.y, max.y, half.y),
                    ),
                    zoom,
                    viewport,
                }
            }
        }
    }

    /// The whole scene fitted into the viewport.
    pub fn whole(scene: &Scene, viewport: (u32, u32)) -> Camera {
        let (w, h) = (viewport.0.max(1) as f64, viewport.1.max(1) as f64);
        let (min, max) = scene.bounds;
        let size = max - min;
        Camera {
            centre: (min + max) * 0.5,
            zoom: (w / size.x).min(h / size.y),
            viewport,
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
        human: &CarState,
        robot: Option<&CarState>,
        viewport: (u32, u32),
        right: u32,
    ) -> Camera {
        let right = right.min(viewport.0.saturating_sub(1));
        let mut c = Camera::for_scene(scene, human, robot, (viewport.0 - right, viewport.1));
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
    fn an_inset_fits_the_view_into_the_left_part() {
        let scene = SceneKind::Intersection.build();
        let (human, robot) = scene.start_states::<rand::rngs::ThreadRng>(None);
        let full = Camera::for_scene(&scene, &human, Some(&robot), (880, 720));
        let inset = Camera::for_scene_inset(&scene, &human, Some(&robot), (1280, 720), 400);
        assert_eq!(inset.viewport, (1280, 720));
        assert_eq!(inset.zoom, full.zoom);
        let (x, y) = inset.to_pixel(full.centre);
        assert!(
            (x - 440.0).abs() < 1e-6 && (y - 360.0).abs() < 1e-6,
            "{x} {y}"
        );
        let same = Camera::for_scene_inset(&scene, &human, None, (1280, 720), 0);
        assert_eq!(same, Camera::for_scene(&scene, &human, None, (1280, 720)));
    }
}

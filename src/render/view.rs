//! What one frame shows, computed on the CPU from the (interpolated) world state: the camera and
//! one instance per car.

use super::camera::Camera;
use super::palette;
use crate::world::{CarState, Scene};
use bytemuck::{Pod, Zeroable};

/// One car for the instanced draw.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct CarInstance {
    /// Centre relative to the camera (m).
    pub centre: [f32; 2],
    /// (cos, sin) of the heading.
    pub dir: [f32; 2],
    /// Length and width (m).
    pub size: [f32; 2],
    pub color: [f32; 4],
    /// [`CarLights::bits`].
    pub lights: u32,
}

/// What a car signals: brake lights, indicators (already blinking: the caller knows the time),
/// and the flash of a collision in progress.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CarLights {
    pub brake: bool,
    pub left: bool,
    pub right: bool,
    pub flash: bool,
}

impl CarLights {
    /// The bits the shader reads (shaders/scene.wgsl, `vs_car`).
    pub fn bits(self) -> u32 {
        self.brake as u32
            | (self.left as u32) << 1
            | (self.right as u32) << 2
            | (self.flash as u32) << 3
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct FrameView {
    pub camera: Camera,
    pub cars: Vec<CarInstance>,
}

/// Which car is drawn how.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CarDraw<'a> {
    pub state: &'a CarState,
    pub length: f64,
    pub width: f64,
    pub color: palette::Rgba,
}

impl FrameView {
    /// Sets the cars' lights (the human's car is the last instance, the robot's the first).
    pub fn set_lights(&mut self, human: CarLights, robot: CarLights) {
        let n = self.cars.len();
        if let Some(h) = self.cars.last_mut() {
            h.lights = human.bits();
        }
        if n == 2 {
            self.cars[0].lights = robot.bits();
        }
    }

    /// The frame for the human's car and, when present, the autonomous car.
    pub fn new(
        scene: &Scene,
        human: &CarState,
        robot: Option<&CarState>,
        viewport: (u32, u32),
    ) -> FrameView {
        FrameView::with_camera(
            scene,
            human,
            robot,
            Camera::for_scene(scene, human, robot, viewport),
        )
    }

    /// As [`FrameView::new`], with the scene fitted left of `right_inset` pixels (a side panel).
    pub fn inset(
        scene: &Scene,
        human: &CarState,
        robot: Option<&CarState>,
        viewport: (u32, u32),
        right_inset: u32,
    ) -> FrameView {
        let camera = Camera::for_scene_inset(scene, human, robot, viewport, right_inset);
        FrameView::with_camera(scene, human, robot, camera)
    }

    fn with_camera(
        scene: &Scene,
        human: &CarState,
        robot: Option<&CarState>,
        camera: Camera,
    ) -> FrameView {
        let mut cars = Vec::with_capacity(2);
        if let Some(r) = robot {
            cars.push(CarDraw {
                state: r,
                length: scene.robot_car.length,
                width: scene.robot_car.width,
                color: palette::ROBOT_CAR,
            });
        }
        cars.push(CarDraw {
            state: human,
            length: scene.human_car.length,
            width: scene.human_car.width,
            color: palette::HUMAN_CAR,
        });
        let cars = cars.iter().map(|c| instance(&camera, c)).collect();
        FrameView { camera, cars }
    }
}

pub fn instance(camera: &Camera, c: &CarDraw<'_>) -> CarInstance {
    let (s, co) = c.state.heading.sin_cos();
    CarInstance {
        centre: camera.relative(c.state.pos).to_array(),
        dir: [co as f32, s as f32],
        size: [c.length as f32, c.width as f32],
        color: c.color,
        lights: 0,
    }
}

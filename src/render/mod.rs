//! wgpu drawing of the scenes, and offscreen capture.
//!
//! [`mesh`] and [`view`] are CPU-only (tessellation, camera, instances); [`renderer`] owns the GPU
//! resources; [`cache`] keeps the static layer for software rasterisers; [`egui_paint`] draws
//! egui's meshes there with a cheaper shader; [`capture`] reads frames back (tests, screenshots).

pub mod cache;
pub mod camera;
pub mod capture;
pub mod egui_paint;
pub mod gpu;
pub mod mesh;
pub mod palette;
pub mod renderer;
pub mod view;

pub use camera::Camera;
pub use gpu::Gpu;
pub use renderer::SceneRenderer;
pub use view::FrameView;

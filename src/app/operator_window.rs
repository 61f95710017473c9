//! The operator's second window (`run --operator-window`), for the experimenter's monitor.
//!
//! It shares the participant window's GPU device and event loop but has its own surface and
//! egui context, and it never takes the keyboard: it opens inactive, its key events are dropped,
//! and when a click gives it the focus the participant's window asks for it back (the trial
//! pauses meanwhile, as for any focus loss). It presents without vsync and is drawn at most
//! [`OPERATOR_FPS`] times a second, inside the participant's frame loop: its cost is
//! `phases.operator` in `--fps`.

use super::activity::Activity;
use crate::render::capture::read_texture;
use crate::render::gpu::Gpu;
use crate::ui::operator::draw_operator;
use anyhow::Context;
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};
use winit::event::WindowEvent;
use winit::event_loop::ActiveEventLoop;
use winit::window::{Window, WindowId};

/// How often the operator's window is redrawn: enough for a live belief, cheap on a software
/// renderer.
pub const OPERATOR_FPS: f64 = 10.0;

/// The window's title (tests find it by this).
pub const TITLE: &str = "influence-sim - operator";

/// Where to open the operator's window: the top left of a monitor the participant's window is
/// not on, or right beside the participant's window when the monitor is wide enough.
fn place(
    event_loop: &ActiveEventLoop,
    beside: &Window,
    width: u32,
) -> Option<winit::dpi::PhysicalPosition<i32>> {
    // Without knowing the participant's monitor, any choice could be that one.
    let theirs = beside.current_monitor()?;
    if let Some(other) = event_loop.available_monitors().find(|m| *m != theirs) {
        return Some(other.position());
    }
    let (monitor, at) = (theirs, beside.outer_position().ok()?);
    let right = at.x + beside.outer_size().width as i32;
    let fits = right + width as i32 <= monitor.position().x + monitor.size().width as i32;
    fits.then(|| winit::dpi::PhysicalPosition::new(right, at.y))
}

pub struct OperatorWindow {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    can_copy: bool,
    ctx: egui::Context,
    state: egui_winit::State,
    renderer: egui_wgpu::Renderer,
    last_drawn: Option<Instant>,
}

impl OperatorWindow {
    /// Opens the window on another monitor than `beside`'s if there is one, else to its right if
    /// that fits on its monitor (else where the window manager puts it), without taking the focus.
    pub fn open(event_loop: &ActiveEventLoop, gpu: &Gpu, beside: &Window) -> anyhow::Result<Self> {
        let size = winit::dpi::PhysicalSize::new(640, 720);
        let mut attrs = Window::default_attributes()
            .with_title(TITLE)
            .with_inner_size(size)
            .with_active(false);
        if let Some(at) = place(event_loop, beside, size.width) {
            attrs = attrs.with_position(at);
        }
        let window = Arc::new(
            event_loop
                .create_window(attrs)
                .context("opening the operator's window")?,
        );
        let surface = gpu
            .instance
            .create_surface(window.clone())
            .context("creating the operator window's drawing surface")?;
        let (config, can_copy) =
            super::paint::surface_config(gpu, &surface, window.inner_size(), false)?;
        surface.configure(&gpu.device, &config);
        let ctx = egui::Context::default();
        crate::ui::fonts::install(&ctx);
        let state = egui_winit::State::new(
            ctx.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(gpu.device.limits().max_texture_dimension_2d as usize),
        );
        let renderer = egui_wgpu::Renderer::new(&gpu.device, config.format, Default::default());
        Ok(OperatorWindow {
            window,
            surface,
            config,
            can_copy,
            ctx,
            state,
            renderer,
            last_drawn: None,
        })
    }

    pub fn id(&self) -> WindowId {
        self.window.id()
    }

    /// Feeds one of this window's events to its egui (keys are not: the keyboard belongs to the
    /// participant).
    pub fn on_event(&mut self, gpu: &Gpu, event: &WindowEvent) {
        match event {
            WindowEvent::KeyboardInput { .. } => {}
            WindowEvent::Resized(s) if s.width > 0 && s.height > 0 => {
                self.config.width = s.width;
                self.config.height = s.height;
                self.surface.configure(&gpu.device, &self.config);
            }
            _ => {
                let _ = self.state.on_window_event(&self.window, event);
            }
        }
    }

    /// Whether a redraw is due ([`OPERATOR_FPS`]).
    pub fn due(&self, now: Instant) -> bool {
        self.last_drawn
            .is_none_or(|t| now - t >= Duration::from_secs_f64(1.0 / OPERATOR_FPS))
    }

    /// Draws the operator's view of `activity` and hands its button presses back to it; writes
    /// the frame to `screenshot` if given. Ok(false) when the surface gave no texture.
    pub fn draw(
        &mut self,
        gpu: &Gpu,
        activity: &mut dyn Activity,
        screenshot: Option<&Path>,
    ) -> anyhow::Result<bool> {
        self.last_drawn = Some(Instant::now());
        let Some(view) = activity.operator_view() else {
            return Ok(false);
        };
        let tex = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t)
            | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(&gpu.device, &self.config);
                return Ok(false);
            }
            _ => return Ok(false),
        };
        let raw = self.state.take_egui_input(&self.window);
        let mut ops = Vec::new();
        let out = self
            .ctx
            .run_pass(raw, |ctx| ops = draw_operator(ctx, &view));
        for op in ops {
            tracing::info!(?op, "operator window button");
            activity.operator(op);
        }
        self.state
            .handle_platform_output(&self.window, out.platform_output);
        let prims = self.ctx.tessellate(out.shapes, out.pixels_per_point);
        let size = (self.config.width, self.config.height);
        let view = tex.texture.create_view(&Default::default());
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [size.0, size.1],
            pixels_per_point: out.pixels_per_point,
        };
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        super::paint::clear(&mut enc, &view);
        let extra = super::paint::paint_egui(
            &mut self.renderer,
            gpu,
            &mut enc,
            &view,
            &prims,
            &screen,
            out.textures_delta,
        );
        gpu.queue.submit(extra.into_iter().chain([enc.finish()]));
        if let Some(path) = screenshot {
            if !self.can_copy {
                anyhow::bail!("the operator window's surface cannot be read back for a screenshot");
            }
            let img = read_texture(gpu, &tex.texture, size)?;
            img.save(path)
                .with_context(|| format!("writing the screenshot {}", path.display()))?;
        }
        gpu.queue.present(tex);
        Ok(true)
    }
}

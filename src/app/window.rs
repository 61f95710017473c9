//! The winit event loop: a window with a wgpu surface, the activity updated every frame (physics
//! inside it at fixed dt), the scene and the egui layer drawn at the display rate.
//! Resizing and minimising reconfigure or skip frames; losing focus pauses the activity.
//!
//! `--screenshot` waits for a complete frame: egui lays out a window it has not seen before in
//! an invisible sizing pass and fades windows in, so the first frames after start (or after a
//! screen change) can lack the UI. The picture is taken on a frame whose egui output asks for no
//! immediate repaint, right after another such frame has been presented ([`ShotGate`]).

use super::activity::{Activity, Frame, UiKey};
use super::frame_phases::{FramePhases, Phase};
use super::operator_window::OperatorWindow;
use super::paint::{clear, paint_egui_with, surface_config};
use crate::input::hub::InputHub;
use crate::render::capture::read_texture;
use crate::render::egui_paint::EguiPainter;
use crate::render::gpu::{Gpu, new_instance};
use crate::render::{FrameView, SceneRenderer};
use crate::world::SceneKind;
use anyhow::Context;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;
use winit::application::ApplicationHandler;
use winit::event::{ElementState, KeyEvent, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

#[derive(Clone, Debug)]
pub struct Options {
    pub title: String,
    pub size: (u32, u32),
    /// Write the frame shown at `exit_after` (or `exit_after_frames`) to this PNG.
    pub screenshot: Option<PathBuf>,
    pub exit_after: Option<f64>,
    /// Exit at the K-th drawn frame instead: unlike a time, it does not depend on how loaded the
    /// machine is (egui needs a few frames before its first full paint).
    pub exit_after_frames: Option<u64>,
    pub vsync: bool,
    /// Open the operator's own window beside the participant's ([`super::operator_window`]).
    pub operator_window: bool,
    /// Write the operator window's frame to this PNG, with the participant's screenshot.
    pub operator_screenshot: Option<PathBuf>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            title: "influence-sim".into(),
            size: (1280, 720),
            screenshot: None,
            exit_after: None,
            exit_after_frames: None,
            vsync: true,
            operator_window: false,
            operator_screenshot: None,
        }
    }
}

/// Seconds past `exit_after` a screenshot waits for egui to settle before it is taken anyway
/// (an endless animation must not keep the window open forever).
pub const SHOT_PATIENCE_S: f64 = 5.0;

/// Decides on which frame the screenshot is taken: the first one, at or after the time asked
/// for, that is complete (egui settled) and follows a presented complete frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ShotGate {
    /// The last presented frame was complete.
    last_complete: bool,
}

impl ShotGate {
    /// Whether to capture the frame being drawn. `settled`: egui asks for no immediate repaint
    /// (no sizing pass, no animation); `overdue`: waited [`SHOT_PATIENCE_S`] already.
    pub fn capture(&self, settled: bool, overdue: bool) -> bool {
        overdue || (self.last_complete && settled)
    }

    /// Records a presented frame.
    pub fn presented(&mut self, settled: bool) {
        self.last_complete = settled;
    }
}

/// What a window session did, for the machine-readable summary.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct Summary {
    pub label: String,
    pub frames: u64,
    pub seconds: f64,
    pub fps: f64,
    pub adapter: String,
    pub size: (u32, u32),
    pub screenshot: Option<PathBuf>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub operator_screenshot: Option<PathBuf>,
    /// Intervals between presented frames: percentiles, worst, frames over 33 ms.
    pub frame_times: super::frame_times::FrameTimeSummary,
    /// Mean milliseconds per frame of each phase of drawing it ([`FramePhases`]).
    pub phases: super::frame_phases::PhaseSummary,
    /// The practice robot's planner thread: requests, plans, overruns, panics and ticks on the
    /// safe default (absent without a planner).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robot: Option<crate::trial::DriverStats>,
}

/// No display to open a window on: say so and point at the headless mode.
#[derive(Debug, thiserror::Error)]
#[error(
    "cannot open a window: {0}. The windowed simulator needs a display (DISPLAY or \
     WAYLAND_DISPLAY); on a machine without one, run `influence-sim headless ...` instead, or \
     wrap the command in `xvfb-run -a`"
)]
pub struct NoDisplay(pub String);

/// Runs `activity` in a window until it is done, the window is closed or `exit_after` passes.
pub fn run(activity: Box<dyn Activity>, input: InputHub, opts: Options) -> anyhow::Result<Summary> {
    if std::env::var_os("DISPLAY").is_none() && std::env::var_os("WAYLAND_DISPLAY").is_none() {
        return Err(NoDisplay("neither DISPLAY nor WAYLAND_DISPLAY is set".into()).into());
    }
    let event_loop = EventLoop::new().map_err(|e| NoDisplay(e.to_string()))?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let mut app = App::new(activity, input, opts);
    event_loop
        .run_app(&mut app)
        .map_err(|e| NoDisplay(e.to_string()))?;
    if let Some(e) = app.error.take() {
        return Err(e);
    }
    Ok(app.summary())
}

struct Gfx {
    window: Arc<Window>,
    gpu: Gpu,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    can_copy: bool,
    scene: Option<(SceneKind, SceneRenderer)>,
    egui: egui_wgpu::Renderer,
    /// On software adapters, egui's meshes are drawn with a cheaper shader (render::egui_paint).
    soft_egui: Option<EguiPainter>,
    egui_state: egui_winit::State,
}

struct App {
    activity: Box<dyn Activity>,
    input: InputHub,
    opts: Options,
    gfx: Option<Gfx>,
    egui_ctx: egui::Context,
    start: Instant,
    last: Instant,
    focused: bool,
    /// Focus counts only once the window has had it: under a bare X server (no window manager)
    /// it never gets focus, and that is not "losing" it.
    had_focus: bool,
    /// Zero-sized (minimised on some platforms): nothing can be drawn.
    minimised: bool,
    /// Fully covered: frames are skipped, except the one a screenshot needs.
    occluded: bool,
    pressed: Vec<UiKey>,
    frames: u64,
    first_frame: Option<Instant>,
    last_frame: Option<Instant>,
    frame_times: super::frame_times::FrameTimes,
    phases: FramePhases,
    /// Where the current phase of this frame began ([`FramePhases::lap`]).
    lap: Instant,
    screenshot_written: Option<PathBuf>,
    shot_gate: ShotGate,
    error: Option<anyhow::Error>,
    operator: Option<OperatorWindow>,
    /// The operator window's id, kept after it is closed so that its last events are dropped.
    operator_id: Option<WindowId>,
    operator_shot_written: bool,
    /// The window's title as last set (the activity's [`Activity::title`] follows the screen).
    title: String,
}

/// What drawing one frame did.
struct Drawn {
    /// egui's output asked for no immediate repaint: nothing was still being laid out.
    settled: bool,
    /// The screenshot was written.
    shot: bool,
}

impl App {
    fn new(activity: Box<dyn Activity>, input: InputHub, opts: Options) -> Self {
        let now = Instant::now();
        let egui_ctx = egui::Context::default();
        crate::ui::fonts::install(&egui_ctx);
        App {
            activity,
            input,
            opts,
            gfx: None,
            egui_ctx,
            start: now,
            last: now,
            focused: true,
            had_focus: false,
            minimised: false,
            occluded: false,
            pressed: Vec::new(),
            frames: 0,
            first_frame: None,
            last_frame: None,
            frame_times: Default::default(),
            phases: FramePhases::default(),
            lap: now,
            screenshot_written: None,
            shot_gate: ShotGate::default(),
            error: None,
            operator: None,
            operator_id: None,
            operator_shot_written: false,
            title: String::new(),
        }
    }

    fn summary(&self) -> Summary {
        let seconds = match (self.first_frame, self.last_frame) {
            (Some(a), Some(b)) => (b - a).as_secs_f64(),
            _ => 0.0,
        };
        Summary {
            robot: self.activity.robot_stats(),
            label: self.activity.label(),
            frames: self.frames,
            seconds,
            fps: if seconds > 0.0 {
                (self.frames.saturating_sub(1)) as f64 / seconds
            } else {
                0.0
            },
            adapter: self
                .gfx
                .as_ref()
                .map(|g| g.gpu.describe())
                .unwrap_or_default(),
            size: self
                .gfx
                .as_ref()
                .map(|g| (g.config.width, g.config.height))
                .unwrap_or_default(),
            screenshot: self.screenshot_written.clone(),
            operator_screenshot: self
                .opts
                .operator_screenshot
                .clone()
                .filter(|_| self.operator_shot_written),
            frame_times: self.frame_times.summary(),
            phases: self.phases.summary(),
        }
    }

    fn fail(&mut self, event_loop: &ActiveEventLoop, e: anyhow::Error) {
        self.error = Some(e);
        event_loop.exit();
    }

    fn create_gfx(&self, event_loop: &ActiveEventLoop) -> anyhow::Result<Gfx> {
        let icon = crate::assets::icon_rgba()
            .ok()
            .and_then(|(rgba, w, h)| winit::window::Icon::from_rgba(rgba, w, h).ok());
        let attrs = Window::default_attributes()
            .with_title(self.opts.title.clone())
            .with_window_icon(icon)
            .with_inner_size(winit::dpi::PhysicalSize::new(
                self.opts.size.0,
                self.opts.size.1,
            ));
        let window = Arc::new(
            event_loop
                .create_window(attrs)
                .map_err(|e| NoDisplay(e.to_string()))?,
        );
        let instance = new_instance();
        let surface = instance
            .create_surface(window.clone())
            .context("creating the window's drawing surface")?;
        let gpu = Gpu::new(instance, Some(&surface))?;
        let (config, can_copy) =
            surface_config(&gpu, &surface, window.inner_size(), self.opts.vsync)?;
        surface.configure(&gpu.device, &config);
        let egui = egui_wgpu::Renderer::new(&gpu.device, config.format, Default::default());
        let software = gpu.adapter.get_info().device_type == wgpu::DeviceType::Cpu;
        let soft_egui = (software && !config.format.is_srgb())
            .then(|| EguiPainter::new(&gpu.device, config.format));
        let egui_state = egui_winit::State::new(
            self.egui_ctx.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(gpu.device.limits().max_texture_dimension_2d as usize),
        );
        tracing::info!(adapter = %gpu.describe(), format = ?config.format, can_copy, "window ready");
        Ok(Gfx {
            window,
            gpu,
            surface,
            config,
            can_copy,
            scene: None,
            egui,
            soft_egui,
            egui_state,
        })
    }

    fn key(&mut self, ev: &KeyEvent) {
        let down = ev.state == ElementState::Pressed;
        let PhysicalKey::Code(code) = ev.physical_key else {
            return;
        };
        let k = &mut self.input.keyboard.keys;
        match code {
            KeyCode::ArrowLeft | KeyCode::KeyA => k.left = down,
            KeyCode::ArrowRight | KeyCode::KeyD => k.right = down,
            KeyCode::ArrowUp | KeyCode::KeyW => k.up = down,
            KeyCode::ArrowDown | KeyCode::KeyS => k.down = down,
            KeyCode::Enter | KeyCode::NumpadEnter if down && !ev.repeat => {
                self.pressed.push(UiKey::Enter)
            }
            KeyCode::Escape if down && !ev.repeat => self.pressed.push(UiKey::Escape),
            KeyCode::Space if down && !ev.repeat => self.pressed.push(UiKey::Space),
            _ => {}
        }
    }

    fn resize(&mut self, w: u32, h: u32) {
        self.minimised = w == 0 || h == 0;
        if let Some(g) = &mut self.gfx
            && !self.minimised
        {
            g.config.width = w;
            g.config.height = h;
            g.surface.configure(&g.gpu.device, &g.config);
        }
    }

    /// One frame: update the activity, then draw it unless the window is minimised.
    fn frame(&mut self, event_loop: &ActiveEventLoop) {
        let now = Instant::now();
        let dt = (now - self.last).as_secs_f64();
        self.last = now;
        let t = (now - self.start).as_secs_f64();
        self.input.update(t, dt);
        if !self.focused {
            // Keys released while unfocused never arrive: forget them.
            self.input.keyboard.keys = Default::default();
        }
        self.lap = now;
        let pressed = std::mem::take(&mut self.pressed);
        self.activity.update(&mut Frame {
            now: t,
            dt,
            input: &mut self.input,
            focused: self.focused,
            never_focused: !self.had_focus,
            pressed: &pressed,
        });
        self.phases.lap(Phase::Update, &mut self.lap);
        if let (Some(title), Some(g)) = (self.activity.title(), &self.gfx)
            && title != self.title
        {
            g.window.set_title(&title);
            self.title = title;
        }
        if self.activity.done() {
            event_loop.exit();
            return;
        }
        // Whether or not the participant's frame is drawn (minimised, occluded).
        self.draw_operator(now);
        let due = self.opts.exit_after.is_some_and(|e| t >= e)
            || self
                .opts
                .exit_after_frames
                .is_some_and(|k| self.frames + 1 >= k);
        let overdue = self
            .opts
            .exit_after
            .is_some_and(|e| t >= e + SHOT_PATIENCE_S);
        let shot_pending = self.opts.screenshot.is_some() && self.screenshot_written.is_none();
        let shot_due = due && shot_pending;
        if self.minimised || (self.occluded && !shot_due) {
            if due && !shot_pending {
                event_loop.exit();
            }
            return;
        }
        let shot = if shot_due {
            self.opts.screenshot.clone()
        } else {
            None
        };
        match self.draw(shot.as_deref(), overdue) {
            Ok(Some(d)) => {
                self.frames += 1;
                self.phases.frame();
                let first = *self.first_frame.get_or_insert(now);
                let end = Instant::now();
                if let Some(previous) = self.last_frame {
                    self.frame_times
                        .record((end - first).as_secs_f64(), (end - previous).as_secs_f64());
                }
                self.last_frame = Some(end);
                self.shot_gate.presented(d.settled);
                if d.shot {
                    tracing::info!(
                        frame = self.frames,
                        t,
                        "screenshot taken (frame count includes this one)"
                    );
                    if !d.settled {
                        tracing::warn!(
                            "the screenshot was taken {SHOT_PATIENCE_S} s late, with the UI \
                             still changing"
                        );
                    }
                    self.screenshot_written = shot;
                }
                let operator_shot_done = self.opts.operator_screenshot.is_none()
                    || self.operator_shot_written
                    || overdue;
                if due
                    && self.screenshot_written.is_some() == self.opts.screenshot.is_some()
                    && operator_shot_done
                {
                    event_loop.exit();
                }
            }
            // No frame this time (surface busy, outdated or occluded): try again next frame.
            Ok(None) => {
                if due && !shot_pending {
                    event_loop.exit();
                }
            }
            Err(e) => self.fail(event_loop, e),
        }
    }

    /// Redraws the operator's window when due; once the participant's screenshot is written it
    /// takes its own (`--operator-screenshot`), trying again each frame until it is.
    fn draw_operator(&mut self, now: Instant) {
        let (Some(op), Some(g)) = (&mut self.operator, &self.gfx) else {
            return;
        };
        let shot = self
            .opts
            .operator_screenshot
            .as_deref()
            .filter(|_| self.screenshot_written.is_some() && !self.operator_shot_written);
        if !(shot.is_some() || op.due(now)) {
            return;
        }
        self.lap = Instant::now();
        match op.draw(&g.gpu, self.activity.as_mut(), shot) {
            Ok(drawn) => self.operator_shot_written |= drawn && shot.is_some(),
            Err(e) => tracing::error!("the operator's window: {e:#}"),
        }
        self.phases.lap(Phase::Operator, &mut self.lap);
    }

    /// Draws one frame; Ok(None) when the surface gave no texture this time. The screenshot, if
    /// asked for, is taken when [`ShotGate`] says the frame is complete (or `overdue`).
    fn draw(
        &mut self,
        screenshot: Option<&std::path::Path>,
        overdue: bool,
    ) -> anyhow::Result<Option<Drawn>> {
        let Some(g) = &mut self.gfx else {
            return Ok(None);
        };
        let tex = match g.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) => t,
            wgpu::CurrentSurfaceTexture::Suboptimal(t) => {
                // Use this one, reconfigure for the next.
                g.surface.configure(&g.gpu.device, &g.config);
                t
            }
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                let s = g.window.inner_size();
                g.config.width = s.width.max(1);
                g.config.height = s.height.max(1);
                g.surface.configure(&g.gpu.device, &g.config);
                return Ok(None);
            }
            _ => return Ok(None),
        };
        self.phases.lap(Phase::Acquire, &mut self.lap);
        let size = (g.config.width, g.config.height);
        let view = tex.texture.create_view(&Default::default());
        let mut raw = g.egui_state.take_egui_input(&g.window);
        let activity = &mut self.activity;
        activity.filter_input(&mut raw);
        let out = self.egui_ctx.run_pass(raw, |ctx| activity.ui(ctx));
        let settled = out
            .viewport_output
            .get(&egui::ViewportId::ROOT)
            .is_none_or(|v| !v.repaint_delay.is_zero());
        let screenshot = screenshot.filter(|_| self.shot_gate.capture(settled, overdue));
        g.egui_state
            .handle_platform_output(&g.window, out.platform_output);
        self.phases.lap(Phase::Ui, &mut self.lap);
        let prims = self.egui_ctx.tessellate(out.shapes, out.pixels_per_point);
        self.phases.lap(Phase::Tessellate, &mut self.lap);
        let device = &g.gpu.device;
        let queue = &g.gpu.queue;
        let mut enc = device.create_command_encoder(&Default::default());
        match activity.scene() {
            Some(sf) => {
                if g.scene.as_ref().map(|s| s.0) != Some(sf.scene.kind) {
                    g.scene = Some((
                        sf.scene.kind,
                        SceneRenderer::new(&g.gpu, g.config.format, sf.scene),
                    ));
                }
                let r = &mut g.scene.as_mut().expect("just set").1;
                let inset = (activity.scene_inset() * out.pixels_per_point).round() as u32;
                let mut fv = FrameView::inset(sf.scene, &sf.human, sf.robot.as_ref(), size, inset);
                fv.set_lights(sf.lights.0, sf.lights.1);
                r.prepare(queue, &fv);
                r.record_window(device, queue, &mut enc, &tex.texture, &view, size);
            }
            None => clear(&mut enc, &view),
        }
        self.phases.lap(Phase::Scene, &mut self.lap);
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [size.0, size.1],
            pixels_per_point: out.pixels_per_point,
        };
        let extra = paint_egui_with(
            &mut g.egui,
            g.soft_egui.as_mut(),
            &g.gpu,
            &mut enc,
            &view,
            &prims,
            &screen,
            out.textures_delta,
        );
        self.phases.lap(Phase::Egui, &mut self.lap);
        queue.submit(extra.into_iter().chain([enc.finish()]));
        self.phases.lap(Phase::Submit, &mut self.lap);
        if let Some(path) = screenshot {
            if !g.can_copy {
                anyhow::bail!(
                    "this window surface cannot be read back, so no screenshot can be taken"
                );
            }
            let img = read_texture(&g.gpu, &tex.texture, size)?;
            img.save(path)
                .with_context(|| format!("writing the screenshot {}", path.display()))?;
        }
        queue.present(tex);
        self.phases.lap(Phase::Present, &mut self.lap);
        Ok(Some(Drawn {
            settled,
            shot: screenshot.is_some(),
        }))
    }
}

impl App {
    /// An event of the operator's window. Its keys never reach the participant's car, and when
    /// it takes the focus (a click on a button) the participant's window asks for it back.
    fn operator_event(&mut self, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => {
                tracing::info!("the operator's window was closed; the chords still work");
                self.operator = None;
            }
            WindowEvent::Focused(true) => {
                // The participant's window has lost the focus (and its trial pauses, as for any
                // focus loss): ask for it back at once.
                self.input.keyboard.keys = Default::default();
                if let (Some(op), Some(g)) = (&mut self.operator, &self.gfx) {
                    op.on_event(&g.gpu, &WindowEvent::Focused(true));
                    g.window.focus_window();
                }
            }
            event => {
                if let (Some(op), Some(g)) = (&mut self.operator, &self.gfx) {
                    op.on_event(&g.gpu, &event);
                }
            }
        }
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gfx.is_some() {
            return;
        }
        match self.create_gfx(event_loop) {
            Ok(g) => {
                if self.opts.operator_window {
                    match OperatorWindow::open(event_loop, &g.gpu, &g.window) {
                        Ok(op) => {
                            self.operator_id = Some(op.id());
                            self.operator = Some(op);
                        }
                        Err(e) => return self.fail(event_loop, e),
                    }
                }
                self.gfx = Some(g);
                self.start = Instant::now();
                self.last = self.start;
            }
            Err(e) => self.fail(event_loop, e),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, id: WindowId, event: WindowEvent) {
        if self.operator_id == Some(id) {
            return self.operator_event(event);
        }
        if let Some(g) = &mut self.gfx {
            let _ = g.egui_state.on_window_event(&g.window, &event);
        }
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(s) => self.resize(s.width, s.height),
            WindowEvent::Focused(f) => {
                self.had_focus |= f;
                self.focused = f || !self.had_focus;
            }
            WindowEvent::Occluded(o) => self.occluded = o,
            WindowEvent::KeyboardInput { event, .. } => self.key(&event),
            WindowEvent::RedrawRequested => self.frame(event_loop),
            _ => {}
        }
    }

    fn about_to_wait(&mut self, _: &ActiveEventLoop) {
        if let Some(g) = &self.gfx {
            g.window.request_redraw();
        }
    }
}

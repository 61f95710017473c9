//! What both windows (the participant's and the operator's) do with wgpu the same way: configure
//! a surface, clear a frame and paint egui over it.

use crate::render::egui_paint::EguiPainter;
use crate::render::gpu::{Gpu, color_pass};
use anyhow::Context;

/// The surface's configuration: a non-sRGB format (the palette is sRGB and egui writes it as is),
/// readable back for screenshots where the surface allows it (the bool says whether it does).
pub(super) fn surface_config(
    gpu: &Gpu,
    surface: &wgpu::Surface<'_>,
    size: winit::dpi::PhysicalSize<u32>,
    vsync: bool,
) -> anyhow::Result<(wgpu::SurfaceConfiguration, bool)> {
    let caps = surface.get_capabilities(&gpu.adapter);
    let format = caps
        .formats
        .iter()
        .copied()
        .find(|f| !f.is_srgb())
        .or_else(|| caps.formats.first().copied())
        .context("the window surface offers no pixel format")?;
    let can_copy = caps.usages.contains(wgpu::TextureUsages::COPY_SRC);
    let mut usage = wgpu::TextureUsages::RENDER_ATTACHMENT;
    if can_copy {
        usage |= wgpu::TextureUsages::COPY_SRC;
    }
    // The scene renderer copies its cached static layer into the frame where it can.
    if caps.usages.contains(wgpu::TextureUsages::COPY_DST) {
        usage |= wgpu::TextureUsages::COPY_DST;
    }
    let config = wgpu::SurfaceConfiguration {
        usage,
        format,
        color_space: Default::default(),
        width: size.width.max(1),
        height: size.height.max(1),
        present_mode: if vsync {
            wgpu::PresentMode::AutoVsync
        } else {
            wgpu::PresentMode::AutoNoVsync
        },
        desired_maximum_frame_latency: 2,
        alpha_mode: caps.alpha_modes.first().copied().unwrap_or_default(),
        view_formats: vec![],
    };
    Ok((config, can_copy))
}

/// Uploads egui's textures and buffers and records its render pass over `view`; the command
/// buffers egui needs submitted before `enc`'s.
pub(super) fn paint_egui(
    renderer: &mut egui_wgpu::Renderer,
    gpu: &Gpu,
    enc: &mut wgpu::CommandEncoder,
    view: &wgpu::TextureView,
    prims: &[egui::ClippedPrimitive],
    screen: &egui_wgpu::ScreenDescriptor,
    textures: egui::TexturesDelta,
) -> Vec<wgpu::CommandBuffer> {
    paint_egui_with(renderer, None, gpu, enc, view, prims, screen, textures)
}

/// As [`paint_egui`], drawing the meshes with `soft` where it can (egui-wgpu keeps the textures).
#[allow(clippy::too_many_arguments)]
pub(super) fn paint_egui_with(
    renderer: &mut egui_wgpu::Renderer,
    soft: Option<&mut EguiPainter>,
    gpu: &Gpu,
    enc: &mut wgpu::CommandEncoder,
    view: &wgpu::TextureView,
    prims: &[egui::ClippedPrimitive],
    screen: &egui_wgpu::ScreenDescriptor,
    mut textures: egui::TexturesDelta,
) -> Vec<wgpu::CommandBuffer> {
    let (device, queue) = (&gpu.device, &gpu.queue);
    for (id, deltas) in &textures.set {
        for delta in deltas {
            renderer.update_texture(device, queue, *id, delta);
        }
    }
    let soft = soft.and_then(|p| p.prepare(device, queue, prims, screen).then_some(p));
    let extra = if soft.is_some() {
        Vec::new()
    } else {
        renderer.update_buffers(device, queue, enc, prims, screen)
    };
    {
        let pass = color_pass(enc, view, "egui", None);
        match soft {
            Some(p) => {
                let mut pass = pass;
                p.render(&mut pass, renderer);
            }
            None => renderer.render(&mut pass.forget_lifetime(), prims, screen),
        }
    }
    for id in &textures.free {
        renderer.free_texture(id);
    }
    textures.clear();
    extra
}

/// Clears `view` to the windows' dark background.
pub(super) fn clear(enc: &mut wgpu::CommandEncoder, view: &wgpu::TextureView) {
    let background = wgpu::Color {
        r: 0.08,
        g: 0.09,
        b: 0.1,
        a: 1.0,
    };
    let _ = color_pass(enc, view, "clear", Some(background));
}

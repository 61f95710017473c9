//! The wgpu instance, adapter, device and queue, for a window or for offscreen rendering.

use anyhow::Context;

pub struct Gpu {
    pub instance: wgpu::Instance,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
}

/// No usable graphics adapter: the error suggests the headless mode.
#[derive(Debug, thiserror::Error)]
#[error(
    "no graphics adapter found ({0}); install Mesa's Vulkan drivers (mesa-vulkan-drivers) or run \
     without a window: `influence-sim headless`"
)]
pub struct NoAdapter(pub String);

pub fn new_instance() -> wgpu::Instance {
    wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env())
}

impl Gpu {
    /// A device that can present to `surface` (None: offscreen only).
    pub fn new(
        instance: wgpu::Instance,
        surface: Option<&wgpu::Surface<'_>>,
    ) -> anyhow::Result<Gpu> {
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: surface,
            apply_limit_buckets: false,
        }))
        .map_err(|e| NoAdapter(e.to_string()))?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("influence-sim"),
            required_features: wgpu::Features::empty(),
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .context("could not open the graphics device")?;
        Ok(Gpu {
            instance,
            adapter,
            device,
            queue,
        })
    }

    pub fn offscreen() -> anyhow::Result<Gpu> {
        Gpu::new(new_instance(), None)
    }

    /// MSAA sample count: 4 where supported on a real GPU; 1 on software rasterisers (llvmpipe),
    /// where 4x costs more frame rate than it is worth. `INFLUENCE_SIM_MSAA=1|4` overrides.
    pub fn sample_count(&self, format: wgpu::TextureFormat) -> u32 {
        let f = self.adapter.get_texture_format_features(format).flags;
        let software = self.adapter.get_info().device_type == wgpu::DeviceType::Cpu;
        let wanted = match std::env::var("INFLUENCE_SIM_MSAA").ok().as_deref() {
            Some("1") => 1,
            Some("4") => 4,
            _ if software => 1,
            _ => 4,
        };
        if wanted == 4 && f.sample_count_supported(4) {
            4
        } else {
            1
        }
    }

    pub fn describe(&self) -> String {
        let i = self.adapter.get_info();
        format!("{} ({:?})", i.name, i.backend)
    }
}

/// CI sets `INFLUENCE_SIM_REQUIRE_DISPLAY=1`: display and GPU tests must then fail instead of
/// skipping.
pub fn display_required() -> bool {
    std::env::var("INFLUENCE_SIM_REQUIRE_DISPLAY").is_ok_and(|v| v == "1")
}

/// For tests: an offscreen GPU, or None (with a message) when there is no adapter and
/// [`display_required`] is off. Panics when an adapter is required and missing.
pub fn offscreen_or_skip(test: &str) -> Option<Gpu> {
    match Gpu::offscreen() {
        Ok(g) => Some(g),
        Err(e) if !display_required() => {
            eprintln!(
                "skipping {test}: {e:#} (set INFLUENCE_SIM_REQUIRE_DISPLAY=1 to fail instead)"
            );
            None
        }
        Err(e) => panic!("{test}: a GPU adapter is required but none was found: {e:#}"),
    }
}

/// A render pass onto `view` that keeps what is there (`None`) or clears it to a colour first,
/// without depth or resolve target: the static layer, cars, egui and clear passes (the scene's
/// multisampled pass, with its resolve target, builds its own).
pub fn color_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    view: &wgpu::TextureView,
    label: &str,
    clear: Option<wgpu::Color>,
) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: clear.map_or(wgpu::LoadOp::Load, wgpu::LoadOp::Clear),
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: None,
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

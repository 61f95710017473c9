//! Reading frames back from the GPU: offscreen rendering for tests and window screenshots.

use super::gpu::Gpu;
use super::renderer::SceneRenderer;
use super::view::FrameView;
use crate::world::{CarState, Scene};
use anyhow::Context;

/// The format offscreen frames are drawn in (no sRGB conversion: pixels = palette colours).
pub const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// Copies a texture (created with COPY_SRC) into an RGBA image; BGRA formats are swizzled.
pub fn read_texture(
    gpu: &Gpu,
    texture: &wgpu::Texture,
    size: (u32, u32),
) -> anyhow::Result<image::RgbaImage> {
    let (w, h) = size;
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let row = (w * 4).div_ceil(align) * align;
    let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: (row * h) as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut enc = gpu.device.create_command_encoder(&Default::default());
    enc.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: Some(h),
            },
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    );
    gpu.queue.submit([enc.finish()]);
    let (tx, rx) = std::sync::mpsc::channel();
    buffer.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    gpu.device
        .poll(wgpu::PollType::wait_indefinitely())
        .context("waiting for the GPU")?;
    rx.recv()
        .context("the GPU did not answer")?
        .context("mapping the readback buffer")?;
    let bgra = matches!(
        texture.format(),
        wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
    );
    let mut img = image::RgbaImage::new(w, h);
    {
        let data = buffer
            .get_mapped_range(..)
            .context("reading the readback buffer")?;
        for y in 0..h {
            let src = &data[(y * row) as usize..(y * row + w * 4) as usize];
            for x in 0..w {
                let p = &src[(x * 4) as usize..(x * 4 + 4) as usize];
                let px = if bgra {
                    [p[2], p[1], p[0], 255]
                } else {
                    [p[0], p[1], p[2], 255]
                };
                img.put_pixel(x, y, image::Rgba(px));
            }
        }
    }
    buffer.unmap();
    Ok(img)
}

/// A texture to render into without a window.
pub fn offscreen_texture(
    gpu: &Gpu,
    size: (u32, u32),
    format: wgpu::TextureFormat,
) -> wgpu::Texture {
    gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("offscreen"),
        size: wgpu::Extent3d {
            width: size.0,
            height: size.1,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    })
}

/// Draws `scene` with the given cars into an image, without a window.
pub fn render_offscreen(
    gpu: &Gpu,
    scene: &Scene,
    human: &CarState,
    robot: Option<&CarState>,
    size: (u32, u32),
) -> anyhow::Result<(image::RgbaImage, FrameView)> {
    let frame = FrameView::new(scene, human, robot, size);
    Ok((render_frame(gpu, scene, &frame, size)?, frame))
}

/// Draws a prepared frame (cars, lights, camera) of `scene` into an image, without a window.
pub fn render_frame(
    gpu: &Gpu,
    scene: &Scene,
    frame: &FrameView,
    size: (u32, u32),
) -> anyhow::Result<image::RgbaImage> {
    let mut r = SceneRenderer::new(gpu, OFFSCREEN_FORMAT, scene);
    let tex = offscreen_texture(gpu, size, OFFSCREEN_FORMAT);
    let view = tex.create_view(&Default::default());
    r.prepare(&gpu.queue, frame);
    let mut enc = gpu.device.create_command_encoder(&Default::default());
    r.record(&gpu.device, &mut enc, &view, size);
    gpu.queue.submit([enc.finish()]);
    read_texture(gpu, &tex, size)
}

/// Draws a prepared frame the way a window does (from the static cache on a software adapter,
/// [`SceneRenderer::record_window`]) into an offscreen texture. `renderer` keeps its cache from
/// one call to the next, as a window's does.
pub fn render_frame_window(
    gpu: &Gpu,
    renderer: &mut SceneRenderer,
    frame: &FrameView,
    size: (u32, u32),
) -> anyhow::Result<image::RgbaImage> {
    let tex = gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("offscreen window"),
        size: wgpu::Extent3d {
            width: size.0,
            height: size.1,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: renderer.format(),
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::COPY_SRC
            | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let view = tex.create_view(&Default::default());
    renderer.prepare(&gpu.queue, frame);
    let mut enc = gpu.device.create_command_encoder(&Default::default());
    renderer.record_window(&gpu.device, &gpu.queue, &mut enc, &tex, &view, size);
    gpu.queue.submit([enc.finish()]);
    read_texture(gpu, &tex, size)
}

//! GPU side of the scene: pipelines, the static scene buffer (built once) and the car instances.
//! A frame draws the background, the scene geometry and the cars (instanced). On a software
//! rasteriser drawing into a window, the first two come from [`super::cache`]: a texture copied to
//! the screen, redrawn only where the view scrolls onto new ground.

use super::cache::{self, Rect};
use super::camera::Camera;
use super::gpu::{Gpu, color_pass};
use super::mesh::{self, CarVertex, Vertex};
use super::palette;
use super::view::{CarInstance, FrameView};
use crate::world::Scene;
use bytemuck::{Pod, Zeroable};
use glam::DVec2;
use wgpu::util::DeviceExt;

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct CameraUniform {
    offset: [f32; 2],
    scale: [f32; 2],
    grass: [f32; 4],
    _pad0: u32,
    /// Pixels per metre.
    zoom: f32,
    _pad: [u32; 2],
}

/// Cars drawn per frame at most (the human and the autonomous car; room for more).
const MAX_CARS: usize = 16;

/// Camera uniform slots (dynamic offsets): 0 the screen's, the others the static cache's pieces
/// drawn this frame (two exposed rectangles, each in at most four pieces).
const SLOTS: u64 = 9;

/// The static layer's cache ([`cache`]).
struct StaticCache {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    size: (u32, u32),
    /// The viewport and zoom it was drawn for.
    viewport: (u32, u32),
    zoom: f64,
    /// The global pixels it holds (None: nothing yet).
    held: Option<Rect>,
}

pub struct SceneRenderer {
    format: wgpu::TextureFormat,
    samples: u32,
    origin: DVec2,
    bg: wgpu::RenderPipeline,
    geometry: wgpu::RenderPipeline,
    /// The same without blending, for the scene's opaque triangles.
    opaque: wgpu::RenderPipeline,
    cars: wgpu::RenderPipeline,
    uniform: wgpu::Buffer,
    /// Bytes between uniform slots.
    slot: u64,
    bind: wgpu::BindGroup,
    scene_vb: wgpu::Buffer,
    scene_ib: wgpu::Buffer,
    /// The scene's index ranges in drawing order, each opaque or not.
    scene_runs: Vec<(std::ops::Range<u32>, bool)>,
    car_vb: wgpu::Buffer,
    car_ib: wgpu::Buffer,
    car_indices: u32,
    instances: wgpu::Buffer,
    instance_count: u32,
    msaa: Option<(wgpu::TextureView, (u32, u32))>,
    /// The frame's camera and cars, as prepared.
    camera: Option<Camera>,
    car_data: [CarInstance; MAX_CARS],
    cache: Option<StaticCache>,
}

fn vertex_attrs() -> [wgpu::VertexAttribute; 3] {
    wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x2, 2 => Float32x4]
}

impl SceneRenderer {
    pub fn new(gpu: &Gpu, format: wgpu::TextureFormat, scene: &Scene) -> SceneRenderer {
        let device = &gpu.device;
        let samples = gpu.sample_count(format);
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("scene.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("../../shaders/scene.wgsl").into()),
        });
        let layout_bg = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("camera"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(
                        std::mem::size_of::<CameraUniform>() as u64
                    ),
                },
                count: None,
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scene"),
            bind_group_layouts: &[Some(&layout_bg)],
            immediate_size: 0,
        });
        let slot = (device.limits().min_uniform_buffer_offset_alignment as u64)
            .max(std::mem::size_of::<CameraUniform>() as u64);
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("camera"),
            size: slot * SLOTS,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("camera"),
            layout: &layout_bg,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &uniform,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<CameraUniform>() as u64),
                }),
            }],
        });
        let scene_attrs = vertex_attrs();
        let car_attrs = wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x4, 2 => Uint32];
        let inst_attrs = wgpu::vertex_attr_array![3 => Float32x2, 4 => Float32x2, 5 => Float32x2, 6 => Float32x4, 7 => Uint32];
        let constants = [("SRGB_TARGET", if format.is_srgb() { 1.0 } else { 0.0 })];
        let pipeline = |label: &str,
                        vs: &str,
                        fs: &str,
                        blend: Option<wgpu::BlendState>,
                        buffers: &[Option<wgpu::VertexBufferLayout>]| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers,
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: None,
                multisample: wgpu::MultisampleState {
                    count: samples,
                    ..Default::default()
                },
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some(fs),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &constants,
                        ..Default::default()
                    },
                    targets: &[Some(wgpu::ColorTargetState {
                        format,
                        blend,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        // Opaque layers are drawn without blending: a software rasteriser then neither reads the
        // target back nor shades what a whole tile of later opaque geometry covers (llvmpipe drops
        // a 64x64 tile's earlier work when an opaque triangle covers all of it).
        let blend = Some(wgpu::BlendState::ALPHA_BLENDING);
        let bg = pipeline("background", "vs_bg", "fs_bg", None, &[]);
        let scene_layout = [Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Vertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &scene_attrs,
        })];
        let geometry = pipeline("scene", "vs_scene", "fs_scene", blend, &scene_layout);
        let opaque = pipeline("scene opaque", "vs_scene", "fs_scene", None, &scene_layout);
        let cars = pipeline(
            "cars",
            "vs_car",
            "fs_scene",
            blend,
            &[
                Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<CarVertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &car_attrs,
                }),
                Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<CarInstance>() as u64,
                    step_mode: wgpu::VertexStepMode::Instance,
                    attributes: &inst_attrs,
                }),
            ],
        );
        let m = mesh::scene_mesh(scene);
        let (cv, ci) = mesh::car_mesh();
        let init = |label: &str, contents: &[u8], usage| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        let v = wgpu::BufferUsages::VERTEX;
        let i = wgpu::BufferUsages::INDEX;
        SceneRenderer {
            format,
            samples,
            origin: mesh::scene_origin(scene),
            bg,
            geometry,
            opaque,
            cars,
            uniform,
            slot,
            bind,
            scene_vb: init("scene vertices", bytemuck::cast_slice(&m.vertices), v),
            scene_ib: init("scene indices", bytemuck::cast_slice(&m.indices), i),
            scene_runs: m.opaque_runs(),
            car_vb: init("car vertices", bytemuck::cast_slice(&cv), v),
            car_ib: init("car indices", bytemuck::cast_slice(&ci), i),
            car_indices: ci.len() as u32,
            instances: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("car instances"),
                size: (MAX_CARS * std::mem::size_of::<CarInstance>()) as u64,
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            instance_count: 0,
            msaa: None,
            camera: None,
            car_data: [CarInstance::zeroed(); MAX_CARS],
            cache: None,
        }
    }

    pub fn format(&self) -> wgpu::TextureFormat {
        self.format
    }

    /// Whether frames have been drawn from the static cache ([`Self::record_window`]).
    pub fn uses_cache(&self) -> bool {
        self.cache.is_some()
    }

    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// Uploads the frame's camera and car instances.
    pub fn prepare(&mut self, queue: &wgpu::Queue, frame: &FrameView) {
        let cam: &Camera = &frame.camera;
        self.write_camera(queue, 0, cam.centre - self.origin, cam.viewport, cam.zoom);
        let n = frame.cars.len().min(MAX_CARS);
        self.car_data[..n].copy_from_slice(&frame.cars[..n]);
        if n > 0 {
            queue.write_buffer(
                &self.instances,
                0,
                bytemuck::cast_slice(&self.car_data[..n]),
            );
        }
        self.instance_count = n as u32;
        self.camera = Some(*cam);
    }

    /// Writes uniform slot `slot`: a camera at `centre` (relative to the scene's origin) drawing
    /// into a target of `size` pixels.
    fn write_camera(
        &self,
        queue: &wgpu::Queue,
        slot: u64,
        centre: DVec2,
        size: (u32, u32),
        zoom: f64,
    ) {
        let (w, h) = (size.0.max(1) as f64, size.1.max(1) as f64);
        let u = CameraUniform {
            offset: centre.as_vec2().to_array(),
            scale: [(2.0 * zoom / w) as f32, (2.0 * zoom / h) as f32],
            grass: palette::GRASS,
            _pad0: 0,
            zoom: zoom as f32,
            _pad: [0; 2],
        };
        queue.write_buffer(&self.uniform, slot * self.slot, bytemuck::bytes_of(&u));
    }

    fn offset(&self, slot: u64) -> [u32; 1] {
        [(slot * self.slot) as u32]
    }

    /// Draws the background and the scene mesh (the static layer) with camera slot `slot`.
    fn draw_static(&self, pass: &mut wgpu::RenderPass<'_>, slot: u64) {
        pass.set_bind_group(0, &self.bind, &self.offset(slot));
        pass.set_pipeline(&self.bg);
        pass.draw(0..3, 0..1);
        pass.set_vertex_buffer(0, self.scene_vb.slice(..));
        pass.set_index_buffer(self.scene_ib.slice(..), wgpu::IndexFormat::Uint32);
        for (range, opaque) in &self.scene_runs {
            pass.set_pipeline(if *opaque {
                &self.opaque
            } else {
                &self.geometry
            });
            pass.draw_indexed(range.clone(), 0, 0..1);
        }
    }

    fn draw_cars(&self, pass: &mut wgpu::RenderPass<'_>) {
        if self.instance_count > 0 {
            pass.set_bind_group(0, &self.bind, &self.offset(0));
            pass.set_pipeline(&self.cars);
            pass.set_vertex_buffer(0, self.car_vb.slice(..));
            pass.set_vertex_buffer(1, self.instances.slice(..));
            pass.set_index_buffer(self.car_ib.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..self.car_indices, 0, 0..self.instance_count);
        }
    }

    /// Records the prepared frame into a window's `target` (size in pixels): from the static
    /// cache where it can be used (no MSAA, a target that can be copied into), else directly.
    pub fn record_window(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::Texture,
        view: &wgpu::TextureView,
        size: (u32, u32),
    ) {
        let max = device.limits().max_texture_dimension_2d;
        let cached = self.samples == 1
            && target.usage().contains(wgpu::TextureUsages::COPY_DST)
            && size.0.max(size.1) + 2 * cache::MARGIN <= max;
        match self.camera {
            Some(cam) if cached && cam.viewport == size && size.0 > 0 && size.1 > 0 => {
                self.record_cached(device, queue, encoder, target, view, cam)
            }
            _ => self.record(device, encoder, view, size),
        }
    }

    fn record_cached(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::Texture,
        view: &wgpu::TextureView,
        cam: Camera,
    ) {
        let size = cam.viewport;
        let (screen, snapped) = cache::snap(cam.centre - self.origin, cam.zoom, size);
        // The screen's camera and the cars, relative to the snapped centre.
        self.write_camera(queue, 0, snapped, size, cam.zoom);
        let shift = (cam.centre - self.origin - snapped).as_vec2();
        let n = self.instance_count as usize;
        for car in &mut self.car_data[..n] {
            car.centre = (glam::Vec2::from(car.centre) + shift).to_array();
        }
        if n > 0 {
            queue.write_buffer(
                &self.instances,
                0,
                bytemuck::cast_slice(&self.car_data[..n]),
            );
        }
        let stale = self
            .cache
            .as_ref()
            .is_none_or(|c| c.viewport != size || c.zoom != cam.zoom);
        if stale {
            let cs = (size.0 + 2 * cache::MARGIN, size.1 + 2 * cache::MARGIN);
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("static layer"),
                size: wgpu::Extent3d {
                    width: cs.0,
                    height: cs.1,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: self.format,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            });
            self.cache = Some(StaticCache {
                view: texture.create_view(&Default::default()),
                texture,
                size: cs,
                viewport: size,
                zoom: cam.zoom,
                held: None,
            });
        }
        let c = self.cache.as_ref().expect("just made");
        let m = cache::MARGIN as i64;
        let next = Rect {
            x: screen.x - m,
            y: screen.y - m,
            w: c.size.0,
            h: c.size.1,
        };
        let todo = match c.held {
            None => Some([Some(next), None]),
            Some(held) if held.contains(&screen) => None,
            Some(held) => Some(cache::exposed(held, next)),
        };
        if let Some(rects) = todo {
            let cs = c.size;
            let mut k = 1;
            let mut pieces = [None; (SLOTS - 1) as usize];
            for r in rects.iter().flatten() {
                for p in cache::split(*r, cs).iter() {
                    self.write_camera(queue, k, cache::centre_for(&p, cs, cam.zoom), cs, cam.zoom);
                    pieces[(k - 1) as usize] = Some((k, p));
                    k += 1;
                }
            }
            let c = self.cache.as_ref().expect("just made");
            let clear = c.held.is_none().then_some(wgpu::Color::BLACK);
            let mut pass = color_pass(encoder, &c.view, "static layer", clear);
            for (slot, p) in pieces.iter().flatten() {
                pass.set_scissor_rect(p.rx, p.ry, p.global.w, p.global.h);
                self.draw_static(&mut pass, *slot);
            }
            drop(pass);
            self.cache.as_mut().expect("just made").held = Some(next);
        }
        let c = self.cache.as_ref().expect("just made");
        for p in cache::split(screen, c.size).iter() {
            encoder.copy_texture_to_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &c.texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d {
                        x: p.rx,
                        y: p.ry,
                        z: 0,
                    },
                    aspect: wgpu::TextureAspect::All,
                },
                wgpu::TexelCopyTextureInfo {
                    texture: target,
                    mip_level: 0,
                    origin: wgpu::Origin3d {
                        x: (p.global.x - screen.x) as u32,
                        y: (p.global.y - screen.y) as u32,
                        z: 0,
                    },
                    aspect: wgpu::TextureAspect::All,
                },
                wgpu::Extent3d {
                    width: p.global.w,
                    height: p.global.h,
                    depth_or_array_layers: 1,
                },
            );
        }
        let mut pass = color_pass(encoder, view, "cars", None);
        self.draw_cars(&mut pass);
    }

    fn msaa_view(&mut self, device: &wgpu::Device, size: (u32, u32)) -> Option<wgpu::TextureView> {
        if self.samples <= 1 {
            return None;
        }
        if self.msaa.as_ref().map(|m| m.1) != Some(size) {
            let tex = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("msaa"),
                size: wgpu::Extent3d {
                    width: size.0.max(1),
                    height: size.1.max(1),
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: self.samples,
                dimension: wgpu::TextureDimension::D2,
                format: self.format,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            });
            self.msaa = Some((tex.create_view(&Default::default()), size));
        }
        self.msaa.as_ref().map(|m| m.0.clone())
    }

    /// Records the scene pass into `target` (size in pixels), resolving MSAA into it.
    pub fn record(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        size: (u32, u32),
    ) {
        let msaa = self.msaa_view(device, size);
        let (view, resolve) = match &msaa {
            Some(m) => (m, Some(target)),
            None => (target, None),
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("scene"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: resolve,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: if resolve.is_some() {
                        wgpu::StoreOp::Discard
                    } else {
                        wgpu::StoreOp::Store
                    },
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        self.draw_static(&mut pass, 0);
        self.draw_cars(&mut pass);
    }
}

//! GPU side of the scene: pipelines, the static scene buffer (built once) and the car instances.
//! A frame is three draw calls: background, scene geometry, cars (instanced).

use super::camera::Camera;
use super::gpu::Gpu;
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
            source: wgpu::ShaderSource::Wgsl(match super::exp::val("shader") {
                Some(p) => std::fs::read_to_string(p).expect("shader file").into(),
                None => include_str!("../../shaders/scene.wgsl").into(),
            }),
        });
        let layout_bg = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("camera"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scene"),
            bind_group_layouts: &[Some(&layout_bg)],
            immediate_size: 0,
        });
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("camera"),
            size: std::mem::size_of::<CameraUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("camera"),
            layout: &layout_bg,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: uniform.as_entire_binding(),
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
            let blend = if super::exp::has("allblend") {
                Some(wgpu::BlendState::ALPHA_BLENDING)
            } else {
                blend
            };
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
        }
    }

    pub fn format(&self) -> wgpu::TextureFormat {
        self.format
    }

    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// Uploads the frame's camera and car instances.
    pub fn prepare(&mut self, queue: &wgpu::Queue, frame: &FrameView) {
        let cam: &Camera = &frame.camera;
        let offset = (cam.centre - self.origin).as_vec2();
        let u = CameraUniform {
            offset: offset.to_array(),
            scale: cam.scale().to_array(),
            grass: palette::GRASS,
            _pad0: 0,
            zoom: cam.zoom as f32,
            _pad: [0; 2],
        };
        queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(&u));
        let n = frame.cars.len().min(MAX_CARS);
        if n > 0 {
            queue.write_buffer(&self.instances, 0, bytemuck::cast_slice(&frame.cars[..n]));
        }
        self.instance_count = n as u32;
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
        pass.set_bind_group(0, &self.bind, &[]);
        if !super::exp::has("nobg") {
            pass.set_pipeline(&self.bg);
            pass.draw(0..3, 0..1);
        }
        if !super::exp::has("nogeo") {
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
        if self.instance_count > 0 && !super::exp::has("nocars") {
            pass.set_pipeline(&self.cars);
            pass.set_vertex_buffer(0, self.car_vb.slice(..));
            pass.set_vertex_buffer(1, self.instances.slice(..));
            pass.set_index_buffer(self.car_ib.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..self.car_indices, 0, 0..self.instance_count);
        }
    }
}

//! egui's meshes drawn with a branch-free shader, for software rasterisers.
//!
//! egui-wgpu's fragment shader chooses at run time (uniform flags) between texture filtering in
//! hardware or in software (four texel loads, integer wrap-around) and whether to dither. A GPU
//! skips the branch not taken; llvmpipe runs both sides of every branch on every fragment, which
//! made the small HUD cost about as much as copying the whole screen. This painter draws the same
//! meshes with `colour * textureSample(..)`, egui-wgpu's result without the dithering, using
//! egui-wgpu's textures (its [`egui_wgpu::Renderer`] still uploads and frees them).

use egui::epaint::{self, Primitive};

#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct Locals {
    screen_size_in_points: [f32; 2],
    _pad: [f32; 2],
}

struct Draw {
    scissor: [u32; 4],
    texture: epaint::TextureId,
    indices: std::ops::Range<u32>,
    base_vertex: i32,
}

pub struct EguiPainter {
    pipeline: wgpu::RenderPipeline,
    locals: wgpu::Buffer,
    locals_bind: wgpu::BindGroup,
    vertex: wgpu::Buffer,
    index: wgpu::Buffer,
    /// Reused from frame to frame.
    vertices: Vec<epaint::Vertex>,
    indices: Vec<u32>,
    draws: Vec<Draw>,
}

const SHADER: &str = r#"
struct Locals { screen_size: vec2<f32>, _pad: vec2<f32> };
@group(0) @binding(0) var<uniform> r_locals: Locals;
@group(1) @binding(0) var r_tex_color: texture_2d<f32>;
@group(1) @binding(1) var r_tex_sampler: sampler;

struct VertexOutput {
    @location(0) tex_coord: vec2<f32>,
    @location(1) color: vec4<f32>,
    @builtin(position) position: vec4<f32>,
};

@vertex
fn vs_main(
    @location(0) a_pos: vec2<f32>,
    @location(1) a_tex_coord: vec2<f32>,
    @location(2) a_color: u32,
) -> VertexOutput {
    var out: VertexOutput;
    out.tex_coord = a_tex_coord;
    out.color = vec4<f32>(
        f32(a_color & 255u),
        f32((a_color >> 8u) & 255u),
        f32((a_color >> 16u) & 255u),
        f32((a_color >> 24u) & 255u),
    ) / 255.0;
    out.position = vec4<f32>(
        2.0 * a_pos.x / r_locals.screen_size.x - 1.0,
        1.0 - 2.0 * a_pos.y / r_locals.screen_size.y,
        0.0,
        1.0,
    );
    return out;
}

@fragment
fn fs_main(in: VertexOutput) -> @location(0) vec4<f32> {
    return in.color * textureSample(r_tex_color, r_tex_sampler, in.tex_coord);
}
"#;

fn buffer(
    device: &wgpu::Device,
    label: &str,
    size: u64,
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(4).next_power_of_two(),
        usage: usage | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

impl EguiPainter {
    /// A painter for a non-sRGB `format` (egui's colours are written as they are).
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> EguiPainter {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("egui (software)"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let locals_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("egui locals"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<Locals>() as u64),
                },
                count: None,
            }],
        });
        // The same entries as egui-wgpu's texture bind group layout, so that its bind groups fit.
        let texture_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("egui texture"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        multisampled: false,
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        has_dynamic_offset: false,
                        min_binding_size: wgpu::BufferSize::new(16),
                        ty: wgpu::BufferBindingType::Uniform,
                    },
                    count: None,
                },
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("egui (software)"),
            bind_group_layouts: &[Some(&locals_layout), Some(&texture_layout)],
            immediate_size: 0,
        });
        let attrs = wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x2, 2 => Uint32];
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("egui (software)"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<epaint::Vertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &attrs,
                })],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &shader,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    // egui-wgpu's: premultiplied alpha.
                    blend: Some(wgpu::BlendState {
                        color: wgpu::BlendComponent {
                            src_factor: wgpu::BlendFactor::One,
                            dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
                            operation: wgpu::BlendOperation::Add,
                        },
                        alpha: wgpu::BlendComponent {
                            src_factor: wgpu::BlendFactor::OneMinusDstAlpha,
                            dst_factor: wgpu::BlendFactor::One,
                            operation: wgpu::BlendOperation::Add,
                        },
                    }),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        let locals = buffer(
            device,
            "egui locals",
            std::mem::size_of::<Locals>() as u64,
            wgpu::BufferUsages::UNIFORM,
        );
        let locals_bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("egui locals"),
            layout: &locals_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &locals,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<Locals>() as u64),
                }),
            }],
        });
        EguiPainter {
            pipeline,
            locals,
            locals_bind,
            vertex: buffer(device, "egui vertices", 1 << 16, wgpu::BufferUsages::VERTEX),
            index: buffer(device, "egui indices", 1 << 16, wgpu::BufferUsages::INDEX),
            vertices: Vec::new(),
            indices: Vec::new(),
            draws: Vec::new(),
        }
    }

    /// Uploads the frame's meshes. False when a primitive is not a plain mesh (a paint callback):
    /// the caller then draws the frame with egui-wgpu's renderer.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        prims: &[epaint::ClippedPrimitive],
        screen: &egui_wgpu::ScreenDescriptor,
    ) -> bool {
        if prims
            .iter()
            .any(|p| !matches!(p.primitive, Primitive::Mesh(_)))
        {
            return false;
        }
        self.vertices.clear();
        self.indices.clear();
        self.draws.clear();
        let ppp = screen.pixels_per_point;
        let [w, h] = screen.size_in_pixels;
        for p in prims {
            let Primitive::Mesh(mesh) = &p.primitive else {
                continue;
            };
            let r = p.clip_rect;
            let x0 = ((ppp * r.min.x).round().max(0.0) as u32).min(w);
            let y0 = ((ppp * r.min.y).round().max(0.0) as u32).min(h);
            let x1 = ((ppp * r.max.x).round().max(0.0) as u32).clamp(x0, w);
            let y1 = ((ppp * r.max.y).round().max(0.0) as u32).clamp(y0, h);
            if x1 == x0 || y1 == y0 || mesh.indices.is_empty() {
                continue;
            }
            let first = self.indices.len() as u32;
            self.draws.push(Draw {
                scissor: [x0, y0, x1 - x0, y1 - y0],
                texture: mesh.texture_id,
                indices: first..first + mesh.indices.len() as u32,
                base_vertex: self.vertices.len() as i32,
            });
            self.vertices.extend_from_slice(&mesh.vertices);
            self.indices.extend_from_slice(&mesh.indices);
        }
        let locals = Locals {
            screen_size_in_points: [w as f32 / ppp, h as f32 / ppp],
            _pad: [0.0; 2],
        };
        queue.write_buffer(&self.locals, 0, bytemuck::bytes_of(&locals));
        let vb: &[u8] = bytemuck::cast_slice(&self.vertices);
        let ib: &[u8] = bytemuck::cast_slice(&self.indices);
        if vb.len() as u64 > self.vertex.size() {
            self.vertex = buffer(
                device,
                "egui vertices",
                vb.len() as u64,
                wgpu::BufferUsages::VERTEX,
            );
        }
        if ib.len() as u64 > self.index.size() {
            self.index = buffer(
                device,
                "egui indices",
                ib.len() as u64,
                wgpu::BufferUsages::INDEX,
            );
        }
        // Buffer writes must be a multiple of 4 bytes: vertices are 20 bytes, indices 4.
        if !vb.is_empty() {
            queue.write_buffer(&self.vertex, 0, vb);
        }
        if !ib.is_empty() {
            queue.write_buffer(&self.index, 0, ib);
        }
        true
    }

    /// Draws the prepared meshes; `textures` is the egui-wgpu renderer holding egui's textures.
    pub fn render(&self, pass: &mut wgpu::RenderPass<'_>, textures: &egui_wgpu::Renderer) {
        if self.draws.is_empty() {
            return;
        }
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.locals_bind, &[]);
        pass.set_vertex_buffer(0, self.vertex.slice(..));
        pass.set_index_buffer(self.index.slice(..), wgpu::IndexFormat::Uint32);
        for d in &self.draws {
            let Some(t) = textures.texture(&d.texture) else {
                continue;
            };
            let [x, y, w, h] = d.scissor;
            pass.set_scissor_rect(x, y, w, h);
            pass.set_bind_group(1, &t.bind_group, &[]);
            pass.draw_indexed(d.indices.clone(), d.base_vertex, 0..1);
        }
    }
}

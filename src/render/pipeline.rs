//! The render pipeline: pass 1 (`shaders/render_particles.wgsl`) draws instanced sphere
//! billboards with a depth buffer into a colour target; pass 2 (`shaders/render_field.wgsl`)
//! splats the normalised temperature into a float field target with its own depth buffer;
//! pass 3 (`shaders/render_composite.wgsl`) copies the colours and draws isotherm lines from
//! the field. The result is copied to a buffer with rows padded to 256 bytes and read back.

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

use super::camera::Rect;
use super::colormap::{Colormap, LUT_SIZE};
use crate::device::GpuContext;
use crate::error::{Error, Result};

pub const PARTICLES_WGSL: &str = include_str!("../../shaders/render_particles.wgsl");
pub const FIELD_WGSL: &str = include_str!("../../shaders/render_field.wgsl");
pub const COMPOSITE_WGSL: &str = include_str!("../../shaders/render_composite.wgsl");

const COLOUR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const FIELD_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg32Float;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Field splats are this many times a particle's radius, so they close the gaps between
/// lattice neighbours (the diagonal gap needs more than sqrt 2).
pub const FIELD_RADIUS_SCALE: f32 = 1.5;

/// Image limits, set with the scene's image requests.
pub use crate::scene::images::MAX_CONTOURS;

/// Mirrors `Camera` in `render_particles.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct CameraUniform {
    pub view_proj: [[f32; 4]; 4],
    pub right: [f32; 4],
    pub up: [f32; 4],
    /// x: depth per world unit; y: field splat radius scale; z: 1 to fill the gaps between
    /// spheres (axis and slice views); w: padding.
    pub params: [f32; 4],
}

/// Mirrors `Lut` in `render_particles.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct LutUniform {
    pub colours: [[f32; 4]; LUT_SIZE],
}

impl LutUniform {
    pub fn new(colormap: Colormap) -> LutUniform {
        let mut colours = [[0f32; 4]; LUT_SIZE];
        for (c, rgb) in colours.iter_mut().zip(colormap.lut()) {
            *c = [
                rgb[0] as f32 / 255.0,
                rgb[1] as f32 / 255.0,
                rgb[2] as f32 / 255.0,
                1.0,
            ];
        }
        LutUniform { colours }
    }
}

/// Mirrors `Contours` in `render_composite.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct ContourUniform {
    pub levels: [[f32; 4]; MAX_CONTOURS / 4],
    pub count: u32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
    pub line: [f32; 4],
}

impl ContourUniform {
    /// Normalised levels (at most `MAX_CONTOURS`; validation rejects more).
    pub fn new(levels: &[f32], line: [u8; 4]) -> ContourUniform {
        let mut u = ContourUniform::zeroed();
        for (k, &l) in levels.iter().take(MAX_CONTOURS).enumerate() {
            u.levels[k / 4][k % 4] = l;
        }
        u.count = levels.len().min(MAX_CONTOURS) as u32;
        u.line = [
            line[0] as f32 / 255.0,
            line[1] as f32 / 255.0,
            line[2] as f32 / 255.0,
            1.0,
        ];
        u
    }
}

/// One particle as the vertex stage reads it (per instance).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct Instance {
    /// Relative to the camera's origin.
    pub position: [f32; 3],
    pub radius: f32,
    /// Temperature normalised to the colour range (0..1; outside is clamped in the shader).
    pub value: f32,
}

/// Everything one draw needs.
pub struct DrawInput<'a> {
    pub size: [u32; 2],
    pub viewport: Rect,
    pub background: [u8; 4],
    pub instances: &'a [Instance],
    pub camera: CameraUniform,
    pub lut: LutUniform,
    pub contours: ContourUniform,
}

/// Bytes per row of a texture-to-buffer copy: `4 * width` rounded up to 256.
pub fn padded_bytes_per_row(width: u32) -> u32 {
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    (4 * width).div_ceil(align) * align
}

/// The two render pipelines, built once per device.
pub struct Renderer {
    particles: wgpu::RenderPipeline,
    particles_layout: wgpu::BindGroupLayout,
    field: wgpu::RenderPipeline,
    field_layout: wgpu::BindGroupLayout,
    composite: wgpu::RenderPipeline,
    composite_layout: wgpu::BindGroupLayout,
}

fn uniform_entry(binding: u32, size: usize) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: wgpu::BufferSize::new(size as u64),
        },
        count: None,
    }
}

fn texture_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: false },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

fn gpu_err(what: &str, e: impl std::fmt::Display) -> Error {
    Error::Gpu(format!("render: {what}: {e}"))
}

impl Renderer {
    pub fn new(ctx: &GpuContext) -> Result<Renderer> {
        let device = &ctx.device;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let particles_module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("render_particles.wgsl"),
            source: wgpu::ShaderSource::Wgsl(PARTICLES_WGSL.into()),
        });
        let field_module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("render_field.wgsl"),
            source: wgpu::ShaderSource::Wgsl(FIELD_WGSL.into()),
        });
        let composite_module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("render_composite.wgsl"),
            source: wgpu::ShaderSource::Wgsl(COMPOSITE_WGSL.into()),
        });
        let particles_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("render particles"),
            entries: &[
                uniform_entry(0, std::mem::size_of::<CameraUniform>()),
                uniform_entry(1, std::mem::size_of::<LutUniform>()),
            ],
        });
        let field_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("render field"),
            entries: &[uniform_entry(0, std::mem::size_of::<CameraUniform>())],
        });
        let composite_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("render composite"),
            entries: &[
                texture_entry(0),
                texture_entry(1),
                uniform_entry(2, std::mem::size_of::<ContourUniform>()),
            ],
        });
        let layout = |bgl: &wgpu::BindGroupLayout| {
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: None,
                bind_group_layouts: &[Some(bgl)],
                immediate_size: 0,
            })
        };
        let particles_pl = layout(&particles_layout);
        let field_pl = layout(&field_layout);
        let composite_pl = layout(&composite_layout);
        let instance_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32, 2 => Float32];
        let spheres = |label, pl: &wgpu::PipelineLayout, module, format| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(pl),
                vertex: wgpu::VertexState {
                    module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: std::mem::size_of::<Instance>() as u64,
                        step_mode: wgpu::VertexStepMode::Instance,
                        attributes: &instance_attrs,
                    })],
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleStrip,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState::from(format))],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let particles = spheres(
            "render particles",
            &particles_pl,
            &particles_module,
            COLOUR_FORMAT,
        );
        let field = spheres("render field", &field_pl, &field_module, FIELD_FORMAT);
        let composite = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("render composite"),
            layout: Some(&composite_pl),
            vertex: wgpu::VertexState {
                module: &composite_module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: Default::default(),
            depth_stencil: None,
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &composite_module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(COLOUR_FORMAT.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(gpu_err("cannot build the pipelines", e));
        }
        Ok(Renderer {
            particles,
            particles_layout,
            field,
            field_layout,
            composite,
            composite_layout,
        })
    }

    /// Draw and read back tightly packed RGBA8 rows.
    pub fn draw(&self, ctx: &GpuContext, input: &DrawInput) -> Result<Vec<u8>> {
        let device = &ctx.device;
        let [width, height] = input.size;
        let max = device.limits().max_texture_dimension_2d;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(gpu_err(
                "image size",
                format!("{width} x {height} is outside 1..={max} on this adapter"),
            ));
        }
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let extent = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let texture = |label, format, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: extent,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let attach = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let colour = texture(
            "render colour",
            COLOUR_FORMAT,
            attach | wgpu::TextureUsages::TEXTURE_BINDING,
        );
        let field = texture(
            "render field",
            FIELD_FORMAT,
            attach | wgpu::TextureUsages::TEXTURE_BINDING,
        );
        let depth = texture("render depth", DEPTH_FORMAT, attach);
        let field_depth = texture("render field depth", DEPTH_FORMAT, attach);
        let out = texture(
            "render out",
            COLOUR_FORMAT,
            attach | wgpu::TextureUsages::COPY_SRC,
        );
        let view = |t: &wgpu::Texture| t.create_view(&Default::default());
        let (colour_v, field_v, depth_v, field_depth_v, out_v) = (
            view(&colour),
            view(&field),
            view(&depth),
            view(&field_depth),
            view(&out),
        );

        let uniform = |label, bytes: &[u8]| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytes,
                usage: wgpu::BufferUsages::UNIFORM,
            })
        };
        let camera_buf = uniform("render camera", bytemuck::bytes_of(&input.camera));
        let lut_buf = uniform("render lut", bytemuck::bytes_of(&input.lut));
        let contour_buf = uniform("render contours", bytemuck::bytes_of(&input.contours));
        // A zero-sized vertex buffer is not allowed; an empty frame draws no instance.
        let instance_bytes: &[u8] = if input.instances.is_empty() {
            &[0u8; std::mem::size_of::<Instance>()]
        } else {
            bytemuck::cast_slice(input.instances)
        };
        let instances = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("render instances"),
            contents: instance_bytes,
            usage: wgpu::BufferUsages::VERTEX,
        });
        let particles_bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &self.particles_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: camera_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: lut_buf.as_entire_binding(),
                },
            ],
        });
        let field_bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &self.field_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: camera_buf.as_entire_binding(),
            }],
        });
        let composite_bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &self.composite_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&colour_v),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&field_v),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: contour_buf.as_entire_binding(),
                },
            ],
        });

        let bpr = padded_bytes_per_row(width);
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("render readback"),
            size: bpr as u64 * height as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });

        let bg = input.background;
        let clear = wgpu::Color {
            r: bg[0] as f64 / 255.0,
            g: bg[1] as f64 / 255.0,
            b: bg[2] as f64 / 255.0,
            a: bg[3] as f64 / 255.0,
        };
        let mut enc = device.create_command_encoder(&Default::default());
        let vp = input.viewport;
        let sphere_pass = |enc: &mut wgpu::CommandEncoder,
                           label,
                           target: &wgpu::TextureView,
                           clear: wgpu::Color,
                           depth: &wgpu::TextureView,
                           pipeline: &wgpu::RenderPipeline,
                           bind_group: &wgpu::BindGroup| {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some(label),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(clear),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: depth,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_viewport(
                vp.x as f32,
                vp.y as f32,
                vp.w.min(width - vp.x.min(width - 1)) as f32,
                vp.h.min(height - vp.y.min(height - 1)) as f32,
                0.0,
                1.0,
            );
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, bind_group, &[]);
            pass.set_vertex_buffer(0, instances.slice(..));
            pass.draw(0..4, 0..input.instances.len() as u32);
        };
        sphere_pass(
            &mut enc,
            "render particles",
            &colour_v,
            clear,
            &depth_v,
            &self.particles,
            &particles_bg,
        );
        sphere_pass(
            &mut enc,
            "render field",
            &field_v,
            wgpu::Color::TRANSPARENT,
            &field_depth_v,
            &self.field,
            &field_bg,
        );
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("render composite"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &out_v,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(clear),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.composite);
            pass.set_bind_group(0, &composite_bg, &[]);
            pass.draw(0..3, 0..1);
        }
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &out,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(bpr),
                    rows_per_image: Some(height),
                },
            },
            extent,
        );
        ctx.queue.submit([enc.finish()]);
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(gpu_err("draw", e));
        }

        let slice = readback.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: None,
            })
            .map_err(|e| gpu_err("wait", e))?;
        rx.recv()
            .map_err(|e| gpu_err("read-back", e))?
            .map_err(|e| gpu_err("read-back", e))?;
        let mut pixels = Vec::with_capacity(4 * width as usize * height as usize);
        {
            let data = slice
                .get_mapped_range()
                .map_err(|e| gpu_err("read-back", e))?;
            for row in data.chunks_exact(bpr as usize) {
                pixels.extend_from_slice(&row[..4 * width as usize]);
            }
        }
        readback.unmap();
        Ok(pixels)
    }
}

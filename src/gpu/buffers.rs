//! Buffers, bind-group layouts, dispatch sizes and the recording of many dispatches into one
//! submission (with optional per-dispatch timestamps for `--profile`).

use std::collections::BTreeMap;

use wgpu::util::DeviceExt;

use super::GpuContext;
use crate::error::{Error, Result};

/// Threads per workgroup of every pass (WGSL `WG`).
pub const WG: u32 = 256;

/// Creates buffers, checking each against the device's limits first, and counts the bytes.
pub struct Alloc<'a> {
    ctx: &'a GpuContext,
    pub bytes: u64,
}

fn mib(b: u64) -> String {
    format!("{:.1} MiB", b as f64 / (1024.0 * 1024.0))
}

impl<'a> Alloc<'a> {
    pub fn new(ctx: &'a GpuContext) -> Alloc<'a> {
        Alloc { ctx, bytes: 0 }
    }

    /// The clear error for a buffer the device cannot hold (instead of a wgpu panic).
    pub fn check(&self, label: &str, size: u64, storage: bool) -> Result<()> {
        let l = self.ctx.limits();
        let (limit, what) = if storage && l.max_storage_buffer_binding_size < l.max_buffer_size {
            (
                l.max_storage_buffer_binding_size,
                "max_storage_buffer_binding_size",
            )
        } else {
            (l.max_buffer_size, "max_buffer_size")
        };
        if size > limit {
            return Err(Error::Gpu(format!(
                "the scene needs {size} bytes ({}) for the `{label}` buffer, but {} allows {limit} bytes ({}) ({what}); use fewer particles, heat.form = \"on_the_fly\" if this is the conductance table, or --backend cpu",
                mib(size),
                self.ctx.report.name,
                mib(limit)
            )));
        }
        Ok(())
    }

    fn usage(storage: bool) -> wgpu::BufferUsages {
        use wgpu::BufferUsages as U;
        if storage {
            U::STORAGE | U::COPY_SRC | U::COPY_DST
        } else {
            // COPY_SRC: a checkpoint reads a moving scene's device-fitted grid back.
            U::UNIFORM | U::COPY_SRC | U::COPY_DST
        }
    }

    /// Frees a buffer needed only during setup, so `bytes` counts what stays resident.
    pub fn release(&mut self, buffer: wgpu::Buffer) {
        self.bytes -= buffer.size();
        drop(buffer);
    }

    /// A zeroed buffer of at least `size` bytes (rounded up to 16).
    pub fn zeroed(&mut self, label: &str, size: u64, storage: bool) -> Result<wgpu::Buffer> {
        let size = size.max(16).div_ceil(16) * 16;
        self.check(label, size, storage)?;
        self.bytes += size;
        Ok(self.ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage: Self::usage(storage),
            mapped_at_creation: false,
        }))
    }

    /// A buffer holding `data` (padded with zeros to at least 16 bytes).
    pub fn init<T: bytemuck::Pod>(
        &mut self,
        label: &str,
        data: &[T],
        storage: bool,
    ) -> Result<wgpu::Buffer> {
        let bytes: &[u8] = bytemuck::cast_slice(data);
        let size = (bytes.len() as u64).max(16).div_ceil(16) * 16;
        self.check(label, size, storage)?;
        self.bytes += size;
        let mut padded = bytes.to_vec();
        padded.resize(size as usize, 0);
        Ok(self
            .ctx
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: &padded,
                usage: Self::usage(storage),
            }))
    }
}

/// Reads `count` values of `T` from the start of a buffer (waits for the device).
pub fn read<T: bytemuck::Pod>(
    ctx: &GpuContext,
    buffer: &wgpu::Buffer,
    count: usize,
) -> Result<Vec<T>> {
    let bytes = (count * std::mem::size_of::<T>()) as u64;
    if bytes == 0 {
        return Ok(Vec::new());
    }
    let size = bytes.div_ceil(4) * 4;
    let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = ctx
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
    enc.copy_buffer_to_buffer(buffer, 0, &staging, 0, size);
    ctx.queue.submit([enc.finish()]);
    let (tx, rx) = std::sync::mpsc::channel();
    staging.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    wait(ctx)?;
    rx.recv()
        .map_err(|e| Error::Gpu(format!("readback lost: {e}")))?
        .map_err(|e| Error::Gpu(format!("cannot map a readback buffer: {e}")))?;
    let view = staging
        .get_mapped_range(..)
        .map_err(|e| Error::Gpu(format!("cannot read a mapped buffer: {e}")))?;
    let out = bytemuck::cast_slice::<u8, T>(&view[..bytes as usize]).to_vec();
    drop(view);
    staging.unmap();
    Ok(out)
}

/// Blocks until the device has finished all submitted work.
pub fn wait(ctx: &GpuContext) -> Result<()> {
    ctx.device
        .poll(wgpu::PollType::Wait {
            submission_index: None,
            timeout: None,
        })
        .map_err(|e| Error::Gpu(format!("device lost or timed out: {e}")))?;
    ctx.check_error()
}

/// How a binding is declared in a bind-group layout.
#[derive(Clone, Copy, Debug)]
pub enum Bind {
    Uniform,
    /// A uniform bound with a dynamic offset, of this many bytes.
    UniformDyn(u64),
    Read,
    ReadWrite,
}

/// A compute pipeline with its explicit bind-group layouts (one per group).
pub struct Pipe {
    pub pipeline: wgpu::ComputePipeline,
    pub layouts: Vec<wgpu::BindGroupLayout>,
}

/// Compiles a WGSL source (checked by naga first, so a bad shader is an error, not a panic).
pub fn module(ctx: &GpuContext, label: &str, source: &str) -> Result<wgpu::ShaderModule> {
    let parsed = naga::front::wgsl::parse_str(source)
        .map_err(|e| Error::Gpu(format!("{label}: {}", e.emit_to_string(source))))?;
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::default(),
    )
    .validate(&parsed)
    .map_err(|e| Error::Gpu(format!("{label}: {}", e.emit_to_string(source))))?;
    Ok(ctx
        .device
        .create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(label),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        }))
}

impl Pipe {
    pub fn new(
        ctx: &GpuContext,
        module: &wgpu::ShaderModule,
        entry: &str,
        groups: &[&[(u32, Bind)]],
    ) -> Pipe {
        let layouts: Vec<wgpu::BindGroupLayout> = groups
            .iter()
            .map(|g| {
                let entries: Vec<wgpu::BindGroupLayoutEntry> = g
                    .iter()
                    .map(|&(binding, b)| wgpu::BindGroupLayoutEntry {
                        binding,
                        visibility: wgpu::ShaderStages::COMPUTE,
                        ty: match b {
                            Bind::Uniform => wgpu::BindingType::Buffer {
                                ty: wgpu::BufferBindingType::Uniform,
                                has_dynamic_offset: false,
                                min_binding_size: None,
                            },
                            Bind::UniformDyn(size) => wgpu::BindingType::Buffer {
                                ty: wgpu::BufferBindingType::Uniform,
                                has_dynamic_offset: true,
                                min_binding_size: wgpu::BufferSize::new(size),
                            },
                            Bind::Read | Bind::ReadWrite => wgpu::BindingType::Buffer {
                                ty: wgpu::BufferBindingType::Storage {
                                    read_only: matches!(b, Bind::Read),
                                },
                                has_dynamic_offset: false,
                                min_binding_size: None,
                            },
                        },
                        count: None,
                    })
                    .collect();
                ctx.device
                    .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                        label: Some(entry),
                        entries: &entries,
                    })
            })
            .collect();
        Pipe::with_layouts(ctx, module, entry, layouts)
    }

    /// A pipeline on existing layouts (so its bind groups are interchangeable with another's).
    pub fn with_layouts(
        ctx: &GpuContext,
        module: &wgpu::ShaderModule,
        entry: &str,
        layouts: Vec<wgpu::BindGroupLayout>,
    ) -> Pipe {
        let refs: Vec<Option<&wgpu::BindGroupLayout>> = layouts.iter().map(Some).collect();
        let layout = ctx
            .device
            .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(entry),
                bind_group_layouts: &refs,
                immediate_size: 0,
            });
        let pipeline = ctx
            .device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&layout),
                module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            });
        Pipe { pipeline, layouts }
    }

    /// A bind group for group `g`: `(binding, buffer)` pairs; dynamic uniforms are bound with
    /// their record size.
    pub fn bind(
        &self,
        ctx: &GpuContext,
        g: usize,
        buffers: &[(u32, &wgpu::Buffer, Option<u64>)],
    ) -> wgpu::BindGroup {
        let entries: Vec<wgpu::BindGroupEntry> = buffers
            .iter()
            .map(|&(binding, buffer, size)| wgpu::BindGroupEntry {
                binding,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer,
                    offset: 0,
                    size: size.and_then(wgpu::BufferSize::new),
                }),
            })
            .collect();
        ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &self.layouts[g],
            entries: &entries,
        })
    }
}

/// Workgroups for `threads` threads as a 2-D grid: at most `max_per_dim` per row, so
/// dispatches beyond 65535 workgroups fit (the shaders linearise `workgroup_id`).
pub fn groups_2d(threads: u64, max_per_dim: u32) -> (u32, u32) {
    let groups = threads.div_ceil(WG as u64);
    let max = max_per_dim.max(1) as u64;
    if groups <= max {
        (groups as u32, 1)
    } else {
        (max as u32, groups.div_ceil(max) as u32)
    }
}

/// One recorded operation.
enum Op {
    Dispatch {
        label: &'static str,
        pipeline: wgpu::ComputePipeline,
        binds: Vec<(wgpu::BindGroup, Vec<u32>)>,
        groups: (u32, u32),
    },
    Copy {
        src: wgpu::Buffer,
        dst: wgpu::Buffer,
        size: u64,
    },
    Clear(wgpu::Buffer),
}

/// A list of dispatches and copies recorded into one submission.
pub struct Plan {
    ops: Vec<Op>,
    max_per_dim: u32,
}

impl Plan {
    pub fn new(max_per_dim: u32) -> Plan {
        Plan {
            ops: Vec::new(),
            max_per_dim,
        }
    }

    /// Dispatch `threads` threads (nothing when zero).
    pub fn dispatch(
        &mut self,
        label: &'static str,
        pipe: &Pipe,
        binds: &[(&wgpu::BindGroup, &[u32])],
        threads: u64,
    ) {
        if threads == 0 {
            return;
        }
        self.ops.push(Op::Dispatch {
            label,
            pipeline: pipe.pipeline.clone(),
            binds: binds
                .iter()
                .map(|(b, o)| ((*b).clone(), o.to_vec()))
                .collect(),
            groups: groups_2d(threads, self.max_per_dim),
        });
    }

    pub fn copy(&mut self, src: &wgpu::Buffer, dst: &wgpu::Buffer, size: u64) {
        self.ops.push(Op::Copy {
            src: src.clone(),
            dst: dst.clone(),
            size,
        });
    }

    pub fn clear(&mut self, buf: &wgpu::Buffer) {
        self.ops.push(Op::Clear(buf.clone()));
    }

    /// Records and submits everything (each dispatch in its own timed pass when profiling).
    pub fn submit(self, ctx: &GpuContext, profiler: Option<&mut Profiler>) -> Result<()> {
        match profiler {
            None => {
                let mut enc = ctx
                    .device
                    .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
                let mut pass: Option<wgpu::ComputePass<'static>> = None;
                for op in self.ops {
                    match op {
                        Op::Dispatch {
                            pipeline,
                            binds,
                            groups,
                            ..
                        } => {
                            let p = pass.get_or_insert_with(|| {
                                enc.begin_compute_pass(&wgpu::ComputePassDescriptor::default())
                                    .forget_lifetime()
                            });
                            p.set_pipeline(&pipeline);
                            for (g, (b, o)) in binds.iter().enumerate() {
                                p.set_bind_group(g as u32, b, o);
                            }
                            p.dispatch_workgroups(groups.0, groups.1, 1);
                        }
                        Op::Copy { src, dst, size } => {
                            drop(pass.take());
                            enc.copy_buffer_to_buffer(&src, 0, &dst, 0, size);
                        }
                        Op::Clear(b) => {
                            drop(pass.take());
                            enc.clear_buffer(&b, 0, None);
                        }
                    }
                }
                drop(pass);
                ctx.queue.submit([enc.finish()]);
                Ok(())
            }
            Some(prof) => prof.submit(ctx, self.ops),
        }
    }
}

/// Per-pass GPU time from timestamp queries written around every dispatch.
pub struct Profiler {
    /// label -> (calls, nanoseconds), in first-seen order via `order`.
    totals: BTreeMap<&'static str, (u64, f64)>,
    order: Vec<&'static str>,
    query_set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
}

/// Timestamp queries per query set (two per dispatch).
const QUERIES: u32 = 4096;

impl Profiler {
    /// `None` when the adapter has no timestamp queries.
    pub fn new(ctx: &GpuContext) -> Option<Profiler> {
        if !ctx.timestamps {
            return None;
        }
        let query_set = ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("profile"),
            ty: wgpu::QueryType::Timestamp,
            count: QUERIES,
        });
        let resolve = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("profile resolve"),
            size: QUERIES as u64 * 8,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        Some(Profiler {
            totals: BTreeMap::new(),
            order: Vec::new(),
            query_set,
            resolve,
        })
    }

    fn submit(&mut self, ctx: &GpuContext, ops: Vec<Op>) -> Result<()> {
        let period = ctx.queue.get_timestamp_period() as f64;
        let mut ops = ops.into_iter().peekable();
        while ops.peek().is_some() {
            let mut enc = ctx
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
            let mut labels = Vec::new();
            while labels.len() < (QUERIES / 2) as usize {
                let Some(op) = ops.next() else { break };
                match op {
                    Op::Dispatch {
                        label,
                        pipeline,
                        binds,
                        groups,
                    } => {
                        let q = 2 * labels.len() as u32;
                        let mut p = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                            label: Some(label),
                            timestamp_writes: Some(wgpu::ComputePassTimestampWrites {
                                query_set: &self.query_set,
                                beginning_of_pass_write_index: Some(q),
                                end_of_pass_write_index: Some(q + 1),
                            }),
                        });
                        p.set_pipeline(&pipeline);
                        for (g, (b, o)) in binds.iter().enumerate() {
                            p.set_bind_group(g as u32, b, o);
                        }
                        p.dispatch_workgroups(groups.0, groups.1, 1);
                        drop(p);
                        labels.push(label);
                    }
                    Op::Copy { src, dst, size } => {
                        enc.copy_buffer_to_buffer(&src, 0, &dst, 0, size)
                    }
                    Op::Clear(b) => enc.clear_buffer(&b, 0, None),
                }
            }
            let used = 2 * labels.len() as u32;
            if used > 0 {
                enc.resolve_query_set(&self.query_set, 0..used, &self.resolve, 0);
            }
            ctx.queue.submit([enc.finish()]);
            if used == 0 {
                continue;
            }
            let stamps: Vec<u64> = read(ctx, &self.resolve, used as usize)?;
            for (k, label) in labels.iter().enumerate() {
                let ns = stamps[2 * k + 1].saturating_sub(stamps[2 * k]) as f64 * period;
                let e = self.totals.entry(label).or_insert_with(|| {
                    self.order.push(label);
                    (0, 0.0)
                });
                e.0 += 1;
                e.1 += ns;
            }
        }
        Ok(())
    }

    /// `(pass, calls, total ms)` in first-seen order.
    pub fn rows(&self) -> Vec<(&'static str, u64, f64)> {
        self.order
            .iter()
            .map(|l| {
                let (c, ns) = self.totals[l];
                (*l, c, ns * 1e-6)
            })
            .collect()
    }

    /// The `--profile` table: pass, calls, total ms, share.
    pub fn table(&self) -> String {
        crate::schedule::profile_table(&self.rows())
    }
}

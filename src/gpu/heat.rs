//! The `heat_exchange` pass (`shaders/heat.wgsl`), docs/physics.md eq 11 in gather form: the
//! on-the-fly form (kernel per pair each step) or the precomputed one (a CSR of f32 pair
//! conductances built once on the GPU, then a sparse matrix-vector product per step).
//! CPU twin: `cpu::heat`.

use super::buffers::{read, Alloc, Bind, Pipe, Plan, Profiler};
use super::scan::Scan;
use super::{GpuContext, Particles};
use crate::error::Result;

const HEAT_EXCHANGE: &str = crate::effects::heat::HEAT_EXCHANGE_NAME;

/// The corrected Laplacian's setup inputs (`shaders/heat.wgsl`, build): the mirror view of
/// each cell-order particle (`setup::mirror_views`), and two records per view,
/// `(lower planes, mask)` and `(upper planes, 0)`, planes relative to the grid origin. For the
/// standard Laplacian one all-zero view.
pub struct MirrorInputs {
    pub view_of: Vec<u32>,
    pub planes: Vec<[f32; 4]>,
}

impl MirrorInputs {
    pub fn new(
        scene: &crate::scene::ValidScene,
        setup: &crate::setup::Setup,
        orig: &[u32],
        origin: [f64; 3],
    ) -> MirrorInputs {
        if scene.laplacian != crate::physics::heat::Laplacian::Corrected {
            return MirrorInputs {
                view_of: vec![0; orig.len().max(1)],
                planes: vec![[0.0; 4]; 2],
            };
        }
        let mv = &setup.mirror_views;
        let view_of = orig.iter().map(|&o| mv.view_of[o as usize]).collect();
        let mut planes = Vec::with_capacity(2 * mv.views.len());
        for m in &mv.views {
            let mut lo = [0.0f32; 4];
            let mut hi = [0.0f32; 4];
            let mut mask = 0u32;
            for a in 0..3 {
                // The same f64 plane gives the same f32 bits in every view that has it.
                if let Some(p) = m.0[a][0] {
                    lo[a] = (p - origin[a]) as f32;
                    mask |= 1 << a;
                }
                if let Some(p) = m.0[a][1] {
                    hi[a] = (p - origin[a]) as f32;
                    mask |= 1 << (3 + a);
                }
            }
            lo[3] = mask as f32;
            planes.push(lo);
            planes.push(hi);
        }
        MirrorInputs { view_of, planes }
    }
}

pub struct Heat {
    exchange: Pipe,
    precomputed: Option<(Pipe, wgpu::BindGroup, wgpu::BindGroup)>,
    bg_exchange: wgpu::BindGroup,
    n: u64,
    /// Neighbour entries (both directions), from the GPU's count.
    pub pairs: u64,
    /// CSR buffers (start, index, conductance), for tests and diagnostics.
    pub csr: Option<(wgpu::Buffer, wgpu::Buffer, wgpu::Buffer)>,
}

impl Heat {
    /// Counts neighbours (always: the mean-neighbours diagnostic) and, for the precomputed
    /// form, builds the conductance table. Runs its setup dispatches right away.
    pub fn new(
        ctx: &GpuContext,
        alloc: &mut Alloc,
        p: &Particles,
        // `Some` for the precomputed form: its table is built with these mirror inputs.
        mirrors: Option<&MirrorInputs>,
        max_per_dim: u32,
        mut profiler: Option<&mut Profiler>,
    ) -> Result<Heat> {
        let m = super::buffers::module(ctx, "heat.wgsl", &super::source("heat"))?;
        use Bind::*;
        let geometry: [(u32, Bind); 5] =
            [(0, Uniform), (1, Read), (2, Read), (16, Read), (4, Read)];
        let mut g0 = geometry.to_vec();
        g0.extend([(5, Read), (6, ReadWrite)]);
        let exchange = Pipe::new(ctx, &m, "exchange", &[&g0]);
        let count = Pipe::new(ctx, &m, "count", &[&geometry, &[(0, ReadWrite)]]);
        let n = p.n as u64;
        let g = &p.globals;
        let geo_bufs = [
            (0, g, None),
            (1, &p.pos, None),
            (2, &p.mat, None),
            (16, &p.cells, None),
            (4, &p.orig, None),
        ];
        let mut ex_bufs = geo_bufs.to_vec();
        ex_bufs.extend([(5, &p.temp, None), (6, &p.power, None)]);
        let bg_exchange = exchange.bind(ctx, 0, &ex_bufs);

        let nb_start = alloc.zeroed("neighbour offsets", (n + 1) * 4, true)?;
        let scan = Scan::new(ctx, alloc, &nb_start, n + 1)?;
        let mut plan = Plan::new(max_per_dim);
        let bg_geo_count = count.bind(ctx, 0, &geo_bufs);
        let bg_count = count.bind(ctx, 1, &[(0, &nb_start, None)]);
        // Neighbour counts and offsets: the CSR neighbour list.
        plan.dispatch(
            crate::effects::neighbours::NAME,
            &count,
            &[(&bg_geo_count, &[]), (&bg_count, &[])],
            n + 1,
        );
        scan.record(&mut plan);
        plan.submit(ctx, profiler.as_deref_mut())?;
        let start: Vec<u32> = read(ctx, &nb_start, n as usize + 1)?;
        let pairs = start[n as usize] as u64;

        let Some(mirrors) = mirrors else {
            // The on-the-fly form keeps no table: the counts were only the diagnostic.
            drop((bg_geo_count, bg_count));
            scan.release(alloc);
            alloc.release(nb_start);
            return Ok(Heat {
                exchange,
                precomputed: None,
                bg_exchange,
                n,
                pairs,
                csr: None,
            });
        };
        let nb_index = alloc.zeroed("neighbour index", pairs * 4, true)?;
        let nb_g = alloc.zeroed("pair conductances", pairs * 4, true)?;
        let build = Pipe::new(
            ctx,
            &m,
            "build",
            &[
                &geometry,
                &[
                    (0, ReadWrite),
                    (1, ReadWrite),
                    (2, ReadWrite),
                    (3, Read),
                    (4, Read),
                ],
            ],
        );
        let csr_bufs = [(0, &nb_start, None), (1, &nb_index, None), (2, &nb_g, None)];
        // Needed only while the table is built; dropped with this scope.
        let view_of = alloc.init(
            "mirror view of each particle (setup)",
            &mirrors.view_of,
            true,
        )?;
        let planes = alloc.init("mirror planes (setup)", &mirrors.planes, true)?;
        let mut build_bufs = csr_bufs.to_vec();
        build_bufs.extend([(3, &view_of, None), (4, &planes, None)]);
        let bg_geo_build = build.bind(ctx, 0, &geo_bufs);
        let bg_build = build.bind(ctx, 1, &build_bufs);
        let mut plan = Plan::new(max_per_dim);
        plan.dispatch(
            crate::effects::heat::CONDUCTANCES_NAME,
            &build,
            &[(&bg_geo_build, &[]), (&bg_build, &[])],
            n,
        );
        plan.submit(ctx, profiler)?;
        drop((bg_geo_build, bg_build));
        alloc.release(view_of);
        alloc.release(planes);
        let pre = Pipe::new(
            ctx,
            &m,
            "exchange_precomputed",
            &[
                &[(0, Uniform), (5, Read), (6, ReadWrite)],
                &[(0, ReadWrite), (1, ReadWrite), (2, ReadWrite)],
            ],
        );
        let bg_pre0 = pre.bind(
            ctx,
            0,
            &[(0, g, None), (5, &p.temp, None), (6, &p.power, None)],
        );
        let bg_pre1 = pre.bind(ctx, 1, &csr_bufs);
        Ok(Heat {
            exchange,
            precomputed: Some((pre, bg_pre0, bg_pre1)),
            bg_exchange,
            n,
            pairs,
            csr: Some((nb_start, nb_index, nb_g)),
        })
    }

    /// `P_i` of eq 11 into `power` (overwritten).
    pub fn record(&self, plan: &mut Plan) {
        match &self.precomputed {
            Some((pre, bg0, bg1)) => {
                plan.dispatch(HEAT_EXCHANGE, pre, &[(bg0, &[]), (bg1, &[])], self.n)
            }
            None => plan.dispatch(
                HEAT_EXCHANGE,
                &self.exchange,
                &[(&self.bg_exchange, &[])],
                self.n,
            ),
        }
    }
}

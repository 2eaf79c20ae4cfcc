//! The prefix sum (`shaders/scan.wgsl`): exclusive scan of u32 counts in place, block by
//! block with the block sums scanned recursively. Turns neighbour counts into CSR offsets;
//! the CPU twin is the running sum in `cpu::neighbours::Neighbours::build`.

use super::buffers::{Alloc, Bind, Pipe, Plan, WG};
use super::params::ScanLevel;
use super::GpuContext;
use crate::error::Result;

/// The scan builds neighbour-list offsets: part of the schedule's `neighbours` pass.
const NEIGHBOURS: &str = crate::effects::neighbours::NAME;

pub struct Scan {
    blocks: Pipe,
    add: Pipe,
    /// Per level: its bind group and length; level 0 is the data itself.
    levels: Vec<(wgpu::BindGroup, u64)>,
    /// The block sums and parameters of every level, its own buffers.
    owned: Vec<wgpu::Buffer>,
}

impl Scan {
    /// Scans the first `n` entries of `data`.
    pub fn new(ctx: &GpuContext, alloc: &mut Alloc, data: &wgpu::Buffer, n: u64) -> Result<Scan> {
        let m = super::buffers::module(ctx, "scan.wgsl", super::SCAN)?;
        use Bind::*;
        let layout: &[(u32, Bind)] = &[(0, Uniform), (1, ReadWrite), (2, ReadWrite)];
        let blocks = Pipe::new(ctx, &m, "scan_blocks", &[layout]);
        let add = Pipe::with_layouts(ctx, &m, "add_sums", blocks.layouts.clone());
        let mut levels = Vec::new();
        let mut owned = Vec::new();
        let mut cur = data.clone();
        let mut len = n;
        loop {
            let sums_len = len.div_ceil(WG as u64);
            let sums = alloc.zeroed("scan sums", sums_len * 4, true)?;
            let params = alloc.init(
                "scan level",
                &[ScanLevel {
                    n: len as u32,
                    ..Default::default()
                }],
                false,
            )?;
            let bg = blocks.bind(
                ctx,
                0,
                &[(0, &params, None), (1, &cur, None), (2, &sums, None)],
            );
            levels.push((bg, len));
            owned.push(params);
            owned.push(sums.clone());
            if sums_len <= 1 {
                break;
            }
            cur = sums;
            len = sums_len;
        }
        Ok(Scan {
            blocks,
            add,
            levels,
            owned,
        })
    }

    /// Frees the scan's own buffers (after its last run).
    pub fn release(self, alloc: &mut Alloc) {
        for b in self.owned {
            alloc.release(b);
        }
    }

    pub fn record(&self, plan: &mut Plan) {
        for (bg, len) in &self.levels {
            plan.dispatch(NEIGHBOURS, &self.blocks, &[(bg, &[])], *len);
        }
        for (bg, len) in self.levels.iter().rev().skip(1) {
            plan.dispatch(NEIGHBOURS, &self.add, &[(bg, &[])], *len);
        }
    }
}

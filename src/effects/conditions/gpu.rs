//! The GPU twins of the thermal conditions (`gpu::boundary`, `shaders/boundary.wgsl`): one
//! dispatch per condition and step, each with its `Step` record.

use std::rc::Rc;

use super::{is_prescribed, POWER};
use crate::error::Result;
use crate::gpu::boundary::Boundary;
use crate::gpu::buffers::Plan;
use crate::gpu::params::{kind, split, Step};
use crate::gpu::passes::{GpuParts, GpuPass};
use crate::scene::BoundaryKind;

/// The `Step` record of condition `kind_` (entries `first..first + count`) for the step from
/// `t` to `t + dt`: a power condition's value at `t`, a prescribed one's at `t + dt`.
pub fn condition_step(kind_: &BoundaryKind, (first, count): (u32, u32), t: f64, dt: f64) -> Step {
    let mut s = Step {
        dt: dt as f32,
        first,
        count,
        ..Default::default()
    };
    match kind_ {
        BoundaryKind::Flux { q } => {
            s.kind = kind::FLUX;
            s.value = q.eval(t) as f32;
        }
        BoundaryKind::Convection { h, t_inf } => {
            s.kind = kind::CONVECTION;
            s.coef = *h as f32;
            s.value = t_inf.eval(t) as f32;
        }
        BoundaryKind::Radiation {
            emissivity,
            t_inf,
            t_abs,
            stefan_boltzmann,
        } => {
            s.kind = kind::RADIATION;
            s.coef = (emissivity * stefan_boltzmann) as f32;
            s.value = t_inf.eval(t) as f32;
            s.t_abs = *t_abs as f32;
        }
        BoundaryKind::Source { power } => {
            s.kind = kind::SOURCE;
            s.value = power.eval(t) as f32;
        }
        BoundaryKind::Temperature { temperature } | BoundaryKind::LoadCurve { temperature } => {
            s.kind = kind::PRESCRIBED;
            [s.value, s.value_lo] = split(temperature.eval(t + dt));
        }
    }
    s
}

/// The conditions one pass applies, one dispatch each.
struct Conditions {
    name: &'static str,
    prescribed: bool,
    boundary: Rc<Boundary>,
    /// `(kind, (first entry, entries))` of each condition it applies.
    conditions: Vec<(BoundaryKind, (u32, u32))>,
}

impl GpuPass for Conditions {
    fn slots(&self) -> usize {
        self.conditions.len()
    }
    fn write_step(&self, t: f64, dt: f64, out: &mut [Step]) {
        for (o, (k, r)) in out.iter_mut().zip(&self.conditions) {
            *o = condition_step(k, *r, t, dt);
        }
    }
    fn record(&self, plan: &mut Plan, offsets: &[u32], _k: u64) {
        for (&off, (_, r)) in offsets.iter().zip(&self.conditions) {
            self.boundary
                .record(plan, self.name, self.prescribed, off, r.1);
        }
    }
}

fn applied(
    parts: &GpuParts,
    applies: fn(&BoundaryKind) -> bool,
) -> Vec<(BoundaryKind, (u32, u32))> {
    parts
        .kinds
        .iter()
        .zip(&parts.ranges)
        .filter(|(k, _)| applies(k))
        .map(|(k, r)| (k.clone(), *r))
        .collect()
}

pub fn power_pass<const K: usize>(parts: &GpuParts) -> Result<Box<dyn GpuPass>> {
    let name = [
        &super::FLUX,
        &super::CONVECTION,
        &super::RADIATION,
        &super::SOURCE,
    ][K]
        .name;
    Ok(Box::new(Conditions {
        name,
        prescribed: false,
        boundary: parts.boundary.clone(),
        conditions: applied(parts, POWER[K]),
    }))
}

pub fn prescribed(parts: &GpuParts) -> Result<Box<dyn GpuPass>> {
    Ok(Box::new(Conditions {
        name: super::PRESCRIBED_TEMPERATURE.name,
        prescribed: true,
        boundary: parts.boundary.clone(),
        conditions: applied(parts, is_prescribed),
    }))
}

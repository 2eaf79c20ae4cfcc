//! The CPU twins of `conductances` and `heat_exchange` (the kernels are `cpu::heat`'s).

use crate::cpu::heat::{self, Conductances};
use crate::cpu::world::{CpuPass, CpuWorld, StepInfo};
use crate::effects::When;
use crate::physics::heat::Laplacian;
use crate::scene::ValidScene;

struct Build {
    laplacian: Laplacian,
    h_over_dx: f64,
}

impl CpuPass for Build {
    fn setup(&mut self, w: &mut CpuWorld) {
        let th = &w.thermal;
        let built = match self.laplacian {
            Laplacian::Standard => {
                Conductances::build(&w.state, &w.materials, &w.neighbours, &th.params)
            }
            Laplacian::Corrected => Conductances::build_corrected(
                &w.state,
                &w.materials,
                &w.neighbours,
                &th.params,
                &th.mirror_views,
                self.h_over_dx,
            ),
        };
        w.thermal.conductances = Some(built);
    }
}

pub fn conductances(scene: &ValidScene, _when: When) -> Box<dyn CpuPass> {
    Box::new(Build {
        laplacian: scene.laplacian,
        h_over_dx: scene.h_over_dx,
    })
}

/// Eq 11's power into `power`, from the stored weights or recomputed.
pub fn exchange_power(w: &CpuWorld, power: &mut [f64]) {
    match &w.thermal.conductances {
        Some(c) => heat::heat_exchange_precomputed(&w.state, &w.neighbours, c, power),
        None => heat::heat_exchange(
            &w.state,
            &w.materials,
            &w.neighbours,
            &w.thermal.params,
            power,
        ),
    }
}

struct Exchange;

impl CpuPass for Exchange {
    fn step(&mut self, w: &mut CpuWorld, s: &StepInfo) -> Option<usize> {
        let mut power = std::mem::take(&mut w.thermal.power);
        exchange_power(w, &mut power);
        // What flows out of a held particle is heat its condition puts in.
        let c = &mut w.conditions;
        for (i, h) in c.holder.iter().enumerate() {
            if let Some(b) = h {
                let q = s.dt * power[i];
                c.gained[*b as usize] -= q;
                c.gained_gross[*b as usize] += q.abs();
            }
        }
        w.thermal.power = power;
        None
    }
}

pub fn exchange(_scene: &ValidScene, _when: When) -> Box<dyn CpuPass> {
    Box::new(Exchange)
}

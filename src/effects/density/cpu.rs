//! The CPU twin of `density`: `cpu::density::density_summation`, or nothing for the rest
//! density (the state starts at it).

use crate::cpu::density::density_summation;
use crate::cpu::world::{CpuPass, CpuWorld};
use crate::effects::When;
use crate::physics::Kernel;
use crate::scene::{DensityMode, ValidScene};

struct Summation {
    kernel: Kernel,
}

impl CpuPass for Summation {
    fn setup(&mut self, w: &mut CpuWorld) {
        w.state.density = density_summation(&w.state, &w.neighbours, self.kernel);
    }
}

struct Rest;

impl CpuPass for Rest {}

pub fn build(scene: &ValidScene, _when: When) -> Box<dyn CpuPass> {
    match scene.density {
        DensityMode::Summation => Box::new(Summation {
            kernel: scene.kernel,
        }),
        DensityMode::Rest => Box::new(Rest),
    }
}

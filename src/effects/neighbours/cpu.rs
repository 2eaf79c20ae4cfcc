//! The CPU twin of `neighbours`: `cpu::neighbours::Neighbours::build`.

use crate::cpu::world::{CpuPass, CpuWorld, StepInfo};
use crate::cpu::Neighbours;
use crate::effects::When;
use crate::scene::ValidScene;

struct Build;

impl CpuPass for Build {
    fn setup(&mut self, w: &mut CpuWorld) {
        w.neighbours = Neighbours::build(&w.state);
    }

    fn step(&mut self, w: &mut CpuWorld, _s: &StepInfo) -> Option<usize> {
        w.neighbours = Neighbours::build(&w.state);
        None
    }
}

pub fn build(_scene: &ValidScene, _when: When) -> Box<dyn CpuPass> {
    Box::new(Build)
}

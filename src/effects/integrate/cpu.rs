//! The CPU twin of `integrate` (`cpu::integrate::forward_euler`).

use crate::cpu::integrate::forward_euler;
use crate::cpu::world::{CpuPass, CpuWorld, StepInfo};
use crate::effects::When;
use crate::scene::ValidScene;

struct Euler;

impl CpuPass for Euler {
    fn step(&mut self, w: &mut CpuWorld, s: &StepInfo) -> Option<usize> {
        let th = &mut w.thermal;
        if let Some(bad) = forward_euler(
            &w.state,
            &w.materials,
            &th.power,
            &w.conditions.held,
            s.dt,
            s.bounds,
            &mut th.next,
        ) {
            return Some(bad);
        }
        std::mem::swap(&mut w.state.temperature, &mut th.next);
        None
    }
}

pub fn build(_scene: &ValidScene, _when: When) -> Box<dyn CpuPass> {
    Box::new(Euler)
}

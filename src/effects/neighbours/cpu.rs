//! The CPU twin of `neighbours`: `cpu::neighbours::NeighbourSearch` (a cell sort and
//! gather, `Neighbours::build`, redone for moving particles only past half the skin).

use crate::cpu::neighbours::NeighbourSearch;
use crate::cpu::world::{CpuPass, CpuWorld, StepInfo};
use crate::effects::When;
use crate::scene::ValidScene;

struct Build {
    /// The skin in units of the smallest spacing (0 for particles that never move: one
    /// exact build).
    skin_in_dx: f64,
    /// Link the lists for the heat pass (`Neighbours::link`): the scene conducts.
    link: bool,
}

impl CpuPass for Build {
    fn setup(&mut self, w: &mut CpuWorld) {
        let dx = w
            .state
            .spacing
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min);
        w.search = NeighbourSearch::new(if dx.is_finite() {
            self.skin_in_dx * dx
        } else {
            0.0
        });
        w.search.link = self.link;
        w.search.update(&w.state, &mut w.neighbours);
    }

    fn step(&mut self, w: &mut CpuWorld, _s: &StepInfo) -> Option<usize> {
        w.search.update(&w.state, &mut w.neighbours);
        None
    }
}

pub fn build(scene: &ValidScene, _when: When) -> Box<dyn CpuPass> {
    Box::new(Build {
        skin_in_dx: super::skin_in_dx(scene),
        link: scene.conduction,
    })
}

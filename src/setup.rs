//! Particles and sets from a `ValidScene`: the structure-of-arrays `State` both backends
//! mirror, and one `ParticleSet` per boundary condition.

use rand::{Rng, SeedableRng};

use crate::error::{Error, Result};
use crate::physics::heat::{MirrorPlanes, MirrorViews};
use crate::physics::periodic::Periodic;
use crate::scene::{InitialKind, Material, Selector, ValidScene};

/// Per-particle state, structure of arrays, in scene order (blocks in order; within a block
/// x fastest, then y, then z).
#[derive(Clone, Debug, Default)]
pub struct State {
    pub position: Vec<[f64; 3]>,
    /// Zero unless `[[initial]] kind = "velocity"` sets it.
    pub velocity: Vec<[f64; 3]>,
    pub mass: Vec<f64>,
    pub density: Vec<f64>,
    pub temperature: Vec<f64>,
    pub material: Vec<u32>,
    /// Smoothing length `h = h_over_dx * dx` (particle lists: `h_over_spacing * V^(1/3)`).
    pub h: Vec<f64>,
    /// Lattice spacing of the particle's block (particle lists: `V^(1/3)`); its square is
    /// the particle's share of a surface.
    pub spacing: Vec<f64>,
    /// Block index; particle list `c` is `blocks.len() + c`.
    pub block: Vec<u32>,
    /// The periodic axes of `mechanics.domain` (none by default): every pair vector is
    /// `periodic.min_image(x_i, x_j)`.
    pub periodic: Periodic,
}

impl State {
    pub fn len(&self) -> usize {
        self.position.len()
    }
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }
    /// `m / rho`.
    pub fn volume(&self, i: usize) -> f64 {
        self.mass[i] / self.density[i]
    }
    /// `E = sum_i m_i c_i T_i`.
    pub fn energy(&self, materials: &[Material]) -> f64 {
        self.energy_with(materials, &self.temperature)
    }
}

/// Particles a boundary condition acts on, each with its share of the surface area.
#[derive(Clone, Debug, Default)]
pub struct ParticleSet {
    pub indices: Vec<u32>,
    /// `A_i`: `dx^2` per particle, so a lattice face's shares add up to its area exactly.
    pub area: Vec<f64>,
}

#[derive(Clone, Debug)]
pub struct Setup {
    pub state: State,
    pub materials: Vec<Material>,
    /// One per `scene.boundaries` entry, same order.
    pub sets: Vec<ParticleSet>,
    /// One per `scene.velocity_conditions` entry, same order (areas unused: `dx^2`).
    pub velocity_sets: Vec<ParticleSet>,
    /// Nearest particle of each probe.
    pub probe_particles: Vec<usize>,
    /// Each block's free faces (planar adiabatic, not touching another block).
    pub mirrors: Vec<MirrorPlanes>,
    /// The free planes each particle sees, for the corrected Laplacian's image weights.
    pub mirror_views: MirrorViews,
}

/// Each block's particle index range `[start, end)`, in scene order.
pub fn block_ranges(scene: &ValidScene) -> Vec<(usize, usize)> {
    let mut start = 0usize;
    scene
        .blocks
        .iter()
        .map(|b| {
            let r = (start, start + b.particles());
            start = r.1;
            r
        })
        .collect()
}

/// Each particle list's index range `[start, end)`; lists follow the blocks.
pub fn cloud_ranges(scene: &ValidScene) -> Vec<(usize, usize)> {
    let mut start = scene.block_particles();
    scene
        .clouds
        .iter()
        .map(|c| {
            let r = (start, start + c.particles());
            start = r.1;
            r
        })
        .collect()
}

/// Whether the `k`-th particle of block `b` lies on `face` (`Block::on_face`).
fn on_face(scene: &ValidScene, b: usize, k: usize, face: crate::scene::Face) -> bool {
    scene.blocks[b].on_face(k, face)
}

/// Surface area particle `i` has in a selection: its share of each selected face it lies on
/// (an edge particle of `face = ["xmin", "ymax"]` counts for both faces, as two conditions
/// would count it; `dx^2` on a plane, the side share on a cylinder's curved side), `dx^2`
/// for any other selector.
fn face_area(scene: &ValidScene, state: &State, sel: &Selector, i: usize) -> f64 {
    let lo = |b: usize| block_ranges(scene)[b].0;
    match sel {
        Selector::Face { block, face } => scene.blocks[*block].face_area(*face),
        Selector::Faces { block, faces } => {
            let k = i - lo(*block);
            faces
                .iter()
                .filter(|&&f| on_face(scene, *block, k, f))
                .map(|&f| scene.blocks[*block].face_area(f))
                .sum()
        }
        _ => state.spacing[i].powi(2),
    }
}

/// Indices of the particles a selector picks, in ascending order.
pub fn select(scene: &ValidScene, state: &State, sel: &Selector) -> Vec<u32> {
    let block_ranges = block_ranges(scene);
    match *sel {
        Selector::Part(c) => {
            let (lo, hi) = cloud_ranges(scene)[c];
            (lo as u32..hi as u32).collect()
        }
        Selector::Nodes(ref idx) => idx.clone(),
        Selector::All => (0..state.len() as u32).collect(),
        Selector::Block(b) => (block_ranges[b].0 as u32..block_ranges[b].1 as u32).collect(),
        Selector::Face { block, face } => {
            let (lo, hi) = block_ranges[block];
            (lo..hi)
                .filter(|&i| on_face(scene, block, i - lo, face))
                .map(|i| i as u32)
                .collect()
        }
        Selector::Faces { block, ref faces } => {
            let (lo, hi) = block_ranges[block];
            (lo..hi)
                .filter(|&i| faces.iter().any(|&f| on_face(scene, block, i - lo, f)))
                .map(|i| i as u32)
                .collect()
        }
        Selector::Region { block, min, max } => {
            let (lo, hi) = block.map_or((0, state.len()), |b| block_ranges[b]);
            (lo..hi)
                .filter(|&i| {
                    let p = state.position[i];
                    (0..3).all(|a| p[a] >= min[a] && p[a] <= max[a])
                })
                .map(|i| i as u32)
                .collect()
        }
    }
}

/// Build particles, initial temperatures, boundary sets and probe particles.
pub fn build(scene: &ValidScene) -> Result<Setup> {
    let n = scene.particles();
    let mut s = State {
        position: Vec::with_capacity(n),
        velocity: vec![[0.0; 3]; n],
        mass: Vec::with_capacity(n),
        density: Vec::with_capacity(n),
        temperature: Vec::with_capacity(n),
        material: Vec::with_capacity(n),
        h: Vec::with_capacity(n),
        spacing: Vec::with_capacity(n),
        block: Vec::with_capacity(n),
        periodic: scene
            .mechanics
            .as_ref()
            .map_or(Periodic::NONE, |m| m.periodic()),
    };
    for (bi, b) in scene.blocks.iter().enumerate() {
        let mat = &scene.materials[b.material];
        let mass = mat.density * b.dx * b.dx * b.dx;
        let mut rng = rand_pcg::Pcg64::seed_from_u64(b.seed);
        for i in 0..b.particles() {
            let l = b.lattice(i);
            let mut p = [0, 1, 2].map(|a| b.origin[a] + (l[a] as f64 + 0.5) * b.dx);
            if b.jitter > 0.0 {
                for c in &mut p {
                    *c += b.jitter * b.dx * rng.random_range(-1.0..=1.0);
                }
            }
            s.position.push(p);
            s.mass.push(mass);
            s.density.push(mat.density);
            s.temperature.push(b.temperature);
            s.material.push(b.material as u32);
            s.h.push(scene.h_over_dx * b.dx);
            s.spacing.push(b.dx);
            s.block.push(bi as u32);
        }
    }
    // Particle lists: spacing s = V^(1/3), h = h_over_spacing s, m = rho V (scene/cloud.rs).
    for (ci, c) in scene.clouds.iter().enumerate() {
        let mat = &scene.materials[c.material];
        for i in 0..c.particles() {
            let spacing = c.spacing(i);
            s.position.push(c.position[i]);
            s.mass.push(mat.density * c.volume[i]);
            s.density.push(mat.density);
            s.temperature.push(c.temperature[i]);
            s.material.push(c.material as u32);
            s.h.push(c.h_over_spacing * spacing);
            s.spacing.push(spacing);
            s.block.push((scene.blocks.len() + ci) as u32);
        }
    }

    // Which initial condition set each particle last, to name it if the field ends up below
    // absolute zero (only kept when the scene has one).
    let mut last_initial: Vec<u32> = if scene.absolute_zero.is_some() {
        vec![u32::MAX; n]
    } else {
        Vec::new()
    };
    for (k, init) in scene.initial.iter().enumerate() {
        let idx = select(scene, &s, &init.select);
        if idx.is_empty() {
            return Err(Error::scene(
                &scene.file,
                format!("{}.select", init.key),
                "selects no particle",
            ));
        }
        match init.kind {
            InitialKind::Velocity {
                velocity,
                angular_velocity,
                center,
            } => {
                let w = glam::DVec3::from_array(angular_velocity);
                let c = glam::DVec3::from_array(center);
                for &i in &idx {
                    let arm = glam::DVec3::from_array(s.position[i as usize]) - c;
                    s.velocity[i as usize] =
                        (glam::DVec3::from_array(velocity) + w.cross(arm)).to_array();
                }
                // Sets no temperature: not the condition to name for one below zero.
                continue;
            }
            InitialKind::Uniform { temperature } => idx
                .iter()
                .for_each(|&i| s.temperature[i as usize] = temperature),
            InitialKind::Gaussian {
                center,
                amplitude,
                sigma,
            } => {
                for &i in &idx {
                    let p = s.position[i as usize];
                    let r2: f64 = (0..3).map(|a| (p[a] - center[a]).powi(2)).sum();
                    s.temperature[i as usize] += amplitude * (-r2 / (2.0 * sigma * sigma)).exp();
                }
            }
            InitialKind::Noise { amplitude, seed } => {
                let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
                for &i in &idx {
                    s.temperature[i as usize] += amplitude * rng.random_range(-1.0..=1.0);
                }
            }
            InitialKind::Linear {
                origin,
                gradient,
                temperature,
            } => {
                for &i in &idx {
                    let p = s.position[i as usize];
                    s.temperature[i as usize] = temperature
                        + (0..3)
                            .map(|a| gradient[a] * (p[a] - origin[a]))
                            .sum::<f64>();
                }
            }
        }
        if !last_initial.is_empty() {
            idx.iter()
                .for_each(|&i| last_initial[i as usize] = k as u32);
        }
    }
    if let Some((zero, why)) = &scene.absolute_zero {
        if let Some(i) = (0..n).find(|&i| s.temperature[i] < *zero) {
            let key = match last_initial[i] {
                // Particle lists follow the blocks; their temperatures come from the list.
                u32::MAX => match s.block[i] as usize {
                    b if b < scene.blocks.len() => format!("blocks.{b}.temperature"),
                    b => format!("particles.{}.temperature", b - scene.blocks.len()),
                },
                k => scene.initial[k as usize].key.clone(),
            };
            let p = s.position[i];
            return Err(Error::scene(
                &scene.file,
                key,
                format!(
                    "sets particle {i} at ({:.4e}, {:.4e}, {:.4e}) to T = {:e}, below absolute zero ({zero}, {why}): allowed >= {zero}",
                    p[0], p[1], p[2], s.temperature[i]
                ),
            ));
        }
    }

    let mut sets = Vec::with_capacity(scene.boundaries.len());
    for b in &scene.boundaries {
        let indices = select(scene, &s, &b.select);
        if indices.is_empty() {
            return Err(Error::scene(
                &scene.file,
                format!("{}.select", b.key),
                "selects no particle",
            ));
        }
        let area = indices
            .iter()
            .map(|&i| face_area(scene, &s, &b.select, i as usize))
            .collect();
        sets.push(ParticleSet { indices, area });
    }

    // One temperature condition per particle: with two, the last would win and the other
    // would report heat that never flowed.
    let mut holder: Vec<Option<usize>> = vec![None; n];
    for (b, (bc, set)) in scene.boundaries.iter().zip(&sets).enumerate() {
        if !bc.kind.is_prescribed() {
            continue;
        }
        for &i in &set.indices {
            let i = i as usize;
            if let Some(first) = holder[i] {
                let p = s.position[i];
                return Err(Error::scene(
                    &scene.file,
                    format!("{}.select", bc.key),
                    format!(
                        "holds particle {i} at ({:.4e}, {:.4e}, {:.4e}), which {} (\"{}\") already holds: allowed one temperature or load_curve condition per particle",
                        p[0], p[1], p[2], scene.boundaries[first].key, scene.boundaries[first].name
                    ),
                ));
            }
            holder[i] = Some(b);
        }
    }

    let mut velocity_sets = Vec::with_capacity(scene.velocity_conditions.len());
    for v in &scene.velocity_conditions {
        let indices = select(scene, &s, &v.selector);
        if indices.is_empty() {
            return Err(Error::scene(
                &scene.file,
                format!("{}.select", v.key),
                "selects no particle",
            ));
        }
        let area = indices
            .iter()
            .map(|&i| s.spacing[i as usize].powi(2))
            .collect();
        velocity_sets.push(ParticleSet { indices, area });
    }
    if let Some((lo, hi)) = scene.mechanics.as_ref().and_then(|m| m.domain) {
        // Along a periodic axis max is min again: the box is half-open there.
        let outside = (0..n).find(|&i| {
            let p = s.position[i];
            (0..3).any(|a| {
                p[a] < lo[a] || p[a] > hi[a] || (s.periodic.is_periodic(a) && p[a] >= hi[a])
            })
        });
        if let Some(i) = outside {
            let p = s.position[i];
            return Err(Error::scene(
                &scene.file,
                "mechanics.domain",
                format!(
                    "particle {i} at ({:.4e}, {:.4e}, {:.4e}) lies outside the domain {lo:?} to {hi:?}: the domain must contain every particle",
                    p[0], p[1], p[2]
                ),
            ));
        }
    }

    check_periods(scene, &s)?;

    for w in &scene.walls {
        if let Some(i) = (0..n).find(|&i| w.distance(s.position[i]) < 0.0) {
            let p = s.position[i];
            return Err(Error::scene(
                &scene.file,
                format!("{}.point", w.key),
                format!(
                    "particle {i} at ({:.4e}, {:.4e}, {:.4e}) starts behind the wall (distance {:.4e}; the normal points towards the body): allowed a plane with every particle on its normal's side",
                    p[0], p[1], p[2], w.distance(p)
                ),
            ));
        }
    }

    let mut probe_particles = Vec::with_capacity(scene.probes.len());
    for (k, p) in scene.probes.iter().enumerate() {
        let nearest = (0..s.len())
            .min_by(|&a, &b| dist2(s.position[a], p.at).total_cmp(&dist2(s.position[b], p.at)))
            .unwrap_or(0);
        // A probe reads the nearest particle; farther than a spacing it is outside the body.
        let d = dist2(s.position[nearest], p.at).sqrt();
        let dx = s.spacing[nearest];
        if d > dx {
            let q = s.position[nearest];
            return Err(Error::scene(
                &scene.file,
                format!("probes.{k}.at"),
                format!(
                    "{:?} is {d:.4e} from the nearest particle ({:.4e}, {:.4e}, {:.4e}), more than its spacing dx = {dx}: allowed within one spacing of a particle",
                    p.at, q[0], q[1], q[2]
                ),
            ));
        }
        probe_particles.push(nearest);
    }

    let mut mirrors = mirror_planes(scene, &s, &sets);
    // Particle lists have no planar faces (the corrected Laplacian refuses them).
    mirrors.resize(
        scene.blocks.len() + scene.clouds.len(),
        MirrorPlanes::default(),
    );
    let mirror_views = mirror_views(scene, &s, &mirrors);
    Ok(Setup {
        state: s,
        materials: scene.materials.clone(),
        sets,
        velocity_sets,
        probe_particles,
        mirrors,
        mirror_views,
    })
}

/// `mechanics.domain.periodic`: each period must exceed twice the largest support `2h`, so
/// that a pair has exactly one image within the support (docs/physics.md, "Periodic axes").
fn check_periods(scene: &ValidScene, s: &State) -> Result<()> {
    let support = crate::physics::Kernel::SUPPORT * s.h.iter().cloned().fold(0.0, f64::max);
    let smallest = Periodic::smallest_period(support);
    for a in (0..3).filter(|&a| s.periodic.is_periodic(a)) {
        let p = s.periodic.period[a];
        if p <= smallest {
            return Err(Error::scene(
                &scene.file,
                "mechanics.domain.periodic",
                format!(
                    "the period along {} is {p:.6e} (domain.max - domain.min), but it must be more than twice the largest kernel support 2h = {support:.6e}: the smallest allowed period is > {smallest:.6e}",
                    ["x", "y", "z"][a]
                ),
            ));
        }
    }
    Ok(())
}

pub fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

impl State {
    /// `sum_i m_i c_i T_i` for a given temperature field on these particles.
    pub fn energy_with(&self, materials: &[Material], temperature: &[f64]) -> f64 {
        (0..self.len())
            .map(|i| {
                self.mass[i] * materials[self.material[i] as usize].specific_heat * temperature[i]
            })
            .sum()
    }
}

/// The planar adiabatic faces of each block: every face except those whose particle layer a
/// temperature condition holds (a held layer is a Dirichlet wall, not a mirror) and those
/// another block lies against (within the kernel support beyond the face).
pub fn mirror_planes(scene: &ValidScene, state: &State, sets: &[ParticleSet]) -> Vec<MirrorPlanes> {
    let support = crate::physics::Kernel::SUPPORT * state.h.iter().cloned().fold(0.0, f64::max);
    let ranges = block_ranges(scene);
    // Planes of different blocks closer than this are one plane (the same bits), so that a
    // pair across a cut sees the free faces its blocks share.
    let tol = 1e-9 * support;
    let mut seen: [[Vec<f64>; 2]; 3] = Default::default();
    let mut snap = |a: usize, side: usize, p: f64| -> f64 {
        let list = &mut seen[a][side];
        match list.iter().find(|&&q| (q - p).abs() <= tol) {
            Some(&q) => q,
            None => {
                list.push(p);
                p
            }
        }
    };
    scene
        .blocks
        .iter()
        .enumerate()
        .map(|(bi, b)| {
            let (lo, hi) = b.bounds();
            let mut planes = MirrorPlanes::default();
            // A cylinder has no mirror planes (the corrected Laplacian refuses it).
            if b.cylinder.is_some() {
                return planes;
            }
            for a in 0..3 {
                for (side, plane) in [(0usize, lo[a]), (1, hi[a])] {
                    let layer = if side == 0 { 0 } else { b.counts[a] - 1 };
                    let on_layer = |i: usize| b.lattice(i - ranges[bi].0)[a] == layer;
                    // A face is a Dirichlet wall when temperature conditions hold most of its
                    // layer; a held edge row of a neighbouring face does not count.
                    let layer_particles = b.particles() / b.counts[a];
                    let mut is_held = vec![false; b.particles()];
                    for (bc, set) in scene.boundaries.iter().zip(sets) {
                        if bc.kind.is_prescribed() {
                            for &i in &set.indices {
                                let i = i as usize;
                                if i >= ranges[bi].0 && i < ranges[bi].1 && on_layer(i) {
                                    is_held[i - ranges[bi].0] = true;
                                }
                            }
                        }
                    }
                    let held = 2 * is_held.iter().filter(|&&h| h).count() >= layer_particles;
                    // A block within the support beyond the face: images would reach into it.
                    let touching = crate::scene::faces::face_covered(
                        &scene.blocks,
                        bi,
                        a,
                        side == 1,
                        support,
                        tol,
                    );
                    if !held && !touching {
                        planes.0[a][side] = Some(snap(a, side, plane));
                    }
                }
            }
            planes
        })
        .collect()
}

/// The free planes each particle sees (docs/accuracy.md, "Which faces are mirrors"): per axis
/// and side, the nearest free face, of its own block or of a block whose face it lies over
/// (inside the face's rectangle, on the body's side of the plane), within the kernel support.
/// The image planes are then the body's free surfaces rather than each block's faces: a bar
/// cut into touching blocks sees the same planes as the bar in one piece, and a pair across a
/// cut gets images in the free faces both its particles see.
pub fn mirror_views(scene: &ValidScene, state: &State, faces: &[MirrorPlanes]) -> MirrorViews {
    let support = crate::physics::Kernel::SUPPORT * state.h.iter().cloned().fold(0.0, f64::max);
    let boxes: Vec<([f64; 3], [f64; 3])> = scene.blocks.iter().map(|b| b.bounds()).collect();
    let tol = 1e-9 * support;
    let mut views: Vec<MirrorPlanes> = Vec::new();
    let mut index: std::collections::HashMap<[[Option<u64>; 2]; 3], u32> = Default::default();
    let mut view_of = Vec::with_capacity(state.len());
    for i in 0..state.len() {
        let x = state.position[i];
        let own = state.block[i] as usize;
        let mut view = MirrorPlanes::default();
        for a in 0..3 {
            for side in 0..2 {
                let mut best: Option<f64> = None;
                for (c, f) in faces.iter().enumerate() {
                    let Some(p) = f.0[a][side] else { continue };
                    let depth = if side == 0 { x[a] - p } else { p - x[a] };
                    if depth <= 0.0 || depth >= support {
                        continue;
                    }
                    let over = c == own
                        || (0..3)
                            .filter(|&d| d != a)
                            .all(|d| x[d] > boxes[c].0[d] - tol && x[d] < boxes[c].1[d] + tol);
                    let nearer = best.is_none_or(|q| (p - x[a]).abs() < (q - x[a]).abs());
                    if over && nearer {
                        best = Some(p);
                    }
                }
                view.0[a][side] = best;
            }
        }
        let key = view.0.map(|axis| axis.map(|p| p.map(f64::to_bits)));
        let k = *index.entry(key).or_insert_with(|| {
            views.push(view);
            (views.len() - 1) as u32
        });
        view_of.push(k);
    }
    MirrorViews { views, view_of }
}

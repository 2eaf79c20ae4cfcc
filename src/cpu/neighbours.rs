//! Cell-list neighbour search (CPU twin of the GPU `cell_sort` pass): bin particles into
//! cubic cells (the GPU's of at least the support radius, the CPU lists' of half of it),
//! counting-sort them by cell (stable, so the order is deterministic), then gather each
//! particle's neighbours from the cells around it. No O(N^2) anywhere.

use rayon::prelude::*;

use crate::physics::kernel::pair_h;
use crate::physics::periodic::Periodic;
use crate::physics::Kernel;
use crate::setup::State;

pub use crate::grid::CellGrid;

/// Particles sorted by cell: `sorted[cell_start[c]..cell_start[c + 1]]` are the particles of
/// cell `c`, in ascending particle index.
#[derive(Clone, Debug)]
pub struct CellList {
    pub grid: CellGrid,
    pub cell_of: Vec<u32>,
    pub cell_start: Vec<u32>,
    pub sorted: Vec<u32>,
}

impl CellList {
    /// Counting sort by cell index: count, exclusive prefix sum, stable scatter.
    pub fn build(position: &[[f64; 3]], support: f64) -> CellList {
        CellList::build_periodic(position, support, &Periodic::NONE)
    }

    /// The same with periodic axes: `position` already wrapped into the period
    /// (`Periodic::wrap`), the grid spanning it (`CellGrid::with_periodic`).
    pub fn build_periodic(position: &[[f64; 3]], support: f64, periodic: &Periodic) -> CellList {
        let grid = CellGrid::with_periodic(position, support, periodic);
        let cell_of: Vec<u32> = position
            .par_iter()
            .map(|&p| grid.index(grid.coord(p)))
            .collect();
        let (cell_start, sorted) = counting_sort(&cell_of, grid.cells());
        CellList {
            grid,
            cell_of,
            cell_start,
            sorted,
        }
    }
}

/// Stable counting sort of particles by cell index: count, exclusive prefix sum, scatter.
/// Returns `(cell_start, sorted)`; `sorted` lists each cell's particles in ascending index.
/// The GPU's `cell_sort` must give exactly this order for the same cell indices.
pub fn counting_sort(cell_of: &[u32], cells: usize) -> (Vec<u32>, Vec<u32>) {
    let mut cell_start = vec![0u32; cells + 1];
    for &c in cell_of {
        cell_start[c as usize + 1] += 1;
    }
    for c in 0..cells {
        cell_start[c + 1] += cell_start[c];
    }
    let mut fill = cell_start.clone();
    let mut sorted = vec![0u32; cell_of.len()];
    for (i, &c) in cell_of.iter().enumerate() {
        sorted[fill[c as usize] as usize] = i as u32;
        fill[c as usize] += 1;
    }
    (cell_start, sorted)
}

/// Compressed neighbour lists: `index[start[i]..start[i + 1]]` are the particles within the
/// pair support `2 h_ij` of particle `i`, itself excluded, in ascending index.
#[derive(Clone, Debug, Default)]
pub struct Neighbours {
    pub start: Vec<u64>,
    pub index: Vec<u32>,
    /// Pair links (`link`), empty until linked: particle `i`'s entries above it (`j > i`, the
    /// tail of its ascending list) are the pairs `upper[i]..upper[i + 1]` in the numbering of
    /// every pair once, by its lower particle.
    pub upper: Vec<u64>,
    /// For each entry below its particle (`j < i`, numbered `k - upper[i]` for list entry
    /// `k` of particle `i`), the number of the same pair (`upper`'s numbering) as `j` lists it.
    pub mirror: Vec<u32>,
}

impl Neighbours {
    pub fn of(&self, i: usize) -> &[u32] {
        &self.index[self.start[i] as usize..self.start[i + 1] as usize]
    }

    pub fn pairs(&self) -> usize {
        self.index.len()
    }

    /// Whether `link` has numbered the pairs of these lists.
    pub fn linked(&self) -> bool {
        self.upper.len() == self.start.len() && !self.start.is_empty()
    }

    /// Numbers every pair once, by its lower particle (`upper`), and links each entry
    /// `j < i` of particle `i` to that number (`mirror`), so that a pair pass can compute a
    /// symmetric pair quantity once per pair and read it from both sides. Every list must be
    /// ascending and the lists symmetric (`j` in `i`'s list exactly when `i` is in `j`'s), as
    /// every build makes them; lists that are not are left unlinked. One serial pass over the
    /// entries: walking the lower particles `i` in ascending order meets the entries below
    /// each `j` in the order `j` lists them.
    pub fn link(&mut self) {
        self.upper.clear();
        self.mirror.clear();
        let n = self.start.len().saturating_sub(1);
        let mut upper = Vec::with_capacity(n + 1);
        upper.push(0u64);
        for i in 0..n {
            let list = self.of(i);
            let below = list.partition_point(|&j| (j as usize) < i);
            upper.push(upper[i] + (list.len() - below) as u64);
        }
        let pairs = upper[n];
        if 2 * pairs != self.index.len() as u64 || pairs > u32::MAX as u64 {
            return;
        }
        // The next entry below j still to link, in the lower numbering (`k - upper[j]`).
        let mut next: Vec<u64> = (0..n).map(|j| self.start[j] - upper[j]).collect();
        let mut mirror = vec![0u32; pairs as usize];
        for i in 0..n {
            let end = self.start[i + 1] as usize;
            let first_above = end - (upper[i + 1] - upper[i]) as usize;
            for (u, &j) in self.index[first_above..end].iter().enumerate() {
                let j = j as usize;
                let lower = next[j];
                // The entry it links must be i itself, below j.
                let k = (lower + upper[j]) as usize;
                if k >= self.start[j + 1] as usize || self.index[k] as usize != i || i >= j {
                    return;
                }
                mirror[lower as usize] = (upper[i] + u as u64) as u32;
                next[j] += 1;
            }
        }
        self.upper = upper;
        self.mirror = mirror;
    }

    /// Every particle's neighbours. Cells of half the largest support: the 5 x 5 x 5 cells
    /// around a particle cover its support with about half the candidates of 3 x 3 x 3 cells of
    /// the full support, and the cells of a row (x fastest) are one contiguous run of the
    /// cell-ordered positions; rows and row ends farther than the support are skipped
    /// (conservatively: a particle may sit a rounding outside its cell). Candidates are
    /// scanned without a branch on the distance test, in parallel over fixed blocks of
    /// particles (the lists do not depend on the thread count), each list sorted ascending.
    pub fn build(state: &State) -> Neighbours {
        Neighbours::build_within(state, 0.0)
    }

    /// `build` with every pair support widened by `extra` (a Verlet skin, `NeighbourSearch`):
    /// the particles within `2 h_ij + extra`. `extra = 0` is `build`, bit for bit.
    pub fn build_within(state: &State, extra: f64) -> Neighbours {
        const REACH: u32 = 2;
        let n = state.len();
        let h_max = state.h.iter().cloned().fold(0.0, f64::max);
        // Along periodic axes particles are binned (and compared) at their coordinate wrapped
        // into the period; pair distances are minimum images (`State::periodic`).
        let pd = state.periodic;
        let wrapped: Vec<[f64; 3]>;
        let position: &[[f64; 3]] = if pd.any() {
            wrapped = state.position.par_iter().map(|&p| pd.wrap(p)).collect();
            &wrapped
        } else {
            &state.position
        };
        let cells =
            CellList::build_periodic(position, 0.5 * (Kernel::SUPPORT * h_max + extra), &pd);
        let g = &cells.grid;
        let sorted_position: Vec<[f64; 3]> =
            cells.sorted.iter().map(|&j| position[j as usize]).collect();
        let sorted_h: Vec<f64> = cells.sorted.iter().map(|&j| state.h[j as usize]).collect();
        // One h: the squared pair support is one number (the same bits as per pair).
        let one_h = uniform_support2(state).map(|_| {
            let s = Kernel::SUPPORT * pair_h(state.h[0], state.h[0]) + extra;
            s * s
        });
        // Distance from a coordinate to a cell's slab along an axis (along a periodic axis to
        // the slab's nearest image), less a margin for a particle binned a rounding across the
        // cell's face.
        let scale = (0..3).fold(0.0f64, |m, a| {
            m.max(g.origin[a].abs())
                .max((g.origin[a] + g.dims[a] as f64 * g.cell).abs())
        });
        let margin = 1e-9 * (g.cell + scale);
        let gap = |a: usize, p: f64, c: u32| {
            let (lo, hi) = g.slab(a, c, &pd);
            let to = |q: f64| (lo - q).max(q - hi);
            let d = if pd.is_periodic(a) {
                let period = pd.period[a];
                to(p).min(to(p - period)).min(to(p + period))
            } else {
                to(p)
            };
            (d - margin).max(0.0)
        };
        // The cells within REACH of cell c along an axis, as at most two runs of consecutive
        // cells: clipped to the grid, or wrapped along a periodic axis (each cell at most once,
        // however few cells the period holds).
        let window = |a: usize, c: u32| -> ([(u32, u32); 2], usize) {
            let dim = g.dims[a];
            if !pd.is_periodic(a) {
                return (
                    [(c.saturating_sub(REACH), (c + REACH).min(dim - 1)), (0, 0)],
                    1,
                );
            }
            if dim <= 2 * REACH + 1 {
                return ([(0, dim - 1), (0, 0)], 1);
            }
            if c < REACH {
                ([(0, c + REACH), (dim + c - REACH, dim - 1)], 2)
            } else if c + REACH >= dim {
                ([(c - REACH, dim - 1), (0, c + REACH - dim)], 2)
            } else {
                ([(c - REACH, c + REACH), (0, 0)], 1)
            }
        };
        let blocks: Vec<(Vec<u32>, Vec<u32>)> = (0..n.div_ceil(BLOCK))
            .into_par_iter()
            .map(|b| {
                let mut lens = Vec::with_capacity(BLOCK);
                let mut index = Vec::new();
                let mut buf: Vec<u32> = Vec::new();
                for (i, &pi) in (b * BLOCK..).zip(&position[b * BLOCK..((b + 1) * BLOCK).min(n)]) {
                    let hi = state.h[i];
                    let reach = Kernel::SUPPORT * pair_h(hi, h_max) + extra;
                    let reach2 = reach * reach;
                    let c = g.coord(pi);
                    let mut len = 0;
                    let (wz, nz) = window(2, c[2]);
                    let (wy, ny) = window(1, c[1]);
                    let (wx, nx) = window(0, c[0]);
                    for z in wz[..nz].iter().flat_map(|&(a, e)| a..=e) {
                        let gz = gap(2, pi[2], z);
                        for y in wy[..ny].iter().flat_map(|&(a, e)| a..=e) {
                            let gy = gap(1, pi[1], y);
                            let gyz = gy * gy + gz * gz;
                            if gyz >= reach2 {
                                continue;
                            }
                            let near_x = |x: u32| {
                                let gx = gap(0, pi[0], x);
                                gx * gx + gyz < reach2
                            };
                            for &(mut x0, mut x1) in &wx[..nx] {
                                // A row's cells are one contiguous run of the sort; its ends
                                // beyond the support are dropped.
                                while x0 < x1 && !near_x(x0) {
                                    x0 += 1;
                                }
                                while x1 > x0 && !near_x(x1) {
                                    x1 -= 1;
                                }
                                if !near_x(x0) {
                                    continue;
                                }
                                let a = cells.cell_start[g.index([x0, y, z]) as usize] as usize;
                                let e = cells.cell_start[g.index([x1, y, z]) as usize + 1] as usize;
                                if buf.len() < len + (e - a) {
                                    buf.resize(len + (e - a), 0);
                                }
                                for k in a..e {
                                    let j = cells.sorted[k];
                                    let s2 = one_h.unwrap_or_else(|| {
                                        let s = Kernel::SUPPORT * pair_h(hi, sorted_h[k]) + extra;
                                        s * s
                                    });
                                    let near = pd.dist2(pi, sorted_position[k]) < s2;
                                    buf[len] = j;
                                    len += (near && j as usize != i) as usize;
                                }
                            }
                        }
                    }
                    let list = &mut buf[..len];
                    list.sort_unstable();
                    index.extend_from_slice(list);
                    lens.push(len as u32);
                }
                (lens, index)
            })
            .collect();
        let mut nb = Neighbours::default();
        nb.concatenate(&blocks);
        nb
    }

    /// These lists from the per-block lists (`BLOCK` particles each, in order), reusing the
    /// allocations; the blocks are copied in parallel.
    fn concatenate(&mut self, blocks: &[(Vec<u32>, Vec<u32>)]) {
        self.upper.clear();
        self.mirror.clear();
        self.start.clear();
        self.start.push(0);
        let mut at = 0u64;
        for (lens, _) in blocks {
            for &l in lens {
                at += l as u64;
                self.start.push(at);
            }
        }
        self.index.resize(at as usize, 0);
        let mut rest = &mut self.index[..];
        let mut parts = Vec::with_capacity(blocks.len());
        for (_, idx) in blocks {
            let (part, tail) = rest.split_at_mut(idx.len());
            parts.push(part);
            rest = tail;
        }
        parts
            .into_par_iter()
            .zip(blocks)
            .for_each(|(part, (_, idx))| part.copy_from_slice(idx));
    }
}

/// Particles per parallel block of the list builds (the lists do not depend on the thread
/// count).
const BLOCK: usize = 256;

/// `s` cut into consecutive runs of the given lengths (which must add up to at most its
/// length), for parallel writes into disjoint parts.
fn split_runs<T>(mut s: &mut [T], lens: impl Iterator<Item = usize>) -> Vec<&mut [T]> {
    let mut runs = Vec::new();
    for len in lens {
        let (run, tail) = std::mem::take(&mut s).split_at_mut(len);
        runs.push(run);
        s = tail;
    }
    runs
}

/// How many of the bits `a..b` of the bit string `w` (bit `k` is bit `k % 64` of word
/// `k / 64`) are set.
fn ones(w: &[u64], a: usize, b: usize) -> u32 {
    let mut count = 0;
    let mut k = a;
    while k < b {
        let (q, lo) = (k / 64, k % 64);
        let hi = (b - 64 * q).min(64);
        let bits = w[q] >> lo;
        let width = hi - lo;
        count += if width == 64 {
            bits
        } else {
            bits & ((1u64 << width) - 1)
        }
        .count_ones();
        k = 64 * q + hi;
    }
    count
}

/// The squared pair support `(2 h)^2` when every particle has the same h (the same bits as
/// per pair).
fn uniform_support2(state: &State) -> Option<f64> {
    state
        .h
        .first()
        .filter(|&&h0| state.h.iter().all(|h| h.to_bits() == h0.to_bits()))
        .map(|&h0| {
            let s = Kernel::SUPPORT * pair_h(h0, h0);
            s * s
        })
}

/// The neighbour search of moving particles with a Verlet skin: candidate lists of every pair
/// within `2 h_ij + skin` are built (cell sort and gather) only when some particle has moved
/// more than `skin / 2` since they were built. While no particle has moved `skin / 2`, no
/// pair can have come closer by more than `skin`, so the candidates hold every pair within
/// the support, and the lists within the support are taken from them every step
/// (`NeighbourSearch::filter`): the same test, on the same operands, as `Neighbours::build`,
/// in the same ascending order, so the lists (and their links) equal a rebuild's bit for bit
/// and every pass gives the same bits with any skin. `skin = 0` rebuilds every step.
#[derive(Clone, Debug, Default)]
pub struct NeighbourSearch {
    /// The skin distance (a length).
    pub skin: f64,
    /// Linked (`Neighbours::link`): the lists' links are read off theirs.
    candidates: Neighbours,
    /// The positions the candidates were built from.
    reference: Vec<[f64; 3]>,
    /// Widening beyond `skin` against rounding in the distances (relative 1e-9 of the
    /// coordinates' scale).
    margin: f64,
    /// How many times the lists were built from a cell sort (the first build included).
    pub rebuilds: u64,
    /// Whether the lists are linked (`Neighbours::link`) after every update, for the heat
    /// pass's once-per-pair weights.
    pub link: bool,
    /// One bit per candidate pair, by its lower particle: within the support at the last
    /// update. Particle `i`'s bits (its candidate entries above it, in order) are the words `mask_start[i]..mask_start[i + 1]`.
    mask: Vec<u64>,
    mask_start: Vec<u64>,
    /// The entries of the lists the last update wrote (the masks describe them); `None`
    /// after a rebuild of the candidates.
    written: Option<usize>,
}

impl NeighbourSearch {
    pub fn new(skin: f64) -> NeighbourSearch {
        NeighbourSearch {
            skin,
            ..Default::default()
        }
    }

    /// Brings `nb` to the lists within the support of the current positions, rebuilding the
    /// candidates first when they may miss a pair.
    pub fn update(&mut self, state: &State, nb: &mut Neighbours) {
        if self.skin <= 0.0 {
            let fresh = Neighbours::build(state);
            self.rebuilds += 1;
            // Lists that did not change keep their links (an elastic solid's lists change
            // only when a pair crosses the support).
            let same =
                (nb.linked() || !self.link) && fresh.start == nb.start && fresh.index == nb.index;
            if !same {
                *nb = fresh;
                if self.link {
                    nb.link();
                }
            }
            return;
        }
        if self.stale(state) {
            let scale = state
                .position
                .iter()
                .flatten()
                .fold(0.0f64, |m, c| m.max(c.abs()));
            self.margin = 1e-9 * (self.skin + scale);
            self.candidates = Neighbours::build_within(state, self.skin + self.margin);
            // The candidates' links give the lists' (and the support test runs once a pair).
            self.candidates.link();
            self.reference.clone_from(&state.position);
            self.rebuilds += 1;
            self.written = None;
        }
        self.filter(state, nb);
    }

    /// The candidates within the support of the current positions, into `nb`. The support
    /// test is symmetric bit for bit (a minimum image's components change sign, `pair_h` is
    /// symmetric), so it runs once per candidate pair, by the lower particle, into the masks
    /// (in parallel over fixed blocks of particles, without a branch on the test); when no bit
    /// changed since the last update, `nb` (and its links) stay as they are. Otherwise the
    /// lists are written from the masks: an entry `j < i` of particle `i` is kept when the
    /// candidate pair its candidate entry links to is, and its link is that pair renumbered
    /// among the kept pairs of `j` (those before it in `j`'s mask).
    fn filter(&mut self, state: &State, nb: &mut Neighbours) {
        let n = state.len();
        let c = &self.candidates;
        if !c.linked() {
            // Lists `link` refused (never from a build): a rebuild, the same lists.
            *nb = Neighbours::build(state);
            if self.link {
                nb.link();
            }
            self.written = None;
            return;
        }
        // Candidate entries of particle i below it, and the first of its candidate pairs.
        let below =
            |i: usize| (c.start[i + 1] - c.start[i] - (c.upper[i + 1] - c.upper[i])) as usize;
        if self.written.is_none() {
            self.mask_start.clear();
            self.mask_start.push(0);
            let mut words = 0u64;
            for i in 0..n {
                words += (c.upper[i + 1] - c.upper[i]).div_ceil(64);
                self.mask_start.push(words);
            }
            self.mask.clear();
            self.mask.resize(words as usize, 0);
        }
        let one_h = uniform_support2(state);
        // The operands of `build`'s test: wrapped coordinates, minimum-image distances.
        let pd = state.periodic;
        let wrapped: Vec<[f64; 3]>;
        let x: &[[f64; 3]] = if pd.any() {
            wrapped = state.position.par_iter().map(|&p| pd.wrap(p)).collect();
            &wrapped
        } else {
            &state.position
        };
        let h = &state.h;
        let ms = &self.mask_start;
        let blocks = n.div_ceil(BLOCK);
        let block = |b: usize| b * BLOCK..((b + 1) * BLOCK).min(n);
        let runs = split_runs(
            &mut self.mask,
            (0..blocks).map(|b| (ms[block(b).end] - ms[block(b).start]) as usize),
        );
        let changed = runs
            .into_par_iter()
            .enumerate()
            .map(|(b, run)| {
                let base = ms[block(b).start];
                let mut changed = false;
                for i in block(b) {
                    let (xi, hi) = (x[i], h[i]);
                    let words = &mut run[(ms[i] - base) as usize..(ms[i + 1] - base) as usize];
                    let above = &c.of(i)[below(i)..];
                    for (word, chunk) in words.iter_mut().zip(above.chunks(64)) {
                        let mut bits = 0u64;
                        for (k, &j) in chunk.iter().enumerate() {
                            let s2 = one_h.unwrap_or_else(|| {
                                let s = Kernel::SUPPORT * pair_h(hi, h[j as usize]);
                                s * s
                            });
                            bits |= ((pd.dist2(xi, x[j as usize]) < s2) as u64) << k;
                        }
                        changed |= *word != bits;
                        *word = bits;
                    }
                }
                changed
            })
            .reduce(|| false, |a, b| a || b);
        let kept = self.written == Some(nb.index.len())
            && nb.start.len() == n + 1
            && nb.linked() == self.link;
        if !changed && kept {
            return;
        }
        let mask = &self.mask;
        let bits = |i: usize| &mask[ms[i] as usize..ms[i + 1] as usize];
        let bit = |w: &[u64], k: usize| (w[k / 64] >> (k % 64)) & 1 == 1;
        // For candidate entry k of particle i below it (neighbour j): the pair's bit in j's
        // mask.
        let twin = |i: usize, k: usize, j: usize| {
            (c.mirror[(c.start[i] - c.upper[i]) as usize + k] as u64 - c.upper[j]) as usize
        };
        // Entries within the support, and of them those above the particle.
        let counts: Vec<(u32, u32)> = (0..n)
            .into_par_iter()
            .map(|i| {
                let above = ones(bits(i), 0, (c.upper[i + 1] - c.upper[i]) as usize);
                let cand = c.of(i);
                let below_kept = cand[..below(i)]
                    .iter()
                    .enumerate()
                    .filter(|&(k, &j)| bit(bits(j as usize), twin(i, k, j as usize)))
                    .count() as u32;
                (below_kept + above, above)
            })
            .collect();
        let link = self.link;
        let Neighbours {
            start,
            index,
            upper,
            mirror,
        } = nb;
        start.clear();
        start.push(0);
        upper.clear();
        upper.push(0);
        let (mut entries, mut pairs) = (0u64, 0u64);
        for &(all, above) in &counts {
            entries += all as u64;
            start.push(entries);
            pairs += above as u64;
            upper.push(pairs);
        }
        index.resize(entries as usize, 0);
        mirror.resize(if link { pairs as usize } else { 0 }, 0);
        let (start, upper) = (&*start, &*upper);
        let below_entries = |i: usize| if link { start[i] - upper[i] } else { 0 };
        let index_runs = split_runs(
            index,
            (0..blocks).map(|b| (start[block(b).end] - start[block(b).start]) as usize),
        );
        let mirror_runs = split_runs(
            mirror,
            (0..blocks)
                .map(|b| (below_entries(block(b).end) - below_entries(block(b).start)) as usize),
        );
        index_runs
            .into_par_iter()
            .zip(mirror_runs)
            .enumerate()
            .for_each(|(b, (index, mirror))| {
                let (mut at, mut m) = (0, 0);
                for i in block(b) {
                    let cand = c.of(i);
                    let split = below(i);
                    for (k, &j) in cand[..split].iter().enumerate() {
                        let (jj, u) = (j as usize, twin(i, k, j as usize));
                        let w = bits(jj);
                        if bit(w, u) {
                            index[at] = j;
                            at += 1;
                            if link {
                                // The pair (j, i) among j's kept pairs.
                                mirror[m] = (upper[jj] + ones(w, 0, u) as u64) as u32;
                                m += 1;
                            }
                        }
                    }
                    let w = bits(i);
                    for (k, &j) in cand[split..].iter().enumerate() {
                        if bit(w, k) {
                            index[at] = j;
                            at += 1;
                        }
                    }
                }
            });
        if !link {
            nb.upper.clear();
        }
        self.written = Some(nb.index.len());
    }

    /// Whether a particle has moved more than `skin / 2` since the candidates were built (or
    /// there are none for these particles).
    fn stale(&self, state: &State) -> bool {
        if self.reference.len() != state.len() || self.rebuilds == 0 {
            return true;
        }
        let half = 0.5 * self.skin;
        let moved2 = state
            .position
            .par_iter()
            .zip(&self.reference)
            // A NaN position counts as moved (`f64::max` would skip it).
            .map(|(&x, &x0)| {
                let d2 = crate::setup::dist2(x, x0);
                if d2.is_nan() {
                    f64::INFINITY
                } else {
                    d2
                }
            })
            .reduce(|| 0.0, f64::max);
        moved2 > half * half
    }

    /// Bytes the candidate lists with their links, the masks and the reference positions
    /// hold.
    pub fn bytes(&self) -> usize {
        let c = &self.candidates;
        c.index.len() * 4
            + (c.start.len() + c.upper.len()) * 8
            + c.mirror.len() * 4
            + (self.mask.len() + self.mask_start.len()) * 8
            + self.reference.len() * 24
    }
}

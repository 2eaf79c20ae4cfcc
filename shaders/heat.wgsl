// heat exchange, docs/physics.md eq 11 in gather form, one thread per particle:
//   P_i = m_i c_i dT_i/dt = sum_j g_ij (T_j - T_i),
//   g_ij = -V_i V_j K_ij r^2 F_ij / (r^2 + eta^2) >= 0   (physics::heat::pair_conductance).
// g_ij is evaluated with the side of lower scene index first, so (i, j) and (j, i) get the
// same bits and sum_i P_i vanishes up to summation round-off (energy is conserved).
// CPU twin: cpu::heat (heat_exchange, Conductances, heat_exchange_precomputed).
// Rust owner: src/gpu/heat.rs. Arrays are in cell order; orig maps to scene order.

@group(0) @binding(1) var<storage, read> pos: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> mat: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> orig: array<u32>;
@group(0) @binding(5) var<storage, read> temp: array<vec2<f32>>;
@group(0) @binding(6) var<storage, read_write> power: array<f32>;
// The precomputed form's CSR: nb_start (counts, then their exclusive prefix sum), neighbour
// index and conductance per entry.
@group(1) @binding(0) var<storage, read_write> nb_start: array<u32>;
@group(1) @binding(1) var<storage, read_write> nb_index: array<u32>;
@group(1) @binding(2) var<storage, read_write> nb_g: array<f32>;
// The corrected Laplacian's setup inputs (build only): each particle's mirror view (the free
// planes it sees, setup::mirror_views), and per view two records: (lower planes x, y, z, mask
// of mirrored faces) and (upper planes, unused). The mask has bit a for the lower face of
// axis a and bit 3 + a for the upper one; all zero for the standard Laplacian.
@group(1) @binding(3) var<storage, read> view_of: array<u32>;
@group(1) @binding(4) var<storage, read> mirror: array<vec4<f32>>;

// physics::kernel::ConductivityMean::pair, K_ij.
fn mean_k(ka: f32, kb: f32) -> f32 {
    if (globals.mean == 0u) {
        return 4.0 * ka * kb / (ka + kb);
    }
    return ka + kb;
}

// r^2 of the pair if it is within the pair support 2 h_ij, else -1 (the neighbour test of
// cpu::neighbours). Symmetric to the bit: (a - b)^2 == (b - a)^2 and pair_h commutes, so
// the cheap test needs no scene-index ordering and rejects most of the 27 cells' candidates.
fn pair_r2(a: vec4<f32>, b: vec4<f32>) -> f32 {
    let d = min_image(a.xyz - b.xyz);
    let r2 = d.x * d.x + d.y * d.y + d.z * d.z;
    let h = pair_h(a.w, b.w);
    return select(-1.0, r2, r2 < 4.0 * h * h);
}

// One side of a pair (physics::heat::PairSide): scene index, V = m / rho, k, h.
struct Side {
    index: u32,
    volume: f32,
    k: f32,
    h: f32,
}

fn side(i: u32) -> Side {
    let m = mat[i];
    return Side(orig[i], m.x / m.w, m.z, pos[i].w);
}

// physics::heat::pair_conductance for a pair within the support (r2 from pair_r2), with
// every operand ordered by scene index (lo: the side of lower scene index), so (i, j) and
// (j, i) give the same bits.
fn conductance(a: Side, b: Side, r2: f32) -> f32 {
    var lo = b;
    var hi = a;
    if (a.index < b.index) {
        lo = a;
        hi = b;
    }
    let h = pair_h(lo.h, hi.h);
    let eta2 = globals.eta_over_h * globals.eta_over_h * h * h;
    let f = kernel_f(sqrt(r2), h);
    let k = mean_k(lo.k, hi.k);
    // m_i m_j / (rho_i rho_j) = V_i V_j
    return -(lo.volume * hi.volume) * k * r2 * f / (r2 + eta2);
}

// physics::heat::pair_shape: phi(r^2) = -r^2 F(r) / (r^2 + eta^2).
fn pair_shape(r2: f32, h: f32) -> f32 {
    let eta2 = globals.eta_over_h * globals.eta_over_h * h * h;
    return -r2 * kernel_f(sqrt(r2), h) / (r2 + eta2);
}

// Squared offsets along one axis: the pair's own (x), its images across the lower (y) and
// upper (z) mirror planes when mirrored, and how many there are (w).
fn axis_images(d: f32, s: f32, lo: f32, hi: f32, use_lo: bool, use_hi: bool) -> vec4<f32> {
    var n = 1u;
    var a = 0.0;
    var b = 0.0;
    if (use_lo) {
        let e = s - 2.0 * lo;
        a = e * e;
        n = 2u;
    }
    if (use_hi) {
        let e = s - 2.0 * hi;
        if (n == 1u) {
            a = e * e;
        } else {
            b = e * e;
        }
        n += 1u;
    }
    return vec4<f32>(d * d, a, b, f32(n));
}

fn pick(v: vec4<f32>, k: u32) -> f32 {
    return select(select(v.z, v.y, k == 1u), v.x, k == 0u);
}

// physics::heat::MirrorPlanes::shared: the mask of the planes both views see (same face bit,
// same plane bits). Symmetric in the two views.
fn shared_mask(va: u32, vb: u32) -> u32 {
    let la = mirror[2u * va];
    let ha = mirror[2u * va + 1u];
    let lb = mirror[2u * vb];
    let hb = mirror[2u * vb + 1u];
    var mask = u32(la.w) & u32(lb.w);
    for (var a = 0u; a < 3u; a++) {
        if (la[a] != lb[a]) {
            mask &= ~(1u << a);
        }
        if (ha[a] != hb[a]) {
            mask &= ~(8u << a);
        }
    }
    return mask;
}

// physics::heat::mirrored_shape: the pair shape summed over the pair and its images across
// the planes of `mask` in view v's records (products of reflections near edges and corners).
// |a - R b| is symmetric in a and b and so is every operation here, so both sides get the
// same bits.
fn mirrored_shape(a: vec3<f32>, b: vec3<f32>, h: f32, v: u32, mask: u32) -> f32 {
    let lo = mirror[2u * v];
    let hi = mirror[2u * v + 1u];
    let d = a - b;
    let s = a + b;
    let ox = axis_images(d.x, s.x, lo.x, hi.x, (mask & 1u) != 0u, (mask & 8u) != 0u);
    let oy = axis_images(d.y, s.y, lo.y, hi.y, (mask & 2u) != 0u, (mask & 16u) != 0u);
    let oz = axis_images(d.z, s.z, lo.z, hi.z, (mask & 4u) != 0u, (mask & 32u) != 0u);
    let support2 = 4.0 * h * h;
    var sum = 0.0;
    for (var ix = 0u; ix < u32(ox.w); ix++) {
        for (var iy = 0u; iy < u32(oy.w); iy++) {
            for (var iz = 0u; iz < u32(oz.w); iz++) {
                let r2 = pick(ox, ix) + pick(oy, iy) + pick(oz, iz);
                if (r2 < support2) {
                    sum += pair_shape(r2, h);
                }
            }
        }
    }
    return sum;
}

// The corrected Laplacian's conductance (cpu::heat::Conductances::build_corrected) for a pair
// with shared planes `mask` (read from view v, which holds them), operands ordered by scene
// index; the caller divides by c_inf.
fn conductance_mirrored(a: Side, b: Side, pa: vec3<f32>, pb: vec3<f32>, v: u32, mask: u32) -> f32 {
    var lo = b;
    var hi = a;
    var plo = pb;
    var phi = pa;
    if (a.index < b.index) {
        lo = a;
        hi = b;
        plo = pa;
        phi = pb;
    }
    let h = pair_h(lo.h, hi.h);
    return lo.volume * hi.volume * mean_k(lo.k, hi.k) * mirrored_shape(plo, phi, h, v, mask);
}

// T_j - T_i from the two-float temperatures.
fn temp_diff(i: u32, j: u32) -> f32 {
    let a = temp[i];
    let b = temp[j];
    return (b.x - a.x) + (b.y - a.y);
}

// Eq 11, the on-the-fly form: kernel recomputed for every pair from the 27 cells around i.
@compute @workgroup_size(WG)
fn exchange(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
            @builtin(local_invocation_index) lid: u32) {
    let i = thread_index(wid, nwg, lid);
    if (i >= globals.n) {
        return;
    }
    let pi = pos[i];
    let si = side(i);
    let ti = temp[i];
    var sum = 0.0;
    var walk = neighbours_of(pi.xyz);
    while (next_neighbour(&walk)) {
        let j = walk.j;
        let r2 = pair_r2(pi, pos[j]);
        if (j != i && r2 >= 0.0) {
            let tj = temp[j];
            sum += conductance(si, side(j), r2) * ((tj.x - ti.x) + (tj.y - ti.y));
        }
    }
    power[i] = sum;
}

// Neighbours per particle (CSR counts; also the mean-neighbours diagnostic).
@compute @workgroup_size(WG)
fn count(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
         @builtin(local_invocation_index) lid: u32) {
    let i = thread_index(wid, nwg, lid);
    if (i > globals.n) {
        return;
    }
    // The extra entry n makes the exclusive prefix sum end with the total.
    if (i == globals.n) {
        nb_start[i] = 0u;
        return;
    }
    let pi = pos[i];
    var k = 0u;
    var walk = neighbours_of(pi.xyz);
    while (next_neighbour(&walk)) {
        let j = walk.j;
        if (j != i && pair_r2(pi, pos[j]) >= 0.0) {
            k++;
        }
    }
    nb_start[i] = k;
}

// The precomputed form's setup: conductances of every neighbour entry, in the order the
// on-the-fly form visits them (so both forms give the same bits).
@compute @workgroup_size(WG)
fn build(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
         @builtin(local_invocation_index) lid: u32) {
    let i = thread_index(wid, nwg, lid);
    if (i >= globals.n) {
        return;
    }
    let pi = pos[i];
    let si = side(i);
    var k = nb_start[i];
    // Never past the row count (defensive: count and build use the same test).
    let end = nb_start[i + 1u];
    var walk = neighbours_of(pi.xyz);
    while (next_neighbour(&walk)) {
        let j = walk.j;
        let r2 = pair_r2(pi, pos[j]);
        if (j != i && r2 >= 0.0 && k < end) {
            let sj = side(j);
            var g = conductance(si, sj, r2);
            let vi = view_of[i];
            let mask = shared_mask(vi, view_of[j]);
            if (mask != 0u) {
                g = conductance_mirrored(si, sj, pi.xyz, pos[j].xyz, vi, mask);
            }
            nb_index[k] = j;
            // inv_c_inf is exactly 1 for the standard Laplacian: the same bits as the
            // on-the-fly form.
            nb_g[k] = g * globals.inv_c_inf;
            k++;
        }
    }
}

// Eq 11, the precomputed form: a sparse matrix-vector product over the CSR.
@compute @workgroup_size(WG)
fn exchange_precomputed(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                        @builtin(local_invocation_index) lid: u32) {
    let i = thread_index(wid, nwg, lid);
    if (i >= globals.n) {
        return;
    }
    var sum = 0.0;
    for (var k = nb_start[i]; k < nb_start[i + 1u]; k++) {
        sum += nb_g[k] * temp_diff(i, nb_index[k]);
    }
    power[i] = sum;
}

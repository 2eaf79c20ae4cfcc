// boundary: conditions and sources (docs/physics.md, "Boundary conditions and sources"), one
// dispatch per condition and step, one thread per entry (a particle of the condition's set).
// Powers mirror physics::boundary; the energy bookkeeping mirrors cpu::CpuBackend: every
// entry keeps two two-float accumulators, the heat its condition put in (xy) and its gross,
// the sum of the magnitudes (zw), summed in f64 on the host at output times. CPU twin: cpu::boundary. Rust owner: src/gpu/boundary.rs.

// One particle of a condition's set (Rust: gpu::params::Entry).
struct Entry {
    // Cell-order particle index.
    particle: u32,
    // 1 when this condition is the one holding the particle (prescribed kinds): the heat
    // that flows out of it is counted here.
    holder: u32,
    // Surface share A_i.
    area: f32,
    // Scene id: a moving scene's neighbours pass sets particle from it after each re-sort.
    id: u32,
}

@group(0) @binding(1) var<storage, read_write> temp: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read_write> power: array<f32>;
@group(0) @binding(3) var<storage, read> mat: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> entries: array<Entry>;
@group(0) @binding(5) var<storage, read_write> acc: array<vec4<f32>>;
@group(1) @binding(0) var<uniform> step: Step;

// Power conditions at the step's start time: flux, convection, radiation, source.
// Held particles have no entries here (the CPU skips them).
@compute @workgroup_size(WG)
fn add_power(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
             @builtin(local_invocation_index) lid: u32) {
    let e = thread_index(wid, nwg, lid);
    if (e >= step.count) {
        return;
    }
    let k = step.first + e;
    let ent = entries[k];
    let i = ent.particle;
    let ti = temp[i].x + temp[i].y;
    var p = 0.0;
    switch step.kind {
        // physics::boundary::flux_power, q A
        case 0u: {
            p = step.value * ent.area;
        }
        // physics::boundary::convection_power, h_c (T_inf - T) A
        case 1u: {
            p = step.coef * (step.value - ti) * ent.area;
        }
        // physics::boundary::radiation_power, eps sigma (a^4 - b^4) A, factored as
        // (a - b)(a + b)(a^2 + b^2): in f32 the difference of fourth powers cancels badly.
        case 2u: {
            let a = step.value + step.t_abs;
            let b = ti + step.t_abs;
            p = step.coef * ((a - b) * (a + b) * (a * a + b * b)) * ent.area;
        }
        // physics::boundary::source_power, Q V
        default: {
            p = step.value * (mat[i].x / mat[i].w);
        }
    }
    power[i] += p;
    let q = step.dt * p;
    let a = acc[k];
    acc[k] = vec4<f32>(df_add(a.xy, q), df_add(a.zw, abs(q)));
}

// Temperature and load-curve conditions: hold the set at T(t + dt), counting
// m c (T_new - T_old), and, for the holder, the heat that flowed out this step.
@compute @workgroup_size(WG)
fn prescribe(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
             @builtin(local_invocation_index) lid: u32) {
    let e = thread_index(wid, nwg, lid);
    if (e >= step.count) {
        return;
    }
    let k = step.first + e;
    let ent = entries[k];
    let i = ent.particle;
    let old = temp[i];
    let mc = mat[i].x * mat[i].y;
    let a = acc[k];
    let hold = mc * ((step.value - old.x) + (step.value_lo - old.y));
    var net = df_add(a.xy, hold);
    var gross = df_add(a.zw, abs(hold));
    if (ent.holder != 0u) {
        let q = step.dt * power[i];
        net = df_add(net, -q);
        gross = df_add(gross, abs(q));
    }
    acc[k] = vec4<f32>(net, gross);
    temp[i] = vec2<f32>(step.value, step.value_lo);
}

// thermal_expansion (contract "Passes" 3; PHYSICS.md "Thermo-mechanical coupling",
// *MAT_ADD_THERMAL_EXPANSION): the thermal log strain theta = integral MULT alpha(T) dT, exact
// for the piecewise-linear alpha curve (physics::material::ThermalExpansion::log_stretch).
// expansion = (theta, T_e, theta_base, T_base): theta is kept as theta_base + MULT
// integral_{T_base}^{T_e} alpha dT, the same sum as the contract's theta += integral_{T_e}^{T_{n+1}},
// evaluated in one piece because alpha depends on T only: the f32 accumulator would drop the
// per-step increments (1e-7 against theta ~ 0.3 is 3 ulps), the one-piece form cannot.
// The step's work_thermal_expansion (contract s3 "Books") goes to the particle's two-float
// book: 3 dtheta V_T (K ln(1 + p/K) + S:S/(4G)) at rho_n and theta_{n+1}, dtheta the change
// of the stored theta (so the books telescope with the strain energy that reads it).
// CPU twin: effects::thermal_expansion::cpu. Rust owner: src/effects/thermal_expansion/gpu.rs.

@group(0) @binding(2) var<storage, read> mat: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> material: array<u32>;
@group(0) @binding(6) var<storage, read> stress_diag: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read> stress_off: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read_write> expansion: array<vec4<f32>>;
@group(0) @binding(23) var<storage, read> materials: array<MotionMaterial>;
// (T, alpha) points of every material's alpha curve.
@group(0) @binding(24) var<storage, read> curve: array<vec2<f32>>;
@group(0) @binding(25) var<storage, read> temp: array<vec2<f32>>;
// Two-float sum of the particle's work_thermal_expansion so far.
@group(0) @binding(34) var<storage, read_write> expansion_work: array<vec2<f32>>;

// physics::curve::Curve::eval for the points [first, first + count), constant beyond the ends.
fn alpha_at(first: u32, count: u32, t: f32) -> f32 {
    let p0 = curve[first];
    if (count == 1u || t <= p0.x) {
        return p0.y;
    }
    let last = curve[first + count - 1u];
    if (t >= last.x) {
        return last.y;
    }
    for (var k = first + 1u; k < first + count; k++) {
        let b = curve[k];
        if (t < b.x) {
            let a = curve[k - 1u];
            return a.y + (b.y - a.y) * (t - a.x) / (b.x - a.x);
        }
    }
    return last.y;
}

// physics::curve::Curve::integral over [a, b], a <= b: trapezoids between the knots inside.
fn alpha_integral(first: u32, count: u32, a: f32, b: f32) -> f32 {
    if (count == 1u) {
        return curve[first].y * (b - a);
    }
    var sum = 0.0;
    var lo = a;
    var f_lo = alpha_at(first, count, a);
    for (var k = first; k < first + count; k++) {
        let t = curve[k].x;
        if (t > a && t < b) {
            let f = curve[k].y;
            sum += 0.5 * (f_lo + f) * (t - lo);
            lo = t;
            f_lo = f;
        }
    }
    return sum + 0.5 * (f_lo + alpha_at(first, count, b)) * (b - lo);
}

@compute @workgroup_size(WG)
fn thermal_expansion(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
                     @builtin(local_invocation_index) lid: u32) {
    let i = thread_index(wid, nwg, lid);
    if (i >= globals.n) {
        return;
    }
    let m = materials[material[i]];
    if (m.curve_count == 0u) {
        return;
    }
    let e = expansion[i];
    let tt = temp[i];
    let t = tt.x + tt.y;
    var integral = 0.0;
    if (t >= e.w) {
        integral = alpha_integral(m.curve_first, m.curve_count, e.w, t);
    } else {
        integral = -alpha_integral(m.curve_first, m.curve_count, t, e.w);
    }
    let theta = e.z + m.expansion_scale * integral;
    expansion[i] = vec4<f32>(theta, t, e.z, e.w);
    let dtheta = theta - e.x;
    if (dtheta != 0.0) {
        let mm = mat[i];
        let d = stress_diag[i].xyz;
        let o = stress_off[i].xyz;
        let w = thermal_expansion_work_of(m, rest_volume_of(m, mm.x, theta), dtheta, d, o,
                                          pressure_of(m, mm.w, theta));
        expansion_work[i] = df_add(expansion_work[i], w);
    }
}

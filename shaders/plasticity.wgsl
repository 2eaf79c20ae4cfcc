// plasticity (issue 9; contract s3 "Plasticity"; PHYSICS.md "Plasticity (J2) and
// Johnson-Cook", "Plastic work to heat"): after integrate_motion's elastic Jaumann update
// S* = S_n + dt dS/dt, the J2 radial return of physics::plasticity::radial_return in f32, line
// by line: elastic while J = sqrt(3/2 S*:S*) <= sigma_y(ep, 0, T); else d ep solves
// J - 3G d ep = sigma_y(ep + d ep, d ep / dt, T) (bilinear: closed form; Johnson-Cook: Newton
// with the analytic slope kept inside the bracket [0, (J - sigma_y(ep, 0, T)) / 3G], bisection
// when it would leave it or the slope is infinite, as physics::plasticity's
// johnson_cook_increment), S = S* sigma_y / J, ep += d ep, ep_rate = d ep / dt. Plastic work
// to heat (seed eq 13; physics::plasticity::plastic_heating): T += fwork eqheat sigma_y d ep /
// (rho c) on a heated material's particles no temperature condition holds. Books per
// particle (two-float): V sigma_y d ep and m c dT.
// CPU twin: effects::plasticity::cpu. Rust owner: src/effects/plasticity/gpu.rs.

// One material's yield law (Rust: gpu::params::PlasticMaterial).
struct PlasticMaterial {
    // 0: no yield law (elastic), 1: bilinear, 2: Johnson-Cook.
    model: u32,
    shear: f32,
    // Bilinear: sigma_y0 in a, the plastic modulus E_p in b. Johnson-Cook: A, B, n, C, m,
    // T_melt, T_room, ep_rate0.
    a: f32,
    b: f32,
    n: f32,
    c: f32,
    m: f32,
    t_melt: f32,
    t_room: f32,
    rate0: f32,
    // The specific heat when the material's plastic work heats it, else 0.
    heated_c: f32,
    // fwork * eqheat.
    heat_fraction: f32,
}

const BILINEAR: u32 = 1u;
const JOHNSON_COOK: u32 = 2u;
// The f32 twins of physics::plasticity::RETURN_ITERATIONS and RETURN_TOLERANCE: the residual
// of three f32 terms of size J carries about 3 roundings of J (eps32 = 6e-8 each), so the solve
// stops at 4 eps32 J or a bracket of 4 eps32 of its upper end; 32 iterations bound the bracket
// at 2^-32 of its start (below the f32 resolution) when Newton never helps.
const RETURN_ITERATIONS_F32: u32 = 32u;
const RETURN_TOLERANCE_F32: f32 = 2.4e-7;

@group(0) @binding(2) var<storage, read> mat: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> material: array<u32>;
@group(0) @binding(6) var<storage, read_write> stress_diag: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> stress_off: array<vec4<f32>>;
@group(0) @binding(25) var<storage, read_write> temp: array<vec2<f32>>;
@group(0) @binding(26) var<storage, read_write> escape: array<atomic<u32>, 4>;
// (ep as a two-float, ep_rate of the last step, 0).
@group(0) @binding(35) var<storage, read_write> plastic: array<vec4<f32>>;
@group(0) @binding(36) var<storage, read> plastic_materials: array<PlasticMaterial>;
@group(0) @binding(37) var<storage, read> held: array<u32>;
// Two-float (plastic work, plastic heat) of each particle, summed on the host.
@group(0) @binding(38) var<storage, read_write> plastic_books: array<vec4<f32>>;
@group(1) @binding(0) var<uniform> step: MotionStep;

// x^y as f64 powf gives it for x >= 0 (0^0 = 1, 0^y = 0 for y > 0).
fn pow0(x: f32, y: f32) -> f32 {
    if (y == 0.0) {
        return 1.0;
    }
    if (x <= 0.0) {
        return 0.0;
    }
    return pow(x, y);
}

// physics::plasticity::JohnsonCook::homologous, T* clipped to [0, 1].
fn homologous(pm: PlasticMaterial, t: f32) -> f32 {
    return clamp((t - pm.t_room) / (pm.t_melt - pm.t_room), 0.0, 1.0);
}

// JohnsonCook::factors: (A + B ep^n, 1 + C ln(max(rate / ep_rate0, 1)), 1 - T*^m).
fn jc_factors(pm: PlasticMaterial, ep: f32, rate: f32, t: f32) -> vec3<f32> {
    return vec3<f32>(pm.a + pm.b * pow0(max(ep, 0.0), pm.n),
                     1.0 + pm.c * log(max(rate / pm.rate0, 1.0)),
                     1.0 - pow0(homologous(pm, t), pm.m));
}

// physics::plasticity::Hardening::yield_stress.
fn yield_stress(pm: PlasticMaterial, ep: f32, rate: f32, t: f32) -> f32 {
    if (pm.model == BILINEAR) {
        return pm.a + pm.b * ep;
    }
    let f = jc_factors(pm, ep, rate, t);
    return f.x * f.y * f.z;
}

fn rate_of(d: f32, dt: f32) -> f32 {
    if (dt > 0.0) {
        return d / dt;
    }
    return 0.0;
}

// physics::plasticity::johnson_cook_increment: the root of J - 3G d - sigma_y(ep + d, d/dt, T).
fn johnson_cook_increment(pm: PlasticMaterial, j: f32, ep: f32, dt: f32, t: f32,
                          static_yield: f32) -> f32 {
    let g3 = 3.0 * pm.shear;
    var lo = 0.0;
    var hi = (j - static_yield) / g3;
    var d = hi;
    for (var k = 0u; k < RETURN_ITERATIONS_F32; k++) {
        let q = rate_of(d, dt);
        let fac = jc_factors(pm, ep + d, q, t);
        let f = j - g3 * d - fac.x * fac.y * fac.z;
        if (abs(f) <= RETURN_TOLERANCE_F32 * j) {
            break;
        }
        if (f > 0.0) {
            lo = d;
        } else {
            hi = d;
        }
        if (hi - lo <= RETURN_TOLERANCE_F32 * hi) {
            break;
        }
        // d/dd of (A + B e^n): B n e^(n-1), infinite at e = 0 for n < 1 (bisect there); of the
        // rate factor: C / d while d / dt > ep_rate0, 0 on the plateau.
        let e = ep + d;
        var finite = true;
        var dstrain = 0.0;
        if (pm.n != 0.0 && pm.b != 0.0) {
            if (e <= 0.0 && pm.n < 1.0) {
                finite = false;
            } else {
                dstrain = pm.b * pm.n * pow0(e, pm.n - 1.0);
            }
        }
        var drate = 0.0;
        if (dt > 0.0 && q > pm.rate0) {
            drate = pm.c / d;
        }
        let slope = -g3 - fac.z * (dstrain * fac.y + fac.x * drate);
        let newton = d - f / slope;
        if (finite && !not_finite(slope) && newton > lo && newton < hi) {
            d = newton;
        } else {
            d = 0.5 * (lo + hi);
        }
    }
    return d;
}

@compute @workgroup_size(WG)
fn plasticity(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
              @builtin(local_invocation_index) lid: u32) {
    let i = thread_index(wid, nwg, lid);
    if (i >= globals.n || atomicLoad(&escape[0]) != NO_STEP) {
        return;
    }
    let pm = plastic_materials[material[i]];
    if (pm.model != BILINEAR && pm.model != JOHNSON_COOK) {
        return;
    }
    let dt = step.dt;
    let pl = plastic[i];
    let ep = pl.x + pl.y;
    let t = temp[i].x + temp[i].y;
    let sd = stress_diag[i].xyz;
    let so = stress_off[i].xyz;
    // physics::material::von_mises: sqrt(3/2 S:S), S:S = sum diagonal^2 + 2 sum off^2.
    let j = sqrt(1.5 * (dot(sd, sd) + 2.0 * dot(so, so)));
    let static_yield = yield_stress(pm, ep, 0.0, t);
    if (j <= static_yield) {
        plastic[i] = vec4<f32>(pl.xy, 0.0, 0.0);
        return;
    }
    var dep: f32;
    if (pm.model == BILINEAR) {
        dep = (j - static_yield) / (3.0 * pm.shear + pm.b);
    } else {
        dep = johnson_cook_increment(pm, j, ep, dt, t, static_yield);
    }
    let rate = rate_of(dep, dt);
    let sigma_y = yield_stress(pm, ep + dep, rate, t);
    let scale = sigma_y / j;
    stress_diag[i] = vec4<f32>(sd * scale, 0.0);
    stress_off[i] = vec4<f32>(so * scale, 0.0);
    plastic[i] = vec4<f32>(df_add(pl.xy, dep), rate, 0.0);
    let work_density = sigma_y * dep;
    let m = mat[i].x;
    let rho = mat[i].w;
    var heat = 0.0;
    if (pm.heated_c > 0.0 && held[i] == 0u) {
        let dtemp = pm.heat_fraction * work_density / (rho * pm.heated_c);
        temp[i] = df_add(temp[i], dtemp);
        heat = m * pm.heated_c * dtemp;
    }
    let b = plastic_books[i];
    plastic_books[i] = vec4<f32>(df_add(b.xy, m / rho * work_density), df_add(b.zw, heat));
}

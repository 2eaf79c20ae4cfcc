// rigid_wall (issue 9; LS-DYNA *RIGIDWALL_PLANAR; docs/physics.md "Rigid planar wall"): after
// integrate_velocity's kick (and its velocity conditions), before velocity_gradient, the
// contact map of physics::wall::RigidWall::contact for each wall in scene order: a particle
// at x_n whose drift x_n + dt v would cross the plane gets the normal velocity that lands it
// on the plane, v_n <- -d_n / dt (d_n = max(0, (x_n - p) . n)), and Coulomb friction on the
// tangential part, v_t <- v_t max(0, 1 - mu j_n / |v_t|), j_n = v_n' - v_n. Books per
// particle (two-float, summed on the host): the impulse m (v_after - v_before) and the work
// m (v_after - v_before) . (v_after + v_n) / 2 at the step's mean velocity, v_n = v_before -
// dt a_n the velocity before the kick (effects::rigid_wall::cpu::CpuWalls::step).
// CPU twin: effects::rigid_wall::cpu. Rust owner: src/effects/rigid_wall/gpu.rs.

// One wall (Rust: gpu::params::WallPlane): a point of the plane in the device frame and the
// unit normal towards the body, Coulomb's mu.
struct WallPlane {
    point_x: f32,
    point_y: f32,
    point_z: f32,
    friction: f32,
    normal_x: f32,
    normal_y: f32,
    normal_z: f32,
    _pad0: u32,
}

@group(0) @binding(1) var<storage, read> pos: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> mat: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> vel: array<vec4<f32>>;
@group(0) @binding(19) var<storage, read> acc: array<vec4<f32>>;
@group(0) @binding(26) var<storage, read_write> escape: array<atomic<u32>, 4>;
@group(0) @binding(39) var<storage, read> walls: array<WallPlane>;
// Per particle two vec4, two-float each: (work, impulse x), (impulse y, impulse z).
@group(0) @binding(40) var<storage, read_write> wall_books: array<vec4<f32>>;
@group(1) @binding(0) var<uniform> step: MotionStep;

@compute @workgroup_size(WG)
fn rigid_wall(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
              @builtin(local_invocation_index) lid: u32) {
    let i = thread_index(wid, nwg, lid);
    if (i >= globals.n || atomicLoad(&escape[0]) != NO_STEP) {
        return;
    }
    let dt = step.dt;
    let x = pos[i].xyz;
    let before = vel[i].xyz;
    var v = before;
    for (var w = 0u; w < arrayLength(&walls); w++) {
        let wall = walls[w];
        let n = vec3<f32>(wall.normal_x, wall.normal_y, wall.normal_z);
        let p = vec3<f32>(wall.point_x, wall.point_y, wall.point_z);
        let d = max(dot(x - p, n), 0.0);
        let vn = dot(v, n);
        if (d + dt * vn >= 0.0) {
            continue;
        }
        let vn_wall = -d / dt;
        let jn = vn_wall - vn;
        let vt = v - vn * n;
        let speed_t = length(vt);
        var keep = 0.0;
        if (speed_t > 0.0) {
            keep = max(1.0 - wall.friction * jn / speed_t, 0.0);
        }
        v = vn_wall * n + keep * vt;
    }
    if (all(v == before)) {
        return;
    }
    vel[i] = vec4<f32>(v, vel[i].w);
    let m = mat[i].x;
    let dv = v - before;
    let old = before - dt * acc[i].xyz;
    let j = m * dv;
    let b0 = wall_books[2u * i];
    let b1 = wall_books[2u * i + 1u];
    wall_books[2u * i] = vec4<f32>(df_add(b0.xy, dot(j, 0.5 * (v + old))), df_add(b0.zw, j.x));
    wall_books[2u * i + 1u] = vec4<f32>(df_add(b1.xy, j.y), df_add(b1.zw, j.z));
}

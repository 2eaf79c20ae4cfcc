// The isotherm field: each particle's normalised temperature splatted as a sphere `params.y`
// times its radius (1.5: the splats cover the gaps between lattice neighbours, so the field
// is continuous across a face and isotherms do not break between discs), with its own depth
// buffer so only the front surface counts. Read by render_composite.wgsl.

// Mirrors `render::pipeline::CameraUniform` (112 bytes), as in render_particles.wgsl.
struct Camera {
    view_proj: mat4x4<f32>,
    // World-space camera axes (xyz; w unused), for the billboards.
    right: vec4<f32>,
    up: vec4<f32>,
    // x: depth (0..1) per world unit towards the viewer; y: radius scale of the field
    // pass (render_field.wgsl); z: 1 to fill the gaps between spheres (axis and slice
    // views, render_particles.wgsl); w: padding.
    params: vec4<f32>,
}

@group(0) @binding(0) var<uniform> camera: Camera;

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    // Position within the quad, -1..1 on both axes.
    @location(0) corner: vec2<f32>,
    @location(1) @interpolate(flat) value: f32,
    // The sphere's radius in depth units.
    @location(2) @interpolate(flat) depth_radius: f32,
}

@vertex
fn vs_main(
    @builtin(vertex_index) vertex: u32,
    @location(0) position: vec3<f32>,
    @location(1) radius: f32,
    @location(2) value: f32,
) -> VsOut {
    // Triangle strip: (-1,-1), (1,-1), (-1,1), (1,1).
    let corner = vec2<f32>(f32(vertex & 1u) * 2.0 - 1.0, f32(vertex >> 1u) * 2.0 - 1.0);
    let r = radius * camera.params.y;
    let world = position + (camera.right.xyz * corner.x + camera.up.xyz * corner.y) * r;
    var out: VsOut;
    out.clip = camera.view_proj * vec4<f32>(world, 1.0);
    out.corner = corner;
    out.value = value;
    out.depth_radius = r * camera.params.x;
    return out;
}

struct FsOut {
    // x: normalised temperature; y: 1 where a particle covers the pixel.
    @location(0) field: vec2<f32>,
    @builtin(frag_depth) depth: f32,
}

@fragment
fn fs_main(in: VsOut) -> FsOut {
    let r2 = dot(in.corner, in.corner);
    if r2 > 1.0 {
        discard;
    }
    let nz = sqrt(1.0 - r2);
    var out: FsOut;
    out.field = vec2<f32>(in.value, 1.0);
    out.depth = in.clip.z - in.depth_radius * nz;
    return out;
}

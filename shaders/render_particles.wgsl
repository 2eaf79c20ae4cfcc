// Particles as shaded spheres: one camera-facing quad per particle (instanced), coloured by
// its normalised temperature through the colormap table. In axis and slice views
// (`params.z` = 1) the quad's corners outside the sphere (the rest of the particle's lattice
// cell) are filled flat with the
// particle's colour at a depth behind the spheres of the two nearest layers, so the gaps a
// square lattice leaves between touching spheres (a white grid in axis and slice views) show
// the field, not the background, while a sphere anywhere in front still wins.

// Mirrors `render::pipeline::CameraUniform` (112 bytes).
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

// Mirrors `render::pipeline::LutUniform`: 256 RGB entries in 0..1 (w unused).
struct Lut {
    colours: array<vec4<f32>, 256>,
}

// Brightness of the gap fill between spheres (a sphere's shade half-way to its rim).
const FILL_SHADE: f32 = 0.75;

@group(0) @binding(0) var<uniform> camera: Camera;
@group(0) @binding(1) var<uniform> lut: Lut;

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
    let world = position + (camera.right.xyz * corner.x + camera.up.xyz * corner.y) * radius;
    var out: VsOut;
    out.clip = camera.view_proj * vec4<f32>(world, 1.0);
    out.corner = corner;
    out.value = value;
    out.depth_radius = radius * camera.params.x;
    return out;
}

struct FsOut {
    @location(0) colour: vec4<f32>,
    @builtin(frag_depth) depth: f32,
}

@fragment
fn fs_main(in: VsOut) -> FsOut {
    let r2 = dot(in.corner, in.corner);
    // Nearest entry, as `Colormap::index` rounds.
    let index = u32(clamp(in.value, 0.0, 1.0) * 255.0 + 0.5);
    var out: FsOut;
    if r2 > 1.0 && camera.params.z < 0.5 {
        discard;
    }
    if r2 > 1.0 {
        // Gap fill: the shade of a sphere's rim region, three radii behind its centre.
        out.colour = vec4<f32>(lut.colours[index].rgb * FILL_SHADE, 1.0);
        out.depth = min(in.clip.z + 3.0 * in.depth_radius, 0.9999999);
        return out;
    }
    let nz = sqrt(1.0 - r2);
    // Light from the viewer: the sphere's centre shows the colormap's colour unchanged.
    let shade = 0.35 + 0.65 * nz;
    out.colour = vec4<f32>(lut.colours[index].rgb * shade, 1.0);
    out.depth = in.clip.z - in.depth_radius * nz;
    return out;
}

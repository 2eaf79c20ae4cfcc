// Full-screen pass: copies the particle colours and draws isotherm lines where the
// normalised temperature crosses a level between a pixel and one of its four neighbours
// (both covered by particles), so lines follow the field, not the particles' outlines.

// Mirrors `render::pipeline::ContourUniform` (96 bytes).
struct Contours {
    // Up to 16 normalised levels, four per vec4.
    levels: array<vec4<f32>, 4>,
    count: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
    // Line colour (rgb, w unused); over dark colours lines are drawn in white instead.
    line: vec4<f32>,
}

@group(0) @binding(0) var colour_tex: texture_2d<f32>;
@group(0) @binding(1) var field_tex: texture_2d<f32>;
@group(0) @binding(2) var<uniform> contours: Contours;

@vertex
fn vs_main(@builtin(vertex_index) vertex: u32) -> @builtin(position) vec4<f32> {
    // One triangle covering the screen.
    let uv = vec2<f32>(f32((vertex << 1u) & 2u), f32(vertex & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

fn level(k: u32) -> f32 {
    return contours.levels[k / 4u][k % 4u];
}

fn crosses(here: vec2<f32>, there: vec2<f32>, l: f32) -> bool {
    return there.y > 0.5 && ((here.x >= l) != (there.x >= l));
}

@fragment
fn fs_main(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let p = vec2<i32>(pos.xy);
    let colour = textureLoad(colour_tex, p, 0);
    let f = textureLoad(field_tex, p, 0).xy;
    if f.y < 0.5 || contours.count == 0u {
        return colour;
    }
    let last = vec2<i32>(textureDimensions(field_tex)) - vec2<i32>(1, 1);
    let e = textureLoad(field_tex, min(p + vec2<i32>(1, 0), last), 0).xy;
    let w = textureLoad(field_tex, max(p - vec2<i32>(1, 0), vec2<i32>(0, 0)), 0).xy;
    let n = textureLoad(field_tex, max(p - vec2<i32>(0, 1), vec2<i32>(0, 0)), 0).xy;
    let s = textureLoad(field_tex, min(p + vec2<i32>(0, 1), last), 0).xy;
    for (var k = 0u; k < min(contours.count, 16u); k = k + 1u) {
        let l = level(k);
        if crosses(f, e, l) || crosses(f, w, l) || crosses(f, n, l) || crosses(f, s, l) {
            let luminance = dot(colour.rgb, vec3<f32>(0.2126, 0.7152, 0.0722));
            return select(vec4<f32>(contours.line.rgb, 1.0), vec4<f32>(1.0), luminance < 0.25);
        }
    }
    return colour;
}

// The declarations every map shader shares: the camera's uniform, the target's encoding, world to
// pixel to clip space, the quad corners of instanced primitives, coverage and premultiplied output.
// Composed ahead of each shader when its pipeline is built (`render::shader::compose`), so it is
// written once; tests/shaders.rs validates every composition with naga.

struct Globals {
    center: vec2<f32>,
    size_px: vec2<f32>,
    pixels_per_metre: f32,
    _pad0: u32,
    _pad: vec2<u32>,
};

@group(0) @binding(0) var<uniform> globals: Globals;

// Whether the target is an `*Srgb` format, set per pipeline (src/render/mod.rs). A pipeline constant
// rather than a uniform, so the branch round the three `pow`s of the sRGB decode is compiled away
// instead of evaluated for every pixel.
override SRGB_TARGET: bool = false;

// World metres (y up) to pixels (origin top-left, y down); same formula as Camera::world_to_pixel.
fn world_to_px(p: vec2<f32>) -> vec2<f32> {
    return vec2<f32>(
        (p.x - globals.center.x) * globals.pixels_per_metre + globals.size_px.x * 0.5,
        (globals.center.y - p.y) * globals.pixels_per_metre + globals.size_px.y * 0.5,
    );
}

fn px_to_clip(q: vec2<f32>) -> vec4<f32> {
    return vec4<f32>(q.x / globals.size_px.x * 2.0 - 1.0, 1.0 - q.y / globals.size_px.y * 2.0, 0.0, 1.0);
}

// Corner of a unit quad drawn as a 4-vertex triangle strip: (-1,-1), (1,-1), (-1,1), (1,1).
fn quad_corner(vi: u32) -> vec2<f32> {
    return vec2<f32>(f32(vi & 1u) * 2.0 - 1.0, f32((vi >> 1u) & 1u) * 2.0 - 1.0);
}

// Coverage of a pixel whose centre is `d` pixels outside an edge: a 1 px linear ramp.
fn coverage(d: f32) -> f32 {
    return clamp(0.5 - d, 0.0, 1.0);
}

// Straight-alpha sRGB colour times coverage, as premultiplied output in the target's encoding.
fn premultiplied(c: vec4<f32>, cov: f32) -> vec4<f32> {
    return finish(vec4<f32>(c.rgb * c.a, c.a) * cov);
}

// `a` over `b`, both premultiplied.
fn over(a: vec4<f32>, b: vec4<f32>) -> vec4<f32> {
    return a + b * (1.0 - a.a);
}

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    let lo = c / 12.92;
    let hi = pow((c + vec3<f32>(0.055)) / 1.055, vec3<f32>(2.4));
    return select(hi, lo, c <= vec3<f32>(0.04045));
}

// Premultiplied sRGB-space colour to what the target stores: unchanged for Unorm targets; for Srgb
// targets decoded to linear so the hardware's encoding gives the scene's bytes back.
fn finish(c: vec4<f32>) -> vec4<f32> {
    if !SRGB_TARGET || c.a <= 0.0 {
        return c;
    }
    return vec4<f32>(srgb_to_linear(c.rgb / c.a) * c.a, c.a);
}

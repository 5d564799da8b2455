// Robot glyphs: instanced quads shaded by SDFs in the robot's frame (see src/render/robot.rs).

struct Globals {
    center: vec2<f32>,
    size_px: vec2<f32>,
    pixels_per_metre: f32,
    _pad0: u32,
    _pad: vec2<u32>,
};

@group(0) @binding(0) var<uniform> globals: Globals;

// Whether the target is an `*Srgb` format, set per pipeline (src/render/mod.rs). A constant rather than
// a uniform: a software rasteriser (llvmpipe) evaluates a branch on a uniform for every pixel, here the
// three `pow`s of the sRGB decode, where a constant's branch is compiled away.
override SRGB_TARGET: bool = false;

// How far a quad reaches past the pixels its shape can shade: coverage is 0 from half a pixel past the
// shape's edge on, and llvmpipe snaps vertices to 1/256 px, so 1/64 px more keeps every shaded pixel
// centre inside. The pixels are those of any wider quad; a software rasteriser shades fewer of them.
const QUAD_MARGIN: f32 = 0.515625;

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

struct VsOut {
    @builtin(position) position: vec4<f32>,
    @location(0) @interpolate(flat) center: vec2<f32>,
    // Unit forward vector in pixel space (y down).
    @location(1) @interpolate(flat) forward: vec2<f32>,
    @location(2) @interpolate(flat) radius: f32,
    @location(3) @interpolate(flat) body: vec4<f32>,
    @location(4) @interpolate(flat) detail: vec4<f32>,
};

@vertex
fn vs_main(
    @builtin(vertex_index) vi: u32,
    @location(0) center: vec2<f32>,
    @location(1) heading: f32,
    @location(2) radius_m: f32,
    @location(3) body: vec4<f32>,
    @location(4) detail: vec4<f32>,
) -> VsOut {
    let c = world_to_px(center);
    let r = radius_m * globals.pixels_per_metre;
    var out: VsOut;
    out.position = px_to_clip(c + quad_corner(vi) * (r + QUAD_MARGIN));
    out.center = c;
    // World y up -> pixel y down flips the sine.
    out.forward = vec2<f32>(cos(heading), -sin(heading));
    out.radius = r;
    out.body = body;
    out.detail = detail;
    return out;
}

fn sd_box(p: vec2<f32>, half: vec2<f32>) -> f32 {
    let q = abs(p) - half;
    return length(max(q, vec2<f32>(0.0))) + min(max(q.x, q.y), 0.0);
}

fn sd_segment(p: vec2<f32>, a: vec2<f32>, b: vec2<f32>) -> f32 {
    let ab = b - a;
    let h = clamp(dot(p - a, ab) / max(dot(ab, ab), 1e-12), 0.0, 1.0);
    return length(p - a - ab * h);
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    let rel = in.position.xy - in.center;
    let r = in.radius;
    let d_body = length(rel) - r;
    let cov = coverage(d_body);
    if cov <= 0.0 {
        discard;
    }
    // Robot frame: x forward, y to the robot's left (pixel space is y down, so left is (f.y, -f.x)).
    let f = in.forward;
    let q = vec2<f32>(dot(rel, f), dot(rel, vec2<f32>(f.y, -f.x)));

    let outline_w = max(1.0, 0.08 * r);
    let d_ring = abs(length(q) - (r - outline_w * 0.5)) - outline_w * 0.5;
    let wheel_half = vec2<f32>(0.38 * r, 0.13 * r);
    let wheel_round = min(0.05 * r, wheel_half.y);
    let wheel_offset = 0.72 * r;
    let d_wheels = min(
        sd_box(q - vec2<f32>(0.0, wheel_offset), wheel_half - vec2<f32>(wheel_round)) - wheel_round,
        sd_box(q + vec2<f32>(0.0, wheel_offset), wheel_half - vec2<f32>(wheel_round)) - wheel_round,
    );
    let tick_half = max(0.5, 0.06 * r);
    let d_tick = sd_segment(q, vec2<f32>(0.3 * r, 0.0), vec2<f32>(0.9 * r - tick_half, 0.0)) - tick_half;
    let d_detail = min(d_ring, min(d_wheels, d_tick));

    let body = vec4<f32>(in.body.rgb * in.body.a, in.body.a);
    let detail = vec4<f32>(in.detail.rgb * in.detail.a, in.detail.a) * coverage(d_detail);
    return finish(over(detail, body) * cov);
}

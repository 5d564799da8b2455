// Markers: instanced quads shaded by one of four SDFs (see src/render/marker.rs).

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

// How far the quad reaches past `reach` (see vs_main): shaded pixels lie within 0.71 px of it, and
// llvmpipe snaps vertices to 1/256 px, so 0.75 px keeps every shaded pixel centre inside. The pixels are
// those of any wider quad; a software rasteriser shades fewer of them.
const QUAD_MARGIN: f32 = 0.75;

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
    // The shape as a rounded box in a frame folded by its symmetry (see fs_main): the box's half
    // extent, its rounding radius, and whether the frame is turned by 45 degrees (1) or not (0).
    @location(1) @interpolate(flat) extent: vec2<f32>,
    @location(2) @interpolate(flat) rounding: f32,
    @location(3) @interpolate(flat) turned: u32,
    @location(4) @interpolate(flat) color: vec4<f32>,
};

@vertex
fn vs_main(
    @builtin(vertex_index) vi: u32,
    @location(0) pos: vec2<f32>,
    @location(1) size_px: f32,
    @location(2) kind: u32,
    @location(3) color: vec4<f32>,
) -> VsOut {
    let c = world_to_px(pos);
    let h = size_px * 0.5;
    // The cross: an X of two capsules along the diagonals, stroke size/5 (at least 1.5 px) wide,
    // their ends' centres at (+-k, +-k), k = (h - stroke) / sqrt(2), so the whole X lies inside the
    // circle of radius h. In the frame turned by 45 degrees each capsule lies along an axis and
    // reaches |h - stroke| from the centre.
    let stroke = max(1.5, 0.4 * h) * 0.5;
    // How far along an axis the shape reaches from its centre: `h` for every kind but the cross,
    // whose capsules reach |k| + stroke, more than `h` only for markers under about 2 px. Shaded
    // pixels lie within half a pixel of that (0.71 px for the diamond: its edge's distance is scaled
    // by 1/sqrt(2)); the quad spans QUAD_MARGIN more. Every pixel outside the quad would have been
    // discarded: the pixels are the same as with a wider quad, and a software rasteriser shades
    // fewer of them (11.5 px across for a 10 px marker, against 12 with a pixel of margin).
    var reach = h;
    var out: VsOut;
    switch kind {
        case 1u: {
            out.extent = vec2<f32>(abs(h - stroke), 0.0);
            out.rounding = stroke;
            out.turned = 1u;
            reach = max(h, abs(h - stroke) * 0.70710678 + stroke);
        }
        case 2u: {
            // The diamond (an L1 ball): a half-plane h / sqrt(2) from the centre in the turned
            // frame; the box's second extent is out of any quad's reach.
            out.extent = vec2<f32>(h * 0.70710678, 1e6);
            out.rounding = 0.0;
            out.turned = 1u;
        }
        case 3u: {
            out.extent = vec2<f32>(0.8 * h);
            out.rounding = 0.0;
            out.turned = 0u;
        }
        default: {
            // The dot: a box of no extent rounded by h.
            out.extent = vec2<f32>(0.0);
            out.rounding = h;
            out.turned = 0u;
        }
    }
    out.position = px_to_clip(c + quad_corner(vi) * (reach + QUAD_MARGIN));
    out.center = c;
    out.color = color;
    return out;
}

// One SDF for every kind, without branches: a software rasteriser (llvmpipe) runs every arm of a
// branch on a varying for every pixel, and the four separate SDFs (two segment distances for the
// cross) cost it more than the rest of the shader. All four shapes are symmetric about both axes, so
// the pixel is folded into the first quadrant; the cross and the diamond are also symmetric about
// the diagonals and are measured in the frame turned by 45 degrees, folded again (u >= v there), where
// the cross's nearer capsule lies along u and the diamond's nearer edge is the line u = h / sqrt(2).
@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    let r = abs(in.position.xy - in.center);
    let t = vec2<f32>((r.x + r.y) * 0.70710678, abs(r.x - r.y) * 0.70710678);
    let p = select(r, t, in.turned != 0u);
    let b = p - in.extent;
    let d = length(max(b, vec2<f32>(0.0))) + min(max(b.x, b.y), 0.0) - in.rounding;
    let cov = coverage(d);
    if cov <= 0.0 {
        discard;
    }
    return premultiplied(in.color, cov);
}

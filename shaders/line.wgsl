// Round-capped segments: instanced quads shaded by a capsule SDF (see src/render/line.rs).

// How far a quad reaches past the pixels its shape can shade: coverage is 0 from half a pixel past the
// shape's edge on, and a rasteriser snaps vertices to its sub-pixel grid (1/256 px at 8 sub-pixel bits),
// so 1/64 px more keeps every shaded pixel centre inside. The pixels are those of any wider quad; a software rasteriser shades fewer of them.
const QUAD_MARGIN: f32 = 0.515625;

struct VsOut {
    @builtin(position) position: vec4<f32>,
    @location(0) @interpolate(flat) a: vec2<f32>,
    @location(1) @interpolate(flat) b: vec2<f32>,
    @location(2) @interpolate(flat) half_width: f32,
    @location(3) @interpolate(flat) color: vec4<f32>,
};

@vertex
fn vs_main(
    @builtin(vertex_index) vi: u32,
    @location(0) a: vec2<f32>,
    @location(1) b: vec2<f32>,
    @location(2) width_px: f32,
    @location(3) color: vec4<f32>,
) -> VsOut {
    let pa = world_to_px(a);
    let pb = world_to_px(b);
    // Sub-pixel lines: draw 1 px wide, fade by the width.
    let half_width = max(width_px, 1.0) * 0.5;
    let alpha = color.a * clamp(width_px, 0.0, 1.0);
    let len = length(pb - pa);
    var dir = vec2<f32>(1.0, 0.0);
    if len > 1e-6 {
        dir = (pb - pa) / len;
    }
    let normal = vec2<f32>(-dir.y, dir.x);
    let ext = half_width + QUAD_MARGIN;
    let corner = quad_corner(vi);
    let along = select(-ext, len + ext, corner.x > 0.0);
    let p = pa + dir * along + normal * (corner.y * ext);

    var out: VsOut;
    out.position = px_to_clip(p);
    out.a = pa;
    out.b = pb;
    out.half_width = half_width;
    out.color = vec4<f32>(color.rgb, alpha);
    return out;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    let p = in.position.xy;
    let ab = in.b - in.a;
    let h = clamp(dot(p - in.a, ab) / max(dot(ab, ab), 1e-12), 0.0, 1.0);
    let d = length(p - in.a - ab * h) - in.half_width;
    let cov = coverage(d);
    if cov <= 0.0 {
        discard;
    }
    return premultiplied(in.color, cov);
}

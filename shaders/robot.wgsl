// Robot glyphs: instanced quads shaded by SDFs in the robot's frame (see src/render/robot.rs).

// How far a quad reaches past the pixels its shape can shade: coverage is 0 from half a pixel past the
// shape's edge on, and a rasteriser snaps vertices to its sub-pixel grid (1/256 px at 8 sub-pixel bits),
// so 1/64 px more keeps every shaded pixel centre inside. The pixels are those of any wider quad; a software rasteriser shades fewer of them.
const QUAD_MARGIN: f32 = 0.515625;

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

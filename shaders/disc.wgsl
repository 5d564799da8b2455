// Discs and rings: instanced quads shaded by a circle SDF (see src/render/disc.rs).

// How far a quad reaches past the pixels its shape can shade: coverage is 0 from half a pixel past the
// shape's edge on, and a rasteriser snaps vertices to its sub-pixel grid (1/256 px at 8 sub-pixel bits),
// so 1/64 px more keeps every shaded pixel centre inside. The pixels are those of any wider quad; a software rasteriser shades fewer of them.
const QUAD_MARGIN: f32 = 0.515625;

struct VsOut {
    @builtin(position) position: vec4<f32>,
    @location(0) @interpolate(flat) center: vec2<f32>,
    @location(1) @interpolate(flat) radius: f32,
    @location(2) @interpolate(flat) outline_px: f32,
    @location(3) @interpolate(flat) fill: vec4<f32>,
    @location(4) @interpolate(flat) outline: vec4<f32>,
};

@vertex
fn vs_main(
    @builtin(vertex_index) vi: u32,
    @location(0) center: vec2<f32>,
    @location(1) radius_m: f32,
    @location(2) outline_px: f32,
    @location(3) fill: vec4<f32>,
    @location(4) outline: vec4<f32>,
) -> VsOut {
    let c = world_to_px(center);
    let r = radius_m * globals.pixels_per_metre;
    var out: VsOut;
    out.position = px_to_clip(c + quad_corner(vi) * (r + QUAD_MARGIN));
    out.center = c;
    out.radius = r;
    out.outline_px = outline_px;
    out.fill = fill;
    out.outline = outline;
    return out;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    let d = length(in.position.xy - in.center) - in.radius;
    let cov = coverage(d);
    if cov <= 0.0 {
        discard;
    }
    var inner = 1.0;
    if in.outline_px > 0.0 {
        inner = coverage(d + in.outline_px);
    }
    let fill = vec4<f32>(in.fill.rgb * in.fill.a, in.fill.a);
    let outline = vec4<f32>(in.outline.rgb * in.outline.a, in.outline.a);
    return finish(mix(outline, fill, inner) * cov);
}

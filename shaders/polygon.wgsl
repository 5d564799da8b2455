// Filled polygons: CPU-triangulated fill plus a 1 px feather strip (see src/render/polygon.rs).

struct VsOut {
    @builtin(position) position: vec4<f32>,
    @location(0) coverage: f32,
    @location(1) @interpolate(flat) color: vec4<f32>,
};

@vertex
fn vs_main(
    @location(0) pos: vec2<f32>,
    @location(1) offset: vec2<f32>,
    @location(2) coverage: f32,
    @location(3) color: vec4<f32>,
) -> VsOut {
    // `offset` is in pixels along world axes (y up); pixel space is y down.
    let p = world_to_px(pos) + vec2<f32>(offset.x, -offset.y);
    var out: VsOut;
    out.position = px_to_clip(p);
    out.coverage = coverage;
    out.color = color;
    return out;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    return premultiplied(in.color, clamp(in.coverage, 0.0, 1.0));
}

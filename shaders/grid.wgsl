// Grid lines and axes: instanced quads across the view shaded by distance to the line (see src/render/grid.rs).

struct VsOut {
    @builtin(position) position: vec4<f32>,
    // Pixel coordinate of the line (x for a vertical line, y for a horizontal one).
    @location(0) @interpolate(flat) at_px: f32,
    @location(1) @interpolate(flat) vertical: u32,
    @location(2) @interpolate(flat) half_width: f32,
    @location(3) @interpolate(flat) color: vec4<f32>,
};

@vertex
fn vs_main(
    @builtin(vertex_index) vi: u32,
    @location(0) value_m: f32,
    @location(1) vertical: u32,
    @location(2) half_width_px: f32,
    @location(3) color: vec4<f32>,
) -> VsOut {
    let on_screen = world_to_px(vec2<f32>(value_m, value_m));
    let corner = quad_corner(vi);
    // Coverage is 0 from half a pixel past the edge on, so the quad stops there.
    let ext = half_width_px + 0.5;
    var p: vec2<f32>;
    var at_px: f32;
    if vertical != 0u {
        at_px = on_screen.x;
        p = vec2<f32>(at_px + corner.x * ext, (corner.y * 0.5 + 0.5) * globals.size_px.y);
    } else {
        at_px = on_screen.y;
        p = vec2<f32>((corner.x * 0.5 + 0.5) * globals.size_px.x, at_px + corner.y * ext);
    }
    var out: VsOut;
    out.position = px_to_clip(p);
    out.at_px = at_px;
    out.vertical = vertical;
    out.half_width = half_width_px;
    out.color = color;
    return out;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    let along = select(in.position.y, in.position.x, in.vertical != 0u);
    let cov = coverage(abs(along - in.at_px) - in.half_width);
    if cov <= 0.0 {
        discard;
    }
    return premultiplied(in.color, cov);
}

// Markers: instanced quads shaded by one of four SDFs (see src/render/marker.rs).

// How far the quad reaches past `reach` (see vs_main): shaded pixels lie within 0.71 px of it, and a
// rasteriser snaps vertices to its sub-pixel grid (1/256 px at 8 sub-pixel bits), so 0.75 px keeps every
// shaded pixel centre inside. The pixels are
// those of any wider quad; a software rasteriser shades fewer of them.
const QUAD_MARGIN: f32 = 0.75;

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

// One SDF for every kind, without branches: a software rasteriser runs every arm of a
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

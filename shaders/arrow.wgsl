// Arrows: instanced quads shaded by a shaft capsule and a head triangle SDF (see src/render/arrow.rs).

struct VsOut {
    @builtin(position) position: vec4<f32>,
    @location(0) @interpolate(flat) from_px: vec2<f32>,
    // Unit direction from -> to, pixels.
    @location(1) @interpolate(flat) dir: vec2<f32>,
    // (length, shaft half-width, head length, head half-width), pixels.
    @location(2) @interpolate(flat) dims: vec4<f32>,
    @location(3) @interpolate(flat) color: vec4<f32>,
};

@vertex
fn vs_main(
    @builtin(vertex_index) vi: u32,
    @location(0) tail: vec2<f32>,
    @location(1) tip: vec2<f32>,
    @location(2) width_px: f32,
    @location(3) color: vec4<f32>,
) -> VsOut {
    let pa = world_to_px(tail);
    let pb = world_to_px(tip);
    let len = length(pb - pa);
    var dir = vec2<f32>(1.0, 0.0);
    if len > 1e-6 {
        dir = (pb - pa) / len;
    }
    let half_width = max(width_px, 1.0) * 0.5;
    let head_len = min(max(4.0 * width_px, 8.0), len);
    let head_half = head_len * 0.5;
    let ext = max(half_width, head_half) + 1.0;
    let corner = quad_corner(vi);
    let along = select(-half_width - 1.0, len + 1.0, corner.x > 0.0);
    let normal = vec2<f32>(-dir.y, dir.x);
    var out: VsOut;
    out.position = px_to_clip(pa + dir * along + normal * (corner.y * ext));
    out.from_px = pa;
    out.dir = dir;
    out.dims = vec4<f32>(len, half_width, head_len, head_half);
    out.color = color;
    return out;
}

// Signed distance to the triangle (p0, p1, p2), either winding (Inigo Quilez's formulation).
fn sd_triangle(p: vec2<f32>, p0: vec2<f32>, p1: vec2<f32>, p2: vec2<f32>) -> f32 {
    let e0 = p1 - p0;
    let e1 = p2 - p1;
    let e2 = p0 - p2;
    let v0 = p - p0;
    let v1 = p - p1;
    let v2 = p - p2;
    let pq0 = v0 - e0 * clamp(dot(v0, e0) / dot(e0, e0), 0.0, 1.0);
    let pq1 = v1 - e1 * clamp(dot(v1, e1) / dot(e1, e1), 0.0, 1.0);
    let pq2 = v2 - e2 * clamp(dot(v2, e2) / dot(e2, e2), 0.0, 1.0);
    let s = sign(e0.x * e2.y - e0.y * e2.x);
    let d = min(
        min(
            vec2<f32>(dot(pq0, pq0), s * (v0.x * e0.y - v0.y * e0.x)),
            vec2<f32>(dot(pq1, pq1), s * (v1.x * e1.y - v1.y * e1.x)),
        ),
        vec2<f32>(dot(pq2, pq2), s * (v2.x * e2.y - v2.y * e2.x)),
    );
    return -sqrt(d.x) * sign(d.y);
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    let rel = in.position.xy - in.from_px;
    let q = vec2<f32>(dot(rel, in.dir), dot(rel, vec2<f32>(-in.dir.y, in.dir.x)));
    let len = in.dims.x;
    let half_width = in.dims.y;
    let head_len = in.dims.z;
    let head_half = in.dims.w;
    let base = len - head_len;
    // The shaft stops half-way into the head so its round cap hides under the triangle.
    let shaft_end = max(base + head_len * 0.5, 0.0);
    let h = clamp(q.x / max(shaft_end, 1e-6), 0.0, 1.0);
    let d_shaft = length(q - vec2<f32>(shaft_end * h, 0.0)) - half_width;
    var d = d_shaft;
    if head_len > 0.5 {
        let d_head = sd_triangle(
            q,
            vec2<f32>(len, 0.0),
            vec2<f32>(base, head_half),
            vec2<f32>(base, -head_half),
        );
        d = min(d_shaft, d_head);
    }
    let cov = coverage(d);
    if cov <= 0.0 {
        discard;
    }
    return premultiplied(in.color, cov);
}

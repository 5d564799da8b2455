// Copies a texture 1:1 into the viewport it is drawn in (the window's map rectangle): one triangle
// covering the viewport, each fragment loads the texel under it. No sampler, no filtering, no blending:
// the cheapest way on a software rasteriser to put a drawn map on a surface that cannot be copied
// into (a GL surface), and as cheap as a copy elsewhere.

struct Blit {
    // Top-left of the viewport in the target, pixels: fragment positions are target pixels.
    origin: vec2<f32>,
    _pad: vec2<f32>,
};

@group(0) @binding(0) var<uniform> blit: Blit;
@group(0) @binding(1) var source: texture_2d<f32>;

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    // (-1, -1), (3, -1), (-1, 3): one triangle over the whole viewport.
    let x = f32(i32(i & 1u) * 4 - 1);
    let y = f32(i32(i & 2u) * 2 - 1);
    return vec4<f32>(x, y, 0.0, 1.0);
}

@fragment
fn fs_main(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let size = vec2<i32>(textureDimensions(source));
    let texel = clamp(vec2<i32>(floor(pos.xy - blit.origin)), vec2<i32>(0), size - vec2<i32>(1));
    return textureLoad(source, texel, 0);
}

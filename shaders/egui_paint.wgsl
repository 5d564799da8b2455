// egui's meshes for the sandbox window (`src/render/egui_paint.rs`): the same output as egui-wgpu's
// shader with dithering and software filtering off, in straight-line code. egui-wgpu's shader branches
// on uniforms (software filtering, dithering) around its texture sample, which a software rasteriser
// cannot treat as uniform: it runs both arms for every pixel.

struct Screen {
    // Size of the target in points (pixels / pixels_per_point).
    size_points: vec2<f32>,
    _pad: vec2<f32>,
};

@group(0) @binding(0) var<uniform> screen: Screen;
@group(1) @binding(0) var tex: texture_2d<f32>;
@group(1) @binding(1) var tex_sampler: sampler;

struct VertexOutput {
    @builtin(position) position: vec4<f32>,
    @location(0) uv: vec2<f32>,
    // sRGB-encoded, premultiplied, 0-1.
    @location(1) color: vec4<f32>,
};

@vertex
fn vs_main(
    @location(0) pos: vec2<f32>,
    @location(1) uv: vec2<f32>,
    @location(2) color: u32,
) -> VertexOutput {
    var out: VertexOutput;
    out.position = vec4<f32>(
        2.0 * pos.x / screen.size_points.x - 1.0,
        1.0 - 2.0 * pos.y / screen.size_points.y,
        0.0,
        1.0,
    );
    out.uv = uv;
    out.color = vec4<f32>(
        f32(color & 255u),
        f32((color >> 8u) & 255u),
        f32((color >> 16u) & 255u),
        f32((color >> 24u) & 255u),
    ) / 255.0;
    return out;
}

// Into a target that is not sRGB-encoded: egui's colours and textures are sRGB bytes already.
@fragment
fn fs_main(in: VertexOutput) -> @location(0) vec4<f32> {
    return in.color * textureSample(tex, tex_sampler, in.uv);
}

// Into an sRGB-encoded target, which encodes what it is given: decode first.
@fragment
fn fs_srgb(in: VertexOutput) -> @location(0) vec4<f32> {
    let c = in.color * textureSample(tex, tex_sampler, in.uv);
    let lower = c.rgb / 12.92;
    let higher = pow((c.rgb + vec3<f32>(0.055)) / 1.055, vec3<f32>(2.4));
    return vec4<f32>(select(higher, lower, c.rgb < vec3<f32>(0.04045)), c.a);
}

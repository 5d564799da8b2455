//! The map shaders' sources: each `shaders/<primitive>.wgsl` is composed behind the shared
//! `shaders/prelude.wgsl` (the camera uniform, the target's encoding, world to pixel to clip space,
//! quad corners, coverage, premultiplied output) when its pipeline is built.

/// The declarations every map shader shares.
pub const PRELUDE: &str = include_str!("../../shaders/prelude.wgsl");

/// The prelude followed by a shader's own source.
pub fn compose(body: &str) -> String {
    format!("{PRELUDE}\n{body}")
}

/// A shader module of the prelude followed by `body`, labelled `label` (the shader's file name).
pub fn module(device: &wgpu::Device, label: &str, body: &str) -> wgpu::ShaderModule {
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(compose(body).into()),
    })
}

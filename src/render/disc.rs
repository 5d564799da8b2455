//! Discs and rings (obstacle circles, safety radii, formation circles), one instance each.
//!
//! How it works: each [`Disc`] becomes a [`DiscInstance`]; the vertex shader projects the centre and
//! the world radius to pixels and spans a square just over half a pixel larger than the disc (no
//! pixel further out is shaded). The fragment shader
//! takes the distance to the circle `d = |p - c| - r` for the outer edge's coverage and `d +
//! outline_px` for the edge between outline and fill, and composites fill under outline in
//! premultiplied alpha. A ring is a disc whose fill is transparent.

use super::PipelineShared;
use super::buffer::Instanced;
use super::gpu_types::DiscInstance;
use crate::scene::Disc;

pub(super) struct DiscRenderer(Instanced<DiscInstance>);

impl DiscRenderer {
    pub fn new(shared: &PipelineShared<'_>) -> Self {
        let module = super::shader::module(shared.device, "disc.wgsl", include_str!("../../shaders/disc.wgsl"));
        Self(Instanced::new(
            shared,
            "vrcsim disc",
            &module,
            &DiscInstance::ATTRIBUTES,
        ))
    }

    pub fn prepare(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, discs: &[Disc]) {
        let staging = &mut self.0.instances.staging;
        staging.clear();
        staging.extend(
            discs
                .iter()
                .filter(|d| d.center.is_finite() && d.radius_m.is_finite() && d.radius_m > 0.0)
                .map(|d| DiscInstance {
                    center: d.center.to_array(),
                    radius_m: d.radius_m,
                    outline_px: d.outline_px.max(0.0),
                    fill: d.fill,
                    outline: d.outline,
                }),
        );
        self.0.upload(device, queue);
    }

    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>) {
        self.0.paint(pass);
    }
}

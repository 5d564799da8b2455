//! Arrows (velocities, forces, heading commands), one instance each.
//!
//! How it works: each [`Arrow`] becomes an [`ArrowInstance`]; the vertex shader projects both ends to
//! pixels and spans a quad around the segment wide enough for the head. The fragment shader works in
//! the arrow's frame (u along, v across, pixels) and takes the union of the shaft, a capsule of the
//! given width ending inside the head, and the head, a triangle `max(4 w, 8 px)` long (at most the
//! whole arrow) and as wide as it is long, with its tip on `to`.

use super::PipelineShared;
use super::buffer::Instanced;
use super::gpu_types::ArrowInstance;
use crate::scene::Arrow;

pub(super) struct ArrowRenderer(Instanced<ArrowInstance>);

impl ArrowRenderer {
    pub fn new(shared: &PipelineShared<'_>) -> Self {
        let module = super::shader::module(shared.device, "arrow.wgsl", include_str!("../../shaders/arrow.wgsl"));
        Self(Instanced::new(
            shared,
            "vrcsim arrow",
            &module,
            &ArrowInstance::ATTRIBUTES,
        ))
    }

    pub fn prepare(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, arrows: &[Arrow]) {
        let staging = &mut self.0.instances.staging;
        staging.clear();
        staging.extend(
            arrows
                .iter()
                .filter(|a| a.from.is_finite() && a.to.is_finite() && a.width_px > 0.0)
                .map(|a| ArrowInstance {
                    from: a.from.to_array(),
                    to: a.to.to_array(),
                    width_px: a.width_px,
                    color: a.color,
                }),
        );
        self.0.upload(device, queue);
    }

    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>) {
        self.0.paint(pass);
    }
}

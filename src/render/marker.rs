//! Fixed-size symbols at world points (VRc, formation slots, waypoints, goals), one instance each.
//!
//! How it works: each [`Marker`] becomes a [`MarkerInstance`] carrying its [`MarkerKind`] as a
//! number; the vertex shader spans a square around the projected point 0.75 px larger than the
//! shape reaches (the shaded pixels reach at most 0.71 px past it) and turns the kind into the
//! parameters of one rounded-box SDF, which the fragment shader evaluates without branches (see
//! `marker.wgsl`): dot (circle of diameter `size_px`), cross (an X of two capsules, stroke
//! `size_px / 5`, at least 1.5 px), diamond (an L1 ball) or square (a box), shaded
//! `clamp(0.5 - d, 0, 1)`. Markers keep their size at any zoom.

use super::PipelineShared;
use super::buffer::Instanced;
use super::gpu_types::MarkerInstance;
use crate::scene::{Marker, MarkerKind};

pub(super) struct MarkerRenderer(Instanced<MarkerInstance>);

/// The number the shader switches on; must match `marker.wgsl`.
fn kind_code(kind: MarkerKind) -> u32 {
    match kind {
        MarkerKind::Dot => 0,
        MarkerKind::Cross => 1,
        MarkerKind::Diamond => 2,
        MarkerKind::Square => 3,
    }
}

impl MarkerRenderer {
    pub fn new(shared: &PipelineShared<'_>) -> Self {
        let module = super::shader::module(shared.device, "marker.wgsl", include_str!("../../shaders/marker.wgsl"));
        Self(Instanced::new(
            shared,
            "vrcsim marker",
            &module,
            &MarkerInstance::ATTRIBUTES,
        ))
    }

    pub fn prepare(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, markers: &[Marker]) {
        let staging = &mut self.0.instances.staging;
        staging.clear();
        staging.extend(
            markers
                .iter()
                .filter(|m| m.pos.is_finite() && m.size_px > 0.0)
                .map(|m| MarkerInstance {
                    pos: m.pos.to_array(),
                    size_px: m.size_px,
                    kind: kind_code(m.kind),
                    color: m.color,
                }),
        );
        self.0.upload(device, queue);
    }

    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>) {
        self.0.paint(pass);
    }
}

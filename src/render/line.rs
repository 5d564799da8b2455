//! Round-capped line segments (trails, paths, polylines), one instance each.
//!
//! How it works: each [`Line`] becomes a [`LineInstance`]; the vertex shader projects both ends to
//! pixels and spans a quad along the segment, widened by half the line width plus just over half a
//! pixel on every side (no pixel further out is shaded). The fragment shader measures the pixel
//! centre's distance to the segment (a capsule SDF) and shades `clamp(0.5 - d, 0, 1)`. Lines thinner
//! than a pixel are drawn one pixel wide with their alpha scaled by the width, so they fade rather than
//! break up.

use super::PipelineShared;
use super::buffer::Instanced;
use super::gpu_types::LineInstance;
use crate::scene::Line;

pub(super) struct LineRenderer(Instanced<LineInstance>);

impl LineRenderer {
    pub fn new(shared: &PipelineShared<'_>) -> Self {
        let module = super::shader::module(shared.device, "line.wgsl", include_str!("../../shaders/line.wgsl"));
        Self(Instanced::new(
            shared,
            "vrcsim line",
            &module,
            &LineInstance::ATTRIBUTES,
        ))
    }

    /// Uploads the drawable `lines`; returns, for each of the ascending `splits`, how many instances
    /// come from `lines[..split]` (they are the first ones), so the parts can be drawn apart
    /// ([`LineRenderer::paint_range`]).
    pub fn prepare<const N: usize>(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        lines: &[Line],
        splits: [usize; N],
    ) -> [u32; N] {
        let staging = &mut self.0.instances.staging;
        staging.clear();
        let instance = |l: &Line| {
            (l.a.is_finite() && l.b.is_finite() && l.width_px > 0.0).then(|| LineInstance {
                a: l.a.to_array(),
                b: l.b.to_array(),
                width_px: l.width_px,
                color: l.color,
            })
        };
        let mut from = 0;
        let firsts = splits.map(|split| {
            let split = split.clamp(from, lines.len());
            staging.extend(lines[from..split].iter().filter_map(instance));
            from = split;
            u32::try_from(staging.len()).unwrap_or(u32::MAX)
        });
        staging.extend(lines[from..].iter().filter_map(instance));
        self.0.upload(device, queue);
        firsts
    }

    pub fn paint_range(&self, pass: &mut wgpu::RenderPass<'_>, range: std::ops::Range<u32>) {
        self.0.paint_range(pass, range);
    }
}

//! Differential-drive robot glyphs, one instance each: body disc, outline, two wheels and a heading
//! tick, all to scale with the body radius.
//!
//! How it works: each [`RobotGlyph`] becomes a [`RobotInstance`]; the vertex shader spans a square just
//! over half a pixel larger than the body (no pixel further out is shaded). The fragment shader rotates
//! the pixel centre into the robot's frame (x forward, y left, in pixels) and evaluates SDFs there: the
//! body disc, and the union of the outline ring, the two wheels (rounded boxes either side of the axle,
//! inside the body) and the heading tick (a capsule from 0.3 r to 0.9 r along +x). The detail layer is
//! composited over the body, so the robot's centre always shows the body colour. Proportions, in body
//! radii: outline 0.08 (at least 1 px), wheels 0.76 long and 0.26 wide centred 0.72 off the axis, tick
//! 0.12 wide.

use super::PipelineShared;
use super::buffer::Instanced;
use super::gpu_types::RobotInstance;
use crate::scene::RobotGlyph;

pub(super) struct RobotRenderer(Instanced<RobotInstance>);

impl RobotRenderer {
    pub fn new(shared: &PipelineShared<'_>) -> Self {
        let module = super::shader::module(shared.device, "robot.wgsl", include_str!("../../shaders/robot.wgsl"));
        Self(Instanced::new(
            shared,
            "vrcsim robot",
            &module,
            &RobotInstance::ATTRIBUTES,
        ))
    }

    pub fn prepare(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, robots: &[RobotGlyph]) {
        let staging = &mut self.0.instances.staging;
        staging.clear();
        staging.extend(
            robots
                .iter()
                .filter(|r| r.center.is_finite() && r.heading.is_finite() && r.radius_m > 0.0)
                .map(|r| RobotInstance {
                    center: r.center.to_array(),
                    heading: r.heading,
                    radius_m: r.radius_m,
                    body: r.body,
                    detail: r.detail,
                }),
        );
        self.0.upload(device, queue);
    }

    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>) {
        self.0.paint(pass);
    }
}

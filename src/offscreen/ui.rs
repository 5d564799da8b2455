//! Whole-image egui frames rendered offscreen with egui-wgpu: how the figures draw egui_plot plots
//! with no window.

use super::slot::Slot;
use super::{FORMAT, Offscreen, OffscreenError, check_size};
use image::RgbaImage;

/// How many times [`Offscreen::render_ui`] runs a frame before painting the last one.
pub const UI_PASSES: usize = 2;

/// egui on its own, for whole-image UIs such as plots: the context (fonts, layout and widget memory)
/// and the egui-wgpu renderer, made on first use.
pub(super) struct UiPainter {
    ctx: egui::Context,
    renderer: egui_wgpu::Renderer,
}

impl Offscreen {
    /// Runs `ui` as a whole egui frame of `size_px` (1 pixel per point, light visuals) and returns the
    /// painted image: how the figures draw egui_plot plots with no window. The frame is run
    /// [`UI_PASSES`] times first so widgets that size themselves from the previous frame settle.
    pub fn render_ui(
        &mut self,
        size_px: (u32, u32),
        mut ui: impl FnMut(&mut egui::Ui),
    ) -> Result<RgbaImage, OffscreenError> {
        check_size(&self.ctx, size_px)?;
        let device = &self.ctx.device;
        let queue = &self.ctx.queue;
        let painter = self.ui.get_or_insert_with(|| {
            let ctx = egui::Context::default();
            ctx.set_visuals(egui::Visuals::light());
            UiPainter {
                ctx,
                renderer: egui_wgpu::Renderer::new(device, FORMAT, egui_wgpu::RendererOptions::PREDICTABLE),
            }
        });
        let input = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(size_px.0 as f32, size_px.1 as f32),
            )),
            ..egui::RawInput::default()
        };
        let mut to_free = Vec::new();
        let mut output = None;
        for _ in 0..UI_PASSES {
            let mut out = painter.ctx.run_ui(input.clone(), &mut ui);
            let mut textures = std::mem::take(&mut out.textures_delta);
            for (id, deltas) in &textures.set {
                for delta in deltas {
                    painter.renderer.update_texture(device, queue, *id, delta);
                }
            }
            to_free.extend(textures.free.drain());
            // Every delta is applied above (or queued in `to_free`).
            textures.clear();
            output = Some(out);
        }
        let output = output.expect("UI_PASSES is at least 1");
        let primitives = painter.ctx.tessellate(output.shapes, output.pixels_per_point);
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [size_px.0, size_px.1],
            pixels_per_point: output.pixels_per_point,
        };
        let slot = Slot::sized(&mut self.slot, device, size_px);
        let fill = egui::Visuals::light().panel_fill.to_normalized_gamma_f32();
        let clear = wgpu::Color {
            r: f64::from(fill[0]),
            g: f64::from(fill[1]),
            b: f64::from(fill[2]),
            a: 1.0,
        };
        let renderer = &mut painter.renderer;
        slot.start_with(&self.ctx, 0, |encoder, view| {
            // Paint callbacks are never used, so there are no extra command buffers to submit.
            let _no_callbacks = renderer.update_buffers(device, queue, encoder, &primitives, &screen);
            let mut pass = crate::render::begin_clear_pass(encoder, view, clear, "vrcsim offscreen ui");
            renderer.render(&mut pass, &primitives, &screen);
        });
        let image = Self::read_slot(&self.ctx, slot);
        for id in to_free {
            painter.renderer.free_texture(&id);
        }
        image
    }
}

//! The window's path on a software rasteriser (an adapter of type `Cpu`), where a frame costs the
//! pixels each shader touches and the present waits for the frame to be rasterised.
//!
//! [`super::gfx`] chooses it once, when the window opens; on a GPU none of this runs and the window
//! draws as egui's and wgpu's own examples do (egui-wgpu over the map's blit, one pass, a surface).
//! The software path differs in three places, each here:
//!
//! - **egui's painter** ([`Painter`]): egui's meshes go through the project's straight-line shader
//!   ([`crate::render::egui_paint::EguiPainter`]) rather than egui-wgpu's branching one, and are
//!   uploaded only when they changed.
//! - **the kept panels** ([`panels::PanelCache`]): on a frame texture that takes copies the panels'
//!   pixels are kept between frames and only the map and the meshes that reach into it are painted
//!   again, the same pixels as the single pass.
//! - **the present** ([`present::SoftwarePresenter`]): the frame is read back and handed to the window
//!   system as an image in shared memory rather than through a wgpu surface (`--present`, see
//!   [`present`] for why), and the next frame's map is submitted before this one is presented, so the
//!   rasteriser has work while the frame goes to the window.
//!
//! The offscreen renderer's counterpart, four vertices written per quad instead of instanced quads,
//! is [`crate::render::QuadDraw`], chosen once per renderer from the adapter.

pub mod panels;
pub mod present;

use super::WindowFrame;
use crate::render::egui_paint::{EguiPainter, Screen};
use egui::epaint::ClippedPrimitive;
use panels::{Changes, PanelCache, PanelPaint};

/// egui's painter on a software rasteriser, and the panels it keeps.
pub(super) struct Painter {
    egui: EguiPainter,
    panels: PanelCache,
    /// The screen egui's current meshes were uploaded for (`None`: new meshes, not uploaded yet).
    prepared: Option<Screen>,
}

impl Painter {
    pub(super) fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        Self {
            egui: EguiPainter::new(device, format),
            panels: PanelCache::default(),
            prepared: None,
        }
    }

    /// Applies one of egui's texture deltas.
    pub(super) fn update_texture(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        id: egui::TextureId,
        delta: &egui::epaint::ImageDelta,
    ) {
        self.egui.update_texture(device, queue, id, delta);
    }

    /// Drops a texture egui freed.
    pub(super) fn free_texture(&mut self, id: egui::TextureId) {
        self.egui.free_texture(id);
    }

    /// egui ran again and gave `new` to paint instead of `old` (`textures_changed`: its textures
    /// changed too): the new meshes are uploaded at the next paint, and the kept panels painted again
    /// where they differ ([`panels::changes`]).
    pub(super) fn meshes_changed(
        &mut self,
        old: &[ClippedPrimitive],
        new: &[ClippedPrimitive],
        textures_changed: bool,
    ) {
        let changes = if textures_changed {
            Changes::All
        } else {
            panels::changes(old, new)
        };
        if changes != Changes::Within(Vec::new()) {
            self.panels.changed(changes);
            self.prepared = None;
        }
    }

    /// Composes `window` into `target` from the kept panels, uploading egui's meshes first if they
    /// or the screen changed. `None` when `target` takes no copies (a GL surface): the caller paints
    /// the single pass, with [`Painter::paint`] for egui.
    pub(super) fn paint_kept(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::Texture,
        window: &WindowFrame,
    ) -> Option<PanelPaint> {
        if self.prepared != Some(window.screen) {
            // The kept panels notice a new screen themselves.
            self.egui.prepare(device, queue, window.jobs, window.screen);
            self.prepared = Some(window.screen);
        }
        PanelCache::supports(target, window.map).then(|| self.panels.paint(device, encoder, &self.egui, target, window))
    }

    /// Paints egui's meshes, as uploaded by the last [`Painter::paint_kept`], into `pass`.
    pub(super) fn paint(&self, pass: &mut wgpu::RenderPass<'_>, window: &WindowFrame) {
        self.egui.paint(pass, window.jobs, window.screen);
    }
}

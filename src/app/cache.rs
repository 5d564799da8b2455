//! What the window keeps between frames so a frame whose panels did not change costs only its map.
//!
//! The map changes every frame while the simulation runs; the panels (controls, metrics, plots) change
//! when the user does something or when the numbers they show move. On a software rasteriser egui's
//! meshes (mostly text) cost as much as the map, and laying the panels out costs milliseconds of CPU
//! more, so the window does both only when needed:
//!
//! - [`UiSchedule`] says when egui runs: after any input event, when egui asked for a repaint (an
//!   animation, a tooltip's delay), on a screenshot frame, and, while only the simulation changes
//!   what the panels show, at most every [`UI_PERIOD`]. Between runs the last frame's meshes are
//!   painted again. So the panels' numbers and plots refresh at 10 Hz while the map moves every frame;
//!   anything the user does is answered on the next frame, as before.
//! - [`PanelCache`] keeps the panels' pixels: the window's frame is the panels' texture copied in, the
//!   map texture copied into its rectangle, and the few meshes that reach into the map painted over it
//!   (scissored to it). The panels are painted again only when egui's meshes, the screen or egui's
//!   textures changed. Every pixel equals the single pass (the window's `paint_window`: clear, blit the
//!   map, paint egui over it), since each part of the window gets the same draws in the same order,
//!   and `tests/ui.rs` checks it.
//!
//! A target that cannot be copied into (a GL window surface) is painted in the single pass every frame.

use crate::render::egui_paint::{EguiPainter, PixelRect, Screen, scissor_within};
use egui::epaint::{ClippedPrimitive, Primitive};
use std::time::{Duration, Instant};

/// The longest the panels go without being laid out again while the simulation moves on (10 Hz).
pub const UI_PERIOD: Duration = Duration::from_millis(100);

/// When the window runs egui: see the module documentation.
#[derive(Clone, Debug, Default)]
pub struct UiSchedule {
    /// When egui last ran and the simulated time it showed.
    last: Option<(Instant, f64)>,
    /// When egui asked to run again (`None`: it did not).
    due: Option<Instant>,
    /// Something egui has not seen yet happened (an input event, a change made outside it).
    dirty: bool,
}

impl UiSchedule {
    /// Something egui must see happened: it runs on the next frame.
    pub fn touch(&mut self) {
        self.dirty = true;
    }

    /// Must egui run for the frame at `now`, with the simulation at `world_time`?
    pub fn due(&self, now: Instant, world_time: f64) -> bool {
        let Some((ran, shown)) = self.last else {
            return true;
        };
        self.dirty
            || self.due.is_some_and(|d| now >= d)
            // An exact comparison: any step taken since is news (including one back to time 0).
            || (world_time.to_bits() != shown.to_bits() && now.duration_since(ran) >= UI_PERIOD)
    }

    /// egui ran at `now` showing `world_time` and asked to run again after `repaint_delay`
    /// (`Duration::MAX`: only on input).
    pub fn ran(&mut self, now: Instant, world_time: f64, repaint_delay: Duration) {
        self.last = Some((now, world_time));
        self.due = now.checked_add(repaint_delay);
        self.dirty = false;
    }
}

/// Are two frames' meshes the same, clip rectangles and textures included? (`ClippedPrimitive` has no
/// `PartialEq`; a paint callback never compares equal.)
pub fn same_jobs(a: &[ClippedPrimitive], b: &[ClippedPrimitive]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| {
            x.clip_rect == y.clip_rect
                && match (&x.primitive, &y.primitive) {
                    (Primitive::Mesh(m), Primitive::Mesh(n)) => m == n,
                    _ => false,
                }
        })
}

/// What the window shows in one frame, for [`PanelCache::paint`].
pub struct WindowFrame<'a> {
    /// egui's meshes, already prepared in the painter.
    pub jobs: &'a [ClippedPrimitive],
    pub screen: Screen,
    /// The map, drawn for this frame, and the top-left of its rectangle in the window (pixels).
    pub map: &'a wgpu::Texture,
    pub map_origin: (u32, u32),
    /// The panels' background.
    pub panel: wgpu::Color,
}

/// The panels' pixels, kept between frames (see the module documentation). It notices a change of the
/// screen, the target or the panels' colour itself; a change of egui's meshes or textures the caller
/// reports ([`PanelCache::invalidate`]), having compared them when egui ran ([`same_jobs`]).
#[derive(Default)]
pub struct PanelCache {
    texture: Option<wgpu::Texture>,
    /// What the texture holds the panels for, if it holds them: cleared by [`PanelCache::invalidate`].
    painted: Option<(Screen, [u64; 4])>,
}

impl PanelCache {
    /// Can `target` be painted from the cache? It must take copies, and the map its format.
    pub fn supports(target: &wgpu::Texture, map: &wgpu::Texture) -> bool {
        target.usage().contains(wgpu::TextureUsages::COPY_DST)
            && map.usage().contains(wgpu::TextureUsages::COPY_SRC)
            && target.format() == map.format()
    }

    /// The panels changed (egui's meshes or textures): the next paint paints them again.
    pub fn invalidate(&mut self) {
        self.painted = None;
    }

    /// Paints `frame` into `target` (which [`PanelCache::supports`]); the painter must hold
    /// `frame.jobs` prepared. Returns whether the panels were painted (false: their pixels were reused).
    pub fn paint(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        painter: &EguiPainter,
        target: &wgpu::Texture,
        frame: &WindowFrame,
    ) -> bool {
        if self
            .texture
            .as_ref()
            .is_some_and(|t| t.size() != target.size() || t.format() != target.format())
        {
            self.texture = None;
            self.painted = None;
        }
        let panels = self.texture.get_or_insert_with(|| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some("vrcsim panels"),
                size: target.size(),
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: target.format(),
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            })
        });
        let c = frame.panel;
        let key = (frame.screen, [c.r, c.g, c.b, c.a].map(f64::to_bits));
        let repaint = self.painted != Some(key);
        if repaint {
            // The whole of egui, as the single pass paints it, minus the map under it: only the pixels
            // outside the map's rectangle are used.
            let view = panels.create_view(&wgpu::TextureViewDescriptor::default());
            let mut pass = crate::render::begin_clear_pass(encoder, &view, frame.panel, "vrcsim panels");
            painter.paint(&mut pass, frame.jobs, frame.screen);
            self.painted = Some(key);
        }
        encoder.copy_texture_to_texture(panels.as_image_copy(), target.as_image_copy(), target.size());
        let Some(map) = map_rect(frame.map, frame.map_origin, target) else {
            return repaint;
        };
        let (x, y, w, h) = map;
        encoder.copy_texture_to_texture(
            frame.map.as_image_copy(),
            wgpu::TexelCopyTextureInfo {
                origin: wgpu::Origin3d { x, y, z: 0 },
                ..target.as_image_copy()
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
        // The meshes over the map, if any, painted over it again within its rectangle.
        let over_map = frame
            .jobs
            .iter()
            .any(|job| scissor_within(job.clip_rect, frame.screen, Some(map)).is_some());
        if over_map {
            let view = target.create_view(&wgpu::TextureViewDescriptor::default());
            let mut pass = crate::render::begin_pass(encoder, &view, wgpu::LoadOp::Load, "vrcsim over the map");
            painter.paint_within(&mut pass, frame.jobs, frame.screen, Some(map));
        }
        repaint
    }
}

/// The map's rectangle in `target`: the map texture at `origin`, cut to the target; `None` when none of
/// it is on the target.
fn map_rect(map: &wgpu::Texture, origin: (u32, u32), target: &wgpu::Texture) -> Option<PixelRect> {
    let (x, y) = origin;
    let w = map.width().min(target.width().saturating_sub(x));
    let h = map.height().min(target.height().saturating_sub(y));
    (w > 0 && h > 0).then_some((x, y, w, h))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn egui_runs_first_on_input_when_asked_and_at_ten_hertz_while_only_time_moves() {
        let t0 = Instant::now();
        let ms = |n: u64| t0 + Duration::from_millis(n);
        let mut s = UiSchedule::default();
        assert!(s.due(t0, 0.0), "the first frame lays out");
        s.ran(t0, 0.0, Duration::MAX);
        assert!(!s.due(ms(500), 0.0), "nothing changed: the last meshes stand");
        assert!(!s.due(ms(99), 0.5), "time moved, within the period");
        assert!(s.due(ms(100), 0.5), "time moved, a period on");
        s.ran(ms(100), 0.5, Duration::MAX);
        assert!(!s.due(ms(150), 0.6));
        s.touch();
        assert!(s.due(ms(150), 0.6), "input is answered on the next frame");
        s.ran(ms(150), 0.6, Duration::from_millis(20));
        assert!(!s.due(ms(169), 0.6));
        assert!(s.due(ms(170), 0.6), "egui's own repaint request");
        s.ran(ms(170), 0.6, Duration::ZERO);
        assert!(s.due(ms(170), 0.6), "an animation runs every frame");
        s.ran(ms(171), 0.6, Duration::MAX);
        assert!(!s.due(ms(10_000), 0.6), "paused: only input wakes it");
        assert!(s.due(ms(10_000), 0.0), "a reset to time 0 shows");
    }

    #[test]
    fn meshes_compare_by_clip_rect_and_content() {
        let mesh = |x: f32| {
            let mut m = egui::Mesh::default();
            m.colored_vertex(egui::pos2(x, 0.0), egui::Color32::RED);
            m.colored_vertex(egui::pos2(x, 1.0), egui::Color32::RED);
            m.colored_vertex(egui::pos2(x + 1.0, 0.0), egui::Color32::RED);
            m.add_triangle(0, 1, 2);
            m
        };
        let job = |clip: f32, x: f32| ClippedPrimitive {
            clip_rect: egui::Rect::from_min_max(egui::Pos2::ZERO, egui::pos2(clip, clip)),
            primitive: Primitive::Mesh(mesh(x)),
        };
        assert!(same_jobs(&[job(10.0, 1.0)], &[job(10.0, 1.0)]));
        assert!(!same_jobs(&[job(10.0, 1.0)], &[job(11.0, 1.0)]));
        assert!(!same_jobs(&[job(10.0, 1.0)], &[job(10.0, 2.0)]));
        assert!(!same_jobs(&[job(10.0, 1.0)], &[job(10.0, 1.0), job(10.0, 1.0)]));
    }
}

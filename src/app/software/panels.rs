//! The kept panels: what a software-rasterised window keeps between frames so that a frame whose
//! panels did not change costs only its map.
//!
//! The map changes every frame while the simulation runs; the panels (controls, metrics, plots) change
//! when the user does something or when the numbers they show move, and on a software rasteriser
//! egui's meshes (mostly text) cost as much as the map. [`PanelCache`] keeps the panels' pixels: the
//! window's frame is the panels' texture copied in, the map texture copied into its rectangle, and the
//! few meshes that reach into the map painted over it (scissored to it). The panels are painted again
//! only when egui's meshes, the screen or egui's textures changed, and when only some meshes changed
//! (the numbers and plots the simulation moves), only where they did ([`changes`]): there the panels'
//! colour is copied back in and every mesh painted again, scissored to those rectangles. Into a target
//! the window keeps from frame to frame (the software presenter's texture, [`WindowFrame::target_kept`])
//! the panels are not copied in whole: it holds them already outside the map, so only the rectangles
//! painted again are copied (a whole window's copy saved on most frames). Every pixel equals the
//! single pass (the window's `paint_window`: clear, blit the map, paint egui over it), since each part
//! of the window gets the same draws in the same order, and `tests/ui.rs` checks it.
//!
//! A target that cannot be copied into (a GL window surface) is painted in the single pass every frame.

use crate::app::WindowFrame;
use crate::render::egui_paint::{EguiPainter, PixelRect, Screen, scissor_within};
use egui::epaint::{ClippedPrimitive, Primitive};

/// How two frames' meshes differ, for the kept panels ([`PanelCache::changed`]).
#[derive(Clone, Debug, PartialEq)]
pub enum Changes {
    /// Not comparable piece by piece (a different number of meshes, a paint callback): anything may
    /// have changed.
    All,
    /// Rectangles (points) outside which both frames' meshes paint the same pixels; none when the
    /// meshes are the same.
    Within(Vec<egui::Rect>),
}

/// Where `new`'s meshes paint other pixels than `old`'s, clip rectangles and textures' ids included
/// (not the textures' content: a texture update changes every pixel that samples it).
///
/// Meshes are compared in order. Of a pair with the same clip rectangle and texture, the triangles
/// are compared in order too, each by its three vertices, and the bounds of every differing triangle
/// (both frames' versions, cut to the clip rectangle) are where the pair paints differently: a pixel
/// outside them is covered by the same triangles in the same order in both frames. A text that grows
/// by a glyph shifts every triangle after it, so its bounds run to the end of its mesh. A pair whose
/// clip rectangle or texture changed differs anywhere within both clip rectangles.
pub fn changes(old: &[ClippedPrimitive], new: &[ClippedPrimitive]) -> Changes {
    if old.len() != new.len() {
        return Changes::All;
    }
    let mut within = Vec::new();
    for (x, y) in old.iter().zip(new) {
        let (Primitive::Mesh(m), Primitive::Mesh(n)) = (&x.primitive, &y.primitive) else {
            return Changes::All;
        };
        if x.clip_rect != y.clip_rect || m.texture_id != n.texture_id {
            within.extend([x.clip_rect, y.clip_rect]);
        } else if m != n
            && let Some(bounds) = differing_triangles(m, n)
        {
            within.push(bounds.intersect(x.clip_rect));
        }
    }
    // A rectangle of no width or height still counts: a scissor rounded to the nearest pixel may take
    // in the pixel an edge of it touches.
    within.retain(|r| spans(*r));
    Changes::Within(within)
}

/// The bounds (points) of the triangles that differ between `m` and `n`, compared in order; `None`
/// when none does.
fn differing_triangles(m: &egui::Mesh, n: &egui::Mesh) -> Option<egui::Rect> {
    let triangle = |mesh: &egui::Mesh, t: usize| {
        let [a, b, c] = mesh.indices.get(3 * t..3 * t + 3)? else {
            return None;
        };
        let vertex = |i: &u32| mesh.vertices.get(*i as usize).copied();
        Some([vertex(a), vertex(b), vertex(c)])
    };
    let mut bounds = egui::Rect::NOTHING;
    for t in 0..m.indices.len().max(n.indices.len()).div_ceil(3) {
        let (a, b) = (triangle(m, t), triangle(n, t));
        if a != b {
            for v in a.into_iter().chain(b).flatten().flatten() {
                bounds.extend_with(v.pos);
            }
        }
    }
    spans(bounds).then_some(bounds)
}

/// Whether `r` holds a point at least (its edges included): not `Rect::NOTHING`, not an empty
/// intersection.
fn spans(r: egui::Rect) -> bool {
    r.min.x <= r.max.x && r.min.y <= r.max.y
}

/// `r` (points) as the pixels it reaches into, with a pixel to spare on every side (a triangle covers
/// the pixels whose centre it holds, all within its vertices' bounds), cut to the screen.
fn pixels_around(r: egui::Rect, screen: Screen) -> Option<PixelRect> {
    let ppp = screen.pixels_per_point;
    let [w, h] = screen.size_px.map(|v| v as f32);
    let x0 = ((r.min.x * ppp).floor() - 1.0).clamp(0.0, w);
    let y0 = ((r.min.y * ppp).floor() - 1.0).clamp(0.0, h);
    let x1 = ((r.max.x * ppp).ceil() + 1.0).clamp(x0, w);
    let y1 = ((r.max.y * ppp).ceil() + 1.0).clamp(y0, h);
    (x1 > x0 && y1 > y0).then_some((x0 as u32, y0 as u32, (x1 - x0) as u32, (y1 - y0) as u32))
}

/// `rects` merged until no two overlap: each overlapping pair becomes its bounds.
fn disjoint(mut rects: Vec<PixelRect>) -> Vec<PixelRect> {
    let overlap = |a: PixelRect, b: PixelRect| a.0 < b.0 + b.2 && b.0 < a.0 + a.2 && a.1 < b.1 + b.3 && b.1 < a.1 + a.3;
    let bounds = |a: PixelRect, b: PixelRect| {
        let (x0, y0) = (a.0.min(b.0), a.1.min(b.1));
        let (x1, y1) = ((a.0 + a.2).max(b.0 + b.2), (a.1 + a.3).max(b.1 + b.3));
        (x0, y0, x1 - x0, y1 - y0)
    };
    let mut merged = true;
    while merged {
        merged = false;
        'pairs: for i in 0..rects.len() {
            for j in i + 1..rects.len() {
                if overlap(rects[i], rects[j]) {
                    rects[i] = bounds(rects[i], rects[j]);
                    rects.swap_remove(j);
                    merged = true;
                    break 'pairs;
                }
            }
        }
    }
    rects
}

/// The panels' pixels, kept between frames (see the module documentation). It notices a change of the
/// screen, the target or the panels' colour itself; a change of egui's meshes or textures the caller
/// reports ([`PanelCache::changed`], [`PanelCache::invalidate`]), having compared them when egui ran
/// ([`changes`]).
#[derive(Default)]
pub struct PanelCache {
    texture: Option<wgpu::Texture>,
    /// What the texture holds the panels for, if it holds them: cleared by [`PanelCache::invalidate`].
    painted: Option<PanelKey>,
    /// Where the texture's panels are out of date though `painted` holds (points): painted again by
    /// the next [`PanelCache::paint`].
    stale: Vec<egui::Rect>,
    /// A texture like `texture` cleared to the panels' colour, and what for: copied in where the
    /// panels are painted again in part, as the clear that starts a whole paint.
    blank: Option<(wgpu::Texture, PanelKey)>,
    /// The target of the last paint and the map's rectangle in it: outside the rectangle the target
    /// holds the kept panels' pixels (if [`WindowFrame::target_kept`] says it kept them).
    last_target: Option<(wgpu::Texture, PixelRect)>,
}

/// The most stale rectangles [`PanelCache`] keeps before it paints the panels whole instead.
const MAX_STALE: usize = 256;

/// The screen and the panels' colour (as bits) the panels are painted for.
type PanelKey = (Screen, [u64; 4]);

/// What [`PanelCache::paint`] did with the panels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PanelPaint {
    /// Their kept pixels were copied in as they were.
    Reused,
    /// They were painted again where they changed, and the rest kept.
    InPart,
    /// They were painted whole.
    Whole,
}

impl PanelCache {
    /// Can `target` be painted from the cache? It must take copies, and the map its format.
    pub fn supports(target: &wgpu::Texture, map: &wgpu::Texture) -> bool {
        target.usage().contains(wgpu::TextureUsages::COPY_DST)
            && map.usage().contains(wgpu::TextureUsages::COPY_SRC)
            && target.format() == map.format()
    }

    /// The panels changed (egui's textures, say) in ways not told in rectangles: the next paint paints
    /// them whole.
    pub fn invalidate(&mut self) {
        self.painted = None;
        self.stale.clear();
    }

    /// egui's meshes changed as `changes` says (from the meshes painted last to those the next paint
    /// is given): the next paint paints the panels again there, or whole.
    pub fn changed(&mut self, changes: Changes) {
        match changes {
            Changes::All => self.invalidate(),
            // Nothing to note while the panels are to be painted whole anyway; past a few hundred
            // rectangles (frames skipped for long, say), painting them whole is cheaper too.
            Changes::Within(_) if self.painted.is_none() => {}
            Changes::Within(rects) if self.stale.len() + rects.len() > MAX_STALE => self.invalidate(),
            Changes::Within(rects) => self.stale.extend(rects),
        }
    }

    /// Paints `frame` into `target` (which [`PanelCache::supports`]); the painter must hold
    /// `frame.jobs` prepared. Returns what became of the panels' pixels.
    pub fn paint(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        painter: &EguiPainter,
        target: &wgpu::Texture,
        frame: &WindowFrame,
    ) -> PanelPaint {
        let fits = |t: &wgpu::Texture| t.size() == target.size() && t.format() == target.format();
        if self.texture.as_ref().is_some_and(|t| !fits(t)) {
            self.texture = None;
            self.invalidate();
        }
        let texture = |label| crate::render::kept_texture(device, label, target.format(), target.size());
        let c = frame.panel;
        let key = (frame.screen, [c.r, c.g, c.b, c.a].map(f64::to_bits));
        let panels = self.texture.get_or_insert_with(|| texture("vrcsim panels"));
        let view = panels.create_view(&wgpu::TextureViewDescriptor::default());
        let map = map_rect(frame.map, frame.map_origin, target);
        // The target already holds the panels outside the map as they were when last copied in.
        let holds_panels = frame.target_kept
            && map.is_some()
            && self
                .last_target
                .as_ref()
                .is_some_and(|(t, m)| t == target && Some(*m) == map);
        self.last_target = None;
        let mut repainted = Vec::new();
        let painted = if self.painted != Some(key) {
            // The whole of egui, as the single pass paints it, minus the map under it: only the pixels
            // outside the map's rectangle are used.
            let mut pass = crate::render::begin_clear_pass(encoder, &view, frame.panel, "vrcsim panels");
            painter.paint(&mut pass, frame.jobs, frame.screen);
            self.painted = Some(key);
            self.stale.clear();
            PanelPaint::Whole
        } else {
            // Where the kept panels are stale, in pixels.
            let rects = disjoint(
                self.stale
                    .drain(..)
                    .filter_map(|r| pixels_around(r, frame.screen))
                    .collect(),
            );
            if rects.is_empty() {
                PanelPaint::Reused
            } else {
                let blank = match &self.blank {
                    Some((blank, k)) if *k == key && fits(blank) => blank,
                    _ => {
                        let blank = texture("vrcsim panels' background");
                        let view = blank.create_view(&wgpu::TextureViewDescriptor::default());
                        drop(crate::render::begin_clear_pass(
                            encoder,
                            &view,
                            frame.panel,
                            "vrcsim panels' background",
                        ));
                        &self.blank.insert((blank, key)).0
                    }
                };
                // Within each stale rectangle, what a whole paint gives there: the clear (copied from
                // the blank texture), then every mesh, scissored to the rectangle too.
                for &(x, y, w, h) in &rects {
                    copy_rect(encoder, (blank, (x, y)), (panels, (x, y)), (w, h));
                }
                let mut pass = crate::render::begin_pass(encoder, &view, wgpu::LoadOp::Load, "vrcsim panels, in part");
                for &rect in &rects {
                    painter.paint_within(&mut pass, frame.jobs, frame.screen, Some(rect));
                }
                repainted = rects;
                PanelPaint::InPart
            }
        };
        match painted {
            // Outside the map the target holds the panels' pixels but where they were painted again.
            PanelPaint::Reused | PanelPaint::InPart if holds_panels => {
                for &(x, y, w, h) in &repainted {
                    copy_rect(encoder, (panels, (x, y)), (target, (x, y)), (w, h));
                }
            }
            _ => encoder.copy_texture_to_texture(panels.as_image_copy(), target.as_image_copy(), target.size()),
        }
        let Some(map) = map else {
            return painted;
        };
        if frame.target_kept {
            self.last_target = Some((target.clone(), map));
        }
        let (x, y, w, h) = map;
        copy_rect(encoder, (frame.map, (0, 0)), (target, (x, y)), (w, h));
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
        painted
    }
}

/// Copies the `size` (pixels) at `from`'s point into `to`'s point.
fn copy_rect(
    encoder: &mut wgpu::CommandEncoder,
    from: (&wgpu::Texture, (u32, u32)),
    to: (&wgpu::Texture, (u32, u32)),
    (width, height): (u32, u32),
) {
    fn at<'a>((texture, (x, y)): (&'a wgpu::Texture, (u32, u32))) -> wgpu::TexelCopyTextureInfo<'a> {
        wgpu::TexelCopyTextureInfo {
            origin: wgpu::Origin3d { x, y, z: 0 },
            ..texture.as_image_copy()
        }
    }
    let size = wgpu::Extent3d {
        width,
        height,
        depth_or_array_layers: 1,
    };
    encoder.copy_texture_to_texture(at(from), at(to), size);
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
    fn meshes_differ_within_the_bounds_of_their_differing_triangles_or_clip_rectangles() {
        use egui::{Color32, Rect, pos2};
        // Two triangles: one at x..x+1, one at 5..6 (y from 0 to 1).
        let mesh = |x: f32, more: bool| {
            let mut m = egui::Mesh::default();
            for (x, c) in [(x, Color32::RED), (5.0, Color32::BLUE)] {
                let i = m.vertices.len() as u32;
                m.colored_vertex(pos2(x, 0.0), c);
                m.colored_vertex(pos2(x, 1.0), c);
                m.colored_vertex(pos2(x + 1.0, 0.0), c);
                m.add_triangle(i, i + 1, i + 2);
            }
            if more {
                m.colored_vertex(pos2(8.0, 2.0), Color32::RED);
                m.add_triangle(0, 1, 6);
            }
            m
        };
        let clip = |c: f32| Rect::from_min_max(pos2(0.0, 0.0), pos2(c, c));
        let job = |c: f32, x: f32, more: bool| ClippedPrimitive {
            clip_rect: clip(c),
            primitive: Primitive::Mesh(mesh(x, more)),
        };
        let within = |a: &[ClippedPrimitive], b: &[ClippedPrimitive]| match changes(a, b) {
            Changes::Within(r) => r,
            Changes::All => panic!("not comparable"),
        };
        let same = [job(10.0, 1.0, false)];
        assert_eq!(within(&same, &same), vec![], "the same meshes");
        // The first triangle moved from x = 1 to x = 2: both its places, not the second triangle.
        let moved = within(&same, &[job(10.0, 2.0, false)]);
        assert_eq!(moved, vec![Rect::from_min_max(pos2(1.0, 0.0), pos2(3.0, 1.0))]);
        // A triangle more: its bounds, whatever its vertices' order.
        let grown = within(&same, &[job(10.0, 1.0, true)]);
        assert_eq!(grown, vec![Rect::from_min_max(pos2(1.0, 0.0), pos2(8.0, 2.0))]);
        // Bounds are cut to the clip rectangle: none of the change shows in a 1.5-point clip.
        assert_eq!(
            within(&[job(1.5, 1.0, false)], &[job(1.5, 2.0, false)]),
            vec![Rect::from_min_max(pos2(1.0, 0.0), pos2(1.5, 1.0))]
        );
        // A change just outside the clip is left out; one touching its edge is kept, with no width:
        // a scissor rounded to the nearest pixel may take in the pixel that edge falls in.
        assert_eq!(within(&[job(0.5, 1.0, false)], &[job(0.5, 2.0, false)]), vec![]);
        assert_eq!(
            within(&[job(1.0, 1.0, false)], &[job(1.0, 2.0, false)]),
            vec![Rect::from_min_max(pos2(1.0, 0.0), pos2(1.0, 1.0))]
        );
        // Another clip rectangle: anywhere in either.
        assert_eq!(within(&same, &[job(11.0, 1.0, false)]), vec![clip(10.0), clip(11.0)]);
        // Another number of meshes: anything.
        assert_eq!(
            changes(&same, &[job(10.0, 1.0, false), job(10.0, 1.0, false)]),
            Changes::All
        );
    }

    #[test]
    fn the_cache_notes_stale_rectangles_only_for_panels_it_holds_and_only_so_many() {
        let r = egui::Rect::from_min_max(egui::pos2(1.0, 1.0), egui::pos2(2.0, 2.0));
        let mut cache = PanelCache::default();
        cache.changed(Changes::Within(vec![r]));
        assert!(
            cache.stale.is_empty(),
            "nothing painted yet: the next paint paints whole"
        );
        let screen = Screen {
            size_px: [10, 10],
            pixels_per_point: 1.0,
        };
        cache.painted = Some((screen, [0; 4]));
        cache.changed(Changes::Within(vec![r, r]));
        assert_eq!(cache.stale.len(), 2);
        cache.changed(Changes::All);
        assert!(cache.painted.is_none() && cache.stale.is_empty());
        cache.painted = Some((screen, [0; 4]));
        cache.changed(Changes::Within(vec![r; MAX_STALE]));
        assert_eq!(cache.stale.len(), MAX_STALE);
        cache.changed(Changes::Within(vec![r]));
        assert!(
            cache.painted.is_none() && cache.stale.is_empty(),
            "too many: painted whole"
        );
    }

    #[test]
    fn stale_rectangles_become_disjoint_pixels_with_a_pixel_to_spare() {
        let screen = Screen {
            size_px: [100, 50],
            pixels_per_point: 2.0,
        };
        let r = |x0, y0, x1, y1| egui::Rect::from_min_max(egui::pos2(x0, y0), egui::pos2(x1, y1));
        // (1.2, 1.2)-(2.6, 3.0) points are (2.4, 2.4)-(5.2, 6) pixels: 1..7 by 1..7 with the spare.
        assert_eq!(pixels_around(r(1.2, 1.2, 2.6, 3.0), screen), Some((1, 1, 6, 6)));
        // Cut to the screen; nothing when off it.
        assert_eq!(pixels_around(r(-5.0, 20.0, 60.0, 40.0), screen), Some((0, 39, 100, 11)));
        assert_eq!(pixels_around(r(70.0, 0.0, 80.0, 5.0), screen), None);
        // Overlapping rectangles merge, transitively; touching or apart ones stay.
        let mut merged = disjoint(vec![
            (0, 0, 10, 10),
            (20, 0, 10, 10),
            (5, 5, 20, 2),
            (30, 0, 5, 5),
            (0, 40, 5, 5),
        ]);
        merged.sort_unstable();
        assert_eq!(merged, vec![(0, 0, 30, 10), (0, 40, 5, 5), (30, 0, 5, 5)]);
    }
}

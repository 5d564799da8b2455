//! Text: scene labels, the legend box and the grid's metre numbers, drawn by egui into the same pass.
//!
//! How it works: this is the one layer without its own WGSL; glyph rasterisation and the font atlas
//! are egui's (`default_fonts`), drawn by the project's [`EguiPainter`] (no dithering, one texture
//! sample at the texel centre, nearest: [`EguiPainter::texel_aligned`]; egui snaps text to pixels at
//! 1 pixel per point, so any adapter reads the atlas's texels as they are, as egui-wgpu's software
//! filtering would, at a fraction of its cost on a software rasteriser). Each frame that has any text
//! runs one egui pass with a background-layer painter (no widgets, 1 pixel per point),
//! tessellates it, uploads font-atlas changes and vertices, and paints after the SDF layers. Frames
//! without text skip egui entirely. The `egui::Context` kept here is only the font and layout cache.
//! Labels that stand back in a crowd ([`Label::hide_in_crowd`], robots' names) are all left out while
//! more than [`CROWD_LABELS`] of them are anchored in view; the others are decluttered (below).

use super::camera::Camera;
use super::egui_paint::{EguiPainter, Screen};
use super::grid;
use crate::scene::{Align, Anchor, CROWD_LABELS, Label, LegendEntry, Rgba, Scene};
use egui::{Align2, Color32, FontId, Pos2, Rect, Stroke, StrokeKind, Vec2 as EVec2};
use std::collections::HashMap;

/// Scenes with more world-anchored labels than this are decluttered ([`paint_label`]); a few robots'
/// names are always all shown, even where they overlap.
const DECLUTTER_ABOVE: usize = 12;

/// Label sizes [`Declutter`] keeps before it starts afresh (a swarm's names are a few thousand).
const MAX_KEPT_SIZES: usize = 20_000;

/// Legend layout, pixels.
const LEGEND_MARGIN: f32 = 8.0;
const LEGEND_PADDING: f32 = 6.0;
const LEGEND_ROW: f32 = 18.0;
const LEGEND_SWATCH: f32 = 12.0;
const LEGEND_TEXT: f32 = 13.0;

pub(super) struct TextRenderer {
    ctx: egui::Context,
    painter: EguiPainter,
    /// Grid numbers this frame (scratch).
    grid_labels: Vec<Label>,
    primitives: Vec<egui::ClippedPrimitive>,
    /// Where this frame's world-anchored labels went, and the sizes of the texts laid out so far
    /// (see [`paint_label`]).
    declutter: Declutter,
    screen: Screen,
    to_free: Vec<egui::TextureId>,
}

impl TextRenderer {
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        Self {
            ctx: egui::Context::default(),
            painter: EguiPainter::new(device, format).texel_aligned(),
            grid_labels: Vec::new(),
            primitives: Vec::new(),
            declutter: Declutter::default(),
            screen: Screen {
                size_px: [1, 1],
                pixels_per_point: 1.0,
            },
            to_free: Vec::new(),
        }
    }

    pub fn prepare(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, scene: &Scene, camera: &Camera) {
        self.primitives.clear();
        self.grid_labels.clear();
        if let Some(g) = &scene.grid {
            grid::number_labels(g, camera, &mut self.grid_labels);
        }
        if self.grid_labels.is_empty() && scene.labels.is_empty() && scene.legend.is_empty() {
            return;
        }
        let size = camera.size_f32();
        let input = egui::RawInput {
            screen_rect: Some(Rect::from_min_size(Pos2::ZERO, EVec2::new(size.x, size.y))),
            ..egui::RawInput::default()
        };
        let grid_labels = &self.grid_labels;
        let declutter_state = &mut self.declutter;
        declutter_state.begin_frame(EVec2::new(size.x, size.y));
        // Labels that stand back in a crowd are drawn only while few of them are in view.
        let map = declutter_state.map_rect();
        let in_view = |l: &&Label| match l.anchor {
            Anchor::World(p) => {
                let q = camera.world_to_pixel(p);
                map.contains(Pos2::new(q.x, q.y))
            }
            Anchor::Screen(_) => true,
        };
        let crowd = scene.labels.iter().filter(|l| l.hide_in_crowd).filter(in_view).count();
        let crowded = crowd > CROWD_LABELS;
        let shown = || scene.labels.iter().filter(move |l| !(crowded && l.hide_in_crowd));
        let world_labels = shown().filter(|l| matches!(l.anchor, Anchor::World(_))).count();
        let declutter = world_labels > DECLUTTER_ABOVE;
        let mut output = self.ctx.run_pass(input, |ctx| {
            let painter = ctx.layer_painter(egui::LayerId::background());
            for label in grid_labels.iter().chain(shown()) {
                paint_label(&painter, label, camera, declutter.then_some(&mut *declutter_state));
            }
            paint_legend(&painter, &scene.legend, scene.background, size.x);
        });
        let mut textures = std::mem::take(&mut output.textures_delta);
        for (id, deltas) in &textures.set {
            for delta in deltas {
                self.painter.update_texture(device, queue, *id, delta);
            }
        }
        self.to_free.extend(textures.free.drain());
        // Every delta is applied above (or queued in `to_free`).
        textures.clear();
        let shapes = std::mem::take(&mut output.shapes);
        self.primitives = self.ctx.tessellate(shapes, output.pixels_per_point);
        self.screen = Screen {
            size_px: [camera.size_px.0.max(1), camera.size_px.1.max(1)],
            pixels_per_point: output.pixels_per_point,
        };
        self.painter.prepare(device, queue, &self.primitives, self.screen);
    }

    pub fn paint(&self, pass: &mut wgpu::RenderPass<'static>) {
        if !self.primitives.is_empty() {
            self.painter.paint(pass, &self.primitives, self.screen);
        }
    }

    /// Frees the textures egui no longer needs, after the frame that last used them was recorded.
    pub fn finish(&mut self) {
        for id in self.to_free.drain(..) {
            self.painter.free_texture(id);
        }
    }
}

fn color32(c: Rgba) -> Color32 {
    Color32::from_rgba_unmultiplied(c[0], c[1], c[2], c[3])
}

fn align2(a: Align) -> Align2 {
    match a {
        Align::TopLeft => Align2::LEFT_TOP,
        Align::TopRight => Align2::RIGHT_TOP,
        Align::Center => Align2::CENTER_CENTER,
        Align::BottomLeft => Align2::LEFT_BOTTOM,
        Align::BottomRight => Align2::RIGHT_BOTTOM,
    }
}

/// What decluttering keeps: where this frame's world-anchored labels went, pixels, and the size of
/// each text laid out so far, by font size, so that a label left out is not laid out at all: egui's
/// layout costs CPU time even from its cache, and a zoomed-out swarm leaves out most of its names. A size is the galley's own, and egui lays the same text in the same font
/// out the same way (this context's fonts and scale never change).
///
/// The placed rectangles are also listed by the [`DECLUTTER_CELL`]-pixel cells of the map they touch,
/// so a new label is checked against the labels near it, not every one placed (a zoomed-out swarm of
/// 10,000 robots places about a thousand).
#[derive(Debug, Default)]
struct Declutter {
    /// This frame's map size, pixels: a label must reach into the map.
    map: EVec2,
    placed: Vec<Rect>,
    /// Indices into `placed` by cell, row-major, `columns` cells a row.
    cells: Vec<Vec<u32>>,
    columns: usize,
    rows: usize,
    sizes: HashMap<u32, HashMap<String, EVec2>>,
}

/// Side of a [`Declutter`] cell, pixels: about a short label's width.
const DECLUTTER_CELL: f32 = 32.0;

impl Declutter {
    /// Starts a frame on a map of `size` pixels.
    fn begin_frame(&mut self, size: EVec2) {
        self.map = size;
        self.placed.clear();
        let count = |px: f32| ((px / DECLUTTER_CELL).ceil() as usize).max(1);
        (self.columns, self.rows) = (count(size.x), count(size.y));
        let cells = self.columns * self.rows;
        self.cells.truncate(cells);
        self.cells.iter_mut().for_each(Vec::clear);
        self.cells.resize_with(cells, Vec::new);
        if self.sizes.values().map(HashMap::len).sum::<usize>() > MAX_KEPT_SIZES {
            self.sizes.clear();
        }
    }

    /// The cells `rect` touches, edges included, clamped to the map's (two rectangles that
    /// intersect, edges included, share one).
    fn cells_of(&self, rect: Rect) -> impl Iterator<Item = usize> + use<> {
        let cell = |v: f32, n: usize| ((v / DECLUTTER_CELL).floor().max(0.0) as usize).min(n - 1);
        let columns = cell(rect.min.x, self.columns)..=cell(rect.max.x, self.columns);
        let rows = cell(rect.min.y, self.rows)..=cell(rect.max.y, self.rows);
        let width = self.columns;
        rows.flat_map(move |r| columns.clone().map(move |c| r * width + c))
    }

    /// This frame's map, pixels (origin top-left).
    fn map_rect(&self) -> Rect {
        Rect::from_min_size(Pos2::ZERO, self.map)
    }

    /// Whether a label at `rect` may be painted: on the map and clear of every label placed.
    fn fits(&self, rect: Rect) -> bool {
        self.map_rect().intersects(rect) && !self.overlaps_placed(rect)
    }

    fn overlaps_placed(&self, rect: Rect) -> bool {
        self.cells_of(rect)
            .any(|c| self.cells[c].iter().any(|&i| self.placed[i as usize].intersects(rect)))
    }

    fn place(&mut self, rect: Rect) {
        let index = self.placed.len() as u32;
        self.placed.push(rect);
        for c in self.cells_of(rect) {
            self.cells[c].push(index);
        }
    }
}

/// Paints `label`. When decluttering (`declutter` given), a world-anchored label (a robot's name, say)
/// that would fall off the map or overlap one painted before it this frame (kept in `placed`) is left
/// out, so a zoomed-out swarm shows a readable subset instead of a smear of overlapping names; zooming in
/// brings them back. Screen-anchored text (HUD, pointer readout) is always painted.
fn paint_label(painter: &egui::Painter, label: &Label, camera: &Camera, declutter: Option<&mut Declutter>) {
    let (at, world) = match label.anchor {
        Anchor::World(p) => (camera.world_to_pixel(p), true),
        Anchor::Screen(p) => (p, false),
    };
    if !(at.is_finite() && label.size_px.is_finite() && label.size_px > 0.0) {
        return;
    }
    let color = color32(label.color);
    let font = FontId::proportional(label.size_px);
    let place = |size: EVec2| align2(label.align).anchor_size(Pos2::new(at.x, at.y), size);
    let mut galley = None;
    if world && let Some(d) = declutter {
        let known = d
            .sizes
            .get(&label.size_px.to_bits())
            .and_then(|sizes| sizes.get(label.text.as_str()))
            .copied();
        let size = known.unwrap_or_else(|| {
            let laid_out = painter.layout_no_wrap(label.text.clone(), font.clone(), color);
            let size = laid_out.size();
            d.sizes
                .entry(label.size_px.to_bits())
                .or_default()
                .insert(label.text.clone(), size);
            galley = Some(laid_out);
            size
        });
        let rect = place(size);
        if !d.fits(rect) {
            return;
        }
        d.place(rect);
    }
    let galley = galley.unwrap_or_else(|| painter.layout_no_wrap(label.text.clone(), font, color));
    painter.galley(place(galley.size()).min, galley, color);
}

/// The legend: a box in the top-right corner, one row per entry (swatch, text), its colours chosen
/// to contrast with the background.
fn paint_legend(painter: &egui::Painter, legend: &[LegendEntry], background: Rgba, width: f32) {
    if legend.is_empty() {
        return;
    }
    let luminance =
        0.299 * f32::from(background[0]) + 0.587 * f32::from(background[1]) + 0.114 * f32::from(background[2]);
    let text_color = if luminance > 128.0 {
        Color32::from_rgb(30, 30, 30)
    } else {
        Color32::from_rgb(230, 230, 230)
    };
    let galleys: Vec<_> = legend
        .iter()
        .map(|e| painter.layout_no_wrap(e.text.clone(), FontId::proportional(LEGEND_TEXT), text_color))
        .collect();
    let text_width = galleys.iter().map(|g| g.size().x).fold(0.0, f32::max);
    let box_size = EVec2::new(
        2.0 * LEGEND_PADDING + LEGEND_SWATCH + LEGEND_PADDING + text_width,
        2.0 * LEGEND_PADDING + LEGEND_ROW * legend.len() as f32,
    );
    let min = Pos2::new((width - LEGEND_MARGIN - box_size.x).round(), LEGEND_MARGIN);
    let frame = Rect::from_min_size(min, box_size);
    let fill = Color32::from_rgba_unmultiplied(background[0], background[1], background[2], 230);
    painter.rect(
        frame,
        3.0,
        fill,
        Stroke::new(1.0, text_color.gamma_multiply(0.5)),
        StrokeKind::Inside,
    );
    for (row, (entry, galley)) in legend.iter().zip(galleys).enumerate() {
        let top = min.y + LEGEND_PADDING + LEGEND_ROW * row as f32;
        let swatch = Rect::from_min_size(
            Pos2::new(min.x + LEGEND_PADDING, top + (LEGEND_ROW - LEGEND_SWATCH) * 0.5),
            EVec2::splat(LEGEND_SWATCH),
        );
        painter.rect_filled(swatch, 2.0, color32(entry.color));
        let text_pos = Pos2::new(
            swatch.max.x + LEGEND_PADDING,
            top + ((LEGEND_ROW - galley.size().y) * 0.5).round(),
        );
        painter.galley(text_pos, galley, text_color);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Vec2;

    /// The cells find the same overlaps as checking every placed rectangle: labels placed greedily,
    /// as the map does, at random, on edges and across the map's border.
    #[test]
    fn declutter_cells_place_what_checking_every_label_places() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        let map = EVec2::new(300.0, 200.0);
        let mut d = Declutter::default();
        for frame in 0..3 {
            d.begin_frame(map);
            let mut every: Vec<Rect> = Vec::new();
            for i in 0..800 {
                let min = if i % 5 == 0 {
                    // On a cell's edge, or past the map's.
                    Pos2::new(
                        32.0 * rng.random_range(-1..10) as f32,
                        32.0 * rng.random_range(-1..7) as f32,
                    )
                } else {
                    Pos2::new(rng.random_range(-40.0..320.0), rng.random_range(-20.0..210.0))
                };
                let rect = Rect::from_min_size(
                    min,
                    EVec2::new(rng.random_range(0.0..70.0), rng.random_range(0.0..20.0)),
                );
                let brute = every.iter().any(|r| r.intersects(rect));
                assert_eq!(d.overlaps_placed(rect), brute, "frame {frame}, label {i}: {rect:?}");
                if !brute {
                    every.push(rect);
                    d.place(rect);
                }
            }
            assert_eq!(d.placed, every);
            assert!(every.len() > 50, "{} placed", every.len());
        }
    }

    #[test]
    fn overlapping_or_off_map_world_labels_are_left_out_and_screen_labels_kept() {
        let ctx = egui::Context::default();
        // 100 px per metre on a 200 x 100 map centred on the origin.
        let camera = Camera::new(Vec2::ZERO, 100.0, (200, 100));
        let label = |anchor| Label {
            anchor,
            align: Align::Center,
            text: "F1".to_owned(),
            size_px: 12.0,
            color: [0, 0, 0, 255],
            hide_in_crowd: false,
        };
        let mut declutter = Declutter::default();
        let input = egui::RawInput {
            screen_rect: Some(Rect::from_min_size(Pos2::ZERO, EVec2::new(200.0, 100.0))),
            ..egui::RawInput::default()
        };
        // Twice: the second frame places the labels from the sizes the first laid out.
        for frame in 0..2 {
            declutter.begin_frame(EVec2::new(200.0, 100.0));
            let mut out = ctx.run_pass(input.clone(), |ctx| {
                let p = ctx.layer_painter(egui::LayerId::background());
                // Painted; 1 px away: overlaps it, left out; 50 px away: painted; off the map: left out.
                for x in [0.0, 0.01, 0.5, 5.0] {
                    paint_label(
                        &p,
                        &label(Anchor::World(Vec2::new(x, 0.0))),
                        &camera,
                        Some(&mut declutter),
                    );
                }
                // Screen text on top of the first: always painted.
                let at = camera.world_to_pixel(Vec2::ZERO);
                paint_label(&p, &label(Anchor::Screen(at)), &camera, Some(&mut declutter));
                // Not decluttering: painted, overlap or not.
                paint_label(&p, &label(Anchor::World(Vec2::new(0.01, 0.0))), &camera, None);
            });
            out.textures_delta.clear(); // the font atlas: no GPU here to upload it to
            assert_eq!(declutter.placed.len(), 2, "frame {frame}: {:?}", declutter.placed);
            assert_eq!(out.shapes.len(), 4, "frame {frame}");
            assert_eq!(declutter.sizes.len(), 1, "one font size");
        }
    }
}

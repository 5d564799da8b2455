//! The metre grid behind everything: minor lines every `spacing_m`, the x = 0 and y = 0 axes in the
//! axis colour, and (when asked) the metre numbers along the view's bottom and left edges.
//!
//! How it works: the camera's visible rectangle says which lines can be seen; each becomes one
//! [`GridLineInstance`] (its world coordinate, orientation, half-width and colour), the minor lines
//! first and the two axes last so they lie on top. The vertex shader spans each line's quad across
//! the whole view, a pixel wider than the line on either side, and the fragment shader shades the
//! pixel centre's distance to the line with the usual `clamp(0.5 - d, 0, 1)` edge (minor lines 1 px,
//! axes 2 px). So only the few pixels near a line are shaded, where a full-screen pass would shade
//! every pixel of the view. When lines would come closer than [`MIN_LINE_GAP_PX`] the spacing is coarsened by
//! factors of 10. The numbers are ordinary labels handed to the text pass, spaced at least
//! [`MIN_LABEL_GAP_PX`] apart.

use super::PipelineShared;
use super::buffer::Instanced;
use super::camera::Camera;
use super::gpu_types::GridLineInstance;
use crate::scene::{Align, Anchor, Grid, Label, Vec2};

/// Closest two grid lines may come before the spacing is multiplied by 10, pixels.
pub(super) const MIN_LINE_GAP_PX: f32 = 6.0;
/// Closest two edge numbers may come, pixels.
pub(super) const MIN_LABEL_GAP_PX: f32 = 48.0;
/// Size of the edge numbers, pixels.
const LABEL_SIZE_PX: f32 = 11.0;
/// Half-widths of minor lines and axes, pixels.
const LINE_HALF_WIDTH_PX: f32 = 0.5;
const AXIS_HALF_WIDTH_PX: f32 = 1.0;
/// Most lines per direction (a 4K view at the densest spacing needs ~640).
const MAX_LINES: i64 = 2000;

pub(super) struct GridRenderer(Instanced<GridLineInstance>);

impl GridRenderer {
    pub fn new(shared: &PipelineShared<'_>) -> Self {
        let module = super::shader::module(shared.device, "grid.wgsl", include_str!("../../shaders/grid.wgsl"));
        Self(Instanced::new(
            shared,
            "vrcsim grid",
            &module,
            &GridLineInstance::ATTRIBUTES,
        ))
    }

    pub fn prepare(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, grid: Option<&Grid>, camera: &Camera) {
        let staging = &mut self.0.instances.staging;
        staging.clear();
        if let Some(grid) = grid {
            grid_lines(grid, camera, staging);
        }
        self.0.upload(device, queue);
    }

    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>) {
        self.0.paint(pass);
    }
}

/// The visible minor lines (not through 0), then the visible axes.
pub(super) fn grid_lines(grid: &Grid, camera: &Camera, out: &mut Vec<GridLineInstance>) {
    let Some(step) = drawn_spacing(grid.spacing_m, camera.pixels_per_metre) else {
        return;
    };
    // Grow the view by the widest line so lines whose edge just shows are kept.
    let view = camera
        .visible_bounds()
        .expanded(2.0 * AXIS_HALF_WIDTH_PX / camera.pixels_per_metre);
    let ranges = [(1u32, view.min.x, view.max.x), (0u32, view.min.y, view.max.y)];
    for (vertical, lo, hi) in ranges {
        let first = (lo / step).ceil() as i64;
        let last = ((hi / step).floor() as i64).min(first + MAX_LINES);
        out.extend((first..=last).filter(|&i| i != 0).map(|i| GridLineInstance {
            value_m: i as f32 * step,
            vertical,
            half_width_px: LINE_HALF_WIDTH_PX,
            color: grid.line,
        }));
    }
    for (vertical, lo, hi) in ranges {
        if lo <= 0.0 && 0.0 <= hi {
            out.push(GridLineInstance {
                value_m: 0.0,
                vertical,
                half_width_px: AXIS_HALF_WIDTH_PX,
                color: grid.axis,
            });
        }
    }
}

/// The spacing actually drawn: the scene's, times 10 until lines are at least
/// [`MIN_LINE_GAP_PX`] apart; `None` for a spacing that is not a positive finite number.
pub(super) fn drawn_spacing(spacing_m: f32, pixels_per_metre: f32) -> Option<f32> {
    if !(spacing_m.is_finite() && spacing_m > 0.0) {
        return None;
    }
    let mut s = spacing_m;
    // Bounded: 40 decades covers every zoom the camera allows.
    for _ in 0..40 {
        if s * pixels_per_metre >= MIN_LINE_GAP_PX {
            return Some(s);
        }
        s *= 10.0;
    }
    None
}

/// The metre numbers along the bottom (x) and left (y) edges, as screen-anchored labels.
pub(super) fn number_labels(grid: &Grid, camera: &Camera, out: &mut Vec<Label>) {
    if !grid.labels {
        return;
    }
    let Some(line_step) = drawn_spacing(grid.spacing_m, camera.pixels_per_metre) else {
        return;
    };
    // Label every k-th line, k in 1, 2, 5, 10, 20, 50, ...
    let mut step = line_step;
    'outer: for decade in [1.0f32, 10.0, 100.0, 1000.0, 10000.0] {
        for k in [1.0, 2.0, 5.0] {
            step = line_step * k * decade;
            if step * camera.pixels_per_metre >= MIN_LABEL_GAP_PX {
                break 'outer;
            }
        }
    }
    let decimals = if step >= 1.0 {
        0
    } else {
        (-step.log10()).ceil().clamp(0.0, 6.0) as usize
    };
    let view = camera.visible_bounds();
    let (w, h) = (camera.size_px.0 as f32, camera.size_px.1 as f32);
    let margin = 3.0;
    let mut push = |value: f32, anchor: Vec2, align: Align| {
        // Avoid "-0".
        let value = if value.abs() < step * 1e-3 { 0.0 } else { value };
        out.push(Label {
            anchor: Anchor::Screen(anchor),
            align,
            text: format!("{value:.decimals$}"),
            size_px: LABEL_SIZE_PX,
            color: grid.axis,
            hide_in_crowd: false,
        });
    };
    let first = (view.min.x / step).ceil() as i64;
    let last = (view.max.x / step).floor() as i64;
    for i in first..=last.min(first + 200) {
        let x = i as f32 * step;
        let px = camera.world_to_pixel(Vec2::new(x, 0.0)).x;
        // Leave the bottom-left corner to the y numbers.
        if px > 24.0 && px < w - 12.0 {
            push(x, Vec2::new(px + margin, h - margin), Align::BottomLeft);
        }
    }
    let first = (view.min.y / step).ceil() as i64;
    let last = (view.max.y / step).floor() as i64;
    for i in first..=last.min(first + 200) {
        let y = i as f32 * step;
        let py = camera.world_to_pixel(Vec2::new(0.0, y)).y;
        if py > 12.0 && py < h - 16.0 {
            push(y, Vec2::new(margin, py - 1.0), Align::BottomLeft);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spacing_coarsens_when_dense() {
        assert_eq!(drawn_spacing(1.0, 50.0), Some(1.0));
        assert_eq!(drawn_spacing(1.0, 2.0), Some(10.0));
        assert_eq!(drawn_spacing(0.0, 50.0), None);
        assert_eq!(drawn_spacing(f32::NAN, 50.0), None);
    }

    #[test]
    fn lines_cover_the_view_and_axes_come_last() {
        let grid = Grid {
            spacing_m: 1.0,
            line: [200; 4],
            axis: [0, 0, 0, 255],
            labels: false,
        };
        // 10 m x 6 m visible, centred on (0.5, 0.5): x in [-4.5, 5.5], y in [-2.5, 3.5].
        let cam = Camera::new(Vec2::new(0.5, 0.5), 20.0, (200, 120));
        let mut lines = Vec::new();
        grid_lines(&grid, &cam, &mut lines);
        let vertical = lines.iter().filter(|l| l.vertical == 1 && l.value_m != 0.0).count();
        let horizontal = lines.iter().filter(|l| l.vertical == 0 && l.value_m != 0.0).count();
        assert_eq!((vertical, horizontal), (9, 5));
        let axes = &lines[lines.len() - 2..];
        assert!(axes.iter().all(|l| l.value_m == 0.0 && l.color == grid.axis));
    }

    #[test]
    fn labels_are_spaced_and_named() {
        let grid = Grid {
            spacing_m: 1.0,
            line: [200; 4],
            axis: [0, 0, 0, 255],
            labels: true,
        };
        let cam = Camera::new(Vec2::ZERO, 20.0, (400, 300));
        let mut labels = Vec::new();
        number_labels(&grid, &cam, &mut labels);
        assert!(labels.iter().any(|l| l.text == "5"));
        assert!(labels.iter().any(|l| l.text == "-5"));
        assert!(!labels.iter().any(|l| l.text == "1"), "1 m is only 20 px");
    }
}

//! The map area: shows the scene texture and turns the mouse into camera moves and scene edits.
//!
//! Right or middle drag pans, the wheel zooms about the cursor (the world point under it stays put),
//! left drag moves an obstacle (polygon or disc) or a team's goal (its `goal`, or the last point of
//! its path), and a left click places the goal of a team that plans its path (`AppState::click`). Moves
//! edit the scenario and the running World alike (the run goes on, as it would for a gain); a move that
//! would put a robot's start, or a robot where it is now, inside an obstacle is refused and the status
//! line says so.
//!
//! egui gives positions in points; the camera works in the map texture's physical pixels, so every
//! position and delta is scaled by `pixels_per_point` and taken relative to the map's top-left.

use super::state::{AppState, DragTarget};
use crate::scene::Vec2;

/// How far from a goal marker a press still grabs it, physical pixels.
pub const GRAB_RADIUS_PX: f32 = 12.0;
/// Zoom factor per point of wheel scroll (e^(0.0025 * 40) ≈ 1.1 per notch).
const ZOOM_PER_POINT: f32 = 0.0025;

/// What egui paints in the map area.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapSource {
    /// Nothing: the window draws the scene into the map's rectangle ([`AppState::map_origin_px`],
    /// camera size) under egui's output. On a software rasteriser that costs a fraction of an egui
    /// image, whose every pixel runs egui's textured shader.
    Composited,
    /// A flat placeholder (headless tests).
    Placeholder,
}

/// Lays out the map in all the space left, shows `source` there, sizes the camera to it and handles
/// the mouse.
pub fn map_view(ui: &mut egui::Ui, state: &mut AppState, source: MapSource) {
    let rect = ui.available_rect_before_wrap();
    let response = ui.allocate_rect(rect, egui::Sense::click_and_drag());
    let ppp = ui.ctx().pixels_per_point();
    let size_px = (
        (rect.width() * ppp).round().max(1.0) as u32,
        (rect.height() * ppp).round().max(1.0) as u32,
    );
    state.prepare_camera(size_px);
    state.map_origin_px = (
        (rect.min.x * ppp).round().max(0.0) as u32,
        (rect.min.y * ppp).round().max(0.0) as u32,
    );
    if source == MapSource::Placeholder {
        ui.painter().rect_filled(rect, 0.0, egui::Color32::from_gray(240));
    }
    let to_px = |p: egui::Pos2| Vec2::new((p.x - rect.min.x) * ppp, (p.y - rect.min.y) * ppp);

    if response.hovered() {
        let (scroll, zoom, pointer) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta(), i.pointer.hover_pos()));
        if let Some(p) = pointer {
            let factor = (scroll * ZOOM_PER_POINT).exp() * zoom;
            if (factor - 1.0).abs() > 1e-6 {
                state.camera.zoom_about(factor, to_px(p));
            }
        }
    }
    if response.dragged_by(egui::PointerButton::Secondary) || response.dragged_by(egui::PointerButton::Middle) {
        let d = response.drag_delta() * ppp;
        state.camera.pan_pixels(Vec2::new(d.x, d.y));
    }
    if response.drag_started_by(egui::PointerButton::Primary) {
        let origin = ui.input(|i| i.pointer.press_origin());
        state.drag = origin.and_then(|o| {
            let grab_m = f64::from(GRAB_RADIUS_PX / state.camera.pixels_per_metre);
            state.hit_test(state.pixel_to_world(to_px(o)), grab_m)
        });
    }
    if response.dragged_by(egui::PointerButton::Primary) {
        drag(
            state,
            response.drag_delta() * ppp,
            response.interact_pointer_pos().map(to_px),
        );
    }
    if response.drag_stopped() {
        state.drag = None;
    }
    if response.clicked_by(egui::PointerButton::Primary)
        && let Some(p) = response.interact_pointer_pos()
    {
        state.click(state.pixel_to_world(to_px(p)));
    }
    // The world point under the pointer, in the map's bottom-left corner.
    if response.hovered() {
        let pointer = ui.input(|i| i.pointer.hover_pos());
        if let Some(p) = pointer {
            let w = state.pixel_to_world(to_px(p));
            ui.painter().text(
                rect.left_bottom() + egui::vec2(6.0, -4.0),
                egui::Align2::LEFT_BOTTOM,
                format!("x {:.2} m, y {:.2} m", w.x, w.y),
                egui::FontId::monospace(12.0),
                egui::Color32::from_gray(60),
            );
        }
    }
}

/// One frame of a left drag: `delta_px` is the pointer's move (physical pixels, y down), `at_px`
/// where it is now.
pub fn drag(state: &mut AppState, delta_px: egui::Vec2, at_px: Option<Vec2>) {
    let ppm = f64::from(state.camera.pixels_per_metre);
    match state.drag {
        Some(DragTarget::Obstacle(i)) if delta_px != egui::Vec2::ZERO => {
            let d = glam::DVec2::new(f64::from(delta_px.x) / ppm, -f64::from(delta_px.y) / ppm);
            state.move_obstacle(i, d);
        }
        Some(DragTarget::Goal(i)) if delta_px != egui::Vec2::ZERO => {
            if let Some(p) = at_px {
                let w = state.pixel_to_world(p);
                state.move_goal(i, w);
            }
        }
        _ => {}
    }
}

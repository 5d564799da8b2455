//! The 2-D camera: which world rectangle lands on which pixels.
//!
//! World coordinates are metres with y up; pixel coordinates have their origin at the view's top-left
//! corner with y down, and pixel `(i, j)` covers `[i, i+1) x [j, j+1)` (its centre is at `i + 0.5`).
//! The camera's `center` maps to the middle of the view, `size_px / 2`. Every shader uses the same
//! formula as [`Camera::world_to_pixel`], so CPU-side hit tests and text placement agree with the GPU.

use crate::scene::{Bounds, Vec2};

/// Smallest and largest zoom the camera allows, pixels per metre; keeps the maths finite.
const MIN_PIXELS_PER_METRE: f32 = 1e-4;
const MAX_PIXELS_PER_METRE: f32 = 1e6;

/// Where the view looks and how far it is zoomed in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// World point at the middle of the view, metres.
    pub center: Vec2,
    /// Zoom: on-screen pixels per world metre (typical 20 to 200).
    pub pixels_per_metre: f32,
    /// Size of the view in physical pixels, (width, height).
    pub size_px: (u32, u32),
}

impl Camera {
    /// A camera looking at `center` with the given zoom (clamped to a finite, positive range).
    pub fn new(center: Vec2, pixels_per_metre: f32, size_px: (u32, u32)) -> Self {
        Self {
            center,
            pixels_per_metre: clamp_zoom(pixels_per_metre),
            size_px,
        }
    }

    /// The camera that shows all of `bounds` as large as possible, keeping the aspect ratio (square
    /// pixels, y up). Degenerate bounds (a point, a line) are treated as at least 1 m wide.
    pub fn fit(bounds: Bounds, size_px: (u32, u32)) -> Self {
        let extent = bounds.size().max(Vec2::splat(1e-3));
        let extent = if extent.is_finite() { extent } else { Vec2::ONE };
        let (w, h) = (size_px.0.max(1) as f32, size_px.1.max(1) as f32);
        let ppm = (w / extent.x).min(h / extent.y);
        let center = bounds.center();
        let center = if center.is_finite() { center } else { Vec2::ZERO };
        Self::new(center, ppm, size_px)
    }

    /// View size in pixels as floats.
    pub fn size_f32(&self) -> Vec2 {
        Vec2::new(self.size_px.0 as f32, self.size_px.1 as f32)
    }

    /// World point (metres, y up) to pixel position (origin top-left, y down).
    pub fn world_to_pixel(&self, p: Vec2) -> Vec2 {
        let half = self.size_f32() * 0.5;
        Vec2::new(
            (p.x - self.center.x) * self.pixels_per_metre + half.x,
            (self.center.y - p.y) * self.pixels_per_metre + half.y,
        )
    }

    /// Pixel position (origin top-left, y down) to world point (metres, y up).
    pub fn pixel_to_world(&self, px: Vec2) -> Vec2 {
        let half = self.size_f32() * 0.5;
        Vec2::new(
            self.center.x + (px.x - half.x) / self.pixels_per_metre,
            self.center.y - (px.y - half.y) / self.pixels_per_metre,
        )
    }

    /// The world rectangle the view shows.
    pub fn visible_bounds(&self) -> Bounds {
        let a = self.pixel_to_world(Vec2::ZERO);
        let b = self.pixel_to_world(self.size_f32());
        Bounds {
            min: a.min(b),
            max: a.max(b),
        }
    }

    /// Moves the camera by `delta_m` metres (the picture moves the other way).
    pub fn pan_metres(&mut self, delta_m: Vec2) {
        self.center += delta_m;
    }

    /// Drags the picture by `delta_px` pixels (y down), as a mouse drag does: the world point under
    /// the cursor stays under it.
    pub fn pan_pixels(&mut self, delta_px: Vec2) {
        self.center -= Vec2::new(delta_px.x, -delta_px.y) / self.pixels_per_metre;
    }

    /// Multiplies the zoom by `factor` (> 1 zooms in) keeping the world point under `pixel` fixed, as a
    /// scroll wheel over that point does.
    pub fn zoom_about(&mut self, factor: f32, pixel: Vec2) {
        if !(factor.is_finite() && factor > 0.0) {
            return;
        }
        let anchor = self.pixel_to_world(pixel);
        self.pixels_per_metre = clamp_zoom(self.pixels_per_metre * factor);
        // Put `anchor` back under `pixel`.
        let now = self.pixel_to_world(pixel);
        self.center += anchor - now;
    }

    /// Changes the view size, keeping centre and zoom.
    pub fn resize(&mut self, size_px: (u32, u32)) {
        self.size_px = size_px;
    }
}

fn clamp_zoom(ppm: f32) -> f32 {
    if ppm.is_finite() {
        ppm.clamp(MIN_PIXELS_PER_METRE, MAX_PIXELS_PER_METRE)
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_keeps_aspect_and_centres() {
        let b = Bounds {
            min: Vec2::new(-2.0, -1.0),
            max: Vec2::new(6.0, 3.0),
        };
        let cam = Camera::fit(b, (400, 400));
        assert_eq!(cam.pixels_per_metre, 50.0);
        assert_eq!(cam.center, Vec2::new(2.0, 1.0));
        assert_eq!(cam.world_to_pixel(Vec2::new(-2.0, 1.0)), Vec2::new(0.0, 200.0));
        assert_eq!(cam.world_to_pixel(Vec2::new(2.0, 3.0)), Vec2::new(200.0, 100.0));
    }

    #[test]
    fn pixel_world_round_trip() {
        let cam = Camera::new(Vec2::new(1.5, -0.5), 40.0, (320, 240));
        let p = Vec2::new(3.25, 0.75);
        assert!((cam.pixel_to_world(cam.world_to_pixel(p)) - p).length() < 1e-5);
    }

    #[test]
    fn zoom_about_keeps_point_fixed() {
        let mut cam = Camera::new(Vec2::ZERO, 32.0, (300, 200));
        let px = Vec2::new(40.0, 170.0);
        let before = cam.pixel_to_world(px);
        cam.zoom_about(2.5, px);
        assert_eq!(cam.pixels_per_metre, 80.0);
        assert!((cam.pixel_to_world(px) - before).length() < 1e-5);
    }

    #[test]
    fn pan_pixels_follows_drag() {
        let mut cam = Camera::new(Vec2::ZERO, 10.0, (100, 100));
        let p = Vec2::new(1.0, 1.0);
        let before = cam.world_to_pixel(p);
        cam.pan_pixels(Vec2::new(15.0, -5.0));
        assert_eq!(cam.world_to_pixel(p), before + Vec2::new(15.0, -5.0));
    }
}

//! Screenshots of the window: read a presented-size texture back to an image, check it shows
//! something, write it as PNG.
//!
//! The window's frame is read from the surface texture itself when the surface allows `COPY_SRC`;
//! otherwise the same egui frame (the map is an egui image, so that is the whole window) is painted
//! a second time into an offscreen texture of the surface's format and that is read. Either way the
//! bytes are what the window showed; BGRA surfaces are swizzled to RGBA.

use crate::atomic::PngCompression;
use crate::render::readback::{copy_to_readback, map_when_done, readback_buffer, strip_padding};
use crate::render::{GpuContext, GpuError};
use image::RgbaImage;
use std::path::Path;

/// A texture copy queued into a readback buffer, to be mapped once its submission is done.
pub struct PendingCapture {
    buffer: wgpu::Buffer,
    size: (u32, u32),
    bgra: bool,
}

/// Whether `format` can be captured (8-bit RGBA or BGRA, linear or sRGB).
pub fn capturable(format: wgpu::TextureFormat) -> bool {
    use wgpu::TextureFormat as F;
    matches!(
        format,
        F::Rgba8Unorm | F::Rgba8UnormSrgb | F::Bgra8Unorm | F::Bgra8UnormSrgb
    )
}

/// Records a copy of `texture` (of `size`, a [`capturable`] format) into a new readback buffer.
pub fn queue_copy(
    device: &wgpu::Device,
    encoder: &mut wgpu::CommandEncoder,
    texture: &wgpu::Texture,
    size: (u32, u32),
) -> PendingCapture {
    let buffer = readback_buffer(device, "vrcsim screenshot readback", size);
    copy_to_readback(encoder, texture, &buffer, size);
    let bgra = matches!(
        texture.format(),
        wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
    );
    PendingCapture { buffer, size, bgra }
}

impl PendingCapture {
    /// Waits for `submission` and returns the pixels, opaque RGBA, padding stripped.
    pub fn finish(self, ctx: &GpuContext, submission: wgpu::SubmissionIndex) -> Result<RgbaImage, GpuError> {
        map_when_done(&ctx.device, &self.buffer, submission).map_err(GpuError::Readback)?;
        let (w, h) = self.size;
        let mut pixels = Vec::new();
        {
            let data = self
                .buffer
                .slice(..)
                .get_mapped_range()
                .map_err(|e| GpuError::Readback(e.to_string()))?;
            strip_padding(&data, self.size, &mut pixels);
        }
        self.buffer.unmap();
        for px in pixels.chunks_exact_mut(4) {
            if self.bgra {
                px.swap(0, 2);
            }
            // A compositor ignores the alpha of an opaque window; so does the screenshot.
            px[3] = 255;
        }
        ctx.check()?;
        RgbaImage::from_raw(w, h, pixels).ok_or_else(|| GpuError::Readback("short read".to_owned()))
    }
}

/// Fails if `img` is blank: fewer than 16 distinct colours, or fewer than 2 % of its pixels differ
/// from the most common colour. A window with panels, text and a map passes easily; a cleared
/// surface, a single-colour frame or a frame with only a stray pixel or two does not.
pub fn check_not_blank(img: &RgbaImage) -> Result<(), String> {
    let mut counts: std::collections::HashMap<[u8; 4], usize> = std::collections::HashMap::new();
    for p in img.pixels() {
        *counts.entry(p.0).or_default() += 1;
    }
    let total = (img.width() as usize * img.height() as usize).max(1);
    let top = counts.values().copied().max().unwrap_or(0);
    let other = (total - top) as f64 / total as f64;
    if counts.len() < 16 || other < 0.02 {
        return Err(format!(
            "{} distinct colours, {:.2} % of pixels differ from the most common one (need 16 and 2 %)",
            counts.len(),
            other * 100.0
        ));
    }
    Ok(())
}

/// Writes `img` as PNG, atomically ([`crate::atomic::write_png`]).
pub fn write_png(img: &RgbaImage, path: &Path) -> Result<(), String> {
    let rgba = image::ExtendedColorType::Rgba8;
    crate::atomic::write_png(path, img.as_raw(), img.dimensions(), rgba, PngCompression::Fast)
        .map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_and_nearly_uniform_images_are_blank() {
        let mut img = RgbaImage::from_pixel(100, 100, image::Rgba([30, 30, 30, 255]));
        assert!(check_not_blank(&img).is_err());
        for i in 0..20 {
            img.put_pixel(i, 0, image::Rgba([i as u8 * 10, 0, 0, 255]));
        }
        assert!(check_not_blank(&img).is_err(), "20 stray pixels are still blank");
        for (x, y, p) in img.enumerate_pixels_mut() {
            if x > 50 {
                *p = image::Rgba([(x * 3) as u8, (y * 2) as u8, 90, 255]);
            }
        }
        assert!(check_not_blank(&img).is_ok());
    }
}

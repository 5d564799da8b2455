//! `--check-window` (the `window-check` feature, for CI): after the last frame, the window is read back
//! from the X server and compared with the frame presented, so CI checks the display path itself and
//! not only the frame. Built without the feature, the check reports that it is not there.

#[cfg(feature = "window-check")]
use std::time::Duration;
use winit::window::Window;

/// Whether this build has the window check.
pub const AVAILABLE: bool = cfg!(feature = "window-check");

/// Checks that the X server shows `frame` (opaque RGBA, the frame last presented) in `window`: reads
/// the window back (`GetImage`) and compares every pixel's red, green and blue. The server may not
/// have drawn the frame yet when asked (it reaches it over another connection), so it asks again for
/// up to a second before it reports the pixels that differ.
#[cfg(feature = "window-check")]
pub fn check_window_shows(window: &Window, frame: &image::RgbaImage) -> Result<(), String> {
    use winit::raw_window_handle::{HasWindowHandle as _, RawWindowHandle};
    use x11rb::connection::Connection as _;
    use x11rb::protocol::xproto::{ConnectionExt as _, ImageFormat, ImageOrder};
    let id = match window.window_handle().map_err(|e| e.to_string())?.as_raw() {
        RawWindowHandle::Xlib(h) => u32::try_from(h.window).map_err(|e| e.to_string())?,
        RawWindowHandle::Xcb(h) => h.window.get(),
        other => return Err(format!("only an X11 window can be checked, not {other:?}")),
    };
    let (conn, _) = x11rb::connect(None).map_err(|e| format!("cannot connect to the X server: {e}"))?;
    let (w, h) = frame.dimensions();
    let (Ok(w16), Ok(h16)) = (u16::try_from(w), u16::try_from(h)) else {
        return Err(format!("a {w}x{h} frame is larger than X11 allows"));
    };
    let geometry = conn
        .get_geometry(id)
        .map_err(|e| e.to_string())?
        .reply()
        .map_err(|e| format!("cannot ask the window's size: {e}"))?;
    if (geometry.width, geometry.height) != (w16, h16) {
        return Err(format!(
            "the window is {}x{} and the frame {w}x{h}",
            geometry.width, geometry.height
        ));
    }
    let mut differing = 0;
    for attempt in 0..40 {
        if attempt > 0 {
            std::thread::sleep(Duration::from_millis(25));
        }
        let image = conn
            .get_image(ImageFormat::Z_PIXMAP, id, 0, 0, w16, h16, !0)
            .map_err(|e| e.to_string())?
            .reply()
            .map_err(|e| format!("cannot read the window back: {e}"))?;
        let bpp = conn
            .setup()
            .pixmap_formats
            .iter()
            .find(|f| f.depth == image.depth)
            .map(|f| f.bits_per_pixel);
        if !(matches!(image.depth, 24 | 32)
            && bpp == Some(32)
            && conn.setup().image_byte_order == ImageOrder::LSB_FIRST
            && image.data.len() == 4 * w as usize * h as usize)
        {
            return Err(format!(
                "cannot compare a window of depth {} ({bpp:?} bits per pixel, {} bytes); this check \
                 reads 32-bit little-endian pixels",
                image.depth,
                image.data.len()
            ));
        }
        differing = differing_pixels(&image.data, frame);
        if differing == 0 {
            return Ok(());
        }
    }
    Err(format!(
        "{differing} of its {w}x{h} pixels differ from the frame's after a second"
    ))
}

/// How many pixels of `x_pixels` (an X11 image of 32-bit little-endian pixels: blue, green, red and an
/// unused byte, a TrueColor visual's masks on such a screen) differ in red, green or blue from
/// `frame`'s, pixel for pixel. Alpha is not compared: the window has none.
#[cfg(feature = "window-check")]
pub fn differing_pixels(x_pixels: &[u8], frame: &image::RgbaImage) -> usize {
    x_pixels
        .chunks_exact(4)
        .zip(frame.pixels())
        .filter(|(x, f)| [x[2], x[1], x[0]] != [f[0], f[1], f[2]])
        .count()
}

/// Without the `window-check` feature there is no window check: says so.
#[cfg(not(feature = "window-check"))]
pub fn check_window_shows(_window: &Window, _frame: &image::RgbaImage) -> Result<(), String> {
    Err(NOT_BUILT.to_owned())
}

/// Why `--check-window` fails in a build without the feature.
pub const NOT_BUILT: &str = "this build has no window check: build with `--features window-check`";

#[cfg(all(test, feature = "window-check"))]
mod tests {
    use super::*;

    #[test]
    fn the_window_check_counts_pixels_whose_colour_differs_and_ignores_the_unused_byte() {
        let frame = image::RgbaImage::from_raw(3, 1, vec![10, 20, 30, 255, 40, 50, 60, 255, 70, 80, 90, 0]).unwrap();
        // The same colours as X11 pixels (blue, green, red, unused), the unused byte anything.
        let same = [30, 20, 10, 0, 60, 50, 40, 7, 90, 80, 70, 255];
        assert_eq!(differing_pixels(&same, &frame), 0);
        // One channel off by one in each of two pixels; red and blue swapped in the third.
        let off = [30, 20, 11, 0, 60, 51, 40, 0, 70, 80, 90, 0];
        assert_eq!(differing_pixels(&off, &frame), 3);
    }
}

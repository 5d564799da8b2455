//! How a frame reaches the window: through a wgpu surface, or read back and handed to the window
//! system as an image in shared memory.
//!
//! `--present` picks the way ([`PresentWith`]):
//!
//! - **surface**: the frame is drawn into the wgpu surface's texture and presented. On a GPU this is
//!   the only sensible way.
//! - **software**: the frame is drawn into a texture the window keeps ([`SoftwarePresenter`]), copied
//!   to a buffer in the same submission, read back and handed to the window system through
//!   [softbuffer](https://docs.rs/softbuffer) (MIT-SHM on X11, `wl_shm` on Wayland). On a software
//!   adapter this does the work a surface does, without its costs there: Mesa 22.3's software
//!   Vulkan driver presents under X by sending the image through the X socket (its shared-memory
//!   path needs DRI3, which Xvfb lacks), and wgpu holds the queue while a surface presents
//!   (`wgpu-core` takes its submission lock for the whole `Queue::present`, which on a software
//!   adapter waits for the frame to be rasterised and then copies it). Read back, the frame is copied to the window while the next
//!   frame's map, already submitted ([`crate::app::NextMap`]), is rasterised.
//! - **auto** (the default): software on an adapter of type `Cpu` (a software rasteriser) where
//!   softbuffer supports the window, the surface otherwise.
//!
//! The software way has no vertical blank to wait for: with vsync asked for it paces presents to the
//! monitor's refresh rate (60 Hz where the monitor names none), as a FIFO surface would.

use std::num::NonZeroU32;
use std::sync::Arc;
use std::time::{Duration, Instant};
use winit::window::Window;

use crate::render::readback::{copy_to_readback, map_when_done, padded_bytes_per_row, readback_buffer};

/// The texture format of the software way's frames: what softbuffer's pixels are, byte for byte on a
/// little-endian machine (blue, green, red, then a byte it wants 0), and not sRGB, as egui prefers.
pub const SOFTWARE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Bgra8Unorm;

/// How frames reach the window (`--present`; see the module documentation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum PresentWith {
    /// Software on an adapter of type `Cpu`, the surface otherwise.
    #[default]
    Auto,
    /// A wgpu surface.
    Surface,
    /// The frame read back and handed to the window system as an image (softbuffer).
    Software,
}

impl PresentWith {
    /// Whether to present in software with an adapter of `device_type`.
    pub fn software_for(self, device_type: wgpu::DeviceType) -> bool {
        match self {
            Self::Auto => device_type == wgpu::DeviceType::Cpu,
            Self::Surface => false,
            Self::Software => true,
        }
    }
}

/// Why the software way cannot present.
#[derive(Debug, thiserror::Error)]
pub enum PresentError {
    /// softbuffer's error, as text (it holds window handles, which are neither `Send` nor `Sync`).
    #[error("cannot present in software to this window: {0}; try --present surface")]
    Window(String),
    #[error("cannot read the frame back to present it: {0}")]
    Readback(String),
}

impl From<softbuffer::SoftBufferError> for PresentError {
    fn from(e: softbuffer::SoftBufferError) -> Self {
        Self::Window(e.to_string())
    }
}

/// The frame texture and the buffer it is read back through, of one window size.
struct Readback {
    texture: wgpu::Texture,
    buffer: wgpu::Buffer,
}

/// Presents frames drawn into its texture by reading them back and handing them to softbuffer.
pub struct SoftwarePresenter {
    surface: softbuffer::Surface<Arc<Window>, Arc<Window>>,
    frame: Option<Readback>,
    /// With vsync: the time from one present to the next, and when the next one is due.
    interval: Option<Duration>,
    due: Option<Instant>,
    /// An X11 window: see [`SoftwarePresenter::present`].
    x11: bool,
}

impl SoftwarePresenter {
    /// A presenter for `window`; `vsync` paces presents to its monitor's refresh rate.
    pub fn new(window: &Arc<Window>, vsync: bool) -> Result<Self, PresentError> {
        use winit::raw_window_handle::{HasWindowHandle as _, RawWindowHandle};
        let x11 = window
            .window_handle()
            .is_ok_and(|h| matches!(h.as_raw(), RawWindowHandle::Xlib(_) | RawWindowHandle::Xcb(_)));
        let context = softbuffer::Context::new(Arc::clone(window))?;
        let surface = softbuffer::Surface::new(&context, Arc::clone(window))?;
        let interval = vsync.then(|| {
            let millihertz = window
                .current_monitor()
                .and_then(|m| m.refresh_rate_millihertz())
                .filter(|&mhz| mhz >= 1000)
                .unwrap_or(60_000);
            Duration::from_secs_f64(1000.0 / f64::from(millihertz))
        });
        Ok(Self {
            surface,
            frame: None,
            interval,
            due: None,
            x11,
        })
    }

    /// The texture to draw a frame of `size` (physical pixels, both at least 1) into: kept while the
    /// size stays, made anew (and softbuffer's image resized) when it changes.
    pub fn texture(&mut self, device: &wgpu::Device, size: (u32, u32)) -> Result<wgpu::Texture, PresentError> {
        let (Some(w), Some(h)) = (NonZeroU32::new(size.0), NonZeroU32::new(size.1)) else {
            return Err(PresentError::Readback(format!(
                "no frame of {}x{} to present",
                size.0, size.1
            )));
        };
        if let Some(f) = &self.frame
            && (f.texture.width(), f.texture.height()) == size
        {
            return Ok(f.texture.clone());
        }
        self.surface.resize(w, h)?;
        // COPY_DST: the kept panels are copied in ([`super::panels::PanelCache`]); COPY_SRC: read back
        // to be presented, and for screenshots.
        let texture = crate::render::kept_texture(
            device,
            "vrcsim window frame",
            SOFTWARE_FORMAT,
            wgpu::Extent3d {
                width: size.0,
                height: size.1,
                depth_or_array_layers: 1,
            },
        );
        let buffer = readback_buffer(device, "vrcsim window readback", size);
        self.frame = Some(Readback {
            texture: texture.clone(),
            buffer,
        });
        Ok(texture)
    }

    /// Records the copy of the frame texture into the readback buffer: the last command of the
    /// frame's submission.
    pub fn copy_out(&self, encoder: &mut wgpu::CommandEncoder) {
        let Some(f) = &self.frame else {
            return;
        };
        let size = (f.texture.width(), f.texture.height());
        copy_to_readback(encoder, &f.texture, &f.buffer, size);
    }

    /// Waits for `submission` (the frame's, with [`SoftwarePresenter::copy_out`] in it), then hands
    /// the frame to the window system. Work submitted after it goes on meanwhile.
    pub fn present(&mut self, device: &wgpu::Device, submission: wgpu::SubmissionIndex) -> Result<(), PresentError> {
        let Some(f) = &self.frame else {
            return Err(PresentError::Readback("no frame was drawn".to_owned()));
        };
        let (w, h) = (f.texture.width() as usize, f.texture.height() as usize);
        if let Err(e) = map_when_done(device, &f.buffer, submission) {
            // A map still pending is cancelled, so the buffer can be copied into again.
            f.buffer.unmap();
            return Err(PresentError::Readback(e));
        }
        let slice = f.buffer.slice(..);
        let copied = (|| {
            let data = slice
                .get_mapped_range()
                .map_err(|e| PresentError::Readback(e.to_string()))?;
            let mut image = self.surface.buffer_mut()?;
            let stride = padded_bytes_per_row(w as u32) as usize;
            for (row, out) in data.chunks(stride).zip(image.chunks_exact_mut(w)).take(h) {
                bgra_to_0rgb(&row[..4 * w], out);
            }
            drop(data);
            if let Some(due) = self.due {
                std::thread::sleep(due.saturating_duration_since(Instant::now()));
            }
            let shown = Instant::now();
            image.present()?;
            // Presents keep to the cadence while frames take less than a period; one that comes
            // later than a period past its due time starts the cadence again from when it was shown.
            self.due = self.interval.map(|i| match self.due {
                Some(due) if shown < due + i => due + i,
                _ => shown + i,
            });
            // On X11 softbuffer queues the `ShmPutImage` without sending it: it is sent, and waited
            // for, when its image is next asked for. Asking now sends it at once, and returns when
            // the server has drawn it, so the window shows this frame when `present` returns (and
            // the image is free for the next frame), rather than when the next one comes. (Under
            // Wayland the compositor takes the buffer at once, and asking again would wait for it
            // to give the last one back.)
            if self.x11 {
                self.surface.buffer_mut()?;
            }
            Ok(())
        })();
        f.buffer.unmap();
        copied
    }
}

/// One row of BGRA8 bytes (`4 * out.len()` of them) as softbuffer's pixels: `0x00RRGGBB` each, the
/// alpha byte dropped. A copy of the bytes, then a mask over the words: fast in a debug build too,
/// where a loop over each pixel's bytes would cost milliseconds a frame.
pub fn bgra_to_0rgb(bgra: &[u8], out: &mut [u32]) {
    let bytes = 4 * out.len();
    bytemuck::cast_slice_mut::<u32, u8>(out).copy_from_slice(&bgra[..bytes]);
    for px in out {
        // Blue is the lowest byte of a little-endian word.
        *px = u32::from_le(*px) & 0x00ff_ffff;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bgra_rows_become_0rgb_pixels_with_the_alpha_dropped() {
        let bgra = [0x10, 0x20, 0x30, 0xff, 0xfe, 0xdc, 0xba, 0x00, 1, 2, 3, 4];
        let mut out = [0xdead_beef; 3];
        bgra_to_0rgb(&bgra, &mut out);
        assert_eq!(out, [0x0030_2010, 0x00ba_dcfe, 0x0003_0201]);
    }

    #[test]
    fn auto_presents_in_software_only_on_a_cpu_adapter() {
        use wgpu::DeviceType as D;
        for d in [D::DiscreteGpu, D::IntegratedGpu, D::VirtualGpu, D::Other] {
            assert!(!PresentWith::Auto.software_for(d), "{d:?}");
            assert!(PresentWith::Software.software_for(d), "{d:?}");
        }
        assert!(PresentWith::Auto.software_for(D::Cpu));
        assert!(!PresentWith::Surface.software_for(D::Cpu));
    }
}

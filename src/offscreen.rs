//! Offscreen rendering: a [`Scene`] into a texture, read back into an [`image::RgbaImage`], and a
//! pipelined frame writer for `vrcsim render` (PNG frames, a GIF or an MP4).
//!
//! How it works: frames are rendered into `Rgba8Unorm` textures (so the scene's sRGB bytes come back
//! exactly) and read back ([`crate::render::readback`]). [`Offscreen::render`] does this one frame at a time. [`FrameWriter`] overlaps the stages: it keeps
//! a ring of [`RING`] texture + readback-buffer slots, so frame `n` is rendered and its copy queued
//! while frames `n-1`, `n-2` are still in flight; a slot is only waited on when the ring comes round
//! to it. Read-back pixels go over a bounded channel to [`FrameSink`]s, each on a thread of its own:
//! two [`PngSink`]s write `DIR/frame_NNNNN.png` with fast PNG settings, atomically (a temporary file
//! in the same directory, then a rename), so a reader never sees half a frame; frame indices are
//! assigned at `push` time, so names are right whatever order the threads finish in. One
//! [`crate::gif_writer::GifSink`] or [`crate::video::VideoSink`] takes the frames in order and encodes
//! them as they come, so memory stays bounded by the ring and the channel whatever the frame count.
//!
//! By job: `slot.rs` is one render target with its readback, `frames.rs` the pipelined writer, `ui.rs`
//! egui frames painted by egui-wgpu (the figures' plots), `write.rs` the files, all written atomically.

mod frames;
mod slot;
mod ui;
mod write;

pub use frames::{FrameSink, FrameWriter};
pub use ui::UI_PASSES;
pub use write::{PngSink, frame_file_name, prepare_output_dir, write_png_atomic, write_text_atomic};

use crate::render::{Camera, ContextError, GpuContext, GpuError, Renderer};
use crate::scene::Scene;
use image::RgbaImage;
use slot::Slot;
use std::path::PathBuf;
use ui::UiPainter;

/// Texture format of every offscreen frame: byte-exact, sRGB-encoded values.
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// Frames a [`FrameWriter`] keeps in flight between rendering and readback.
pub const RING: usize = 3;

#[derive(Debug, thiserror::Error)]
pub enum OffscreenError {
    #[error(transparent)]
    Context(#[from] ContextError),
    #[error(transparent)]
    Gpu(#[from] GpuError),
    #[error("output path {0} exists and is not a directory; give a directory for --out")]
    NotADirectory(PathBuf),
    #[error("cannot create output directory {path}: {source}")]
    CreateDir {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("output directory {path} is not writable: {source}")]
    NotWritable {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("writing {path}: {source}")]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("encoding {path} as PNG: {source}")]
    Encode {
        path: PathBuf,
        #[source]
        source: image::ImageError,
    },
    #[error("encoding {path} as GIF: {source}")]
    EncodeGif {
        path: PathBuf,
        #[source]
        source: gif::EncodingError,
    },
    #[error(transparent)]
    Video(#[from] crate::video::VideoError),
    #[error("frame size {0}x{1} is not supported: both sides must be between 1 and {2} pixels")]
    BadSize(u32, u32, u32),
    #[error("an encoder thread panicked")]
    EncoderPanicked,
}

fn check_size(ctx: &GpuContext, (w, h): (u32, u32)) -> Result<(), OffscreenError> {
    let max = ctx.device.limits().max_texture_dimension_2d;
    if w == 0 || h == 0 || w > max || h > max {
        return Err(OffscreenError::BadSize(w, h, max));
    }
    Ok(())
}

/// Renders scenes to images, one at a time, on its own device.
pub struct Offscreen {
    ctx: GpuContext,
    renderer: Renderer,
    slot: Option<Slot>,
    ui: Option<UiPainter>,
}

impl Offscreen {
    /// A renderer on a new headless context ([`GpuContext::new_headless`]).
    pub fn new() -> Result<Self, OffscreenError> {
        Ok(Self::with_context(GpuContext::new_headless()?))
    }

    pub fn with_context(ctx: GpuContext) -> Self {
        let renderer = Renderer::new(&ctx.device, FORMAT);
        Self {
            ctx,
            renderer,
            slot: None,
            ui: None,
        }
    }

    pub fn context(&self) -> &GpuContext {
        &self.ctx
    }

    /// Renders `scene` through `camera` into an image of `camera.size_px`.
    pub fn render(&mut self, scene: &Scene, camera: &Camera) -> Result<RgbaImage, OffscreenError> {
        check_size(&self.ctx, camera.size_px)?;
        let slot = Slot::sized(&mut self.slot, &self.ctx.device, camera.size_px);
        slot.start(&self.ctx, &mut self.renderer, scene, camera, 0);
        Self::read_slot(&self.ctx, slot)
    }

    /// Runs `draw` on a command encoder for a `size_px` texture of [`FORMAT`] (its view given; it starts
    /// undefined, so `draw` should clear it) and returns the texture read back: any painter's output as
    /// an image.
    pub fn render_with(
        &mut self,
        size_px: (u32, u32),
        draw: impl FnOnce(&mut wgpu::CommandEncoder, &wgpu::TextureView),
    ) -> Result<RgbaImage, OffscreenError> {
        check_size(&self.ctx, size_px)?;
        let slot = Slot::sized(&mut self.slot, &self.ctx.device, size_px);
        slot.start_with(&self.ctx, 0, draw);
        Self::read_slot(&self.ctx, slot)
    }

    fn read_slot(ctx: &GpuContext, slot: &mut Slot) -> Result<RgbaImage, OffscreenError> {
        let mut pixels = Vec::new();
        slot.finish_into(ctx, &mut pixels)?;
        let (w, h) = slot.size;
        RgbaImage::from_raw(w, h, pixels)
            .ok_or_else(|| GpuError::Readback("read back fewer bytes than the frame has".to_owned()).into())
    }
}

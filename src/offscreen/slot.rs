//! One render target of [`super::FORMAT`] with its readback buffer: a frame is drawn into it, copied
//! into the buffer and mapped; [`Slot::finish_into`] waits for the map and strips the rows' padding.

use super::OffscreenError;
use crate::render::readback::{copy_to_readback, readback_buffer, strip_padding};
use crate::render::{Camera, GpuContext, GpuError, Renderer};
use crate::scene::Scene;
use std::sync::mpsc;

/// One render target with its readback buffer and, while a frame is in flight, what to wait for.
pub(super) struct Slot {
    pub(super) size: (u32, u32),
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    buffer: wgpu::Buffer,
    pending: Option<Pending>,
}

struct Pending {
    index: usize,
    submission: wgpu::SubmissionIndex,
    mapped: mpsc::Receiver<Result<(), wgpu::BufferAsyncError>>,
}

impl Slot {
    pub(super) fn new(device: &wgpu::Device, size: (u32, u32)) -> Self {
        // COPY_DST: the renderer copies the scene's kept layers in; COPY_SRC: read back.
        let texture = crate::render::kept_texture(
            device,
            "vrcsim offscreen frame",
            super::FORMAT,
            wgpu::Extent3d {
                width: size.0,
                height: size.1,
                depth_or_array_layers: 1,
            },
        );
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let buffer = readback_buffer(device, "vrcsim offscreen readback", size);
        Self {
            size,
            texture,
            view,
            buffer,
            pending: None,
        }
    }

    /// The slot in `kept` if it is `size`, else a new one of `size` in its place.
    pub(super) fn sized<'a>(kept: &'a mut Option<Slot>, device: &wgpu::Device, size: (u32, u32)) -> &'a mut Slot {
        if kept.as_ref().is_none_or(|slot| slot.size != size) {
            *kept = Some(Slot::new(device, size));
        }
        kept.as_mut().expect("a slot of `size` is kept")
    }

    /// Renders `scene`, queues the copy into the readback buffer and asks for it to be mapped.
    pub(super) fn start(
        &mut self,
        ctx: &GpuContext,
        renderer: &mut Renderer,
        scene: &Scene,
        camera: &Camera,
        index: usize,
    ) {
        self.start_with(ctx, index, |encoder, view| {
            renderer.draw(&ctx.device, &ctx.queue, encoder, scene, camera, view);
        });
    }

    /// Records `draw` into this slot's texture, queues the copy into the readback buffer and asks for
    /// it to be mapped.
    pub(super) fn start_with(
        &mut self,
        ctx: &GpuContext,
        index: usize,
        draw: impl FnOnce(&mut wgpu::CommandEncoder, &wgpu::TextureView),
    ) {
        let mut encoder = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("vrcsim offscreen frame"),
        });
        draw(&mut encoder, &self.view);
        copy_to_readback(&mut encoder, &self.texture, &self.buffer, self.size);
        let submission = ctx.queue.submit([encoder.finish()]);
        let (tx, rx) = mpsc::channel();
        self.buffer.slice(..).map_async(wgpu::MapMode::Read, move |r| {
            // The receiver only goes away with the writer; nothing to report to then.
            let _ = tx.send(r);
        });
        self.pending = Some(Pending {
            index,
            submission,
            mapped: rx,
        });
    }

    /// Waits for the frame in flight, if any, and copies its rows (padding stripped) into `out`.
    pub(super) fn finish_into(&mut self, ctx: &GpuContext, out: &mut Vec<u8>) -> Result<Option<usize>, OffscreenError> {
        let Some(pending) = self.pending.take() else {
            return Ok(None);
        };
        let mapped = match pending.mapped.try_recv() {
            Ok(r) => r,
            Err(_) => {
                ctx.device
                    .poll(wgpu::PollType::Wait {
                        submission_index: Some(pending.submission),
                        timeout: None,
                    })
                    .map_err(|e| GpuError::Readback(e.to_string()))?;
                pending
                    .mapped
                    .try_recv()
                    .map_err(|_| GpuError::Readback("the buffer was never mapped".to_owned()))?
            }
        };
        mapped.map_err(|e| GpuError::Readback(e.to_string()))?;
        {
            let data = self
                .buffer
                .slice(..)
                .get_mapped_range()
                .map_err(|e| GpuError::Readback(e.to_string()))?;
            out.clear();
            strip_padding(&data, self.size, out);
        }
        self.buffer.unmap();
        ctx.check()?;
        Ok(Some(pending.index))
    }
}

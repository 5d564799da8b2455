//! [`FrameWriter`]: scenes rendered with rendering, readback and encoding overlapped, the frames
//! handed to [`FrameSink`]s on threads of their own.

use super::slot::Slot;
use super::write::{PngSink, prepare_output_dir};
use super::{FORMAT, OffscreenError, RING, check_size};
use crate::render::{Camera, GpuContext, Renderer};
use crate::scene::Scene;
use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

/// PNG encoder threads of a [`FrameWriter`] writing numbered frames.
const ENCODER_THREADS: usize = 2;
/// Read-back frames that may wait for an encoder before `push` blocks (bounds memory).
const QUEUED_FRAMES: usize = 4;

/// A read-back frame on its way to an encoder thread.
struct Job {
    index: usize,
    size: (u32, u32),
    pixels: Vec<u8>,
}

/// Where a [`FrameWriter`]'s read-back frames go. Each sink runs on a thread of its own and gets
/// frames in the order they were pushed; several sinks share the frames between them.
pub trait FrameSink: Send {
    /// Takes frame `index`: `size.0 * size.1` RGBA pixels, row by row from the top.
    fn frame(&mut self, index: usize, size: (u32, u32), rgba: &[u8]) -> Result<(), OffscreenError>;
    /// Completes the output after the last frame (a GIF's trailer, the MP4's rename into place). Only
    /// [`FrameWriter::finish`] calls it: a writer dropped, or a sink that failed, is dropped without it,
    /// which discards its output.
    fn finish(self: Box<Self>) -> Result<(), OffscreenError>;
}

/// Renders scenes with rendering, readback and encoding overlapped, and hands the frames to its
/// [`FrameSink`]s: numbered PNGs ([`FrameWriter::create`]) or any sinks ([`FrameWriter::with_sinks`]).
/// Call [`FrameWriter::finish`] to wait for the last frames, complete the output and get any error.
pub struct FrameWriter {
    ctx: GpuContext,
    renderer: Renderer,
    size: (u32, u32),
    slots: Vec<Slot>,
    /// Slots with a frame in flight, oldest first.
    in_flight: VecDeque<usize>,
    next_index: usize,
    jobs: Option<mpsc::SyncSender<Job>>,
    /// Pixel buffers the encoders are done with, for reuse.
    recycled: mpsc::Receiver<Vec<u8>>,
    workers: Vec<JoinHandle<()>>,
    failure: Arc<Mutex<Option<OffscreenError>>>,
    /// Set by [`FrameWriter::finish`] before the channel closes: the sinks complete their output.
    finishing: Arc<AtomicBool>,
}

impl FrameWriter {
    /// Checks `dir` first ([`prepare_output_dir`]), then opens a headless GPU context.
    pub fn create(dir: impl Into<PathBuf>, size_px: (u32, u32)) -> Result<Self, OffscreenError> {
        let dir = dir.into();
        prepare_output_dir(&dir)?;
        Self::new(GpuContext::new_headless()?, dir, size_px)
    }

    /// A writer of numbered PNG frames on an existing context; checks `dir` before building anything
    /// on the GPU.
    pub fn new(ctx: GpuContext, dir: impl Into<PathBuf>, size_px: (u32, u32)) -> Result<Self, OffscreenError> {
        let dir = dir.into();
        prepare_output_dir(&dir)?;
        let sinks = (0..ENCODER_THREADS)
            .map(|_| Box::new(PngSink::new(dir.clone())) as Box<dyn FrameSink>)
            .collect();
        Self::with_sinks(ctx, size_px, sinks)
    }

    /// A writer handing its frames to `sinks`, each on a thread of its own (one sink: every frame, in
    /// order).
    pub fn with_sinks(
        ctx: GpuContext,
        size_px: (u32, u32),
        sinks: Vec<Box<dyn FrameSink>>,
    ) -> Result<Self, OffscreenError> {
        check_size(&ctx, size_px)?;
        let renderer = Renderer::new(&ctx.device, FORMAT);
        let slots = (0..RING).map(|_| Slot::new(&ctx.device, size_px)).collect();
        let (jobs, rx) = mpsc::sync_channel::<Job>(QUEUED_FRAMES);
        let rx = Arc::new(Mutex::new(rx));
        let (recycle_tx, recycled) = mpsc::channel();
        let failure = Arc::new(Mutex::new(None));
        let finishing = Arc::new(AtomicBool::new(false));
        let workers = sinks
            .into_iter()
            .map(|sink| {
                let rx = Arc::clone(&rx);
                let recycle = recycle_tx.clone();
                let failure = Arc::clone(&failure);
                let finishing = Arc::clone(&finishing);
                std::thread::spawn(move || sink_loop(&rx, &recycle, &failure, &finishing, sink))
            })
            .collect();
        Ok(Self {
            ctx,
            renderer,
            size: size_px,
            slots,
            in_flight: VecDeque::with_capacity(RING),
            next_index: 0,
            jobs: Some(jobs),
            recycled,
            workers,
            failure,
            finishing,
        })
    }

    pub fn size_px(&self) -> (u32, u32) {
        self.size
    }

    /// Frames accepted so far.
    pub fn frames(&self) -> usize {
        self.next_index
    }

    /// Queues `scene` as the next frame, seen through `camera` (its size is taken to be the
    /// writer's); returns the frame's index. Fails with the first error of an earlier frame.
    pub fn push(&mut self, scene: &Scene, camera: &Camera) -> Result<usize, OffscreenError> {
        self.take_failure()?;
        if self.in_flight.len() == RING {
            self.drain_oldest()?;
        }
        let slot = (0..RING)
            .find(|i| !self.in_flight.contains(i))
            .expect("a ring slot is free after draining the oldest");
        let mut camera = *camera;
        camera.size_px = self.size;
        let index = self.next_index;
        self.slots[slot].start(&self.ctx, &mut self.renderer, scene, &camera, index);
        self.in_flight.push_back(slot);
        self.next_index += 1;
        // Let finished copies complete their mapping without blocking.
        let _ = self.ctx.device.poll(wgpu::PollType::Poll);
        Ok(index)
    }

    /// [`FrameWriter::push`] with the camera fitted to the scene's bounds.
    pub fn push_fit(&mut self, scene: &Scene) -> Result<usize, OffscreenError> {
        let camera = Camera::fit(scene.bounds, self.size);
        self.push(scene, &camera)
    }

    /// Waits for every frame to be written; returns how many were, or the first error.
    pub fn finish(mut self) -> Result<usize, OffscreenError> {
        let mut result = Ok(());
        while !self.in_flight.is_empty() && result.is_ok() {
            result = self.drain_oldest();
        }
        self.finishing.store(result.is_ok(), Ordering::Release);
        drop(self.jobs.take());
        let mut panicked = false;
        for worker in self.workers.drain(..) {
            panicked |= worker.join().is_err();
        }
        result?;
        self.take_failure()?;
        if panicked {
            return Err(OffscreenError::EncoderPanicked);
        }
        Ok(self.next_index)
    }

    fn take_failure(&self) -> Result<(), OffscreenError> {
        let mut slot = self.failure.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        slot.take().map_or(Ok(()), Err)
    }

    /// Reads back the oldest frame in flight and hands it to the encoders.
    fn drain_oldest(&mut self) -> Result<(), OffscreenError> {
        let Some(slot) = self.in_flight.pop_front() else {
            return Ok(());
        };
        let mut pixels = self.recycled.try_recv().unwrap_or_default();
        if let Some(index) = self.slots[slot].finish_into(&self.ctx, &mut pixels)? {
            let job = Job {
                index,
                size: self.size,
                pixels,
            };
            let sent = self.jobs.as_ref().map(|jobs| jobs.send(job));
            if !matches!(sent, Some(Ok(()))) {
                // Every sink has stopped: the first one's error says why.
                self.take_failure()?;
                return Err(OffscreenError::EncoderPanicked);
            }
        }
        Ok(())
    }
}

impl Drop for FrameWriter {
    fn drop(&mut self) {
        // Without `finish`, the sinks end without completing their output (a GIF or MP4 is discarded;
        // PNG frames already read back get written).
        drop(self.jobs.take());
        for worker in self.workers.drain(..) {
            let _ = worker.join();
        }
    }
}

fn record_failure(failure: &Mutex<Option<OffscreenError>>, e: OffscreenError) {
    let mut slot = failure.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    if slot.is_none() {
        *slot = Some(e);
    }
}

/// One sink's thread: takes frames until the channel closes, then completes the output if the writer
/// is finishing. A sink that fails stops there (dropped, so its output is discarded).
fn sink_loop(
    jobs: &Mutex<mpsc::Receiver<Job>>,
    recycle: &mpsc::Sender<Vec<u8>>,
    failure: &Mutex<Option<OffscreenError>>,
    finishing: &AtomicBool,
    mut sink: Box<dyn FrameSink>,
) {
    loop {
        // The guard is dropped at the end of this statement, so another sink can wait in turn.
        let job = match jobs.lock() {
            Ok(rx) => rx.recv(),
            Err(_) => return,
        };
        let Ok(job) = job else {
            break; // the writer is done
        };
        let written = sink.frame(job.index, job.size, &job.pixels);
        let _ = recycle.send(job.pixels);
        if let Err(e) = written {
            record_failure(failure, e);
            return;
        }
    }
    if finishing.load(Ordering::Acquire)
        && let Err(e) = sink.finish()
    {
        record_failure(failure, e);
    }
}

//! A GPU vertex/index buffer that is reused every frame and grows (to the next power of two) only
//! when a frame has more data than it holds, plus the CPU-side staging `Vec` it is filled from.
//!
//! This is what keeps a frame free of allocations once the scene's size has settled: `clear`, push,
//! `upload` (one `Queue::write_buffer`), and the draw reads `len()` items.

use bytemuck::Pod;

pub(super) struct GrowableBuffer<T: Pod> {
    label: &'static str,
    usage: wgpu::BufferUsages,
    buffer: Option<wgpu::Buffer>,
    /// Capacity of `buffer`, in items.
    capacity: usize,
    /// What this frame uploads.
    pub staging: Vec<T>,
    /// Items uploaded this frame.
    len: usize,
}

impl<T: Pod> GrowableBuffer<T> {
    pub fn new(label: &'static str, usage: wgpu::BufferUsages) -> Self {
        Self {
            label,
            usage: usage | wgpu::BufferUsages::COPY_DST,
            buffer: None,
            capacity: 0,
            staging: Vec::new(),
            len: 0,
        }
    }

    /// Copies `staging` to the GPU, growing the buffer first if it is too small.
    pub fn upload(&mut self, device: &wgpu::Device, queue: &wgpu::Queue) {
        self.len = self.staging.len();
        if self.len == 0 {
            return;
        }
        if self.buffer.is_none() || self.capacity < self.len {
            let capacity = self.len.next_power_of_two().max(64);
            self.buffer = Some(device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(self.label),
                size: (capacity * size_of::<T>()) as u64,
                usage: self.usage,
                mapped_at_creation: false,
            }));
            self.capacity = capacity;
        }
        if let Some(buffer) = &self.buffer {
            queue.write_buffer(buffer, 0, bytemuck::cast_slice(&self.staging));
        }
    }

    /// Items uploaded by the last `upload`.
    pub fn len(&self) -> u32 {
        u32::try_from(self.len).unwrap_or(u32::MAX)
    }

    /// The uploaded items, `None` when there are none.
    pub fn slice(&self) -> Option<wgpu::BufferSlice<'_>> {
        let bytes = (self.len * size_of::<T>()) as u64;
        match &self.buffer {
            Some(buffer) if self.len > 0 => Some(buffer.slice(..bytes)),
            _ => None,
        }
    }
}

/// The four corners of a quad drawn as a triangle strip (`draw(0..4, instances)`), as the
/// [`QuadDraw::Instanced`] primitives draw them.
pub(super) const QUAD_VERTICES: std::ops::Range<u32> = 0..4;

/// The strip's two triangles, (0, 1, 2) and (2, 1, 3), as [`QuadDraw::Expanded`] indexes each
/// quad's corners: the same triangles, so the same pixels.
const QUAD_INDICES: [u32; 6] = [0, 1, 2, 2, 1, 3];

/// A pipeline drawing one quad per item of `T`: what every SDF primitive renderer is made of. How
/// the quads reach the GPU is the renderer's [`QuadDraw`]; either way the vertex shader finds its
/// corner in `vertex_index & 3` and the item's fields in its vertex inputs.
pub(super) struct Instanced<T: Pod> {
    pipeline: wgpu::RenderPipeline,
    quads: QuadDraw,
    /// This frame's items: filled by the primitive's `prepare`, then [`Instanced::upload`]ed. Drawn
    /// as instances ([`QuadDraw::Instanced`]) or, written four times each, as `corners`.
    pub instances: GrowableBuffer<T>,
    corners: GrowableBuffer<T>,
    indices: QuadIndices,
    /// Items uploaded this frame.
    len: u32,
}

impl<T: Pod> Instanced<T> {
    pub fn new(
        shared: &super::PipelineShared<'_>,
        label: &'static str,
        module: &wgpu::ShaderModule,
        attributes: &[wgpu::VertexAttribute],
    ) -> Self {
        let (step_mode, topology) = match shared.quads {
            QuadDraw::Instanced => (wgpu::VertexStepMode::Instance, wgpu::PrimitiveTopology::TriangleStrip),
            QuadDraw::Expanded => (wgpu::VertexStepMode::Vertex, wgpu::PrimitiveTopology::TriangleList),
        };
        let pipeline = shared.pipeline(
            label,
            module,
            &super::VertexInput {
                stride: size_of::<T>() as u64,
                step_mode,
                attributes,
                topology,
            },
        );
        Self {
            pipeline,
            quads: shared.quads,
            instances: GrowableBuffer::new(label, wgpu::BufferUsages::VERTEX),
            corners: GrowableBuffer::new(label, wgpu::BufferUsages::VERTEX),
            indices: QuadIndices::default(),
            len: 0,
        }
    }

    /// Copies this frame's items (`instances.staging`) to the GPU as the renderer draws them.
    pub fn upload(&mut self, device: &wgpu::Device, queue: &wgpu::Queue) {
        let items = &self.instances.staging;
        self.len = u32::try_from(items.len()).unwrap_or(u32::MAX);
        match self.quads {
            QuadDraw::Instanced => self.instances.upload(device, queue),
            QuadDraw::Expanded => {
                let corners = &mut self.corners.staging;
                corners.clear();
                corners.extend(items.iter().flat_map(|item| [*item; 4]));
                self.corners.upload(device, queue);
                self.indices.hold(device, queue, items.len());
            }
        }
    }

    /// One draw of everything uploaded; nothing when there is nothing.
    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>) {
        self.paint_range(pass, 0..self.len);
    }

    /// One draw of the uploaded items `range` (clipped to those uploaded); nothing when that is none.
    pub fn paint_range(&self, pass: &mut wgpu::RenderPass<'_>, range: std::ops::Range<u32>) {
        let range = range.start..range.end.min(self.len);
        if range.is_empty() {
            return;
        }
        match self.quads {
            QuadDraw::Instanced => {
                if let Some(slice) = self.instances.slice() {
                    pass.set_pipeline(&self.pipeline);
                    pass.set_vertex_buffer(0, slice);
                    pass.draw(QUAD_VERTICES, range);
                }
            }
            QuadDraw::Expanded => {
                if let (Some(corners), Some(indices)) = (self.corners.slice(), self.indices.buffer.as_ref()) {
                    pass.set_pipeline(&self.pipeline);
                    pass.set_vertex_buffer(0, corners);
                    pass.set_index_buffer(indices.slice(..), wgpu::IndexFormat::Uint32);
                    pass.draw_indexed(6 * range.start..6 * range.end, 0, 0..1);
                }
            }
        }
    }
}

/// How the quad primitives (grid lines, lines, discs, robots, markers, arrows) are drawn: one draw
/// per kind either way, giving the same pixels (`tests/render.rs` checks it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QuadDraw {
    /// Each item is an instance of a 4-vertex strip: the least data to upload, and what a GPU's
    /// instancing is made for.
    Instanced,
    /// Each item is written for its quad's four corners and all quads drawn as one indexed triangle
    /// list. A software rasteriser runs its vertex pipeline (fetch, shading, assembly) once per
    /// instance, so 1000 instances of a quad cost it more than one draw of 1000 quads. The sandbox's
    /// window draws instanced all the same: it draws the next map while a frame is presented, which
    /// hides that vertex work (docs/BENCHMARKS.md has the figures).
    Expanded,
}

impl QuadDraw {
    /// The way that is faster on the adapter `info` describes: expanded on a CPU, instanced on a GPU.
    pub fn for_adapter(info: &wgpu::AdapterInfo) -> Self {
        if info.device_type == wgpu::DeviceType::Cpu {
            Self::Expanded
        } else {
            Self::Instanced
        }
    }
}

/// The index buffer of [`QuadDraw::Expanded`]: [`QUAD_INDICES`] for each quad `q`, offset by `4 q`.
/// Its content depends only on its length, so it is written when it grows (to the next power of
/// two) and never again.
#[derive(Default)]
struct QuadIndices {
    buffer: Option<wgpu::Buffer>,
    /// Quads the buffer holds indices for.
    quads: usize,
}

impl QuadIndices {
    /// Makes the buffer hold the indices of at least `quads` quads.
    fn hold(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, quads: usize) {
        if quads == 0 || (self.buffer.is_some() && self.quads >= quads) {
            return;
        }
        let capacity = quads.next_power_of_two().max(64);
        let indices: Vec<u32> = (0..capacity)
            .flat_map(|q| {
                let first = u32::try_from(4 * q).unwrap_or(u32::MAX);
                QUAD_INDICES.map(|corner| first.saturating_add(corner))
            })
            .collect();
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("vrcsim quad indices"),
            size: (indices.len() * size_of::<u32>()) as u64,
            usage: wgpu::BufferUsages::INDEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        queue.write_buffer(&buffer, 0, bytemuck::cast_slice(&indices));
        self.buffer = Some(buffer);
        self.quads = capacity;
    }
}

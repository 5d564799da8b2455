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

/// The four corners of a quad drawn as a triangle strip (`draw(0..4, instances)`): every instanced
/// primitive except the grid uses it.
pub(super) const QUAD_VERTICES: std::ops::Range<u32> = 0..4;

/// A pipeline drawing one quad per instance of `T`: what every SDF primitive renderer is made of.
pub(super) struct Instanced<T: Pod> {
    pipeline: wgpu::RenderPipeline,
    pub instances: GrowableBuffer<T>,
}

impl<T: Pod> Instanced<T> {
    pub fn new(
        shared: &super::PipelineShared<'_>,
        label: &'static str,
        module: &wgpu::ShaderModule,
        attributes: &[wgpu::VertexAttribute],
    ) -> Self {
        let pipeline = shared.pipeline(
            label,
            module,
            &super::VertexInput {
                stride: size_of::<T>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes,
                topology: wgpu::PrimitiveTopology::TriangleStrip,
            },
        );
        Self {
            pipeline,
            instances: GrowableBuffer::new(label, wgpu::BufferUsages::VERTEX),
        }
    }

    /// One instanced draw of everything uploaded; nothing when there is nothing.
    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>) {
        self.paint_range(pass, 0..self.instances.len());
    }

    /// One instanced draw of the uploaded instances `range` (clipped to those uploaded); nothing when
    /// that is none.
    pub fn paint_range(&self, pass: &mut wgpu::RenderPass<'_>, range: std::ops::Range<u32>) {
        let range = range.start..range.end.min(self.instances.len());
        if let Some(slice) = self.instances.slice()
            && !range.is_empty()
        {
            pass.set_pipeline(&self.pipeline);
            pass.set_vertex_buffer(0, slice);
            pass.draw(QUAD_VERTICES, range);
        }
    }
}

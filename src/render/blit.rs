//! Draws a texture 1:1 into a rectangle of a target (the window's map): [`Blit`].
//!
//! How it works: the pass's viewport and scissor are set to the rectangle, one triangle covers it, and
//! `shaders/blit.wgsl` loads the source texel under each fragment (no sampler, no blending). A copy
//! (`copy_texture_to_texture`) would do the same where the target allows copies into it, but a GL
//! window surface does not, and the source's and the target's formats would have to match; the blit
//! needs neither. Source and target must agree on sRGB encoding (both `*Srgb` or neither), so the
//! bytes pass through unchanged.

/// A pipeline for one target format, plus its uniform buffer.
pub struct Blit {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    uniform: wgpu::Buffer,
}

impl Blit {
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        let module = device.create_shader_module(wgpu::include_wgsl!("../../shaders/blit.wgsl"));
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("vrcsim blit"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: wgpu::BufferSize::new(16),
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("vrcsim blit"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("vrcsim blit"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_main"),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("vrcsim blit"),
            size: 16,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self {
            pipeline,
            layout,
            uniform,
        }
    }

    /// What [`Blit::draw`] reads `view` through: made once per source texture (the window's map, each
    /// time it is resized), not per frame.
    pub fn source(&self, device: &wgpu::Device, view: &wgpu::TextureView) -> BlitSource {
        let texture = view.texture();
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("vrcsim blit"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: self.uniform.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(view),
                },
            ],
        });
        BlitSource {
            bind_group,
            size: (texture.width(), texture.height()),
        }
    }

    /// Draws `source` into `pass` with its top-left at `origin` (target pixels), clipped to the
    /// target of `target_size`. Nothing is drawn if no part of it lands on the target.
    pub fn draw(
        &self,
        queue: &wgpu::Queue,
        pass: &mut wgpu::RenderPass<'_>,
        source: &BlitSource,
        origin: (u32, u32),
        target_size: (u32, u32),
    ) {
        let width = source.size.0.min(target_size.0.saturating_sub(origin.0));
        let height = source.size.1.min(target_size.1.saturating_sub(origin.1));
        if width == 0 || height == 0 {
            return;
        }
        let data: [f32; 4] = [origin.0 as f32, origin.1 as f32, 0.0, 0.0];
        queue.write_buffer(&self.uniform, 0, bytemuck::cast_slice(&data));
        let (x, y) = (origin.0 as f32, origin.1 as f32);
        pass.set_viewport(x, y, width as f32, height as f32, 0.0, 1.0);
        pass.set_scissor_rect(origin.0, origin.1, width, height);
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &source.bind_group, &[]);
        pass.draw(0..3, 0..1);
        pass.set_viewport(0.0, 0.0, target_size.0 as f32, target_size.1 as f32, 0.0, 1.0);
        pass.set_scissor_rect(0, 0, target_size.0, target_size.1);
    }
}

/// A texture bound for [`Blit::draw`] ([`Blit::source`]).
pub struct BlitSource {
    bind_group: wgpu::BindGroup,
    size: (u32, u32),
}

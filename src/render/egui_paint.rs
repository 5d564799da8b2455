//! Paints egui's output for the sandbox window: [`EguiPainter`].
//!
//! egui-wgpu's renderer paints the same meshes, but its fragment shader branches on uniforms (software
//! filtering, dithering) around the texture sample. A software rasteriser cannot treat those branches as
//! uniform and runs them for every pixel; this painter does the same sample-multiply-blend in
//! straight-line code (`shaders/egui_paint.wgsl`), for a fraction of the cost per pixel
//! (docs/BENCHMARKS.md). The map's text goes through it too ([`crate::render`]'s text layer, sampled
//! nearest: [`EguiPainter::texel_aligned`]). egui-wgpu stays for the offscreen figures' plots
//! (`RendererOptions::PREDICTABLE`).
//!
//! How it works: egui's texture deltas become `Rgba8Unorm` textures (sRGB bytes, premultiplied, as
//! egui makes them), each with a sampler for its `TextureOptions`; a frame's meshes go into one vertex
//! and one index buffer, grown on demand and reused; each mesh is one indexed draw, scissored to its
//! clip rectangle, with premultiplied-alpha blending as egui-wgpu does. Paint callbacks are not
//! supported (the sandbox has none) and are skipped with a warning.

use egui::epaint::{ClippedPrimitive, ImageData, ImageDelta, Primitive, TextureId, Vertex};
use egui::{TextureFilter, TextureOptions, TextureWrapMode};
use std::collections::HashMap;

/// Target size and scale of a frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Screen {
    pub size_px: [u32; 2],
    pub pixels_per_point: f32,
}

struct PaintTexture {
    texture: wgpu::Texture,
    bind_group: wgpu::BindGroup,
}

/// Where one mesh of the current frame lies in the shared buffers.
#[derive(Clone, Debug)]
struct Draw {
    indices: std::ops::Range<u32>,
    base_vertex: i32,
}

pub struct EguiPainter {
    pipeline: wgpu::RenderPipeline,
    screen_buffer: wgpu::Buffer,
    screen_bind_group: wgpu::BindGroup,
    texture_layout: wgpu::BindGroupLayout,
    samplers: HashMap<TextureOptions, wgpu::Sampler>,
    /// Every texture sampled nearest, whatever its options ([`EguiPainter::texel_aligned`]).
    nearest: bool,
    textures: HashMap<TextureId, PaintTexture>,
    vertex_buffer: wgpu::Buffer,
    index_buffer: wgpu::Buffer,
    vertices: Vec<Vertex>,
    indices: Vec<u32>,
    /// One entry per job of the prepared frame (`None`: nothing to draw for it).
    draws: Vec<Option<Draw>>,
}

const VERTEX_ATTRIBUTES: [wgpu::VertexAttribute; 3] =
    wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x2, 2 => Uint32];

impl EguiPainter {
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        let module = device.create_shader_module(wgpu::include_wgsl!("../../shaders/egui_paint.wgsl"));
        let screen_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("vrcsim egui screen"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: wgpu::BufferSize::new(16),
                },
                count: None,
            }],
        });
        let texture_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("vrcsim egui texture"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("vrcsim egui"),
            bind_group_layouts: &[Some(&screen_layout), Some(&texture_layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("vrcsim egui"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: size_of::<Vertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &VERTEX_ATTRIBUTES,
                })],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some(if format.is_srgb() { "fs_srgb" } else { "fs_main" }),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    // As egui-wgpu: premultiplied colour; alpha accumulates towards opaque.
                    blend: Some(wgpu::BlendState {
                        color: wgpu::BlendComponent {
                            src_factor: wgpu::BlendFactor::One,
                            dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
                            operation: wgpu::BlendOperation::Add,
                        },
                        alpha: wgpu::BlendComponent {
                            src_factor: wgpu::BlendFactor::OneMinusDstAlpha,
                            dst_factor: wgpu::BlendFactor::One,
                            operation: wgpu::BlendOperation::Add,
                        },
                    }),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        let screen_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("vrcsim egui screen"),
            size: 16,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let screen_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("vrcsim egui screen"),
            layout: &screen_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: screen_buffer.as_entire_binding(),
            }],
        });
        Self {
            pipeline,
            screen_buffer,
            screen_bind_group,
            texture_layout,
            samplers: HashMap::new(),
            nearest: false,
            textures: HashMap::new(),
            vertex_buffer: buffer(device, "vrcsim egui vertices", wgpu::BufferUsages::VERTEX, 1 << 16),
            index_buffer: buffer(device, "vrcsim egui indices", wgpu::BufferUsages::INDEX, 1 << 16),
            vertices: Vec::new(),
            indices: Vec::new(),
            draws: Vec::new(),
        }
    }

    /// This painter samples every texture nearest, for meshes whose texels land on pixels one to one:
    /// egui's text at 1 pixel per point (glyph quads snapped to whole pixels, texels the atlas's at
    /// its own scale), with solid shapes on the atlas's white texel. There each pixel's centre falls on
    /// a texel's centre, where a linear filter reads that texel alone: the pixels are the same, and a
    /// software rasteriser reads one texel a pixel instead of four (the map's labels cost a quarter
    /// less to shade). Call before any texture is uploaded.
    pub fn texel_aligned(mut self) -> Self {
        self.nearest = true;
        self
    }

    /// Applies one of egui's texture deltas: a whole (new) texture, or a patch of an existing one.
    pub fn update_texture(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, id: TextureId, delta: &ImageDelta) {
        let ImageData::Color(image) = &delta.image;
        let [w, h] = image.size;
        if w == 0 || h == 0 {
            return;
        }
        let size = wgpu::Extent3d {
            width: w as u32,
            height: h as u32,
            depth_or_array_layers: 1,
        };
        let origin = match delta.pos {
            Some([x, y]) => {
                let Some(t) = self.textures.get(&id) else {
                    log::warn!("egui patched texture {id:?}, which was never set");
                    return;
                };
                // A patch must fit inside the texture it updates.
                if x + w > t.texture.width() as usize || y + h > t.texture.height() as usize {
                    log::warn!("egui patch of {w}x{h} at ({x}, {y}) does not fit texture {id:?}");
                    return;
                }
                wgpu::Origin3d {
                    x: x as u32,
                    y: y as u32,
                    z: 0,
                }
            }
            None => {
                let texture = device.create_texture(&wgpu::TextureDescriptor {
                    label: Some("vrcsim egui texture"),
                    size,
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: wgpu::TextureFormat::Rgba8Unorm,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                    view_formats: &[],
                });
                let options = if self.nearest {
                    TextureOptions {
                        magnification: TextureFilter::Nearest,
                        minification: TextureFilter::Nearest,
                        ..delta.options
                    }
                } else {
                    delta.options
                };
                let sampler = self.samplers.entry(options).or_insert_with(|| sampler(device, options));
                let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
                let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("vrcsim egui texture"),
                    layout: &self.texture_layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: wgpu::BindingResource::TextureView(&view),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: wgpu::BindingResource::Sampler(sampler),
                        },
                    ],
                });
                self.textures.insert(id, PaintTexture { texture, bind_group });
                wgpu::Origin3d::ZERO
            }
        };
        let texture = &self.textures[&id].texture;
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: 0,
                origin,
                aspect: wgpu::TextureAspect::All,
            },
            bytemuck::cast_slice(image.pixels.as_slice()),
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(4 * w as u32),
                rows_per_image: Some(h as u32),
            },
            size,
        );
    }

    /// Drops a texture egui no longer uses (after the last frame that drew with it was submitted).
    pub fn free_texture(&mut self, id: TextureId) {
        self.textures.remove(&id);
    }

    /// Uploads a frame's meshes and its screen size; call before [`EguiPainter::paint`] with the same jobs.
    pub fn prepare(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, jobs: &[ClippedPrimitive], screen: Screen) {
        self.vertices.clear();
        self.indices.clear();
        self.draws.clear();
        for job in jobs {
            let draw = match &job.primitive {
                Primitive::Mesh(mesh) if !mesh.indices.is_empty() => {
                    let start = self.indices.len() as u32;
                    let base_vertex = self.vertices.len() as i32;
                    self.vertices.extend_from_slice(&mesh.vertices);
                    self.indices.extend_from_slice(&mesh.indices);
                    Some(Draw {
                        indices: start..self.indices.len() as u32,
                        base_vertex,
                    })
                }
                Primitive::Mesh(_) => None,
                Primitive::Callback(_) => {
                    log::warn!("egui paint callbacks are not supported by the window's painter; skipped");
                    None
                }
            };
            self.draws.push(draw);
        }
        let points = [
            screen.size_px[0] as f32 / screen.pixels_per_point,
            screen.size_px[1] as f32 / screen.pixels_per_point,
            0.0,
            0.0,
        ];
        queue.write_buffer(&self.screen_buffer, 0, bytemuck::cast_slice(&points));
        upload(
            device,
            queue,
            &mut self.vertex_buffer,
            wgpu::BufferUsages::VERTEX,
            bytemuck::cast_slice(&self.vertices),
        );
        upload(
            device,
            queue,
            &mut self.index_buffer,
            wgpu::BufferUsages::INDEX,
            bytemuck::cast_slice(&self.indices),
        );
    }

    /// Paints the prepared frame into `pass`, each mesh scissored to its clip rectangle.
    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>, jobs: &[ClippedPrimitive], screen: Screen) {
        self.paint_within(pass, jobs, screen, None);
    }

    /// [`EguiPainter::paint`] with every scissor also cut to `within` (x, y, width, height in the
    /// target's pixels) when given: the pixels inside it are exactly those a whole paint gives there.
    pub fn paint_within(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        jobs: &[ClippedPrimitive],
        screen: Screen,
        within: Option<PixelRect>,
    ) {
        if self.indices.is_empty() {
            return;
        }
        let [w, h] = screen.size_px;
        pass.set_viewport(0.0, 0.0, w as f32, h as f32, 0.0, 1.0);
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.screen_bind_group, &[]);
        pass.set_vertex_buffer(0, self.vertex_buffer.slice(..));
        pass.set_index_buffer(self.index_buffer.slice(..), wgpu::IndexFormat::Uint32);
        for (job, draw) in jobs.iter().zip(&self.draws) {
            let Some(draw) = draw else { continue };
            let Primitive::Mesh(mesh) = &job.primitive else {
                continue;
            };
            let Some(texture) = self.textures.get(&mesh.texture_id) else {
                log::warn!("egui drew with texture {:?}, which was never set", mesh.texture_id);
                continue;
            };
            let Some((x, y, sw, sh)) = scissor_within(job.clip_rect, screen, within) else {
                continue;
            };
            pass.set_scissor_rect(x, y, sw, sh);
            pass.set_bind_group(1, &texture.bind_group, &[]);
            pass.draw_indexed(draw.indices.clone(), draw.base_vertex, 0..1);
        }
        pass.set_scissor_rect(0, 0, w, h);
    }
}

/// A rectangle in a target's pixels: x, y (top-left), width, height.
pub type PixelRect = (u32, u32, u32, u32);

/// The scissor of a mesh clipped to `clip` (points), cut to `within` when given; `None` when it
/// leaves nothing of the target.
pub fn scissor_within(clip: egui::Rect, screen: Screen, within: Option<PixelRect>) -> Option<PixelRect> {
    let (x, y, w, h) = scissor(clip, screen)?;
    let Some((wx, wy, ww, wh)) = within else {
        return Some((x, y, w, h));
    };
    let (x0, y0) = (x.max(wx), y.max(wy));
    let (x1, y1) = ((x + w).min(wx.saturating_add(ww)), (y + h).min(wy.saturating_add(wh)));
    if x1 > x0 && y1 > y0 {
        Some((x0, y0, x1 - x0, y1 - y0))
    } else {
        None
    }
}

/// `clip` (points) as a scissor rectangle in the target's pixels, rounded to the nearest pixel as egui-wgpu does and
/// clamped to the target; `None` when nothing of it is on the target.
fn scissor(clip: egui::Rect, screen: Screen) -> Option<PixelRect> {
    let ppp = screen.pixels_per_point;
    let [w, h] = screen.size_px;
    let x0 = (clip.min.x * ppp).round().clamp(0.0, w as f32) as u32;
    let y0 = (clip.min.y * ppp).round().clamp(0.0, h as f32) as u32;
    let x1 = (clip.max.x * ppp).round().clamp(x0 as f32, w as f32) as u32;
    let y1 = (clip.max.y * ppp).round().clamp(y0 as f32, h as f32) as u32;
    (x1 > x0 && y1 > y0).then_some((x0, y0, x1 - x0, y1 - y0))
}

fn buffer(device: &wgpu::Device, label: &str, usage: wgpu::BufferUsages, size: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage: usage | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// Writes `data` into `buf`, first replacing it with one twice as large as needed if it is too small.
/// Vertices (20 bytes) and `u32` indices always come in whole multiples of the copy alignment (4).
fn upload(device: &wgpu::Device, queue: &wgpu::Queue, buf: &mut wgpu::Buffer, usage: wgpu::BufferUsages, data: &[u8]) {
    if data.is_empty() {
        return;
    }
    let needed = data.len() as u64;
    debug_assert!(needed.is_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT));
    if buf.size() < needed {
        *buf = buffer(device, "vrcsim egui mesh", usage, (2 * needed).next_power_of_two());
    }
    queue.write_buffer(buf, 0, data);
}

fn sampler(device: &wgpu::Device, options: TextureOptions) -> wgpu::Sampler {
    let filter = |f: TextureFilter| match f {
        TextureFilter::Nearest => wgpu::FilterMode::Nearest,
        TextureFilter::Linear => wgpu::FilterMode::Linear,
    };
    let address = match options.wrap_mode {
        TextureWrapMode::ClampToEdge => wgpu::AddressMode::ClampToEdge,
        TextureWrapMode::Repeat => wgpu::AddressMode::Repeat,
        TextureWrapMode::MirroredRepeat => wgpu::AddressMode::MirrorRepeat,
    };
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("vrcsim egui sampler"),
        address_mode_u: address,
        address_mode_v: address,
        mag_filter: filter(options.magnification),
        min_filter: filter(options.minification),
        ..Default::default()
    })
}

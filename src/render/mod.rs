//! GPU renderer: turns a [`Scene`] seen through a [`Camera`] into pixels on any `wgpu::TextureView`.
//!
//! How it works: [`Renderer`] is long-lived and holds only GPU resources: one pipeline per primitive
//! kind (each in its own file, paired with `shaders/<same name>.wgsl`, compiled in behind the
//! shared `shaders/prelude.wgsl` by [`shader::module`]), one instance buffer per kind that grows on demand and is reused every frame, a
//! single uniform buffer of [`gpu_types::Globals`] and the one bind group that points at it. A frame
//! is: write the globals, copy each kind's instances into its buffer (`Queue::write_buffer`), then
//! **one draw per kind** in the scene's layer order (grid, polygons, lines, discs, robots, markers,
//! arrows), then egui's text (labels, legend, grid numbers). A quad kind's draw is instanced on a GPU
//! and, on a software rasteriser, one indexed triangle list of every item's four corners, which it
//! processes faster than as many instances ([`QuadDraw`]). The layers that stay put while
//! the camera does (background, grid, polygons, the scene's fixed lines: obstacle outlines and paths)
//! are drawn once into a texture the renderer keeps and copied in each frame; the trails, which change
//! only when the robots record a point (10 times per simulated second), are kept the same way in a
//! second texture over a copy of the first (see [`Renderer::draw`]).
//!
//! Anti-aliasing is done without MSAA: every primitive is a screen-space quad just larger than the
//! pixels its shape can shade (half a pixel past its edge, plus 1/64 px for vertex snapping; 0.75 px
//! for markers), and the fragment shader computes the signed distance `d` (pixels) from the pixel centre
//! to the shape's edge and uses `clamp(0.5 - d, 0, 1)` as coverage, a 1 px smooth edge. Polygons get
//! the same ramp from a 1 px feather strip around their triangulated fill. Because the coverage is
//! computed arithmetically, software rasterisers and GPUs agree on the picture.
//! Shaders output premultiplied alpha blended with `src + (1 - src.a) dst` in the colour space of the
//! target; for a `Unorm` target that is sRGB space, as the scene specifies.

pub mod camera;
pub mod context;
pub mod gpu_types;

mod arrow;
pub mod blit;
mod buffer;
mod disc;
pub mod egui_paint;
mod grid;
mod line;
mod marker;
mod polygon;
pub mod readback;
mod robot;
pub mod shader;
mod text;

pub use buffer::QuadDraw;
pub use camera::Camera;
pub use context::{ContextError, GpuContext, GpuError};

use crate::scene::Scene;
use gpu_types::Globals;

/// Draws scenes. Build once per device and target format, then call [`Renderer::draw`] every frame.
pub struct Renderer {
    format: wgpu::TextureFormat,
    quads: QuadDraw,
    globals: wgpu::Buffer,
    globals_bind_group: wgpu::BindGroup,
    grid: grid::GridRenderer,
    polygon: polygon::PolygonRenderer,
    line: line::LineRenderer,
    disc: disc::DiscRenderer,
    robot: robot::RobotRenderer,
    marker: marker::MarkerRenderer,
    arrow: arrow::ArrowRenderer,
    text: text::TextRenderer,
    fixed_layer_on: bool,
    /// The fixed layer: background, grid, polygons, `lines[..fixed_lines]`.
    fixed_layer: Option<FixedLayer>,
    /// The steady layer: the fixed layer with `lines[fixed_lines..steady_lines]` drawn over it.
    steady_layer: Option<FixedLayer>,
}

/// What a kept layer (the fixed or the steady one) is drawn from: kept with the layer's pixels and
/// compared whole (not hashed), so a layer is reused only for exactly the same input.
#[derive(Clone, Debug)]
struct FixedContent {
    camera: Camera,
    background: crate::scene::Rgba,
    grid: Option<crate::scene::Grid>,
    polygons: Vec<crate::scene::FilledPolygon>,
    /// The scene's `lines[..split]`.
    lines: Vec<crate::scene::Line>,
}

impl FixedContent {
    fn of(scene: &Scene, camera: &Camera, split: usize) -> Self {
        Self {
            camera: *camera,
            background: scene.background,
            grid: scene.grid,
            polygons: scene.polygons.clone(),
            lines: scene.lines[..split].to_vec(),
        }
    }

    /// `self == FixedContent::of(scene, camera, split)`, without the copy.
    fn matches(&self, scene: &Scene, camera: &Camera, split: usize) -> bool {
        self.camera == *camera
            && self.background == scene.background
            && self.grid == scene.grid
            && self.polygons == scene.polygons
            && self.lines == scene.lines[..split]
    }
}

/// A frame's kept layers: what they are drawn from, their size, where they end in `scene.lines` and
/// in the line renderer's instances, and whether the renderer's layers already hold them.
struct Layers<'a> {
    scene: &'a Scene,
    camera: &'a Camera,
    size: wgpu::Extent3d,
    /// `scene.fixed_lines` and `scene.steady_lines`, clamped to be in order and within the lines.
    fixed: usize,
    steady: usize,
    /// Where the instances drawn from `lines[..fixed]` and `lines[..steady]` end among those
    /// uploaded (which start at `lines[first_line]`: see [`Layers::first_line`]).
    fixed_instances: u32,
    steady_instances: u32,
    /// The kept fixed layer holds `lines[..fixed]` (and the rest of this frame's fixed content);
    /// the kept steady layer holds `lines[..steady]`.
    fixed_kept: bool,
    steady_kept: bool,
}

impl Layers<'_> {
    /// The first line this frame draws: the layers kept as they are need none of theirs uploaded,
    /// and a swarm's trails are thousands of steady lines drawn only when a point is recorded.
    fn first_line(&self) -> usize {
        if self.steady > self.fixed && self.steady_kept {
            self.steady
        } else if self.fixed_kept {
            self.fixed
        } else {
            0
        }
    }
}

/// The fixed layer's pixels and what they were drawn from.
struct FixedLayer {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    content: Option<FixedContent>,
}

impl FixedLayer {
    /// A layer texture of `size`, yet to be drawn.
    fn new(device: &wgpu::Device, format: wgpu::TextureFormat, size: wgpu::Extent3d) -> Self {
        let texture = kept_texture(device, "vrcsim kept layer", format, size);
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        Self {
            texture,
            view,
            content: None,
        }
    }

    /// A layer for `layers`' content up to `split` (not drawn yet): `old`'s texture when it is of their
    /// size, else a new one.
    fn to_hold(
        old: Option<Self>,
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
        layers: &Layers<'_>,
        split: usize,
    ) -> Self {
        old.filter(|l| l.texture.size() == layers.size)
            .unwrap_or_else(|| Self::new(device, format, layers.size))
            .with(FixedContent::of(layers.scene, layers.camera, split))
    }

    /// Whether this layer is of `layers`' size and holds their content up to `split`.
    fn holds(&self, layers: &Layers<'_>, split: usize) -> bool {
        self.texture.size() == layers.size
            && self
                .content
                .as_ref()
                .is_some_and(|c| c.matches(layers.scene, layers.camera, split))
    }

    /// This layer's texture, to be drawn with `content`.
    fn with(self, content: FixedContent) -> Self {
        Self {
            content: Some(content),
            ..self
        }
    }
}

/// A texture to keep pixels in between frames: drawn into, copied from and copied into.
pub fn kept_texture(
    device: &wgpu::Device,
    label: &str,
    format: wgpu::TextureFormat,
    size: wgpu::Extent3d,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    })
}

/// What each primitive renderer needs to build its pipeline.
struct PipelineShared<'a> {
    device: &'a wgpu::Device,
    layout: &'a wgpu::PipelineLayout,
    format: wgpu::TextureFormat,
    quads: QuadDraw,
}

/// How a pipeline's one vertex buffer is read.
struct VertexInput<'a> {
    stride: u64,
    step_mode: wgpu::VertexStepMode,
    attributes: &'a [wgpu::VertexAttribute],
    topology: wgpu::PrimitiveTopology,
}

impl PipelineShared<'_> {
    /// The pipeline shape every primitive uses: `vs_main`/`fs_main`, one vertex buffer, no depth,
    /// premultiplied-alpha blending, no culling (quads and polygons come in either winding).
    fn pipeline(&self, label: &str, module: &wgpu::ShaderModule, input: &VertexInput<'_>) -> wgpu::RenderPipeline {
        self.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(label),
            layout: Some(self.layout),
            vertex: wgpu::VertexState {
                module,
                entry_point: Some("vs_main"),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: input.stride,
                    step_mode: input.step_mode,
                    attributes: input.attributes,
                })],
            },
            primitive: wgpu::PrimitiveState {
                topology: input.topology,
                cull_mode: None,
                ..wgpu::PrimitiveState::default()
            },
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module,
                entry_point: Some("fs_main"),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &[("SRGB_TARGET", f64::from(u8::from(self.format.is_srgb())))],
                    ..wgpu::PipelineCompilationOptions::default()
                },
                targets: &[Some(wgpu::ColorTargetState {
                    format: self.format,
                    blend: Some(wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        })
    }
}

impl Renderer {
    /// Builds every pipeline for targets of `format` (the offscreen path uses `Rgba8Unorm`; a window
    /// may use its surface's format, `*Srgb` ones included), drawing quads as is faster on `device`'s
    /// adapter ([`QuadDraw::for_adapter`]).
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        Self::with_quad_draw(device, format, QuadDraw::for_adapter(&device.adapter_info()))
    }

    /// [`Renderer::new`], drawing quads as `quads` says whatever the adapter.
    pub fn with_quad_draw(device: &wgpu::Device, format: wgpu::TextureFormat, quads: QuadDraw) -> Self {
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("vrcsim globals"),
            size: size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("vrcsim globals"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: wgpu::BufferSize::new(size_of::<Globals>() as u64),
                },
                count: None,
            }],
        });
        let globals_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("vrcsim globals"),
            layout: &bind_group_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: globals.as_entire_binding(),
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("vrcsim primitives"),
            bind_group_layouts: &[Some(&bind_group_layout)],
            immediate_size: 0,
        });
        let shared = PipelineShared {
            device,
            layout: &layout,
            format,
            quads,
        };
        Self {
            format,
            quads,
            globals,
            globals_bind_group,
            grid: grid::GridRenderer::new(&shared),
            polygon: polygon::PolygonRenderer::new(&shared),
            line: line::LineRenderer::new(&shared),
            disc: disc::DiscRenderer::new(&shared),
            robot: robot::RobotRenderer::new(&shared),
            marker: marker::MarkerRenderer::new(&shared),
            arrow: arrow::ArrowRenderer::new(&shared),
            text: text::TextRenderer::new(device, format),
            fixed_layer_on: true,
            fixed_layer: None,
            steady_layer: None,
        }
    }

    /// The target format this renderer was built for.
    pub fn format(&self) -> wgpu::TextureFormat {
        self.format
    }

    /// How this renderer draws its quads.
    pub fn quad_draw(&self) -> QuadDraw {
        self.quads
    }

    /// Records the whole frame into `encoder`: uploads this frame's data (through `queue`), then
    /// draws every layer over the scene's background into `target`.
    ///
    /// When `target`'s texture can be copied into (`COPY_DST`), the scene's fixed layer (background,
    /// grid, polygons and `lines[..fixed_lines]`) is drawn into a texture kept by the renderer, and its
    /// steady layer (the fixed layer with `lines[fixed_lines..steady_lines]` over it: trails) into a
    /// second one, made from a copy of the first. The newest of the two is copied into `target` and the
    /// other layers drawn over it. A later frame with the same layer content and camera only copies the
    /// kept pixels; when only the steady lines changed, the fixed layer is copied and they are drawn
    /// over it; the lines of a layer kept as it is are not uploaded either. Otherwise, or with
    /// [`Renderer::set_fixed_layer`]`(false)`, everything is drawn in one pass. Both give the same
    /// pixels: each pixel sees the same primitives blended in the same order, and a pass boundary or a
    /// copy only stores the target's values, which blending reads from the target's format anyway.
    ///
    /// `target` must be a view of a texture of this renderer's format and of `camera.size_px`. The
    /// per-frame buffers are reused, so **submit `encoder` before calling `draw` again**; uploads made
    /// with `Queue::write_buffer` land at the start of the next submission.
    pub fn draw(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        camera: &Camera,
        target: &wgpu::TextureView,
    ) {
        let globals = Globals {
            center: camera.center.to_array(),
            size_px: camera.size_f32().to_array(),
            pixels_per_metre: camera.pixels_per_metre,
            _pad: [0; 3],
        };
        queue.write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));
        let fixed = scene.fixed_lines.min(scene.lines.len());
        let steady = scene.steady_lines.clamp(fixed, scene.lines.len());
        let texture = target.texture();
        let layers_fit = self.fixed_layer_on
            && texture.usage().contains(wgpu::TextureUsages::COPY_DST)
            && texture.format() == self.format
            && texture.mip_level_count() == 1
            && texture.sample_count() == 1
            && texture.depth_or_array_layers() == 1
            && (texture.width(), texture.height()) == camera.size_px;
        let size = texture.size();
        let mut layers = Layers {
            scene,
            camera,
            size,
            fixed,
            steady,
            fixed_instances: 0,
            steady_instances: 0,
            fixed_kept: false,
            steady_kept: false,
        };
        if layers_fit {
            // A layer's content is the whole of what it is drawn from: the steady layer's includes
            // the fixed content, so it may be kept while the fixed layer holds another frame's.
            let kept = |layer: &Option<FixedLayer>, split| layer.as_ref().is_some_and(|l| l.holds(&layers, split));
            (layers.fixed_kept, layers.steady_kept) = (
                kept(&self.fixed_layer, fixed),
                steady > fixed && kept(&self.steady_layer, steady),
            );
        }
        // Only the lines this frame draws are uploaded; the instance counts are of those.
        let first = layers.first_line();
        let splits = [fixed.saturating_sub(first), steady.saturating_sub(first)];
        [layers.fixed_instances, layers.steady_instances] =
            self.line.prepare(device, queue, &scene.lines[first..], splits);
        self.disc.prepare(device, queue, &scene.discs);
        self.robot.prepare(device, queue, &scene.robots);
        self.marker.prepare(device, queue, &scene.markers);
        self.arrow.prepare(device, queue, &scene.arrows);
        self.text.prepare(device, queue, scene, camera);

        let (mut pass, drawn) = if layers_fit {
            let drawn = layers.steady_instances;
            let layer = if steady > fixed {
                self.steady_layer(device, queue, encoder, &layers)
            } else {
                self.fixed_layer(device, queue, encoder, &layers)
            };
            encoder.copy_texture_to_texture(layer.as_image_copy(), texture.as_image_copy(), size);
            let pass = begin_pass(encoder, target, wgpu::LoadOp::Load, "vrcsim scene");
            (pass, drawn)
        } else {
            self.grid.prepare(device, queue, scene.grid.as_ref(), camera);
            self.polygon.prepare(device, queue, &scene.polygons);
            (
                self.draw_fixed(encoder, target, scene, layers.fixed_instances),
                layers.fixed_instances,
            )
        };
        pass.set_bind_group(0, &self.globals_bind_group, &[]);
        self.line.paint_range(&mut pass, drawn..u32::MAX);
        self.disc.paint(&mut pass);
        self.robot.paint(&mut pass);
        self.marker.paint(&mut pass);
        self.arrow.paint(&mut pass);
        self.text.paint(&mut pass);
        drop(pass);
        self.text.finish();
    }

    /// The kept fixed layer's texture, drawn first when it holds other content than `scene`'s (the
    /// grid's and polygons' buffers are prepared only then).
    fn fixed_layer(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        layers: &Layers<'_>,
    ) -> &wgpu::Texture {
        let Layers { scene, camera, .. } = *layers;
        let layer = match self.fixed_layer.take() {
            Some(layer) if layers.fixed_kept => layer,
            old => {
                self.grid.prepare(device, queue, scene.grid.as_ref(), camera);
                self.polygon.prepare(device, queue, &scene.polygons);
                let layer = FixedLayer::to_hold(old, device, self.format, layers, layers.fixed);
                drop(self.draw_fixed(encoder, &layer.view, scene, layers.fixed_instances));
                layer
            }
        };
        &self.fixed_layer.insert(layer).texture
    }

    /// The kept steady layer's texture; when it holds other content than `scene`'s, the fixed layer
    /// ([`Renderer::fixed_layer`]) is copied into it first and the steady lines drawn over it.
    fn steady_layer(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        layers: &Layers<'_>,
    ) -> &wgpu::Texture {
        let layer = match self.steady_layer.take() {
            Some(layer) if layers.steady_kept => layer,
            old => {
                let layer = FixedLayer::to_hold(old, device, self.format, layers, layers.steady);
                let fixed = self.fixed_layer(device, queue, encoder, layers);
                encoder.copy_texture_to_texture(fixed.as_image_copy(), layer.texture.as_image_copy(), layers.size);
                let mut pass = begin_pass(encoder, &layer.view, wgpu::LoadOp::Load, "vrcsim steady layer");
                pass.set_bind_group(0, &self.globals_bind_group, &[]);
                self.line
                    .paint_range(&mut pass, layers.fixed_instances..layers.steady_instances);
                drop(pass);
                layer
            }
        };
        &self.steady_layer.insert(layer).texture
    }

    /// Starts a pass over `target` that clears it to `scene`'s background and draws the fixed layer (grid,
    /// polygons, the first `lines` line instances; all prepared); returns the pass, for more to follow.
    fn draw_fixed(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        scene: &Scene,
        lines: u32,
    ) -> wgpu::RenderPass<'static> {
        let background = clear_color(scene.background, self.format.is_srgb());
        let mut pass = begin_clear_pass(encoder, target, background, "vrcsim scene");
        pass.set_bind_group(0, &self.globals_bind_group, &[]);
        self.grid.paint(&mut pass);
        self.polygon.paint(&mut pass);
        self.line.paint_range(&mut pass, 0..lines);
        pass
    }

    /// Whether [`Renderer::draw`] may keep the scene's fixed layer between frames (on by default).
    /// Off, every frame is drawn in one pass, as with a target that cannot be copied into.
    pub fn set_fixed_layer(&mut self, on: bool) {
        self.fixed_layer_on = on;
        if !on {
            self.fixed_layer = None;
            self.steady_layer = None;
        }
    }

    /// [`Renderer::draw`] into a fresh encoder, submitted at once; returns the submission to wait on.
    pub fn render(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &Scene,
        camera: &Camera,
        target: &wgpu::TextureView,
    ) -> wgpu::SubmissionIndex {
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("vrcsim frame"),
        });
        self.draw(device, queue, &mut encoder, scene, camera, target);
        queue.submit([encoder.finish()])
    }
}

/// The background as a clear value: the sRGB bytes themselves for a `Unorm` target (stored exactly),
/// decoded to linear for an `*Srgb` target (re-encoded to the same bytes on store).
/// A render pass over `target` that first clears it to `clear`, with the `'static` lifetime egui-wgpu
/// wants (the pass keeps what it uses alive). Shared by the scene and the window's egui pass.
pub fn begin_clear_pass(
    encoder: &mut wgpu::CommandEncoder,
    target: &wgpu::TextureView,
    clear: wgpu::Color,
    label: &str,
) -> wgpu::RenderPass<'static> {
    begin_pass(encoder, target, wgpu::LoadOp::Clear(clear), label)
}

/// A render pass over `target` that starts by `load`ing it (clearing, or keeping what it holds).
pub fn begin_pass(
    encoder: &mut wgpu::CommandEncoder,
    target: &wgpu::TextureView,
    load: wgpu::LoadOp<wgpu::Color>,
    label: &str,
) -> wgpu::RenderPass<'static> {
    encoder
        .begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some(label),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load,
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        })
        .forget_lifetime()
}

/// `c` (sRGB bytes) as a clear colour for a target that is (`srgb_target`) or is not sRGB-encoded.
pub fn clear_color(c: crate::scene::Rgba, srgb_target: bool) -> wgpu::Color {
    let ch = |b: u8| {
        let v = f64::from(b) / 255.0;
        if srgb_target { srgb_to_linear(v) } else { v }
    };
    wgpu::Color {
        r: ch(c[0]),
        g: ch(c[1]),
        b: ch(c[2]),
        a: f64::from(c[3]) / 255.0,
    }
}

fn srgb_to_linear(v: f64) -> f64 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

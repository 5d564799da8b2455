//! The window and everything on the device tied to it: the surface (or the software presenter), the
//! scene renderer, the egui painter, the map texture and, on a software rasteriser, the kept panels.
//!
//! [`Gfx::new`] opens the window, picks the adapter and decides once how frames reach the window
//! ([`Presenter`]) and who paints egui ([`WindowPainter`]): on a GPU egui-wgpu paints egui over the
//! map's blit in one pass a frame, as egui's own integrations do; on a software rasteriser (an adapter
//! of type `Cpu`) the project's straight-line painter does, and the panels are kept between frames.
//! The redraw ([`super::frame`]) asks [`Gfx::frame_target`] for a texture to draw into, has
//! [`Gfx::paint_frame`] compose the window, and hands the frame back to the presenter.

use super::software::panels::PanelPaint;
use super::software::present::{self, PresentError, PresentWith, SoftwarePresenter};
use super::{AppError, AppOptions, WindowFrame, capture, software};
use crate::render::blit::{Blit, BlitSource};
use crate::render::{GpuContext, QuadDraw, Renderer};
use std::sync::Arc;
use winit::event_loop::ActiveEventLoop;
use winit::window::Window;

/// Everything tied to the window and the device.
pub(super) struct Gfx {
    pub(super) window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    pub(super) config: wgpu::SurfaceConfiguration,
    /// The frame's texture can be copied from (screenshots read it directly).
    pub(super) surface_copy_src: bool,
    pub(super) ctx: GpuContext,
    pub(super) scene_renderer: Renderer,
    pub(super) egui_state: egui_winit::State,
    pub(super) map: MapTarget,
    blit: Blit,
    /// Who paints egui, chosen once when the window opens.
    painter: WindowPainter,
    /// How frames reach the window, chosen once when the window opens.
    pub(super) presenter: Presenter,
}

/// Who paints egui's meshes over the map.
enum WindowPainter {
    /// A GPU: egui-wgpu, the whole window in one pass every frame.
    Gpu(Box<egui_wgpu::Renderer>),
    /// A software rasteriser: the project's straight-line painter, and the panels' pixels kept
    /// between frames ([`software`]).
    Software(Box<software::Painter>),
}

/// How frames reach the window: through the wgpu surface, or read back and copied to the window by
/// the software presenter ([`software::present`]), which then owns the texture frames are drawn into and the
/// surface is never configured.
pub(super) enum Presenter {
    Surface {
        /// The last surface texture was suboptimal: reconfigure after presenting it.
        reconfigure_after_present: bool,
    },
    Software(SoftwarePresenter),
}

impl Presenter {
    pub(super) fn is_software(&self) -> bool {
        matches!(self, Self::Software(_))
    }
}

/// What a frame is drawn into: the surface's texture, or the software presenter's.
pub(super) enum FrameTarget {
    Surface(wgpu::SurfaceTexture),
    Software(wgpu::Texture),
}

impl FrameTarget {
    pub(super) fn texture(&self) -> &wgpu::Texture {
        match self {
            Self::Surface(f) => &f.texture,
            Self::Software(t) => t,
        }
    }
}

/// The offscreen texture the scene is drawn into (`view`), bound for the blit into the map's rectangle.
pub(super) struct MapTarget {
    pub(super) view: wgpu::TextureView,
    source: BlitSource,
}

impl MapTarget {
    fn new(device: &wgpu::Device, blit: &Blit, size: (u32, u32), format: wgpu::TextureFormat) -> Self {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("vrcsim map"),
            size: wgpu::Extent3d {
                width: size.0.max(1),
                height: size.1.max(1),
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            // The surface's: the blit passes texels through unchanged, so both must agree on sRGB.
            format,
            // COPY_DST: the renderer copies the map's kept layers in; COPY_SRC: the window copies the
            // map out ([`PanelCache`]).
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_DST
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let source = blit.source(device, &view);
        Self { view, source }
    }
}

/// Opens the window and finds an adapter that can draw to it. The instance is created with the event
/// loop's display handle, which GL (EGL) needs for a window surface under X11.
fn open_window(
    event_loop: &ActiveEventLoop,
    opts: &AppOptions,
) -> Result<(Arc<Window>, wgpu::Surface<'static>, GpuContext), AppError> {
    let attrs = Window::default_attributes()
        .with_title("vrcsim")
        .with_inner_size(winit::dpi::LogicalSize::new(opts.size.0, opts.size.1));
    let window = Arc::new(
        event_loop
            .create_window(attrs)
            .map_err(|e| AppError::NoDisplay(e.to_string()))?,
    );
    let desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env()
        .with_display_handle(Box::new(event_loop.owned_display_handle()));
    let instance = wgpu::Instance::new(desc);
    let surface = instance
        .create_surface(Arc::clone(&window))
        .map_err(|e| AppError::Adapter(format!("cannot create a surface: {e}")))?;
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::HighPerformance,
        force_fallback_adapter: false,
        compatible_surface: Some(&surface),
        apply_limit_buckets: false,
    }))
    .map_err(|e| AppError::Adapter(e.to_string()))?;
    let ctx = GpuContext::from_adapter(instance, adapter)?;
    Ok((window, surface, ctx))
}

/// The presenter `--present` asks for on this adapter: the software presenter where it is wanted and
/// the window supports it (`auto` falls back to the surface with a warning), else the surface.
fn choose_presenter(window: &Arc<Window>, opts: &AppOptions, ctx: &GpuContext) -> Result<Presenter, PresentError> {
    if !opts.present.software_for(ctx.adapter_info().device_type) {
        return Ok(Presenter::Surface {
            reconfigure_after_present: false,
        });
    }
    match SoftwarePresenter::new(window, opts.vsync) {
        Ok(p) => Ok(Presenter::Software(p)),
        Err(e) if opts.present == PresentWith::Software => Err(e),
        Err(e) => {
            log::warn!("{e}: presenting through the surface");
            Ok(Presenter::Surface {
                reconfigure_after_present: false,
            })
        }
    }
}

/// The surface's configuration for `presenter` (a capturable format, copies out for screenshots and
/// in for the kept panels where the surface allows them), and whether frames can be copied from.
fn surface_config(
    surface: &wgpu::Surface<'static>,
    ctx: &GpuContext,
    presenter: &Presenter,
    size: winit::dpi::PhysicalSize<u32>,
    vsync: bool,
) -> Result<(wgpu::SurfaceConfiguration, bool), AppError> {
    let caps = surface.get_capabilities(&ctx.adapter);
    let format = if presenter.is_software() {
        Ok(present::SOFTWARE_FORMAT)
    } else {
        caps.formats
            .iter()
            .copied()
            .filter(|f| capture::capturable(*f))
            // egui blends in gamma space and prefers a non-sRGB target.
            .min_by_key(|f| f.is_srgb())
            .or_else(|| caps.formats.first().copied())
            .ok_or_else(|| AppError::Adapter("the surface supports no format on this adapter".to_owned()))
    }?;
    // The software presenter's texture is read back anyway, and screenshots read it too.
    let copy_src = presenter.is_software() || caps.usages.contains(wgpu::TextureUsages::COPY_SRC);
    let mut usage = wgpu::TextureUsages::RENDER_ATTACHMENT;
    if copy_src {
        usage |= wgpu::TextureUsages::COPY_SRC;
    }
    // Copies in let the window reuse the panels' pixels ([`PanelCache`]); a GL surface has none.
    usage |= caps.usages & wgpu::TextureUsages::COPY_DST;
    let config = wgpu::SurfaceConfiguration {
        usage,
        format,
        width: size.width,
        height: size.height,
        present_mode: if vsync {
            wgpu::PresentMode::AutoVsync
        } else {
            wgpu::PresentMode::AutoNoVsync
        },
        desired_maximum_frame_latency: 2,
        alpha_mode: caps
            .alpha_modes
            .first()
            .copied()
            .unwrap_or(wgpu::CompositeAlphaMode::Auto),
        view_formats: vec![],
        color_space: wgpu::SurfaceColorSpace::Auto,
    };
    Ok((config, copy_src))
}

impl Gfx {
    pub(super) fn new(
        event_loop: &ActiveEventLoop,
        opts: &AppOptions,
        egui_ctx: &egui::Context,
    ) -> Result<Self, AppError> {
        let (window, surface, ctx) = open_window(event_loop, opts)?;
        let presenter = choose_presenter(&window, opts, &ctx)?;
        let size = window.inner_size();
        let (config, surface_copy_src) = surface_config(&surface, &ctx, &presenter, size, opts.vsync)?;
        let info = ctx.adapter_info();
        log::info!(
            "window {}x{} {:?} on {} ({:?}, {:?}), presented {}",
            size.width,
            size.height,
            config.format,
            info.name,
            info.backend,
            info.device_type,
            if presenter.is_software() {
                "in software".to_owned()
            } else {
                format!("through the surface, usage {:?}", config.usage)
            }
        );
        let format = config.format;
        // Instanced quads on every adapter: the window draws the next frame's map while this one is
        // presented, which hides the vertex work that expanded quads save a software rasteriser.
        let scene_renderer = Renderer::with_quad_draw(&ctx.device, format, QuadDraw::Instanced);
        let painter = if info.device_type == wgpu::DeviceType::Cpu {
            WindowPainter::Software(Box::new(software::Painter::new(&ctx.device, format)))
        } else {
            let options = egui_wgpu::RendererOptions::default();
            WindowPainter::Gpu(Box::new(egui_wgpu::Renderer::new(&ctx.device, format, options)))
        };
        let blit = Blit::new(&ctx.device, format);
        let map = MapTarget::new(&ctx.device, &blit, (1, 1), format);
        let max_side = ctx.device.limits().max_texture_dimension_2d as usize;
        let egui_state = egui_winit::State::new(
            egui_ctx.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(max_side),
        );
        let mut gfx = Self {
            window,
            surface,
            config,
            surface_copy_src,
            ctx,
            scene_renderer,
            egui_state,
            map,
            blit,
            painter,
            presenter,
        };
        gfx.resize(size);
        Ok(gfx)
    }

    /// Follows the window's new size. A 0-sized configuration panics, so a minimised window is
    /// simply not drawn; the software presenter follows the size when it next draws.
    pub(super) fn resize(&mut self, size: winit::dpi::PhysicalSize<u32>) {
        self.config.width = size.width;
        self.config.height = size.height;
        if size.width > 0 && size.height > 0 && !self.presenter.is_software() {
            self.surface.configure(&self.ctx.device, &self.config);
        }
    }

    /// Makes the map texture `size` (physical pixels).
    pub(super) fn ensure_map(&mut self, size: (u32, u32)) {
        let limit = self.ctx.device.limits().max_texture_dimension_2d;
        let size = (size.0.clamp(1, limit), size.1.clamp(1, limit));
        let cur = self.map.view.texture().size();
        if (cur.width, cur.height) == size {
            return;
        }
        self.map = MapTarget::new(&self.ctx.device, &self.blit, size, self.scene_renderer.format());
    }

    /// The texture to draw this frame into, or `None` when the frame is to be skipped.
    pub(super) fn frame_target(&mut self) -> Result<Option<FrameTarget>, AppError> {
        let size = (self.config.width, self.config.height);
        match &mut self.presenter {
            Presenter::Software(software) => Ok(Some(FrameTarget::Software(software.texture(&self.ctx.device, size)?))),
            Presenter::Surface { .. } => Ok(self.acquire()?.map(FrameTarget::Surface)),
        }
    }

    /// The next surface texture, or `None` when this frame is to be skipped (timeout, occluded, or a
    /// surface that was outdated or lost and has just been reconfigured).
    fn acquire(&mut self) -> Result<Option<wgpu::SurfaceTexture>, AppError> {
        Ok(match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) => Some(t),
            wgpu::CurrentSurfaceTexture::Suboptimal(t) => {
                // Draw this one, reconfigure once it is presented (not while it is held: wgpu forbids it).
                log::debug!("suboptimal surface: reconfiguring after this frame");
                if let Presenter::Surface {
                    reconfigure_after_present,
                } = &mut self.presenter
                {
                    *reconfigure_after_present = true;
                }
                Some(t)
            }
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => None,
            wgpu::CurrentSurfaceTexture::Outdated => {
                let size = self.window.inner_size();
                self.resize(size);
                None
            }
            wgpu::CurrentSurfaceTexture::Lost => {
                log::warn!("window surface lost; recreating it");
                self.surface = self
                    .ctx
                    .instance
                    .create_surface(Arc::clone(&self.window))
                    .map_err(|e| AppError::Adapter(format!("cannot recreate the lost surface: {e}")))?;
                let size = self.window.inner_size();
                self.resize(size);
                None
            }
            wgpu::CurrentSurfaceTexture::Validation => {
                self.ctx.check()?;
                None
            }
        })
    }

    /// Records what the presenter needs at the end of the frame's commands (the software presenter's
    /// copy into its readback buffer).
    pub(super) fn finish_commands(&self, encoder: &mut wgpu::CommandEncoder) {
        if let Presenter::Software(software) = &self.presenter {
            software.copy_out(encoder);
        }
    }

    /// Presents a surface frame (reconfiguring after it if the surface said it was suboptimal). A
    /// software frame is presented later by [`Gfx::present_software`].
    pub(super) fn present_surface(&mut self, frame: FrameTarget) {
        let FrameTarget::Surface(frame) = frame else {
            return;
        };
        self.ctx.queue.present(frame);
        if let Presenter::Surface {
            reconfigure_after_present,
        } = &mut self.presenter
            && std::mem::take(reconfigure_after_present)
        {
            let size = self.window.inner_size();
            self.resize(size);
        }
    }

    /// Copies a frame drawn into the software presenter's texture to the window once `submission`
    /// is done; nothing through a surface.
    pub(super) fn present_software(&mut self, submission: wgpu::SubmissionIndex) -> Result<(), AppError> {
        if let Presenter::Software(presenter) = &mut self.presenter {
            presenter.present(&self.ctx.device, submission)?;
        }
        Ok(())
    }

    /// Applies one of egui's texture deltas.
    pub(super) fn update_texture(&mut self, id: egui::TextureId, delta: &egui::epaint::ImageDelta) {
        let (device, queue) = (&self.ctx.device, &self.ctx.queue);
        match &mut self.painter {
            WindowPainter::Gpu(egui) => egui.update_texture(device, queue, id, delta),
            WindowPainter::Software(sw) => sw.update_texture(device, queue, id, delta),
        }
    }

    /// Drops a texture egui freed.
    pub(super) fn free_texture(&mut self, id: egui::TextureId) {
        match &mut self.painter {
            WindowPainter::Gpu(egui) => egui.free_texture(&id),
            WindowPainter::Software(sw) => sw.free_texture(id),
        }
    }

    /// egui ran again and gave `new` to paint instead of `old` (`textures_changed`: its textures
    /// changed too). egui-wgpu takes each frame's meshes as they come; the software painter notes
    /// what to upload and paint again.
    pub(super) fn meshes_changed(
        &mut self,
        old: &[egui::ClippedPrimitive],
        new: &[egui::ClippedPrimitive],
        textures_changed: bool,
    ) {
        if let WindowPainter::Software(sw) = &mut self.painter {
            sw.meshes_changed(old, new, textures_changed);
        }
    }

    /// Composes the window into `target`: from the kept panels where the software painter keeps them
    /// and `target` takes copies, else in one pass ([`Gfx::paint_window`]).
    pub(super) fn paint_frame(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::Texture,
        window: &WindowFrame,
    ) -> PanelPaint {
        if let WindowPainter::Software(sw) = &mut self.painter
            && let Some(paint) = sw.paint_kept(&self.ctx.device, &self.ctx.queue, encoder, target, window)
        {
            return paint;
        }
        self.paint_window(encoder, target, window);
        PanelPaint::Whole
    }

    /// Paints the window into `target` in one pass: clears it to the panel colour, blits the map
    /// texture into the map's rectangle (clipped to the target) and lets egui paint over that. The
    /// panels are painted without a fill of their own: the clear provides it.
    pub(super) fn paint_window(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::Texture,
        paint: &WindowFrame,
    ) {
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: paint.screen.size_px,
            pixels_per_point: paint.screen.pixels_per_point,
        };
        if let WindowPainter::Gpu(egui) = &mut self.painter {
            // Paint callbacks are never used, so there are no extra command buffers to submit.
            let _no_callbacks = egui.update_buffers(&self.ctx.device, &self.ctx.queue, encoder, paint.jobs, &screen);
        }
        let view = target.create_view(&wgpu::TextureViewDescriptor::default());
        let mut pass = crate::render::begin_clear_pass(encoder, &view, paint.panel, "vrcsim window");
        let target_size = (target.width(), target.height());
        self.blit.draw(
            &self.ctx.queue,
            &mut pass,
            &self.map.source,
            paint.map_origin,
            target_size,
        );
        match &self.painter {
            WindowPainter::Gpu(egui) => egui.render(&mut pass, paint.jobs, &screen),
            WindowPainter::Software(sw) => sw.paint(&mut pass, paint),
        }
    }
}

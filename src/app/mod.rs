//! The interactive sandbox window: a winit 0.30 [`ApplicationHandler`] event loop, a wgpu surface or
//! the software presenter ([`present`]), egui (egui-winit for input, the project's [`EguiPainter`] for
//! painting) and the shared scene [`Renderer`].
//!
//! How a frame goes: the elapsed real time times the playback speed is owed to the World, which takes
//! a whole number of `step()`s of its fixed `dt` (the remainder carries over, so the simulation is
//! independent of the frame rate: [`AppState::advance`]). egui then lays out the panels
//! ([`panels::frame`]) if [`cache::UiSchedule`] says so (after input, when egui asks, and at 10 Hz while
//! only the simulation changes them); otherwise the last frame's meshes stand. The scene is rendered
//! every frame into an offscreen map texture of the surface's format, sized to the map area in physical
//! pixels, by the same [`Renderer`] the offscreen path uses (so HUD and legend land in the map's
//! corners, not under a panel). On a surface that takes copies the window is then the panels' kept
//! pixels, the map copied into its rectangle and the meshes that reach into the map painted over it
//! ([`cache::PanelCache`]); otherwise (GL) one pass clears the surface to the panel colour, draws the map
//! texture 1:1 into the map's rectangle ([`Blit`]) and paints egui's meshes over it with the window's own
//! [`EguiPainter`]. Both give the same pixels, in one command buffer; a screenshot reads back the same
//! composition ([`capture`]).
//!
//! Once a frame is submitted, the World advances and the next frame's map is drawn and submitted
//! ([`NextMap`]); in software before this frame is presented, so the rasteriser has work while the
//! frame goes to the window. On a software adapter the frame goes there read back, as an image in shared memory
//! ([`present::SoftwarePresenter`]), rather than through a wgpu surface: see [`present`] for why.
//!
//! Why this way: on a software rasteriser (llvmpipe) the cost of a frame is the pixels each shader
//! touches. The panels have no fill of their own (the clear provides it), egui paints no map image (the
//! blit does, at a tenth of the cost), and egui's meshes go through a straight-line shader rather than
//! egui-wgpu's branching one (about a third of the cost per pixel). Plots thin their series to the
//! plot's width ([`plots::decimate`]).
//!
//! Surfaces: resizes reconfigure, a 0 x 0 (minimised) window is not configured and not drawn,
//! `Outdated`/`Lost` surfaces are reconfigured and the frame skipped, `Timeout`/`Occluded` skip it.
//! The software presenter follows the window's size when it next draws, and does not draw at 0 x 0.
//! The instance is created with the event loop's display handle, which GL (EGL) needs for a window
//! surface under X11.

pub mod cache;
pub mod capture;
pub mod compare;
mod exercise;
pub mod input;
pub mod panels;
pub mod plots;
pub mod present;
pub mod preview;
pub mod reference;
pub mod state;
pub mod timeline;

pub use state::AppState;

use crate::render::blit::{Blit, BlitSource};
use crate::render::egui_paint::{EguiPainter, Screen};
use crate::render::{GpuContext, GpuError, QuadDraw, Renderer};
use crate::sim::ScenarioError;
use cache::{PanelCache, PanelPaint, UiSchedule, WindowFrame};
use plots::PlotKind;
use present::{PresentError, PresentWith, SoftwarePresenter};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::window::{Window, WindowId};

/// What `vrcsim app` was asked to do.
#[derive(Clone, Debug)]
pub struct AppOptions {
    /// Built-in name or TOML path.
    pub scenario: String,
    /// Close after this many presented frames (automation).
    pub exit_after_frames: Option<u64>,
    /// Write the last presented frame here as PNG (with `exit_after_frames`), or the first one
    /// otherwise.
    pub screenshot: Option<PathBuf>,
    /// Fail (exit 1) if the screenshot is blank ([`capture::check_not_blank`]).
    pub check_not_blank: bool,
    /// Initial inner window size, logical pixels.
    pub size: (u32, u32),
    /// Wait for vertical blank when presenting (off measures the real frame rate).
    pub vsync: bool,
    /// How frames reach the window ([`present`]).
    pub present: PresentWith,
    /// Fail (exit 1) unless the window shows the screenshot's pixels after the last frame (X11 only;
    /// needs `screenshot`).
    pub check_window: bool,
    /// Automation: resize the window, minimise it to 0 x 0 and restore it during the run
    /// (`Exercise`), so CI checks the surface handling in a real window.
    pub exercise_window: bool,
}

impl Default for AppOptions {
    fn default() -> Self {
        Self {
            scenario: "paper-fig11".to_owned(),
            exit_after_frames: None,
            screenshot: None,
            check_not_blank: false,
            size: (1280, 720),
            vsync: true,
            present: PresentWith::Auto,
            check_window: false,
            exercise_window: false,
        }
    }
}

/// Why the window could not run.
#[derive(Debug, thiserror::Error)]
pub enum AppError {
    #[error(
        "cannot open a window: {0}. Without a display use `vrcsim run --scenario S` (headless run) or \
         `vrcsim render --scenario S --out DIR` (PNG frames), or run under a virtual display: \
         xvfb-run -a -s \"-screen 0 1280x720x24\" vrcsim app"
    )]
    NoDisplay(String),
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error("no GPU adapter can draw to this window: {0}; try WGPU_BACKEND=gl or WGPU_BACKEND=vulkan")]
    Adapter(String),
    #[error(transparent)]
    Context(#[from] crate::render::ContextError),
    #[error(transparent)]
    Gpu(#[from] GpuError),
    #[error("screenshot {path}: {message}")]
    Screenshot { path: PathBuf, message: String },
    #[error("the screenshot {path} is blank: {message}")]
    Blank { path: PathBuf, message: String },
    #[error(transparent)]
    Present(#[from] PresentError),
    #[error("the window does not show the frame presented: {0}")]
    Window(String),
}

/// What a run of the window did (printed on exit).
#[derive(Clone, Debug, Default)]
pub struct RunReport {
    /// Frames presented.
    pub frames: u64,
    /// Wall time from the first to the last presented frame, s.
    pub seconds: f64,
    /// Final surface size, physical pixels.
    pub size: (u32, u32),
    pub adapter: String,
    /// Simulated time reached, s.
    pub sim_time: f64,
    /// Frames that laid the panels out (ran egui), that painted them whole, and that painted them
    /// again only where they changed ([`cache`]).
    pub ui_frames: u64,
    pub panel_paints: u64,
    pub panel_part_paints: u64,
    /// Frames whose map was the one drawn ahead while the frame before was presented ([`NextMap`]).
    pub maps_drawn_ahead: u64,
    /// The frames reached the window through the software presenter, not a surface ([`present`]).
    pub presented_in_software: bool,
}

impl RunReport {
    /// Frames per second over the run (the first frame's start-up excluded).
    pub fn fps(&self) -> f64 {
        if self.frames > 1 && self.seconds > 0.0 {
            (self.frames - 1) as f64 / self.seconds
        } else {
            0.0
        }
    }
}

/// Opens the window and runs until it is closed or `exit_after_frames` frames were presented.
pub fn run(opts: AppOptions) -> Result<RunReport, AppError> {
    // Load first: a bad scenario is bad input whether or not there is a display.
    let state = AppState::load(&opts.scenario)?;
    if cfg!(all(unix, not(target_os = "macos")))
        && std::env::var_os("DISPLAY").is_none()
        && std::env::var_os("WAYLAND_DISPLAY").is_none()
        && std::env::var_os("WAYLAND_SOCKET").is_none()
    {
        return Err(AppError::NoDisplay(
            "neither DISPLAY nor WAYLAND_DISPLAY is set".to_owned(),
        ));
    }
    let event_loop = EventLoop::new().map_err(|e| AppError::NoDisplay(e.to_string()))?;
    let opts_exercise = opts.exercise_window.then_some(exercise::Exercise {
        minimised_left: None,
        restored: false,
    });
    let mut app = App {
        opts,
        state,
        plot_kind: PlotKind::Errors,
        egui_ctx: {
            let ctx = egui::Context::default();
            transparent_panels(&ctx);
            ctx
        },
        gfx: None,
        error: None,
        report: RunReport::default(),
        first_frame: None,
        last_advance: None,
        exercise: opts_exercise,
        ui: UiSchedule::default(),
        jobs: Vec::new(),
        prepared: None,
        next_map: None,
    };
    event_loop
        .run_app(&mut app)
        .map_err(|e| AppError::NoDisplay(e.to_string()))?;
    if let Some(e) = app.error {
        return Err(e);
    }
    app.report.sim_time = app.state.world.time;
    Ok(app.report)
}

/// Everything tied to the window and the device.
struct Gfx {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    /// The surface texture can be copied from (screenshots read it directly).
    surface_copy_src: bool,
    ctx: GpuContext,
    scene_renderer: Renderer,
    egui_painter: EguiPainter,
    egui_state: egui_winit::State,
    map: MapTarget,
    blit: Blit,
    panels: PanelCache,
    /// The last surface texture was suboptimal: reconfigure after presenting it.
    reconfigure_after_present: bool,
    /// Presents in software instead of through `surface`, which then is never configured.
    software: Option<SoftwarePresenter>,
}

/// What a frame is drawn into: the surface's texture, or the software presenter's.
enum FrameTarget {
    Surface(wgpu::SurfaceTexture),
    Software(wgpu::Texture),
}

impl FrameTarget {
    fn texture(&self) -> &wgpu::Texture {
        match self {
            Self::Surface(f) => &f.texture,
            Self::Software(t) => t,
        }
    }
}

/// The offscreen texture the scene is drawn into (`view`), bound for the blit into the map's rectangle.
struct MapTarget {
    view: wgpu::TextureView,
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

impl Gfx {
    fn new(event_loop: &ActiveEventLoop, opts: &AppOptions, egui_ctx: &egui::Context) -> Result<Self, AppError> {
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
        let size = window.inner_size();
        let info = ctx.adapter_info();
        let software = if opts.present.software_for(info.device_type) {
            match SoftwarePresenter::new(&window, opts.vsync) {
                Ok(p) => Some(p),
                Err(e) if opts.present == PresentWith::Software => return Err(e.into()),
                Err(e) => {
                    log::warn!("{e}: presenting through the surface");
                    None
                }
            }
        } else {
            None
        };
        let caps = surface.get_capabilities(&ctx.adapter);
        let format = if software.is_some() {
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
        let surface_copy_src = software.is_some() || caps.usages.contains(wgpu::TextureUsages::COPY_SRC);
        let mut usage = wgpu::TextureUsages::RENDER_ATTACHMENT;
        if surface_copy_src {
            usage |= wgpu::TextureUsages::COPY_SRC;
        }
        // Copies in let the window reuse the panels' pixels ([`PanelCache`]); a GL surface has none.
        usage |= caps.usages & wgpu::TextureUsages::COPY_DST;
        let config = wgpu::SurfaceConfiguration {
            usage,
            format,
            width: size.width,
            height: size.height,
            present_mode: if opts.vsync {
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
        if size.width > 0 && size.height > 0 && software.is_none() {
            surface.configure(&ctx.device, &config);
        }
        log::info!(
            "window {}x{} {format:?} on {} ({:?}, {:?}), presented {}",
            size.width,
            size.height,
            info.name,
            info.backend,
            info.device_type,
            if software.is_some() {
                "in software".to_owned()
            } else {
                format!("through the surface, usage {usage:?}")
            }
        );
        // Instanced quads, whatever the adapter: on lavapipe the offscreen path draws a software
        // rasteriser's quads expanded ([`QuadDraw`]), but in the window, with the next map drawn while
        // the frame is presented, the map's frame period is 0.93x instanced (one process, both ways
        // in turn: docs/BENCHMARKS.md), and through a surface it was the same either way.
        let scene_renderer = Renderer::with_quad_draw(&ctx.device, format, QuadDraw::Instanced);
        let egui_painter = EguiPainter::new(&ctx.device, format);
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
        Ok(Self {
            window,
            surface,
            config,
            surface_copy_src,
            ctx,
            scene_renderer,
            egui_painter,
            egui_state,
            map,
            blit,
            panels: PanelCache::default(),
            reconfigure_after_present: false,
            software,
        })
    }

    fn resize(&mut self, size: winit::dpi::PhysicalSize<u32>) {
        self.config.width = size.width;
        self.config.height = size.height;
        // A 0-sized configuration panics; a minimised window is simply not drawn. The software
        // presenter follows the size when it next draws.
        if size.width > 0 && size.height > 0 && self.software.is_none() {
            self.surface.configure(&self.ctx.device, &self.config);
        }
    }

    /// Makes the map texture `size` (physical pixels).
    fn ensure_map(&mut self, size: (u32, u32)) {
        let limit = self.ctx.device.limits().max_texture_dimension_2d;
        let size = (size.0.clamp(1, limit), size.1.clamp(1, limit));
        let cur = self.map.view.texture().size();
        if (cur.width, cur.height) == size {
            return;
        }
        self.map = MapTarget::new(&self.ctx.device, &self.blit, size, self.scene_renderer.format());
    }
}

struct App {
    opts: AppOptions,
    state: AppState,
    plot_kind: PlotKind,
    egui_ctx: egui::Context,
    gfx: Option<Gfx>,
    error: Option<AppError>,
    report: RunReport,
    first_frame: Option<Instant>,
    /// When the simulation last advanced ([`advance_dt`]).
    last_advance: Option<Instant>,
    exercise: Option<exercise::Exercise>,
    /// When egui runs, and what it last gave to paint ([`cache`]).
    ui: UiSchedule,
    jobs: Vec<egui::ClippedPrimitive>,
    /// The screen `jobs` were prepared in the painter for.
    prepared: Option<Screen>,
    /// The map drawn for the next frame before this one was presented ([`NextMap`]).
    next_map: Option<NextMap>,
}

/// The map texture as drawn for the next frame, and what it was drawn from.
///
/// After a frame is submitted, the simulation advances and the next frame's map is drawn and
/// submitted at once. With the software presenter that comes before this frame is presented: the
/// presenter waits for the frame on the window's thread and then copies it to the window, and with
/// the next map already queued the rasteriser works on it meanwhile (without, the frame period of
/// `swarm-1000` under Xvfb on lavapipe is 1.16-1.18x longer). Through a wgpu surface it comes after
/// the present: wgpu lets no submission in while a surface presents, and lavapipe's present waits for
/// all the work queued, so drawn first the next map would only delay this frame.
///
/// The next frame uses the map as drawn when nothing it is drawn from has changed since: the world
/// changes only in [`AppState::advance`] (after which the map is drawn again or forgotten) and in
/// egui's pass (the panels, the map's own input), and the camera with it. So when egui did not run,
/// the map stands; when it did, the scene is built again and the map stands if it and the camera are
/// as they were. Otherwise the frame draws its map itself, as it does when there is no map drawn
/// ahead (the first frame, one after a skipped frame), and then draws none ahead if egui ran: while
/// the user pans, zooms or drags, egui runs every frame, and a map drawn ahead would be thrown away.
struct NextMap {
    scene: crate::scene::Scene,
    camera: crate::render::Camera,
}

impl App {
    fn fail(&mut self, event_loop: &ActiveEventLoop, e: AppError) {
        if self.error.is_none() {
            self.error = Some(e);
        }
        event_loop.exit();
    }

    /// Is this presented frame (0-based) the one to capture for `--screenshot`?
    fn capture_cli_frame(&self, index: u64) -> bool {
        self.opts.screenshot.is_some() && index + 1 == self.opts.exit_after_frames.unwrap_or(1)
    }

    fn redraw(&mut self, event_loop: &ActiveEventLoop) -> Result<(), AppError> {
        let now = Instant::now();
        let index = self.report.frames;
        let cli_capture = self.capture_cli_frame(index);
        let Some(gfx) = self.gfx.as_mut() else {
            return Ok(());
        };
        if gfx.config.width == 0 || gfx.config.height == 0 {
            if let Some(ex) = self.exercise.as_mut()
                && let Some(left) = ex.minimised_left.as_mut()
            {
                *left = left.saturating_sub(1);
                if *left == 0 && !ex.restored {
                    ex.restored = true;
                    gfx.window.set_minimized(false);
                    let size = gfx.window.inner_size();
                    eprintln!("exercise: restored to {}x{}", size.width, size.height);
                    gfx.resize(size);
                }
            }
            // The simulation waits while the window is minimised: this time is not owed to it.
            self.last_advance = Some(now);
            return Ok(());
        }
        let t0 = Instant::now();

        // egui runs when the schedule says; otherwise the last frame's meshes are painted again. A
        // surface resized without a `Resized` event (reconfigured after `Outdated`, say) is laid out too.
        let surface = [gfx.config.width, gfx.config.height];
        let resized = self.prepared.is_some_and(|p| p.size_px != surface);
        let run_ui = cli_capture || resized || self.ui.due(now, self.state.world.time);
        let mut free: Vec<egui::TextureId> = Vec::new();
        if run_ui {
            let raw = gfx.egui_state.take_egui_input(&gfx.window);
            let shown = self.state.world.time;
            let (state, kind) = (&mut self.state, &mut self.plot_kind);
            let out = self
                .egui_ctx
                .run_ui(raw, |ui| panels::frame(ui, state, kind, input::MapSource::Composited));
            gfx.egui_state.handle_platform_output(&gfx.window, out.platform_output);
            let delay = out
                .viewport_output
                .get(&egui::ViewportId::ROOT)
                .map_or(Duration::MAX, |v| v.repaint_delay);
            self.ui.ran(now, shown, delay);
            if self.state.world.time.to_bits() != shown.to_bits() {
                // The panels changed the World (a reset, a step) after showing it: show it again.
                self.ui.touch();
            }
            let jobs = self.egui_ctx.tessellate(out.shapes, out.pixels_per_point);
            // Texture updates are applied whether or not this frame is presented: egui sends each once.
            let mut textures = out.textures_delta;
            let textures_changed = !textures.set.is_empty();
            for (id, deltas) in textures.set.drain() {
                for delta in deltas {
                    gfx.egui_painter
                        .update_texture(&gfx.ctx.device, &gfx.ctx.queue, id, &delta);
                }
            }
            free = textures.free.drain().collect();
            let changes = if textures_changed {
                cache::Changes::All
            } else {
                cache::changes(&self.jobs, &jobs)
            };
            if changes != cache::Changes::Within(Vec::new()) {
                // The painter takes the new meshes below, and the panels are painted again where
                // they changed.
                gfx.panels.changed(changes);
                self.prepared = None;
            }
            self.jobs = jobs;
            self.report.ui_frames += 1;
        }
        let t_ui = t0.elapsed();
        let frame = match gfx.software.as_mut() {
            Some(software) => software
                .texture(&gfx.ctx.device, (gfx.config.width, gfx.config.height))
                .map(|t| Some(FrameTarget::Software(t)))
                .map_err(AppError::from),
            None => acquire(gfx).map(|f| f.map(FrameTarget::Surface)),
        };
        // Freed after this frame's submission (or now, if it is skipped).
        let free_textures = |gfx: &mut Gfx| {
            for id in &free {
                gfx.egui_painter.free_texture(*id);
            }
        };
        let Some(frame) = frame? else {
            free_textures(gfx);
            // No frame to present this time: the simulation moves on all the same, and a map drawn
            // ahead no longer shows it.
            let real_dt = advance_dt(&mut self.last_advance);
            self.state.advance(real_dt);
            self.next_map = None;
            return Ok(());
        };

        let size = (frame.texture().width(), frame.texture().height());

        gfx.ensure_map(self.state.camera.size_px);
        let device = &gfx.ctx.device;
        let queue = &gfx.ctx.queue;
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("vrcsim window"),
        });
        let drawn_ahead = match self.next_map.take() {
            Some(next) if next.camera == self.state.camera => {
                if run_ui {
                    let scene = self.state.scene();
                    if scene == next.scene { Ok(()) } else { Err(scene) }
                } else {
                    Ok(())
                }
            }
            _ => Err(self.state.scene()),
        };
        // While the user pans, zooms or drags, egui runs every frame and the map drawn ahead is
        // thrown away: none is drawn ahead for the next frame then.
        let draw_ahead = drawn_ahead.is_ok() || !run_ui;
        if let Err(scene) = drawn_ahead {
            gfx.scene_renderer
                .draw(device, queue, &mut encoder, &scene, &self.state.camera, &gfx.map.view);
        } else {
            self.report.maps_drawn_ahead += 1;
        }

        let screen = Screen {
            size_px: [size.0, size.1],
            pixels_per_point: self.egui_ctx.pixels_per_point(),
        };
        // The kept panels notice a new screen themselves.
        if self.prepared != Some(screen) {
            gfx.egui_painter.prepare(device, queue, &self.jobs, screen);
            self.prepared = Some(screen);
        }
        let window = WindowFrame {
            jobs: &self.jobs,
            screen,
            map: gfx.map.view.texture(),
            map_origin: self.state.map_origin_px,
            panel: panel_colour(&self.egui_ctx, gfx.config.format.is_srgb()),
            // The software presenter draws every frame into the one texture it keeps.
            target_kept: gfx.software.is_some(),
        };
        if PanelCache::supports(frame.texture(), window.map) {
            match gfx
                .panels
                .paint(device, &mut encoder, &gfx.egui_painter, frame.texture(), &window)
            {
                PanelPaint::Reused => {}
                PanelPaint::InPart => self.report.panel_part_paints += 1,
                PanelPaint::Whole => self.report.panel_paints += 1,
            }
        } else {
            paint_window(gfx, &mut encoder, frame.texture(), &window);
            self.report.panel_paints += 1;
        }

        let want_capture = cli_capture || self.state.screenshot_requested;
        let mut pending = None;
        if want_capture {
            if !capture::capturable(gfx.config.format) {
                return Err(AppError::Screenshot {
                    path: self.opts.screenshot.clone().unwrap_or_default(),
                    message: format!("cannot read back a {:?} surface", gfx.config.format),
                });
            }
            if gfx.surface_copy_src {
                pending = Some(capture::queue_copy(device, &mut encoder, frame.texture(), size));
            } else {
                // Paint the same egui frame into a copyable texture of the surface's format.
                let copy = device.create_texture(&wgpu::TextureDescriptor {
                    label: Some("vrcsim screenshot"),
                    size: frame.texture().size(),
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: gfx.config.format,
                    usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                        | wgpu::TextureUsages::COPY_SRC
                        | wgpu::TextureUsages::COPY_DST,
                    view_formats: &[],
                });
                paint_window(gfx, &mut encoder, &copy, &window);
                pending = Some(capture::queue_copy(device, &mut encoder, &copy, size));
            }
        }
        if let Some(software) = &gfx.software {
            software.copy_out(&mut encoder);
        }
        let submission = queue.submit([encoder.finish()]);
        let t_sub = t0.elapsed();
        gfx.window.pre_present_notify();
        // The simulation advances for the next frame, and its map is drawn and submitted ([`NextMap`]):
        // before this frame is presented in software, after it is presented through a surface. The
        // next frame's panels and map both show the world as advanced here.
        if let FrameTarget::Surface(frame) = frame {
            queue.present(frame);
            if std::mem::take(&mut gfx.reconfigure_after_present) {
                let size = gfx.window.inner_size();
                gfx.resize(size);
            }
        }
        let device = &gfx.ctx.device;
        let queue = &gfx.ctx.queue;
        let real_dt = advance_dt(&mut self.last_advance);
        let t = Instant::now();
        self.state.advance(real_dt);
        let t_sim = t.elapsed();
        if draw_ahead {
            // The camera is as this frame's map had it (advancing leaves it be): the map texture fits.
            let scene = self.state.scene();
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("vrcsim next map"),
            });
            gfx.scene_renderer
                .draw(device, queue, &mut encoder, &scene, &self.state.camera, &gfx.map.view);
            queue.submit([encoder.finish()]);
            self.next_map = Some(NextMap {
                scene,
                camera: self.state.camera,
            });
        }
        let t_next = t0.elapsed();
        // A frame drawn into the software presenter's texture (the only kind while it is there).
        if let Some(presenter) = gfx.software.as_mut() {
            presenter.present(device, submission.clone())?;
        }
        let t_present = t0.elapsed();
        free_textures(gfx);
        gfx.ctx.check()?;

        if let Some(p) = pending {
            let img = p.finish(&gfx.ctx, submission)?;
            if cli_capture {
                let path = self.opts.screenshot.clone().unwrap_or_default();
                capture::write_png(&img, &path).map_err(|message| AppError::Screenshot {
                    path: path.clone(),
                    message,
                })?;
                eprintln!("screenshot: {} ({}x{})", path.display(), img.width(), img.height());
                if self.opts.check_not_blank {
                    capture::check_not_blank(&img).map_err(|message| AppError::Blank { path, message })?;
                }
                if self.opts.check_window {
                    present::check_window_shows(&gfx.window, &img).map_err(AppError::Window)?;
                    eprintln!("window check: the X server shows the frame presented");
                }
            }
            if self.state.screenshot_requested {
                self.state.screenshot_requested = false;
                let secs = std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map_or(0, |d| d.as_secs());
                let path = PathBuf::from(format!("vrcsim-screenshot-{secs}-{index}.png"));
                match capture::write_png(&img, &path) {
                    Ok(()) => self.state.info(format!("screenshot {}", path.display())),
                    Err(e) => self.state.fail(format!("screenshot {}: {e}", path.display())),
                }
                // The status line says so on the next frame.
                self.ui.touch();
            }
        }
        self.report.frames += 1;
        self.exercise_step(index);
        log::debug!(
            "frame {index}: sim {t_sim:?} ui {t_ui:?} (ran: {run_ui}) submit {t_sub:?} next map {t_next:?} present {t_present:?} all {:?}",
            t0.elapsed()
        );
        self.report.size = size;
        let first = *self.first_frame.get_or_insert(now);
        self.report.seconds = (Instant::now() - first).as_secs_f64();
        if self.opts.exit_after_frames.is_some_and(|n| self.report.frames >= n) {
            event_loop.exit();
        }
        Ok(())
    }
}

/// Real time since the simulation last advanced (0 the first time), s; `last` becomes now.
fn advance_dt(last: &mut Option<Instant>) -> f64 {
    let now = Instant::now();
    let dt = last.map_or(0.0, |t| (now - t).as_secs_f64());
    *last = Some(now);
    dt
}

/// The next surface texture, or `None` when this frame is to be skipped (timeout, occluded, or a
/// surface that was outdated or lost and has just been reconfigured).
fn acquire(gfx: &mut Gfx) -> Result<Option<wgpu::SurfaceTexture>, AppError> {
    Ok(match gfx.surface.get_current_texture() {
        wgpu::CurrentSurfaceTexture::Success(t) => Some(t),
        wgpu::CurrentSurfaceTexture::Suboptimal(t) => {
            // Draw this one, reconfigure once it is presented (not while it is held: wgpu forbids it).
            log::debug!("suboptimal surface: reconfiguring after this frame");
            gfx.reconfigure_after_present = true;
            Some(t)
        }
        wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => None,
        wgpu::CurrentSurfaceTexture::Outdated => {
            let size = gfx.window.inner_size();
            gfx.resize(size);
            None
        }
        wgpu::CurrentSurfaceTexture::Lost => {
            log::warn!("window surface lost; recreating it");
            gfx.surface = gfx
                .ctx
                .instance
                .create_surface(Arc::clone(&gfx.window))
                .map_err(|e| AppError::Adapter(format!("cannot recreate the lost surface: {e}")))?;
            let size = gfx.window.inner_size();
            gfx.resize(size);
            None
        }
        wgpu::CurrentSurfaceTexture::Validation => {
            gfx.ctx.check()?;
            None
        }
    })
}

/// Paints the window into `target` in one pass: clears it to the panel colour, blits the map texture
/// into the map's rectangle (clipped to the target) and lets egui paint over that. The panels are
/// painted without a fill of their own: the clear provides it.
fn paint_window(gfx: &Gfx, encoder: &mut wgpu::CommandEncoder, target: &wgpu::Texture, paint: &WindowFrame) {
    let view = target.create_view(&wgpu::TextureViewDescriptor::default());
    let mut pass = crate::render::begin_clear_pass(encoder, &view, paint.panel, "vrcsim window");
    let target_size = (target.width(), target.height());
    gfx.blit.draw(
        &gfx.ctx.queue,
        &mut pass,
        &gfx.map.source,
        paint.map_origin,
        target_size,
    );
    gfx.egui_painter.paint(&mut pass, paint.jobs, paint.screen);
}

/// Panels are painted without a fill: the pass under them clears to it, which on a software rasteriser
/// saves a textured quad the size of each panel every frame.
fn transparent_panels(ctx: &egui::Context) {
    ctx.all_styles_mut(|style| style.visuals.panel_fill = egui::Color32::TRANSPARENT);
}

/// The panel fill of egui's current theme, as a clear colour for the surface.
fn panel_colour(ctx: &egui::Context, srgb_target: bool) -> wgpu::Color {
    let fill = match ctx.theme() {
        egui::Theme::Dark => egui::Visuals::dark().panel_fill,
        egui::Theme::Light => egui::Visuals::light().panel_fill,
    };
    crate::render::clear_color(fill.to_array(), srgb_target)
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gfx.is_some() {
            return;
        }
        match Gfx::new(event_loop, &self.opts, &self.egui_ctx) {
            Ok(g) => {
                self.report.adapter = g.ctx.adapter_info().name;
                self.report.presented_in_software = g.software.is_some();
                g.window.request_redraw();
                self.gfx = Some(g);
            }
            Err(e) => self.fail(event_loop, e),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(gfx) = self.gfx.as_mut() else {
            return;
        };
        let response = gfx.egui_state.on_window_event(&gfx.window, &event);
        if response.repaint && !matches!(event, WindowEvent::RedrawRequested) {
            self.ui.touch();
        }
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => gfx.resize(size),
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.redraw(event_loop) {
                    self.fail(event_loop, e);
                }
            }
            _ => {
                if response.repaint {
                    gfx.window.request_redraw();
                }
            }
        }
    }

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        // The simulation runs continuously: draw again as soon as the last frame is out.
        if let Some(g) = &self.gfx {
            g.window.request_redraw();
        }
    }
}

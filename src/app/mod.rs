//! The interactive sandbox window: a winit 0.30 [`ApplicationHandler`] event loop, a wgpu surface,
//! egui (egui-winit for input, egui-wgpu for painting) and the shared scene [`crate::render::Renderer`].
//!
//! How a frame goes (`frame.rs`, one function per stage): the elapsed real time times the playback
//! speed is owed to the World, which takes a whole number of `step()`s of its fixed `dt` (the remainder
//! carries over, so the simulation is independent of the frame rate: [`AppState::advance`]). egui then
//! lays out the panels ([`panels::frame`]) if [`schedule::UiSchedule`] says so (after input, when egui
//! asks, and at 10 Hz while only the simulation changes them); otherwise the last frame's meshes stand.
//! The scene is rendered every frame into an offscreen map texture of the surface's format, sized to
//! the map area in physical pixels, by the same renderer the offscreen path uses (so HUD and legend
//! land in the map's corners, not under a panel). One pass then clears the frame to the panel colour,
//! draws the map texture 1:1 into the map's rectangle ([`crate::render::blit::Blit`]) and paints
//! egui's meshes over it, in one command buffer; a screenshot reads back the same composition
//! ([`capture`]). Once a frame is submitted and presented the World advances and the next frame's map
//! is drawn and submitted ([`NextMap`]). The panels have no fill of their own (the clear provides it)
//! and plots thin their series to the plot's width ([`plots::decimate`]).
//!
//! `gfx.rs` chooses, once when the window opens, the path for the adapter: on a GPU the above is the
//! whole story, as in wgpu's and egui's own examples; on a software rasteriser the painter, the kept
//! panels and the present come from [`software`].
//!
//! Surfaces: resizes reconfigure, a 0 x 0 (minimised) window is not configured and not drawn,
//! `Outdated`/`Lost` surfaces are reconfigured and the frame skipped, `Timeout`/`Occluded` skip it.
//! The software presenter follows the window's size when it next draws, and does not draw at 0 x 0.

pub mod capture;
pub mod compare;
mod exercise;
mod frame;
mod gfx;
pub mod input;
pub mod panels;
pub mod plots;
pub mod preview;
pub mod reference;
mod schedule;
mod sensing;
pub mod software;
pub mod state;
pub mod timeline;
pub mod window_check;

pub use state::AppState;

use crate::render::GpuError;
use crate::render::egui_paint::Screen;
use crate::sim::ScenarioError;
use egui::epaint::ClippedPrimitive;
use gfx::Gfx;
use plots::PlotKind;
use schedule::UiSchedule;
use software::present::{PresentError, PresentWith};
use std::path::PathBuf;
use std::time::Instant;
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::window::WindowId;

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
    #[error("--check-window: {}", window_check::NOT_BUILT)]
    NoWindowCheck,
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
    /// again only where they changed ([`software::panels`]).
    pub ui_frames: u64,
    pub panel_paints: u64,
    pub panel_part_paints: u64,
    /// Frames whose map was the one drawn ahead while the frame before was presented ([`NextMap`]).
    pub maps_drawn_ahead: u64,
    /// The frames reached the window through the software presenter, not a surface ([`software::present`]).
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
    if opts.check_window && !window_check::AVAILABLE {
        return Err(AppError::NoWindowCheck);
    }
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
        last_screen: None,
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

/// What the window shows in one frame, for [`gfx`] to compose.
pub struct WindowFrame<'a> {
    /// egui's meshes.
    pub jobs: &'a [ClippedPrimitive],
    pub screen: Screen,
    /// The map, drawn for this frame, and the top-left of its rectangle in the window (pixels).
    pub map: &'a wgpu::Texture,
    pub map_origin: (u32, u32),
    /// The panels' background.
    pub panel: wgpu::Color,
    /// The target holds what the last [`software::panels::PanelCache::paint`] into it left there: a texture the window
    /// keeps from frame to frame (the software presenter's), not a new surface texture. The panels'
    /// pixels then stand in it outside the map, and only those painted again are copied in.
    pub target_kept: bool,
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
    /// When the simulation last advanced.
    last_advance: Option<Instant>,
    exercise: Option<exercise::Exercise>,
    /// When egui runs ([`schedule`]), and what it last gave to paint.
    ui: UiSchedule,
    jobs: Vec<egui::ClippedPrimitive>,
    /// The screen the last frame was composed for.
    last_screen: Option<Screen>,
    /// The map drawn for the next frame before this one was presented ([`NextMap`]).
    next_map: Option<NextMap>,
}

/// The map texture as drawn for the next frame, and what it was drawn from.
///
/// After a frame is submitted, the simulation advances and the next frame's map is drawn and
/// submitted at once. With the software presenter that comes before this frame is presented: the
/// presenter waits for the frame on the window's thread and then copies it to the window, and with
/// the next map already queued the rasteriser works on it meanwhile. Through a wgpu surface it comes
/// after the present: wgpu lets no submission in while a surface presents, and a software adapter's
/// present waits for all the work queued, so drawn first the next map would only delay this frame.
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
}

/// Panels are painted without a fill: the pass under them clears to it, which saves a textured quad
/// the size of each panel every frame.
fn transparent_panels(ctx: &egui::Context) {
    ctx.all_styles_mut(|style| style.visuals.panel_fill = egui::Color32::TRANSPARENT);
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gfx.is_some() {
            return;
        }
        match Gfx::new(event_loop, &self.opts, &self.egui_ctx) {
            Ok(g) => {
                self.report.adapter = g.ctx.adapter_info().name;
                self.report.presented_in_software = g.presenter.is_software();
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

//! One frame of the window, in stages: the exercise's steps while minimised, egui's pass and its
//! texture deltas, the map (drawn now or ahead), the window composed into the frame's texture, the
//! screenshots queued, the submission and present, the simulation's advance with the next map drawn
//! ahead, the screenshots written and checked, and the frame's report.
//!
//! [`App::redraw`] calls the stages in that order; the module documentation of [`super`] says why
//! the next map is drawn where it is.

use super::WindowFrame;
use super::capture::{self, PendingCapture};
use super::gfx::Gfx;
use super::software::panels::PanelPaint;
use super::{App, AppError, NextMap, input, panels};
use crate::render::egui_paint::Screen;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use winit::event_loop::ActiveEventLoop;

impl App {
    /// Draws and presents one frame (or, minimised or with no surface texture to draw into, none),
    /// then runs the exercise's step and closes the window after `--exit-after-frames`.
    pub(super) fn redraw(&mut self, event_loop: &ActiveEventLoop) -> Result<(), AppError> {
        let now = Instant::now();
        let index = self.report.frames;
        let Some(mut gfx) = self.gfx.take() else {
            return Ok(());
        };
        let drawn = self.draw_frame(&mut gfx, now, index);
        self.gfx = Some(gfx);
        let Some(size) = drawn? else {
            return Ok(());
        };
        self.report.frames += 1;
        self.exercise_step(index);
        self.report.size = size;
        let first = *self.first_frame.get_or_insert(now);
        self.report.seconds = (Instant::now() - first).as_secs_f64();
        if self.opts.exit_after_frames.is_some_and(|n| self.report.frames >= n) {
            event_loop.exit();
        }
        Ok(())
    }

    /// The frame's stages; returns the size presented, or `None` when no frame was.
    fn draw_frame(&mut self, gfx: &mut Gfx, now: Instant, index: u64) -> Result<Option<(u32, u32)>, AppError> {
        if gfx.config.width == 0 || gfx.config.height == 0 {
            self.exercise_minimised(gfx);
            // The simulation waits while the window is minimised: this time is not owed to it.
            self.last_advance = Some(now);
            return Ok(None);
        }
        let t0 = Instant::now();
        let cli_capture = self.capture_cli_frame(index);
        let run_ui = self.ui_due(gfx, now, cli_capture);
        // Textures egui freed, dropped after this frame's submission (or now, if it is skipped).
        let free = if run_ui { self.run_egui(gfx, now) } else { Vec::new() };
        let ui = t0.elapsed();
        let Some(frame) = gfx.frame_target()? else {
            free_textures(gfx, &free);
            // No frame to present this time: the simulation moves on all the same, and a map drawn
            // ahead no longer shows it.
            self.state.advance(advance_dt(&mut self.last_advance));
            self.next_map = None;
            return Ok(None);
        };
        let size = (frame.texture().width(), frame.texture().height());
        let mut encoder = gfx.ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("vrcsim window"),
        });
        let draw_ahead = self.draw_map(gfx, &mut encoder, run_ui);
        let pending = self.compose(gfx, &mut encoder, frame.texture(), cli_capture)?;
        gfx.finish_commands(&mut encoder);
        let submission = gfx.ctx.queue.submit([encoder.finish()]);
        let submitted = t0.elapsed();
        gfx.window.pre_present_notify();
        // The simulation advances for the next frame, and its map is drawn and submitted ([`NextMap`]):
        // before this frame is presented in software, after it is presented through a surface. The
        // next frame's panels and map both show the world as advanced here.
        gfx.present_surface(frame);
        let sim = self.advance_and_draw_ahead(gfx, draw_ahead);
        let next_map = t0.elapsed();
        gfx.present_software(submission.clone())?;
        let presented = t0.elapsed();
        free_textures(gfx, &free);
        gfx.ctx.check()?;
        if let Some(pending) = pending {
            let img = pending.finish(&gfx.ctx, submission)?;
            if cli_capture {
                self.write_cli_screenshot(gfx, &img)?;
            }
            if self.state.screenshot_requested {
                self.write_requested_screenshot(&img, index);
            }
        }
        log::debug!(
            "frame {index}: sim {sim:?} ui {ui:?} (ran: {run_ui}) submit {submitted:?} next map {next_map:?} \
             present {presented:?} all {:?}",
            t0.elapsed()
        );
        Ok(Some(size))
    }

    /// Whether egui runs this frame: when the schedule says ([`super::schedule::UiSchedule`]), on the screenshot
    /// frame, and when the surface was resized without a `Resized` event (reconfigured after
    /// `Outdated`, say). Otherwise the last frame's meshes are painted again.
    fn ui_due(&self, gfx: &Gfx, now: Instant, cli_capture: bool) -> bool {
        let surface = [gfx.config.width, gfx.config.height];
        let resized = self.last_screen.is_some_and(|p| p.size_px != surface);
        cli_capture || resized || self.ui.due(now, self.state.world.time)
    }

    /// egui's pass: lays the panels out, tessellates them and applies the texture deltas. Returns
    /// the textures egui freed.
    fn run_egui(&mut self, gfx: &mut Gfx, now: Instant) -> Vec<egui::TextureId> {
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
        let (textures_changed, free) = apply_textures(gfx, out.textures_delta);
        gfx.meshes_changed(&self.jobs, &jobs, textures_changed);
        self.jobs = jobs;
        self.report.ui_frames += 1;
        free
    }

    /// Draws this frame's map, unless the one drawn ahead still shows it ([`NextMap`]). Returns
    /// whether to draw the next frame's map ahead: not while egui runs every frame for the user's
    /// panning, zooming or dragging, which would throw it away.
    fn draw_map(&mut self, gfx: &mut Gfx, encoder: &mut wgpu::CommandEncoder, run_ui: bool) -> bool {
        gfx.ensure_map(self.state.camera.size_px);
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
        let draw_ahead = drawn_ahead.is_ok() || !run_ui;
        if let Err(scene) = drawn_ahead {
            let (device, queue) = (&gfx.ctx.device, &gfx.ctx.queue);
            gfx.scene_renderer
                .draw(device, queue, encoder, &scene, &self.state.camera, &gfx.map.view);
        } else {
            self.report.maps_drawn_ahead += 1;
        }
        draw_ahead
    }

    /// Composes the window into `target` ([`Gfx::paint_frame`]), then queues the screenshot's copy if
    /// one is due this frame.
    fn compose(
        &mut self,
        gfx: &mut Gfx,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::Texture,
        cli_capture: bool,
    ) -> Result<Option<PendingCapture>, AppError> {
        let screen = Screen {
            size_px: [target.width(), target.height()],
            pixels_per_point: self.egui_ctx.pixels_per_point(),
        };
        // A handle of its own (a reference count), so the window frame does not hold `gfx`.
        let map = gfx.map.view.texture().clone();
        self.last_screen = Some(screen);
        let window = WindowFrame {
            jobs: &self.jobs,
            screen,
            map: &map,
            map_origin: self.state.map_origin_px,
            panel: panel_colour(&self.egui_ctx, gfx.config.format.is_srgb()),
            // The software presenter draws every frame into the one texture it keeps.
            target_kept: gfx.presenter.is_software(),
        };
        match gfx.paint_frame(encoder, target, &window) {
            PanelPaint::Reused => {}
            PanelPaint::InPart => self.report.panel_part_paints += 1,
            PanelPaint::Whole => self.report.panel_paints += 1,
        }
        if !(cli_capture || self.state.screenshot_requested) {
            return Ok(None);
        }
        if !capture::capturable(gfx.config.format) {
            return Err(AppError::Screenshot {
                path: self.opts.screenshot.clone().unwrap_or_default(),
                message: format!("cannot read back a {:?} surface", gfx.config.format),
            });
        }
        Ok(Some(queue_screenshot(gfx, encoder, target, &window)))
    }

    /// Advances the simulation by the real time since it last did and, if `draw_ahead`, draws and
    /// submits the next frame's map ([`NextMap`]). Returns the time the advance took.
    fn advance_and_draw_ahead(&mut self, gfx: &mut Gfx, draw_ahead: bool) -> Duration {
        let real_dt = advance_dt(&mut self.last_advance);
        let t = Instant::now();
        self.state.advance(real_dt);
        let sim = t.elapsed();
        if draw_ahead {
            // The camera is as this frame's map had it (advancing leaves it be): the map texture fits.
            let scene = self.state.scene();
            let (device, queue) = (&gfx.ctx.device, &gfx.ctx.queue);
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
        sim
    }

    /// `--screenshot`: writes the frame, then runs `--check-not-blank` and `--check-window` on it.
    fn write_cli_screenshot(&self, gfx: &Gfx, img: &image::RgbaImage) -> Result<(), AppError> {
        let path = self.opts.screenshot.clone().unwrap_or_default();
        capture::write_png(img, &path).map_err(|message| AppError::Screenshot {
            path: path.clone(),
            message,
        })?;
        eprintln!("screenshot: {} ({}x{})", path.display(), img.width(), img.height());
        if self.opts.check_not_blank {
            capture::check_not_blank(img).map_err(|message| AppError::Blank { path, message })?;
        }
        if self.opts.check_window {
            super::window_check::check_window_shows(&gfx.window, img).map_err(AppError::Window)?;
            eprintln!("window check: the X server shows the frame presented");
        }
        Ok(())
    }

    /// The panels' screenshot button: writes the frame beside the working directory and says so on
    /// the status line.
    fn write_requested_screenshot(&mut self, img: &image::RgbaImage, index: u64) {
        self.state.screenshot_requested = false;
        let secs = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        let path = PathBuf::from(format!("vrcsim-screenshot-{secs}-{index}.png"));
        match capture::write_png(img, &path) {
            Ok(()) => self.state.info(format!("screenshot {}", path.display())),
            Err(e) => self.state.fail(format!("screenshot {}: {e}", path.display())),
        }
        // The status line says so on the next frame.
        self.ui.touch();
    }
}

/// Applies egui's texture deltas to the painter: they are applied whether or not this frame is
/// presented, since egui sends each once. Returns whether any texture was set, and the textures to
/// free once the frame is submitted.
fn apply_textures(gfx: &mut Gfx, mut textures: egui::TexturesDelta) -> (bool, Vec<egui::TextureId>) {
    let changed = !textures.set.is_empty();
    for (id, deltas) in textures.set.drain() {
        for delta in deltas {
            gfx.update_texture(id, &delta);
        }
    }
    (changed, textures.free.drain().collect())
}

fn free_textures(gfx: &mut Gfx, free: &[egui::TextureId]) {
    for id in free {
        gfx.free_texture(*id);
    }
}

/// Queues a copy of the frame for a screenshot: of `target` itself where it can be copied from,
/// else of the same window painted again into a texture that can.
fn queue_screenshot(
    gfx: &mut Gfx,
    encoder: &mut wgpu::CommandEncoder,
    target: &wgpu::Texture,
    window: &WindowFrame,
) -> PendingCapture {
    let size = (target.width(), target.height());
    if gfx.surface_copy_src {
        return capture::queue_copy(&gfx.ctx.device, encoder, target, size);
    }
    let copy = gfx.ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("vrcsim screenshot"),
        size: target.size(),
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: gfx.config.format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    gfx.paint_window(encoder, &copy, window);
    capture::queue_copy(&gfx.ctx.device, encoder, &copy, size)
}

/// Real time since the simulation last advanced (0 the first time), s; `last` becomes now.
fn advance_dt(last: &mut Option<Instant>) -> f64 {
    let now = Instant::now();
    let dt = last.map_or(0.0, |t| (now - t).as_secs_f64());
    *last = Some(now);
    dt
}

/// The panel fill of egui's current theme, as a clear colour for the surface.
fn panel_colour(ctx: &egui::Context, srgb_target: bool) -> wgpu::Color {
    let fill = match ctx.theme() {
        egui::Theme::Dark => egui::Visuals::dark().panel_fill,
        egui::Theme::Light => egui::Visuals::light().panel_fill,
    };
    crate::render::clear_color(fill.to_array(), srgb_target)
}

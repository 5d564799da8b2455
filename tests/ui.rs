//! The sandbox's panels driven headless with egui_kittest: sliders reach the running World, buttons
//! do what they say, "Save as TOML" reproduces the run, and the panels match a reference image.
//!
//! The harness renders through wgpu on the headless adapter (llvmpipe here). These tests never skip:
//! without an adapter the harness panics with wgpu's message.

#![cfg(feature = "app")]

use egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use vrcsim::app::plots::PlotKind;
use vrcsim::app::state::DragTarget;
use vrcsim::app::{AppState, input, panels};
use vrcsim::sim::{Scenario, World};

fn state() -> AppState {
    let mut s = AppState::load("paper-fig11").expect("a built-in loads");
    // Tests step explicitly; nothing advances on its own.
    s.playing = false;
    s
}

/// The left panel plus the keyboard shortcuts, tall enough that every widget is on screen.
fn controls_harness(s: AppState) -> Harness<'static, AppState> {
    Harness::builder().with_size((340.0, 2000.0)).build_ui_state(
        |ui, s: &mut AppState| {
            panels::shortcuts(ui, s);
            panels::controls(ui, s);
        },
        s,
    )
}

fn positions(w: &World) -> Vec<[f64; 3]> {
    w.robots.iter().map(|r| [r.pose.x, r.pose.y, r.pose.theta]).collect()
}

#[test]
fn dragging_the_d0_slider_retunes_the_running_world() {
    let mut h = controls_harness(state());
    for _ in 0..10 {
        h.state_mut().step_once();
    }
    let before = h.state().world.scenario.potential.d0;
    let rect = h.get_by_role_and_label(Role::Slider, "d0").rect();
    h.drag_at(rect.left_center());
    h.run_steps(2);
    h.hover_at(rect.center());
    h.run_steps(2);
    h.drop_at(rect.center());
    h.run();
    let s = h.state();
    let d0 = s.world.scenario.potential.d0;
    assert!(
        d0 > before + 0.5,
        "d0 {before} -> {d0}: the slider drag should have raised it"
    );
    assert!(d0 <= 10.0, "d0 stays in its valid range (0, 10], got {d0}");
    assert_eq!(s.scenario.potential.d0, d0, "the tuned scenario and the World agree");
    assert_eq!(s.world.steps, 10, "a gain change does not reset the run");
}

#[test]
fn setting_k1_and_a_reach_the_world_without_reset() {
    let mut h = controls_harness(state());
    h.state_mut().step_once();
    h.get_by_role_and_label(Role::Slider, "K1").set_value_accesskit(7.5);
    h.run();
    h.get_by_role_and_label(Role::Slider, "a (nominal size)")
        .set_value_accesskit(0.8);
    h.run();
    let s = h.state();
    assert_eq!(s.world.scenario.control.k1, 7.5);
    assert_eq!(s.world.scenario.formation.a, 0.8);
    assert_eq!(s.world.steps, 1);
}

#[test]
fn the_method_selector_switches_the_running_world_and_shows_its_gains() {
    let mut h = controls_harness(state());
    h.state_mut().step_once();
    h.run();
    assert!(h.query_by_role_and_label(Role::Slider, "α1 (separation)").is_none());
    h.get_by_role_and_label(Role::ComboBox, "formation method").click();
    h.run();
    h.get_by_label("l-psi").click();
    h.run();
    assert_eq!(h.state().world.scenario.formation.method, "l-psi");
    assert_eq!(h.state().world.steps, 1, "a method change does not reset the run");
    h.get_by_role_and_label(Role::Slider, "α1 (separation)")
        .set_value_accesskit(2.5);
    h.run();
    assert_eq!(h.state().world.scenario.formation.l_psi.alpha1, 2.5);
    h.state_mut().step_once();
    assert_eq!(h.state().world.steps, 2);
}

#[test]
fn out_of_range_values_are_clamped_to_the_valid_range() {
    let mut h = controls_harness(state());
    h.get_by_role_and_label(Role::Slider, "K1").set_value_accesskit(1e6);
    h.run();
    assert_eq!(
        h.state().world.scenario.control.k1,
        100.0,
        "K1's valid range is [0, 100]"
    );
}

#[test]
fn pause_step_and_reset_buttons_do_what_they_say() {
    let mut s = state();
    s.playing = true;
    let mut h = controls_harness(s);
    h.get_by_label("Pause").click();
    h.run();
    assert!(!h.state().playing);
    h.get_by_label("Step").click();
    h.run();
    assert_eq!(h.state().world.steps, 1);
    h.get_by_label("Step").click();
    h.run();
    assert_eq!(h.state().world.steps, 2);
    h.get_by_label("Restart").click();
    h.run();
    assert_eq!(h.state().world.steps, 0);
    assert_eq!(h.state().world.time, 0.0);
    h.get_by_label("Play").click();
    h.run();
    assert!(h.state().playing);
}

#[test]
fn space_toggles_play_and_r_resets() {
    let mut h = controls_harness(state());
    h.key_press(egui::Key::Space);
    h.run();
    assert!(h.state().playing);
    h.state_mut().step_once();
    h.key_press(egui::Key::R);
    h.run();
    assert_eq!(h.state().world.steps, 0);
}

#[test]
fn followers_slider_rebuilds_the_world() {
    let mut h = controls_harness(state());
    h.get_by_role_and_label(Role::Slider, "followers (resets)")
        .set_value_accesskit(4.0);
    h.run();
    let s = h.state();
    assert_eq!(s.followers(), 4);
    assert_eq!(s.world.robots.len(), 5);
}

#[test]
fn save_as_toml_round_trip_reproduces_the_run_exactly() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("tuned.toml");
    let mut s = state();
    s.save_path = path.to_string_lossy().into_owned();
    let mut h = controls_harness(s);
    h.get_by_role_and_label(Role::Slider, "K1").set_value_accesskit(3.25);
    h.run();
    h.get_by_role_and_label(Role::Slider, "d0").set_value_accesskit(0.45);
    h.run();
    h.get_by_role_and_label(Role::Slider, "wheel noise σ")
        .set_value_accesskit(0.01);
    h.run();
    h.state_mut().set_seed(42);
    h.get_by_label("Save as TOML").click();
    h.run();
    let s = h.state_mut();
    assert!(s.status.as_ref().is_some_and(|m| !m.error), "{:?}", s.status);
    assert!(path.is_file());
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(leftovers.len(), 1, "the temporary file was renamed away: {leftovers:?}");

    let loaded = Scenario::load(path.to_str().unwrap()).expect("the saved file loads");
    assert_eq!(loaded.control.k1, 3.25);
    assert_eq!(loaded.potential.d0, 0.45);
    assert_eq!(loaded.seed, 42);
    let mut replay = World::new(loaded).unwrap();
    s.reset();
    for _ in 0..400 {
        s.world.step();
        replay.step();
    }
    assert_eq!(positions(&s.world), positions(&replay), "same poses after 400 steps");
    assert_eq!(s.world.time, replay.time);
}

#[test]
fn dragging_an_obstacle_moves_it_in_the_scenario() {
    let mut s = state();
    let ppm = f64::from(s.camera.pixels_per_metre);
    let before = s.scenario.obstacles[0].clone();
    s.drag = Some(DragTarget::Obstacle(0));
    // 20 px right and 10 px up on screen (y down).
    input::drag(&mut s, egui::vec2(20.0, -10.0), None);
    let (
        vrcsim::sim::scenario::Obstacle::Polygon { points: a, .. },
        vrcsim::sim::scenario::Obstacle::Polygon { points: b, .. },
    ) = (&before, &s.scenario.obstacles[0])
    else {
        panic!("paper-fig11's first obstacle is a polygon");
    };
    assert!((b[0][0] - a[0][0] - 20.0 / ppm).abs() < 1e-9);
    assert!((b[0][1] - a[0][1] - 10.0 / ppm).abs() < 1e-9);
    assert_eq!(
        s.world.scenario.obstacles[0], s.scenario.obstacles[0],
        "the running World has it"
    );
}

#[test]
fn dragging_edits_the_running_world_without_restarting_it() {
    let mut s = state();
    for _ in 0..300 {
        s.world.step();
    }
    let (time, poses) = (s.world.time, positions(&s.world));
    let ppm = f64::from(s.camera.pixels_per_metre);
    s.drag = Some(DragTarget::Obstacle(2));
    for _ in 0..5 {
        input::drag(&mut s, egui::vec2(4.0, 0.0), None);
    }
    assert_eq!(s.world.time, time, "a drag must not restart the run");
    assert_eq!(positions(&s.world), poses);
    let vrcsim::sim::scenario::Obstacle::Polygon { points, .. } = &s.world.scenario.obstacles[2] else {
        panic!("paper-fig11's third obstacle is a polygon");
    };
    let start = Scenario::load("paper-fig11").expect("built-in");
    let vrcsim::sim::scenario::Obstacle::Polygon { points: orig, .. } = &start.obstacles[2] else {
        panic!("a polygon");
    };
    assert!((points[0][0] - orig[0][0] - 20.0 / ppm).abs() < 1e-9, "five 4-px moves");
    // The goal follows the pointer, and the run drives on to it.
    s.drag = Some(DragTarget::Goal(0));
    let goal_px = s.camera.world_to_pixel(vrcsim::scene::Vec2::new(16.0, 2.0));
    input::drag(&mut s, egui::vec2(1.0, 0.0), Some(goal_px));
    let g = s.world.scenario.teams[0].path.last().copied().expect("a path");
    assert!((g[0] - 16.0).abs() < 1e-3 && (g[1] - 2.0).abs() < 1e-3, "goal {g:?}");
    assert_eq!(s.world.time, time);
    for _ in 0..100 {
        s.world.step();
    }
    assert!(s.world.time > time);
    // An obstacle dragged onto a robot is refused and the World keeps the old one.
    let before = s.world.scenario.obstacles[0].clone();
    let leader = s.world.robots[0].pose.pos();
    let vrcsim::sim::scenario::Obstacle::Polygon { points, .. } = &before else {
        panic!("a polygon");
    };
    let centre = points
        .iter()
        .fold(glam::DVec2::ZERO, |c, p| c + glam::DVec2::new(p[0], p[1]))
        / points.len() as f64;
    s.drag = Some(DragTarget::Obstacle(0));
    let d = (leader - centre) * ppm;
    input::drag(&mut s, egui::vec2(d.x as f32, -d.y as f32), None);
    assert_eq!(s.world.scenario.obstacles[0], before, "refused");
    assert_eq!(s.scenario.obstacles[0], before);
}

#[test]
fn a_click_places_a_planning_teams_goal_and_its_plan_follows() {
    let mut s = AppState::load("planner-maze").expect("a built-in loads");
    s.playing = false;
    let before = s.world.teams[0].plan.clone().expect("a goal team has a plan");
    let goal = vrcsim::sim::DVec2::new(8.0, 2.0);
    s.click(goal);
    assert_eq!(s.scenario.teams[0].goal, Some([8.0, 2.0]));
    assert_eq!(s.world.teams[0].path.end(), goal);
    assert_ne!(s.world.teams[0].plan.clone().expect("replanned"), before);
    // The plan's corners are drawn on the map.
    let scene = vrcsim::scene::build(&s.world, &s.view);
    let corner = s.world.teams[0].plan.as_ref().unwrap().waypoints[0];
    assert!(
        scene
            .markers
            .iter()
            .any(|m| (m.pos.x - corner.x as f32).abs() < 1e-4 && (m.pos.y - corner.y as f32).abs() < 1e-4)
    );
    // A click inside a wall is refused on the status line and moves nothing.
    s.click(vrcsim::sim::DVec2::new(5.0, 2.0));
    assert_eq!(s.scenario.teams[0].goal, Some([8.0, 2.0]));
    assert!(s.status.is_some());
    // Where every team follows a written path, a click moves no path's end.
    let mut p = state();
    let path = p.scenario.teams[0].path.clone();
    p.click(vrcsim::sim::DVec2::new(0.0, 0.0));
    assert_eq!(p.scenario.teams[0].path, path);
}

#[test]
fn whole_window_lays_out_and_sizes_the_map_camera() {
    let mut kind = PlotKind::Errors;
    let mut h = Harness::builder().with_size((1280.0, 720.0)).build_ui_state(
        move |ui, s: &mut AppState| panels::frame(ui, s, &mut kind, input::MapSource::Placeholder),
        state(),
    );
    h.run();
    let (w, hgt) = h.state().camera.size_px;
    assert!(w > 400 && w < 1280 && hgt > 300 && hgt < 720, "map {w}x{hgt}");
    h.get_by_label("Leader distances").click();
    h.run();
}

#[test]
fn panels_match_the_reference_image() {
    let mut h = Harness::builder()
        .with_size((340.0, 512.0))
        .wgpu()
        .build_ui_state(|ui, s: &mut AppState| panels::controls(ui, s), state());
    h.run();
    h.snapshot("ui_panels");
}

/// The map alone, 800 x 600 points at 1 pixel per point.
fn map_harness(s: AppState) -> Harness<'static, AppState> {
    Harness::builder().with_size((800.0, 600.0)).build_ui_state(
        |ui, s: &mut AppState| input::map_view(ui, s, input::MapSource::Placeholder),
        s,
    )
}

/// Screen point `p` in the map's pixels: the harness's panel puts a margin around the map, which the
/// camera's size tells (800 x 600 less the map's size, split evenly).
fn px(h: &Harness<'_, AppState>, p: egui::Pos2) -> vrcsim::scene::Vec2 {
    let (w, hgt) = h.state().camera.size_px;
    let margin = egui::vec2((800.0 - w as f32) / 2.0, (600.0 - hgt as f32) / 2.0);
    vrcsim::scene::Vec2::new(p.x - margin.x, p.y - margin.y)
}

#[test]
fn right_drag_pans_the_map_with_the_pointer() {
    let mut h = map_harness(state());
    h.run();
    let (a, b) = (egui::pos2(300.0, 200.0), egui::pos2(420.0, 260.0));
    let grabbed = h.state().pixel_to_world(px(&h, a));
    h.hover_at(a);
    h.run();
    for (pos, pressed) in [(a, true), (b, false)] {
        if !pressed {
            h.hover_at(egui::pos2(360.0, 230.0));
            h.run();
            h.hover_at(b);
            h.run();
        }
        h.event(egui::Event::PointerButton {
            pos,
            button: egui::PointerButton::Secondary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        });
        h.run();
    }
    let under = h.state().pixel_to_world(px(&h, b));
    assert!(
        under.distance(grabbed) < 1e-3,
        "the point grabbed at {a:?} ({grabbed}) should now be under {b:?}, found {under}"
    );
    assert_eq!(h.state().world.time, 0.0, "panning does not touch the run");
}

#[test]
fn wheel_zooms_about_the_cursor() {
    let mut h = map_harness(state());
    h.run();
    let at = egui::pos2(250.0, 350.0);
    h.hover_at(at);
    h.run();
    let (ppm, fixed) = (h.state().camera.pixels_per_metre, h.state().pixel_to_world(px(&h, at)));
    h.event(egui::Event::MouseWheel {
        unit: egui::MouseWheelUnit::Point,
        delta: egui::vec2(0.0, 40.0),
        phase: egui::TouchPhase::Move,
        source: egui::MouseWheelSource::Unknown,
        modifiers: egui::Modifiers::NONE,
    });
    // egui smooths the scroll over a few frames.
    for _ in 0..30 {
        h.run();
    }
    let zoomed = h.state().camera.pixels_per_metre;
    assert!(zoomed > ppm * 1.05, "wheel up zooms in: {ppm} -> {zoomed} px/m");
    let still = h.state().pixel_to_world(px(&h, at));
    assert!(
        still.distance(fixed) < 1e-3,
        "{fixed} moved to {still} under the cursor"
    );
}

#[derive(Debug)]
struct Dropped(std::path::PathBuf);

impl egui::DroppedFile for Dropped {
    fn path(&self) -> &std::path::Path {
        &self.0
    }

    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

#[test]
fn a_toml_file_dropped_on_the_window_opens_as_the_scenario() {
    let dir = tempfile::tempdir().expect("a temp dir");
    let path = dir.path().join("dropped.toml");
    let mut s = Scenario::load("u-turn").expect("built-in");
    s.name = "dropped-u-turn".to_owned();
    s.seed = 99;
    std::fs::write(&path, s.to_toml()).expect("written");
    let mut h = Harness::builder().with_size((340.0, 800.0)).build_ui_state(
        |ui, s: &mut AppState| {
            panels::dropped_files(ui, s);
            panels::controls(ui, s);
        },
        state(),
    );
    h.run();
    h.input_mut().dropped_files.push(std::sync::Arc::new(Dropped(path)));
    h.run();
    assert_eq!(h.state().world.scenario.name, "dropped-u-turn");
    assert_eq!(h.state().world.scenario.seed, 99);
    assert_eq!(h.state().scenario, h.state().world.scenario);
}

/// A whole sandbox frame of `paper-fig11` 3 s in, laid out at `w` x `h` pixels twice (so widgets that
/// size themselves from the last frame settle), with `extra` drawn after the panels: its meshes, its
/// pixels per point and the state (which knows where the map went). Every texture delta goes to
/// `texture`.
fn sandbox_frame(
    (w, h): (u32, u32),
    map: input::MapSource,
    extra: impl Fn(&mut egui::Ui, &AppState),
    mut texture: impl FnMut(egui::TextureId, &egui::epaint::ImageDelta),
) -> (Vec<egui::ClippedPrimitive>, f32, AppState) {
    let egui_ctx = egui::Context::default();
    let mut s = state();
    s.playing = true;
    s.advance(3.0);
    let mut kind = PlotKind::Errors;
    let input = egui::RawInput {
        screen_rect: Some(egui::Rect::from_min_size(
            egui::Pos2::ZERO,
            egui::vec2(w as f32, h as f32),
        )),
        ..Default::default()
    };
    let mut jobs = Vec::new();
    for _ in 0..2 {
        let mut out = egui_ctx.run_ui(input.clone(), |ui| {
            panels::frame(ui, &mut s, &mut kind, map);
            extra(ui, &s);
        });
        for (id, deltas) in &out.textures_delta.set {
            for delta in deltas {
                texture(*id, delta);
            }
        }
        out.textures_delta.clear();
        jobs = egui_ctx.tessellate(out.shapes, out.pixels_per_point);
    }
    (jobs, egui_ctx.pixels_per_point(), s)
}

/// The headless GPU (these tests never skip without one), an offscreen target on it and the window's
/// egui painter for [`vrcsim::offscreen::FORMAT`].
fn headless_painter() -> (
    wgpu::Device,
    wgpu::Queue,
    vrcsim::offscreen::Offscreen,
    vrcsim::render::egui_paint::EguiPainter,
) {
    let ctx = vrcsim::render::GpuContext::new_headless()
        .unwrap_or_else(|e| panic!("this test needs a GPU adapter and must not skip: {e}"));
    let (device, queue) = (ctx.device.clone(), ctx.queue.clone());
    let painter = vrcsim::render::egui_paint::EguiPainter::new(&device, vrcsim::offscreen::FORMAT);
    (device, queue, vrcsim::offscreen::Offscreen::with_context(ctx), painter)
}

/// The window's own egui painter paints a whole sandbox frame (panels, plots, text) as egui-wgpu does
/// with dithering off: the same pixels, within one step of rounding.
#[test]
fn the_window_painter_matches_egui_wgpu_on_a_whole_frame() {
    use vrcsim::offscreen::FORMAT;
    use vrcsim::render::egui_paint::Screen;
    let (device, queue, mut off, mut ours) = headless_painter();
    let mut theirs = egui_wgpu::Renderer::new(
        &device,
        FORMAT,
        egui_wgpu::RendererOptions {
            dithering: false,
            ..Default::default()
        },
    );
    let (w, h) = (1280u32, 720u32);
    let (jobs, ppp, _) = sandbox_frame(
        (w, h),
        input::MapSource::Placeholder,
        |_, _| {},
        |id, delta| {
            ours.update_texture(&device, &queue, id, delta);
            theirs.update_texture(&device, &queue, id, delta);
        },
    );
    let screen = Screen {
        size_px: [w, h],
        pixels_per_point: ppp,
    };
    let descriptor = egui_wgpu::ScreenDescriptor {
        size_in_pixels: [w, h],
        pixels_per_point: ppp,
    };
    let clear = wgpu::Color {
        r: 0.1,
        g: 0.1,
        b: 0.1,
        a: 1.0,
    };
    let a = off
        .render_with((w, h), |encoder, view| {
            ours.prepare(&device, &queue, &jobs, screen);
            let mut pass = vrcsim::render::begin_clear_pass(encoder, view, clear, "ours");
            ours.paint(&mut pass, &jobs, screen);
        })
        .expect("ours");
    let b = off
        .render_with((w, h), |encoder, view| {
            let _no_callbacks = theirs.update_buffers(&device, &queue, encoder, &jobs, &descriptor);
            let mut pass = vrcsim::render::begin_clear_pass(encoder, view, clear, "egui-wgpu");
            theirs.render(&mut pass, &jobs, &descriptor);
        })
        .expect("egui-wgpu");
    let differ = a
        .pixels()
        .zip(b.pixels())
        .filter(|(p, q)| p.0.iter().zip(q.0).any(|(x, y)| x.abs_diff(y) > 1))
        .count();
    let distinct: std::collections::HashSet<[u8; 4]> = a.pixels().map(|p| p.0).collect();
    assert!(distinct.len() > 50, "a real frame: {} colours", distinct.len());
    assert_eq!(differ, 0, "{differ} of {} pixels differ by more than 1", w * h);
}

/// The window painted from its kept panels ([`vrcsim::app::software::panels::PanelCache`]: the panels' pixels
/// copied in, the map copied into its rectangle, the meshes reaching into the map painted over it)
/// is pixel for pixel the single pass (clear, blit the map, paint egui), whether the panels are painted
/// afresh, reused under a new map, painted again for new meshes, or painted again only where the meshes
/// changed, with a half-transparent window straddling the map's edge. Each target is first cleared to
/// magenta, so a part left unpainted shows. All of it twice: into a new target each frame (a surface's
/// texture), and into one target kept from frame to frame (the software presenter's), into which only
/// the panels painted again are copied.
#[test]
fn the_window_from_kept_panels_matches_the_single_pass() {
    use vrcsim::app::WindowFrame;
    use vrcsim::app::software::panels::{Changes, PanelCache, PanelPaint, changes};
    use vrcsim::offscreen::{FORMAT, Offscreen};
    use vrcsim::render::blit::Blit;
    use vrcsim::render::egui_paint::{EguiPainter, Screen};
    let (device, queue, mut off, mut painter) = headless_painter();
    let blit = Blit::new(&device, FORMAT);
    let (w, h) = (1280u32, 720u32);
    // A sandbox frame with a window over the left edge of the map, `y` points down: part of it lies
    // in the panels, part over the map.
    let mut frame_at = |y: f32| {
        sandbox_frame(
            (w, h),
            input::MapSource::Composited,
            |ui, s| {
                let left = s.map_origin_px.0 as f32;
                egui::Window::new("straddling")
                    .fixed_pos(egui::pos2(left - 60.0, y))
                    .show(ui.ctx(), |ui| ui.label("half over the map, half over the controls"));
            },
            |id, delta| painter.update_texture(&device, &queue, id, delta),
        )
    };
    let (jobs, ppp, s) = frame_at(300.0);
    let (moved, _, _) = frame_at(420.0);
    let screen = Screen {
        size_px: [w, h],
        pixels_per_point: ppp,
    };
    let (origin, map_size) = (s.map_origin_px, s.camera.size_px);
    assert!(
        origin.0 > 100 && origin.1 < 300 && map_size.0 > 300 && map_size.1 > 200,
        "{origin:?} {map_size:?}"
    );

    // Two maps: a gradient and its reverse, each with every texel distinct in its row.
    let texel = |x: u32, y: u32| image::Rgba([(x % 256) as u8, (y % 256) as u8, ((x / 256) * 60) as u8, 255]);
    let map = |flip: bool| {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("map"),
            size: wgpu::Extent3d {
                width: map_size.0,
                height: map_size.1,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: FORMAT,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        let mut texels = Vec::with_capacity((map_size.0 * map_size.1 * 4) as usize);
        for y in 0..map_size.1 {
            for x in 0..map_size.0 {
                let x = if flip { map_size.0 - 1 - x } else { x };
                texels.extend_from_slice(&texel(x, y).0);
            }
        }
        queue.write_texture(
            texture.as_image_copy(),
            &texels,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(map_size.0 * 4),
                rows_per_image: None,
            },
            texture.size(),
        );
        texture
    };
    let maps = [map(false), map(true)];
    let panel = wgpu::Color {
        r: 0.1,
        g: 0.12,
        b: 0.14,
        a: 1.0,
    };
    let magenta = |encoder: &mut wgpu::CommandEncoder, view: &wgpu::TextureView| {
        drop(vrcsim::render::begin_clear_pass(
            encoder,
            view,
            wgpu::Color {
                r: 1.0,
                g: 0.0,
                b: 1.0,
                a: 1.0,
            },
            "magenta",
        ));
    };
    let single_pass =
        |off: &mut Offscreen, painter: &EguiPainter, jobs: &[egui::ClippedPrimitive], map: &wgpu::Texture| {
            let source = blit.source(&device, &map.create_view(&wgpu::TextureViewDescriptor::default()));
            off.render_with((w, h), |encoder, view| {
                magenta(encoder, view);
                let mut pass = vrcsim::render::begin_clear_pass(encoder, view, panel, "single pass");
                blit.draw(&queue, &mut pass, &source, origin, (w, h));
                painter.paint(&mut pass, jobs, screen);
            })
            .expect("single pass")
        };
    // Painted into the offscreen target, cleared to magenta first; or, with `kept_target`, into that
    // texture, which keeps what each paint left in it (as the software presenter's does), then copied
    // to the offscreen target to be read.
    let kept_in = |kept_target: Option<&wgpu::Texture>,
                   off: &mut Offscreen,
                   cache: &mut PanelCache,
                   painter: &EguiPainter,
                   jobs: &[egui::ClippedPrimitive],
                   map: &wgpu::Texture| {
        let frame = WindowFrame {
            jobs,
            screen,
            map,
            map_origin: origin,
            panel,
            target_kept: kept_target.is_some(),
        };
        let mut painted = PanelPaint::Reused;
        let image = off
            .render_with((w, h), |encoder, view| {
                magenta(encoder, view);
                let target = kept_target.unwrap_or(view.texture());
                assert!(PanelCache::supports(target, map));
                painted = cache.paint(&device, encoder, painter, target, &frame);
                if let Some(t) = kept_target {
                    encoder.copy_texture_to_texture(t.as_image_copy(), view.texture().as_image_copy(), t.size());
                }
            })
            .expect("kept panels");
        (image, painted)
    };
    // The window's own texture, magenta until painted.
    let window_texture = vrcsim::render::kept_texture(
        &device,
        "window",
        FORMAT,
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    );
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
    magenta(
        &mut encoder,
        &window_texture.create_view(&wgpu::TextureViewDescriptor::default()),
    );
    queue.submit([encoder.finish()]);
    let differing =
        |a: &image::RgbaImage, b: &image::RgbaImage| a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count();

    painter.prepare(&device, &queue, &jobs, screen);
    let reference = [
        single_pass(&mut off, &painter, &jobs, &maps[0]),
        single_pass(&mut off, &painter, &jobs, &maps[1]),
    ];
    assert!(
        differing(&reference[0], &reference[1]) > (map_size.0 * map_size.1 / 2) as usize,
        "the two maps show"
    );
    // The map shows 1:1 in its rectangle, and the straddling window is painted over its edge.
    let (mx, my) = (map_size.0 / 2, map_size.1 - 10);
    assert_eq!(*reference[0].get_pixel(origin.0 + mx, origin.1 + my), texel(mx, my));
    let (ex, ey) = (4, 312 - origin.1);
    assert_ne!(
        *reference[0].get_pixel(origin.0 + ex, origin.1 + ey),
        texel(ex, ey),
        "window over the map"
    );

    for kept_target in [None, Some(&window_texture)] {
        let kept = |off: &mut Offscreen,
                    cache: &mut PanelCache,
                    painter: &EguiPainter,
                    jobs: &[egui::ClippedPrimitive],
                    map: &wgpu::Texture| kept_in(kept_target, off, cache, painter, jobs, map);
        painter.prepare(&device, &queue, &jobs, screen);
        let mut cache = PanelCache::default();
        let (fresh, painted) = kept(&mut off, &mut cache, &painter, &jobs, &maps[0]);
        assert_eq!(painted, PanelPaint::Whole);
        assert_eq!(differing(&fresh, &reference[0]), 0, "panels painted afresh");
        let (reused, painted) = kept(&mut off, &mut cache, &painter, &jobs, &maps[1]);
        assert_eq!(painted, PanelPaint::Reused);
        assert_eq!(differing(&reused, &reference[1]), 0, "panels reused under another map");

        // New meshes (the window moved): kept panels would be stale until invalidated.
        painter.prepare(&device, &queue, &moved, screen);
        let moved_reference = single_pass(&mut off, &painter, &moved, &maps[0]);
        let (stale, painted) = kept(&mut off, &mut cache, &painter, &moved, &maps[0]);
        assert_eq!(painted, PanelPaint::Reused);
        assert!(
            differing(&stale, &moved_reference) > 1000,
            "the window moved in the panels"
        );
        cache.invalidate();
        let (repainted, painted) = kept(&mut off, &mut cache, &painter, &moved, &maps[0]);
        assert_eq!(painted, PanelPaint::Whole);
        assert_eq!(differing(&repainted, &moved_reference), 0, "panels painted again");

        // Told where the meshes changed, the panels are painted again there only, to the same pixels:
        // the window moved back (its clip rectangle changed), then one glyph's colour (within a mesh).
        let mut recoloured = jobs.clone();
        let egui::epaint::Primitive::Mesh(mesh) = &mut recoloured[0].primitive else {
            panic!("a mesh first");
        };
        let first = mesh.indices[..3].to_vec();
        for i in first {
            mesh.vertices[i as usize].color = egui::Color32::from_rgb(255, 128, 0);
        }
        // And a half-transparent square with nothing under it but the panels' colour, moved: the
        // colour must be put back under it (the panels themselves cover everything outside the map).
        let square = |x: f32| {
            let mut mesh = egui::Mesh::default();
            let r = egui::Rect::from_min_size(egui::pos2(x, 400.0), egui::vec2(60.0, 60.0));
            mesh.add_colored_rect(r, egui::Color32::from_rgba_premultiplied(90, 40, 0, 128));
            vec![egui::ClippedPrimitive {
                clip_rect: egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(w as f32, h as f32)),
                primitive: egui::epaint::Primitive::Mesh(mesh),
            }]
        };
        let (square_here, square_there) = (square(10.0), square(40.0));
        painter.prepare(&device, &queue, &square_here, screen);
        cache.invalidate();
        kept(&mut off, &mut cache, &painter, &square_here, &maps[1]);
        for (what, old, new) in [
            ("a square moved", &square_here, &square_there),
            ("back to the sandbox (not comparable)", &square_there, &jobs),
            ("the window moved", &jobs, &moved),
            ("the window moved back", &moved, &jobs),
            ("a triangle recoloured", &jobs, &recoloured),
        ] {
            let change = changes(old, new);
            let expected = match &change {
                Changes::All => PanelPaint::Whole,
                Changes::Within(rects) => {
                    let area: f32 = rects.iter().map(|r| r.area()).sum();
                    assert!(area > 0.0 && area < (w * h / 2) as f32, "{what}: {rects:?}");
                    PanelPaint::InPart
                }
            };
            painter.prepare(&device, &queue, new, screen);
            let reference = single_pass(&mut off, &painter, new, &maps[1]);
            let (stale, _) = kept(&mut off, &mut cache, &painter, new, &maps[1]);
            assert!(differing(&stale, &reference) > 0, "{what}: the change shows");
            cache.changed(change);
            let (partly, painted) = kept(&mut off, &mut cache, &painter, new, &maps[1]);
            assert_eq!(painted, expected, "{what}");
            assert_eq!(differing(&partly, &reference), 0, "{what}: panels painted again");
            let (reused, painted) = kept(&mut off, &mut cache, &painter, new, &maps[0]);
            assert_eq!(painted, PanelPaint::Reused, "{what}");
            assert_eq!(
                differing(&reused, &single_pass(&mut off, &painter, new, &maps[0])),
                0,
                "{what}: then kept"
            );
        }
    }
}

/// The timeline bar plus the keyboard shortcuts.
fn timeline_harness(s: AppState) -> Harness<'static, AppState> {
    Harness::builder().with_size((1000.0, 60.0)).build_ui_state(
        |ui, s: &mut AppState| {
            panels::shortcuts(ui, s);
            panels::timeline(ui, s);
        },
        s,
    )
}

/// The World of a fresh run of `paper-fig11` after `steps` steps.
fn fresh_at(steps: u64) -> World {
    let mut w = World::new(Scenario::load("paper-fig11").unwrap()).unwrap();
    while w.steps < steps {
        w.step();
    }
    w
}

fn pose_bits(w: &World) -> Vec<[u64; 3]> {
    w.robots
        .iter()
        .map(|r| [r.pose.x.to_bits(), r.pose.y.to_bits(), r.pose.theta.to_bits()])
        .collect()
}

#[test]
fn scrubbing_the_timeline_shows_the_state_a_fresh_run_has_at_that_time() {
    let mut h = timeline_harness(state());
    for _ in 0..300 {
        h.state_mut().step_once();
    }
    h.run();
    h.get_by_role_and_label(Role::Slider, "t").set_value_accesskit(1.23);
    h.run();
    assert_eq!(h.state().world.steps, 123);
    assert_eq!(pose_bits(&h.state().world), pose_bits(&fresh_at(123)));
    assert!(!h.state().playing, "scrubbing pauses");
    h.key_press(egui::Key::Home);
    h.run();
    assert_eq!(h.state().world.steps, 0);
    h.key_press(egui::Key::End);
    h.run();
    assert_eq!(h.state().world.steps, 300);
    for _ in 0..3 {
        h.key_press(egui::Key::ArrowLeft);
        h.run();
    }
    assert_eq!(h.state().world.steps, 297);
    assert_eq!(pose_bits(&h.state().world), pose_bits(&fresh_at(297)));
    h.key_press(egui::Key::ArrowRight);
    h.run();
    assert_eq!(pose_bits(&h.state().world), pose_bits(&fresh_at(298)));
    // The plots end at the instant shown; the samples after it stay for scrubbing forward.
    h.state_mut().scrub_to(150);
    let s = h.state();
    assert!(s.history.shown().all(|x| x.time <= s.world.time + 1e-12));
    assert!(s.history.samples.back().unwrap().time > s.world.time);
}

#[test]
fn an_edit_at_an_earlier_instant_plays_on_from_there_and_drops_the_old_future() {
    let mut h = controls_harness(state());
    for _ in 0..200 {
        h.state_mut().step_once();
    }
    h.state_mut().scrub_to(80);
    h.get_by_role_and_label(Role::Slider, "K1").set_value_accesskit(7.5);
    h.run();
    let s = h.state();
    assert_eq!(s.world.steps, 80);
    assert_eq!(s.timeline.end_step(), 80, "what followed the old gain is gone");
    for _ in 0..40 {
        h.state_mut().step_once();
    }
    // Back to before the edit and forward again: the edit is replayed where it was made.
    h.state_mut().scrub_to(10);
    assert_ne!(h.state().world.scenario.control.k1, 7.5);
    h.state_mut().scrub_to(120);
    let mut fresh = fresh_at(80);
    let mut tuned = fresh.scenario.clone();
    tuned.control.k1 = 7.5;
    fresh.retune(&tuned).unwrap();
    while fresh.steps < 120 {
        fresh.step();
    }
    assert_eq!(pose_bits(&h.state().world), pose_bits(&fresh));
    assert_eq!(
        h.state().scenario.control.k1,
        7.5,
        "the panels show the gain the run had then"
    );
}

#[test]
fn a_pinned_reference_draws_ghosts_and_its_metrics_column_differs_after_a_gain_change() {
    use vrcsim::app::reference::{GHOST_ALPHA, Metrics};
    let mut kind = PlotKind::Errors;
    let mut h = Harness::builder().with_size((1280.0, 720.0)).build_ui_state(
        move |ui, s: &mut AppState| panels::frame(ui, s, &mut kind, input::MapSource::Placeholder),
        state(),
    );
    for _ in 0..300 {
        h.state_mut().step_once();
    }
    h.run();
    h.get_by_label("Pin as reference").click();
    h.run();
    h.state_mut().wait_background();
    h.run();
    let at = |s: &AppState| {
        s.reference
            .as_ref()
            .unwrap()
            .track()
            .unwrap()
            .at(s.world.time)
            .unwrap()
            .clone()
    };
    // Pinned with nothing changed, the reference is the live run.
    // (Compared as text: a formation not yet formed has a NaN error on both sides.)
    let text = |m: Metrics| format!("{m:?}");
    assert_eq!(text(at(h.state()).metrics), text(Metrics::of(&h.state().world)));
    let ghosts = |s: &AppState| s.scene().lines.iter().filter(|l| l.color[3] == GHOST_ALPHA).count();
    // Three trails of 30 segments (3 s at 0.1 s) and the formation's outline at t = 0 and now.
    assert_eq!(ghosts(h.state()), 3 * 30 + 2 * 3);
    // A gain change re-runs the live run from t = 0 in the background, to where it was.
    h.get_by_role_and_label(Role::Slider, "K2").set_value_accesskit(80.0);
    h.run();
    assert!(h.state().rerun.is_some());
    h.state_mut().wait_background();
    h.run();
    let s = h.state();
    assert_eq!((s.world.steps, s.world.scenario.control.k2), (300, 80.0));
    let mut fresh = s.scenario.clone();
    fresh.control.k2 = 80.0;
    let mut w = World::new(fresh).unwrap();
    while w.steps < 300 {
        w.step();
    }
    assert_eq!(
        positions(&s.world),
        positions(&w),
        "the re-run is a fresh run with the change"
    );
    assert_ne!(text(at(s).metrics), text(Metrics::of(&s.world)), "the two runs differ");
    h.get_by_label("reference");
    h.get_by_label("Δ");
    h.get_by_label("control.k2 = 80.0");
    // A new noise draw keeps the reference; Clear drops it.
    h.state_mut().set_seed(12);
    assert!(h.state().reference.is_some());
    h.run();
    h.get_by_label("Clear").click();
    h.run();
    assert!(h.state().reference.is_none());
}

#[test]
fn a_preview_sweep_gives_the_numbers_vrcsim_sweep_gives_for_the_same_values() {
    use vrcsim::app::preview::{Preview, PreviewMetric};
    let s = state();
    let mut p = Preview::start(&s.scenario, "control.k2").unwrap();
    assert_eq!(p.values, [20.0, 30.0, 40.0, 50.0, 60.0]);
    p.wait();
    let summaries = p.summaries().expect("every run done");
    let grid: Vec<String> = p.values.iter().map(f64::to_string).collect();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_vrcsim"))
        .args(["sweep", "-s", "paper-fig11", "--no-timing", "--grid"])
        .arg(format!("control.k2={}", grid.join(",")))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let csv = String::from_utf8(out.stdout).unwrap();
    let mut lines = csv.lines();
    // Cells split at commas outside quotes (a stop's detail is quoted and holds commas).
    let cells = |line: &str| -> Vec<String> {
        let (mut out, mut cell, mut quoted) = (Vec::new(), String::new(), false);
        for c in line.chars() {
            match c {
                '"' => quoted = !quoted,
                ',' if !quoted => out.push(std::mem::take(&mut cell)),
                _ => cell.push(c),
            }
        }
        out.push(cell);
        out
    };
    let header = cells(lines.next().unwrap());
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let rows: Vec<Vec<String>> = lines.map(cells).collect();
    assert_eq!(rows.len(), 5);
    for (row, summary) in rows.iter().zip(&summaries) {
        for (name, metric) in [
            ("formation_error_rms_m", PreviewMetric::FormationErrorRms),
            ("min_separation_m", PreviewMetric::ClosestApproach),
            ("elapsed_s", PreviewMetric::ElapsedTime),
        ] {
            let theirs: Option<f64> = row[col(name)].parse().ok();
            assert_eq!(metric.of(summary), theirs, "{name} at k2 = {}", row[col("control.k2")]);
        }
        assert_eq!(row[col("steps")], summary.steps.to_string());
    }
    assert!(
        summaries
            .iter()
            .all(|s| s.formation_error_rms_m.is_some() && s.reached_goal)
    );
    // The chart's points are those numbers.
    let pts = p.points(PreviewMetric::ClosestApproach);
    assert_eq!(pts.len(), 5);
    assert_eq!(pts[2].1, summaries[2].min_separation_m);
}

#[test]
fn a_preview_is_cancelled_with_no_threads_left_when_the_scenario_changes() {
    let mut s = state();
    s.preview_key = "formation.a".to_owned();
    s.start_preview();
    let running = s.preview.as_ref().unwrap().running();
    assert!(running.load(std::sync::atomic::Ordering::SeqCst) >= 1);
    s.open("u-turn");
    assert!(s.preview.is_none());
    assert_eq!(
        running.load(std::sync::atomic::Ordering::SeqCst),
        0,
        "no preview thread runs on"
    );
    // A value picked from a preview goes to the running World as a slider's would, and the panel
    // previews the parameter last moved.
    s.set_value("potential.d0", 1.5);
    assert_eq!(s.world.scenario.potential.d0, 1.5);
    assert_eq!(s.preview_key, "potential.d0");
}

#[test]
fn the_run_so_far_exports_as_mcap_with_its_edits_replayed() {
    let mut s = state();
    for _ in 0..300 {
        s.step_once();
    }
    s.move_obstacle(0, glam::DVec2::new(0.0, 0.05));
    assert!(s.status.as_ref().is_none_or(|m| !m.error), "{:?}", s.status);
    for _ in 0..100 {
        s.step_once();
    }
    let dir = tempfile::tempdir().expect("a temp dir");
    let path = dir.path().join("run.mcap");
    s.export_mcap(&path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let mut counts = std::collections::BTreeMap::<String, usize>::new();
    let mut last_robots = serde_json::Value::Null;
    let mut maps = Vec::new();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        *counts.entry(message.channel.topic.clone()).or_default() += 1;
        let body: serde_json::Value = serde_json::from_slice(&message.data).unwrap();
        match message.channel.topic.as_str() {
            "/robots" => last_robots = body,
            "/map" => maps.push(message.log_time),
            _ => {}
        }
    }
    // Every third step (30 a simulated second at dt = 0.01) from 0 to 399, and the last, 400.
    assert_eq!(counts["/robots"], 134 + 1);
    assert_eq!(counts["/summary"], counts["/robots"]);
    assert_eq!(
        maps,
        [0, 3_000_000_000],
        "the map at the start and again where the obstacle moved"
    );
    // The last poses are the live World's, bit for bit (serde_json writes f64 exactly).
    let poses = last_robots["poses"].as_array().unwrap();
    for (p, r) in poses.iter().zip(&s.world.robots) {
        assert_eq!(p["position"]["x"].as_f64().unwrap(), r.pose.x);
        assert_eq!(p["position"]["y"].as_f64().unwrap(), r.pose.y);
    }
    // A wrong extension is refused and writes nothing.
    let bad = dir.path().join("run.csv");
    assert!(s.export_mcap(&bad).unwrap_err().contains("must end in .mcap"));
    assert!(!bad.exists());
}

#[test]
fn v_on_a_slider_previews_that_slider_s_own_field() {
    let mut kind = PlotKind::Errors;
    let mut h = Harness::builder().with_size((1280.0, 2000.0)).build_ui_state(
        move |ui, s: &mut AppState| panels::frame(ui, s, &mut kind, input::MapSource::Placeholder),
        state(),
    );
    h.run();
    h.get_by_role_and_label(Role::Slider, "d0").hover();
    h.run();
    h.key_press(egui::Key::V);
    h.run();
    let s = h.state_mut();
    assert_eq!(s.preview_key, "potential.d0");
    let p = s.preview.as_mut().expect("a preview started");
    assert_eq!(p.key, "potential.d0");
    let d0 = s.scenario.potential.d0;
    assert_eq!(p.current, d0);
    assert!(p.values.contains(&d0) && p.values.len() == 5, "{:?}", p.values);
    p.wait();
    assert_eq!(p.progress(), (5, 5));
}

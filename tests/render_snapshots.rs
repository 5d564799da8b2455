//! Pixel tests of real simulation frames: `paper-fig11` at fixed times and a scene with every layer on,
//! against references in tests/snapshots/ (made on the CI image; `UPDATE_SNAPSHOTS=1` rewrites them).
//! They run on the headless adapter `WGPU_BACKEND` picks and never skip when none is found.

use vrcsim::offscreen::Offscreen;
use vrcsim::render::{Camera, GpuContext};
use vrcsim::scene::{self, ViewOptions, robot_color};
use vrcsim::sim::{Scenario, World};

fn offscreen() -> Offscreen {
    match GpuContext::new_headless() {
        Ok(ctx) => Offscreen::with_context(ctx),
        Err(e) => panic!("these tests need a GPU adapter and must not skip: {e}"),
    }
}

fn snapshot(img: &image::RgbaImage, name: &str) {
    // llvmpipe through GL and through Vulkan give identical pixels here; the small tolerance is for
    // text rasterisation differences on other adapters.
    let options = egui_kittest::SnapshotOptions::new()
        .threshold(0.2)
        .max_failed_pixels(0)
        .output_path(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/snapshots"));
    egui_kittest::image_snapshot_options(img, name, &options);
}

fn world_at(name: &str, t: f64) -> World {
    let mut w = World::new(Scenario::load(name).unwrap()).unwrap();
    while w.time < t - 1e-9 && !w.finished() {
        w.step();
    }
    w
}

#[test]
fn paper_fig11_at_fixed_times_matches_its_references() {
    let mut off = offscreen();
    for t in [0.0, 20.0, 40.0] {
        let w = world_at("paper-fig11", t);
        let scene = scene::build(&w, &ViewOptions::default());
        let img = off.render(&scene, &Camera::fit(scene.bounds, (384, 256))).unwrap();
        snapshot(&img, &format!("fig11_t{t:02.0}"));
    }
}

#[test]
fn every_layer_on_matches_its_reference() {
    let mut off = offscreen();
    let w = world_at("paper-fig11", 24.0);
    let scene = scene::build(&w, &ViewOptions::all());
    let img = off.render(&scene, &Camera::fit(scene.bounds, (480, 320))).unwrap();
    snapshot(&img, "fig11_all_layers");
}

#[test]
fn robots_are_drawn_where_the_simulation_puts_them() {
    let mut off = offscreen();
    let w = world_at("paper-fig11", 15.0);
    let scene = scene::build(&w, &ViewOptions::minimal());
    let cam = Camera::fit(scene.bounds, (480, 320));
    let img = off.render(&scene, &cam).unwrap();
    for r in &w.robots {
        let p = cam.world_to_pixel(scene::Vec2::new(r.pose.x as f32, r.pose.y as f32));
        let px = img.get_pixel(p.x as u32, p.y as u32).0;
        // The body colour, unless the heading tick or the wheels cover the centre pixel: check a pixel a
        // quarter radius behind the centre, inside the body and clear of the tick.
        let back = cam.world_to_pixel(scene::Vec2::new(
            (r.pose.x - 0.4 * w.scenario.robot.radius * r.pose.theta.cos()) as f32,
            (r.pose.y - 0.4 * w.scenario.robot.radius * r.pose.theta.sin()) as f32,
        ));
        let pb = img.get_pixel(back.x as u32, back.y as u32).0;
        let want = robot_color(r.role);
        assert!(
            px == want || pb == want,
            "robot at {:?}: pixels {px:?} / {pb:?}, want {want:?}",
            r.pose
        );
    }
}

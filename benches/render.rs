//! Renderer benchmarks on the headless adapter (`WGPU_BACKEND=gl|vulkan` picks llvmpipe's flavour):
//! one frame drawn and read back, and the `vrcsim render` path end to end (render, readback, PNG
//! encode, atomic write) through `FrameWriter`, reported as frames per second (criterion's elem/s).
//!
//! The scene is the typical figure: 3 robots with trails of 150 segments each, a few obstacles, the
//! formation slots, velocity arrows, labels, a legend and a labelled grid, at 800x600.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::time::{Duration, Instant};
use vrcsim::offscreen::{FrameWriter, Offscreen};
use vrcsim::render::{Camera, GpuContext};
use vrcsim::scene::{
    Align, Anchor, Arrow, Bounds, Disc, FilledPolygon, Grid, Label, LegendEntry, Marker, MarkerKind, RobotGlyph, Scene,
    Vec2,
};

const SIZE: (u32, u32) = (800, 600);
const COLORS: [[u8; 4]; 3] = [[220, 60, 60, 255], [40, 150, 70, 255], [40, 90, 220, 255]];

fn bench_scene(frame: usize) -> Scene {
    let t = frame as f32 * 0.05;
    let mut scene = Scene::empty(
        [250, 250, 247, 255],
        Bounds {
            min: Vec2::new(-1.0, -4.0),
            max: Vec2::new(15.0, 4.0),
        },
    );
    scene.grid = Some(Grid {
        spacing_m: 1.0,
        line: [225, 225, 220, 255],
        axis: [120, 120, 120, 255],
        labels: true,
    });
    let obstacles = [
        vec![(4.0, 1.0), (6.0, 1.0), (6.0, 3.0), (5.0, 2.0), (4.0, 3.0)],
        vec![(8.0, -3.0), (10.0, -3.0), (10.0, -1.5), (8.0, -1.5)],
        vec![(11.0, 0.5), (12.5, 0.0), (13.0, 1.5), (11.5, 2.5)],
    ];
    for o in obstacles {
        scene.polygons.push(FilledPolygon {
            points: o.into_iter().map(|(x, y)| Vec2::new(x, y)).collect(),
            fill: [140, 140, 150, 255],
        });
    }
    scene.discs.push(Disc {
        center: Vec2::new(7.0, -0.5),
        radius_m: 0.8,
        fill: [140, 140, 150, 255],
        outline: [90, 90, 100, 255],
        outline_px: 1.5,
    });
    for (i, color) in COLORS.into_iter().enumerate() {
        let offset = (i as f32 - 1.0) * 0.8;
        let path: Vec<Vec2> = (0..=150)
            .map(|k| {
                let s = k as f32 / 150.0 * (t + 5.0);
                Vec2::new(s, offset + (s * 0.9 + i as f32).sin() * 0.6)
            })
            .collect();
        let mut trail = color;
        trail[3] = 160;
        scene.push_polyline(&path, false, 2.0, trail);
        let head = path[path.len() - 1];
        let prev = path[path.len() - 2];
        let heading = (head - prev).to_angle();
        scene.robots.push(RobotGlyph {
            center: head,
            heading,
            radius_m: 0.25,
            body: color,
            detail: [30, 30, 30, 255],
        });
        scene.arrows.push(Arrow {
            from: head,
            to: head + (head - prev).normalize_or_zero() * 1.0,
            width_px: 2.0,
            color: [30, 30, 30, 255],
        });
        scene.markers.push(Marker {
            pos: head + Vec2::new(0.0, 0.6),
            kind: MarkerKind::Cross,
            size_px: 8.0,
            color,
        });
        scene.labels.push(Label {
            anchor: Anchor::World(head + Vec2::new(0.0, -0.4)),
            align: Align::TopLeft,
            text: format!("R{}", i + 1),
            size_px: 12.0,
            color: [20, 20, 20, 255],
            hide_in_crowd: false,
        });
        scene.legend.push(LegendEntry {
            color,
            text: format!("robot {}", i + 1),
        });
    }
    scene.markers.push(Marker {
        pos: Vec2::new(t + 5.0, 0.0),
        kind: MarkerKind::Diamond,
        size_px: 10.0,
        color: [200, 120, 0, 255],
    });
    scene.labels.push(Label {
        anchor: Anchor::Screen(Vec2::new(8.0, 8.0)),
        align: Align::TopLeft,
        text: format!("t = {t:.2} s"),
        size_px: 14.0,
        color: [20, 20, 20, 255],
        hide_in_crowd: false,
    });
    scene
}

fn context() -> GpuContext {
    GpuContext::new_headless().unwrap_or_else(|e| panic!("benchmarks need a GPU adapter: {e}"))
}

/// Writes `frames` frames through a fresh `FrameWriter`; returns the time from the first push to
/// `finish` returning (writer construction excluded).
fn write_frames(ctx: &GpuContext, frames: usize) -> Duration {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut writer = FrameWriter::new(ctx.clone(), dir.path(), SIZE).expect("frame writer");
    let scenes: Vec<Scene> = (0..frames.clamp(1, 64)).map(bench_scene).collect();
    let camera = Camera::fit(scenes[0].bounds, SIZE);
    let start = Instant::now();
    for i in 0..frames {
        writer.push(&scenes[i % scenes.len()], &camera).expect("push");
    }
    writer.finish().expect("finish");
    start.elapsed()
}

fn benches(c: &mut Criterion) {
    let ctx = context();
    let info = ctx.adapter_info();
    eprintln!("adapter: {} ({:?})", info.name, info.backend);

    let mut off = Offscreen::with_context(ctx.clone());
    let scene = bench_scene(40);
    let camera = Camera::fit(scene.bounds, SIZE);
    c.bench_function("draw_and_readback_800x600", |b| {
        b.iter(|| off.render(&scene, &camera).expect("render"));
    });

    let mut group = c.benchmark_group("frame_writer_800x600");
    group.throughput(Throughput::Elements(1));
    group.bench_function("png_frames", |b| {
        b.iter_custom(|iters| write_frames(&ctx, iters as usize));
    });
    group.finish();

    // A plain end-to-end figure, as `vrcsim render` would see it.
    let n = 300;
    let elapsed = write_frames(&ctx, n);
    eprintln!(
        "FrameWriter end to end, {}x{}: {n} frames in {:.3} s = {:.1} frames/s",
        SIZE.0,
        SIZE.1,
        elapsed.as_secs_f64(),
        n as f64 / elapsed.as_secs_f64()
    );
}

criterion_group! {
    name = render;
    config = Criterion::default().sample_size(10).measurement_time(Duration::from_secs(5));
    targets = benches
}
criterion_main!(render);

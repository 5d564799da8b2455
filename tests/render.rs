//! Renderer and offscreen tests on the real headless adapter (llvmpipe through GL or Vulkan, chosen
//! with `WGPU_BACKEND`). They never skip: without an adapter they fail with the context's message.
//! Both backends must match the same references.

use image::RgbaImage;
use vrcsim::offscreen::{FrameWriter, Offscreen, frame_file_name};
use vrcsim::render::readback::padded_bytes_per_row;
use vrcsim::render::{Camera, GpuContext};
use vrcsim::scene::{
    Align, Anchor, Arrow, Bounds, CROWD_LABELS, Disc, FilledPolygon, Grid, Label, LegendEntry, Marker, MarkerKind,
    RobotGlyph, Scene, Vec2,
};

const BG: [u8; 4] = [245, 243, 238, 255];
const OBSTACLE: [u8; 4] = [120, 120, 130, 255];

fn context() -> GpuContext {
    match GpuContext::new_headless() {
        Ok(ctx) => {
            let info = ctx.adapter_info();
            eprintln!("adapter: {} ({:?}, {:?})", info.name, info.backend, info.device_type);
            ctx
        }
        Err(e) => panic!("these tests need a GPU adapter and must not skip: {e}"),
    }
}

fn offscreen() -> Offscreen {
    Offscreen::with_context(context())
}

fn bounds(min: (f32, f32), max: (f32, f32)) -> Bounds {
    Bounds {
        min: Vec2::new(min.0, min.1),
        max: Vec2::new(max.0, max.1),
    }
}

/// A 2D texture of one mip level for a test.
fn test_texture(
    ctx: &GpuContext,
    (width, height): (u32, u32),
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("test texture"),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

/// A target a renderer can keep its layers for (drawn into, copied into and read back), and its view.
fn layered_target(
    ctx: &GpuContext,
    size: (u32, u32),
    format: wgpu::TextureFormat,
) -> (wgpu::Texture, wgpu::TextureView) {
    let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC | wgpu::TextureUsages::COPY_DST;
    let texture = test_texture(ctx, size, format, usage);
    let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
    (texture, view)
}

/// Submits `encoder` with a copy of `texture` (4 bytes a texel) appended and returns its bytes, rows
/// padded to `padded_bytes_per_row`, and that row stride.
fn read_back(ctx: &GpuContext, mut encoder: wgpu::CommandEncoder, texture: &wgpu::Texture) -> (Vec<u8>, u32) {
    let (w, h) = (texture.width(), texture.height());
    let row = padded_bytes_per_row(w);
    let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("test readback"),
        size: u64::from(row * h),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: Some(h),
            },
        },
        texture.size(),
    );
    ctx.queue.submit([encoder.finish()]);
    buffer.slice(..).map_async(wgpu::MapMode::Read, |r| r.expect("map"));
    ctx.device.poll(wgpu::PollType::wait_indefinitely()).expect("poll");
    let data = buffer.slice(..).get_mapped_range().expect("mapped").to_vec();
    (data, row)
}

fn px(img: &RgbaImage, p: Vec2) -> [u8; 4] {
    img.get_pixel(p.x.floor() as u32, p.y.floor() as u32).0
}

#[test]
fn empty_scene_is_uniform_background() {
    let mut off = offscreen();
    let scene = Scene::empty([12, 34, 56, 255], bounds((-1.0, -1.0), (1.0, 1.0)));
    let img = off
        .render(&scene, &Camera::fit(scene.bounds, (64, 48)))
        .expect("render");
    assert_eq!(img.dimensions(), (64, 48));
    for (x, y, p) in img.enumerate_pixels() {
        assert_eq!(p.0, [12, 34, 56, 255], "pixel ({x}, {y})");
    }
}

#[test]
fn robot_centre_has_its_body_colour() {
    let mut off = offscreen();
    let mut scene = Scene::empty(BG, bounds((-3.0, -2.0), (3.0, 2.0)));
    let robots = [
        (Vec2::new(-1.7, 0.6), 0.0, [200, 40, 40, 255]),
        (Vec2::new(0.3, -0.9), 2.0, [40, 160, 60, 255]),
        (Vec2::new(1.9, 1.1), -1.2, [30, 80, 220, 255]),
    ];
    for (center, heading, body) in robots {
        scene.robots.push(RobotGlyph {
            center,
            heading,
            radius_m: 0.35,
            body,
            detail: [20, 20, 20, 255],
        });
    }
    let cam = Camera::fit(scene.bounds, (240, 160));
    let img = off.render(&scene, &cam).expect("render");
    for (center, _, body) in robots {
        assert_eq!(px(&img, cam.world_to_pixel(center)), body, "robot at {center}");
    }
    // And well outside every robot: background.
    assert_eq!(px(&img, cam.world_to_pixel(Vec2::new(-2.8, -1.8))), BG);
}

#[test]
fn concave_polygon_fills_inside_but_not_its_concavity() {
    let mut off = offscreen();
    let mut scene = Scene::empty(BG, bounds((-1.0, -1.0), (5.0, 5.0)));
    // A U: two legs (x in [0,1] and [3,4]) joined by a base (y in [0,1]); the notch is x in (1,3), y > 1.
    let u = [
        (0.0, 0.0),
        (4.0, 0.0),
        (4.0, 4.0),
        (3.0, 4.0),
        (3.0, 1.0),
        (1.0, 1.0),
        (1.0, 4.0),
        (0.0, 4.0),
    ];
    for clockwise in [false, true] {
        let mut points: Vec<Vec2> = u.iter().map(|&(x, y)| Vec2::new(x, y)).collect();
        if clockwise {
            points.reverse();
        }
        scene.polygons = vec![FilledPolygon { points, fill: OBSTACLE }];
        let cam = Camera::fit(scene.bounds, (120, 120));
        let img = off.render(&scene, &cam).expect("render");
        let at = |x, y| px(&img, cam.world_to_pixel(Vec2::new(x, y)));
        for inside in [(0.5, 3.5), (3.5, 3.5), (2.0, 0.5), (0.5, 0.5)] {
            assert_eq!(at(inside.0, inside.1), OBSTACLE, "{inside:?} clockwise={clockwise}");
        }
        for outside in [(2.0, 2.0), (2.0, 3.5), (1.5, 1.5), (4.5, 2.0), (-0.5, -0.5)] {
            assert_eq!(at(outside.0, outside.1), BG, "{outside:?} clockwise={clockwise}");
        }
    }
}

/// Everything that moves with the world (no screen-anchored text, no grid numbers).
fn world_scene() -> Scene {
    let mut scene = Scene::empty(BG, bounds((-3.0, -2.0), (3.0, 2.0)));
    scene.grid = Some(Grid {
        spacing_m: 0.5,
        line: [210, 210, 205, 255],
        axis: [90, 90, 90, 255],
        labels: false,
    });
    scene.polygons.push(FilledPolygon {
        points: vec![
            Vec2::new(-2.0, -1.5),
            Vec2::new(-0.5, -1.5),
            Vec2::new(-0.5, -0.25),
            Vec2::new(-1.25, -0.75),
            Vec2::new(-2.0, -0.25),
        ],
        fill: OBSTACLE,
    });
    let trail: Vec<Vec2> = (0..40)
        .map(|i| {
            // Dyadic coordinates (multiples of 1/64 m) keep the camera-shift test exact.
            let t = i as f32 / 8.0;
            Vec2::new(-2.5 + t, 1.0 + ((t * 2.0).sin() * 32.0).round() / 64.0)
        })
        .collect();
    scene.push_polyline(&trail, false, 2.0, [30, 110, 200, 180]);
    scene.discs.push(Disc {
        center: Vec2::new(1.5, -1.0),
        radius_m: 0.6,
        fill: [240, 180, 60, 120],
        outline: [180, 120, 20, 255],
        outline_px: 2.0,
    });
    scene.robots.push(RobotGlyph {
        center: Vec2::new(0.75, 0.5),
        heading: 0.7,
        radius_m: 0.3,
        body: [220, 60, 60, 255],
        detail: [30, 30, 30, 255],
    });
    scene.markers.push(Marker {
        pos: Vec2::new(2.0, 1.25),
        kind: MarkerKind::Cross,
        size_px: 10.0,
        color: [0, 0, 0, 255],
    });
    scene.arrows.push(Arrow {
        from: Vec2::new(0.75, 0.5),
        to: Vec2::new(1.75, 0.0),
        width_px: 2.0,
        color: [20, 140, 20, 255],
    });
    scene.labels.push(Label {
        anchor: Anchor::World(Vec2::new(-1.25, -1.0)),
        align: Align::Center,
        text: "obstacle".to_owned(),
        size_px: 12.0,
        color: [0, 0, 0, 255],
        hide_in_crowd: false,
    });
    scene
}

#[test]
fn moving_the_camera_k_metres_moves_the_picture_k_times_ppm_pixels() {
    let mut off = offscreen();
    let scene = world_scene();
    // Power-of-two zoom and dyadic offsets keep every coordinate exact in f32.
    let ppm = 32.0;
    let size = (192, 128);
    let a = off.render(&scene, &Camera::new(Vec2::ZERO, ppm, size)).expect("render");
    let (kx, ky) = (0.5f32, -0.25f32);
    let b = off
        .render(&scene, &Camera::new(Vec2::new(kx, ky), ppm, size))
        .expect("render");
    // Camera right by kx: picture left by kx*ppm; camera down by |ky|: picture up by |ky|*ppm,
    // World point at pixel a in A is at pixel a - (kx, -ky) * ppm in B.
    let (dx, dy) = ((kx * ppm) as i64, (-ky * ppm) as i64);
    assert_eq!((dx, dy), (16, 8));
    let mut compared = 0;
    for y in 0..i64::from(size.1) {
        for x in 0..i64::from(size.0) {
            let (ax, ay) = (x + dx, y + dy);
            if ax < 0 || ay < 0 || ax >= i64::from(size.0) || ay >= i64::from(size.1) {
                continue;
            }
            assert_eq!(
                b.get_pixel(x as u32, y as u32).0,
                a.get_pixel(ax as u32, ay as u32).0,
                "shifted pixel ({x}, {y})"
            );
            compared += 1;
        }
    }
    assert!(compared > 15_000);
    assert_ne!(a, b, "the shift must change the picture");
}

#[test]
fn readback_of_a_width_not_aligned_to_256_bytes_is_exact() {
    assert_eq!(padded_bytes_per_row(301), 1280);
    let mut off = offscreen();
    let (w, h) = (301u32, 37u32);
    let mut scene = Scene::empty(BG, bounds((0.0, 0.0), (w as f32, h as f32)));
    // One metre per pixel, camera on the view's centre: world (x, y) is pixel (x, h - y).
    // A pixel-aligned block over columns 100..200 and rows 10..20, and the last column filled.
    let block = |x0: f32, x1: f32, y0: f32, y1: f32| FilledPolygon {
        points: vec![
            Vec2::new(x0, h as f32 - y1),
            Vec2::new(x1, h as f32 - y1),
            Vec2::new(x1, h as f32 - y0),
            Vec2::new(x0, h as f32 - y0),
        ],
        fill: OBSTACLE,
    };
    scene.polygons.push(block(100.0, 200.0, 10.0, 20.0));
    scene.polygons.push(block(300.0, 301.0, 0.0, 37.0));
    let cam = Camera::new(Vec2::new(w as f32 / 2.0, h as f32 / 2.0), 1.0, (w, h));
    let img = off.render(&scene, &cam).expect("render");
    assert_eq!(img.dimensions(), (w, h));
    for y in 0..h {
        for x in 0..w {
            let expected = if (100..200).contains(&x) && (10..20).contains(&y) || x == 300 {
                OBSTACLE
            } else {
                BG
            };
            assert_eq!(img.get_pixel(x, y).0, expected, "pixel ({x}, {y})");
        }
    }
}

/// Every primitive kind plus labels, legend and a labelled grid.
fn everything_scene() -> Scene {
    let mut scene = world_scene();
    if let Some(grid) = &mut scene.grid {
        grid.labels = true;
    }
    scene.polygons.push(FilledPolygon {
        points: vec![
            Vec2::new(1.0, 1.5),
            Vec2::new(2.5, 1.5),
            Vec2::new(2.5, 1.9),
            Vec2::new(1.0, 1.9),
        ],
        fill: [100, 150, 200, 140],
    });
    scene.discs.push(Disc {
        center: Vec2::new(-2.2, 1.5),
        radius_m: 0.3,
        fill: [0, 0, 0, 0],
        outline: [200, 0, 120, 255],
        outline_px: 1.5,
    });
    for (i, kind) in [
        MarkerKind::Dot,
        MarkerKind::Cross,
        MarkerKind::Diamond,
        MarkerKind::Square,
    ]
    .into_iter()
    .enumerate()
    {
        scene.markers.push(Marker {
            pos: Vec2::new(-0.25 + i as f32 * 0.4, -1.6),
            kind,
            size_px: 9.0,
            color: [60, 60, 160, 255],
        });
    }
    scene.robots.push(RobotGlyph {
        center: Vec2::new(-0.25, 0.25),
        heading: -2.3,
        radius_m: 0.45,
        body: [80, 170, 220, 255],
        detail: [20, 40, 60, 255],
    });
    scene.labels.push(Label {
        anchor: Anchor::Screen(Vec2::new(6.0, 6.0)),
        align: Align::TopLeft,
        text: "t = 12.3 s".to_owned(),
        size_px: 13.0,
        color: [10, 10, 10, 255],
        hide_in_crowd: false,
    });
    scene.legend = vec![
        LegendEntry {
            color: [220, 60, 60, 255],
            text: "robot 1".to_owned(),
        },
        LegendEntry {
            color: [30, 110, 200, 255],
            text: "trail".to_owned(),
        },
    ];
    scene
}

#[test]
fn every_primitive_matches_the_reference_snapshot() {
    let mut off = offscreen();
    let scene = everything_scene();
    let img = off
        .render(&scene, &Camera::fit(scene.bounds, (320, 240)))
        .expect("render");
    // Both llvmpipe backends give identical pixels here; the small tolerance is for real GPUs.
    let options = egui_kittest::SnapshotOptions::new()
        .threshold(0.2)
        .max_failed_pixels(0)
        .output_path(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/snapshots"));
    egui_kittest::image_snapshot_options(&img, "render_all_primitives", &options);
}

/// The shader's signed distance of `kind` at `q` pixels from a marker's centre (`marker.wgsl`'s
/// `fs_main`, for this test's CPU check).
fn marker_distance(kind: MarkerKind, q: Vec2, h: f32) -> f32 {
    let segment = |a: Vec2, b: Vec2| {
        let ab = b - a;
        let t = ((q - a).dot(ab) / ab.dot(ab).max(1e-12)).clamp(0.0, 1.0);
        (q - a - ab * t).length()
    };
    match kind {
        MarkerKind::Dot => q.length() - h,
        MarkerKind::Cross => {
            let stroke = (0.4 * h).max(1.5) * 0.5;
            let k = (h - stroke) * std::f32::consts::FRAC_1_SQRT_2;
            segment(Vec2::new(-k, -k), Vec2::new(k, k)).min(segment(Vec2::new(-k, k), Vec2::new(k, -k))) - stroke
        }
        MarkerKind::Diamond => (q.x.abs() + q.y.abs() - h) * std::f32::consts::FRAC_1_SQRT_2,
        MarkerKind::Square => {
            let b = q.abs() - Vec2::splat(0.8 * h);
            b.max(Vec2::ZERO).length() + b.x.max(b.y).min(0.0)
        }
    }
}

/// Checks a pixel of a black shape on white against the distance `d` (pixels) from its centre to the
/// shape's edge: coverage is clamp(0.5 - d), so well inside the edge's ramp the pixel is darkened and
/// well outside it is the background; the band in between is left to rounding. Returns whether the
/// pixel was inside (and so checked as shaded).
fn shaded_as_its_distance_says(p: [u8; 4], d: f32, what: &dyn Fn() -> String) -> bool {
    if d < 0.48 {
        assert!(p[0] < 255, "{} at distance {d} was not shaded", what());
        true
    } else {
        if d > 0.52 {
            assert_eq!(p, [255, 255, 255, 255], "{} at distance {d} was touched", what());
        }
        false
    }
}

/// The quad a marker is drawn on holds its whole shape: at every size (the cross's strokes reach
/// past its size below 2 px) and sub-pixel position, each pixel the shape covers is shaded and no
/// other pixel is touched. Fails if the quad is cut tighter than the shape.
#[test]
fn markers_are_shaded_wherever_their_shape_reaches_at_every_size() {
    let mut off = offscreen();
    let size = (360u32, 200u32);
    // One pixel per metre, the origin at the image's centre: a marker at (x, y) m is at
    // (180 + x, 100 - y) px.
    let camera = Camera::new(Vec2::ZERO, 1.0, size);
    let mut scene = Scene::empty([255, 255, 255, 255], bounds((-180.0, -100.0), (180.0, 100.0)));
    scene.grid = None;
    let kinds = [
        MarkerKind::Dot,
        MarkerKind::Cross,
        MarkerKind::Diamond,
        MarkerKind::Square,
    ];
    let sizes = [0.6_f32, 1.0, 1.5, 2.2, 3.0, 4.5, 7.0, 10.0, 12.0, 17.3];
    let mut placed = Vec::new();
    for (row, kind) in kinds.into_iter().enumerate() {
        for (col, size_px) in sizes.into_iter().enumerate() {
            // Columns 32 px apart, rows 40 px apart, each at another fraction of a pixel.
            let pos = Vec2::new(
                -160.0 + 34.0 * col as f32 + 0.13 * col as f32,
                70.0 - 44.0 * row as f32 - 0.29 * (col % 4) as f32,
            );
            scene.markers.push(Marker {
                pos,
                kind,
                size_px,
                color: [0, 0, 0, 255],
            });
            placed.push((kind, size_px, camera.world_to_pixel(pos)));
        }
    }
    let img = off.render(&scene, &camera).expect("render");
    let mut checked = 0;
    for (x, y, p) in img.enumerate_pixels() {
        let centre = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
        let (kind, size_px, at) = placed
            .iter()
            .copied()
            .min_by(|a, b| a.2.distance(centre).total_cmp(&b.2.distance(centre)))
            .expect("markers");
        let d = marker_distance(kind, centre - at, size_px * 0.5);
        if shaded_as_its_distance_says(p.0, d, &|| {
            format!("{kind:?} of {size_px} px at {at:?}: pixel ({x}, {y})")
        }) {
            checked += 1;
        }
    }
    assert!(checked > 1000, "only {checked} covered pixels checked");
}

/// The quads lines, discs, robots and markers are drawn on hold every pixel their shapes shade: at
/// several widths, radii and sizes (sub-pixel ones included), angles, and many sub-pixel positions
/// (a square quad around a round shape is tight only where the shape touches its sides), each pixel
/// within the shape's edge ramp is shaded and no pixel beyond it is touched. Fails if a quad is cut
/// tighter than the pixels its shape shades.
#[test]
fn lines_discs_robots_and_markers_are_shaded_wherever_their_shapes_reach() {
    use vrcsim::scene::Line;
    let mut off = offscreen();
    let (w, h) = (640u32, 400u32);
    // One pixel per metre, the origin at the image's centre, as in the markers' test.
    let camera = Camera::new(Vec2::ZERO, 1.0, (w, h));
    let mut scene = Scene::empty([255, 255, 255, 255], bounds((-320.0, -200.0), (320.0, 200.0)));
    scene.grid = None;
    let black = [0, 0, 0, 255];
    // The nearest shape's signed distance (pixels) from each pixel centre to its shaded edge, filled
    // in around each shape.
    let mut nearest = vec![f32::INFINITY; (w * h) as usize];
    let mut note = |at: Vec2, reach: f32, d: &dyn Fn(Vec2) -> f32| {
        let (x0, y0) = (
            (at.x - reach - 2.0).max(0.0) as u32,
            (at.y - reach - 2.0).max(0.0) as u32,
        );
        let (x1, y1) = (
            ((at.x + reach + 2.0) as u32).min(w - 1),
            ((at.y + reach + 2.0) as u32).min(h - 1),
        );
        for y in y0..=y1 {
            for x in x0..=x1 {
                let i = (y * w + x) as usize;
                nearest[i] = nearest[i].min(d(Vec2::new(x as f32 + 0.5, y as f32 + 0.5)));
            }
        }
    };
    let px = |p: Vec2| camera.world_to_pixel(p);
    // Sub-pixel offsets that do not repeat over the rows.
    let jitter = |k: usize| Vec2::new((k as f32 * 0.618_034).fract(), (k as f32 * 0.414_214).fract());
    for (i, width_px) in [0.5_f32, 1.0, 1.5, 2.5, 4.0].into_iter().enumerate() {
        for (j, angle) in [0.0_f32, 0.3, 0.785, 1.2, 1.571, 2.6, 3.3, 4.4].into_iter().enumerate() {
            let a = Vec2::new(-310.0 + 36.0 * j as f32, 185.0 - 26.0 * i as f32) + jitter(8 * i + j);
            let b = a + Vec2::new(angle.cos(), angle.sin()) * (3.0 + 2.7 * j as f32);
            scene.lines.push(Line {
                a,
                b,
                width_px,
                color: black,
            });
            let (pa, pb) = (px(a), px(b));
            let half = width_px.max(1.0) * 0.5;
            note(pa, pa.distance(pb) + half, &|q| {
                let ab = pb - pa;
                let t = ((q - pa).dot(ab) / ab.dot(ab).max(1e-12)).clamp(0.0, 1.0);
                (q - pa - ab * t).length() - half
            });
        }
    }
    let radii = [0.3_f32, 0.6, 1.0, 1.7, 3.0, 5.5];
    let kinds = [
        MarkerKind::Dot,
        MarkerKind::Cross,
        MarkerKind::Diamond,
        MarkerKind::Square,
    ];
    for k in 0..16 {
        for (i, radius) in radii.into_iter().enumerate() {
            let cell = Vec2::new(-310.0 + 19.0 * k as f32, 50.0 - 19.0 * i as f32) + jitter(6 * k + i);
            let disc = cell;
            let robot = cell + Vec2::new(0.0, -120.0);
            scene.discs.push(Disc {
                center: disc,
                radius_m: radius,
                fill: black,
                outline: black,
                outline_px: 1.0,
            });
            scene.robots.push(RobotGlyph {
                center: robot,
                heading: 0.4 * k as f32,
                radius_m: radius,
                body: black,
                detail: black,
            });
            for c in [px(disc), px(robot)] {
                note(c, radius, &|q| q.distance(c) - radius);
            }
            // The markers right of the discs: sizes 1 to 16 px.
            let kind = kinds[(k + i) % 4];
            let size_px = 2.0 * radius + 1.0 + 0.5 * (k % 3) as f32;
            let pos = cell + Vec2::new(320.0, 0.0);
            scene.markers.push(Marker {
                pos,
                kind,
                size_px,
                color: black,
            });
            let at = px(pos);
            note(at, size_px, &|q| marker_distance(kind, q - at, size_px * 0.5));
        }
    }
    let img = off.render(&scene, &camera).expect("render");
    let mut checked = 0;
    for (x, y, p) in img.enumerate_pixels() {
        let d = nearest[(y * w + x) as usize];
        if shaded_as_its_distance_says(p.0, d, &|| format!("pixel ({x}, {y})")) {
            checked += 1;
        }
    }
    assert!(checked > 5000, "only {checked} covered pixels checked");
}

/// The map's text, sampled nearest ([`vrcsim::render::egui_paint::EguiPainter::texel_aligned`]), has
/// the pixels of the same text sampled as egui asks (linear): labels of several sizes at fractional
/// positions, as the map places them, and a rounded box, at 1 pixel per point.
#[test]
fn text_sampled_nearest_has_the_pixels_of_text_sampled_linear() {
    use vrcsim::render::egui_paint::{EguiPainter, Screen};
    let ctx = context();
    let (device, queue) = (ctx.device.clone(), ctx.queue.clone());
    let mut off = Offscreen::with_context(ctx);
    let format = vrcsim::offscreen::FORMAT;
    let mut linear = EguiPainter::new(&device, format);
    let mut nearest = EguiPainter::new(&device, format).texel_aligned();
    let (w, h) = (300u32, 200u32);
    let egui_ctx = egui::Context::default();
    let input = egui::RawInput {
        screen_rect: Some(egui::Rect::from_min_size(
            egui::Pos2::ZERO,
            egui::vec2(w as f32, h as f32),
        )),
        ..Default::default()
    };
    let mut out = egui_ctx.run_ui(input, |ui| {
        let painter = ui.ctx().layer_painter(egui::LayerId::background());
        for i in 0..24 {
            let at = egui::pos2(7.3 + 47.9 * (i % 6) as f32, 11.6 + 43.7 * (i / 6) as f32);
            painter.text(
                at,
                egui::Align2::LEFT_TOP,
                format!("L.{} F{}.2", 100 + 7 * i, i),
                egui::FontId::proportional(9.5 + 0.75 * i as f32),
                egui::Color32::from_rgb(20 + 9 * i as u8, 40, 200 - 5 * i as u8),
            );
        }
        painter.rect(
            egui::Rect::from_min_size(egui::pos2(180.4, 150.2), egui::vec2(90.0, 30.0)),
            3.0,
            egui::Color32::from_rgba_unmultiplied(250, 250, 250, 230),
            egui::Stroke::new(1.0, egui::Color32::GRAY),
            egui::StrokeKind::Inside,
        );
    });
    for (id, deltas) in &out.textures_delta.set {
        for delta in deltas {
            linear.update_texture(&device, &queue, *id, delta);
            nearest.update_texture(&device, &queue, *id, delta);
        }
    }
    out.textures_delta.clear();
    let jobs = egui_ctx.tessellate(out.shapes, out.pixels_per_point);
    assert_eq!(out.pixels_per_point, 1.0);
    let screen = Screen {
        size_px: [w, h],
        pixels_per_point: 1.0,
    };
    let clear = wgpu::Color::WHITE;
    let mut paint = |painter: &mut EguiPainter| {
        off.render_with((w, h), |encoder, view| {
            painter.prepare(&device, &queue, &jobs, screen);
            let mut pass = vrcsim::render::begin_clear_pass(encoder, view, clear, "text");
            painter.paint(&mut pass, &jobs, screen);
        })
        .expect("render")
    };
    let a = paint(&mut linear);
    let b = paint(&mut nearest);
    let inked = a.pixels().filter(|p| p.0 != [255, 255, 255, 255]).count();
    assert!(inked > 3000, "text was drawn: {inked} pixels");
    let differ = a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count();
    assert_eq!(differ, 0, "{differ} of {inked} inked pixels differ");
}

/// Labels that stand back in a crowd (robots' names) are drawn while at most `CROWD_LABELS` of them
/// are anchored in view and all left out past that, whatever else is drawn; the others always are.
/// Those anchored outside the view do not count. Fails if the limit is off by one, or if labels out
/// of view are counted.
#[test]
fn labels_of_a_crowd_are_left_out_only_while_more_than_the_limit_are_in_view() {
    let mut off = offscreen();
    let size = (400u32, 300u32);
    // One pixel per metre, the origin at the image's centre.
    let camera = Camera::new(Vec2::ZERO, 1.0, size);
    let base = || {
        let mut scene = Scene::empty([255, 255, 255, 255], bounds((-200.0, -150.0), (200.0, 150.0)));
        scene.grid = None;
        scene.labels.push(Label {
            anchor: Anchor::Screen(Vec2::new(4.0, 4.0)),
            align: Align::TopLeft,
            text: "HUD".to_owned(),
            size_px: 12.0,
            color: [0, 0, 0, 255],
            hide_in_crowd: false,
        });
        scene
    };
    // `in_view` names on a lattice of 20 columns (19 px apart) and up to 16 rows (18 px) in view, then 40 far outside it.
    let names = |in_view: usize, hide_in_crowd: bool| {
        let mut scene = base();
        let lattice = (0..in_view).map(|k| Vec2::new(-190.0 + (k % 20) as f32 * 19.0, 140.0 - (k / 20) as f32 * 18.0));
        let outside = (0..40).map(|k| Vec2::new(1000.0 + k as f32 * 30.0, 0.0));
        for (k, p) in lattice.chain(outside).enumerate() {
            scene.labels.push(Label {
                anchor: Anchor::World(p),
                align: Align::BottomLeft,
                text: format!("L.{k}"),
                size_px: 12.0,
                color: [0, 0, 0, 255],
                hide_in_crowd,
            });
        }
        scene
    };
    // The lattice holds more than the limit, all in view.
    const { assert!(CROWD_LABELS < 20 * 16) };
    let mut render = |scene: &Scene| off.render(scene, &camera).expect("render");
    let hud_only = render(&base());
    // At the limit the names are drawn, as labels that never stand back are.
    let at_limit = render(&names(CROWD_LABELS, true));
    assert_eq!(at_limit, render(&names(CROWD_LABELS, false)));
    assert_ne!(at_limit, hud_only, "the names at the limit are drawn");
    // One more in view and none is; labels that do not stand back still are.
    assert_eq!(render(&names(CROWD_LABELS + 1, true)), hud_only);
    assert_ne!(render(&names(CROWD_LABELS + 1, false)), hud_only);
}

#[test]
fn frame_writer_writes_numbered_frames_of_the_right_size() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("frames");
    let mut writer = FrameWriter::new(context(), &out, (96, 64)).expect("writer");
    let mut scene = world_scene();
    let n = 7;
    for i in 0..n {
        scene.robots[0].center.x = -2.0 + i as f32 * 0.5;
        let index = writer.push_fit(&scene).expect("push");
        assert_eq!(index, i);
    }
    assert_eq!(writer.finish().expect("finish"), n);
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .expect("list")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let expected: Vec<String> = (0..n).map(frame_file_name).collect();
    assert_eq!(names, expected, "exactly the frames, no temp files");
    assert_eq!(expected[0], "frame_00000.png");
    // Frames are in order: frame i matches a one-off render of scene i.
    let mut off = offscreen();
    for (i, name) in expected.iter().enumerate() {
        let img = image::open(out.join(name)).expect("decodes").to_rgba8();
        assert_eq!(img.dimensions(), (96, 64));
        scene.robots[0].center.x = -2.0 + i as f32 * 0.5;
        let direct = off
            .render(&scene, &Camera::fit(scene.bounds, (96, 64)))
            .expect("render");
        assert!(img == direct, "{name} is not frame {i}");
    }
}

#[test]
fn frame_writer_refuses_a_file_as_output_directory() {
    let dir = tempfile::tempdir().expect("temp dir");
    let file = dir.path().join("not_a_dir");
    std::fs::write(&file, b"x").expect("write");
    // `create` checks the path before opening a GPU context.
    let err = FrameWriter::create(&file, (32, 32))
        .err()
        .expect("a file is not an output directory");
    let msg = err.to_string();
    assert!(msg.contains("not a directory"), "{msg}");
    assert!(msg.contains("not_a_dir"), "{msg}");
}

#[test]
fn frame_writer_creates_a_missing_directory() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("a/b/c");
    let mut writer = FrameWriter::new(context(), &out, (40, 30)).expect("writer");
    writer
        .push_fit(&Scene::empty(BG, bounds((0.0, 0.0), (1.0, 1.0))))
        .expect("push");
    assert_eq!(writer.finish().expect("finish"), 1);
    assert!(out.join("frame_00000.png").is_file());
}

/// A window's surface is often `*Srgb`: the renderer then decodes colours so the stored bytes are
/// still the scene's.
#[test]
fn srgb_targets_store_the_scene_bytes_too() {
    use vrcsim::render::Renderer;
    let ctx = context();
    let format = wgpu::TextureFormat::Rgba8UnormSrgb;
    let (w, h) = (64u32, 64u32);
    let texture = test_texture(
        &ctx,
        (w, h),
        format,
        wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
    );
    let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
    let mut scene = Scene::empty([30, 60, 90, 255], bounds((-1.0, -1.0), (1.0, 1.0)));
    scene.discs.push(Disc {
        center: Vec2::ZERO,
        radius_m: 0.5,
        fill: [200, 100, 50, 255],
        outline: [0, 0, 0, 0],
        outline_px: 0.0,
    });
    let mut renderer = Renderer::new(&ctx.device, format);
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    renderer.draw(
        &ctx.device,
        &ctx.queue,
        &mut encoder,
        &scene,
        &Camera::fit(scene.bounds, (w, h)),
        &view,
    );
    let (data, row) = read_back(&ctx, encoder, &texture);
    let at = |x: u32, y: u32| {
        let i = (y * row + x * 4) as usize;
        [data[i], data[i + 1], data[i + 2], data[i + 3]]
    };
    assert_eq!(at(2, 2), [30, 60, 90, 255], "background");
    assert_eq!(at(32, 32), [200, 100, 50, 255], "disc");
    ctx.check().expect("no GPU errors");
}

/// The layers a renderer keeps between frames, the fixed one (background, grid, polygons, the scene's
/// first `fixed_lines` lines) and the steady one (the lines up to `steady_lines` over it), give
/// exactly the pixels of the same frame drawn in one pass: when first drawn, when reused under moving
/// content, when only a steady line changed (the steady layer drawn again over the kept fixed one),
/// and after the camera, a polygon or a split changes (each of which a stale layer would get wrong);
/// on Unorm and sRGB targets.
#[test]
fn the_kept_fixed_layer_gives_the_pixels_of_one_pass() {
    use vrcsim::render::Renderer;
    let ctx = context();
    let (w, h) = (160u32, 120u32);
    let base = world_scene();
    let camera = Camera::fit(base.bounds, (w, h));
    // The trail's first 20 segments are fixed, the next 8 steady; its others are drawn over the
    // copied layer.
    let split = Scene {
        fixed_lines: 20,
        steady_lines: 28,
        ..base.clone()
    };
    let mut moved = split.clone();
    moved.robots[0].center += Vec2::new(-1.0, -0.5);
    moved.lines[30].b += Vec2::new(0.3, -0.4);
    let mut steady_moved = moved.clone();
    steady_moved.lines[24].b += Vec2::new(0.2, 0.5);
    steady_moved.lines[25].a += Vec2::new(0.2, 0.5);
    let panned = Camera {
        center: camera.center + Vec2::new(0.4, 0.25),
        ..camera
    };
    let mut reshaped = steady_moved.clone();
    reshaped.polygons[0].points[2] += Vec2::new(0.5, 0.5);
    let no_steady = Scene {
        steady_lines: 20,
        ..reshaped.clone()
    };
    let more_steady = Scene {
        steady_lines: 34,
        ..reshaped.clone()
    };
    let frames = [
        ("first frame", &split, camera),
        ("same frame again", &split, camera),
        ("robot and a dynamic line moved", &moved, camera),
        ("a steady line moved", &steady_moved, camera),
        ("camera moved", &steady_moved, panned),
        ("polygon changed", &reshaped, panned),
        ("no steady lines", &no_steady, panned),
        ("more steady lines", &more_steady, panned),
        ("nothing fixed but the grid and polygons", &base, panned),
    ];
    for format in [wgpu::TextureFormat::Rgba8Unorm, wgpu::TextureFormat::Rgba8UnormSrgb] {
        let (texture, view) = layered_target(&ctx, (w, h), format);
        let mut kept = Renderer::new(&ctx.device, format);
        let mut plain = Renderer::new(&ctx.device, format);
        plain.set_fixed_layer(false);
        let draw = |r: &mut Renderer, scene: &Scene, camera: &Camera| {
            let mut encoder = ctx.device.create_command_encoder(&Default::default());
            r.draw(&ctx.device, &ctx.queue, &mut encoder, scene, camera, &view);
            read_back(&ctx, encoder, &texture).0
        };
        let mut previous: Option<Vec<u8>> = None;
        for (what, scene, camera) in &frames {
            let got = draw(&mut kept, scene, camera);
            let want = draw(&mut plain, scene, camera);
            let differing = got.chunks(4).zip(want.chunks(4)).filter(|(a, b)| a != b).count();
            assert_eq!(
                differing, 0,
                "{format:?}, {what}: {differing} pixels differ from one pass"
            );
            // The split only says what may be kept: without it, one pass draws the same.
            let unsplit = Scene {
                fixed_lines: 0,
                steady_lines: 0,
                ..(*scene).clone()
            };
            assert!(
                draw(&mut plain, &unsplit, camera) == want,
                "{format:?}, {what}: one pass differs with the scene's lines not split"
            );
            if let Some(p) = &previous
                && !matches!(*what, "same frame again" | "no steady lines" | "more steady lines")
            {
                assert_ne!(
                    p, &want,
                    "{format:?}, {what}: the frame should differ from the one before"
                );
            }
            previous = Some(want);
        }
    }
    ctx.check().expect("no GPU errors");
}

/// The two ways of drawing quads give the same pixels: every primitive kind; a swarm frame from the
/// simulation (every layer on, more items of each kind than the first index buffer holds, drawn after
/// a smaller frame so the buffers grow); and a scene whose lines are drawn in parts (the kept layers'
/// split), on Unorm and sRGB targets. On llvmpipe a renderer draws them expanded unless told.
#[test]
fn quads_drawn_expanded_give_the_pixels_of_quads_drawn_instanced() {
    use vrcsim::render::{QuadDraw, Renderer};
    use vrcsim::scene::ViewOptions;
    use vrcsim::sim::{Scenario, World};
    let ctx = context();
    assert_eq!(
        QuadDraw::for_adapter(&ctx.adapter_info()),
        QuadDraw::Expanded,
        "llvmpipe is a CPU adapter"
    );
    let mut world = World::new(Scenario::load("swarm-100").expect("built-in")).expect("valid");
    while world.time < 6.0 {
        world.step();
    }
    let swarm = vrcsim::scene::build(&world, &ViewOptions::all());
    assert!(swarm.robots.len() >= 100 && swarm.markers.len() > 64 && swarm.lines.len() > 64);
    let split = Scene {
        fixed_lines: 20,
        steady_lines: 28,
        ..world_scene()
    };
    let scenes = [
        ("every primitive", everything_scene()),
        ("swarm-100 at 6 s", swarm),
        ("lines drawn in parts", split),
    ];
    let (w, h) = (320u32, 240u32);
    for format in [wgpu::TextureFormat::Rgba8Unorm, wgpu::TextureFormat::Rgba8UnormSrgb] {
        let (texture, view) = layered_target(&ctx, (w, h), format);
        let mut expanded = Renderer::new(&ctx.device, format);
        assert_eq!(expanded.quad_draw(), QuadDraw::Expanded);
        let mut instanced = Renderer::with_quad_draw(&ctx.device, format, QuadDraw::Instanced);
        assert_eq!(instanced.quad_draw(), QuadDraw::Instanced);
        let draw = |r: &mut Renderer, scene: &Scene| {
            let camera = Camera::fit(scene.bounds, (w, h));
            let mut encoder = ctx.device.create_command_encoder(&Default::default());
            r.draw(&ctx.device, &ctx.queue, &mut encoder, scene, &camera, &view);
            read_back(&ctx, encoder, &texture).0
        };
        for (what, scene) in &scenes {
            let got = draw(&mut expanded, scene);
            let want = draw(&mut instanced, scene);
            let background = want.chunks(4).filter(|p| p[..3] == BG[..3]).count();
            assert!(
                background < (w * h) as usize * 19 / 20,
                "{format:?}, {what}: the frame is almost blank ({background} background pixels)"
            );
            let differing = got.chunks(4).zip(want.chunks(4)).filter(|(a, b)| a != b).count();
            assert_eq!(differing, 0, "{format:?}, {what}: {differing} pixels differ");
        }
    }
    ctx.check().expect("no GPU errors");
}

/// The window's map blit: a texture lands 1:1 at its origin in the target, clipped at the target's
/// edge, and nothing else in the target changes.
#[test]
fn blit_copies_a_texture_one_to_one_at_its_origin_clipped_to_the_target() {
    use vrcsim::render::blit::Blit;
    let ctx = context();
    let format = wgpu::TextureFormat::Rgba8Unorm;
    let texture = |w: u32, h: u32, usage| test_texture(&ctx, (w, h), format, usage);
    // A 40 x 30 source whose every texel is distinct: (x, y, x ^ y, 255).
    let (sw, sh) = (40u32, 30u32);
    let source = texture(
        sw,
        sh,
        wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
    );
    let texel = |x: u32, y: u32| [x as u8, y as u8, (x ^ y) as u8 | 0x80, 255];
    let bytes: Vec<u8> = (0..sh).flat_map(|y| (0..sw).flat_map(move |x| texel(x, y))).collect();
    ctx.queue.write_texture(
        source.as_image_copy(),
        &bytes,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(4 * sw),
            rows_per_image: Some(sh),
        },
        source.size(),
    );
    // Into a 64 x 48 target at (37, 25): only 27 x 23 of it fits.
    let (tw, th, origin) = (64u32, 48u32, (37u32, 25u32));
    let target = texture(
        tw,
        th,
        wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
    );
    let view = target.create_view(&wgpu::TextureViewDescriptor::default());
    let clear = [10u8, 20, 30, 255];
    let blit = Blit::new(&ctx.device, format);
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    {
        let to_f = |b: u8| f64::from(b) / 255.0;
        let colour = wgpu::Color {
            r: to_f(clear[0]),
            g: to_f(clear[1]),
            b: to_f(clear[2]),
            a: 1.0,
        };
        let mut pass = vrcsim::render::begin_clear_pass(&mut encoder, &view, colour, "blit test");
        let bound = blit.source(
            &ctx.device,
            &source.create_view(&wgpu::TextureViewDescriptor::default()),
        );
        blit.draw(&ctx.queue, &mut pass, &bound, origin, (tw, th));
    }
    let (data, row) = read_back(&ctx, encoder, &target);
    let mut wrong = Vec::new();
    for y in 0..th {
        for x in 0..tw {
            let i = (y * row + x * 4) as usize;
            let got = [data[i], data[i + 1], data[i + 2], data[i + 3]];
            let inside = x >= origin.0 && y >= origin.1;
            let want = if inside {
                texel(x - origin.0, y - origin.1)
            } else {
                clear
            };
            if got != want {
                wrong.push((x, y, got, want));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "{} of {} pixels wrong, first {:?}",
        wrong.len(),
        tw * th,
        &wrong[..wrong.len().min(5)]
    );
    ctx.check().expect("no GPU errors");
}

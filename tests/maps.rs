//! Image maps (`[map] image`, a map_server YAML + image pair): occupied pixels become obstacles where
//! map_server puts them (origin, resolution, the image's rows counted down from the top, the yaw), the
//! built-in maps load and run, and bad images are refused with exit 2 and a message that names the file.

use std::path::Path;
use std::process::Command;
use vrcsim::sim::World;
use vrcsim::sim::catalog::load_with_overrides;
use vrcsim::sim::scenario::Scenario;

/// A team far from the test images' pixels (which lie within a few metres of the origin).
const TEAM: &str = "[[teams]]\nleader = [40.0, 40.0, 0.0]\nfollowers = [[38.5, 40.9, 0.0], [38.5, 39.1, 0.0]]\npath = [[45.0, 40.0]]\n";

/// A grey PGM (P5) of `rows` written top row first, `#` black (occupied), `.` white, `?` mid-grey.
fn pgm(rows: &[&str]) -> Vec<u8> {
    let mut out = format!("P5\n{} {}\n255\n", rows[0].len(), rows.len()).into_bytes();
    for r in rows {
        out.extend(r.bytes().map(|c| match c {
            b'#' => 0u8,
            b'?' => 128,
            _ => 255,
        }));
    }
    out
}

/// A file's name and bytes.
type File<'a> = (&'a str, &'a [u8]);

/// Writes `files` and `scenario.toml` into a fresh folder and returns it.
fn folder(files: &[File], scenario: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("a temporary folder");
    for (name, bytes) in files {
        std::fs::write(dir.path().join(name), bytes).expect("writable");
    }
    std::fs::write(dir.path().join("scenario.toml"), format!("{scenario}\n{TEAM}")).expect("writable");
    dir
}

fn load(dir: &Path) -> Result<Scenario, String> {
    let path = dir.join("scenario.toml");
    load_with_overrides(path.to_str().expect("a UTF-8 path"), &[]).map_err(|e| e.to_string())
}

const IMAGE: &[&str] = &["#...", "....", ".?.#"];

/// Whether the world's obstacles (the map's) hold `p`, with a tolerance-free probe a little inside.
fn occupied_at(w: &World, x: f64, y: f64) -> bool {
    w.obstacles.contains(glam::DVec2::new(x, y))
}

#[test]
fn occupied_pixels_are_obstacles_at_map_server_positions() {
    let dir = folder(
        &[("m.pgm", &pgm(IMAGE))],
        "[map]\nimage = \"m.pgm\"\nresolution = 0.5\norigin = [2.0, -1.0, 0.0]",
    );
    let s = load(dir.path()).expect("the map loads");
    let w = World::new(s).expect("it builds");
    // Two black pixels; the grey one (occupancy 0.5) is unknown, free space for the robots.
    assert_eq!(w.obstacles.shapes.len(), 2);
    assert!(w.obstacles.is_map_cell(0));
    // Pixel (0, 0), the image's top-left, is the map's highest row (row 2 of 3): x in [2, 2.5], y in
    // [-1 + 2 * 0.5, -1 + 3 * 0.5] = [0, 0.5].
    let top_left = &w.obstacles.shapes[1];
    assert_eq!(
        (top_left.min.x, top_left.min.y, top_left.max.x, top_left.max.y),
        (2.0, 0.0, 2.5, 0.5)
    );
    // Pixel (3, 2), the bottom-right, is row 0: x in [3.5, 4], y in [-1, -0.5].
    let bottom_right = &w.obstacles.shapes[0];
    assert_eq!(
        (
            bottom_right.min.x,
            bottom_right.min.y,
            bottom_right.max.x,
            bottom_right.max.y
        ),
        (3.5, -1.0, 4.0, -0.5)
    );
    assert!(occupied_at(&w, 2.25, 0.25) && occupied_at(&w, 3.75, -0.75));
    assert!(!occupied_at(&w, 2.25, -0.75), "the bottom-left pixel is free");
    assert!(!occupied_at(&w, 2.75, -0.75), "the grey pixel is unknown: free");
    assert!(!occupied_at(&w, 2.6, 0.25) && !occupied_at(&w, 1.9, 0.25));
    // The map's distance queries see the cells: 1 m left of the top-left pixel's centre is 0.75 m off.
    let (k, d) = w.obstacles.nearest(glam::DVec2::new(1.25, 0.25)).expect("obstacles");
    assert_eq!(k, 1);
    assert!((d - 0.75).abs() < 1e-12, "{d}");
    // The drawn map is the image's extent.
    let (min, max) = w.scenario.map.as_ref().and_then(|m| m.bounds()).expect("bounds");
    assert_eq!((min, max), ([2.0, -1.0], [4.0, 0.5]));
}

#[test]
fn a_yaml_pair_reads_negate_raw_mode_and_yaw_relative_to_itself() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    std::fs::create_dir(dir.path().join("maps")).expect("writable");
    // Negated: white is occupied.
    std::fs::write(dir.path().join("maps/m.pgm"), pgm(&["#.", "##"])).expect("writable");
    std::fs::write(
        dir.path().join("maps/m.yaml"),
        "image: m.pgm\nresolution: 1.0\norigin: [10.0, 20.0, 1.5707963267948966]\nnegate: 1\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
    )
    .expect("writable");
    std::fs::write(
        dir.path().join("scenario.toml"),
        format!("[map]\nyaml = \"maps/m.yaml\"\n{TEAM}"),
    )
    .expect("writable");
    let w = World::new(load(dir.path()).expect("the pair loads")).expect("it builds");
    // The one white pixel is image (1, 0): map column 1, row 1. Turned a quarter about the origin, the
    // map's x axis is the world's y: cell (1, 1) spans world x in [10 - 2, 10 - 1], y in [20 + 1, 20 + 2].
    assert_eq!(w.obstacles.shapes.len(), 1);
    assert!(occupied_at(&w, 8.5, 21.5));
    assert!(!occupied_at(&w, 9.5, 21.5) && !occupied_at(&w, 8.5, 20.5) && !occupied_at(&w, 11.5, 21.5));
}

#[test]
fn the_built_in_maps_load_and_shrink_through_the_doorway() {
    let maze = Scenario::load("maze").expect("the maze loads");
    let m = maze.map_image().expect("an image map");
    assert_eq!((m.width, m.height, m.params.resolution), (1000, 1000, 0.05));
    let (min, max) = maze.map.as_ref().and_then(|m| m.bounds()).expect("bounds");
    assert_eq!((min, max), ([0.0, 0.0], [50.0, 50.0]));
    let mut w = World::new(Scenario::load("office").expect("the office loads")).expect("it builds");
    w.run_to_end();
    assert!(w.stop.is_none() || w.stats.collisions_robot_obstacle == 0);
    assert_eq!(w.stats.collisions_robot_obstacle + w.stats.collisions_robot_robot, 0);
    assert!(w.stats.a_min_reached < 0.7, "a never shrank: {}", w.stats.a_min_reached);
}

#[test]
fn a_set_override_keeps_the_image_and_a_start_in_a_wall_is_refused() {
    let base = Scenario::load("office").expect("the office loads");
    let s = vrcsim::sim::scenario::apply_overrides(&base, &["formation.a=0.8".to_owned()], "t").expect("applies");
    s.validate("t").expect("the map is still read");
    let e = load_with_overrides("office", &["teams.0.leader.1=0.1".to_owned()])
        .expect_err("the leader starts in the outer wall")
        .to_string();
    assert!(
        e.contains("teams[0].leader") && e.contains("map image's occupied cells"),
        "{e}"
    );
}

fn vrcsim_run(dir: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_vrcsim"))
        .args(["run", "--json", "--scenario"])
        .arg(dir.join("scenario.toml"))
        .output()
        .expect("vrcsim runs")
}

/// A PNG file claiming `width` x `height` pixels with an empty image data chunk: a few dozen bytes.
fn png_header(width: u32, height: u32) -> Vec<u8> {
    fn crc32(bytes: &[u8]) -> u32 {
        let mut c = !0u32;
        for &b in bytes {
            c ^= u32::from(b);
            for _ in 0..8 {
                c = if c & 1 == 1 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
            }
        }
        !c
    }
    let mut ihdr = b"IHDR".to_vec();
    ihdr.extend(width.to_be_bytes());
    ihdr.extend(height.to_be_bytes());
    ihdr.extend([8, 0, 0, 0, 0]);
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    for chunk in [ihdr, b"IDAT".to_vec(), b"IEND".to_vec()] {
        out.extend((chunk.len() as u32 - 4).to_be_bytes());
        out.extend(&chunk);
        out.extend(crc32(&chunk).to_be_bytes());
    }
    out
}

#[test]
fn bad_images_exit_2_naming_the_file_and_the_problem() {
    let map = "[map]\nimage = \"m.png\"\nresolution = 0.05";
    let huge = png_header(100_000, 100_000);
    let cases: [(&str, &[File], &str); 5] = [
        ("missing", &[], "cannot read map image"),
        (
            "not an image",
            &[("m.png", b"this is text, not a picture\n")],
            "not an image vrcsim reads",
        ),
        ("empty", &[("m.png", b"")], "empty file"),
        ("too many pixels", &[("m.png", &huge)], "100000 x 100000 pixels"),
        ("truncated", &[("m.png", &huge[..20])], "not an image vrcsim reads"),
    ];
    for (what, files, expected) in cases {
        let dir = folder(files, map);
        let out = vrcsim_run(dir.path());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{what}: {err}");
        assert!(out.stdout.is_empty(), "{what}: no output on a refusal");
        assert!(err.contains("map.image") && err.contains(expected), "{what}: {err}");
        assert!(!err.contains("panicked"), "{what}: {err}");
    }
    // A 100 MB file is refused by its size, before a byte of it is read.
    let dir = folder(&[], map);
    let big = std::fs::File::create(dir.path().join("m.png")).expect("writable");
    big.set_len(100 * 1024 * 1024).expect("a sparse file");
    let out = vrcsim_run(dir.path());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("104857600 bytes") && err.contains("at most 33554432"),
        "{err}"
    );
    // Keys: a resolution is needed, and a YAML file's keys are not repeated in the scenario.
    for (toml, expected) in [
        ("[map]\nimage = \"m.png\"", "map.resolution"),
        ("[map]\nyaml = \"m.yaml\"\nresolution = 0.1", "map.resolution"),
        (
            "[map]\nimage = \"m.png\"\nresolution = 0.1\nfree_thresh = 0.9",
            "above occupied_thresh",
        ),
        ("[map]\nresolution = 0.1", "without `image`"),
    ] {
        let dir = folder(&[], toml);
        let out = vrcsim_run(dir.path());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{toml}: {err}");
        assert!(err.contains(expected), "{toml}: {err}");
    }
}

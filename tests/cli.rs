//! The command-line contract: exit codes, messages, `--json`, `--csv`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn vrcsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vrcsim"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vrcsim-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

const GOOD: &str = r#"
name = "tiny"
duration = 5
[[teams]]
leader = [0.0, 0.0, 0.0]
followers = [[-1.5, 0.9, 0.0], [-1.5, -0.9, 0.0]]
path = [[3.0, 0.0]]
[[obstacles]]
shape = "polygon"
points = [[1.0, 2.0], [2.0, 2.0], [2.0, 3.0]]
"#;

#[test]
fn scenarios_lists_every_builtin() {
    let out = vrcsim(&["scenarios"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for name in [
        "paper-fig7",
        "paper-fig11",
        "paper-experiment",
        "u-turn",
        "narrow-gap",
        "swarm-8",
    ] {
        assert!(
            text.lines().any(|l| l.starts_with(name)),
            "{name} missing from:\n{text}"
        );
    }
}

#[test]
fn json_is_one_object_with_every_key() {
    let out = vrcsim(&["run", "--scenario", "paper-fig11", "--duration", "3", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.trim().lines().count(), 1, "exactly one line of JSON");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let obj = v.as_object().unwrap();
    for key in [
        "scenario",
        "seed",
        "robots",
        "steps",
        "dt_s",
        "sim_time_s",
        "stop_reason",
        "reached_goal",
        "elapsed_s",
        "collisions_robot_robot",
        "collisions_robot_obstacle",
        "min_separation_m",
        "min_clearance_m",
        "formed_at_s",
        "formation_error_rms_m",
        "formation_error_max_m",
        "a_nominal_m",
        "a_min_reached_m",
        "a_final_m",
        "leader_follower_distance_final_m",
        "switch_events",
        "follower_path_length_m",
        "wall_time_s",
        "steps_per_second",
    ] {
        assert!(obj.contains_key(key), "missing key {key}");
    }
    assert_eq!(obj["scenario"], "paper-fig11");
    assert_eq!(obj["robots"], 3);
    assert_eq!(obj["steps"], 300);
    assert_eq!(obj["stop_reason"], "duration");
    assert_eq!(obj["leader_follower_distance_final_m"].as_array().unwrap().len(), 2);
}

#[test]
fn csv_is_deterministic_per_seed_and_has_a_header() {
    let dir = tmp("csv");
    let run = |seed: &str, file: &str| {
        let path = dir.join(file);
        let out = vrcsim(&[
            "run",
            "--scenario",
            "u-turn",
            "--duration",
            "4",
            "--seed",
            seed,
            "--csv",
            path.to_str().unwrap(),
            "--json",
        ]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let mut summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let obj = summary.as_object_mut().unwrap();
        obj.remove("wall_time_s");
        obj.remove("steps_per_second");
        (std::fs::read_to_string(path).unwrap(), summary)
    };
    let (a, sa) = run("9", "a.csv");
    let (b, sb) = run("9", "b.csv");
    let (c, _) = run("10", "c.csv");
    assert_eq!(a, b, "same seed, same bytes");
    assert_eq!(sa, sb, "same seed, same summary");
    assert_ne!(a, c, "another seed changes the noise");
    let header = a.lines().next().unwrap();
    assert!(header.starts_with("t,r0_x,r0_y,r0_theta,r0_x_est"), "{header}");
    assert_eq!(a.lines().count(), 402, "header + t = 0 + 400 steps");
    let no_tmp = std::fs::read_dir(&dir)
        .unwrap()
        .all(|e| !e.unwrap().file_name().to_string_lossy().ends_with(".tmp"));
    assert!(no_tmp, "temporary files left behind");
}

#[test]
fn scan_csv_records_the_leaders_scans_and_needs_a_lidar() {
    let dir = tmp("scan-csv");
    let path = dir.join("scans.csv");
    let p = path.to_str().unwrap();
    let out = vrcsim(&[
        "run",
        "--scenario",
        "paper-fig11",
        "--duration",
        "1",
        "--set",
        "sensing.model=lidar",
        "--scan-csv",
        p,
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,team,beam,angle_rad,range_m"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // Scans at t = 0, 0.1, ..., 0.9 s of 360 beams, one team.
    assert_eq!(rows.len(), 10 * 360, "{}", &text[..200.min(text.len())]);
    assert!(rows.iter().all(|r| r.len() == 5 && r[1] == "0"));
    let hits = rows.iter().filter(|r| !r[4].is_empty()).count();
    assert!(hits > 0, "paper-fig11's walls are within 4 m of the leader");
    for r in rows.iter().filter(|r| !r[4].is_empty()) {
        let range: f64 = r[4].parse().unwrap();
        assert!((0.0..=4.0).contains(&range), "{r:?}");
    }
    // Without a lidar there is nothing to record: exit 2, saying what to set, no file written.
    let none = dir.join("none.csv");
    let out = vrcsim(&["run", "--scenario", "paper-fig11", "--scan-csv", none.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("sensing.model=lidar"), "{err}");
    assert!(!none.exists());
}

/// Every malformed input exits 2 with a message naming the problem, and never panics.
#[test]
fn malformed_inputs_exit_2_with_a_clear_message() {
    let dir = tmp("bad");
    let good = write(&dir, "good.toml", GOOD);
    let cases: Vec<(&str, Vec<String>, &str)> = vec![
        (
            "syntax error",
            vec![write(&dir, "syntax.toml", "name = \"x\n[[teams]")],
            "syntax.toml",
        ),
        (
            "unknown key",
            vec![write(
                &dir,
                "unknown.toml",
                &GOOD.replace("duration = 5", "duraton = 5"),
            )],
            "unknown field `duraton`",
        ),
        (
            "wrong type",
            vec![write(
                &dir,
                "type.toml",
                &GOOD.replace("duration = 5", "duration = \"long\""),
            )],
            "duration",
        ),
        (
            "negative a",
            vec![good.clone(), "--set".into(), "formation.a=-1".into()],
            "formation.a",
        ),
        (
            "NaN",
            vec![write(
                &dir,
                "nan.toml",
                &GOOD.replace("duration = 5", "duration = 5\n[formation]\na = nan"),
            )],
            "not a finite number",
        ),
        (
            "empty polygon",
            vec![write(
                &dir,
                "empty.toml",
                &GOOD.replace("points = [[1.0, 2.0], [2.0, 2.0], [2.0, 3.0]]", "points = []"),
            )],
            "at least 3 vertices",
        ),
        (
            "missing file",
            vec![dir.join("nope.toml").to_string_lossy().into_owned()],
            "nope.toml",
        ),
        (
            "unknown built-in",
            vec!["paper-fig99".into()],
            "unknown scenario `paper-fig99`",
        ),
        (
            "bad --set path",
            vec![good.clone(), "--set".into(), "formation.size=1".into()],
            "unknown field `size`",
        ),
        (
            "bad --set value",
            vec![good.clone(), "--set".into(), "formation.switching=sideways".into()],
            "sideways",
        ),
        (
            "robot inside obstacle",
            vec![write(
                &dir,
                "inside.toml",
                &GOOD.replace("leader = [0.0, 0.0, 0.0]", "leader = [1.8, 2.2, 0.0]"),
            )],
            "inside obstacles[0]",
        ),
        (
            "robots overlapping",
            vec![write(
                &dir,
                "overlap.toml",
                &GOOD.replace("[-1.5, -0.9, 0.0]]", "[-1.5, 0.95, 0.0]]"),
            )],
            "overlaps",
        ),
        (
            "self-intersecting polygon",
            vec![write(
                &dir,
                "bowtie.toml",
                &GOOD.replace(
                    "points = [[1.0, 2.0], [2.0, 2.0], [2.0, 3.0]]",
                    "points = [[1.0, 2.0], [2.0, 3.0], [2.0, 2.0], [1.0, 3.0]]",
                ),
            )],
            "intersects itself",
        ),
        (
            "dt out of range",
            vec![good.clone(), "--set".into(), "dt=0.5".into()],
            "valid range is (0, 0.1]",
        ),
    ];
    for (what, args, needle) in cases {
        let mut full = vec!["run".to_owned(), "--scenario".to_owned()];
        full.extend(args);
        let refs: Vec<&str> = full.iter().map(String::as_str).collect();
        let out = vrcsim(&refs);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{what}: expected exit 2, stderr: {err}");
        assert!(
            err.contains(needle),
            "{what}: message must mention `{needle}`, got: {err}"
        );
        assert!(!err.contains("panicked"), "{what}: panicked: {err}");
        assert!(out.stdout.is_empty(), "{what}: nothing on stdout");
    }
}

#[test]
fn unwritable_csv_target_fails_before_running() {
    let dir = tmp("unwritable");
    let missing = dir.join("no/such/dir/out.csv");
    let out = vrcsim(&["run", "--scenario", "u-turn", "--csv", missing.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("does not exist"));
    let out = vrcsim(&["run", "--scenario", "u-turn", "--csv", dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("is a directory"));
}

#[test]
fn bad_usage_exits_2() {
    let out = vrcsim(&["run"]);
    assert_eq!(out.status.code(), Some(2));
    let out = vrcsim(&["frobnicate"]);
    assert_eq!(out.status.code(), Some(2));
    let out = vrcsim(&["run", "--scenario", "u-turn", "--duration", "abc"]);
    assert_eq!(out.status.code(), Some(2));
}

/// No frame is not a run to render: refused before anything is written.
#[cfg(feature = "gpu")]
#[test]
fn render_refuses_zero_frames_before_writing_anything() {
    let dir = tmp("frames0");
    let frames = dir.join("frames");
    let out = vrcsim(&[
        "render",
        "--scenario",
        "u-turn",
        "--frames",
        "0",
        "--out",
        frames.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--frames"));
    assert!(!frames.exists(), "nothing written");
}

#[cfg(feature = "gpu")]
#[test]
fn render_writes_numbered_frames_and_refuses_a_file_as_output() {
    let dir = tmp("render");
    let out = dir.join("frames");
    let o = out.to_str().unwrap();
    let res = vrcsim(&[
        "render",
        "--scenario",
        "u-turn",
        "--out",
        o,
        "--size",
        "64x48",
        "--frames",
        "3",
        "--every",
        "10",
    ]);
    assert!(res.status.success(), "{}", String::from_utf8_lossy(&res.stderr));
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["frame_00000.png", "frame_00001.png", "frame_00002.png"]);
    let file = write(&dir, "not-a-dir", "x");
    let res = vrcsim(&["render", "--scenario", "u-turn", "--out", &file, "--frames", "1"]);
    assert_eq!(res.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&res.stderr).contains("not a directory"));
    let res = vrcsim(&["render", "--scenario", "u-turn", "--out", o, "--size", "big"]);
    assert_eq!(res.status.code(), Some(2));
}

#[cfg(feature = "gpu")]
#[test]
fn render_without_an_adapter_exits_1_and_says_what_to_install() {
    let dir = tmp("noadapter");
    let out = dir.join("frames");
    let res = Command::new(env!("CARGO_BIN_EXE_vrcsim"))
        .args([
            "render",
            "--scenario",
            "u-turn",
            "--frames",
            "1",
            "--out",
            out.to_str().unwrap(),
        ])
        .env("WGPU_BACKEND", "metal")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&res.stderr);
    assert_eq!(res.status.code(), Some(1), "{err}");
    assert!(
        err.contains("no GPU adapter") && err.contains("mesa-vulkan-drivers"),
        "{err}"
    );
    assert!(!err.contains("panicked"));
    assert!(!out.exists(), "no output folder is left behind");
}

#[cfg(feature = "gpu")]
#[test]
fn render_gif_writes_one_looping_gif_and_refuses_bad_targets() {
    let dir = tmp("gif");
    let gif = dir.join("run.gif");
    let g = gif.to_str().unwrap();
    let args = [
        "render",
        "--scenario",
        "u-turn",
        "--gif",
        g,
        "--size",
        "160x120",
        "--frames",
        "4",
        "--every",
        "50",
    ];
    let res = vrcsim(&args);
    assert!(res.status.success(), "{}", String::from_utf8_lossy(&res.stderr));
    let bytes = std::fs::read(&gif).unwrap();
    assert_eq!(&bytes[..6], b"GIF89a");
    assert_eq!(u16::from_le_bytes([bytes[6], bytes[7]]), 160);
    assert_eq!(u16::from_le_bytes([bytes[8], bytes[9]]), 120);
    // NETSCAPE2.0 application extension: the animation loops.
    assert!(bytes.windows(11).any(|w| w == b"NETSCAPE2.0"));
    let frames = decode_gif(&bytes);
    assert_eq!(frames.len(), 4, "one GIF frame per frame rendered");
    // The same frames as PNGs: the GIF shows their pixels, the scene's colours exactly.
    let pngs = dir.join("pngs");
    let mut png_args = args.to_vec();
    png_args.splice(3..5, ["--out", pngs.to_str().unwrap()]);
    let res = vrcsim(&png_args);
    assert!(res.status.success(), "{}", String::from_utf8_lossy(&res.stderr));
    let opaque: Vec<[u8; 3]> = vrcsim::scene::palette::OPAQUE
        .iter()
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    let leader = vrcsim::scene::palette::LEADER;
    for (k, gif_frame) in frames.iter().enumerate() {
        let png = image::open(pngs.join(format!("frame_{k:05}.png"))).unwrap().to_rgba8();
        assert_eq!(gif_frame.len(), 160 * 120);
        let mut exact = 0;
        for (p, g) in png.pixels().zip(gif_frame) {
            let c = [p[0], p[1], p[2]];
            if opaque.contains(&c) {
                assert_eq!(&c, g, "frame {k}: a table colour is kept exact");
                exact += 1;
            }
            // The nearest entry is no farther than the nearest point of the palette's 5x5x5 cube: 32
            // off in each channel.
            let d2: i32 = (0..3).map(|ch| (i32::from(c[ch]) - i32::from(g[ch])).pow(2)).sum();
            assert!(d2 <= 3 * 32 * 32, "frame {k}: {c:?} shown as {g:?}");
        }
        assert!(
            exact > 160 * 120 / 2,
            "frame {k}: most pixels are table colours ({exact})"
        );
        let leader_px = gif_frame.iter().filter(|g| g[..] == leader[..3]).count();
        assert!(leader_px > 0, "frame {k}: the leader's colour is there, exact");
    }
    std::fs::remove_dir_all(&pngs).unwrap();
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "no temporary file is left: {names:?}");

    let missing = dir.join("no-such-folder").join("x.gif");
    let res = vrcsim(&["render", "--scenario", "u-turn", "--gif", missing.to_str().unwrap()]);
    assert_eq!(res.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&res.stderr).contains("does not exist"));
    let res = vrcsim(&["render", "--scenario", "u-turn", "--gif", dir.to_str().unwrap()]);
    assert_eq!(res.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&res.stderr).contains("is a directory"));
    let res = vrcsim(&[
        "render",
        "--scenario",
        "u-turn",
        "--gif",
        g,
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(res.status.code(), Some(2), "--gif and --out conflict");
}

/// The frames of a GIF, composed as a viewer shows them (each frame drawn over the last, its
/// transparent pixels keeping what was there), as RGB pixels.
#[cfg(feature = "gpu")]
fn decode_gif(bytes: &[u8]) -> Vec<Vec<[u8; 3]>> {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::Indexed);
    let mut decoder = options.read_info(bytes).unwrap();
    let (w, h) = (usize::from(decoder.width()), usize::from(decoder.height()));
    let palette: Vec<[u8; 3]> = decoder
        .global_palette()
        .unwrap()
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    let mut canvas = vec![[0u8; 3]; w * h];
    let mut frames = Vec::new();
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        let (left, top, fw) = (
            usize::from(frame.left),
            usize::from(frame.top),
            usize::from(frame.width),
        );
        for (k, &index) in frame.buffer.iter().enumerate() {
            if Some(index) != frame.transparent {
                canvas[(top + k / fw) * w + left + k % fw] = palette[usize::from(index)];
            }
        }
        frames.push(canvas.clone());
    }
    frames
}

#[cfg(feature = "gpu")]
#[test]
fn an_output_flag_and_its_file_extension_must_agree() {
    let dir = tmp("ext");
    for (flag, name, expect) in [
        ("--gif", "run.mp4", "must end in .gif (for an MP4 use --video)"),
        ("--gif", "run.png", "must end in .gif"),
        ("--video", "run.gif", "must end in .mp4 (for a GIF use --gif)"),
        ("--video", "run.mkv", "must end in .mp4"),
    ] {
        let path = dir.join(name);
        let out = vrcsim(&[
            "render",
            "--scenario",
            "u-turn",
            flag,
            path.to_str().unwrap(),
            "--frames",
            "1",
        ]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flag} {name}: {err}");
        assert!(err.contains(expect), "{flag} {name}: {err}");
    }
    let out = vrcsim(&[
        "render",
        "--scenario",
        "u-turn",
        "--fps",
        "10",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2), "--fps needs --gif or --video");
    assert!(names_in(&dir).is_empty(), "nothing written: {:?}", names_in(&dir));
}

#[cfg(feature = "gpu")]
#[test]
fn video_without_ffmpeg_exits_1_naming_the_package_before_rendering() {
    let dir = tmp("noffmpeg");
    let empty = dir.join("empty-path");
    std::fs::create_dir(&empty).unwrap();
    let video = dir.join("run.mp4");
    let out = Command::new(env!("CARGO_BIN_EXE_vrcsim"))
        .args([
            "render",
            "--scenario",
            "u-turn",
            "--frames",
            "2",
            "--video",
            video.to_str().unwrap(),
        ])
        .env("PATH", &empty)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("ffmpeg") && err.contains("apt-get install ffmpeg"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(names_in(&dir), ["empty-path"], "no video or temporary written");
}

#[cfg(feature = "gpu")]
#[test]
fn figures_switching_study_prints_a_row_per_scenario_and_mode() {
    let res = vrcsim(&["figures", "--switching-study"]);
    assert!(res.status.success(), "{}", String::from_utf8_lossy(&res.stderr));
    let text = String::from_utf8(res.stdout).unwrap();
    for scenario in ["paper-fig7", "u-turn"] {
        for mode in ["off", "paper", "optimal"] {
            let row = text
                .lines()
                .find(|l| l.starts_with(&format!("| {scenario} | {mode} |")))
                .unwrap_or_else(|| panic!("no row for {scenario} {mode} in:\n{text}"));
            let cells: Vec<&str> = row.trim_matches('|').split('|').map(str::trim).collect();
            assert_eq!(cells.len(), 9, "{row}");
            for c in &cells[2..] {
                assert!(c.parse::<f64>().is_ok(), "`{c}` in {row} is not a number");
            }
        }
    }
    let res = vrcsim(&["figures"]);
    assert_eq!(
        res.status.code(),
        Some(2),
        "--out is required without --switching-study"
    );
}

fn names_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn a_full_csv_target_is_a_clear_error_and_leaves_no_partial_file() {
    // A 64 KiB file-size limit stands in for a full disk: the write fails with EFBIG part-way through.
    // SIGXFSZ is ignored (ignored signals survive exec), so the write returns an error instead of killing.
    let dir = tmp("full");
    let csv = dir.join("out.csv");
    let script = format!(
        "trap '' XFSZ; ulimit -f 128; exec '{}' run --scenario u-turn --csv '{}'",
        env!("CARGO_BIN_EXE_vrcsim"),
        csv.display()
    );
    let out = Command::new("sh").args(["-c", &script]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("out.csv") && err.contains("too large"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(out.stdout.is_empty(), "no summary after a failed write");
    assert!(names_in(&dir).is_empty(), "left behind: {:?}", names_in(&dir));
}

#[test]
fn a_csv_target_under_a_file_is_refused_before_running() {
    let dir = tmp("under-file");
    let file = write(&dir, "plain", "x");
    let out = vrcsim(&["run", "--scenario", "u-turn", "--csv", &format!("{file}/out.csv")]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("is not a folder"), "{err}");
    assert_eq!(names_in(&dir), ["plain"]);
}

#[test]
fn oversized_inputs_are_refused_with_the_limit() {
    let dir = tmp("limits");
    // Over 16 MB: refused from its size, before it is read.
    let big = dir.join("big.toml");
    let f = std::fs::File::create(&big).unwrap();
    f.set_len(16 * 1024 * 1024 + 1).unwrap();
    // More than 10000 robots.
    let followers: Vec<String> = (0..10_000)
        .map(|k| format!("[{}.0, {}.0, 0.0]", k % 100, 1 + k / 100))
        .collect();
    let many = format!(
        "[[teams]]\nleader = [0.0, -5.0, 0.0]\nfollowers = [{}]\npath = [[1.0, -5.0]]\n",
        followers.join(", ")
    );
    // More than 100000 polygon vertices (30 polygons of 3400 vertices on circles, far from the robots).
    let mut verts = String::new();
    for o in 0..30 {
        let pts: Vec<String> = (0..3400)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 3400.0;
                format!("[{:.6}, {:.6}]", 100.0 + 3.0 * o as f64 + a.cos(), 100.0 + a.sin())
            })
            .collect();
        verts.push_str(&format!(
            "[[obstacles]]\nshape = \"polygon\"\npoints = [{}]\n",
            pts.join(", ")
        ));
    }
    let inf = GOOD.replace("path = [[3.0, 0.0]]", "path = [[3.0, inf]]");
    let cases = [
        (
            "over 16 MB",
            big.to_string_lossy().into_owned(),
            "limited to 16777216 bytes",
        ),
        ("10001 robots", write(&dir, "many.toml", &many), "at most 10000"),
        (
            "100000 vertices",
            write(&dir, "verts.toml", &format!("{GOOD}{verts}")),
            "at most 100000",
        ),
        ("infinite path point", write(&dir, "inf.toml", &inf), "teams[0].path[0]"),
    ];
    for (what, path, needle) in cases {
        let out = vrcsim(&["run", "--scenario", &path]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{what}: {err}");
        assert!(
            err.contains(needle),
            "{what}: message must mention `{needle}`, got: {err}"
        );
        assert!(!err.contains("panicked"), "{what}: {err}");
    }
}

#[test]
fn study_turns_small_prints_json_runs_rows_and_targets_and_checks_them() {
    let out = vrcsim(&["study", "turns", "--small", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON value");
    let runs = v["runs"].as_array().unwrap();
    // 5 angles x 2 follower counts x 2 sides x 1 seed x 4 modes.
    assert_eq!(runs.len(), 80);
    for key in [
        "angle_deg",
        "side",
        "followers",
        "seed",
        "mode",
        "reform_s",
        "slot_error_max_m",
        "heading_error_max_rad",
        "min_separation_m",
        "follower_path_m",
        "collisions",
        "switches",
        "reached_goal",
    ] {
        assert!(runs[0].get(key).is_some(), "runs lack {key}");
    }
    assert_eq!(v["rows"].as_array().unwrap().len(), 40);
    let checks = v["targets"]["checks"].as_array().unwrap();
    assert!(checks.len() >= 40, "{} checks", checks.len());
    let passed = checks.iter().all(|c| c["passed"] == true);
    // --check exits 1 exactly when a target is missed, and names each miss.
    let out = vrcsim(&["study", "turns", "--small", "--check"]);
    assert_eq!(out.status.code(), Some(if passed { 0 } else { 1 }));
    let missed = checks.iter().filter(|c| c["passed"] == false).count();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.matches("MISSED").count(), missed, "{stderr}");
}

#[test]
fn study_turns_case_prints_a_scenario_run_takes_and_rejects_a_bad_case() {
    let dir = tmp("study-case");
    let out = vrcsim(&["study", "turns", "--case", "150,right,3,2"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let path = write(&dir, "case.toml", &String::from_utf8(out.stdout).unwrap());
    let run = vrcsim(&["run", "--scenario", &path, "--duration", "2", "--json"]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let v: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(v["robots"], 4);
    assert_eq!(v["seed"], 2);
    for (bad, says) in [
        ("150,up,2,1", "neither left nor right"),
        ("190,left,2,1", "outside (0, 180]"),
        ("150,left,9,1", "outside 1-8"),
        ("150,left,2", "ANGLE,SIDE,FOLLOWERS,SEED"),
    ] {
        let out = vrcsim(&["study", "turns", "--case", bad]);
        assert_eq!(out.status.code(), Some(2), "{bad}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(says) && err.contains("--case"), "{bad}: {err}");
    }
}

#[test]
fn study_turns_sweeps_the_angles_followers_seeds_and_overrides_it_is_given() {
    let out = vrcsim(&[
        "study",
        "turns",
        "--angles",
        "100,170",
        "--followers",
        "6",
        "--seeds",
        "4",
        "--set",
        "formation.a=1.2",
        "--json",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON value");
    let runs = v["runs"].as_array().unwrap();
    // 2 angles x 1 follower count x 2 sides x 1 seed x 4 modes.
    assert_eq!(runs.len(), 16);
    assert!(runs.iter().all(|r| r["followers"] == 6 && r["seed"] == 4));
    let angles: std::collections::BTreeSet<i64> =
        runs.iter().map(|r| r["angle_deg"].as_f64().unwrap() as i64).collect();
    assert_eq!(angles.into_iter().collect::<Vec<_>>(), [100, 170]);
    // The override reaches the case: its scenario holds the team at a = 1.2.
    let case = vrcsim(&["study", "turns", "--case", "100,left,6,4", "--set", "formation.a=1.2"]);
    assert!(case.status.success(), "{}", String::from_utf8_lossy(&case.stderr));
    assert!(String::from_utf8_lossy(&case.stdout).contains("a = 1.2"));
    for (args, says) in [
        (&["--angles", "0,90"][..], "--angles: 0 is outside (0, 180]"),
        (&["--angles", "ninety"][..], "ninety"),
        (&["--followers", "9"][..], "--followers: 9 is outside 1-8"),
        (&["--set", "seed=3"][..], "the turn study sets `seed`"),
        (
            &["--set", "formation.switching=off"][..],
            "the turn study sets `formation.switching`",
        ),
        (&["--set", "teams.0.leader.0=1"][..], "the turn study sets `teams`"),
        (&["--set", "formation.aa=1"][..], "unknown field `aa`"),
    ] {
        let mut all = vec!["study", "turns", "--small"];
        all.extend_from_slice(args);
        let out = vrcsim(&all);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}: nothing is printed");
    }
}

#[test]
fn study_methods_short_prints_every_method_on_every_scenario_and_checks_them() {
    let out = vrcsim(&["study", "methods", "--short", "--json", "--check"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON value");
    let runs = v["runs"].as_array().unwrap();
    // 6 scenarios x 1 seed x 3 built-in methods.
    assert_eq!(runs.len(), 18);
    for m in ["vrc", "l-psi", "consensus"] {
        assert_eq!(runs.iter().filter(|r| r["method"] == m).count(), 6, "{m}");
    }
    for key in [
        "scenario",
        "collisions",
        "min_separation_m",
        "formation_error_rms_m",
        "formation_error_max_m",
        "reform_s",
        "unformed_s",
        "follower_path_m",
        "elapsed_s",
    ] {
        assert!(runs[0].get(key).is_some(), "runs lack {key}");
    }
    assert!(runs.iter().all(|r| r["collisions"] == 0));
    assert_eq!(v["failures"].as_array().unwrap().len(), 0);
}

#[test]
fn an_unknown_formation_method_exits_2_naming_the_known_ones() {
    let out = vrcsim(&["run", "-s", "paper-fig7", "--set", "formation.method=nope", "--json"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("formation.method") && stderr.contains("l-psi"),
        "{stderr}"
    );
    assert!(out.stdout.is_empty());
    let out = vrcsim(&["safety", "--scenarios", "1", "--method", "nope"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("consensus"));
    let out = vrcsim(&["safety", "--scenarios", "3", "--method", "l-psi"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("by method: l-psi: 3 runs"));
}

/// A run's CSV rows as lists of fields, the header first.
fn csv_of(args: &[&str], path: &Path) -> Vec<Vec<String>> {
    let mut all = vec!["run"];
    all.extend_from_slice(args);
    all.extend(["--csv", path.to_str().unwrap()]);
    let out = vrcsim(&all);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect()
}

#[test]
fn the_long_csv_is_the_wide_csv_reshaped() {
    let dir = tmp("long");
    // Two teams (leaders and followers of each), so `team` and `role` are both tested.
    let run = ["--scenario", "two-teams", "--duration", "1.5", "--seed", "4"];
    let wide = csv_of(&run, &dir.join("wide.csv"));
    let mut long_args = run.to_vec();
    long_args.extend(["--csv-layout", "long"]);
    let long = csv_of(&long_args, &dir.join("long.csv"));
    let header = &wide[0];
    let robots = header.iter().filter(|c| c.ends_with("_x_est")).count();
    let teams = header.iter().filter(|c| c.ends_with("_vrc_x")).count();
    assert!(robots >= 4 && teams == 2, "{robots} robots, {teams} teams");
    let robot_cols: Vec<&str> = header[1..].iter().filter_map(|c| c.strip_prefix("r0_")).collect();
    let team_cols = ["a", "vrc_x", "vrc_y", "phi", "column"];
    let mut expected_header = vec!["t", "robot", "team", "role"];
    expected_header.extend(&robot_cols);
    let prefixed: Vec<String> = team_cols.iter().map(|c| format!("team_{c}")).collect();
    expected_header.extend(prefixed.iter().map(String::as_str));
    assert_eq!(long[0], expected_header);
    assert_eq!(long.len() - 1, (wide.len() - 1) * robots, "a row per step and robot");
    let col = |name: &str| {
        header
            .iter()
            .position(|c| c == name)
            .unwrap_or_else(|| panic!("{name}"))
    };
    let mut leaders = 0;
    for (step, row) in wide[1..].iter().enumerate() {
        for i in 0..robots {
            let got = &long[1 + step * robots + i];
            let slot = &row[col(&format!("r{i}_slot"))];
            // A leader has slot 0 and is the first robot of its team.
            let role = if slot == "0" { "leader" } else { "follower" };
            leaders += usize::from(role == "leader");
            assert_eq!(got[0], row[0], "t");
            assert_eq!(got[1], i.to_string(), "robot");
            assert_eq!(got[3], role, "role of robot {i}");
            let team = &got[2];
            for (k, c) in robot_cols.iter().enumerate() {
                assert_eq!(
                    got[4 + k],
                    row[col(&format!("r{i}_{c}"))],
                    "step {step}, robot {i}, {c}"
                );
            }
            for (k, c) in team_cols.iter().enumerate() {
                let v = &row[col(&format!("team{team}_{c}"))];
                assert_eq!(&got[4 + robot_cols.len() + k], v, "step {step}, robot {i}, team_{c}");
            }
        }
    }
    assert_eq!(leaders, 2 * (wide.len() - 1), "one leader per team and step");
}

#[test]
fn csv_every_keeps_t0_every_nth_step_and_the_last() {
    let dir = tmp("every");
    // u-turn for 4 s: 400 steps of 0.01 s, so rows for the steps 0..=400.
    let run = ["--scenario", "u-turn", "--duration", "4"];
    let full = csv_of(&run, &dir.join("full.csv"));
    assert_eq!(full.len(), 402);
    for (n, steps) in [
        ("30", (0..=390).step_by(30).chain([400]).collect::<Vec<usize>>()),
        ("100", vec![0, 100, 200, 300, 400]),
        ("1000", vec![0, 400]),
        ("1", (0..=400).collect()),
    ] {
        let mut args = run.to_vec();
        args.extend(["--csv-every", n]);
        let kept = csv_of(&args, &dir.join(format!("every{n}.csv")));
        assert_eq!(kept[0], full[0], "--csv-every {n}: the same header");
        let expected: Vec<&Vec<String>> = steps.iter().map(|&s| &full[1 + s]).collect();
        let got: Vec<&Vec<String>> = kept[1..].iter().collect();
        assert_eq!(got, expected, "--csv-every {n}");
    }
    let mut long = run.to_vec();
    long.extend(["--csv-every", "100", "--csv-layout", "long"]);
    let rows = csv_of(&long, &dir.join("long.csv"));
    let robots = full[0].iter().filter(|c| c.ends_with("_x_est")).count();
    assert_eq!(rows.len() - 1, 5 * robots, "--csv-every applies to the long layout too");
    for (args, what) in [
        (
            vec!["run", "--scenario", "u-turn", "--csv-every", "10"],
            "--csv-every needs --csv",
        ),
        (
            vec!["run", "--scenario", "u-turn", "--csv-layout", "long"],
            "--csv-layout needs --csv",
        ),
        (
            vec!["run", "--scenario", "u-turn", "--csv", "x.csv", "--csv-every", "0"],
            "0 is no rate",
        ),
        (
            vec!["run", "--scenario", "u-turn", "--csv", "x.csv", "--csv-layout", "tall"],
            "unknown layout",
        ),
    ] {
        let out = vrcsim(&args);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{what}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(!Path::new("x.csv").exists(), "{what}: nothing written");
    }
}

#[test]
fn mcap_holds_every_topic_with_the_right_counts_and_schemas() {
    let dir = tmp("mcap");
    let path = dir.join("run.mcap");
    // 4 s of 0.01 s steps; messages every 30 steps: steps 0, 30, ..., 390 and the last, 400.
    let out = vrcsim(&[
        "run",
        "--scenario",
        "u-turn",
        "--duration",
        "4",
        "--mcap",
        path.to_str().unwrap(),
        "--mcap-every",
        "30",
        "--json",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let mut counts = std::collections::BTreeMap::<String, usize>::new();
    let mut last = std::collections::BTreeMap::<String, serde_json::Value>::new();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        let schema = message.channel.schema.as_ref().unwrap();
        assert_eq!(schema.encoding, "jsonschema");
        assert_eq!(message.channel.message_encoding, "json");
        let schema_json: serde_json::Value = serde_json::from_slice(&schema.data).unwrap();
        assert_eq!(schema_json["type"], "object", "{}", schema.name);
        let expected_schema = match message.channel.topic.as_str() {
            "/map" | "/formation" => "foxglove.SceneUpdate",
            "/robots" => "foxglove.PosesInFrame",
            "/summary" => "vrcsim.Summary",
            other => panic!("unexpected topic {other}"),
        };
        assert_eq!(schema.name, expected_schema);
        *counts.entry(message.channel.topic.clone()).or_default() += 1;
        last.insert(
            message.channel.topic.clone(),
            serde_json::from_slice(&message.data).unwrap(),
        );
    }
    let expected: std::collections::BTreeMap<String, usize> =
        [("/map", 1), ("/robots", 15), ("/formation", 15), ("/summary", 15)]
            .into_iter()
            .map(|(t, n)| (t.to_owned(), n))
            .collect();
    assert_eq!(counts, expected);
    let robots = summary["robots"].as_u64().unwrap() as usize;
    assert_eq!(last["/robots"]["poses"].as_array().unwrap().len(), robots);
    assert_eq!(last["/robots"]["timestamp"]["sec"], 4);
    // The last /summary is the run's own summary, less the wall-clock keys.
    for (k, v) in summary.as_object().unwrap() {
        if k != "wall_time_s" && k != "steps_per_second" {
            assert_eq!(&last["/summary"][k], v, "/summary.{k}");
        }
    }
    assert!(last["/summary"].get("wall_time_s").is_none());
    let entities = last["/formation"]["entities"].as_array().unwrap();
    assert_eq!(entities[0]["id"], "robots");
    assert_eq!(entities[0]["cylinders"].as_array().unwrap().len(), robots);
    assert_eq!(entities[1]["id"], "team/0");
    assert_eq!(names_in(&dir), ["run.mcap"], "no temporary left");

    for name in ["run.json", "run"] {
        let bad = dir.join(name);
        let out = vrcsim(&["run", "--scenario", "u-turn", "--mcap", bad.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains("must end in .mcap"), "{err}");
    }
    assert_eq!(names_in(&dir), ["run.mcap"], "nothing written for a bad name");
}

#[test]
fn completions_are_printed_for_bash_zsh_and_fish() {
    for shell in ["bash", "zsh", "fish"] {
        let out = vrcsim(&["completions", shell]);
        assert!(out.status.success(), "{shell}");
        let script = String::from_utf8_lossy(&out.stdout);
        for word in ["vrcsim", "csv-layout", "render", "scenario"] {
            assert!(script.contains(word), "{shell} completion names {word}");
        }
    }
    let out = vrcsim(&["completions", "tcsh"]);
    assert_eq!(out.status.code(), Some(2));
}

/// A render on a machine with no display prints its one line and nothing else: no driver's complaint
/// about a missing Wayland runtime folder (Mesa's Vulkan device-select layer, see `src/main.rs`).
#[cfg(feature = "gpu")]
#[test]
fn a_headless_render_prints_only_its_summary_line() {
    let dir = tmp("quiet");
    let gif = dir.join("run.gif");
    let out = Command::new(env!("CARGO_BIN_EXE_vrcsim"))
        .args([
            "render",
            "--scenario",
            "u-turn",
            "--frames",
            "2",
            "--size",
            "64x48",
            "--gif",
        ])
        .arg(&gif)
        .env_remove("XDG_RUNTIME_DIR")
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("NODEVICE_SELECT")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(!err.contains("XDG_RUNTIME_DIR"), "{err}");
    // A debug build turns on wgpu's validation, whose EGL debug callback logs Mesa's attempt at a
    // hardware driver before llvmpipe ("DRI2: failed to load driver"); a release build has neither.
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| !(cfg!(debug_assertions) && l.contains(" wgpu_hal::")))
        .collect();
    assert_eq!(lines.len(), 1, "{err}");
    assert!(lines[0].starts_with("wrote 2 frames (64x48) to "), "{err}");
}

//! A run as an MCAP file for Foxglove (`vrcsim run --mcap FILE`): JSON messages on Foxglove's standard
//! schemas, which Foxglove reads from MCAP with schema encoding `jsonschema` and message encoding
//! `json`, so its 3D panel draws the run and its Plot panel plots the numbers with no extension.
//!
//! Topics (frame `world`, the scenario's x-y plane at z = 0; log times are simulated time from 0):
//! - `/map` (`foxglove.SceneUpdate`), once at t = 0, kept for the whole run: the obstacles (circles as
//!   flat cylinders, polygons as closed lines) and each team's path.
//! - `/robots` (`foxglove.PosesInFrame`): every robot's true pose, in robot order.
//! - `/formation` (`foxglove.SceneUpdate`): the robots as discs in their colours with a heading line,
//!   each team's formation polygon (the leader as its controllers see it, then the slots), its slots
//!   and its VRc.
//! - `/summary` (`vrcsim.Summary`): the `vrcsim run --json` summary of the run so far (without the
//!   wall-clock keys), a time series of its numbers.
//!
//! The schemas here describe the fields this module writes, under Foxglove's schema names, in the JSON
//! Schema form Foxglove documents for JSON messages (an object schema with internal `$ref`s).

use crate::scene::{self, Rgba, palette};
use crate::sim::World;
use crate::sim::telemetry::Summary;
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::io::{Seek, Write};

/// Errors writing an MCAP file.
#[derive(Debug, thiserror::Error)]
pub enum McapError {
    #[error("writing MCAP: {0}")]
    Mcap(#[from] mcap::McapError),
    #[error("encoding a message as JSON: {0}")]
    Json(#[from] serde_json::Error),
}

/// The topics written, in the order their channels are declared.
pub const TOPICS: [&str; 4] = ["/map", "/robots", "/formation", "/summary"];

/// Heights in the 3D view, m: obstacles stand this tall, robots half of it.
const OBSTACLE_HEIGHT: f64 = 0.3;
/// Line width of the paths, polygons and headings, m (world units, so it scales with the map).
const LINE_M: f64 = 0.03;
/// Summary keys left out of `/summary`: wall-clock figures, which are not of the run.
const WALL_CLOCK_KEYS: [&str; 2] = ["wall_time_s", "steps_per_second"];
/// Summary keys whose value, when present, is text (the others are numbers, flags or lists of numbers).
const TEXT_KEYS: [&str; 3] = ["scenario", "stop_reason", "stop_detail"];

/// The steps between two frames of 1/30 s of simulated time, at least 1: the default rate of
/// `vrcsim render`'s frames and of the MCAP's messages.
pub fn steps_per_frame(dt: f64) -> u64 {
    (1.0 / (30.0 * dt)).round().max(1.0) as u64
}

/// Writes a run's messages to an MCAP file as the run goes: [`Recorder::record`] after each step kept,
/// then [`Recorder::finish`].
pub struct Recorder<W: Write + Seek> {
    writer: mcap::Writer<W>,
    /// Channel ids by [`TOPICS`] index.
    channels: [u16; 4],
    sequence: u32,
}

fn time(t: f64) -> Value {
    let ns = nanos(t);
    json!({ "sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000 })
}

fn nanos(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

fn color(c: Rgba) -> Value {
    let f = |v: u8| f64::from(v) / 255.0;
    json!({ "r": f(c[0]), "g": f(c[1]), "b": f(c[2]), "a": f(c[3]) })
}

fn point(x: f64, y: f64, z: f64) -> Value {
    json!({ "x": x, "y": y, "z": z })
}

/// A pose at (x, y, z) turned `theta` about +z.
fn pose(x: f64, y: f64, z: f64, theta: f64) -> Value {
    let (s, c) = (theta / 2.0).sin_cos();
    json!({ "position": point(x, y, z), "orientation": { "x": 0.0, "y": 0.0, "z": s, "w": c } })
}

fn identity() -> Value {
    pose(0.0, 0.0, 0.0, 0.0)
}

/// A `foxglove.LinePrimitive` through `points` (closed: a loop) at z = 0.
fn line(points: impl IntoIterator<Item = glam::DVec2>, closed: bool, c: Rgba) -> Value {
    let points: Vec<Value> = points.into_iter().map(|p| point(p.x, p.y, 0.0)).collect();
    json!({
        "type": if closed { 1 } else { 0 },
        "pose": identity(),
        "thickness": LINE_M,
        "scale_invariant": false,
        "points": points,
        "color": color(c),
        "colors": [],
        "indices": [],
    })
}

/// A flat `foxglove.CylinderPrimitive` of `radius` standing on the ground at (x, y).
fn disc(x: f64, y: f64, radius: f64, height: f64, c: Rgba) -> Value {
    json!({
        "pose": pose(x, y, height / 2.0, 0.0),
        "size": point(2.0 * radius, 2.0 * radius, height),
        "bottom_scale": 1.0,
        "top_scale": 1.0,
        "color": color(c),
    })
}

/// A `foxglove.SceneEntity` with the given primitives (`lines`, `cylinders`, `spheres`).
fn entity(t: f64, id: &str, primitives: &[(&str, Vec<Value>)]) -> Value {
    let mut e = json!({
        "timestamp": time(t),
        "frame_id": "world",
        "id": id,
        "lifetime": { "sec": 0, "nsec": 0 },
        "frame_locked": false,
        "metadata": [],
        "arrows": [], "cubes": [], "spheres": [], "cylinders": [], "lines": [], "triangles": [],
        "texts": [], "models": [],
    });
    for (kind, items) in primitives {
        e[*kind] = Value::Array(items.clone());
    }
    e
}

fn scene_update(entities: Vec<Value>) -> Value {
    json!({ "deletions": [], "entities": entities })
}

/// `/map`: obstacles and paths.
fn map_message(w: &World) -> Value {
    let mut outlines = Vec::new();
    let mut circles = Vec::new();
    for o in &w.obstacles.shapes {
        if let Some(points) = o.polygon() {
            outlines.push(line(points.iter().copied(), true, palette::OBSTACLE_EDGE));
        } else if let Some((c, r)) = o.circle() {
            circles.push(disc(c.x, c.y, r, OBSTACLE_HEIGHT, palette::OBSTACLE_FILL));
        }
    }
    let mut entities = vec![entity(0.0, "obstacles", &[("lines", outlines), ("cylinders", circles)])];
    for (j, t) in w.teams.iter().enumerate() {
        let path = line(t.path.points.iter().copied(), false, palette::PATH);
        entities.push(entity(0.0, &format!("path/{j}"), &[("lines", vec![path])]));
    }
    scene_update(entities)
}

/// `/robots`: every robot's true pose.
fn poses_message(w: &World) -> Value {
    let poses: Vec<Value> = w
        .robots
        .iter()
        .map(|r| pose(r.pose.x, r.pose.y, 0.0, r.pose.theta))
        .collect();
    json!({ "timestamp": time(w.time), "frame_id": "world", "poses": poses })
}

/// `/formation`: robots, and per team its polygon, slots and VRc.
fn formation_message(w: &World) -> Value {
    let radius = w.scenario.robot.radius;
    let bodies = w
        .robots
        .iter()
        .map(|r| {
            disc(
                r.pose.x,
                r.pose.y,
                radius,
                OBSTACLE_HEIGHT / 2.0,
                scene::robot_color(r.role),
            )
        })
        .collect();
    let headings = w
        .robots
        .iter()
        .map(|r| {
            let p = r.pose.pos();
            let tip = p + radius * 1.6 * glam::DVec2::new(r.pose.theta.cos(), r.pose.theta.sin());
            line([p, tip], false, palette::DETAIL)
        })
        .collect();
    let mut entities = vec![entity(w.time, "robots", &[("cylinders", bodies), ("lines", headings)])];
    for (j, t) in w.teams.iter().enumerate() {
        let polygon = std::iter::once(w.seen_pose(t.leader).pos()).chain(t.slots.iter().copied());
        let slots: Vec<Value> = t
            .followers
            .iter()
            .map(|&fi| {
                let f = &w.robots[fi];
                let s = t.slots[f.slot - 1];
                let c = palette::with_alpha(scene::robot_color(f.role), 200);
                json!({ "pose": pose(s.x, s.y, 0.0, 0.0), "size": point(radius, radius, radius), "color": color(c) })
            })
            .collect();
        let vrc = json!({
            "pose": pose(t.vrc.x, t.vrc.y, 0.0, 0.0),
            "size": point(radius / 2.0, radius / 2.0, radius / 2.0),
            "color": color(palette::VRC),
        });
        entities.push(entity(
            w.time,
            &format!("team/{j}"),
            &[
                ("lines", vec![line(polygon, true, palette::FORMATION)]),
                ("spheres", std::iter::once(vrc).chain(slots).collect()),
            ],
        ));
    }
    scene_update(entities)
}

/// `/summary`: the run's summary so far, its wall-clock keys removed.
fn summary_message(w: &World) -> Result<Value, McapError> {
    let mut v = serde_json::to_value(Summary::of(w, 0.0))?;
    let obj = v.as_object_mut().expect("a Summary serialises as an object");
    for key in WALL_CLOCK_KEYS {
        obj.remove(key);
    }
    obj.insert("t".to_owned(), json!(w.time));
    Ok(v)
}

/// The `vrcsim.Summary` schema: each key of `sample` typed by its value (a key that is null in the
/// sample is a number or null, or text or null for [`TEXT_KEYS`]).
fn summary_schema(sample: &Value) -> Value {
    let props: serde_json::Map<String, Value> = sample
        .as_object()
        .expect("a summary message is an object")
        .iter()
        .map(|(k, v)| {
            let ty = match v {
                Value::Null if TEXT_KEYS.contains(&k.as_str()) => json!({ "type": ["string", "null"] }),
                Value::Null | Value::Number(_) => json!({ "type": ["number", "null"] }),
                Value::Bool(_) => json!({ "type": "boolean" }),
                Value::String(_) => json!({ "type": "string" }),
                Value::Array(_) => json!({ "type": "array", "items": { "type": "number" } }),
                Value::Object(_) => json!({ "type": "object" }),
            };
            (k.clone(), ty)
        })
        .collect();
    json!({
        "title": "vrcsim.Summary",
        "description": "The `vrcsim run --json` summary of the run so far (docs/scenarios.md), and `t`, s",
        "type": "object",
        "properties": props,
    })
}

/// JSON Schema definitions shared by Foxglove's schemas, referenced as `#/$defs/NAME`.
fn defs() -> Value {
    let num = json!({ "type": "number" });
    let xyz = json!({ "type": "object", "properties": { "x": num, "y": num, "z": num } });
    let obj = |props: Value| json!({ "type": "object", "properties": props });
    let r = |name: &str| json!({ "$ref": format!("#/$defs/{name}") });
    let list = |name: &str| json!({ "type": "array", "items": r(name) });
    let int = json!({ "type": "integer" });
    json!({
        "Time": obj(json!({ "sec": int, "nsec": int })),
        "Vector3": xyz,
        "Point3": xyz,
        "Quaternion": obj(json!({ "x": num, "y": num, "z": num, "w": num })),
        "Pose": obj(json!({ "position": r("Vector3"), "orientation": r("Quaternion") })),
        "Color": obj(json!({ "r": num, "g": num, "b": num, "a": num })),
        "LinePrimitive": obj(json!({
            "type": { "type": "integer", "description": "0 line strip, 1 line loop, 2 line list" },
            "pose": r("Pose"), "thickness": num, "scale_invariant": { "type": "boolean" },
            "points": list("Point3"), "color": r("Color"), "colors": list("Color"),
            "indices": { "type": "array", "items": int },
        })),
        "CylinderPrimitive": obj(json!({
            "pose": r("Pose"), "size": r("Vector3"), "bottom_scale": num, "top_scale": num, "color": r("Color"),
        })),
        "SpherePrimitive": obj(json!({ "pose": r("Pose"), "size": r("Vector3"), "color": r("Color") })),
        "SceneEntity": obj(json!({
            "timestamp": r("Time"), "frame_id": { "type": "string" }, "id": { "type": "string" },
            "lifetime": r("Time"), "frame_locked": { "type": "boolean" },
            "metadata": { "type": "array" }, "arrows": { "type": "array" }, "cubes": { "type": "array" },
            "spheres": list("SpherePrimitive"), "cylinders": list("CylinderPrimitive"),
            "lines": list("LinePrimitive"), "triangles": { "type": "array" },
            "texts": { "type": "array" }, "models": { "type": "array" },
        })),
    })
}

fn foxglove_schema(name: &str, properties: Value) -> Value {
    json!({ "title": name, "type": "object", "$defs": defs(), "properties": properties })
}

fn scene_update_schema() -> Value {
    foxglove_schema(
        "foxglove.SceneUpdate",
        json!({
            "deletions": { "type": "array" },
            "entities": { "type": "array", "items": { "$ref": "#/$defs/SceneEntity" } },
        }),
    )
}

fn poses_schema() -> Value {
    foxglove_schema(
        "foxglove.PosesInFrame",
        json!({
            "timestamp": { "$ref": "#/$defs/Time" },
            "frame_id": { "type": "string" },
            "poses": { "type": "array", "items": { "$ref": "#/$defs/Pose" } },
        }),
    )
}

impl<W: Write + Seek> Recorder<W> {
    /// Starts the file on `out` and writes `/map` from `world` (its obstacles and paths do not move).
    pub fn new(out: W, world: &World) -> Result<Self, McapError> {
        let mut writer = mcap::WriteOptions::new()
            .compression(None)
            .library(concat!("vrcsim ", env!("CARGO_PKG_VERSION")))
            .create(out)?;
        let scene = writer.add_schema(
            "foxglove.SceneUpdate",
            "jsonschema",
            &serde_json::to_vec(&scene_update_schema())?,
        )?;
        let poses = writer.add_schema(
            "foxglove.PosesInFrame",
            "jsonschema",
            &serde_json::to_vec(&poses_schema())?,
        )?;
        let summary = writer.add_schema(
            "vrcsim.Summary",
            "jsonschema",
            &serde_json::to_vec(&summary_schema(&summary_message(world)?))?,
        )?;
        let no_metadata = BTreeMap::new();
        let mut channels = [0; 4];
        for (i, (topic, schema)) in TOPICS.iter().zip([scene, poses, scene, summary]).enumerate() {
            channels[i] = writer.add_channel(schema, topic, "json", &no_metadata)?;
        }
        let mut recorder = Self {
            writer,
            channels,
            sequence: 0,
        };
        recorder.write(0, world.time, &map_message(world))?;
        Ok(recorder)
    }

    fn write(&mut self, topic: usize, t: f64, message: &Value) -> Result<(), McapError> {
        let header = mcap::records::MessageHeader {
            channel_id: self.channels[topic],
            sequence: self.sequence,
            log_time: nanos(t),
            publish_time: nanos(t),
        };
        self.sequence += 1;
        self.writer
            .write_to_known_channel(&header, &serde_json::to_vec(message)?)?;
        Ok(())
    }

    /// Writes `/map` again from `world` (an obstacle or a goal was moved during the run).
    pub fn map(&mut self, world: &World) -> Result<(), McapError> {
        self.write(0, world.time, &map_message(world))
    }

    /// Writes the world's state now: one message on each of `/robots`, `/formation` and `/summary`.
    pub fn record(&mut self, w: &World) -> Result<(), McapError> {
        self.write(1, w.time, &poses_message(w))?;
        self.write(2, w.time, &formation_message(w))?;
        self.write(3, w.time, &summary_message(w)?)
    }

    /// Writes the summary section and footer and hands the output back.
    pub fn finish(mut self) -> Result<W, McapError> {
        self.writer.finish()?;
        Ok(self.writer.into_inner())
    }
}

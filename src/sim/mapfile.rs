//! Reading a scenario's image map: the `[map]` keys or a map_server YAML file, the image file (size-checked
//! before it is read), relative paths resolved against the scenario's folder, and the built-in maps
//! embedded in the binary. What goes wrong is a [`ScenarioError`] naming the field, the file and the fix.
//!
//! The YAML reader takes the flat `key: value` form map_server's files have (map_saver writes nothing
//! else): scalars, quoted strings, `[x, y, yaw]` lists and `#` comments. Seven keys need no YAML crate,
//! and the maintained ones are either forks without a track record or carry unsoundness advisories.

use super::occupancy::{ImageParams, MapMode, OccupancyMap};
use super::ranges;
use super::scenario::{MAX_ANGLE, MAX_COORD, Scenario, ScenarioError};
use std::path::{Component, Path, PathBuf};
use std::sync::Arc;

/// Largest accepted map image file, bytes.
pub const MAX_IMAGE_BYTES: u64 = 32 * 1024 * 1024;
/// Largest accepted map_server YAML file, bytes.
pub const MAX_YAML_BYTES: u64 = 64 * 1024;

/// The files the built-in scenarios' maps read, by path under `assets/`.
pub const ASSETS: &[(&str, &[u8])] = &[
    ("maps/maze.yaml", include_bytes!("../../assets/maps/maze.yaml")),
    ("maps/maze.png", include_bytes!("../../assets/maps/maze.png")),
    ("maps/office.png", include_bytes!("../../assets/maps/office.png")),
];

/// Where a scenario's relative paths start.
#[derive(Clone, Debug, PartialEq)]
pub enum Base {
    /// A folder on disk (a scenario file's, or the working directory for TOML text).
    Dir(PathBuf),
    /// `assets/scenarios/` of the embedded built-ins: paths reach only [`ASSETS`].
    Builtin,
}

impl Base {
    /// The folder of the scenario file at `path`.
    pub fn of_file(path: &str) -> Self {
        let dir = Path::new(path).parent().unwrap_or(Path::new(""));
        Self::Dir(dir.to_path_buf())
    }

    /// Where `rel` (relative to this base, or absolute) lies, as messages show it.
    fn join(&self, rel: &str) -> PathBuf {
        match self {
            Self::Dir(d) => d.join(rel),
            Self::Builtin => normalised(&Path::new("scenarios").join(rel)),
        }
    }

    /// The bytes of the file at `path` (from [`Self::join`]: a path on disk, or a built-in's path
    /// under `assets/`), at most `limit` of them.
    fn read(&self, path: &Path, limit: u64, what: &str) -> Result<Vec<u8>, String> {
        if *self == Self::Builtin {
            let key = path.to_string_lossy().replace('\\', "/");
            return ASSETS
                .iter()
                .find(|(name, _)| *name == key)
                .map(|(_, bytes)| bytes.to_vec())
                .ok_or_else(|| format!("no built-in file `assets/{key}`"));
        }
        let shown = path.display();
        let meta = std::fs::metadata(path).map_err(|e| format!("cannot read {what} `{shown}`: {e}"))?;
        if !meta.is_file() {
            return Err(format!("{what} `{shown}` is not a regular file"));
        }
        if meta.len() > limit {
            return Err(format!(
                "{what} `{shown}` is {} bytes; at most {limit} are read: give a smaller file",
                meta.len()
            ));
        }
        std::fs::read(path).map_err(|e| format!("cannot read {what} `{shown}`: {e}"))
    }
}

/// `path` without `.` and with each `..` taking back the name before it.
fn normalised(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::CurDir => {}
            other => out.push(other),
        }
    }
    out
}

/// `path` as [`Base::read`] takes it: built-in files by their normalised path under `assets/`.
fn lookup_path(base: &Base, path: PathBuf) -> PathBuf {
    match base {
        Base::Builtin => normalised(&path),
        Base::Dir(_) => path,
    }
}

impl Scenario {
    /// Reads the map's image, if `[map]` names one (`image`, or `yaml`), into `map.loaded`; paths are
    /// relative to `base`. A scenario without an image map is left as it is.
    pub fn load_map(&mut self, base: &Base, source_name: &str) -> Result<(), ScenarioError> {
        let Some(map) = self.map.as_mut() else {
            return Ok(());
        };
        if !map.has_image() {
            return Ok(());
        }
        let err = |field: &str, message: String| ScenarioError::Invalid {
            source_name: source_name.to_owned(),
            field: field.to_owned(),
            message,
        };
        let (params, image_path, field) = match (&map.yaml, &map.image) {
            (Some(_), Some(_)) => {
                return Err(err(
                    "map.yaml",
                    "give `image` or `yaml`, not both: the YAML file names its image".to_owned(),
                ));
            }
            (Some(yaml), None) => {
                if let Some(key) = map.image_key_written() {
                    return Err(err(
                        &format!("map.{key}"),
                        "the YAML file gives the image's keys: remove it here, or give `image` instead of `yaml`"
                            .to_owned(),
                    ));
                }
                let path = lookup_path(base, base.join(yaml));
                let bytes = base
                    .read(&path, MAX_YAML_BYTES, "map YAML")
                    .map_err(|m| err("map.yaml", format!("{m} (paths are relative to the scenario file)")))?;
                let text = String::from_utf8(bytes)
                    .map_err(|_| err("map.yaml", format!("`{}` is not UTF-8 text", path.display())))?;
                let (params, image) =
                    parse_yaml(&text).map_err(|m| err("map.yaml", format!("`{}`: {m}", path.display())))?;
                // map_server reads the image relative to the YAML file.
                let folder = path.parent().unwrap_or(Path::new(""));
                (params, lookup_path(base, folder.join(&image)), "map.yaml")
            }
            (None, Some(image)) => {
                let resolution = map.resolution.ok_or_else(|| {
                    err(
                        "map.resolution",
                        "an image map needs `resolution` (metres per pixel), e.g. 0.05".to_owned(),
                    )
                })?;
                let params = ImageParams {
                    resolution,
                    origin: map.origin.unwrap_or([0.0; 3]),
                    negate: map.negate.unwrap_or(false),
                    occupied_thresh: map.occupied_thresh.unwrap_or(DEFAULT_OCCUPIED),
                    free_thresh: map.free_thresh.unwrap_or(DEFAULT_FREE),
                    mode: map.mode.unwrap_or_default(),
                };
                (params, lookup_path(base, base.join(image)), "map.image")
            }
            (None, None) => unreachable!("has_image checked one is given"),
        };
        check_params(&params).map_err(|(key, m)| err(&format!("{field}: {key}"), m))?;
        let bytes = base
            .read(&image_path, MAX_IMAGE_BYTES, "map image")
            .map_err(|m| err(field, format!("{m} (paths are relative to the scenario file)")))?;
        let loaded = OccupancyMap::from_image_bytes(&bytes, params)
            .map_err(|e| err(field, format!("`{}`: {e}", image_path.display())))?;
        let far = loaded
            .corners()
            .iter()
            .map(|c| c.abs().max_element())
            .fold(0.0, f64::max);
        if far > MAX_COORD {
            return Err(err(
                field,
                format!(
                    "the map reaches {far:e} m from the origin; coordinates must lie within {MAX_COORD:e} m: lower `resolution` or move `origin`"
                ),
            ));
        }
        map.loaded = Some(Arc::new(loaded));
        Ok(())
    }
}

/// map_saver's thresholds, the defaults of keys not written.
pub const DEFAULT_OCCUPIED: f64 = 0.65;
pub const DEFAULT_FREE: f64 = 0.196;

/// The image keys against their ranges ([`ranges`]): (key, what is wrong).
pub fn check_params(p: &ImageParams) -> Result<(), (String, String)> {
    let within = |key: &str, x: f64, r: ranges::FieldRange| {
        if r.admits(x) {
            Ok(())
        } else {
            Err((
                key.to_owned(),
                format!("{x} is out of range; valid range is {}", r.text()),
            ))
        }
    };
    within("resolution", p.resolution, ranges::MAP_RESOLUTION)?;
    within("occupied_thresh", p.occupied_thresh, ranges::MAP_THRESH)?;
    within("free_thresh", p.free_thresh, ranges::MAP_THRESH)?;
    if p.free_thresh > p.occupied_thresh {
        return Err((
            "free_thresh".to_owned(),
            format!("{} is above occupied_thresh {}", p.free_thresh, p.occupied_thresh),
        ));
    }
    let [x, y, yaw] = p.origin;
    for c in [x, y] {
        if c.is_nan() || c.abs() > MAX_COORD {
            return Err(("origin".to_owned(), format!("{c} is not within {MAX_COORD:e} m")));
        }
    }
    if yaw.is_nan() || yaw.abs() > MAX_ANGLE {
        return Err(("origin".to_owned(), format!("yaw {yaw} is not within {MAX_ANGLE} rad")));
    }
    Ok(())
}

/// A map_server YAML file's keys, and the image path it names.
pub fn parse_yaml(text: &str) -> Result<(ImageParams, String), String> {
    let mut image = None;
    let (mut resolution, mut origin) = (None, None);
    let mut p = ImageParams {
        resolution: 0.0,
        origin: [0.0; 3],
        negate: false,
        occupied_thresh: DEFAULT_OCCUPIED,
        free_thresh: DEFAULT_FREE,
        mode: MapMode::Trinary,
    };
    for (n, raw) in text.lines().enumerate() {
        let at = |m: String| format!("line {}: {m}", n + 1);
        let line = strip_comment(raw).trim_end();
        if line.trim().is_empty() || line.trim() == "---" {
            continue;
        }
        if line.starts_with([' ', '\t']) {
            return Err(at(
                "nested values are not map_server's format: write `key: value` lines".to_owned(),
            ));
        }
        let (key, value) = line
            .split_once(':')
            .ok_or_else(|| at(format!("expected `key: value`, got `{}`", line.trim())))?;
        let value = value.trim();
        let number = |v: &str| -> Result<f64, String> {
            v.parse::<f64>()
                .map_err(|_| at(format!("`{}` expects a number, got `{v}`", key.trim())))
        };
        match key.trim() {
            "image" => image = Some(unquote(value).to_owned()),
            "resolution" => resolution = Some(number(value)?),
            "origin" => {
                let inner = value
                    .strip_prefix('[')
                    .and_then(|v| v.strip_suffix(']'))
                    .ok_or_else(|| at(format!("`origin` expects [x, y, yaw], got `{value}`")))?;
                let parts: Vec<&str> = inner.split(',').map(str::trim).collect();
                let [x, y, yaw] = parts[..] else {
                    return Err(at(format!(
                        "`origin` expects 3 numbers [x, y, yaw], got {}",
                        parts.len()
                    )));
                };
                origin = Some([number(x)?, number(y)?, number(yaw)?]);
            }
            "negate" => {
                p.negate = match unquote(value) {
                    "0" | "false" | "False" => false,
                    "1" | "true" | "True" => true,
                    v => return Err(at(format!("`negate` expects 0 or 1, got `{v}`"))),
                }
            }
            "occupied_thresh" => p.occupied_thresh = number(value)?,
            "free_thresh" => p.free_thresh = number(value)?,
            "mode" => {
                p.mode = MapMode::parse(unquote(value))
                    .ok_or_else(|| at(format!("`mode` expects trinary, scale or raw, got `{value}`")))?;
            }
            other => {
                return Err(at(format!(
                    "unknown key `{other}`; map_server's keys are image, resolution, origin, negate, occupied_thresh, free_thresh, mode"
                )));
            }
        }
    }
    let missing = |k: &str| format!("no `{k}`: a map_server YAML needs image, resolution and origin");
    let image = image.ok_or_else(|| missing("image"))?;
    p.resolution = resolution.ok_or_else(|| missing("resolution"))?;
    p.origin = origin.ok_or_else(|| missing("origin"))?;
    Ok((p, image))
}

/// The line before a `#` that starts a comment (one outside quotes, at the start or after a space).
fn strip_comment(line: &str) -> &str {
    let mut quote = None;
    let mut prev = ' ';
    for (i, c) in line.char_indices() {
        match quote {
            Some(q) if c == q => quote = None,
            Some(_) => {}
            None if c == '"' || c == '\'' => quote = Some(c),
            None if c == '#' && prev.is_whitespace() => return &line[..i],
            None => {}
        }
        prev = c;
    }
    line
}

fn unquote(v: &str) -> &str {
    for q in ['"', '\''] {
        if let Some(inner) = v.strip_prefix(q).and_then(|v| v.strip_suffix(q)) {
            return inner;
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn map_saver_yaml_is_read() {
        let (p, image) = parse_yaml(
            "image: \"my map.pgm\"  # saved\nresolution: 0.050000\norigin: [-10.0, -5.5, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: raw\n",
        )
        .unwrap();
        assert_eq!(image, "my map.pgm");
        assert_eq!(p.resolution, 0.05);
        assert_eq!(p.origin, [-10.0, -5.5, 0.0]);
        assert!(!p.negate);
        assert_eq!(p.mode, MapMode::Raw);
    }

    #[test]
    fn yaml_mistakes_are_named_with_their_line() {
        let e = parse_yaml("image: a.png\nresolution: fine\norigin: [0, 0, 0]\n").unwrap_err();
        assert!(
            e.contains("line 2") && e.contains("`resolution` expects a number"),
            "{e}"
        );
        let e = parse_yaml("image: a.png\nresolution: 0.1\n").unwrap_err();
        assert!(e.contains("no `origin`"), "{e}");
        let e = parse_yaml("image: a.png\nresolution: 0.1\norigin: [0, 0]\n").unwrap_err();
        assert!(e.contains("3 numbers"), "{e}");
        let e = parse_yaml("image: a.png\nscale: 2\n").unwrap_err();
        assert!(e.contains("unknown key `scale`"), "{e}");
    }

    #[test]
    fn builtin_paths_reach_the_embedded_assets() {
        let p = lookup_path(&Base::Builtin, Base::Builtin.join("../maps/maze.yaml"));
        assert_eq!(p, Path::new("maps/maze.yaml"));
        assert!(Base::Builtin.read(&p, MAX_YAML_BYTES, "map YAML").is_ok());
        let folder = p.parent().unwrap();
        assert_eq!(
            lookup_path(&Base::Builtin, folder.join("maze.png")),
            Path::new("maps/maze.png")
        );
    }
}

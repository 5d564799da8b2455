//! Where a scenario comes from: a built-in (its TOML embedded in the binary), a generated family
//! ([`generated`], built as a value), or a TOML file on disk (size-checked). [`Scenario::load`] and
//! [`load_with_overrides`] resolve a name or path here, in that order, so `swarm-8` stays the hand-made
//! built-in. An image map is read after any `--set` overrides (which may name another image), its
//! paths relative to the scenario file ([`mapfile`]; a built-in's reach its embedded assets).

use super::generated;
use super::mapfile::{self, Base};
use super::scenario::{MAX_FILE_BYTES, Scenario, ScenarioError, apply_overrides};
use std::path::Path;

impl Scenario {
    /// A built-in or generated scenario by name, or a TOML file by path; parsed and validated.
    pub fn load(name_or_path: &str) -> Result<Self, ScenarioError> {
        let (mut s, source, base) = resolve(name_or_path)?;
        s.load_map(&base, &source)?;
        s.validate(&source)?;
        Ok(s)
    }
}

/// Loads `name_or_path`, applies `--set` overrides (dotted TOML paths), then validates.
pub fn load_with_overrides(name_or_path: &str, sets: &[String]) -> Result<Scenario, ScenarioError> {
    let (parsed, source, base) = resolve(name_or_path)?;
    let mut s = apply_overrides(&parsed, sets, &source)?;
    s.load_map(&base, &source)?;
    s.validate(&source)?;
    Ok(s)
}

/// The scenario `name_or_path` names, parsed but not validated, the name its messages use and where
/// its map's paths start.
fn resolve(name_or_path: &str) -> Result<(Scenario, String, Base), ScenarioError> {
    if let Some(builtin) = Scenario::builtin(name_or_path) {
        let (s, source) = builtin?;
        return Ok((s, source, Base::Builtin));
    }
    if let Some(generated) = generated::by_name(name_or_path) {
        return Ok((
            generated?,
            format!("generated scenario `{name_or_path}`"),
            Base::Builtin,
        ));
    }
    let text = read_file(name_or_path)?;
    Ok((
        Scenario::from_toml(&text, name_or_path)?,
        name_or_path.to_owned(),
        mapfile::Base::of_file(name_or_path),
    ))
}

/// A scenario file's text: an unknown name that does not look like a path is [`ScenarioError::Unknown`],
/// anything but a regular file of at most [`MAX_FILE_BYTES`] an I/O error.
fn read_file(name_or_path: &str) -> Result<String, ScenarioError> {
    let path = Path::new(name_or_path);
    let looks_like_path = name_or_path.contains('/') || name_or_path.contains('\\') || name_or_path.ends_with(".toml");
    let meta = match std::fs::metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound && !looks_like_path => {
            return Err(ScenarioError::Unknown(name_or_path.to_owned()));
        }
        Err(e) => {
            return Err(ScenarioError::Io {
                source_name: name_or_path.to_owned(),
                message: e.to_string(),
            });
        }
    };
    if !meta.is_file() {
        return Err(ScenarioError::Io {
            source_name: name_or_path.to_owned(),
            message: "not a regular file".to_owned(),
        });
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(ScenarioError::Io {
            source_name: name_or_path.to_owned(),
            message: format!(
                "{} bytes; scenario files are limited to {MAX_FILE_BYTES} bytes (16 MiB): simplify the obstacles or split the scenario",
                meta.len()
            ),
        });
    }
    let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
        source_name: name_or_path.to_owned(),
        message: e.to_string(),
    })?;
    Ok(text)
}

//! Every `shaders/*.wgsl` parses and validates with naga, no GPU needed, as its pipeline builds it: a
//! map shader composed behind `shaders/prelude.wgsl` (`render::shader::compose`), the blit and egui
//! shaders alone. The directory is listed at run time, so a new shader is covered without touching
//! this file.

#![cfg(feature = "gpu")]

use std::path::Path;

#[test]
fn every_wgsl_shader_parses_and_validates() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let mut checked = Vec::new();
    let mut failures = Vec::new();
    let mut entries: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
        .map(|e| e.expect("readable directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "wgsl"))
        .filter(|p| p.file_stem().is_some_and(|x| x != "prelude"))
        .collect();
    entries.sort();
    for path in entries {
        let name = path.display().to_string();
        let own = std::fs::read_to_string(&path).expect("readable shader");
        // The shaders outside the map's primitives (a blit, egui's painter) do not take the prelude.
        let standalone = ["blit.wgsl", "egui_paint.wgsl"]
            .iter()
            .any(|s| path.file_name().is_some_and(|f| f == *s));
        let source = if standalone {
            own
        } else {
            vrcsim::render::shader::compose(&own)
        };
        let module = match naga::front::wgsl::parse_str(&source) {
            Ok(m) => m,
            Err(e) => {
                failures.push(format!("{name}: parse error:\n{}", e.emit_to_string(&source)));
                continue;
            }
        };
        let mut validator =
            naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::empty());
        if let Err(e) = validator.validate(&module) {
            failures.push(format!("{name}: validation error:\n{}", e.emit_to_string(&source)));
            continue;
        }
        for entry in ["vs_main", "fs_main"] {
            if !module.entry_points.iter().any(|ep| ep.name == entry) {
                failures.push(format!("{name}: no `{entry}` entry point"));
            }
        }
        checked.push(name);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    // One shader per primitive pipeline; fewer means the directory was not found or was emptied.
    // Each composed map shader declares the shared names once: the prelude is not also pasted in.
    for name in &checked {
        if !(name.ends_with("blit.wgsl") || name.ends_with("egui_paint.wgsl")) {
            let own = std::fs::read_to_string(name).unwrap();
            assert!(!own.contains("fn world_to_px"), "{name} repeats the prelude");
        }
    }
    assert!(
        checked.len() >= 7,
        "only {} shaders found in {}",
        checked.len(),
        dir.display()
    );
}

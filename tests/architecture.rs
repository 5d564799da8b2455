//! The simulation core's files import each other in one direction only: no module of `src/sim` reaches
//! itself through `super::` / `crate::sim::` paths (comments aside). A circle makes a change to one
//! file a change to all of them.

use std::collections::{BTreeMap, BTreeSet};

/// Each module of `src/sim` (but its root, `mod.rs`) and the sibling modules its code names.
fn imports() -> BTreeMap<String, BTreeSet<String>> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/src/sim");
    // A folder (`method/`) is one module: its files' text together. (Within it, `super::` names the
    // folder's own items or, from its `mod.rs`, the core's modules; both count.)
    let read = |p: &std::path::Path| std::fs::read_to_string(p).expect("a readable file");
    let files: BTreeMap<String, String> = std::fs::read_dir(dir)
        .expect("src/sim is a folder")
        .map(|e| e.expect("a readable entry").path())
        .filter_map(|p| {
            let name = p.file_stem().expect("a file name").to_string_lossy().into_owned();
            if p.is_dir() {
                let mut text = String::new();
                for f in std::fs::read_dir(&p).expect("a readable folder") {
                    let f = f.expect("a readable entry").path();
                    if f.extension().is_some_and(|x| x == "rs") {
                        text.push_str(&read(&f));
                    }
                }
                Some((name, text))
            } else if p.extension().is_some_and(|x| x == "rs") && !p.ends_with("mod.rs") {
                Some((name, read(&p)))
            } else {
                None
            }
        })
        .collect();
    files
        .iter()
        .map(|(name, text)| {
            let mut named = BTreeSet::new();
            for line in text.lines().filter(|l| !l.trim_start().starts_with("//")) {
                for prefix in ["super::", "crate::sim::"] {
                    for (at, _) in line.match_indices(prefix) {
                        let rest = &line[at + prefix.len()..];
                        let module: String = rest
                            .chars()
                            .take_while(|c| c.is_ascii_lowercase() || *c == '_')
                            .collect();
                        if files.contains_key(&module) && module != *name {
                            named.insert(module);
                        }
                    }
                }
            }
            (name.clone(), named)
        })
        .collect()
}

#[test]
fn no_module_of_the_core_imports_itself_in_a_circle() {
    let graph = imports();
    assert!(graph.len() > 10, "read {} modules", graph.len());
    // Depth-first search from every module; a module met again on the current path closes a circle.
    fn visit(m: &str, graph: &BTreeMap<String, BTreeSet<String>>, path: &mut Vec<String>, done: &mut BTreeSet<String>) {
        if done.contains(m) {
            return;
        }
        if let Some(at) = path.iter().position(|p| p == m) {
            panic!("import circle: {} -> {m}", path[at..].join(" -> "));
        }
        path.push(m.to_owned());
        for next in &graph[m] {
            visit(next, graph, path, done);
        }
        path.pop();
        done.insert(m.to_owned());
    }
    let mut done = BTreeSet::new();
    for m in graph.keys() {
        visit(m, &graph, &mut Vec::new(), &mut done);
    }
}

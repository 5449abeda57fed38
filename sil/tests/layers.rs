//! The layering of `sil`'s library, kept honest: every `crate::…` path outside the tests of a
//! module names its own layer or one below (ARCHITECTURE.md, "Layers"). A module that imports
//! upward fails this test, and so the build of CI.
//!
//! The layers, bottom up: `model` ← `link` ← `engine` ← `report` ← `studies` ← `config`. The
//! command line (`src/cli/`, the binary's own code) sits above them all and is not scanned:
//! it may use everything, and the library never uses it.

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

/// The layers, bottom up.
const LAYERS: [&str; 6] = ["model", "link", "engine", "report", "studies", "config"];

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| *l == module)
}

/// The code of a file outside its `#[cfg(test)]` module (tests may reach anything they
/// check) and without comments (a doc link to a higher layer is not an import).
fn product_code(text: &str) -> String {
    let code = text.split("#[cfg(test)]").next().unwrap_or("");
    code.lines()
        .map(|l| match l.find("//") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The top-level modules a piece of code names through `crate::`, including the first
/// names of a `crate::{a, b::c}` group.
fn crate_paths(code: &str) -> BTreeSet<String> {
    paths_after(code, "crate::")
}

/// The first names after each `prefix` (`crate::model::`) of a piece of code, including those
/// of a `prefix{a, b::c}` group.
fn paths_after(code: &str, prefix: &str) -> BTreeSet<String> {
    let mut found = BTreeSet::new();
    let mut rest = code;
    while let Some(i) = rest.find(prefix) {
        let before = rest[..i].chars().next_back();
        rest = &rest[i + prefix.len()..];
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue; // `foo_crate::`, not our crate
        }
        if let Some(group) = rest.strip_prefix('{') {
            let end = group.find('}').unwrap_or(group.len());
            for part in group[..end].split(',') {
                let name: String = part
                    .trim()
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                if !name.is_empty() {
                    found.insert(name);
                }
            }
            continue;
        }
        let name: String = rest
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        if !name.is_empty() {
            found.insert(name);
        }
    }
    found
}

/// Every upward import of the library under `src`: (file, its layer, the layer it names).
fn upward_imports(src: &Path) -> Vec<(PathBuf, &'static str, &'static str)> {
    let mut bad = Vec::new();
    for (layer, name) in LAYERS.iter().enumerate() {
        let root = src.join(name);
        let files = if root.is_dir() {
            rust_files(&root)
        } else {
            vec![src.join(format!("{name}.rs"))]
        };
        assert!(!files.is_empty(), "layer {name} has no source file");
        for file in files {
            let text = fs::read_to_string(&file).expect("readable source");
            for used in crate_paths(&product_code(&text)) {
                if let Some(l) = layer_of(&used) {
                    if l > layer {
                        bad.push((file.clone(), *name, LAYERS[l]));
                    }
                }
            }
        }
    }
    bad
}

/// The modules of a layer that import each other in a cycle (each module a file or folder
/// directly under the layer; `mod` the layer's own `mod.rs` and what it defines).
fn cycles_in_layer(src: &Path, layer: &str) -> Vec<String> {
    let root = src.join(layer);
    let module_of = |file: &Path| -> String {
        let rel = file.strip_prefix(&root).expect("inside the layer");
        let first = rel.components().next().expect("a file");
        first
            .as_os_str()
            .to_string_lossy()
            .trim_end_matches(".rs")
            .to_owned()
    };
    let files = rust_files(&root);
    let modules: BTreeSet<String> = files.iter().map(|f| module_of(f)).collect();
    let prefix = format!("crate::{layer}::");
    let mut edges: BTreeSet<(String, String)> = BTreeSet::new();
    for file in &files {
        let from = module_of(file);
        let code = product_code(&fs::read_to_string(file).expect("readable source"));
        for used in paths_after(&code, &prefix) {
            let to = if modules.contains(&used) {
                used
            } else {
                "mod".to_owned()
            };
            if to != from {
                edges.insert((from.clone(), to));
            }
        }
    }
    let mut cycles = Vec::new();
    for m in &modules {
        // Reachable from m, and back to m?
        let mut seen = BTreeSet::new();
        let mut stack = vec![m.clone()];
        while let Some(x) = stack.pop() {
            for (a, b) in &edges {
                if *a == x && seen.insert(b.clone()) {
                    stack.push(b.clone());
                }
            }
        }
        if seen.contains(m) {
            cycles.push(format!("{layer}::{m}"));
        }
    }
    cycles
}

fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for entry in fs::read_dir(dir).expect("readable directory") {
        let path = entry.expect("directory entry").path();
        if path.is_dir() {
            out.extend(rust_files(&path));
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
    out.sort();
    out
}

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

#[test]
fn imports_only_go_down_the_layers() {
    let bad = upward_imports(&src());
    let list: Vec<String> = bad
        .iter()
        .map(|(f, from, to)| format!("{} ({from}) imports {to}", f.display()))
        .collect();
    assert!(list.is_empty(), "upward imports:\n{}", list.join("\n"));
}

#[test]
fn the_modules_of_a_layer_import_each_other_without_a_cycle() {
    for layer in LAYERS.iter().filter(|l| src().join(l).is_dir()) {
        let cycles = cycles_in_layer(&src(), layer);
        assert!(cycles.is_empty(), "modules on an import cycle: {cycles:?}");
    }
}

#[test]
fn every_top_level_module_of_the_library_is_a_layer() {
    let lib = fs::read_to_string(src().join("lib.rs")).unwrap();
    let code = product_code(&lib);
    // rustfmt sorts the declarations; the order of the layers is this test's LAYERS.
    let modules: BTreeSet<&str> = code
        .lines()
        .filter_map(|l| l.trim().strip_prefix("pub mod "))
        .map(|l| l.trim_end_matches(';'))
        .collect();
    assert_eq!(
        modules,
        LAYERS.into(),
        "lib.rs declares the layers and nothing else"
    );
}

#[test]
fn the_scanner_sees_paths_groups_and_skips_tests_and_comments() {
    let code = "use crate::model::World;\nuse crate::{link::Ecu, engine};\n\
                fn f() { crate::report::x(); } // crate::studies in a comment\n\
                #[cfg(test)]\nmod tests { use crate::config::Config; }";
    let found = crate_paths(&product_code(code));
    let want: BTreeSet<String> = ["engine", "link", "model", "report"]
        .map(String::from)
        .into();
    assert_eq!(found, want);
}

#[test]
fn a_cycle_inside_a_layer_is_caught() {
    let dir = std::env::temp_dir().join(format!("sil-layer-cycle-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(dir.join("engine")).unwrap();
    fs::write(
        dir.join("engine/mod.rs"),
        "pub mod case;\npub mod cohort;\n",
    )
    .unwrap();
    fs::write(
        dir.join("engine/case.rs"),
        "use crate::engine::cohort::Shared;\n",
    )
    .unwrap();
    fs::write(
        dir.join("engine/cohort.rs"),
        "use crate::engine::{case::Outcome};\n",
    )
    .unwrap();
    let cycles = cycles_in_layer(&dir, "engine");
    fs::write(dir.join("engine/case.rs"), "pub struct Outcome;\n").unwrap();
    let none = cycles_in_layer(&dir, "engine");
    fs::remove_dir_all(&dir).unwrap();
    assert_eq!(cycles, ["engine::case", "engine::cohort"]);
    assert!(none.is_empty(), "{none:?}");
}

#[test]
fn an_upward_import_is_caught() {
    // A scratch copy of two layers in which the model reaches up into the engine.
    let dir = std::env::temp_dir().join(format!("sil-layers-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    for name in LAYERS {
        fs::create_dir_all(dir.join(name)).unwrap();
        fs::write(dir.join(name).join("mod.rs"), "use crate::model::World;\n").unwrap();
    }
    fs::write(
        dir.join("model").join("mod.rs"),
        "use crate::engine::run_case;\n",
    )
    .unwrap();
    let bad = upward_imports(&dir);
    fs::remove_dir_all(&dir).unwrap();
    assert_eq!(bad.len(), 1, "{bad:?}");
    assert_eq!((bad[0].1, bad[0].2), ("model", "engine"));
}

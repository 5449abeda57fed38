//! The layering of the `v2x` crate, kept honest: its top-level modules import each other
//! without a cycle, so that each module owns its configuration and the aggregate (`profile`)
//! sits above what it aggregates (ARCHITECTURE.md, the `v2x` code map). A module that imports
//! one above it, closing a cycle, fails this test, and so the build of CI.
//!
//! The graph is built from every `crate::…` path of the crate's product code: outside
//! `#[cfg(test)]` items and the files only they declare (tests may reach anything they check),
//! without comments (a doc link to a higher module is not an import) and without the contents
//! of string literals. A module is a file directly under `src/` or a directory with its
//! `mod.rs` (`cam/`, `cpm/`, `roadside/`, `security/`: each counts as one). Inside a directory
//! the files reach each other through `super::`; between top-level modules only `crate::`
//! paths are used, and a test below keeps it so.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::fs;
use std::path::{Path, PathBuf};

/// The import graph: each top-level module and the top-level modules it names.
type Graph = BTreeMap<String, BTreeSet<String>>;

/// `text` without its comments and with the contents of its string and character literals
/// blanked (the quotes stay), so that only code is left to scan.
fn strip_comments_and_literals(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let ident = |ch: char| ch.is_alphanumeric() || ch == '_';
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < c.len() {
        let next = c.get(i + 1).copied();
        if c[i] == '/' && next == Some('/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if c[i] == '/' && next == Some('*') {
            // Block comments nest in Rust.
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            out.push(' ');
        } else if c[i] == 'r'
            && (i == 0 || !ident(c[i - 1]) || c[i - 1] == 'b')
            && matches!(next, Some('"' | '#'))
            && raw_string_hashes(&c, i + 1).is_some()
        {
            // r"…", r#"…"#, br"…": no escapes, closed by the quote and as many hashes.
            let hashes = raw_string_hashes(&c, i + 1).unwrap_or(0);
            i += 1 + hashes + 1;
            out.push('"');
            while i < c.len() {
                let closes = c
                    .get(i + 1..i + 1 + hashes)
                    .is_some_and(|h| h.iter().all(|x| *x == '#'));
                if c[i] == '"' && closes {
                    i += 1 + hashes;
                    break;
                }
                i += 1;
            }
            out.push('"');
        } else if c[i] == '"' {
            i += 1;
            while i < c.len() && c[i] != '"' {
                i += if c[i] == '\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else if c[i] == '\'' && (next == Some('\\') || c.get(i + 2) == Some(&'\'')) {
            // A character literal ('x', '\n', '\'', '\u{7b}'); a lifetime ('a) is code.
            i += if next == Some('\\') { 3 } else { 2 };
            while i < c.len() && c[i] != '\'' {
                i += 1;
            }
            i += 1;
            out.push_str("' '");
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

/// The number of hashes of a raw string literal whose `#`s or quote start at `c[at]`.
fn raw_string_hashes(c: &[char], at: usize) -> Option<usize> {
    let hashes = c[at..].iter().take_while(|h| **h == '#').count();
    (c.get(at + hashes) == Some(&'"')).then_some(hashes)
}

/// The end of the item that starts at `code[start..]`: after its first `;` outside braces,
/// or after the braces it opens (a `mod tests { … }`, a `fn`, an `impl`).
fn item_end(code: &str, start: usize) -> usize {
    let mut depth = 0usize;
    for (i, ch) in code[start..].char_indices() {
        match ch {
            ';' if depth == 0 => return start + i + 1,
            '{' => depth += 1,
            '}' => {
                depth = depth.saturating_sub(1);
                if depth == 0 {
                    return start + i + 1;
                }
            }
            _ => {}
        }
    }
    code.len()
}

/// The product code of a file: without comments and literals, and without its
/// `#[cfg(test)]` items (a test module, or a `mod fixtures;` declaration).
fn product_code(text: &str) -> String {
    let code = strip_comments_and_literals(text);
    let mut out = String::new();
    let mut rest = code.as_str();
    while let Some(i) = rest.find("#[cfg(test)]") {
        out.push_str(&rest[..i]);
        let after = i + "#[cfg(test)]".len();
        rest = &rest[item_end(rest, after)..];
    }
    out.push_str(rest);
    out
}

/// The names of the modules a file's code declares by `mod name;` (their code in files of
/// their own; a `mod name { … }` is code of the file).
fn declared_modules(code: &str) -> Vec<String> {
    let ident = |c: &char| c.is_alphanumeric() || *c == '_';
    let mut names = Vec::new();
    let mut rest = code;
    while let Some(i) = rest.find("mod ") {
        let before = rest[..i].chars().next_back();
        rest = &rest[i + "mod ".len()..];
        if before.is_some_and(|c| ident(&c)) {
            continue; // `dmod `, not the keyword
        }
        let tail = rest.trim_start();
        let name: String = tail.chars().take_while(ident).collect();
        if !name.is_empty() && tail[name.len()..].trim_start().starts_with(';') {
            names.push(name);
        }
    }
    names
}

/// The top-level modules a piece of code names through `crate::` (or `$crate::` in a
/// macro), including the first names of a `crate::{a, b::{c, d}}` group.
fn crate_paths(code: &str) -> BTreeSet<String> {
    let word = |s: &str| -> String {
        s.trim_start()
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect()
    };
    let mut found = BTreeSet::new();
    let mut rest = code;
    while let Some(i) = rest.find("crate::") {
        let before = rest[..i].chars().next_back();
        rest = &rest[i + "crate::".len()..];
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue; // `foo_crate::`, not our crate
        }
        let Some(group) = rest.strip_prefix('{') else {
            found.insert(word(rest));
            continue;
        };
        // The heads of the group: what follows each comma at the group's own depth.
        let mut depth = 0usize;
        let mut head_start = 0;
        for (j, ch) in group.char_indices() {
            match ch {
                '{' => depth += 1,
                '}' if depth == 0 => {
                    found.insert(word(&group[head_start..j]));
                    break;
                }
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    found.insert(word(&group[head_start..j]));
                    head_start = j + 1;
                }
                _ => {}
            }
        }
    }
    found.remove("");
    found
}

/// The file of module `name` declared in `parent` (`name.rs` or `name/mod.rs` beside a
/// `lib.rs` or `mod.rs`, under `parent`'s own directory otherwise).
fn module_file(parent: &Path, name: &str) -> PathBuf {
    let dir = parent.parent().expect("a file has a directory");
    let stem = parent.file_stem().expect("a file name").to_string_lossy();
    let base = if stem == "lib" || stem == "mod" {
        dir.to_path_buf()
    } else {
        dir.join(&*stem)
    };
    let flat = base.join(format!("{name}.rs"));
    if flat.is_file() {
        flat
    } else {
        base.join(name).join("mod.rs")
    }
}

/// The product files of a module: its file and those of its product submodules.
fn product_files(file: &Path) -> Vec<(PathBuf, String)> {
    let text = fs::read_to_string(file)
        .unwrap_or_else(|e| panic!("{}: declared but not readable: {e}", file.display()));
    let code = product_code(&text);
    let mut out = Vec::new();
    for sub in declared_modules(&code) {
        out.extend(product_files(&module_file(file, &sub)));
    }
    out.push((file.to_path_buf(), code));
    out
}

/// The import graph of the crate whose root is `src/lib.rs`.
fn module_graph(src: &Path) -> Graph {
    let lib = src.join("lib.rs");
    let root = product_code(&fs::read_to_string(&lib).expect("readable lib.rs"));
    let modules = declared_modules(&root);
    let mut graph = Graph::new();
    for m in &modules {
        let mut uses = BTreeSet::new();
        for (_, code) in product_files(&module_file(&lib, m)) {
            uses.extend(crate_paths(&code));
        }
        uses.retain(|u| u != m && modules.contains(u));
        graph.insert(m.clone(), uses);
    }
    graph
}

/// The shortest path of imports from `from` to `to` (both ends included), if any.
fn path(graph: &Graph, from: &str, to: &str) -> Option<Vec<String>> {
    let mut came_from: BTreeMap<&str, &str> = BTreeMap::new();
    let mut queue = VecDeque::from([from]);
    while let Some(x) = queue.pop_front() {
        for y in graph.get(x).into_iter().flatten() {
            if came_from.contains_key(y.as_str()) {
                continue;
            }
            came_from.insert(y, x);
            if y == to {
                let mut p = vec![to.to_owned()];
                let mut at = to;
                while at != from || p.len() == 1 {
                    at = came_from[at];
                    p.push(at.to_owned());
                }
                p.reverse();
                return Some(p);
            }
            queue.push_back(y);
        }
    }
    None
}

/// Every cycle of the graph, one per strongly connected set of modules: its members joined
/// by `<->`, and one cycle through its first member (`a -> b -> a`).
fn cycles(graph: &Graph) -> Vec<String> {
    let mut done = BTreeSet::new();
    let mut out = Vec::new();
    for m in graph.keys() {
        if done.contains(m) {
            continue;
        }
        let Some(cycle) = path(graph, m, m) else {
            continue;
        };
        let members: BTreeSet<&String> = graph
            .keys()
            .filter(|x| path(graph, m, x).is_some() && path(graph, x, m).is_some())
            .collect();
        done.extend(members.iter().map(|x| (*x).clone()));
        let names: Vec<&str> = members.iter().map(|x| x.as_str()).collect();
        out.push(format!(
            "{} (e.g. {})",
            names.join(" <-> "),
            cycle.join(" -> ")
        ));
    }
    out
}

/// The graph as `import_cycles.py` prints it: one module a line with what it names.
fn show(graph: &Graph) -> String {
    graph
        .iter()
        .map(|(m, uses)| {
            let list: Vec<&str> = uses.iter().map(String::as_str).collect();
            format!(
                "{m} -> {}",
                if list.is_empty() {
                    "-".into()
                } else {
                    list.join(", ")
                }
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The crate's `src/`.
fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// A scratch crate: its files (path under `src/`, text).
fn scratch(name: &str, files: &[(&str, &str)]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("v2x-layers-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    for (path, text) in files {
        let file = dir.join(path);
        fs::create_dir_all(file.parent().expect("a directory")).unwrap();
        fs::write(file, text).unwrap();
    }
    dir
}

#[test]
fn the_modules_import_each_other_without_a_cycle() {
    let graph = module_graph(&src());
    let found = cycles(&graph);
    assert!(
        found.is_empty(),
        "modules on an import cycle: {}\n\nthe graph:\n{}",
        found.join("; "),
        show(&graph)
    );
}

#[test]
fn the_scanner_sees_the_modules_and_their_imports() {
    let graph = module_graph(&src());
    for m in [
        "cam",
        "chain",
        "credentials",
        "profile",
        "roadside",
        "security",
    ] {
        assert!(graph.contains_key(m), "{m} missing:\n{}", show(&graph));
    }
    // The profile aggregates the chain's parts: it names them.
    assert!(graph["profile"].contains("roadside"), "{}", show(&graph));
    assert!(graph["profile"].contains("credentials"), "{}", show(&graph));
}

#[test]
fn top_level_modules_name_each_other_only_through_crate_paths() {
    // `super::` in `src/x.rs` or `src/x/mod.rs` is the crate root, and `super::super::` in
    // `src/x/y.rs`: the scanner reads only `crate::`, so neither may be used.
    let lib = src().join("lib.rs");
    let root = product_code(&fs::read_to_string(&lib).unwrap());
    for m in declared_modules(&root) {
        let top = module_file(&lib, &m);
        for (file, code) in product_files(&top) {
            let bad = if file == top {
                "super::"
            } else {
                "super::super::"
            };
            assert!(!code.contains(bad), "{}: {bad}", file.display());
        }
    }
}

#[test]
fn the_scanner_sees_paths_groups_and_skips_tests_comments_and_strings() {
    let text = "use crate::cam::CamFields;\nuse crate::{geo::{self, LocalFrame}, rng, security::{cert, oer}};\n\
                #[cfg(test)]\nmod fixtures;\n\
                fn f() { crate::channel::x(); let s = \"crate::attack\"; let c = '{'; let q = '\\''; } // crate::chain\n\
                /* crate::profile */ pub(crate) fn g<'a>(x: &'a u8) -> $crate::gnss::Fix { r#\"crate::inject\"#; }\n\
                #[cfg(test)]\nmod tests { use crate::receiver::Receiver; fn t() { let b = '}'; } }\n\
                pub mod details;\nmod heading { pub fn h() {} }\nuse crate::roadside::Target;\n";
    let code = product_code(text);
    let want: BTreeSet<String> = [
        "cam", "channel", "geo", "gnss", "rng", "roadside", "security",
    ]
    .map(String::from)
    .into();
    assert_eq!(crate_paths(&code), want, "{code}");
    assert_eq!(declared_modules(&code), ["details"]);
}

#[test]
fn a_cycle_is_caught_and_named() {
    let lib = "pub mod chain;\npub mod profile;\npub mod roadside;\n";
    let chain = "use crate::profile::ChainConfig;\n";
    let profile = "pub struct ChainConfig { pub rsu: crate::roadside::RsuConfig }\n";
    // `roadside/` is a directory: its submodule's import counts for it.
    let roadside = "pub mod service;\npub struct RsuConfig;\n";
    let service = "use crate::{chain::Radio, roadside::RsuConfig};\n";
    let dir = scratch(
        "cycle",
        &[
            ("src/lib.rs", lib),
            ("src/chain.rs", chain),
            ("src/profile.rs", profile),
            ("src/roadside/mod.rs", roadside),
            ("src/roadside/service.rs", service),
        ],
    );
    let cyclic = cycles(&module_graph(&dir.join("src")));
    // Cut the cycle: the radio moves out of the chain into a module of its own.
    fs::write(
        dir.join("src/roadside/service.rs"),
        "use crate::radio::Radio;\n",
    )
    .unwrap();
    fs::write(dir.join("src/radio.rs"), "pub struct Radio;\n").unwrap();
    fs::write(dir.join("src/lib.rs"), format!("{lib}pub mod radio;\n")).unwrap();
    let graph = module_graph(&dir.join("src"));
    fs::remove_dir_all(&dir).unwrap();
    assert_eq!(
        cyclic,
        ["chain <-> profile <-> roadside (e.g. chain -> profile -> roadside -> chain)"]
    );
    assert!(cycles(&graph).is_empty(), "{}", show(&graph));
    assert_eq!(graph["roadside"], ["radio".to_owned()].into());
}

#[test]
fn a_test_only_file_is_not_product_code() {
    let dir = scratch(
        "fixtures",
        &[
            ("src/lib.rs", "pub mod cam;\npub mod chain;\n"),
            ("src/cam/mod.rs", "#[cfg(test)]\nmod fixtures;\nmod flat;\n"),
            ("src/cam/fixtures.rs", "use crate::chain::Chain;\n"),
            ("src/cam/flat.rs", "pub struct Flat;\n"),
            ("src/chain.rs", "use crate::cam::Flat;\n"),
        ],
    );
    let graph = module_graph(&dir.join("src"));
    fs::remove_dir_all(&dir).unwrap();
    assert!(graph["cam"].is_empty(), "{}", show(&graph));
    assert!(cycles(&graph).is_empty());
}

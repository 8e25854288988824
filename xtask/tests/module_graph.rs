//! No crate of the workspace has an import circle: modules that reach each other through
//! `crate::` and `super::` paths in a loop.
//!
//! Each crate's module graph is read from its `src/` (the tests after a file's first
//! `#[cfg(test)]` left out, as they may look anywhere): an edge from module `a` to
//! module `b` for every path `crate::b::...` or `super::...` in `a` that names `b`,
//! where neither contains the other (a module and its own submodules are one unit).
//! The check runs twice: on the modules as they are, and with every module folded into
//! its top-level module (`master::plan` counts as `master`), where a circle between
//! two top-level modules shows even when it runs through their submodules.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives in the workspace root")
        .to_path_buf()
}

/// The workspace's crates: every directory with a `Cargo.toml` and a `src/`.
fn crates(root: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    let mut pending = vec![root.to_path_buf()];
    while let Some(dir) = pending.pop() {
        if dir.join("Cargo.toml").is_file() && dir.join("src").is_dir() {
            found.push(dir.clone());
        }
        for entry in std::fs::read_dir(&dir).unwrap().flatten() {
            let name = entry.file_name();
            let name = name.to_string_lossy();
            if entry.path().is_dir() && !name.starts_with('.') && name != "target" {
                pending.push(entry.path());
            }
        }
    }
    found.sort();
    found
}

/// Every `.rs` file under `dir`, with binaries (`src/bin/`) left out: each is a crate
/// of its own.
fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let path = entry.path();
        if path.is_dir() && path.file_name().is_some_and(|n| n != "bin") {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The module path of a source file: `src/master/plan.rs` is `["master", "plan"]`,
/// `src/master/mod.rs` is `["master"]`, `src/lib.rs` the root `[]`.
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let relative = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: Vec<String> = relative
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    if matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        parts.pop();
    }
    parts
}

/// The identifier starting at `text[at..]`.
fn identifier(text: &str, at: usize) -> &str {
    let rest = &text[at..];
    let end = rest
        .find(|c: char| !(c.is_alphanumeric() || c == '_'))
        .unwrap_or(rest.len());
    &rest[..end]
}

/// The paths of `text` that start with `crate` or `super`, as their segments after
/// the first `::` (`crate::a::b` gives `["crate", "a", "b"]`). A group
/// `crate::{a, b::c}` gives one path per item.
fn crate_paths(text: &str) -> Vec<Vec<String>> {
    let mut paths = Vec::new();
    for start in ["crate::", "super::"] {
        let mut from = 0;
        while let Some(found) = text[from..].find(start) {
            let at = from + found;
            from = at + start.len();
            let before = text[..at].chars().next_back();
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '$') {
                continue;
            }
            let mut path = vec![start.trim_end_matches(':').to_string()];
            let mut cursor = at + start.len();
            loop {
                let segment = identifier(text, cursor);
                if segment.is_empty() {
                    break;
                }
                path.push(segment.to_string());
                cursor += segment.len();
                if text[cursor..].starts_with("::") {
                    cursor += 2;
                } else {
                    break;
                }
            }
            if text[cursor..].starts_with('{') {
                // A group: the first segment of each item at depth one.
                let group_end = text[cursor..].find('}').map_or(text.len(), |e| cursor + e);
                for item in text[cursor + 1..group_end].split(',') {
                    let item = item.trim().trim_start_matches('{');
                    let first = identifier(item, 0);
                    if !first.is_empty() {
                        let mut grouped = path.clone();
                        grouped.push(first.to_string());
                        paths.push(grouped);
                    }
                }
            }
            paths.push(path);
        }
    }
    paths
}

/// The module graph of the crate in `dir`, with modules folded to their top-level
/// module when `top` is set.
fn module_graph(dir: &Path, top: bool) -> BTreeMap<Vec<String>, BTreeSet<Vec<String>>> {
    let src = dir.join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let mut texts: BTreeMap<Vec<String>, String> = BTreeMap::new();
    for file in &files {
        let text = std::fs::read_to_string(file).unwrap();
        let code = text.split("#[cfg(test)]").next().unwrap_or_default();
        texts
            .entry(module_of(&src, file))
            .or_default()
            .push_str(code);
    }
    let modules: BTreeSet<Vec<String>> = texts.keys().cloned().collect();
    let fold = |m: &[String]| -> Vec<String> {
        if top {
            m.iter().take(1).cloned().collect()
        } else {
            m.to_vec()
        }
    };
    let mut graph: BTreeMap<Vec<String>, BTreeSet<Vec<String>>> = BTreeMap::new();
    for (module, text) in &texts {
        let from = fold(module);
        graph.entry(from.clone()).or_default();
        for path in crate_paths(text) {
            let mut target: Vec<String> = if path[0] == "crate" {
                Vec::new()
            } else {
                module[..module.len().saturating_sub(1)].to_vec()
            };
            let mut rest = &path[1..];
            while rest.first().is_some_and(|s| s == "super") {
                target.pop();
                rest = &rest[1..];
            }
            target.extend(rest.iter().cloned());
            // The longest prefix that is a module.
            while !target.is_empty() && !modules.contains(&target) {
                target.pop();
            }
            let to = fold(&target);
            let related = to.starts_with(&from) || from.starts_with(&to);
            if !to.is_empty() && !from.is_empty() && !related {
                graph.get_mut(&from).unwrap().insert(to);
            }
        }
    }
    graph
}

/// The modules of every circle of `graph` (strongly connected components of more
/// than one module), by repeated reachability: small graphs, no recursion.
fn circles(graph: &BTreeMap<Vec<String>, BTreeSet<Vec<String>>>) -> Vec<BTreeSet<Vec<String>>> {
    let reach = |from: &Vec<String>| -> BTreeSet<Vec<String>> {
        let mut seen = BTreeSet::new();
        let mut pending = vec![from.clone()];
        while let Some(m) = pending.pop() {
            for next in graph.get(&m).into_iter().flatten() {
                if seen.insert(next.clone()) {
                    pending.push(next.clone());
                }
            }
        }
        seen
    };
    let reachable: BTreeMap<_, _> = graph.keys().map(|m| (m.clone(), reach(m))).collect();
    let mut found: Vec<BTreeSet<Vec<String>>> = Vec::new();
    for (m, from_m) in &reachable {
        if !from_m.contains(m) || found.iter().any(|c| c.contains(m)) {
            continue;
        }
        let circle: BTreeSet<Vec<String>> = from_m
            .iter()
            .filter(|other| reachable[*other].contains(m))
            .cloned()
            .collect();
        found.push(circle);
    }
    found
}

#[test]
fn no_crate_has_an_import_circle() {
    let root = workspace_root();
    let crates = crates(&root);
    assert!(crates.len() >= 10, "found only {crates:?}");
    let mut problems = Vec::new();
    for dir in &crates {
        for top in [false, true] {
            for circle in circles(&module_graph(dir, top)) {
                let names: Vec<String> = circle.iter().map(|m| m.join("::")).collect();
                problems.push(format!(
                    "{}: {}",
                    dir.strip_prefix(&root).unwrap().display(),
                    names.join(" <-> ")
                ));
            }
        }
    }
    assert!(
        problems.is_empty(),
        "import circles:\n{}",
        problems.join("\n")
    );
}

#[test]
fn the_check_finds_a_circle() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("src");
    std::fs::create_dir_all(src.join("a")).unwrap();
    std::fs::write(dir.path().join("Cargo.toml"), "").unwrap();
    std::fs::write(src.join("lib.rs"), "mod a;\nmod b;\nmod c;\n").unwrap();
    std::fs::write(src.join("a/mod.rs"), "mod inner;\nuse crate::{c::X, b};\n").unwrap();
    std::fs::write(src.join("a/inner.rs"), "use super::super::b::Y;\n").unwrap();
    std::fs::write(src.join("b.rs"), "pub fn f() { crate::a::inner::g() }\n").unwrap();
    // c uses a only in its tests, which do not count.
    std::fs::write(src.join("c.rs"), "#[cfg(test)]\nuse crate::a::Z;\n").unwrap();
    let flat = circles(&module_graph(dir.path(), false));
    let names = |m: &[&str]| m.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    assert_eq!(
        flat,
        [BTreeSet::from([names(&["a", "inner"]), names(&["b"])])]
    );
    let folded = circles(&module_graph(dir.path(), true));
    assert_eq!(folded, [BTreeSet::from([names(&["a"]), names(&["b"])])]);
}

//! The import graph of every library crate: a module may not depend, directly or
//! through others, on a module that depends on it. Nodes are a crate's top-level
//! modules (`src/x.rs` or `src/x/`); an edge `a → b` is any `crate::b` path in a's
//! files (`use` or inline, macro `$crate::` paths excluded). Run by `cargo xtask test
//! lint`; `cargo xtask imports` prints the graph.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

/// The library crates whose module graphs are checked.
const CRATES: [&str; 5] = ["controller-core", "fleet", "fmu", "c-api", "bench"];

type Graph = BTreeMap<String, BTreeSet<String>>;

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = fs::read_dir(dir) else { return };
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The top-level module a source file belongs to (`None` for lib.rs).
fn module_of(src: &Path, file: &Path) -> Option<String> {
    let rel = file.strip_prefix(src).ok()?;
    let first = rel
        .components()
        .next()?
        .as_os_str()
        .to_string_lossy()
        .into_owned();
    let name = first.trim_end_matches(".rs").to_string();
    (name != "lib" && name != "main").then_some(name)
}

/// Module names following `crate::` in `text` (comments and `$crate::` skipped).
fn crate_paths(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for line in text.lines() {
        let code = line.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(i) = rest.find("crate::") {
            let before = &rest[..i];
            let after = &rest[i + "crate::".len()..];
            let dollar = before.ends_with('$');
            let ident_char = |c: char| c.is_alphanumeric() || c == '_';
            let glued = before.chars().last().is_some_and(ident_char);
            if !dollar && !glued {
                let name: String = after.chars().take_while(|c| ident_char(*c)).collect();
                if !name.is_empty() {
                    out.insert(name);
                }
                // `use crate::{a, b::c}` groups
                if let Some(inner) = after.strip_prefix('{') {
                    let group = inner.split('}').next().unwrap_or("");
                    for part in group.split(',') {
                        let n: String =
                            part.trim().chars().take_while(|c| ident_char(*c)).collect();
                        if !n.is_empty() {
                            out.insert(n);
                        }
                    }
                }
            }
            rest = after;
        }
    }
    out
}

/// The module graph of the crate in `dir` (its `src/`).
pub fn graph(dir: &Path) -> Graph {
    let src = dir.join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut g = Graph::new();
    let mods: BTreeSet<String> = files.iter().filter_map(|f| module_of(&src, f)).collect();
    for f in &files {
        let Some(m) = module_of(&src, f) else {
            continue;
        };
        let text = fs::read_to_string(f).unwrap_or_default();
        let deps = g.entry(m.clone()).or_default();
        for d in crate_paths(&text) {
            if d != m && mods.contains(&d) {
                deps.insert(d);
            }
        }
    }
    g
}

/// A cycle of `g`, if there is one (as a list of modules, first = last).
pub fn cycle(g: &Graph) -> Option<Vec<String>> {
    fn visit(
        n: &str,
        g: &Graph,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(n.to_string(), 1);
        stack.push(n.to_string());
        for d in g.get(n).into_iter().flatten() {
            match state.get(d.as_str()).copied().unwrap_or(0) {
                1 => {
                    let i = stack.iter().position(|s| s == d).unwrap_or(0);
                    let mut c = stack[i..].to_vec();
                    c.push(d.clone());
                    return Some(c);
                }
                0 => {
                    if let Some(c) = visit(d, g, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(n.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for n in g.keys() {
        if state.get(n.as_str()).copied().unwrap_or(0) == 0 {
            if let Some(c) = visit(n, g, &mut state, &mut Vec::new()) {
                return Some(c);
            }
        }
    }
    None
}

/// Fails with the cycle when a crate's module graph has one; `print` shows the graphs.
pub fn check(root: &Path, print: bool) -> Result<(), String> {
    for c in CRATES {
        let g = graph(&root.join(c));
        if print {
            println!("{c}:");
            for (m, ds) in &g {
                println!(
                    "  {m} -> {}",
                    ds.iter().cloned().collect::<Vec<_>>().join(", ")
                );
            }
        }
        if let Some(cy) = cycle(&g) {
            return Err(format!("{c}: import circle {}", cy.join(" -> ")));
        }
    }
    println!("imports: no import circle in {}", CRATES.join(", "));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_paths_and_cycles() {
        let p = crate_paths("use crate::config::{A, B};\nuse crate::{robot, kinds::X};\nlet x = $crate::fields::F; // crate::comment\nfoo_crate::bar");
        assert_eq!(p, ["config", "kinds", "robot"].map(String::from).into());
        let mut g = Graph::new();
        g.entry("a".into()).or_default().insert("b".into());
        g.entry("b".into()).or_default().insert("c".into());
        assert_eq!(cycle(&g), None);
        g.entry("c".into()).or_default().insert("a".into());
        assert_eq!(cycle(&g).map(|c| c.len()), Some(4));
    }
}

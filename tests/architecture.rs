//! The library's layering: no import cycle between top-level modules (`src/<module>/` or
//! `src/<module>.rs`; the binary's files, `main.rs`, `cmd_*.rs` and `progress_cli.rs`, sit
//! above everything). A module uses another when its source names `crate::<other>`. And
//! the library does not print: what it has to say goes into its reports and warnings, and
//! the command line prints them.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn sources(p: &Path) -> Vec<PathBuf> {
    if p.is_file() {
        return vec![p.to_path_buf()];
    }
    let mut out = Vec::new();
    for e in std::fs::read_dir(p).unwrap() {
        out.extend(sources(&e.unwrap().path()));
    }
    out.retain(|f| f.extension().is_some_and(|e| e == "rs"));
    out
}

/// Top-level module -> the top-level modules its files name.
fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let binary =
        |n: &str| n == "main" || n == "lib" || n == "progress_cli" || n.starts_with("cmd_");
    let mut modules = BTreeMap::new();
    for e in std::fs::read_dir(&src).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_stem().unwrap().to_string_lossy().into_owned();
        if !binary(&name) && (p.is_dir() || p.extension().is_some_and(|x| x == "rs")) {
            modules.insert(name, p);
        }
    }
    let names: BTreeSet<String> = modules.keys().cloned().collect();
    let mut g = BTreeMap::new();
    for (m, p) in &modules {
        let mut uses = BTreeSet::new();
        for f in sources(p) {
            let text = std::fs::read_to_string(&f).unwrap();
            for (i, _) in text.match_indices("crate::") {
                let rest = &text[i + 7..];
                let id: String = rest
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                if &id != m && names.contains(&id) {
                    uses.insert(id);
                }
            }
        }
        g.insert(m.clone(), uses);
    }
    g
}

/// A cycle through `start`, if there is one: the path of modules back to it.
fn cycle_from(g: &BTreeMap<String, BTreeSet<String>>, start: &str) -> Option<Vec<String>> {
    let mut stack = vec![(start.to_string(), vec![start.to_string()])];
    let mut seen = BTreeSet::new();
    while let Some((m, path)) = stack.pop() {
        for n in &g[&m] {
            if n == start {
                let mut p = path.clone();
                p.push(n.clone());
                return Some(p);
            }
            if seen.insert(n.clone()) {
                let mut p = path.clone();
                p.push(n.clone());
                stack.push((n.clone(), p));
            }
        }
    }
    None
}

#[test]
fn top_level_modules_have_no_import_cycle() {
    let g = graph();
    assert!(g.len() > 10, "found only {:?}", g.keys());
    let cycles: Vec<String> = g
        .keys()
        .filter_map(|m| cycle_from(&g, m))
        .map(|c| c.join(" -> "))
        .collect();
    assert!(cycles.is_empty(), "import cycles: {cycles:#?}");
    // The bottom layers use nothing above them.
    for (low, above) in [
        (
            "geometry",
            ["model", "fit", "sensor", "learn", "population"],
        ),
        (
            "model",
            ["fit", "sensor", "learn", "population", "register"],
        ),
        (
            "sensor",
            ["fit", "learn", "population", "register", "render"],
        ),
    ] {
        for a in above {
            assert!(!g[low].contains(a), "{low} uses {a}");
        }
    }
}

#[test]
fn the_cycle_check_finds_a_cycle() {
    let mut g = BTreeMap::new();
    g.insert("a".to_string(), BTreeSet::from(["b".to_string()]));
    g.insert("b".to_string(), BTreeSet::from(["c".to_string()]));
    g.insert("c".to_string(), BTreeSet::from(["a".to_string()]));
    g.insert("d".to_string(), BTreeSet::from(["a".to_string()]));
    assert_eq!(cycle_from(&g, "a").unwrap(), ["a", "b", "c", "a"]);
    assert!(cycle_from(&g, "d").is_none());
}

#[test]
fn the_library_does_not_print() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut printing = Vec::new();
    for f in sources(&src) {
        let name = f.file_stem().unwrap().to_string_lossy().into_owned();
        let top = f.strip_prefix(&src).unwrap().components().count() == 1;
        if top && (name == "main" || name == "progress_cli" || name.starts_with("cmd_")) {
            continue;
        }
        let text = std::fs::read_to_string(&f).unwrap();
        // Test modules may print their diagnostics.
        let code = text.split("#[cfg(test)]").next().unwrap();
        for (k, line) in code.lines().enumerate() {
            let l = line.trim_start();
            if l.starts_with("//") {
                continue;
            }
            if ["println!(", "eprintln!(", "print!(", "eprint!("]
                .iter()
                .any(|m| l.contains(m))
            {
                printing.push(format!("{}:{}", f.display(), k + 1));
            }
        }
    }
    assert!(printing.is_empty(), "the library prints at {printing:#?}");
}

//! The library's layering: no import cycle between top-level modules (`src/<module>/` or
//! `src/<module>.rs`; the binary's files, `main.rs` and `cli/`, sit above everything). A module uses another when its source names `crate::<other>`. And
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

type Graph = BTreeMap<String, BTreeSet<String>>;

/// The modules in `dir` (`NAME.rs` or `NAME/`, but not those named in `skip`) -> the others
/// of them a file of theirs names after one of `prefixes(module, file)`.
fn module_graph(dir: &Path, skip: &[&str], prefixes: impl Fn(&str, &Path) -> Vec<String>) -> Graph {
    let mut modules = BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_stem().unwrap().to_string_lossy().into_owned();
        if !skip.contains(&name.as_str())
            && (p.is_dir() || p.extension().is_some_and(|x| x == "rs"))
        {
            modules.insert(name, p);
        }
    }
    let names: BTreeSet<String> = modules.keys().cloned().collect();
    let mut g = BTreeMap::new();
    for (m, p) in &modules {
        let mut uses = BTreeSet::new();
        for f in sources(p) {
            let text = std::fs::read_to_string(&f).unwrap();
            for prefix in prefixes(m, &f) {
                for (i, _) in text.match_indices(prefix.as_str()) {
                    let id: String = text[i + prefix.len()..]
                        .chars()
                        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                        .collect();
                    if &id != m && names.contains(&id) {
                        uses.insert(id);
                    }
                }
            }
        }
        g.insert(m.clone(), uses);
    }
    g
}

/// Top-level module -> the top-level modules its files name.
fn graph() -> Graph {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    module_graph(&src, &["main", "lib", "cli"], |_, _| vec!["crate::".into()])
}

/// A cycle through `start`, if there is one: the path of modules back to it.
fn cycle_from(g: &Graph, start: &str) -> Option<Vec<String>> {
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

/// The submodules of top-level module `top` (`src/<top>/<child>.rs` or `src/<top>/<child>/`)
/// -> the siblings their files name: `crate::<top>::<sibling>`, and `super::<sibling>` in a
/// file whose parent is `top` (a child file, or a child directory's `mod.rs`).
fn child_graph(top: &str) -> Graph {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src").join(top);
    module_graph(&dir, &["mod"], |m, f| {
        let mut p = vec![format!("crate::{top}::")];
        if f.parent() == Some(dir.as_path()) || f.ends_with(Path::new(m).join("mod.rs")) {
            p.push("super::".into());
        }
        p
    })
}

#[test]
fn the_operations_and_the_fit_have_no_import_cycle() {
    for top in ["ops", "fit"] {
        let g = child_graph(top);
        assert!(g.len() > 5, "{top}: found only {:?}", g.keys());
        let cycles: Vec<String> = g
            .keys()
            .filter_map(|m| cycle_from(&g, m))
            .map(|c| c.join(" -> "))
            .collect();
        assert!(cycles.is_empty(), "import cycles in {top}: {cycles:#?}");
    }
    // The check sees the uses it is meant to see.
    assert!(child_graph("ops")["measure"].contains("reconstruct"));
    assert!(child_graph("fit")["reconstruct"].contains("engine"));
}

#[test]
fn no_file_of_the_fit_is_over_800_lines() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/fit");
    let long: Vec<String> = sources(&dir)
        .into_iter()
        .filter_map(|f| {
            let n = std::fs::read_to_string(&f).unwrap().lines().count();
            (n > 800).then(|| format!("{} ({n} lines)", f.display()))
        })
        .collect();
    assert!(long.is_empty(), "files over 800 lines: {long:#?}");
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
        let rel = f.strip_prefix(&src).unwrap();
        if rel == Path::new("main.rs") || rel.starts_with("cli") {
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

#[test]
fn the_binary_is_thin() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let main = std::fs::read_to_string(src.join("main.rs")).unwrap();
    assert!(
        main.lines().count() <= 150,
        "main.rs has {} lines",
        main.lines().count()
    );
    let cmd: Vec<String> = std::fs::read_dir(&src)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("cmd_"))
        .collect();
    assert!(cmd.is_empty(), "command files outside src/cli/: {cmd:?}");
    // Every command file of the CLI calls the library; none holds a workflow of its own
    // (the longest, the demo and the truth tables, stay well under 200 lines).
    for f in sources(&src.join("cli")) {
        let n = std::fs::read_to_string(&f).unwrap().lines().count();
        assert!(n < 400, "{} has {n} lines", f.display());
    }
}

/// Functions (`fn NAME` at any indentation, to the closing brace at the same indentation)
/// longer than `max` lines in `text`.
fn long_functions(text: &str, max: usize) -> Vec<(String, usize)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    for (i, l) in lines.iter().enumerate() {
        let t = l.trim_start();
        let indent = l.len() - t.len();
        let t = t
            .trim_start_matches("pub(crate) ")
            .trim_start_matches("pub(super) ")
            .trim_start_matches("pub ")
            .trim_start_matches("const ");
        let Some(rest) = t.strip_prefix("fn ") else {
            continue;
        };
        if l.trim_end().ends_with(';') {
            continue;
        }
        let name: String = rest
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        let close = format!("{}}}", " ".repeat(indent));
        if let Some(j) = lines[i + 1..].iter().position(|m| m.trim_end() == close) {
            if j + 2 > max {
                out.push((name, j + 2));
            }
        }
    }
    out
}

#[test]
fn no_function_is_over_120_lines() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut long = Vec::new();
    for f in sources(&src) {
        let text = std::fs::read_to_string(&f).unwrap();
        for (name, n) in long_functions(&text, 120) {
            long.push(format!("{}: {name} ({n} lines)", f.display()));
        }
    }
    assert!(long.is_empty(), "functions over 120 lines: {long:#?}");
    // The scanner finds a long one.
    let body = "    x();\n".repeat(130);
    let text = format!("fn short() {{\n}}\n\npub fn long() {{\n{body}}}\n");
    assert_eq!(long_functions(&text, 120), [("long".to_string(), 132)]);
}

#[test]
fn reports_are_typed() {
    // Untyped JSON (`serde_json::Value`, `json!`) is left only where a file's layout is not
    // ours to type (third-party assets, user files parsed with per-field messages) or must
    // stay byte-identical (the recorded fixtures' metadata): at most 10 uses.
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut uses = Vec::new();
    for f in sources(&src) {
        let text = std::fs::read_to_string(&f).unwrap();
        let code = text.split("#[cfg(test)]").next().unwrap();
        for (k, line) in code.lines().enumerate() {
            if line.trim_start().starts_with("//") {
                continue;
            }
            let n = line.matches("serde_json::Value").count() + line.matches("json!").count();
            for _ in 0..n {
                uses.push(format!("{}:{}", f.display(), k + 1));
            }
        }
    }
    assert!(
        uses.len() <= 10,
        "{} untyped JSON uses: {uses:#?}",
        uses.len()
    );
}

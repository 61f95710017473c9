//! The import graph between the files of `src/`: no circle among the files of `analysis/` or of
//! `study/` (issue 37), so that each file can be read knowing only the files below it.
//!
//! A file imports another when it names a path into it: `use crate::a::b::{..}`, `super::x`,
//! `self::x`, a child module's name, or such a path inline in code. Test modules
//! (`#[cfg(test)] mod tests { .. }`), comments and declarations (`mod x;`) do not count.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

type Module = Vec<String>;

/// Every `.rs` file under `src` by its module path (`src/a/mod.rs` and `src/a.rs` are `a`).
fn modules(src: &Path) -> BTreeMap<Module, PathBuf> {
    let mut out = BTreeMap::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            if path.extension().is_none_or(|e| e != "rs") || path == src.join("main.rs") {
                continue;
            }
            let rel = path.strip_prefix(src).unwrap().with_extension("");
            let mut m: Module = rel
                .iter()
                .map(|s| s.to_string_lossy().into_owned())
                .collect();
            if m.last().is_some_and(|s| s == "mod" || s == "lib") {
                m.pop();
            }
            out.insert(m, path);
        }
    }
    out
}

/// The source without line comments and without `#[cfg(test)]` modules.
fn code(text: &str) -> String {
    let mut s: String = text
        .lines()
        .map(|l| l.split("//").next().unwrap())
        .collect::<Vec<_>>()
        .join("\n");
    while let Some(at) = s.find("#[cfg(test)]") {
        let rest = &s[at..];
        let Some(open) = rest.find('{').filter(|&o| rest[..o].contains("mod ")) else {
            s.replace_range(at..at + "#[cfg(test)]".len(), "");
            continue;
        };
        let mut depth = 0;
        let mut end = rest.len();
        for (i, c) in rest[open..].char_indices() {
            depth += match c {
                '{' => 1,
                '}' => -1,
                _ => 0,
            };
            if depth == 0 {
                end = open + i + 1;
                break;
            }
        }
        s.replace_range(at..at + end, "");
    }
    s
}

/// Every path of two or more segments in `code`, with `use` groups expanded
/// (`use a::{b, c::d}` gives `a::b` and `a::c::d`).
fn paths(code: &str) -> Vec<Vec<String>> {
    let chars: Vec<char> = code.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let starts = (chars[i].is_alphabetic() || chars[i] == '_')
            && (i == 0 || !(chars[i - 1].is_alphanumeric() || chars[i - 1] == '_'));
        if starts {
            let mut prefix = Vec::new();
            i = path_tree(&chars, i, &mut prefix, &mut out);
        } else {
            i += 1;
        }
    }
    out
}

/// Reads `seg::seg::..` from `i`, then a `{..}` group if one follows; pushes each full path.
fn path_tree(
    chars: &[char],
    mut i: usize,
    prefix: &mut Vec<String>,
    out: &mut Vec<Vec<String>>,
) -> usize {
    let depth = prefix.len();
    loop {
        let start = i;
        while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
            i += 1;
        }
        if i > start {
            prefix.push(chars[start..i].iter().collect());
        }
        if chars.get(i) == Some(&':') && chars.get(i + 1) == Some(&':') {
            i += 2;
            while chars.get(i).is_some_and(|c| c.is_whitespace()) {
                i += 1;
            }
            if chars.get(i) == Some(&'{') {
                i += 1;
                loop {
                    while chars.get(i).is_some_and(|c| c.is_whitespace() || *c == ',') {
                        i += 1;
                    }
                    match chars.get(i) {
                        None => break,
                        Some('}') => {
                            i += 1;
                            break;
                        }
                        Some(c) if c.is_alphabetic() || *c == '_' => {
                            i = path_tree(chars, i, prefix, out);
                        }
                        Some(_) => i += 1,
                    }
                }
                break;
            }
            continue;
        }
        if prefix.len() > 1 {
            out.push(prefix.clone());
        }
        break;
    }
    prefix.truncate(depth);
    i
}

/// The file a path in module `from` leads into: the longest module prefix of the path.
fn resolve(
    path: &[String],
    from: &Module,
    all: &BTreeMap<Module, PathBuf>,
    children: &BTreeSet<String>,
) -> Option<Module> {
    let mut at = match path[0].as_str() {
        "crate" => Vec::new(),
        "self" => from.clone(),
        "super" => from[..from.len().saturating_sub(1)].to_vec(),
        child if children.contains(child) => [from.clone(), vec![child.to_string()]].concat(),
        _ => return None,
    };
    let mut rest = &path[1..];
    while rest.first().is_some_and(|s| s == "super") {
        at.pop();
        rest = &rest[1..];
    }
    for seg in rest {
        let next = [at.clone(), vec![seg.clone()]].concat();
        if !all.contains_key(&next) {
            break;
        }
        at = next;
    }
    Some(at)
}

/// Edges between files: module -> the modules it imports from.
fn graph(src: &Path) -> BTreeMap<Module, BTreeSet<Module>> {
    let all = modules(src);
    let mut edges = BTreeMap::new();
    for (m, file) in &all {
        let code = code(&std::fs::read_to_string(file).unwrap());
        let children: BTreeSet<String> = all
            .keys()
            .filter(|k| k.len() == m.len() + 1 && k.starts_with(m))
            .map(|k| k.last().unwrap().clone())
            .collect();
        let to: BTreeSet<Module> = paths(&code)
            .iter()
            .filter_map(|p| resolve(p, m, &all, &children))
            .filter(|t| t != m && all.contains_key(t))
            .collect();
        edges.insert(m.clone(), to);
    }
    edges
}

/// The circles (strongly connected sets of two or more files) among the modules under `under`.
fn circles(edges: &BTreeMap<Module, BTreeSet<Module>>, under: &str) -> Vec<Vec<String>> {
    let inside: Vec<&Module> = edges
        .keys()
        .filter(|m| m.first().is_some_and(|s| s == under))
        .collect();
    let reach = |from: &Module| {
        let mut seen = BTreeSet::new();
        let mut stack = vec![from.clone()];
        while let Some(m) = stack.pop() {
            for t in &edges[&m] {
                if t.first().is_some_and(|s| s == under) && seen.insert(t.clone()) {
                    stack.push(t.clone());
                }
            }
        }
        seen
    };
    let reaches: BTreeMap<&Module, BTreeSet<Module>> =
        inside.iter().map(|m| (*m, reach(m))).collect();
    let mut out: BTreeSet<Vec<String>> = BTreeSet::new();
    for a in &inside {
        let set: Vec<String> = inside
            .iter()
            .filter(|b| a == *b || (reaches[a].contains(**b) && reaches[*b].contains(*a)))
            .map(|b| b.join("::"))
            .collect();
        if set.len() > 1 {
            out.insert(set);
        }
    }
    out.into_iter().collect()
}

fn write(dir: &Path, file: &str, text: &str) {
    let path = dir.join(file);
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, text).unwrap();
}

#[test]
fn no_circle_of_imports_in_analysis_or_study() {
    let edges = graph(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"));
    assert!(
        edges.len() > 100,
        "the graph missed the source files: {}",
        edges.len()
    );
    for under in ["analysis", "study"] {
        let found = circles(&edges, under);
        assert!(
            found.is_empty(),
            "circles of imports in {under}/: {found:?}"
        );
    }
}

#[test]
fn the_graph_sees_each_kind_of_import() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path();
    write(src, "lib.rs", "pub mod a;\n");
    write(
        src,
        "a/mod.rs",
        "mod b;\nmod c;\nmod d;\npub use b::Thing;\n",
    );
    // b -> c through a use group, c -> d inline, d -> b through super.
    write(
        src,
        "a/b.rs",
        "use crate::a::{c::{self, Other}, d};\npub struct Thing;\n",
    );
    write(
        src,
        "a/c.rs",
        "pub fn f() { super::d::g() }\n// crate::a::b is a comment\n",
    );
    write(
        src,
        "a/d.rs",
        "pub fn g() {}\n#[cfg(test)]\nmod tests {\n    use super::super::b::Thing;\n}\n",
    );
    let edges = graph(src);
    let m = |s: &str| s.split("::").map(String::from).collect::<Module>();
    assert_eq!(edges[&m("a")], BTreeSet::from([m("a::b")]));
    assert_eq!(edges[&m("a::b")], BTreeSet::from([m("a::c"), m("a::d")]));
    assert_eq!(edges[&m("a::c")], BTreeSet::from([m("a::d")]));
    assert!(
        edges[&m("a::d")].is_empty(),
        "a test module is not an import"
    );
    assert!(circles(&edges, "a").is_empty());
    write(src, "a/d.rs", "pub fn g() { super::super::a::b::Thing; }\n");
    let found = circles(&graph(src), "a");
    assert_eq!(found, vec![vec!["a::b", "a::c", "a::d"]]);
}

//! Guards the layout of the library, read from its source: anyhow only at the command
//! line's edge (typed errors below it), and no module that imports one that imports it
//! back. Breaks when a stage starts returning `anyhow::Result` again, or when two modules
//! start to lean on each other (as the network and the training sets once did, through
//! `Sample` one way and `FeatureScale` the other).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Every `.rs` file under `src/`, with its module path (`experiment::cycle`, `cell` for
/// `cell/mod.rs`, `lib` and `main` for the crate roots).
fn modules() -> Vec<(String, PathBuf)> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    walk(&root, &mut files);
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let rel = p.strip_prefix(&root).unwrap().with_extension("");
            let mut parts: Vec<String> = rel
                .components()
                .map(|c| c.as_os_str().to_string_lossy().into_owned())
                .collect();
            if parts.last().is_some_and(|l| l == "mod") {
                parts.pop();
            }
            (parts.join("::"), p)
        })
        .collect()
}

/// The code of a file without its unit tests (what follows `#[cfg(test)]`, which is
/// last in every file here) and without its comments.
fn code(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let text = text.split("#[cfg(test)]").next().unwrap_or("");
    text.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn anyhow_is_confined_to_the_command_line() {
    let outside: Vec<String> = modules()
        .into_iter()
        .filter(|(m, _)| m != "main" && m != "cli" && !m.starts_with("cli::"))
        .filter(|(_, p)| code(p).contains("anyhow"))
        .map(|(m, _)| m)
        .collect();
    assert!(
        outside.is_empty(),
        "anyhow used outside cli and main.rs: {outside:?}"
    );
}

/// The paths a `use` tree names, its braces spelled out: `a::{b, c::{d, e}}` gives
/// `a::b`, `a::c::d`, `a::c::e` (and `self` the prefix itself).
fn expand(tree: &str) -> Vec<String> {
    let tree = tree.trim();
    let Some(open) = tree.find('{') else {
        return vec![tree.trim_end_matches("::self").to_string()];
    };
    let prefix = tree[..open].trim_end_matches("::");
    let inner = &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())];
    let (mut items, mut depth, mut start) = (Vec::new(), 0, 0);
    for (i, ch) in inner.char_indices() {
        match ch {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                items.push(&inner[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    items.push(&inner[start..]);
    items
        .into_iter()
        .filter(|s| !s.trim().is_empty())
        .flat_map(|item| {
            let item = item.trim();
            if item == "self" {
                vec![prefix.to_string()]
            } else {
                expand(item)
                    .into_iter()
                    .map(|p| format!("{prefix}::{p}"))
                    .collect()
            }
        })
        .collect()
}

/// The paths of the crate a file names: its `use crate::…` and `use super::…` trees,
/// and the `crate::a::b` paths written inline.
fn named_paths(module: &str, code: &str) -> Vec<String> {
    let parent: Vec<&str> = module.split("::").collect();
    let parent = parent[..parent.len().saturating_sub(1)].join("::");
    let mut out = Vec::new();
    for stmt in code.split(';') {
        let s = stmt.trim();
        let s = s.strip_prefix("pub ").unwrap_or(s);
        if let Some(tree) = s.strip_prefix("use crate::") {
            out.extend(expand(tree));
        } else if let Some(tree) = s.strip_prefix("use super::") {
            out.extend(expand(tree).into_iter().map(|p| {
                if parent.is_empty() {
                    p
                } else {
                    format!("{parent}::{p}")
                }
            }));
        }
    }
    let mut rest = code;
    while let Some(i) = rest.find("crate::") {
        rest = &rest[i + "crate::".len()..];
        let path: String = rest
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_' || *c == ':')
            .collect();
        out.push(path.trim_end_matches(':').to_string());
    }
    out
}

/// The first cycle of a directed graph, if it has one (depth-first search).
fn find_cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        n: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(n.to_string(), 1);
        stack.push(n.to_string());
        for m in graph.get(n).into_iter().flatten() {
            match state.get(m.as_str()).copied().unwrap_or(0) {
                1 => {
                    let at = stack.iter().position(|s| s == m).unwrap();
                    let mut cycle = stack[at..].to_vec();
                    cycle.push(m.clone());
                    return Some(cycle);
                }
                0 => {
                    if let Some(c) = visit(m, graph, state, stack) {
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
    for n in graph.keys() {
        if state.get(n.as_str()).copied().unwrap_or(0) == 0 {
            let mut stack = Vec::new();
            if let Some(c) = visit(n, graph, &mut state, &mut stack) {
                return Some(c);
            }
        }
    }
    None
}

/// No import cycle at two levels: among the crate's top-level modules (a module and its
/// children count as one), and among the children of each module (siblings such as
/// `experiment::summary` and `experiment::table`). A parent and its own children may
/// use each other: the parent declares and re-exports them, they use its types.
#[test]
fn no_module_imports_one_that_imports_it_back() {
    let modules = modules();
    let known: BTreeSet<&str> = modules.iter().map(|(m, _)| m.as_str()).collect();
    let resolve = |path: &str| -> Option<String> {
        let parts: Vec<&str> = path.split("::").collect();
        (1..=parts.len())
            .rev()
            .map(|k| parts[..k].join("::"))
            .find(|c| known.contains(c.as_str()))
    };
    let mut top: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut siblings: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut edges = 0;
    for (module, path) in &modules {
        if module == "lib" || module == "main" {
            continue;
        }
        for target in named_paths(module, &code(path))
            .iter()
            .filter_map(|p| resolve(p))
        {
            let (a, b) = (module.as_str(), target.as_str());
            if a == b {
                continue;
            }
            edges += 1;
            let (ta, tb) = (a.split("::").next().unwrap(), b.split("::").next().unwrap());
            if ta != tb {
                top.entry(ta.into()).or_default().insert(tb.into());
            }
            // Siblings: the same parent, and each reached at the same depth.
            let (pa, pb) = (a.rsplit_once("::"), b.rsplit_once("::"));
            if let (Some((pa, _)), Some((pb, _))) = (pa, pb)
                && pa == pb
            {
                siblings.entry(a.into()).or_default().insert(b.into());
            }
        }
    }
    assert!(edges > 100, "the source was read: {edges} imports");
    assert!(
        top.get("experiment").is_some_and(|t| t.contains("vision")),
        "an import known to exist is seen: {top:?}"
    );
    assert_eq!(
        find_cycle(&top),
        None,
        "top-level modules import each other"
    );
    assert_eq!(
        find_cycle(&siblings),
        None,
        "sibling modules import each other"
    );
}

#[test]
fn the_cycle_finder_finds_a_planted_cycle() {
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (a, b) in [("a", "b"), ("b", "c"), ("c", "a"), ("c", "d")] {
        g.entry(a.into()).or_default().insert(b.into());
    }
    let cycle = find_cycle(&g).expect("a -> b -> c -> a");
    assert_eq!(cycle.first(), cycle.last());
    assert_eq!(cycle.len(), 4);
    g.get_mut("c").unwrap().remove("a");
    assert_eq!(find_cycle(&g), None);
    assert_eq!(
        expand("robot::{self, InsertRequest, arm::{Frame, home}}"),
        [
            "robot",
            "robot::InsertRequest",
            "robot::arm::Frame",
            "robot::arm::home"
        ]
    );
}

/// The names of the types a file declares at its top level (structs, enums, traits,
/// aliases), public or not.
fn type_names(path: &Path) -> Vec<String> {
    code(path)
        .lines()
        .filter_map(|l| {
            let l = ["pub ", "pub(crate) ", "pub(super) "]
                .iter()
                .find_map(|v| l.strip_prefix(v))
                .unwrap_or(l);
            let rest = ["struct ", "enum ", "trait ", "type "]
                .iter()
                .find_map(|k| l.strip_prefix(k))?;
            let name: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            (!name.is_empty()).then_some(name)
        })
        .collect()
}

/// Two types of one name in two modules make a reader ask which is meant (the cycle's
/// `ZoneFrame` beside vision's, the job's `Cell` beside the `cell` module), so each name
/// is given once. Allowed twice: `Args`, which clap's convention gives each command's
/// module, and `Result`, a module's alias for its own error.
#[test]
fn each_type_name_means_one_thing() {
    let mut seen: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for (module, path) in modules() {
        for name in type_names(&path) {
            seen.entry(name).or_default().push(module.clone());
        }
    }
    let twice: Vec<String> = seen
        .into_iter()
        .filter(|(name, places)| places.len() > 1 && name != "Args" && name != "Result")
        .map(|(name, places)| format!("{name} in {}", places.join(", ")))
        .collect();
    assert!(twice.is_empty(), "type names given twice: {twice:#?}");
}

/// The modules the table of ARCHITECTURE.md's "The module tree" names, one a row, in
/// its first cell (`experiment::outputs`).
fn architecture_modules() -> Vec<String> {
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("ARCHITECTURE.md"))
            .unwrap();
    let tree = text
        .split("## The module tree")
        .nth(1)
        .expect("ARCHITECTURE.md has a section \"The module tree\"");
    let tree = tree.split("\n## ").next().unwrap_or("");
    tree.lines()
        .filter_map(|l| l.strip_prefix("| `"))
        .filter_map(|l| l.split('`').next())
        .map(str::to_string)
        .collect()
}

/// A newcomer reads the house from ARCHITECTURE.md: its table is the module tree, every
/// module once and no module that is not there, so a moved or new file changes it.
#[test]
fn the_architecture_table_is_the_module_tree() {
    let tree: BTreeSet<String> = modules()
        .into_iter()
        .map(|(m, _)| m)
        .filter(|m| m != "lib" && m != "main")
        .collect();
    let rows = architecture_modules();
    let table: BTreeSet<String> = rows.iter().cloned().collect();
    assert_eq!(rows.len(), table.len(), "a module named twice: {rows:?}");
    let missing: Vec<&String> = tree.difference(&table).collect();
    let stale: Vec<&String> = table.difference(&tree).collect();
    assert!(
        missing.is_empty() && stale.is_empty(),
        "ARCHITECTURE.md's module tree lacks {missing:?} and names {stale:?}, which are not modules"
    );
}

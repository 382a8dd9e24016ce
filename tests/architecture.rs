//! The module structure the README's Architecture section draws: modules follow the data flow,
//! no module imports a sibling that imports it back (at any depth), and the models and analyses
//! do not depend on how results are written (`output`, `plot`) or on the commands (`tasks`,
//! `cli`). Read from the `crate::…` and `super::…` paths of the sources (comments and unit-test
//! modules excluded).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Top-level modules that only commands may use: writers and the commands themselves.
const UPPER: [&str; 4] = ["output", "plot", "tasks", "cli"];

/// Whether module `from` may use `to`, one of [`UPPER`]: the command line anything, the
/// commands anything but the command line, plots the writers' files; everything else none.
fn may_use(from: &str, to: &str) -> bool {
    match from {
        "cli" => true,
        "tasks" => to != "cli",
        "plot" => to == "output",
        _ => false,
    }
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a source file: `src/a/b.rs` and `src/a/b/mod.rs` are `a::b`.
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut m: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if matches!(m.last().map(String::as_str), Some("mod" | "lib" | "main")) {
        m.pop();
    }
    m
}

/// The code of a file without comments and without its trailing `#[cfg(test)] mod tests`.
fn code(text: &str) -> String {
    let text = match text.find("#[cfg(test)]\nmod tests") {
        Some(i) => &text[..i],
        None => text,
    };
    text.lines()
        .map(|l| match l.find("//") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Every path written after `crate::` or `super::` (use-tree braces expanded), each as its
/// segments relative to the crate root.
fn referenced_paths(code: &str, module: &[String]) -> Vec<Vec<String>> {
    let bytes: Vec<char> = code.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let rest: String = bytes[i..bytes.len().min(i + 7)].iter().collect();
        let preceded_by_ident =
            i > 0 && (bytes[i - 1].is_alphanumeric() || bytes[i - 1] == '_' || bytes[i - 1] == ':');
        if !preceded_by_ident && (rest.starts_with("crate::") || rest.starts_with("super::")) {
            let mut base: Vec<String> = Vec::new();
            let mut j = i;
            if rest.starts_with("crate::") {
                j += 5;
            } else {
                base = module.to_vec();
                while bytes[j..].iter().collect::<String>().starts_with("super::") {
                    base.pop();
                    j += 7;
                }
                j -= 2;
            }
            // `j` is at the `::` after `crate`/`super`: the tree starts with an empty prefix
            let (paths, end) = use_tree(&bytes, j);
            for p in paths {
                let mut full = base.clone();
                full.extend(p);
                out.push(full);
            }
            i = end.max(i + 1);
        } else {
            i += 1;
        }
    }
    out
}

/// Parses `a::b::{c, d::e}` at `i`: the paths it names and where it ends.
fn use_tree(s: &[char], mut i: usize) -> (Vec<Vec<String>>, usize) {
    let mut prefix = Vec::new();
    loop {
        let start = i;
        while i < s.len() && (s[i].is_alphanumeric() || s[i] == '_') {
            i += 1;
        }
        if i > start {
            prefix.push(s[start..i].iter().collect::<String>());
        }
        if i + 1 < s.len() && s[i] == ':' && s[i + 1] == ':' {
            i += 2;
            if i < s.len() && s[i] == '{' {
                i += 1;
                let mut paths = Vec::new();
                loop {
                    while i < s.len() && (s[i].is_whitespace() || s[i] == ',') {
                        i += 1;
                    }
                    if i >= s.len() || s[i] == '}' {
                        break;
                    }
                    let (sub, end) = use_tree(s, i);
                    for p in sub {
                        let mut full = prefix.clone();
                        full.extend(p);
                        paths.push(full);
                    }
                    i = end;
                    // skip `as name` and anything up to the next item
                    while i < s.len() && s[i] != ',' && s[i] != '}' {
                        i += 1;
                    }
                }
                return (paths, i + 1);
            }
            continue;
        }
        return (vec![prefix], i);
    }
}

/// module → the modules it uses (the longest known module prefix of each referenced path).
fn dependencies() -> BTreeMap<Vec<String>, BTreeSet<Vec<String>>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let modules: BTreeSet<Vec<String>> = files.iter().map(|f| module_of(&src, f)).collect();
    let mut deps: BTreeMap<Vec<String>, BTreeSet<Vec<String>>> = BTreeMap::new();
    for f in &files {
        let m = module_of(&src, f);
        if m.last()
            .is_some_and(|l| l == "tests" || l.ends_with("_tests"))
        {
            continue; // unit-test modules may reach across
        }
        let text = std::fs::read_to_string(f).unwrap();
        for p in referenced_paths(&code(&text), &m) {
            let target = (0..=p.len())
                .rev()
                .map(|n| p[..n].to_vec())
                .find(|q| modules.contains(q))
                .unwrap_or_default();
            if !target.is_empty() && target != m {
                deps.entry(m.clone()).or_default().insert(target);
            }
        }
    }
    assert!(
        deps.len() > 100,
        "only {} modules with dependencies read",
        deps.len()
    );
    deps
}

/// For every parent module, the edges between its children that the dependencies induce.
fn sibling_edges(
    deps: &BTreeMap<Vec<String>, BTreeSet<Vec<String>>>,
) -> BTreeMap<Vec<String>, BTreeSet<(String, String)>> {
    let mut edges: BTreeMap<Vec<String>, BTreeSet<(String, String)>> = BTreeMap::new();
    for (from, tos) in deps {
        for to in tos {
            let common = from.iter().zip(to).take_while(|(a, b)| a == b).count();
            if common < from.len() && common < to.len() {
                edges
                    .entry(from[..common].to_vec())
                    .or_default()
                    .insert((from[common].clone(), to[common].clone()));
            }
        }
    }
    edges
}

/// A cycle among `edges`, if any (depth-first search).
fn find_cycle(edges: &BTreeSet<(String, String)>) -> Option<Vec<String>> {
    fn visit(
        n: &str,
        edges: &BTreeSet<(String, String)>,
        stack: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(k) = stack.iter().position(|s| s == n) {
            let mut c = stack[k..].to_vec();
            c.push(n.to_string());
            return Some(c);
        }
        if done.contains(n) {
            return None;
        }
        stack.push(n.to_string());
        for (_, to) in edges.iter().filter(|(f, _)| f == n) {
            if let Some(c) = visit(to, edges, stack, done) {
                return Some(c);
            }
        }
        stack.pop();
        done.insert(n.to_string());
        None
    }
    let mut done = BTreeSet::new();
    edges
        .iter()
        .find_map(|(f, _)| visit(f, edges, &mut Vec::new(), &mut done))
}

#[test]
fn no_module_imports_a_sibling_that_imports_it_back() {
    let cycles: Vec<String> = sibling_edges(&dependencies())
        .iter()
        .filter_map(|(parent, e)| {
            find_cycle(e).map(|c| format!("in crate::{}: {}", parent.join("::"), c.join(" → ")))
        })
        .collect();
    assert!(cycles.is_empty(), "import cycles:\n{}", cycles.join("\n"));
}

#[test]
fn models_and_analyses_do_not_depend_on_writers_or_commands() {
    let mut wrong = Vec::new();
    for (from, tos) in dependencies() {
        let top = from[0].as_str();
        for to in tos {
            let target = to[0].as_str();
            let upper_target = UPPER.contains(&target);
            let allowed = !upper_target || target == top || may_use(top, target);
            if !allowed {
                wrong.push(format!(
                    "crate::{} uses crate::{}",
                    from.join("::"),
                    to.join("::")
                ));
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// The checks read what they should: a known dependency is found, and a planted cycle is found.
#[test]
fn the_reader_sees_known_dependencies_and_cycles() {
    let deps = dependencies();
    let run = vec!["tasks".to_string(), "run".to_string(), "tables".to_string()];
    assert!(deps[&run].contains(&vec!["output".to_string()]));
    let sweep = vec!["tasks".to_string(), "sweep".to_string()];
    assert!(deps[&sweep].contains(&vec!["guideway".into(), "moving_load_series".into()]));
    assert!(deps[&run].contains(&vec!["tasks".into(), "run".into(), "estimates".into()]));
    let planted: BTreeSet<(String, String)> = [("a", "b"), ("b", "c"), ("c", "a")]
        .iter()
        .map(|(x, y)| (x.to_string(), y.to_string()))
        .collect();
    assert_eq!(find_cycle(&planted).unwrap().len(), 4);
    // the top level is layered: output uses analysis (what it writes), never the reverse
    let top = &sibling_edges(&deps)[&Vec::<String>::new()];
    assert!(top.contains(&("output".into(), "analysis".into())));
    assert!(!top.contains(&("analysis".into(), "output".into())));
    let m = vec!["x".to_string(), "y".to_string()];
    assert_eq!(
        referenced_paths("use super::{a::B, c};\nuse crate::d::{e, f::G as H};", &m),
        [
            vec!["x", "a", "B"],
            vec!["x", "c"],
            vec!["d", "e"],
            vec!["d", "f", "G"]
        ]
        .map(|v| v.iter().map(|s| s.to_string()).collect::<Vec<_>>())
    );
}

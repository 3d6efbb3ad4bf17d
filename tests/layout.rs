//! The house's layout (issue #17): no circle of imports among the modules
//! of the root crate or of the runtime crate. A module's references to
//! `crate::` and `super::` paths (outside comments and its unit tests) are
//! its arrows; a module referring to its own parent is not an arrow (the
//! parent holds the shared types), and a circle is a set of modules each
//! reachable from the others.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use crate::util;

/// Module path (`["polytope", "hull"]`) of a source file under `src`.
fn module_of(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel
        .with_extension("")
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if matches!(parts.last().map(String::as_str), Some("mod" | "lib")) {
        parts.pop();
    }
    parts
}

fn sources(dir: &Path, root: &Path, out: &mut Vec<(Vec<String>, String)>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, root, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            let text = std::fs::read_to_string(&p).unwrap();
            out.push((module_of(p.strip_prefix(root).unwrap()), text));
        }
    }
}

/// The arrows of one crate: module -> modules it refers to.
fn arrows(src: &Path) -> BTreeMap<Vec<String>, BTreeSet<Vec<String>>> {
    let mut files = Vec::new();
    sources(src, src, &mut files);
    let modules: BTreeSet<Vec<String>> = files.iter().map(|(m, _)| m.clone()).collect();
    let resolve = |path: &[String]| {
        (1..=path.len())
            .rev()
            .map(|n| path[..n].to_vec())
            .find(|p| modules.contains(p))
    };
    let mut out = BTreeMap::new();
    for (me, text) in &files {
        let code: String = text
            .split("#[cfg(test)]\nmod tests")
            .next()
            .unwrap()
            .lines()
            .filter(|l| !l.trim_start().starts_with("//"))
            .collect::<Vec<_>>()
            .join("\n");
        let parent: Vec<String> = me[..me.len().saturating_sub(1)].to_vec();
        let mut to = BTreeSet::new();
        for (at, _) in code
            .match_indices("crate::")
            .chain(code.match_indices("super::"))
        {
            let rest = &code[at..];
            let (base, rest) = if let Some(r) = rest.strip_prefix("crate::") {
                (Vec::new(), r)
            } else {
                (parent.clone(), &rest["super::".len()..])
            };
            // `a::b::c` or `{a, b::c, ...}`.
            let items: Vec<&str> = if let Some(group) = rest.strip_prefix('{') {
                group.split('}').next().unwrap().split(',').collect()
            } else {
                vec![rest]
            };
            for item in items {
                let segs: Vec<String> = item
                    .trim()
                    .split("::")
                    .map(|s| {
                        s.chars()
                            .take_while(|c| c.is_alphanumeric() || *c == '_')
                            .collect::<String>()
                    })
                    .take_while(|s| !s.is_empty() && s != "self")
                    .collect();
                let full: Vec<String> = base.iter().cloned().chain(segs).collect();
                if let Some(m) = resolve(&full)
                    && &m != me
                    && m != parent
                {
                    to.insert(m);
                }
            }
        }
        out.insert(me.clone(), to);
    }
    out
}

/// Modules on a circle of arrows (those that reach themselves).
fn on_circles(g: &BTreeMap<Vec<String>, BTreeSet<Vec<String>>>) -> Vec<String> {
    let mut found = Vec::new();
    for start in g.keys() {
        let mut seen = BTreeSet::new();
        let mut stack: Vec<&Vec<String>> = g[start].iter().collect();
        while let Some(m) = stack.pop() {
            if m == start {
                found.push(start.join("::"));
                break;
            }
            if seen.insert(m.clone()) {
                stack.extend(g.get(m).into_iter().flatten());
            }
        }
    }
    found
}

#[test]
fn no_circle_of_imports_in_either_crate() {
    for src in ["src", "lookup/src"] {
        let g = arrows(&util::root().join(src));
        assert!(g.len() > 5, "{src}: {} modules found", g.len());
        let circles = on_circles(&g);
        assert!(
            circles.is_empty(),
            "{src}: modules on a circle of imports: {circles:?}"
        );
    }
}

/// The detector itself sees a circle: two modules referring to each other.
#[test]
fn the_circle_detector_sees_a_circle() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path();
    std::fs::create_dir(src.join("p")).unwrap();
    std::fs::write(src.join("lib.rs"), "pub mod p;\n").unwrap();
    std::fs::write(src.join("p/mod.rs"), "pub mod a;\npub mod b;\n").unwrap();
    std::fs::write(src.join("p/a.rs"), "use super::b::f;\n").unwrap();
    std::fs::write(
        src.join("p/b.rs"),
        "use super::{a, HRep};\n// crate::p::a\n",
    )
    .unwrap();
    let g = arrows(src);
    assert_eq!(on_circles(&g), vec!["p::a".to_string(), "p::b".to_string()]);
    std::fs::write(src.join("p/b.rs"), "use super::HRep;\n// super::a\n").unwrap();
    assert!(on_circles(&arrows(src)).is_empty());
}

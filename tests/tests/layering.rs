//! The layering of docs/architecture.md, checked on the sources: no module of
//! any crate imports another in a circle, and each product crate depends only
//! on the layers below it (articd on neither the simulators nor the lab).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Every workspace member's source directory (`src/`, or the member itself
/// when its library sits at its root), from the workspace manifest.
fn sources() -> Vec<PathBuf> {
    let text = std::fs::read_to_string(root().join("Cargo.toml")).unwrap();
    let v: toml::Value = toml::from_str(&text).unwrap();
    let members = v["workspace"]["members"].as_array().expect("workspace members");
    assert!(members.len() > 1, "{members:?}");
    members
        .iter()
        .map(|m| {
            let dir = root().join(m.as_str().unwrap());
            if dir.join("src").is_dir() {
                dir.join("src")
            } else {
                dir
            }
        })
        .collect()
}

/// The top-level modules of a crate and the ones each refers to (`crate::m`,
/// `super::m` from a top-level file), outside comments and its `tests` module.
fn module_graph(dir: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut g = BTreeMap::new();
    for entry in std::fs::read_dir(dir).expect("a source directory") {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "rs") {
            continue;
        }
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let text = std::fs::read_to_string(&path).unwrap();
        let code = text.split("#[cfg(test)]\nmod tests").next().unwrap();
        let mut uses = BTreeSet::new();
        for line in code.lines().filter(|l| !l.trim_start().starts_with("//")) {
            for prefix in ["crate::", "super::"] {
                for (i, _) in line.match_indices(prefix) {
                    let rest = &line[i + prefix.len()..];
                    let m: String = rest
                        .chars()
                        .take_while(|c| c.is_ascii_lowercase() || *c == '_')
                        .collect();
                    if !m.is_empty() && m != name {
                        uses.insert(m);
                    }
                }
            }
        }
        g.insert(name, uses);
    }
    g
}

/// A cycle in `g`, if there is one.
fn cycle(g: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        g: &BTreeMap<String, BTreeSet<String>>,
        u: &str,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(i) = path.iter().position(|p| p == u) {
            let mut c = path[i..].to_vec();
            c.push(u.to_string());
            return Some(c);
        }
        if done.contains(u) {
            return None;
        }
        path.push(u.to_string());
        for v in g.get(u).into_iter().flatten().filter(|v| g.contains_key(*v)) {
            if let Some(c) = visit(g, v, path, done) {
                return Some(c);
            }
        }
        path.pop();
        done.insert(u.to_string());
        None
    }
    let mut done = BTreeSet::new();
    g.keys().find_map(|u| visit(g, u, &mut Vec::new(), &mut done))
}

#[test]
fn no_module_imports_another_in_a_circle() {
    for dir in sources() {
        let g = module_graph(&dir);
        assert!(!g.is_empty(), "{}: no modules found", dir.display());
        assert_eq!(cycle(&g), None, "{}: modules in a circle", dir.display());
    }
}

#[test]
fn the_cycle_check_finds_a_circle() {
    let g: BTreeMap<String, BTreeSet<String>> = [("a", "b"), ("b", "c"), ("c", "a"), ("d", "a")]
        .into_iter()
        .map(|(a, b)| (a.to_string(), BTreeSet::from([b.to_string()])))
        .collect();
    assert_eq!(cycle(&g).map(|c| c.len()), Some(4));
}

/// The `artic-*` crates a manifest's `[dependencies]` (not dev-dependencies) name.
fn normal_dependencies(manifest: &str) -> BTreeSet<String> {
    let text = std::fs::read_to_string(root().join(manifest)).unwrap();
    let v: toml::Value = toml::from_str(&text).unwrap();
    v.get("dependencies")
        .and_then(|d| d.as_table())
        .map(|t| t.keys().filter(|k| k.starts_with("artic")).cloned().collect())
        .unwrap_or_default()
}

#[test]
fn each_crate_depends_only_on_the_layers_below_it() {
    let set = |xs: &[&str]| xs.iter().map(|s| s.to_string()).collect::<BTreeSet<_>>();
    let below = [
        ("solver/Cargo.toml", set(&[])),
        ("solver/protocol/Cargo.toml", set(&["artic-solver"])),
        ("solver/runtime/Cargo.toml", set(&["artic-solver", "artic-protocol"])),
        (
            "solver/worker/Cargo.toml",
            set(&["artic-solver", "artic-protocol", "artic-runtime"]),
        ),
        (
            "daemon/Cargo.toml",
            set(&["artic-solver", "artic-protocol", "artic-runtime"]),
        ),
        (
            "daemon/arm/Cargo.toml",
            set(&["artic-solver", "artic-protocol", "artic-runtime"]),
        ),
        (
            "daemon/cli/Cargo.toml",
            set(&["artic-solver", "artic-protocol", "artic-runtime"]),
        ),
        (
            "sim/Cargo.toml",
            set(&["artic-solver", "artic-protocol", "artic-runtime", "artic-arm"]),
        ),
    ];
    for (manifest, allowed) in below {
        let deps = normal_dependencies(manifest);
        let extra: Vec<_> = deps.difference(&allowed).collect();
        assert!(extra.is_empty(), "{manifest} depends on {extra:?}, above its layer");
    }
    // The lab is the top: nothing but its own binary depends on it.
    for manifest in [
        "daemon/Cargo.toml",
        "daemon/cli/Cargo.toml",
        "sim/Cargo.toml",
        "solver/worker/Cargo.toml",
    ] {
        assert!(!normal_dependencies(manifest).contains("artic-lab"), "{manifest}");
    }
}

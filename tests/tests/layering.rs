//! The layering and the tree of docs/architecture.md, checked on the sources:
//! no module of any crate imports another in a circle, each product crate
//! depends only on the layers below it (articd on neither the simulators nor
//! the lab), every crate has a directory of its own that holds no other crate,
//! and nothing under `solver/` but the worker reaches iceoryx2.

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
        ("solver/core/Cargo.toml", set(&[])),
        ("ipc/protocol/Cargo.toml", set(&["artic-solver"])),
        ("ipc/runtime/Cargo.toml", set(&["artic-solver", "artic-protocol"])),
        (
            "solver/worker/Cargo.toml",
            set(&["artic-solver", "artic-protocol", "artic-runtime"]),
        ),
        (
            "daemon/articd/Cargo.toml",
            set(&["artic-solver", "artic-protocol", "artic-runtime"]),
        ),
        (
            "daemon/arm/Cargo.toml",
            set(&["artic-solver", "artic-protocol", "artic-runtime"]),
        ),
        (
            "tools/cli/Cargo.toml",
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
        "daemon/articd/Cargo.toml",
        "tools/cli/Cargo.toml",
        "sim/Cargo.toml",
        "solver/worker/Cargo.toml",
    ] {
        assert!(!normal_dependencies(manifest).contains("artic-lab"), "{manifest}");
    }
}

/// The workspace members (directories relative to the root), from the manifest.
fn members() -> Vec<String> {
    let text = std::fs::read_to_string(root().join("Cargo.toml")).unwrap();
    let v: toml::Value = toml::from_str(&text).unwrap();
    v["workspace"]["members"]
        .as_array()
        .expect("workspace members")
        .iter()
        .map(|m| m.as_str().unwrap().trim_end_matches('/').to_string())
        .collect()
}

/// Every directory holding a `Cargo.toml` under the root (not the root, `target/`
/// or hidden directories), relative to the root.
fn crate_dirs() -> Vec<String> {
    artic_tests::walk(&root(), |p| p.is_dir() && p.join("Cargo.toml").is_file())
        .iter()
        .map(|p| p.strip_prefix(root()).unwrap().to_string_lossy().replace('\\', "/"))
        .collect()
}

/// No crate directory lies inside another's, and every crate is a member.
fn tree_problems(members: &[String], crates: &[String]) -> Vec<String> {
    let mut problems = Vec::new();
    for a in crates {
        if !members.contains(a) {
            problems.push(format!("{a}/Cargo.toml is not a workspace member"));
        }
        for b in crates {
            if a != b && a.starts_with(&format!("{b}/")) {
                problems.push(format!("crate {a} lies inside crate {b}"));
            }
        }
    }
    problems
}

#[test]
fn every_crate_has_a_directory_of_its_own() {
    let (members, crates) = (members(), crate_dirs());
    assert!(crates.len() >= members.len() && members.len() > 5, "{crates:?}");
    for m in &members {
        assert!(crates.contains(m), "member {m} has no Cargo.toml");
    }
    let problems = tree_problems(&members, &crates);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    // And the check sees a crate inside another.
    let nested = ["daemon".to_string(), "daemon/arm".to_string()];
    assert_eq!(
        tree_problems(&nested, &nested),
        ["crate daemon/arm lies inside crate daemon"]
    );
}

/// Does the crate of `manifest` reach iceoryx2 through its `[dependencies]`
/// (directly, or through a workspace crate that does)?
fn reaches_iceoryx2(manifest: &str, by_name: &BTreeMap<String, String>) -> bool {
    let text = std::fs::read_to_string(root().join(manifest)).unwrap();
    let v: toml::Value = toml::from_str(&text).unwrap();
    let deps: Vec<String> = v
        .get("dependencies")
        .and_then(|d| d.as_table())
        .map(|t| t.keys().cloned().collect())
        .unwrap_or_default();
    deps.iter()
        .any(|d| d.starts_with("iceoryx2") || by_name.get(d).is_some_and(|m| reaches_iceoryx2(m, by_name)))
}

#[test]
fn nothing_under_solver_reaches_iceoryx2_but_the_worker() {
    let by_name: BTreeMap<String, String> = members()
        .iter()
        .map(|m| {
            let manifest = format!("{m}/Cargo.toml");
            let text = std::fs::read_to_string(root().join(&manifest)).unwrap();
            let v: toml::Value = toml::from_str(&text).unwrap();
            (v["package"]["name"].as_str().unwrap().to_string(), manifest)
        })
        .collect();
    let under_solver: Vec<&String> = by_name.values().filter(|m| m.starts_with("solver/")).collect();
    assert!(under_solver.len() >= 2, "{under_solver:?}");
    for manifest in under_solver {
        let worker = manifest == "solver/worker/Cargo.toml";
        assert_eq!(reaches_iceoryx2(manifest, &by_name), worker, "{manifest}");
    }
}

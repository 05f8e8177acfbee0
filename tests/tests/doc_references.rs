//! The docs point only at things that exist: every backticked path in the
//! README and `docs/` names a file or directory of the repository, every
//! "`item` in `file.rs`" names an item that the file (or a file of that name)
//! holds, and every backticked test path (`faults::a_test_name`) names a
//! function that exists. Renames that leave the docs behind fail here. The
//! dated log (`docs/log/`) is history, kept verbatim: it names the tree as it
//! was at each run's commit, and is not checked.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The pages checked: the README and every Markdown page under `docs/` but the log.
fn pages() -> Vec<PathBuf> {
    let mut out = vec![root().join("README.md")];
    let mut dirs = vec![root().join("docs")];
    while let Some(d) = dirs.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                if p.file_name().is_some_and(|n| n != "log") {
                    dirs.push(p);
                }
            } else if p.extension().is_some_and(|x| x == "md") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// The backticked spans of a page, with their line numbers.
fn spans(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut fenced = false;
    for (i, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced {
            continue;
        }
        let mut rest = line;
        while let Some(a) = rest.find('`') {
            let Some(b) = rest[a + 1..].find('`') else { break };
            out.push((i + 1, rest[a + 1..a + 1 + b].to_string()));
            rest = &rest[a + 2 + b..];
        }
    }
    out
}

/// Every `.rs` file of the repository (not `target/`), once.
fn rust_files() -> Vec<PathBuf> {
    artic_tests::walk(&root(), |p| p.is_file() && p.extension().is_some_and(|e| e == "rs"))
}

const EXTENSIONS: [&str; 12] = [
    ".rs", ".md", ".toml", ".py", ".lp", ".svg", ".yaml", ".service", ".target", ".json", ".sh", ".txt",
];

/// A span that names a file of the repository: a relative path with a known
/// ending, no placeholders, not a build output or a system path.
fn is_repo_path(s: &str) -> bool {
    s.contains('/')
        && EXTENSIONS.iter().any(|e| s.ends_with(e))
        && !s.contains(['<', '>', '*', '…', ' ', '{', '$', '~', ':'])
        && !s.starts_with('/')
        && !s.starts_with("target/")
        && !s.starts_with("../")
}

/// A file the docs name by path, found from the repository root, from `docs/`,
/// or (for the crate-relative paths some pages use) under any top-level directory.
fn exists(path: &str) -> bool {
    let r = root();
    r.join(path).exists()
        || r.join("docs").join(path).exists()
        || [
            "solver/core",
            "solver/worker",
            "ipc/protocol",
            "ipc/runtime",
            "daemon/articd",
            "daemon/arm",
            "tools/cli",
            "tools/lab",
            "sim",
            "tests",
        ]
        .iter()
        .any(|d| r.join(d).join(path).exists())
}

#[test]
fn every_backticked_path_in_the_docs_exists() {
    let mut missing = Vec::new();
    let mut checked = 0;
    for page in pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        for (line, s) in spans(&text) {
            if is_repo_path(&s) {
                checked += 1;
                if !exists(&s) {
                    missing.push(format!(
                        "{}:{line}: `{s}`",
                        page.strip_prefix(root()).unwrap_or(&page).display()
                    ));
                }
            }
        }
    }
    assert!(checked > 50, "only {checked} paths found: is the pattern right?");
    assert!(
        missing.is_empty(),
        "the docs name files that do not exist:\n{}",
        missing.join("\n")
    );
}

#[test]
fn every_item_cited_in_a_file_and_every_test_path_exists() {
    let files = rust_files();
    let sources: Vec<(PathBuf, String)> = files
        .iter()
        .map(|p| (p.clone(), std::fs::read_to_string(p).unwrap()))
        .collect();
    let all_fns: BTreeSet<String> = sources
        .iter()
        .flat_map(|(_, t)| {
            t.split("fn ")
                .skip(1)
                .filter_map(|r| r.split(|c: char| !(c.is_alphanumeric() || c == '_')).next())
                .map(str::to_string)
                .collect::<Vec<_>>()
        })
        .collect();
    // Methods and fields are also found where the sources use them (a field, or a
    // dependency's method the code calls: `Node::try_cleanup_dead_nodes`).
    let used = |ident: &str| {
        sources.iter().any(|(_, t)| {
            t.match_indices(ident).any(|(j, _)| {
                let ok = |c: Option<char>| c.is_none_or(|c| !(c.is_alphanumeric() || c == '_'));
                ok(t[..j].chars().next_back()) && ok(t[j + ident.len()..].chars().next())
            })
        })
    };
    let mut missing = Vec::new();
    let (mut items, mut tests) = (0, 0);
    for page in pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        let name = page.strip_prefix(root()).unwrap_or(&page).display().to_string();
        // "`item` in `file.rs`" (also "`item` in `daemon/src/file.rs`"), across line breaks.
        let mut fenced = false;
        let flat: String = text
            .lines()
            .filter(|l| {
                if l.trim_start().starts_with("```") {
                    fenced = !fenced;
                    return false;
                }
                !fenced
            })
            .map(str::trim)
            .collect::<Vec<_>>()
            .join(" ");
        {
            let mut rest = flat.as_str();
            while let Some(i) = rest.find("` in `") {
                let before = &rest[..i];
                let item = before.rsplit('`').next().unwrap_or_default();
                let after = &rest[i + 6..];
                let file = after.split('`').next().unwrap_or_default();
                rest = &rest[i + 6..];
                let ident = item.split("::").last().unwrap_or_default().trim_end_matches("()");
                if !file.ends_with(".rs") || ident.is_empty() || !ident.chars().all(|c| c.is_alphanumeric() || c == '_')
                {
                    continue;
                }
                items += 1;
                let base = file.rsplit('/').next().unwrap();
                let holders: Vec<&String> = sources
                    .iter()
                    .filter(|(p, _)| p.ends_with(file) || p.file_name().is_some_and(|n| n.to_string_lossy() == base))
                    .map(|(_, t)| t)
                    .collect();
                let found = holders.iter().any(|t| {
                    t.match_indices(ident).any(|(j, _)| {
                        let ok = |c: Option<char>| c.is_none_or(|c| !(c.is_alphanumeric() || c == '_'));
                        ok(t[..j].chars().next_back()) && ok(t[j + ident.len()..].chars().next())
                    })
                });
                if !found {
                    missing.push(format!("{name}: `{item}` in `{file}`"));
                }
            }
        }
        // Test paths (`module::a_test_named_by_what_it_checks`) and methods (`Type::method`).
        for (line, s) in spans(&text) {
            let Some((head, last)) = s.rsplit_once("::") else {
                continue;
            };
            let ty = head.rsplit("::").next().unwrap_or_default();
            let method = ty.starts_with(|c: char| c.is_ascii_uppercase())
                && ty.chars().all(|c| c.is_ascii_alphanumeric())
                && last.starts_with(|c: char| c.is_ascii_lowercase())
                && last
                    .chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
            if method {
                items += 1;
                if !all_fns.contains(last) && !used(last) {
                    missing.push(format!("{name}:{line}: `{s}` (no fn {last})"));
                }
                continue;
            }
            let test_like = last.matches('_').count() >= 3
                && last
                    .chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
                && s.chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_' || c == ':');
            if test_like {
                tests += 1;
                if !all_fns.contains(last) {
                    missing.push(format!("{name}:{line}: `{s}` (no fn {last})"));
                }
            }
        }
    }
    assert!(
        items > 5 && tests > 10,
        "only {items} items and {tests} test paths found: is the pattern right?"
    );
    assert!(
        missing.is_empty(),
        "the docs cite what does not exist:\n{}",
        missing.join("\n")
    );
}

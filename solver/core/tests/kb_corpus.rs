//! Hostile and malformed knowledge bases kept as a corpus (`tests/corpus/kb/`):
//! each file's first line says what must happen — `% expect: ok` (parses and is
//! consistent), `% expect: consistency` (parses, the consistency check names
//! violations) or `% expect: <text>` (a parse error at a line and column whose
//! message contains the text). Found by hand and by the proptest fuzzer of
//! `kb_roundtrip.rs`; every input the parser once mishandled gets a file here.

use std::path::Path;

use artic_solver::consistency;
use artic_solver::parse::parse_kb;

#[test]
fn every_corpus_kb_gives_its_recorded_outcome() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus/kb");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "lp"))
        .collect();
    files.sort();
    assert!(files.len() >= 15, "{} files", files.len());
    for p in files {
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        let bytes = std::fs::read(&p).unwrap();
        let text = String::from_utf8_lossy(&bytes);
        let expect = text
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("% expect: "))
            .unwrap_or_else(|| panic!("{name}: no `% expect:` line"))
            .to_string();
        match (parse_kb(&name, &text), expect.as_str()) {
            (Ok(kb), "ok") => assert!(consistency::check(&kb).consistent, "{name}"),
            (Ok(kb), "consistency") => assert!(!consistency::check(&kb).consistent, "{name}"),
            (Ok(_), _) => panic!("{name}: parsed, expected an error containing {expect:?}"),
            (Err(e), "ok" | "consistency") => panic!("{name}: {e}"),
            (Err(e), want) => {
                let msg = e.to_string();
                assert!(msg.contains(want), "{name}: {msg}");
                assert!(e.line >= 1 && e.column >= 1, "{name}: {msg}");
            }
        }
    }
}

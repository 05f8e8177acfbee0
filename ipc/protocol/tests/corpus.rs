//! Tag-pose frames — the payload other people's programs (camera nodes in
//! Python or C++) write into our shared memory — against the validator.
//!
//! - `tests/corpus/frame/<name>.<expect>.bin`: raw frame bytes (shorter files are
//!   zero-padded, longer ones cut to the payload size); `<expect>` is `accept` or a
//!   [`RejectKind`] name. Every file is replayed on every test run. Regenerate with
//!   `cargo test -p artic-protocol --test corpus -- --ignored write_corpus` (it also keeps
//!   one frame for each kind of rejection the mutation fuzzer below reached).
//! - A structure-aware fuzzer: byte-level mutations of a valid frame (random bytes
//!   almost never get past the version field). Whatever it produces, the check
//!   returns; whatever it accepts satisfies the invariants perception relies on.

use std::path::{Path, PathBuf};

use artic_protocol::check::{frame, FrameLimits, RejectKind};
use artic_protocol::protocol::{TagPose, TagPoseFrame, MAX_LINKS, TAG_MISSING, TAG_VALID};
use artic_solver::perception::{flat_rotation, xyzw};
use artic_solver::rng::Rng;
use proptest::prelude::*;

const NOW: u64 = 1_000_000_000_000;
const LINKS: usize = 5;
const SIZE: usize = std::mem::size_of::<TagPoseFrame>();

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus/frame")
}

fn good() -> TagPoseFrame {
    let mut f = TagPoseFrame {
        count: LINKS as u32,
        capture_time_ns: NOW - 2_000_000,
        ..Default::default()
    };
    for i in 0..LINKS {
        f.tags[i] = TagPose {
            link: i as u16 + 1,
            valid: TAG_VALID,
            position: [0.6 + 0.2 * i as f64, 0.3, 0.015],
            orientation: xyzw(&flat_rotation(90.0 * i as f64)),
            ..Default::default()
        };
    }
    f
}

fn to_bytes(f: &TagPoseFrame) -> Vec<u8> {
    // SAFETY: the frame is plain old data (integers and floats, no padding reads
    // matter: the bytes are only compared and written to files).
    unsafe { std::slice::from_raw_parts((f as *const TagPoseFrame).cast::<u8>(), SIZE) }.to_vec()
}

fn from_bytes(bytes: &[u8]) -> TagPoseFrame {
    let mut b = vec![0u8; SIZE];
    let n = bytes.len().min(SIZE);
    b[..n].copy_from_slice(&bytes[..n]);
    // SAFETY: every field is an integer, a float or an array of them: any bit pattern is valid.
    unsafe { std::ptr::read_unaligned(b.as_ptr().cast::<TagPoseFrame>()) }
}

/// The bytes without trailing zeros (files are zero-padded when read).
fn trimmed(b: &[u8]) -> &[u8] {
    &b[..b.iter().rposition(|&x| x != 0).map_or(0, |i| i + 1)]
}

fn expect_of(kind: Option<RejectKind>) -> &'static str {
    kind.map_or("accept", RejectKind::name)
}

/// What an accepted frame guarantees: at most `count` tags, links known and
/// unique, finite positions, unit quaternions, not stale, not from the future.
fn accepted_invariants(f: &TagPoseFrame, tags: &[artic_solver::perception::Tag]) -> Result<(), String> {
    let limits = FrameLimits::new(LINKS);
    if tags.len() > f.count as usize || f.count as usize > MAX_LINKS {
        return Err(format!("{} tags from count {}", tags.len(), f.count));
    }
    let mut links: Vec<u16> = tags.iter().map(|t| t.link).collect();
    links.sort_unstable();
    links.dedup();
    if links.len() != tags.len() || links.iter().any(|&l| l == 0 || usize::from(l) > LINKS) {
        return Err(format!("links {links:?}"));
    }
    for t in tags {
        let norm = t.xyzw().iter().map(|x| x * x).sum::<f64>().sqrt();
        if !t.position().iter().all(|x| x.is_finite()) || (norm - 1.0).abs() > 1e-9 {
            return Err(format!("tag {:?}", t));
        }
    }
    if f.capture_time_ns > NOW + limits.max_future_ns || NOW - f.capture_time_ns.min(NOW) > limits.max_age_ns {
        return Err(format!("capture time {}", f.capture_time_ns));
    }
    Ok(())
}

fn judge(f: &TagPoseFrame) -> Result<Option<RejectKind>, String> {
    match frame(f, &FrameLimits::new(LINKS), NOW) {
        Ok(tags) => accepted_invariants(f, &tags).map(|()| None),
        Err(e) => {
            let text = e.to_string();
            if text.is_empty() {
                return Err("a rejection without a reason".into());
            }
            Ok(Some(e.kind()))
        }
    }
}

/// Writes 1..=8 random bytes at random offsets (biased towards the header and the first tags).
fn mutate(base: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut b = base.to_vec();
    let hot = 64 + LINKS * std::mem::size_of::<TagPose>();
    for _ in 0..=rng.below(8) {
        let at = if rng.below(4) == 0 {
            rng.below(SIZE)
        } else {
            rng.below(hot)
        };
        b[at] = rng.below(256) as u8;
    }
    b
}

#[test]
fn every_corpus_frame_gives_its_recorded_verdict() {
    let mut files: Vec<PathBuf> = std::fs::read_dir(corpus_dir())
        .expect("the corpus directory")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "bin"))
        .collect();
    files.sort();
    assert!(files.len() >= 10, "the corpus has {} frames", files.len());
    for p in files {
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        let expect = name.rsplit('.').nth(1).expect("<name>.<expect>.bin");
        let f = from_bytes(&std::fs::read(&p).unwrap());
        let got = judge(&f).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(expect_of(got), expect, "{name}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]
    #[test]
    fn mutated_frames_are_rejected_with_a_reason_or_accepted_sound(seed in any::<u64>()) {
        let mut rng = Rng::new(seed);
        let f = from_bytes(&mutate(&to_bytes(&good()), &mut rng));
        prop_assert!(judge(&f).is_ok(), "{:?}", judge(&f));
    }
}

/// Regenerates the corpus: hand-written cases plus, for each kind of rejection,
/// the first frame the mutation fuzzer (seed 1) produced with it.
#[test]
#[ignore]
fn write_corpus() {
    let dir = corpus_dir();
    std::fs::create_dir_all(&dir).unwrap();
    type Edit = fn(&mut TagPoseFrame);
    let cases: [(&str, Edit); 15] = [
        ("valid", |_| {}),
        ("one-tag-missing", |f| f.tags[2].valid = TAG_MISSING),
        ("nan-missing-tag-ignored", |f| {
            f.tags[2].valid = TAG_MISSING;
            f.tags[2].position[0] = f64::NAN;
        }),
        ("version-1", |f| f.version = 1),
        ("version-3", |f| f.version = 3),
        ("count-65", |f| f.count = 65),
        ("count-u32-max", |f| f.count = u32::MAX),
        ("nan-position", |f| f.tags[1].position[1] = f64::NAN),
        ("inf-orientation", |f| f.tags[4].orientation[3] = f64::NEG_INFINITY),
        ("zero-quaternion", |f| f.tags[0].orientation = [0.0; 4]),
        ("link-0", |f| f.tags[3].link = 0),
        ("link-beyond", |f| f.tags[3].link = 6),
        ("duplicate-link", |f| f.tags[3].link = 2),
        ("stale-10s", |f| f.capture_time_ns = NOW - 10_000_000_000),
        ("future-u64-max", |f| f.capture_time_ns = u64::MAX),
    ];
    for (name, edit) in cases {
        let mut f = good();
        edit(&mut f);
        let expect = expect_of(judge(&f).unwrap());
        std::fs::write(dir.join(format!("{name}.{expect}.bin")), trimmed(&to_bytes(&f))).unwrap();
    }
    std::fs::write(dir.join("empty.version.bin"), b"").unwrap();
    let mut rng = Rng::new(1);
    let base = to_bytes(&good());
    let mut kept: Vec<&str> = Vec::new();
    for _ in 0..100_000 {
        let bytes = mutate(&base, &mut rng);
        let expect = expect_of(judge(&from_bytes(&bytes)).unwrap());
        if !kept.contains(&expect) {
            kept.push(expect);
            std::fs::write(dir.join(format!("fuzz-{}.{expect}.bin", kept.len())), trimmed(&bytes)).unwrap();
        }
    }
}

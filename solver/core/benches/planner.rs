//! Micro-benchmarks of the solver core (criterion). `cargo bench -p artic-solver`
//! measures; CI runs `cargo bench -p artic-solver -- --test` (each benchmark once,
//! so they cannot rot; no times asserted). Whole-instance sets are measured by
//! `artic bench`, `artic geobench` and `artic scaling` (docs/benchmarks.md).

use std::hint::black_box;
use std::path::Path;

use artic_solver::geometry::{Cell, ObjectModel};
use artic_solver::model::{Mode, Problem};
use artic_solver::motion::{self, GeoSpace};
use artic_solver::perception::{perceive, Tag, Tolerances};
use artic_solver::rng::Rng;
use artic_solver::search::{self, Heuristic, SearchLimits};
use artic_solver::{consistency, exact, parse};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};

fn config(rel: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config").join(rel)
}

fn figure4() -> Problem {
    Problem::from_degrees(90, &[90, 180, 180, 270, 270], &[270, 270, 180, 270, 270].map(Some)).unwrap()
}

/// A random instance with `n` links at granularity `g` (every goal given).
fn random(n: usize, g: u16, seed: u64) -> Problem {
    let mut rng = Rng::new(seed);
    let k = 360 / g as usize;
    let mut draw = || (0..n).map(|_| (rng.below(k) * g as usize) as u16).collect::<Vec<u16>>();
    let (s, t) = (draw(), draw());
    Problem::from_degrees(g, &s, &t.into_iter().map(Some).collect::<Vec<_>>()).unwrap()
}

fn kb(c: &mut Criterion) {
    let text = std::fs::read_to_string(config("kb/figure4.lp")).unwrap();
    c.bench_function("parse figure4.lp", |b| {
        b.iter(|| parse::parse_kb("figure4.lp", black_box(&text)).unwrap())
    });
    let kb = parse::parse_kb("figure4.lp", &text).unwrap();
    c.bench_function("consistency check figure4", |b| {
        b.iter(|| consistency::check(black_box(&kb)))
    });
}

fn exact_planner(c: &mut Criterion) {
    let mut g = c.benchmark_group("exact");
    let fig4 = figure4();
    for mode in [Mode::Forward, Mode::Both] {
        g.bench_function(BenchmarkId::new("figure4", mode), |b| {
            b.iter(|| exact::plan(fig4.steps(), black_box(&fig4.initial), &fig4.goals, mode).unwrap())
        });
    }
    for n in [14usize, 64] {
        let p = random(n, 10, 7);
        for mode in [Mode::Forward, Mode::Both] {
            g.bench_function(BenchmarkId::new(format!("{n} links 10°"), mode), |b| {
                b.iter(|| exact::plan(p.steps(), black_box(&p.initial), &p.goals, mode).unwrap())
            });
        }
    }
    g.finish();
}

fn astar(c: &mut Criterion) {
    let p = random(8, 90, 3);
    c.bench_function("A* angle-only, 8 links 90° forward", |b| {
        b.iter(|| {
            search::plan(
                black_box(&p),
                Mode::Forward,
                Heuristic::Exact,
                &search::Unconstrained,
                SearchLimits::default(),
            )
            .unwrap()
        })
    });
}

fn geometric(c: &mut Criterion) {
    let object = ObjectModel::load(&config("objects/5-link.toml")).unwrap();
    let cell = Cell::load(&config("cells/baxter.toml")).unwrap();
    let p = figure4();
    let space = GeoSpace::new(&p, Mode::Both, &object, &cell);
    c.bench_function("geometric plan figure4, Baxter cell, both", |b| {
        b.iter(|| motion::plan(black_box(&space), cell.object_base, SearchLimits::default()).unwrap())
    });
}

fn perception(c: &mut Criterion) {
    let object = ObjectModel::load(&config("objects/5-link.toml")).unwrap();
    let angles = [90.0f64, 180.0, 180.0, 270.0, 270.0];
    let pts = artic_solver::geometry::joint_points(&object, [0.7, 0.3], &[90, 180, 180, 270, 270]);
    let tags: Vec<Tag> = angles
        .iter()
        .enumerate()
        .map(|(i, &a)| {
            let centre = [
                (pts[i][0] + pts[i + 1][0]) / 2.0,
                (pts[i][1] + pts[i + 1][1]) / 2.0,
                0.015,
            ];
            Tag::flat(i as u16 + 1, centre, a)
        })
        .collect();
    let tol = Tolerances::default();
    c.bench_function("perceive a 5-tag frame", |b| {
        b.iter(|| perceive(black_box(&tags), &object, 90, &tol).unwrap())
    });
}

criterion_group!(benches, kb, exact_planner, astar, geometric, perception);
criterion_main!(benches);

//! `artic scaling`: how planning time grows beyond the paper's sizes — links
//! 3 → 64, granularity 90° → 1° — angle-only (the closed-form planner, forward
//! and mixed modes, on random instances) and with geometry (the geometric A* on
//! `geobench`'s generated collision-free pairs, in its synthetic cell scaled to
//! the object). Prints two tables and writes both curves into one SVG.
//! A benchmark, never a test: nothing here asserts on time.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{bail, Result};
use artic_solver::geometry::Cell;
use artic_solver::model::{Mode, Problem};
use artic_solver::rng::Rng;

use crate::geobench::{measure, Class};
use artic_cli::args::exit;

#[derive(clap::Args, Debug)]
pub struct ScalingArgs {
    /// Link counts of the angle-only curves.
    #[arg(long, value_delimiter = ',', default_value = "3,5,7,10,14,20,32,48,64")]
    pub links: Vec<usize>,
    /// Granularities (degrees) of the angle-only curves.
    #[arg(long, value_delimiter = ',', default_value = "90,45,30,10,5,2,1")]
    pub granularity: Vec<u16>,
    /// Random instances per angle-only class.
    #[arg(long, default_value_t = 50)]
    pub instances: usize,
    /// Link counts of the geometric curves.
    #[arg(long, value_delimiter = ',', default_value = "3,5,7,10,14,20,32,64")]
    pub geo_links: Vec<usize>,
    /// Granularities (degrees) of the geometric curves (must divide 270).
    #[arg(long, value_delimiter = ',', default_value = "90,45,10,1")]
    pub geo_granularity: Vec<u16>,
    /// Generated pairs per geometric class.
    #[arg(long, default_value_t = 10)]
    pub pairs: usize,
    /// Random-walk length of the generated pairs (see `artic geobench`).
    #[arg(long, default_value_t = 12)]
    pub walk: usize,
    /// Search limit per geometric pair (expansions); a pair hitting it is unsolved.
    #[arg(long, default_value_t = 100_000)]
    pub max_expansions: usize,
    /// Time limit per geometric pair, seconds (a pair hitting it is unsolved).
    #[arg(long, default_value_t = 5.0)]
    pub pair_timeout: f64,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Where to write the plot.
    #[arg(long, default_value = "scaling.svg")]
    pub svg: PathBuf,
}

/// One point of a curve: x = links, y = median, plus what the table prints.
#[derive(Clone)]
struct Point {
    links: usize,
    granularity: u16,
    median: Duration,
    max: Duration,
    solved: usize,
    mean_length: f64,
}

fn median_max(times: &mut [Duration]) -> (Duration, Duration) {
    times.sort();
    if times.is_empty() {
        return (Duration::ZERO, Duration::ZERO);
    }
    (times[(times.len() - 1) / 2], times[times.len() - 1])
}

/// Angle-only: `instances` random start/goal pairs (every goal given), each
/// planned best of 3 by the closed form in `mode`.
fn angle_only(n: usize, g: u16, instances: usize, mode: Mode, rng: &mut Rng) -> Result<Point> {
    let k = usize::from(360 / g);
    let mut times = Vec::with_capacity(instances);
    let mut length = 0usize;
    for _ in 0..instances {
        let mut draw = || {
            (0..n)
                .map(|_| (rng.below(k) * usize::from(g)) as u16)
                .collect::<Vec<u16>>()
        };
        let (s, t) = (draw(), draw());
        let p = Problem::from_degrees(g, &s, &t.into_iter().map(Some).collect::<Vec<_>>())?;
        let mut best = Duration::MAX;
        let mut plan = None;
        for _ in 0..3 {
            let t0 = Instant::now();
            plan = Some(std::hint::black_box(artic_solver::exact::plan(
                p.steps(),
                &p.initial,
                &p.goals,
                mode,
            )));
            best = best.min(t0.elapsed());
        }
        length += plan.and_then(|r| r.ok()).map_or(0, |m| m.len());
        times.push(best);
    }
    let (median, max) = median_max(&mut times);
    Ok(Point {
        links: n,
        granularity: g,
        median,
        max,
        solved: instances,
        mean_length: length as f64 / instances as f64,
    })
}

pub fn run(args: &ScalingArgs) -> Result<u8> {
    if args.instances == 0 || args.pairs == 0 {
        bail!("--instances and --pairs must be at least 1");
    }
    if !(args.pair_timeout.is_finite() && args.pair_timeout > 0.0) {
        bail!("--pair-timeout must be a positive number of seconds");
    }
    if let Some(g) = args.granularity.iter().find(|&&g| g == 0 || 360 % g != 0) {
        bail!("--granularity {g}: must divide 360");
    }
    if let Some(g) = args.geo_granularity.iter().find(|&&g| g == 0 || 270 % g != 0) {
        bail!("--geo-granularity {g}: the pair generator starts at 270°, so it must divide 270 (and 360)");
    }
    let baxter = Cell::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/cells/baxter.toml"))?;
    let mut rng = Rng::new(args.seed.max(1).wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);

    println!(
        "Angle-only, closed form: {} random instances per class, best of 3 runs each, µs",
        args.instances
    );
    println!("\n| links | granularity | forward median µs | forward max µs | forward mean length | both median µs | both max µs | both mean length |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut forward: Vec<Point> = Vec::new();
    let mut both: Vec<Point> = Vec::new();
    for &g in &args.granularity {
        for &n in &args.links {
            // The same instances in both modes.
            let f = angle_only(n, g, args.instances, Mode::Forward, &mut rng.clone())?;
            let b = angle_only(n, g, args.instances, Mode::Both, &mut rng)?;
            let us = |d: Duration| format!("{:.2}", d.as_secs_f64() * 1e6);
            println!(
                "| {n} | {g} | {} | {} | {:.1} | {} | {} | {:.1} |",
                us(f.median),
                us(f.max),
                f.mean_length,
                us(b.median),
                us(b.max),
                b.mean_length
            );
            forward.push(f);
            both.push(b);
        }
    }

    println!(
        "\nWith geometry, geometric A* (forward): {} generated pairs per class ({}-move walks), limit {} expansions or {} s per pair, ms",
        args.pairs, args.walk, args.max_expansions, args.pair_timeout
    );
    println!("\n| links | granularity | pairs | optimal | proven none | budget | median ms | max ms | mean length |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut geo: Vec<Point> = Vec::new();
    for &g in &args.geo_granularity {
        for &n in &args.geo_links {
            let class = Class {
                links: n,
                granularity: g,
                pairs: args.pairs,
                walk: args.walk,
                link_length: 0.2,
                mode: Mode::Forward,
                max_expansions: args.max_expansions,
                pair_timeout: Some(Duration::from_secs_f64(args.pair_timeout)),
            };
            let mut m = measure(&class, None, &baxter, &mut rng)?;
            let solved = m.times.len();
            let (median, max) = median_max(&mut m.times);
            let ms = |d: Duration| {
                if solved == 0 {
                    "-".to_string()
                } else {
                    format!("{:.2}", d.as_secs_f64() * 1e3)
                }
            };
            let mean_length = m.lengths as f64 / solved.max(1) as f64;
            println!(
                "| {n} | {g} | {} | {solved} | {} | {} | {} | {} | {mean_length:.1} |",
                args.pairs,
                m.none,
                m.budget,
                ms(median),
                ms(max)
            );
            geo.push(Point {
                links: n,
                granularity: g,
                median,
                max,
                solved,
                mean_length,
            });
        }
    }
    std::fs::write(&args.svg, svg(&both, &geo))?;
    println!("\nplot: {}", args.svg.display());
    Ok(exit::OK)
}

/// Two log–log panels: angle-only (mixed mode) median µs, and with geometry
/// median ms, against links; one curve per granularity. Classes without a
/// solved pair are left out of the geometric curves.
fn svg(angle: &[Point], geo: &[Point]) -> String {
    let (w, h) = (980.0, 440.0);
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(out, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
    panel(
        &mut out,
        20.0,
        "Angle-only, closed form (mode both): median µs per instance",
        "µs",
        angle,
        |p| p.median.as_secs_f64() * 1e6,
    );
    panel(
        &mut out,
        500.0,
        "With geometry, geometric A* (forward): median ms per pair",
        "ms",
        &geo.iter().filter(|p| p.solved > 0).cloned().collect::<Vec<_>>(),
        |p| p.median.as_secs_f64() * 1e3,
    );
    out += "</svg>\n";
    out
}

const COLOURS: [&str; 8] = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
];

fn panel(out: &mut String, x0: f64, title: &str, unit: &str, points: &[Point], y: impl Fn(&Point) -> f64) {
    let (pw, ph, top, left) = (440.0, 320.0, 50.0, 60.0);
    let xs: Vec<f64> = points.iter().map(|p| p.links as f64).collect();
    let ys: Vec<f64> = points.iter().map(&y).filter(|v| *v > 0.0).collect();
    if xs.is_empty() || ys.is_empty() {
        return;
    }
    let lx = |v: f64| v.max(1e-9).log10();
    let (xmin, xmax) = (
        lx(xs.iter().cloned().fold(f64::MAX, f64::min)),
        lx(xs.iter().cloned().fold(f64::MIN, f64::max)),
    );
    let (ymin, ymax) = (
        lx(ys.iter().cloned().fold(f64::MAX, f64::min)).floor(),
        lx(ys.iter().cloned().fold(f64::MIN, f64::max)).ceil(),
    );
    let (ymin, ymax) = if ymax > ymin { (ymin, ymax) } else { (ymin, ymin + 1.0) };
    let sx = |v: f64| x0 + left + (lx(v) - xmin) / (xmax - xmin).max(1e-9) * (pw - left - 10.0);
    let sy = |v: f64| top + ph - (lx(v) - ymin) / (ymax - ymin) * ph;
    let _ = writeln!(
        out,
        r#"<text x="{}" y="24" font-weight="bold">{title}</text>"#,
        x0 + 10.0
    );
    let _ = writeln!(
        out,
        r#"<rect x="{}" y="{top}" width="{}" height="{ph}" fill="none" stroke="black"/>"#,
        x0 + left,
        pw - left - 10.0
    );
    // Decade grid lines on y, one tick per link count on x.
    let mut d = ymin;
    while d <= ymax + 1e-9 {
        let yy = sy(10f64.powf(d));
        let _ = writeln!(
            out,
            r##"<line x1="{}" y1="{yy:.1}" x2="{}" y2="{yy:.1}" stroke="#ddd"/><text x="{}" y="{:.1}" text-anchor="end">{} {unit}</text>"##,
            x0 + left,
            x0 + pw - 10.0,
            x0 + left - 4.0,
            yy + 4.0,
            format_decade(d)
        );
        d += 1.0;
    }
    let mut ticks: Vec<usize> = points.iter().map(|p| p.links).collect();
    ticks.sort_unstable();
    ticks.dedup();
    for t in ticks {
        let xx = sx(t as f64);
        let _ = writeln!(
            out,
            r#"<text x="{xx:.1}" y="{}" text-anchor="middle">{t}</text>"#,
            top + ph + 16.0
        );
    }
    let _ = writeln!(
        out,
        r#"<text x="{}" y="{}" text-anchor="middle">links (log scale)</text>"#,
        x0 + left + (pw - left) / 2.0,
        top + ph + 34.0
    );
    let mut gs: Vec<u16> = points.iter().map(|p| p.granularity).collect();
    gs.sort_unstable_by(|a, b| b.cmp(a));
    gs.dedup();
    for (i, g) in gs.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        let mut curve: Vec<&Point> = points.iter().filter(|p| p.granularity == *g && y(p) > 0.0).collect();
        curve.sort_by_key(|p| p.links);
        let path: Vec<String> = curve
            .iter()
            .map(|p| format!("{:.1},{:.1}", sx(p.links as f64), sy(y(p))))
            .collect();
        let _ = writeln!(
            out,
            r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="2"/>"#,
            path.join(" ")
        );
        for p in &curve {
            let _ = writeln!(
                out,
                r#"<circle cx="{:.1}" cy="{:.1}" r="3" fill="{colour}"/>"#,
                sx(p.links as f64),
                sy(y(p))
            );
        }
        let ly = top + 14.0 + 16.0 * i as f64;
        let _ = writeln!(
            out,
            r#"<line x1="{}" y1="{ly}" x2="{}" y2="{ly}" stroke="{colour}" stroke-width="2"/><text x="{}" y="{}">{g}°</text>"#,
            x0 + left + 8.0,
            x0 + left + 28.0,
            x0 + left + 32.0,
            ly + 4.0
        );
    }
}

fn format_decade(d: f64) -> String {
    let v = 10f64.powf(d);
    if v >= 1.0 {
        format!("{v:.0}")
    } else {
        format!("{v}")
    }
}

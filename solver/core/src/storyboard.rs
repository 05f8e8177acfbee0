//! The storyboard of a plan as SVG, one panel per state, as the paper's
//! Figure 7 does: the table, the links, and for the action that leaves each
//! state the held link (blue), the turned links (orange), the pivot and the two
//! grippers (L/R). People check plans by looking at them.
//!
//! Pure string building: no I/O here.

use std::fmt::Write as _;

use crate::geometry::{joint_points, Cell, ObjectModel};
use crate::plan::Plan;

const PANEL: f64 = 240.0;
const PAD: f64 = 12.0;
const COLUMNS: usize = 4;

/// The SVG text for `plan`. Without an object the links are drawn 1 unit long
/// from the origin and without a table.
pub fn render(plan: &Plan, object: Option<&ObjectModel>, cell: Option<&Cell>) -> String {
    let title = format!(
        "{} plan, {} action(s), granularity {}°",
        plan.mode, plan.length, plan.granularity
    );
    render_titled(plan, object, cell, &title)
}

/// [`render`] with its own title (for sequences that are not one plan, such as
/// what articd perceived during the demo).
pub fn render_titled(plan: &Plan, object: Option<&ObjectModel>, cell: Option<&Cell>, title: &str) -> String {
    let n = plan.states.first().map_or(0, Vec::len);
    let unit = ObjectModel::uniform("unit", n, 1.0, 0.08);
    let object = object.unwrap_or(&unit);
    let bases: Vec<[f64; 2]> = plan
        .bases
        .clone()
        .unwrap_or_else(|| vec![[0.0, 0.0]; plan.states.len()]);
    let points: Vec<Vec<[f64; 2]>> = plan
        .states
        .iter()
        .zip(&bases)
        .map(|(s, b)| joint_points(object, *b, s))
        .collect();
    // World bounds: the table, or everything drawn.
    let (lo, hi) = match cell {
        Some(c) => (c.table_min, c.table_max),
        None => {
            let all = points.iter().flatten();
            let lo = all.clone().fold([f64::MAX; 2], |a, p| [a[0].min(p[0]), a[1].min(p[1])]);
            let hi = all.fold([f64::MIN; 2], |a, p| [a[0].max(p[0]), a[1].max(p[1])]);
            ([lo[0] - 0.5, lo[1] - 0.5], [hi[0] + 0.5, hi[1] + 0.5])
        }
    };
    let scale = (PANEL - 2.0 * PAD) / (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-9);
    let rows = plan.states.len().div_ceil(COLUMNS);
    let (w, h) = (
        PANEL * COLUMNS.min(plan.states.len()).max(1) as f64,
        (PANEL + 20.0) * rows.max(1) as f64,
    );
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="11">"#
    );
    let _ = writeln!(s, "<title>{title}</title>");
    for (k, pts) in points.iter().enumerate() {
        let (ox, oy) = ((k % COLUMNS) as f64 * PANEL, (k / COLUMNS) as f64 * (PANEL + 20.0));
        // Robot frame: x forward (up on the page), y to the left (left on the page).
        let map = |p: [f64; 2]| {
            (
                ox + PAD + (hi[1] - p[1]) * scale,
                oy + 20.0 + PAD + (hi[0] - p[0]) * scale,
            )
        };
        let caption = if k == 0 {
            "start".to_string()
        } else {
            format!("after step {k}")
        };
        let _ = writeln!(
            s,
            r#"<g><text x="{:.1}" y="{:.1}">state {k}: {caption}</text>"#,
            ox + PAD,
            oy + 14.0
        );
        if cell.is_some() {
            let (x0, y0) = map([hi[0], hi[1]]);
            let (x1, y1) = map([lo[0], lo[1]]);
            let _ = writeln!(
                s,
                r##"<rect x="{x0:.1}" y="{y0:.1}" width="{:.1}" height="{:.1}" fill="#f3efe6" stroke="#999"/>"##,
                x1 - x0,
                y1 - y0
            );
        }
        let next = plan.actions.get(k);
        for i in 0..pts.len() - 1 {
            let link = i + 1;
            let colour = match next {
                Some(a) if usize::from(a.hold) == link => "#2b6cb0",
                Some(a) if a.to_move(plan.granularity).turned(pts.len() - 1).contains(&i) => "#dd6b20",
                _ => "#444",
            };
            let (x0, y0) = map(pts[i]);
            let (x1, y1) = map(pts[i + 1]);
            let width = (object.thickness * scale).max(2.0);
            let _ = writeln!(
                s,
                r#"<line x1="{x0:.1}" y1="{y0:.1}" x2="{x1:.1}" y2="{y1:.1}" stroke="{colour}" stroke-width="{width:.1}" stroke-linecap="butt" data-link="{link}"/>"#
            );
        }
        let (bx, by) = map(pts[0]);
        let _ = writeln!(s, r##"<circle cx="{bx:.1}" cy="{by:.1}" r="3" fill="#000"/>"##);
        if let Some(a) = next {
            if let Some(p) = a.pivot {
                let (x, y) = map(p);
                let _ = writeln!(
                    s,
                    r##"<circle cx="{x:.1}" cy="{y:.1}" r="4" fill="none" stroke="#c53030" stroke-width="2"/>"##
                );
            }
            for (grasp, arm) in [(a.grasp_hold, a.arm_hold), (a.grasp_turn, a.arm_turn)] {
                if let (Some(p), Some(arm)) = (grasp, arm) {
                    let (x, y) = map(p);
                    let label = if matches!(arm, crate::model::ArmSide::Left) {
                        "L"
                    } else {
                        "R"
                    };
                    let _ = writeln!(
                        s,
                        r##"<circle cx="{x:.1}" cy="{y:.1}" r="6" fill="#fff" stroke="#2f855a" stroke-width="2"/><text x="{:.1}" y="{:.1}" fill="#2f855a">{label}</text>"##,
                        x - 3.5,
                        y + 4.0
                    );
                }
            }
            let dir = if a.direction(plan.granularity) > 0 { "+" } else { "−" };
            // The turn as made: one step, or a partial move onto the grid.
            let amount = crate::model::Deg::from_milli(i64::from(a.turned_milli().unsigned_abs()));
            let partial = if a.is_partial(plan.granularity) {
                " (onto the grid)"
            } else {
                ""
            };
            let below = map(lo).1.min(oy + PANEL + 6.0) + 14.0;
            let _ = writeln!(
                s,
                r#"<text x="{:.1}" y="{below:.1}">next: link {} {dir}{amount}° holding {}{partial}</text>"#,
                ox + PAD,
                a.link,
                a.hold
            );
        }
        let _ = writeln!(s, "</g>");
    }
    s.push_str("</svg>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Mode, Move, Problem, Side};

    #[test]
    fn one_panel_per_state_with_marked_links() {
        let p = Problem::from_degrees(90, &[0, 0, 0], &[None, Some(90), None]).unwrap();
        let plan = Plan::from_moves(&p, Mode::Forward, &[Move::new(2, Side::Forward, 1)], true);
        let svg = render(&plan, None, None);
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert_eq!(svg.matches("state ").count(), 2);
        assert_eq!(svg.matches("#2b6cb0").count(), 1, "held link 1 in blue");
        assert_eq!(svg.matches("#dd6b20").count(), 2, "turned links 2 and 3 in orange");
        assert!(svg.contains("next: link 2 +90° holding 1"));
    }
}

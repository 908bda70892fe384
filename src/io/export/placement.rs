//! `placement.png` (and `placement-2.png`, …): the placement plan. The panels seen from above
//! (x to the right, y up), each in its type's colour and labelled with its type id, so that the
//! erector knows which panel goes where; A3 landscape sheets at 300 dpi, at the largest standard
//! scale that gives the typical panel room for its label, the design cut into as many sheets as
//! that takes (each sheet's key shows where it lies in the whole).

use std::path::{Path, PathBuf};

use glam::DVec2;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use rayon::prelude::*;

use super::atomic::WriteError;
use super::palette::type_colour;
use super::png::{render_png, rgb};
use super::title::{draw_title_block, fit_scale, title_lines, PX_PER_PAPER_MM, SCALES};
use crate::pipeline::RunResult;

/// A3 landscape at 300 dpi, px.
pub const PAGE: (u32, u32) = (4961, 3508);
const MARGIN: i32 = 80;
const TITLE: i32 = 400;
/// Label font size, px; a panel is labelled when its inscribed circle holds the label's half
/// width.
const LABEL_PX: u32 = 24;
/// At most this many sheets: a larger design is drawn at a smaller scale (its smallest panels
/// then unlabelled).
const MAX_SHEETS: usize = 64;

/// The file name of placement sheet `k` (0-based).
pub fn sheet_name(k: usize) -> String {
    if k == 0 {
        "placement.png".into()
    } else {
        format!("placement-{}.png", k + 1)
    }
}

/// The drawing area of a sheet, px (left, top, width, height).
fn drawing_area() -> (i32, i32, i32, i32) {
    (MARGIN, MARGIN + 80, PAGE.0 as i32 - 2 * MARGIN, PAGE.1 as i32 - 2 * MARGIN - TITLE - 120)
}

/// A panel's corners in plan (x, y), mm.
fn plan(result: &RunResult, p: usize) -> [DVec2; 3] {
    result.layout.mesh.triangle(p).map(|v| v.truncate())
}

/// The radius of the circle inscribed in a plan triangle, mm.
fn inradius(t: [DVec2; 3]) -> f64 {
    let area = 0.5 * (t[1] - t[0]).perp_dot(t[2] - t[0]).abs();
    let perimeter = t[0].distance(t[1]) + t[1].distance(t[2]) + t[2].distance(t[0]);
    if perimeter > 0.0 {
        2.0 * area / perimeter
    } else {
        0.0
    }
}

/// Writes the placement sheets of `result` into `dir`; returns their paths.
///
/// # Errors
/// [`WriteError`] naming the sheet that failed.
///
/// # Complexity
/// O(panels log panels) (a median) plus O(panels) per sheet's drawing of the panels it holds.
pub fn write_placement(result: &RunResult, dir: &Path) -> Result<Vec<PathBuf>, WriteError> {
    let layout = &result.layout;
    let n = layout.panel_count();
    let plans: Vec<[DVec2; 3]> = (0..n).map(|p| plan(result, p)).collect();
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for t in &plans {
        for p in t {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
    }
    let size = (hi - lo).max(DVec2::splat(1.0));
    let (_, _, aw, ah) = drawing_area();
    // the scale: the median panel's inscribed circle holds half a label ("T001" is about 2.4
    // font sizes wide), unless that takes more than MAX_SHEETS sheets
    let mut radii: Vec<f64> = plans.iter().map(|t| inradius(*t)).filter(|r| *r > 0.0).collect();
    radii.sort_by(f64::total_cmp);
    let median = radii.get(radii.len() / 2).copied().unwrap_or(size.max_element());
    let label_half_px = 0.3 * LABEL_PX as f64 * layout.types.first().map_or(4, |t| t.label.len()) as f64;
    let wanted_px_per_mm = label_half_px / median;
    // the largest 1:N (smallest drawing) that still gives that many px per mm
    let fit_one = fit_scale(size.x.max(size.y * aw as f64 / ah as f64), aw as f64);
    let mut scale = fit_one.0;
    for n in SCALES {
        if PX_PER_PAPER_MM / n >= wanted_px_per_mm && n <= fit_one.0 {
            scale = n;
        }
    }
    let sheets_at = |scale: f64| {
        let px = size * (PX_PER_PAPER_MM / scale);
        ((px.x / aw as f64).ceil().max(1.0) as usize, (px.y / ah as f64).ceil().max(1.0) as usize)
    };
    while sheets_at(scale).0 * sheets_at(scale).1 > MAX_SHEETS {
        scale *= 2.0;
    }
    let (across, down) = sheets_at(scale);
    let px_per_mm = PX_PER_PAPER_MM / scale;
    let tile = DVec2::new(aw as f64, ah as f64) / px_per_mm;
    // each panel on the sheets its plan box touches (sheet rows from the top)
    let mut on_sheet: Vec<Vec<u32>> = vec![Vec::new(); across * down];
    for (p, t) in plans.iter().enumerate() {
        let (a, b) = (t[0].min(t[1]).min(t[2]), t[0].max(t[1]).max(t[2]));
        let col = |x: f64| (((x - lo.x) / tile.x).floor().max(0.0) as usize).min(across - 1);
        let row = |y: f64| (((hi.y - y) / tile.y).floor().max(0.0) as usize).min(down - 1);
        for r in row(b.y)..=row(a.y) {
            for c in col(a.x)..=col(b.x) {
                on_sheet[r * across + c].push(p as u32);
            }
        }
    }
    let count = across * down;
    // the sheets drawn several at once, returned in order
    on_sheet
        .par_iter()
        .enumerate()
        .map(|(k, panels)| {
            let (row, col) = (k / across, k % across);
            // the sheet's window in plan: its top-left corner
            let origin = DVec2::new(lo.x + col as f64 * tile.x, hi.y - row as f64 * tile.y);
            let path = dir.join(sheet_name(k));
            let name = format!(
                "PLACEMENT PLAN, sheet {} of {count} (row {} of {down}, column {} of {across})",
                k + 1,
                row + 1,
                col + 1
            );
            let lines = title_lines(result, &name, scale);
            render_png(&path, PAGE, |root| {
                let e = |e: DrawingAreaErrorKind<_>| e.to_string();
                let (ax, ay, aw, ah) = drawing_area();
                let heading = format!(
                    "Seen from above, x to the right, y up; each panel's type id on it (panels.csv gives each panel's \
                 nodes and hand) - {} of {n} panels on this sheet",
                    panels.len()
                );
                root.draw(&Text::new(heading, (MARGIN, MARGIN), ("sans-serif", 40).into_font().color(&BLACK)))
                    .map_err(e)?;
                let area = root.clone().shrink((ax as u32, ay as u32), (aw as u32, ah as u32));
                let px = |p: DVec2| {
                    let q = (p - origin) * px_per_mm;
                    (q.x.round() as i32, (-q.y).round() as i32)
                };
                for &p in panels {
                    let t = plans[p as usize];
                    let ty = layout.panel_type[p as usize] as usize;
                    let points: Vec<(i32, i32)> = t.iter().map(|v| px(*v)).collect();
                    area.draw(&Polygon::new(points.clone(), rgb(type_colour(ty)).mix(0.55).filled())).map_err(e)?;
                    let mut ring = points.clone();
                    ring.push(points[0]);
                    area.draw(&PathElement::new(ring, RGBColor(60, 60, 60).stroke_width(1))).map_err(e)?;
                    if inradius(t) * px_per_mm >= label_half_px {
                        let c = px((t[0] + t[1] + t[2]) / 3.0);
                        let font = ("sans-serif", LABEL_PX)
                            .into_font()
                            .color(&BLACK)
                            .pos(Pos::new(HPos::Center, VPos::Center));
                        area.draw(&Text::new(layout.types[ty].label.clone(), c, font)).map_err(e)?;
                    }
                }
                area.draw(&Rectangle::new([(0, 0), (aw - 1, ah - 1)], BLACK.stroke_width(2))).map_err(e)?;
                // the key: the whole plan's outline of sheets, this one filled
                let key_w = 360.0;
                let key_px = key_w / (across as f64 * tile.x).max(down as f64 * tile.y);
                let (kx, ky) = (PAGE.0 as i32 - MARGIN - 400, PAGE.1 as i32 - MARGIN - TITLE + 30);
                for s in 0..count {
                    let (r, c) = (s / across, s % across);
                    let x0 = kx + (c as f64 * tile.x * key_px) as i32;
                    let y0 = ky + (r as f64 * tile.y * key_px) as i32;
                    let x1 = kx + ((c + 1) as f64 * tile.x * key_px) as i32;
                    let y1 = ky + ((r + 1) as f64 * tile.y * key_px) as i32;
                    let style = if s == k { RGBColor(120, 120, 120).filled() } else { BLACK.stroke_width(1) };
                    root.draw(&Rectangle::new([(x0, y0), (x1, y1)], style)).map_err(e)?;
                }
                let bottom = PAGE.1 as i32 - MARGIN;
                draw_title_block(root, ((MARGIN, bottom - TITLE), (PAGE.0 as i32 - MARGIN - 440, bottom)), &lines)
            })?;
            Ok(path)
        })
        .collect()
}

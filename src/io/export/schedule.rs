//! `schedule.png` (and `schedule-2.png`, … for more types): A4 sheets at 300 dpi, every type's cut
//! panel drawn at one standard scale (stated in the title block, true when printed at 100%) as
//! its cut file draws it: seen from outside, corners A, B, C, edge lengths along the edges,
//! corner angles, with the type's id, colour, count, hands, area each and in all, and how many
//! slots take it turned over.

use std::path::{Path, PathBuf};

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use rayon::prelude::*;

use super::atomic::WriteError;
use super::cut::{cut_sheets, CutSheet};
use super::palette::type_colour;
use super::png::{render_png, rgb};
use super::title::{draw_title_block, fit_scale, title_lines};
use crate::pipeline::RunResult;

/// Cells per row and rows per sheet.
const COLUMNS: usize = 4;
const ROWS: usize = 5;
/// A4 portrait at 300 dpi, px.
pub const PAGE: (u32, u32) = (2480, 3508);
/// Page margin, px.
const MARGIN: i32 = 80;
/// Cell size, px.
const CELL: (i32, i32) = (580, 560);
/// The title block's height, px.
const TITLE: i32 = 400;
/// The drawing's room in a cell (width and height, px): the rest holds the labels.
const DRAWING_WIDTH: f64 = 440.0;
const DRAWING_HEIGHT: f64 = 290.0;

/// The file name of schedule page `k` (0-based).
pub fn page_name(k: usize) -> String {
    if k == 0 {
        "schedule.png".into()
    } else {
        format!("schedule-{}.png", k + 1)
    }
}

/// Types on one sheet.
pub const TYPES_PER_PAGE: usize = COLUMNS * ROWS;

/// Writes the schedule pages of `result` into `dir`; returns their paths.
///
/// # Errors
/// [`WriteError`] naming the page that failed.
pub fn write_schedule(result: &RunResult, dir: &Path) -> Result<Vec<PathBuf>, WriteError> {
    let layout = &result.layout;
    let sheets = cut_sheets(layout);
    let pages = sheets.len().div_ceil(TYPES_PER_PAGE).max(1);
    // one standard scale at which the longest and the tallest panel fit their room
    let longest = layout.types.iter().map(|t| t.mother.edges_mm[2]).fold(1.0, f64::max);
    let tallest = layout.types.iter().map(|t| t.mother.outline[2].y).fold(0.0, f64::max);
    let (scale, px_per_mm) = fit_scale(longest.max(tallest * DRAWING_WIDTH / DRAWING_HEIGHT), DRAWING_WIDTH);
    // the sheets drawn several at once, returned in order
    (0..pages)
        .into_par_iter()
        .map(|page| {
            let path = dir.join(page_name(page));
            let first = page * TYPES_PER_PAGE;
            let on_page = &sheets[first..(first + TYPES_PER_PAGE).min(sheets.len())];
            let lines = title_lines(result, &format!("PANEL SCHEDULE, sheet {} of {pages}", page + 1), scale);
            render_png(&path, PAGE, |root| {
                let e = |e: DrawingAreaErrorKind<_>| e.to_string();
                let heading = format!(
                    "{} panels in {} types at {} mm; types {}-{} of {}",
                    layout.panel_count(),
                    layout.types.len(),
                    layout.tolerance_mm,
                    first + 1,
                    first + on_page.len(),
                    sheets.len()
                );
                let font = ("sans-serif", 44).into_font().color(&BLACK);
                root.draw(&Text::new(heading, (MARGIN, MARGIN), font)).map_err(e)?;
                // a scale bar of 1 m (or what fits) at the sheet's scale
                let bar_mm = if 1_000.0 * px_per_mm <= 600.0 { 1_000.0 } else { 100.0 };
                let bar = (bar_mm * px_per_mm).round() as i32;
                let (x, y) = (PAGE.0 as i32 - MARGIN - bar - 160, MARGIN + 24);
                root.draw(&PathElement::new(vec![(x, y), (x + bar, y)], BLACK.stroke_width(5))).map_err(e)?;
                let label = format!("{} m at 1:{scale}", bar_mm / 1_000.0);
                root.draw(&Text::new(label, (x + bar + 14, y - 16), ("sans-serif", 30).into_font().color(&BLACK)))
                    .map_err(e)?;
                for (k, sheet) in on_page.iter().enumerate() {
                    let at = (MARGIN + (k % COLUMNS) as i32 * CELL.0, MARGIN + 100 + (k / COLUMNS) as i32 * CELL.1);
                    draw_cell(root, sheet, first + k, at, px_per_mm)?;
                }
                let bottom = PAGE.1 as i32 - MARGIN;
                draw_title_block(root, ((MARGIN, bottom - TITLE), (PAGE.0 as i32 - MARGIN, bottom)), &lines)
            })?;
            Ok(path)
        })
        .collect()
}

/// One type's cell: header, drawing to scale with its labels, and the counts below.
fn draw_cell<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    sheet: &CutSheet,
    index: usize,
    (cx, cy): (i32, i32),
    px_per_mm: f64,
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let text = |size: u32| ("sans-serif", size).into_font().color(&BLACK);
    let centred = |size: u32| text(size).pos(Pos::new(HPos::Center, VPos::Center));
    let colour = rgb(type_colour(index));
    root.draw(&Rectangle::new(
        [(cx + 4, cy + 4), (cx + CELL.0 - 4, cy + CELL.1 - 4)],
        RGBColor(190, 190, 190).stroke_width(2),
    ))
    .map_err(e)?;
    root.draw(&Rectangle::new([(cx + 20, cy + 20), (cx + 70, cy + 70)], colour.filled())).map_err(e)?;
    root.draw(&Text::new(format!("{}  x {}", sheet.label, sheet.count), (cx + 86, cy + 22), text(44))).map_err(e)?;
    let [r, l, s] = sheet.hands;
    root.draw(&Text::new(format!("hands R {r}  L {l}  S {s}"), (cx + 86, cy + 72), text(28))).map_err(e)?;
    // the drawing, centred in its room; corner C above the long edge
    let c = sheet.corners;
    let width =
        c.iter().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max) - c.iter().map(|p| p.x).fold(f64::INFINITY, f64::min);
    let height = c.iter().map(|p| p.y).fold(0.0, f64::max);
    let left = c.iter().map(|p| p.x).fold(f64::INFINITY, f64::min);
    let ox = cx as f64 + 0.5 * (CELL.0 as f64 - width * px_per_mm) - left * px_per_mm;
    let oy = cy as f64 + 290.0 + 0.5 * height * px_per_mm;
    let px = |p: glam::DVec2| ((ox + p.x * px_per_mm).round() as i32, (oy - p.y * px_per_mm).round() as i32);
    let points: Vec<(i32, i32)> = c.iter().map(|p| px(*p)).collect();
    root.draw(&Polygon::new(points.clone(), colour.mix(0.8).filled())).map_err(e)?;
    let mut ring = points.clone();
    ring.push(points[0]);
    root.draw(&PathElement::new(ring, RGBColor(40, 40, 40).stroke_width(2))).map_err(e)?;
    let centroid = (c[0] + c[1] + c[2]) / 3.0;
    let centroid_px = glam::DVec2::new(ox + centroid.x * px_per_mm, oy - centroid.y * px_per_mm);
    let angles = sheet.angles_deg();
    let edges = sheet.edges();
    for k in 0..3 {
        // corner letters outside the corner, angles just inside it
        let p = glam::DVec2::new(points[k].0 as f64, points[k].1 as f64);
        let away = (p - centroid_px).normalize_or_zero();
        let at = p + away * 26.0;
        root.draw(&Text::new(["A", "B", "C"][k], (at.x as i32, at.y as i32), centred(32))).map_err(e)?;
        let inside = p - away * 52.0;
        root.draw(&Text::new(format!("{:.1}°", angles[k]), (inside.x as i32, inside.y as i32), centred(22)))
            .map_err(e)?;
        // edge k (a = BC, b = CA, c = AB) labelled beside its midpoint, outside the panel
        let (q, r) = (points[(k + 1) % 3], points[(k + 2) % 3]);
        let mid = glam::DVec2::new(0.5 * (q.0 + r.0) as f64, 0.5 * (q.1 + r.1) as f64);
        let out = (mid - centroid_px).normalize_or_zero();
        let at = mid + out * 30.0;
        let label = format!("{} {:.1}", ["a", "b", "c"][k], edges[k]);
        root.draw(&Text::new(label, (at.x as i32, at.y as i32), centred(26))).map_err(e)?;
    }
    let area = sheet.area_mm2 / 1e6;
    let lines = [
        format!("area {area:.4} m², {:.2} m² in all", area * sheet.count as f64),
        if sheet.turned_over == 0 {
            "every slot as drawn".to_string()
        } else {
            format!("{} as drawn, {} turned over", sheet.as_drawn, sheet.turned_over)
        },
    ];
    for (k, line) in lines.into_iter().enumerate() {
        root.draw(&Text::new(line, (cx + 20, cy + CELL.1 - 84 + 38 * k as i32), text(26))).map_err(e)?;
    }
    Ok(())
}

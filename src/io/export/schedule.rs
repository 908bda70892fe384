//! `schedule.png`: every mother panel drawn to one scale in a grid, labelled with its type id,
//! count, three edge lengths (mm) and area (m²), with its colour swatch. Types beyond one page go
//! to `schedule-2.png`, `schedule-3.png`, …

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::atomic::WriteError;
use super::palette::type_colour;
use super::png::{render_png, rgb};
use crate::panels::PanelLayout;

/// Cells per row and rows per page.
const COLUMNS: usize = 6;
const ROWS: usize = 8;
/// Cell size, px.
const CELL: (u32, u32) = (300, 250);
/// Page header height, px.
const HEADER: u32 = 60;

/// The file name of schedule page `k` (0-based).
pub fn page_name(k: usize) -> String {
    if k == 0 {
        "schedule.png".into()
    } else {
        format!("schedule-{}.png", k + 1)
    }
}

/// Writes the schedule pages of `layout` into `dir`; returns their paths.
///
/// # Errors
/// [`WriteError`] naming the page that failed.
pub fn write_schedule(layout: &PanelLayout, dir: &Path) -> Result<Vec<PathBuf>, WriteError> {
    let per_page = COLUMNS * ROWS;
    let pages = layout.types.len().div_ceil(per_page).max(1);
    let longest = layout.types.iter().map(|t| t.mother.edges_mm[2]).fold(1.0, f64::max);
    // one scale for every panel: the longest mother fills a cell's drawing width
    let px_per_mm = (CELL.0 as f64 - 40.0) / longest;
    let size = (CELL.0 * COLUMNS as u32, HEADER + CELL.1 * ROWS as u32);
    let mut written = Vec::with_capacity(pages);
    for page in 0..pages {
        let path = dir.join(page_name(page));
        let first = page * per_page;
        let types = &layout.types[first..(first + per_page).min(layout.types.len())];
        render_png(&path, size, |root| {
            let e = |e: DrawingAreaErrorKind<_>| e.to_string();
            let title = format!(
                "Panel schedule: {} panels, {} types at {} mm (page {} of {}), all panels to one scale",
                layout.panel_count(),
                layout.types.len(),
                layout.tolerance_mm,
                page + 1,
                pages
            );
            root.draw(&Text::new(title, (16, 14), ("sans-serif", 22).into_font().color(&BLACK))).map_err(e)?;
            // scale bar: 1 m
            let bar = (1_000.0 * px_per_mm).round() as i32;
            let y = 46;
            root.draw(&PathElement::new(vec![(16, y), (16 + bar, y)], BLACK.stroke_width(3))).map_err(e)?;
            root.draw(&Text::new("1 m", (22 + bar, y - 8), ("sans-serif", 16).into_font().color(&BLACK))).map_err(e)?;
            for (k, t) in types.iter().enumerate() {
                let index = first + k;
                let (cx, cy) =
                    ((k % COLUMNS) as i32 * CELL.0 as i32, HEADER as i32 + (k / COLUMNS) as i32 * CELL.1 as i32);
                let colour = rgb(type_colour(index));
                root.draw(&Rectangle::new(
                    [(cx + 2, cy + 2), (cx + CELL.0 as i32 - 2, cy + CELL.1 as i32 - 2)],
                    RGBColor(200, 200, 200).stroke_width(1),
                ))
                .map_err(e)?;
                root.draw(&Rectangle::new([(cx + 10, cy + 10), (cx + 34, cy + 34)], colour.filled())).map_err(e)?;
                let label = format!("{}  x {}", t.label, t.count);
                root.draw(&Text::new(label, (cx + 42, cy + 12), ("sans-serif", 20).into_font().color(&BLACK)))
                    .map_err(e)?;
                // the mother's outline, long edge horizontal, to scale
                let o = t.mother.outline;
                let ox = cx + 20;
                let oy = cy + 175;
                let pts: Vec<(i32, i32)> = o
                    .iter()
                    .map(|p| (ox + (p.x * px_per_mm).round() as i32, oy - (p.y * px_per_mm).round() as i32))
                    .collect();
                root.draw(&Polygon::new(pts.clone(), colour.mix(0.85).filled())).map_err(e)?;
                let mut ring = pts.clone();
                ring.push(pts[0]);
                root.draw(&PathElement::new(ring, RGBColor(70, 70, 70).stroke_width(1))).map_err(e)?;
                let [s, m, l] = t.mother.edges_mm;
                let text = format!("{s:.1} / {m:.1} / {l:.1} mm");
                root.draw(&Text::new(text, (cx + 12, cy + 190), ("sans-serif", 16).into_font().color(&BLACK)))
                    .map_err(e)?;
                let area = format!("area {:.4} m2", t.mother.area_mm2 / 1e6);
                root.draw(&Text::new(area, (cx + 12, cy + 212), ("sans-serif", 16).into_font().color(&BLACK)))
                    .map_err(e)?;
            }
            Ok(())
        })?;
        written.push(path);
    }
    Ok(written)
}

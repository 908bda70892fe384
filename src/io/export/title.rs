//! The title block of the printed sheets (schedule and placement plan): what the sheet is, the
//! project, the date, the tessera that drew it, the tolerance and its rule, the budget, the units
//! and the scale.

use std::time::{SystemTime, UNIX_EPOCH};

use plotters::prelude::*;

use crate::pipeline::RunResult;

/// Pixels per inch of every sheet (declared in the PNG's pHYs chunk, so that a sheet printed at
/// 100% comes out at its stated scale).
pub const DPI: f64 = 300.0;

/// Pixels per mm on paper.
pub const PX_PER_PAPER_MM: f64 = DPI / 25.4;

/// The scales a drawing is offered at (1:N), from large to small.
pub const SCALES: [f64; 16] =
    [1.0, 2.0, 5.0, 10.0, 20.0, 25.0, 50.0, 100.0, 200.0, 250.0, 500.0, 1e3, 2e3, 2.5e3, 5e3, 1e4];

/// The largest standard scale 1:N at which `length_mm` fits into `paper_px` pixels of a sheet,
/// and the pixels per design mm at it.
pub fn fit_scale(length_mm: f64, paper_px: f64) -> (f64, f64) {
    let paper_mm = paper_px / PX_PER_PAPER_MM;
    let n = SCALES.iter().copied().find(|n| length_mm / n <= paper_mm).unwrap_or_else(|| (length_mm / paper_mm).ceil());
    (n, PX_PER_PAPER_MM / n)
}

/// Today's date as `YYYY-MM-DD` (UTC).
pub fn today() -> String {
    civil_date(SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_secs() / 86_400).unwrap_or(0) as i64)
}

/// The date `days` after 1970-01-01, as `YYYY-MM-DD`.
fn civil_date(days: i64) -> String {
    // the civil date of a day count (Howard Hinnant's days-from-civil, inverted)
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1_460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02}")
}

/// The lines of a sheet's title block.
pub fn title_lines(result: &RunResult, sheet: &str, scale: f64) -> [String; 4] {
    let r = &result.report;
    let l = &result.layout;
    let budget = match r.max_deviation_mm {
        Some(mm) => format!("every node within {mm} mm of the design surface"),
        None => "no deviation budget".to_string(),
    };
    [
        format!("{sheet}  |  project {}  |  {}  |  tessera {}", r.input, today(), env!("CARGO_PKG_VERSION")),
        format!(
            "{} panels, {} types (method {}, handedness {})  |  {budget}",
            l.panel_count(),
            l.types.len(),
            r.method,
            l.handedness.name()
        ),
        format!(
            "tolerance {} mm: each panel's sorted edges within {} mm of its type's mother, the smallest member, which is \
             the panel cut",
            l.tolerance_mm, l.tolerance_mm
        ),
        format!(
            "lengths in mm, panels seen from outside the surface  |  scale 1:{scale} when printed at 100% ({DPI} dpi)"
        ),
    ]
}

/// Draws a title block of `lines` in the box from `top_left` to `bottom_right`.
///
/// # Errors
/// The drawing backend's error, as text.
pub fn draw_title_block<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    (top_left, bottom_right): ((i32, i32), (i32, i32)),
    lines: &[String],
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.draw(&Rectangle::new([top_left, bottom_right], BLACK.stroke_width(3))).map_err(e)?;
    let height = (bottom_right.1 - top_left.1) / lines.len().max(1) as i32;
    for (k, line) in lines.iter().enumerate() {
        let y = top_left.1 + k as i32 * height + height / 4;
        let size = if k == 0 { 40 } else { 32 };
        let style = ("sans-serif", size).into_font().color(&BLACK);
        root.draw(&Text::new(line.clone(), (top_left.0 + 24, y), style)).map_err(e)?;
        if k > 0 {
            let y = top_left.1 + k as i32 * height;
            root.draw(&PathElement::new(vec![(top_left.0, y), (bottom_right.0, y)], BLACK.stroke_width(1)))
                .map_err(e)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scales_are_standard_and_fit() {
        // 37 mm of paper: a 1,411 mm edge fits at 1:50 (28 mm), not at 1:25 (56 mm)
        let px = 37.0 * PX_PER_PAPER_MM;
        assert_eq!(fit_scale(1_411.0, px).0, 50.0);
        assert_eq!(fit_scale(30.0, px).0, 1.0);
        let (n, per_mm) = fit_scale(5e6, px);
        assert!(5e6 / n <= 37.0 + 1e-9 && (per_mm * n - PX_PER_PAPER_MM).abs() < 1e-9);
    }

    #[test]
    fn day_counts_become_civil_dates() {
        assert_eq!(civil_date(0), "1970-01-01");
        assert_eq!(civil_date(11_016), "2000-02-29");
        assert_eq!(civil_date(11_017), "2000-03-01");
        assert_eq!(civil_date(-1), "1969-12-31");
        assert_eq!(civil_date(20_804), "2026-12-17");
    }
}

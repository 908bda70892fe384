//! PNG rendering shared by the schedule and the charts: the embedded font (DejaVu Sans, so text
//! renders on machines without any installed font) and atomic writes of plotters bitmaps.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;

use super::atomic::WriteError;

static FONT: Once = Once::new();

/// Registers the embedded DejaVu Sans as plotters' "sans-serif" (once per process).
pub fn register_fonts() {
    FONT.call_once(|| {
        // the bytes are a valid TrueType font shipped by the dejavu crate
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
        let _ = plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
    });
}

/// Renders a `width × height` PNG at `path` through `draw`, writing it under a temporary name
/// first and renaming it when complete.
///
/// # Errors
/// [`WriteError`] naming `path` when drawing or writing fails.
pub fn render_png(
    path: &Path,
    (width, height): (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> Result<(), String>,
) -> Result<(), WriteError> {
    register_fonts();
    let err = |msg: String| WriteError { file: path.to_path_buf(), source: std::io::Error::other(msg) };
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp-{}.png", std::process::id()));
    let result = (|| {
        let root = BitMapBackend::new(&tmp, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        draw(&root)?;
        root.present().map_err(|e| e.to_string())
    })();
    if let Err(msg) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(err(msg));
    }
    std::fs::rename(&tmp, path).map_err(|source| WriteError { file: path.to_path_buf(), source })
}

/// A plotters colour from a palette colour.
pub fn rgb(c: [f64; 3]) -> RGBColor {
    let b = c.map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8);
    RGBColor(b[0], b[1], b[2])
}

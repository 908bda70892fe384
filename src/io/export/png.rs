//! PNG rendering shared by the schedule and the charts: the embedded font (DejaVu Sans, so text
//! renders on machines without any installed font) and atomic writes of plotters bitmaps.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;

use super::atomic::{write_atomic, WriteError};
use super::title::DPI;

static FONT: Once = Once::new();

/// Registers the embedded DejaVu Sans as plotters' "sans-serif" (once per process).
pub fn register_fonts() {
    FONT.call_once(|| {
        // the bytes are a valid TrueType font shipped by the dejavu crate
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
        let _ = plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
    });
}

/// Renders a `width × height` PNG at `path` through `draw`, declared at [`DPI`] (the pHYs
/// chunk) so that the sheets drawn to a scale print to it, and writes it atomically.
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
    let mut pixels = vec![255u8; width as usize * height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, (width, height)).into_drawing_area();
        draw(&root).map_err(err)?;
        root.present().map_err(|e| err(e.to_string()))?;
    }
    write_atomic(path, |w| {
        let mut encoder = png::Encoder::new(w, width, height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(png::Compression::Default);
        encoder.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
        let per_metre = (DPI / 0.0254).round() as u32;
        encoder.set_pixel_dims(Some(png::PixelDimensions { xppu: per_metre, yppu: per_metre, unit: png::Unit::Meter }));
        let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
        writer.write_image_data(&pixels).map_err(std::io::Error::other)?;
        writer.finish().map_err(std::io::Error::other)
    })
}

/// A plotters colour from a palette colour.
pub fn rgb(c: [f64; 3]) -> RGBColor {
    let b = c.map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8);
    RGBColor(b[0], b[1], b[2])
}

//! Deterministic distinct colours for panel types: hues stepped by the golden angle, so that types
//! founded one after another (usually neighbours on the surface) get far-apart hues, with
//! lightness and saturation cycling to separate types whose hues come close.

/// Linear-free sRGB colour, components in 0..=1.
pub type Rgb = [f64; 3];

/// The colour of type `index` (0-based).
pub fn type_colour(index: usize) -> Rgb {
    const GOLDEN_ANGLE_DEG: f64 = 137.507_764_050_037_85;
    let hue = (index as f64 * GOLDEN_ANGLE_DEG).rem_euclid(360.0);
    let saturation = [0.72, 0.55, 0.85][index % 3];
    let value = [0.92, 0.78, 0.64][(index / 3) % 3];
    hsv_to_rgb(hue, saturation, value)
}

/// HSV (hue in degrees) to RGB.
pub fn hsv_to_rgb(h: f64, s: f64, v: f64) -> Rgb {
    let c = v * s;
    let hp = (h / 60.0).rem_euclid(6.0);
    let x = c * (1.0 - (hp.rem_euclid(2.0) - 1.0).abs());
    let (r, g, b) = match hp as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    [r + m, g + m, b + m]
}

/// `#rrggbb` of a colour.
pub fn hex(c: Rgb) -> String {
    let b = c.map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8);
    format!("#{:02x}{:02x}{:02x}", b[0], b[1], b[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn consecutive_types_differ_visibly() {
        for i in 0..500 {
            let (a, b) = (type_colour(i), type_colour(i + 1));
            let d: f64 = (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt();
            assert!(d > 0.15, "types {i} and {} too alike", i + 1);
        }
        assert_eq!(hex([1.0, 0.0, 0.5]), "#ff0080");
    }
}

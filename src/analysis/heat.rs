//! Heat-map scales: a per-panel value (kink angle, deviation) cut into seven equal ranges, coloured
//! blue → red as in the paper's Figures 8 and 18.

use serde::Serialize;

/// Number of ranges of a heat map.
pub const HEAT_RANGES: usize = 7;

/// The limits of a heat map's ranges: range k is `[limits[k], limits[k + 1]]`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HeatScale {
    pub limits: [f64; HEAT_RANGES + 1],
    /// Values above the top limit (a fixed scale's), counted in the top range.
    pub above_top: usize,
}

impl HeatScale {
    /// Seven equal ranges from 0 to the largest of `values` (a flat scale of width 1 when all are 0).
    pub fn from_values(values: &[f64]) -> Self {
        let max = values.iter().copied().filter(|v| v.is_finite()).fold(0.0, f64::max);
        let top = if max > 0.0 { max } else { 1.0 };
        Self::up_to(top, values)
    }

    /// Seven equal ranges from 0 to `top` (a fixed scale, so that runs compare by colour; a
    /// deviation map's top is the budget); values above it fall in the top range.
    pub fn up_to(top: f64, values: &[f64]) -> Self {
        let above_top = values.iter().filter(|v| **v > top).count();
        Self { limits: std::array::from_fn(|k| top * k as f64 / HEAT_RANGES as f64), above_top }
    }

    /// `from_values`, or `up_to(top)` when a top is given.
    pub fn fixed_or_own(top: Option<f64>, values: &[f64]) -> Self {
        top.map_or_else(|| Self::from_values(values), |top| Self::up_to(top, values))
    }

    /// The range (0..7) a value falls in.
    pub fn range_of(&self, value: f64) -> usize {
        let top = self.limits[HEAT_RANGES];
        if value.is_nan() || value <= 0.0 {
            return 0;
        }
        ((value / top * HEAT_RANGES as f64) as usize).min(HEAT_RANGES - 1)
    }

    /// Blue (range 0) to red (range 6), through cyan, green and yellow.
    pub fn colour(range: usize) -> [f64; 3] {
        let t = range as f64 / (HEAT_RANGES - 1) as f64;
        hue_ramp(t)
    }
}

/// Hue ramp from blue (t = 0) to red (t = 1) at full saturation.
pub fn hue_ramp(t: f64) -> [f64; 3] {
    let h = (1.0 - t.clamp(0.0, 1.0)) * 240.0 / 60.0;
    let x = 1.0 - (h % 2.0 - 1.0).abs();
    match h as u32 {
        0 => [1.0, x, 0.0],
        1 => [x, 1.0, 0.0],
        2 => [0.0, 1.0, x],
        _ => [0.0, x, 1.0],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_and_colours() {
        let s = HeatScale::from_values(&[0.0, 3.5, 7.0]);
        assert_eq!(s.limits[7], 7.0);
        assert_eq!(s.range_of(0.0), 0);
        assert_eq!(s.range_of(3.5), 3);
        assert_eq!(s.range_of(7.0), 6);
        assert_eq!(HeatScale::colour(0), [0.0, 0.0, 1.0]);
        assert_eq!(HeatScale::colour(6), [1.0, 0.0, 0.0]);
        assert_eq!(HeatScale::from_values(&[0.0]).limits[7], 1.0);
        // a fixed top: the same colours whatever the run's own largest value
        let f = HeatScale::up_to(10.0, &[1.0, 9.0, 12.0]);
        assert_eq!((f.limits[7], f.above_top), (10.0, 1));
        assert_eq!((f.range_of(9.0), f.range_of(12.0)), (6, 6));
        assert_eq!(HeatScale::fixed_or_own(None, &[2.0]).limits[7], 2.0);
    }
}

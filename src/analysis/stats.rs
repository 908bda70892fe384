//! Summary statistics of samples: edge-length statistics and mean / p95 / max summaries.

use serde::Serialize;

/// Resolution (mm) at which edge lengths count as distinct.
pub const DISTINCT_RESOLUTION_MM: f64 = 0.1;

/// Statistics of a set of edge lengths (mm).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct EdgeStats {
    pub min: f64,
    pub max: f64,
    pub mean: f64,
    /// Population standard deviation.
    pub std: f64,
    /// Number of distinct lengths at [`DISTINCT_RESOLUTION_MM`].
    pub distinct: usize,
}

impl EdgeStats {
    /// Statistics of `lengths` (all zero for an empty slice).
    pub fn of(lengths: &[f64]) -> Self {
        if lengths.is_empty() {
            return Self::default();
        }
        let n = lengths.len() as f64;
        let mean = lengths.iter().sum::<f64>() / n;
        let var = lengths.iter().map(|l| (l - mean) * (l - mean)).sum::<f64>() / n;
        let mut keys: Vec<i64> = lengths.iter().map(|l| (l / DISTINCT_RESOLUTION_MM).round() as i64).collect();
        keys.sort_unstable();
        keys.dedup();
        Self {
            min: lengths.iter().copied().fold(f64::INFINITY, f64::min),
            max: lengths.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            mean,
            std: var.sqrt(),
            distinct: keys.len(),
        }
    }

    /// max − min.
    pub fn range(&self) -> f64 {
        self.max - self.min
    }
}

/// Mean, 95th percentile and maximum of a sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Summary {
    pub mean: f64,
    pub p95: f64,
    pub max: f64,
}

impl Summary {
    /// Summary of `values` (all zero for an empty slice). The percentile is the nearest-rank one.
    pub fn of(values: &[f64]) -> Self {
        if values.is_empty() {
            return Self::default();
        }
        let mut sorted = values.to_vec();
        sorted.sort_unstable_by(f64::total_cmp);
        let rank = ((0.95 * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
        Self {
            mean: values.iter().sum::<f64>() / values.len() as f64,
            p95: sorted[rank - 1],
            max: sorted[sorted.len() - 1],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edge_stats_closed_form() {
        let s = EdgeStats::of(&[1.0, 2.0, 3.0, 4.0, 4.04]);
        assert_eq!(s.min, 1.0);
        assert_eq!(s.max, 4.04);
        assert!((s.mean - 2.808).abs() < 1e-12);
        assert_eq!(s.distinct, 4);
        let t = EdgeStats::of(&[2.0, 4.0]);
        assert!((t.std - 1.0).abs() < 1e-12);
    }

    #[test]
    fn summary_percentile_is_nearest_rank() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        let s = Summary::of(&v);
        assert_eq!(s.p95, 95.0);
        assert_eq!(s.max, 100.0);
        assert!((s.mean - 50.5).abs() < 1e-12);
        assert_eq!(Summary::of(&[]), Summary::default());
    }
}

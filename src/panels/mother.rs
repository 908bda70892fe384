//! Mother panels (the method's fifth stage): in every panel type, the member of least area is the
//! one size fabricated for all of the type's slots. The binning chooses it (and keeps every member
//! within the tolerance of it); this module describes it for the exporters.

use glam::{DVec2, DVec3};
use serde::Serialize;

pub use super::binning::area_from_edges;
use super::binning::{Binning, PanelKey};

/// The fabricated panel of one type.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MotherPanel {
    /// The panel (face index) chosen as mother.
    pub panel: u32,
    /// Its sorted edge lengths, mm.
    pub edges_mm: PanelKey,
    /// Its area, mm².
    pub area_mm2: f64,
    /// Its corners in its own plane (mm): corner k is opposite sorted edge k; the long edge runs
    /// along +x from the origin, the third corner has y > 0.
    pub outline: [DVec2; 3],
}

/// The planar outline of a triangle with sorted edges `k` (see [`MotherPanel::outline`]).
pub fn outline(k: &PanelKey) -> [DVec2; 3] {
    let [s, m, l] = *k;
    // corner 2 (opposite the long edge) sits above the long edge from corner 0 to corner 1;
    // corner 0 is opposite the short edge, so |corner1 − corner2| = s and |corner0 − corner2| = m
    let x = (l * l + m * m - s * s) / (2.0 * l);
    let y = (m * m - x * x).max(0.0).sqrt();
    [DVec2::ZERO, DVec2::new(l, 0.0), DVec2::new(x, y)]
}

/// The mother panel of every type, as the binning chose it: the least-area member (the lowest
/// panel index on a tie).
///
/// # Complexity
/// O(types).
pub fn mother_panels(binning: &Binning, triangles: &[[DVec3; 3]]) -> Vec<MotherPanel> {
    binning
        .mothers
        .iter()
        .zip(&binning.mother_keys)
        .map(|(&panel, edges)| {
            let [a, b, c] = triangles[panel as usize];
            let area = 0.5 * (b - a).cross(c - a).length();
            MotherPanel { panel, edges_mm: *edges, area_mm2: area, outline: outline(edges) }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::panels::binning::{bin, panel_key};

    #[test]
    fn heron_and_outline_agree() {
        let k = [3.0, 4.0, 5.0];
        assert!((area_from_edges(&k) - 6.0).abs() < 1e-12);
        let o = outline(&k);
        assert!((o[1].distance(o[2]) - 3.0).abs() < 1e-12);
        assert!((o[0].distance(o[2]) - 4.0).abs() < 1e-12);
        assert!((o[0].distance(o[1]) - 5.0).abs() < 1e-12);
    }

    #[test]
    fn mother_is_the_least_area_member() {
        let tri = |s: f64| [DVec3::ZERO, DVec3::new(1_000.0 * s, 0.0, 0.0), DVec3::new(0.0, 800.0 * s, 0.0)];
        let triangles = vec![tri(1.0), tri(0.9995), tri(1.0004), tri(2.0)];
        let keys: Vec<_> = triangles.iter().map(|t| panel_key(*t)).collect();
        let b = bin(&keys, 1.0).unwrap();
        // the smaller second panel becomes the first type's mother; the third is within 1 mm of
        // the first panel but 1.15 mm from that mother in its long edge, so it founds a type
        assert_eq!(b.type_of, [0, 0, 1, 2]);
        let m = mother_panels(&b, &triangles);
        assert_eq!(m[0].panel, 1);
        assert_eq!(m[1].panel, 2);
        assert_eq!(m[2].panel, 3);
        assert!((m[0].area_mm2 - area_from_edges(&m[0].edges_mm)).abs() < 1e-6);
    }
}

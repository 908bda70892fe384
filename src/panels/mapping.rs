//! Mapping (the method's sixth stage): every panel slot receives its type's mother panel, placed by
//! the best-fit rigid motion (least squares over the three corresponding corners), and the cost of
//! that substitution is measured: the largest gap between a placed mother corner and the slot's
//! corner, and the area difference.
//!
//! Corners correspond by sorted edge order (the corner opposite the shortest edge to the mother's
//! corner opposite its shortest edge, and so on). For coplanar corner sets the optimal rotation
//! maps the mother's plane onto the slot's, so the fit reduces to a 2D Procrustes problem in the
//! slot's plane, solved in closed form. Mirror images are the same panel turned over: the
//! placement says which slots receive the mother turned over.

use glam::{DMat3, DVec2, DVec3};
use serde::Serialize;

use super::mother::MotherPanel;

/// Where and how a mother panel sits in its slot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Placement {
    /// Proper rotation taking the mother's outline plane (x, y, 0) into the slot.
    pub rotation: DMat3,
    /// Translation after the rotation, mm.
    pub translation: DVec3,
    /// Whether the mother is placed turned over: its outline's +z side faces the inside of the
    /// surface (the slot is the mother's mirror image as seen from outside).
    pub flipped: bool,
    /// Largest distance between a placed mother corner and the slot's corner, mm (the offset).
    pub max_gap_mm: f64,
    /// Slot area minus mother area, mm² (≥ 0: the mother is the smallest member).
    pub area_difference_mm2: f64,
}

impl Placement {
    /// The placed mother corners in world coordinates, in the mother's corner order.
    pub fn corners(&self, mother: &MotherPanel) -> [DVec3; 3] {
        mother.outline.map(|o| self.rotation * o.extend(0.0) + self.translation)
    }
}

/// Slot corners reordered so that corner k is opposite the k-th shortest edge.
pub fn corners_by_sorted_edge(t: [DVec3; 3]) -> [DVec3; 3] {
    sorted_corner_order(t).map(|k| t[k])
}

/// The indices of `t`'s corners opposite its shortest, middle and longest edge: the corners that
/// take the mother's corners A, B, C when it is placed (see [`place`]).
pub fn sorted_corner_order(t: [DVec3; 3]) -> [usize; 3] {
    let opposite = [t[1].distance(t[2]), t[2].distance(t[0]), t[0].distance(t[1])];
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| opposite[a].total_cmp(&opposite[b]).then(a.cmp(&b)));
    order
}

/// Best-fit rigid placement of `mother` into the slot triangle `slot` (corners in the mesh's
/// winding, which faces the outside of the surface).
pub fn place(mother: &MotherPanel, slot: [DVec3; 3]) -> Placement {
    let q = corners_by_sorted_edge(slot);
    let cq = (q[0] + q[1] + q[2]) / 3.0;
    let e1 = (q[1] - q[0]).normalize_or(DVec3::X);
    // the plane's normal as the sorted corners wind: the mother's outline winds the same way
    // (corner 2 on the +y side of corners 0 → 1), so no reflection is ever needed in-plane
    let n = (q[1] - q[0]).cross(q[2] - q[0]).normalize_or(e1.any_orthonormal_vector());
    let e2 = n.cross(e1);
    let s = q.map(|p| DVec2::new((p - cq).dot(e1), (p - cq).dot(e2)));
    let co = (mother.outline[0] + mother.outline[1] + mother.outline[2]) / 3.0;
    let o = mother.outline.map(|p| p - co);
    let (mut dot, mut cross) = (0.0, 0.0);
    for k in 0..3 {
        dot += o[k].dot(s[k]);
        cross += o[k].perp_dot(s[k]);
    }
    let (sin, cos) = cross.atan2(dot).sin_cos();
    // local x axis → cos e1 + sin e2, local y axis → −sin e1 + cos e2, local z → n
    let a1 = e1 * cos + e2 * sin;
    let a2 = e2 * cos - e1 * sin;
    let rotation = DMat3::from_cols(a1, a2, a1.cross(a2));
    let translation = cq - rotation * co.extend(0.0);
    let outward = (slot[1] - slot[0]).cross(slot[2] - slot[0]);
    let mut placement =
        Placement { rotation, translation, flipped: n.dot(outward) < 0.0, max_gap_mm: 0.0, area_difference_mm2: 0.0 };
    let placed = placement.corners(mother);
    placement.max_gap_mm = (0..3).map(|k| placed[k].distance(q[k])).fold(0.0, f64::max);
    placement.area_difference_mm2 = 0.5 * outward.length() - mother.area_mm2;
    placement
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::panels::binning::panel_key;
    use crate::panels::mother::{area_from_edges, outline};

    fn mother_of(t: [DVec3; 3]) -> MotherPanel {
        let k = panel_key(t);
        MotherPanel { panel: 0, edges_mm: k, area_mm2: area_from_edges(&k), outline: outline(&k) }
    }

    #[test]
    fn congruent_slots_fit_exactly_including_mirror_images() {
        let t = [DVec3::new(10.0, 20.0, 5.0), DVec3::new(1_210.0, 80.0, 300.0), DVec3::new(400.0, 950.0, -100.0)];
        let m = mother_of(t);
        let p = place(&m, t);
        assert!(p.max_gap_mm < 1e-9, "{}", p.max_gap_mm);
        assert!((p.rotation.determinant() - 1.0).abs() < 1e-12);
        let mirrored = t.map(|v| DVec3::new(-v.x, v.y, v.z));
        // a mirror image in a consistently oriented mesh has its winding reversed
        let pm = place(&m, [mirrored[0], mirrored[2], mirrored[1]]);
        assert!(pm.max_gap_mm < 1e-9);
        assert!((pm.rotation.determinant() - 1.0).abs() < 1e-12);
        assert_ne!(p.flipped, pm.flipped, "a mirror image goes in turned over");
        // the placed outline's +z side faces out exactly when not flipped
        let outward = (t[1] - t[0]).cross(t[2] - t[0]);
        assert_eq!(p.rotation.z_axis.dot(outward) > 0.0, !p.flipped);
    }

    #[test]
    fn gap_of_a_slightly_larger_slot() {
        let m = mother_of([DVec3::ZERO, DVec3::new(1_000.0, 0.0, 0.0), DVec3::new(0.0, 1_000.0, 0.0)]);
        let slot = [DVec3::ZERO, DVec3::new(1_003.0, 0.0, 0.0), DVec3::new(0.0, 1_003.0, 0.0)];
        let p = place(&m, slot);
        // scaled about the centroid by 1.003: corner gaps are 0.3% of the centroid distances
        assert!(p.max_gap_mm > 1.0 && p.max_gap_mm < 3.0, "{}", p.max_gap_mm);
        assert!(p.area_difference_mm2 > 0.0);
    }
}

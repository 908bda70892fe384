//! [`PanelLayout`]: the panelised mesh with the type of every panel, the mother panel of every
//! type and the placement of a mother in every slot — what the exporters and the report read.

use serde::Serialize;
use thiserror::Error;

use super::binning::{bin, bin_grouped, panel_key, within, BinError, Binning, PanelKey};
use super::hand::{hand, Hand, Handedness};
use super::mapping::{place, sorted_corner_order, Placement};
use super::mother::{mother_panels, MotherPanel};
use crate::geometry::Mesh;

/// One panel type.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PanelType {
    /// Label, `T001`, `T002`, … in order of foundation.
    pub label: String,
    pub count: usize,
    /// Members per hand (`R`, `L`, `S`: see [`super::hand`]).
    pub hands: [usize; 3],
    /// The panel cut for every slot of the type: each member's sorted edges are within the
    /// tolerance of its edges.
    pub mother: MotherPanel,
}

/// The panelised mesh.
#[derive(Debug, Clone)]
pub struct PanelLayout {
    pub mesh: Mesh,
    pub tolerance_mm: f64,
    /// Type index of every panel (face).
    pub panel_type: Vec<u32>,
    pub types: Vec<PanelType>,
    /// Placement of the mother panel in every slot.
    pub placements: Vec<Placement>,
    /// Whether mirror images share a type.
    pub handedness: Handedness,
    /// The hand of every panel.
    pub hands: Vec<Hand>,
}

/// Bins `triangles` at `tolerance_mm`, mirror images apart when `handedness` is distinct; with
/// every panel's hand.
///
/// # Errors
/// [`BinError`] for a bad tolerance or a non-finite panel.
pub fn bin_triangles(
    triangles: &[[glam::DVec3; 3]],
    tolerance_mm: f64,
    handedness: Handedness,
) -> Result<(Binning, Vec<Hand>), BinError> {
    let keys: Vec<PanelKey> = triangles.iter().map(|t| panel_key(*t)).collect();
    let hands: Vec<Hand> = triangles.iter().map(|t| hand(*t, tolerance_mm)).collect();
    let binning = match handedness {
        Handedness::Same => bin(&keys, tolerance_mm)?,
        Handedness::Distinct => {
            let groups: Vec<u8> = hands.iter().map(|h| h.index() as u8).collect();
            bin_grouped(&keys, &groups, tolerance_mm)?
        }
    };
    Ok((binning, hands))
}

/// A defect found by [`PanelLayout::validate`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LayoutDefect {
    #[error("{panels} panels but {types} type assignments")]
    AssignmentCount { panels: usize, types: usize },
    #[error("panel {panel} has type {ty}, but only {count} types exist")]
    MissingType { panel: usize, ty: u32, count: usize },
    #[error("type {ty} says {claimed} panels, {actual} have it")]
    CountMismatch { ty: usize, claimed: usize, actual: usize },
    #[error("panel {panel} is further than the tolerance from its type's mother")]
    OutsideTolerance { panel: usize },
    #[error("mother of type {ty} (panel {panel}) is not a member of the type")]
    MotherNotMember { ty: usize, panel: u32 },
    #[error("{placements} placements for {panels} panels")]
    PlacementCount { panels: usize, placements: usize },
}

impl PanelLayout {
    /// Bins the faces of `mesh` at `tolerance_mm`, picks mother panels and places them.
    ///
    /// # Errors
    /// [`BinError`] for a bad tolerance or a non-finite panel.
    ///
    /// # Complexity
    /// O(n) expected.
    pub fn build(mesh: Mesh, tolerance_mm: f64, handedness: Handedness) -> Result<Self, BinError> {
        let triangles: Vec<_> = (0..mesh.faces.len()).map(|f| mesh.triangle(f)).collect();
        let (binning, hands) = bin_triangles(&triangles, tolerance_mm, handedness)?;
        let mothers = mother_panels(&binning, &triangles);
        let placements =
            triangles.iter().zip(&binning.type_of).map(|(t, ty)| place(&mothers[*ty as usize], *t)).collect();
        let Binning { type_of, counts, .. } = binning;
        let n = counts.len();
        let mut per_hand = vec![[0usize; 3]; n];
        for (t, h) in type_of.iter().zip(&hands) {
            per_hand[*t as usize][h.index()] += 1;
        }
        let types = counts
            .into_iter()
            .zip(mothers)
            .zip(per_hand)
            .enumerate()
            .map(|(i, ((count, mother), hands))| PanelType { label: type_label(i, n), count, hands, mother })
            .collect();
        Ok(Self { mesh, tolerance_mm, panel_type: type_of, types, placements, handedness, hands })
    }

    /// Every defect of the layout (an empty list for a consistent one).
    pub fn validate(&self) -> Vec<LayoutDefect> {
        let mut d = Vec::new();
        let panels = self.mesh.faces.len();
        if self.panel_type.len() != panels {
            d.push(LayoutDefect::AssignmentCount { panels, types: self.panel_type.len() });
            return d;
        }
        if self.placements.len() != panels {
            d.push(LayoutDefect::PlacementCount { panels, placements: self.placements.len() });
        }
        let mut counts = vec![0usize; self.types.len()];
        for (p, &t) in self.panel_type.iter().enumerate() {
            match self.types.get(t as usize) {
                None => d.push(LayoutDefect::MissingType { panel: p, ty: t, count: self.types.len() }),
                Some(ty) => {
                    counts[t as usize] += 1;
                    let key = panel_key(self.mesh.triangle(p));
                    if !within(&key, &ty.mother.edges_mm, self.tolerance_mm * (1.0 + 1e-12) + 1e-9) {
                        d.push(LayoutDefect::OutsideTolerance { panel: p });
                    }
                }
            }
        }
        for (i, ty) in self.types.iter().enumerate() {
            if counts[i] != ty.count {
                d.push(LayoutDefect::CountMismatch { ty: i, claimed: ty.count, actual: counts[i] });
            }
            if self.panel_type.get(ty.mother.panel as usize) != Some(&(i as u32)) {
                d.push(LayoutDefect::MotherNotMember { ty: i, panel: ty.mother.panel });
            }
        }
        d
    }

    /// Whether each type's cut drawing is the mirror image of its mother's outline (see
    /// [`MotherPanel::outline`], which is a right-handed panel seen from outside): so when most of
    /// the type's slots take the mother turned over, as left-handed slots do. The drawing then
    /// shows the panel as most of its slots see it from outside.
    pub fn drawn_mirrored(&self) -> Vec<bool> {
        let mut flipped = vec![0usize; self.types.len()];
        for (pl, &t) in self.placements.iter().zip(&self.panel_type) {
            flipped[t as usize] += usize::from(pl.flipped);
        }
        flipped.iter().zip(&self.types).map(|(&f, t)| 2 * f > t.count).collect()
    }

    /// Whether panel `p` takes its type's cut panel turned over against the drawing (the face
    /// drawn towards the viewer facing the inside of the surface); `mirrored` from
    /// [`Self::drawn_mirrored`].
    pub fn turned_over(&self, p: usize, mirrored: &[bool]) -> bool {
        self.placements[p].flipped != mirrored[self.panel_type[p] as usize]
    }

    /// The nodes of panel `p` that take the corners A, B, C of its type's cut panel (A opposite
    /// the shortest edge, B the middle, C the longest).
    pub fn slot_nodes(&self, p: usize) -> [u32; 3] {
        let face = self.mesh.faces[p];
        sorted_corner_order(self.mesh.triangle(p)).map(|k| face[k])
    }

    /// Number of panels.
    pub fn panel_count(&self) -> usize {
        self.mesh.faces.len()
    }

    /// Largest difference between a panel's sorted edges and its mother's, mm (at most the
    /// tolerance, by the binning rule).
    pub fn worst_gap_mm(&self) -> f64 {
        (0..self.mesh.faces.len())
            .map(|p| {
                let key = panel_key(self.mesh.triangle(p));
                let r = self.types[self.panel_type[p] as usize].mother.edges_mm;
                (0..3).map(|k| (key[k] - r[k]).abs()).fold(0.0, f64::max)
            })
            .fold(0.0, f64::max)
    }
}

/// `T001`, `T002`, … for type index 0, 1, … of `count` types: three digits at least, and as many
/// as the count has, so that the labels sort as numbers do (`T0999` before `T1000`).
pub fn type_label(index: usize, count: usize) -> String {
    let width = count.to_string().len().max(3);
    format!("T{:0width$}", index + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn type_labels_sort_as_their_numbers() {
        assert_eq!(type_label(0, 5), "T001");
        assert_eq!(type_label(998, 999), "T999");
        assert_eq!(type_label(0, 1041), "T0001");
        let mut labels: Vec<String> = (0..1041).map(|i| type_label(i, 1041)).collect();
        labels.sort();
        assert_eq!(labels[999], "T1000");
        assert_eq!(labels[99], "T0100");
    }
    use crate::geometry::shapes;
    use crate::tessellation::{grid, GridOptions};

    #[test]
    fn layout_of_the_saddle_is_consistent() {
        let m = grid(&shapes::saddle(), &GridOptions::default()).unwrap();
        let l = PanelLayout::build(m, 1.0, Handedness::Same).unwrap();
        assert!(l.validate().is_empty(), "{:?}", l.validate());
        assert!(l.types.len() <= l.panel_count());
        // the paper's grid on the saddle has over a thousand types: four-digit ids
        assert!(l.types.len() >= 1000, "{}", l.types.len());
        assert_eq!(l.types[0].label, "T0001");
        for (p, pl) in l.placements.iter().enumerate() {
            // a member within 1 mm per edge of the mother sits within a few mm of it
            assert!(pl.max_gap_mm < 5.0, "panel {p}: {}", pl.max_gap_mm);
            assert!(pl.area_difference_mm2 >= -1e-6);
        }
        let mut broken = l.clone();
        broken.panel_type[0] = 99_999;
        assert!(broken.validate().iter().any(|d| matches!(d, LayoutDefect::MissingType { panel: 0, .. })));
    }
}

//! Handedness: which of a panel's two mirror images it is.
//!
//! Two panels with the same sorted edges are congruent, but one may be the other's mirror image.
//! Clear float glass can be turned over, so one cutting size serves both; coated, fritted,
//! laminated and insulating glass cannot, and the fabricator must know each panel's hand. A
//! panel's hand is read in the mesh's winding, which faces the outside of the surface: `R` when
//! its shortest, middle and longest edges follow each other counter-clockwise seen from outside,
//! `L` when clockwise, and `S` (symmetric) when two of its edges are within the tolerance of each
//! other, so that it is its own mirror image and serves either hand.

use std::str::FromStr;

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Which mirror image a panel is (see the module).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub enum Hand {
    #[serde(rename = "R")]
    Right,
    #[serde(rename = "L")]
    Left,
    #[serde(rename = "S")]
    Symmetric,
}

impl Hand {
    /// `R`, `L` or `S`.
    pub fn letter(self) -> &'static str {
        match self {
            Hand::Right => "R",
            Hand::Left => "L",
            Hand::Symmetric => "S",
        }
    }

    /// The index of the hand in per-hand counts (`R`, `L`, `S`).
    pub fn index(self) -> usize {
        self as usize
    }
}

/// The hand of triangle `t` (corners in the mesh's winding) at `tolerance_mm`.
pub fn hand(t: [DVec3; 3], tolerance_mm: f64) -> Hand {
    // edge k joins corner k and corner k + 1, in the winding
    let edges = [t[0].distance(t[1]), t[1].distance(t[2]), t[2].distance(t[0])];
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| edges[a].total_cmp(&edges[b]).then(a.cmp(&b)));
    let [short, middle, long] = order.map(|k| edges[k]);
    if middle - short <= tolerance_mm || long - middle <= tolerance_mm {
        return Hand::Symmetric;
    }
    if order[1] == (order[0] + 1) % 3 {
        Hand::Right
    } else {
        Hand::Left
    }
}

/// Whether mirror images are one panel type or two (`--handedness`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Handedness {
    /// One type for both hands: a type is one shape, cut to the same sizes for either hand (the
    /// outline mirrored for coated glass); panels.csv and types.csv give every panel's hand and
    /// every type's count per hand.
    #[default]
    Same,
    /// A type holds one hand only (or symmetric panels only): for glass that cannot be turned
    /// over and is ordered as distinct items per hand.
    Distinct,
}

impl Handedness {
    /// `same` or `distinct`, as the option is written.
    pub fn name(self) -> &'static str {
        match self {
            Self::Same => "same",
            Self::Distinct => "distinct",
        }
    }
}

impl FromStr for Handedness {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "same" => Ok(Self::Same),
            "distinct" => Ok(Self::Distinct),
            _ => Err(format!("unknown handedness '{s}' (expected same or distinct)")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mirror_image_has_the_other_hand_and_an_isosceles_panel_either() {
        let t = [DVec3::ZERO, DVec3::new(3_000.0, 0.0, 0.0), DVec3::new(500.0, 2_000.0, 0.0)];
        let mirrored = t.map(|p| DVec3::new(-p.x, p.y, p.z));
        // the mirror image keeps facing +z only with its winding reversed
        let mirrored = [mirrored[0], mirrored[2], mirrored[1]];
        let (a, b) = (hand(t, 1.0), hand(mirrored, 1.0));
        assert_ne!(a, Hand::Symmetric);
        assert_ne!(a, b);
        assert_ne!(b, Hand::Symmetric);
        // the same panel turned in its plane keeps its hand
        let turned = [t[1], t[2], t[0]];
        assert_eq!(hand(turned, 1.0), a);
        // facing +z, edges in the winding 3,000 (long), 2,600 (middle), 1,166 mm (short): short →
        // middle → long runs clockwise, so L; its mirror image is R
        let left = [DVec3::ZERO, DVec3::new(3_000.0, 0.0, 0.0), DVec3::new(600.0, 1_000.0, 0.0)];
        assert_eq!(hand(left, 1.0), Hand::Left);
        let right = [DVec3::ZERO, DVec3::new(-600.0, 1_000.0, 0.0), DVec3::new(-3_000.0, 0.0, 0.0)];
        assert_eq!(hand(right, 1.0), Hand::Right);
        let iso = [DVec3::ZERO, DVec3::new(2_000.0, 0.0, 0.0), DVec3::new(1_000.4, 1_500.0, 0.0)];
        assert_eq!(hand(iso, 1.0), Hand::Symmetric);
    }
}

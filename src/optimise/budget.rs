//! The deviation budget: how far nodes are from the design surface, and moving those beyond a
//! limit back onto it. Shared by the congruence method (which holds its nodes within the budget
//! throughout) and the bounded release (which projects once, at the end).

use glam::{DVec2, DVec3};
use rayon::prelude::*;

use crate::geometry::ReferenceSurface;

/// Distance of every node to the surface and its foot point (point, parameters).
pub fn deviations_and_feet(
    surface: &dyn ReferenceSurface,
    x: &[DVec3],
    uvs: &[DVec2],
) -> (Vec<f64>, Vec<(DVec3, DVec2)>) {
    let r: Vec<(f64, (DVec3, DVec2))> = x
        .par_iter()
        .zip(uvs)
        .map(|(p, uv)| {
            let c = surface.closest_point(*p, Some(*uv));
            (c.distance, (c.point, c.uv))
        })
        .collect();
    r.into_iter().unzip()
}

/// Moves every free node farther than `limit` from the surface back onto that distance (along
/// the line to its closest point); `uvs` become the closest points' parameters. Returns how many
/// nodes moved.
pub fn project_onto_budget(
    surface: &dyn ReferenceSurface,
    free: &[bool],
    x: &mut [DVec3],
    uvs: &mut [DVec2],
    limit: f64,
) -> usize {
    let mut moved = 0;
    let (_, feet) = deviations_and_feet(surface, x, uvs);
    for v in 0..x.len() {
        let (foot, uv) = feet[v];
        uvs[v] = uv;
        if !free[v] {
            continue;
        }
        let off = x[v] - foot;
        let dist = off.length();
        if dist > limit {
            x[v] = foot + off * (limit / dist);
            moved += 1;
        }
    }
    moved
}

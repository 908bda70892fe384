//! A NURBS surface trimmed to a region of its parameter plane (a face of a B-rep).

use glam::{DVec2, DVec3};

use super::nurbs::{ClosestPoint, NurbsSurface};
use super::region::UvRegion;
use super::surface::{ReferenceSurface, UvRect};

/// A NURBS patch and the region of its (u, v) domain that is kept.
#[derive(Debug, Clone)]
pub struct TrimmedSurface {
    pub surface: NurbsSurface,
    pub region: UvRegion,
}

impl ReferenceSurface for TrimmedSurface {
    fn domain(&self) -> UvRect {
        self.region.bounds()
    }

    fn point(&self, uv: DVec2) -> DVec3 {
        self.surface.point(uv)
    }

    fn jacobian(&self, uv: DVec2) -> (DVec3, DVec3, DVec3) {
        self.surface.first_derivatives(uv)
    }

    /// The closest point of the untrimmed patch, moved to the nearest trim boundary point when it
    /// falls outside the kept region.
    fn closest_point(&self, target: DVec3, hint: Option<DVec2>) -> ClosestPoint {
        let c = self.surface.closest_point(target, hint);
        if self.region.contains(c.uv) {
            return c;
        }
        let uv = self.region.nearest_boundary_point(c.uv).point;
        let point = self.surface.point(uv);
        ClosestPoint { uv, point, distance: point.distance(target) }
    }

    fn region(&self) -> Option<&UvRegion> {
        Some(&self.region)
    }
}

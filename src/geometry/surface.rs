//! The reference surface: the design surface every stage measures against.
//!
//! [`ReferenceSurface`] gives a point and its Jacobian at (u, v), the closest point to a 3D point,
//! and the boundary of its parameter domain. A NURBS patch implements it directly; a designer's
//! mesh implements it through a UV parametrisation. Tessellation, relaxation, release and the
//! deviation metric only ever talk to this trait.

use glam::{DVec2, DVec3};

use super::nurbs::{ClosestPoint, NurbsSurface};
use super::region::UvRegion;

/// Axis-aligned box in parameter space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UvRect {
    pub min: DVec2,
    pub max: DVec2,
}

impl UvRect {
    /// Width and height of the box.
    pub fn size(&self) -> DVec2 {
        self.max - self.min
    }

    /// Clamps a parameter pair into the box.
    pub fn clamp(&self, uv: DVec2) -> DVec2 {
        uv.clamp(self.min, self.max)
    }

    /// Maps unit coordinates in [0, 1]² onto the box.
    pub fn lerp(&self, t: DVec2) -> DVec2 {
        self.min + self.size() * t
    }
}

/// A design surface parametrised over a UV domain.
pub trait ReferenceSurface: Sync {
    /// The bounding box of the parameter domain.
    fn domain(&self) -> UvRect;

    /// Point at (u, v).
    fn point(&self, uv: DVec2) -> DVec3;

    /// Point and first partial derivatives (the columns of the Jacobian) at (u, v).
    fn jacobian(&self, uv: DVec2) -> (DVec3, DVec3, DVec3);

    /// As [`Self::jacobian`], with `cache` a per-caller hint kept between calls for the same
    /// moving point (a mesh keeps the triangle found last time in it; start from `u32::MAX`).
    /// The result is the same as without the hint.
    fn jacobian_cached(&self, uv: DVec2, cache: &mut u32) -> (DVec3, DVec3, DVec3) {
        let _ = cache;
        self.jacobian(uv)
    }

    /// Closest point of the surface to `target`, seeded by `hint` when the caller knows a nearby
    /// parameter pair.
    fn closest_point(&self, target: DVec3, hint: Option<DVec2>) -> ClosestPoint;

    /// Unit normal at (u, v) (`∂u × ∂v`, zero where degenerate).
    fn normal(&self, uv: DVec2) -> DVec3 {
        let (_, du, dv) = self.jacobian(uv);
        du.cross(dv).normalize_or_zero()
    }

    /// Projects a parameter pair onto the domain: into the region when there is one, else
    /// clamped into the rectangle.
    fn clamp_to_domain(&self, uv: DVec2) -> DVec2 {
        match self.region() {
            Some(r) => r.clamp(uv),
            None => self.domain().clamp(uv),
        }
    }

    /// As [`Self::clamp_to_domain`], with a location hint kept by [`Self::jacobian_cached`] (a
    /// mesh answers a point its hinted triangle holds without a search). The result is the same
    /// as without the hint.
    fn clamp_to_domain_cached(&self, uv: DVec2, cache: u32) -> DVec2 {
        let _ = cache;
        self.clamp_to_domain(uv)
    }

    /// The nearest point of the domain's boundary: of the region's loops when there is one, else
    /// of the rectangle's nearest side. Boundary nodes are kept on the boundary with it.
    fn snap_to_boundary(&self, uv: DVec2) -> DVec2 {
        if let Some(r) = self.region() {
            return r.nearest_boundary_point(uv).point;
        }
        let d = self.domain();
        let p = d.clamp(uv);
        let gaps = [p.x - d.min.x, d.max.x - p.x, p.y - d.min.y, d.max.y - p.y];
        let side = (0..4).min_by(|a, b| gaps[*a].total_cmp(&gaps[*b])).unwrap_or(0);
        match side {
            0 => DVec2::new(d.min.x, p.y),
            1 => DVec2::new(d.max.x, p.y),
            2 => DVec2::new(p.x, d.min.y),
            _ => DVec2::new(p.x, d.max.y),
        }
    }

    /// The domain as a polygonal region, when it is not the whole rectangle [`Self::domain`]
    /// (trimmed surfaces, flattened meshes).
    fn region(&self) -> Option<&UvRegion> {
        None
    }
}

impl ReferenceSurface for NurbsSurface {
    fn domain(&self) -> UvRect {
        let (min, max) = NurbsSurface::domain(self);
        UvRect { min, max }
    }

    fn point(&self, uv: DVec2) -> DVec3 {
        NurbsSurface::point(self, uv)
    }

    fn jacobian(&self, uv: DVec2) -> (DVec3, DVec3, DVec3) {
        self.first_derivatives(uv)
    }

    fn closest_point(&self, target: DVec3, hint: Option<DVec2>) -> ClosestPoint {
        NurbsSurface::closest_point(self, target, hint)
    }
}

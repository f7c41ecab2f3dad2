//! What a ray hit: the nearest intersection found by the accelerator, and the surface
//! record built for it alone.
//!
//! Intersection tests only solve for the distance (and, for triangles, the barycentrics);
//! the normal, the UV and the error bound of the hit point are built afterwards for the
//! winning hit only (pbrt-v4's `Intersect` / `InteractionFromIntersection` split).

use glam::{Vec2, Vec3};

/// Which primitive a ray hit, and where along the ray.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intersection {
    /// Distance along the ray.
    pub t: f32,
    /// The object hit, as an index into the scene's object list.
    pub object: u32,
    /// For a mesh, the index of the triangle inside it (0 otherwise).
    pub triangle: u32,
    /// Barycentric coordinates of the hit on a triangle, (s, t) of contracts.md: the weights
    /// of the second and third corner. Unused for other shapes.
    pub bary: Vec2,
}

/// The surface at the nearest hit, as shaders see it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceHit {
    /// The hit point.
    pub point: Vec3,
    /// A conservative bound on the absolute rounding error of `point`, per axis.
    pub point_error: Vec3,
    /// The unit geometric normal, as the shape defines it (not flipped towards the ray).
    pub normal: Vec3,
    /// Texture coordinates; only computed when the hit object's shader reads them.
    pub uv: Vec2,
}

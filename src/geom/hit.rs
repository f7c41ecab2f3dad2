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
    /// The unit normal lighting uses: on a smooth-shaded mesh the corners' normals
    /// interpolated with the barycentrics and turned to `normal`'s side; else `normal`.
    pub shading_normal: Vec3,
    /// Where shadow rays towards `normal`'s side leave from, relative to `point`: zero
    /// but on smooth-shaded meshes, where the point is lifted towards the curved surface
    /// the corner normals describe (see [`crate::geom::vertex_attrs`]); `point_error`
    /// then bounds the error of the lifted point too.
    pub shadow_lift: Vec3,
}

impl SurfaceHit {
    /// A flat surface record: the shading normal is the geometric one, nothing lifted.
    #[inline]
    #[must_use]
    pub fn new(point: Vec3, point_error: Vec3, normal: Vec3, uv: Vec2) -> Self {
        Self {
            point,
            point_error,
            normal,
            uv,
            shading_normal: normal,
            shadow_lift: Vec3::ZERO,
        }
    }

    /// The geometric normal turned to the side of direction `l`: the side shadow rays
    /// towards a light in direction `l` leave from. (For a flat surface lit along `l`, the
    /// lighting normal itself.)
    #[inline]
    #[must_use]
    pub fn side_towards(&self, l: Vec3) -> Vec3 {
        if self.normal.dot(l) < 0.0 {
            -self.normal
        } else {
            self.normal
        }
    }

    /// The point a shadow ray towards `light` leaves from, and its error bound: the hit
    /// point lifted by [`Self::shadow_lift`] when the light is on the shading normal's
    /// side (also where the geometric normal faces away from it: the shadow terminator),
    /// else the hit point itself.
    #[inline]
    #[must_use]
    pub fn shadow_origin(&self, light: Vec3) -> (Vec3, Vec3) {
        if self.shadow_lift == Vec3::ZERO || (light - self.point).dot(self.shading_normal) <= 0.0 {
            (self.point, self.point_error)
        } else {
            let p = self.point + self.shadow_lift;
            (p, self.point_error + p.abs() * super::robust::gamma(1))
        }
    }
}

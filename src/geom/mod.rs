//! Geometry: rays, boxes and the shapes a scene is made of.
//!
//! Each shape answers the questions of pbrt-v4's shape interface, without dynamic dispatch:
//! its bounds, the distance at which a ray meets it (`intersect`), and, for the winning hit
//! only, the surface record (point, error bound, normal, UV). The closed set of shapes is the
//! [`Shape`] enum.

pub(crate) mod bbox;
pub(crate) mod hit;
pub mod leaks;
pub(crate) mod mesh;
pub mod numerics;
pub(crate) mod plane;
pub(crate) mod ray;
pub mod robust;
pub(crate) mod sphere;
pub(crate) mod sphere4;
pub mod transform;
pub mod triangle;
pub mod vertex_attrs;
pub mod winding;

pub use bbox::Aabb;
pub use hit::{Flat, Intersection, Shading, Smooth, SurfaceHit};
pub use mesh::Mesh;
pub use plane::Plane;
pub use ray::{Ray, RayQuery, SseRay};
pub use sphere::Sphere;
pub use triangle::{Triangle, TriangleHit};
pub use vertex_attrs::VertexAttrs;
pub use winding::Winding;

use glam::{Vec2, Vec3};

/// A shape of the scene: the closed set of geometry the factory builds.
#[derive(Debug, Clone)]
pub enum Shape {
    /// An unbounded plane.
    Plane(Plane),
    /// A sphere.
    Sphere(Sphere),
    /// A single triangle.
    Triangle(Triangle),
    /// A triangle mesh imported from an OBJ file.
    Mesh(Mesh),
    /// A placement of a shared mesh (README, "Instances").
    Instance(Box<crate::accel::instance::Instance>),
}

impl Shape {
    /// The surface record of a hit on this shape (the UV only if `needs_uv`): the hit
    /// point with its error bound, the normal and the UV the shaders read, and with
    /// [`Smooth`] a mesh's shading normal and shadow lift from its corner normals.
    ///
    /// Always inlined into the tracer's one call per hit: out of line, the record went
    /// back through memory to the shaders.
    #[inline(always)]
    #[must_use]
    pub fn surface<S: Shading>(
        &self,
        isect: &Intersection,
        ray: &Ray,
        needs_uv: bool,
    ) -> SurfaceHit<S> {
        match self {
            Shape::Plane(p) => {
                let (point, point_error) = p.hit_point(ray, isect.t);
                let uv = if needs_uv { p.uv(point) } else { Vec2::ZERO };
                S::flat(SurfaceHit::new(point, point_error, p.normal(), uv))
            }
            Shape::Sphere(s) => {
                let (point, point_error) = s.hit_point(ray, isect.t);
                let normal = s.normal(point);
                let uv = if needs_uv { s.uv(normal) } else { Vec2::ZERO };
                S::flat(SurfaceHit::new(point, point_error, normal, uv))
            }
            Shape::Triangle(t) => S::flat(triangle_surface(t, isect)),
            Shape::Mesh(m) => {
                let k = isect.triangle as usize;
                let t = &m.triangles[k];
                S::mesh(
                    &m.attrs,
                    t,
                    k,
                    isect.bary,
                    triangle_surface(t, isect),
                    needs_uv,
                )
            }
            Shape::Instance(i) => i.surface(isect, needs_uv),
        }
    }

    /// The bounding box (infinite for a plane).
    #[must_use]
    pub fn bounds(&self) -> Aabb {
        match self {
            Shape::Plane(p) => p.bounds(),
            Shape::Sphere(s) => s.bounds(),
            Shape::Triangle(t) => t.bounds(),
            Shape::Mesh(m) => m.bounds(),
            Shape::Instance(i) => i.bounds(),
        }
    }

    /// Whether the shape has finite bounds (everything but planes).
    #[must_use]
    pub fn is_bounded(&self) -> bool {
        !matches!(self, Shape::Plane(_))
    }

    /// A short name for messages ("sphere", "mesh").
    #[must_use]
    pub fn kind_name(&self) -> &'static str {
        match self {
            Shape::Plane(_) => "plane",
            Shape::Sphere(_) => "sphere",
            Shape::Triangle(_) => "triangle",
            Shape::Mesh(_) | Shape::Instance(_) => "mesh",
        }
    }
}

/// The bits of `x` in canonical form: `-0.0` as `0.0` and every NaN as one NaN, so that
/// values built from the same numbers hash equally (quirk fixed: the original hashed raw
/// bits, so `0.0` and `-0.0` hashed differently).
#[inline]
#[must_use]
pub fn canonical_bits(x: f32) -> u32 {
    if x == 0.0 {
        0
    } else if x.is_nan() {
        f32::NAN.to_bits()
    } else {
        x.to_bits()
    }
}

/// [`canonical_bits`] of each component.
#[inline]
#[must_use]
pub fn canonical_vec(v: Vec3) -> [u32; 3] {
    [
        canonical_bits(v.x),
        canonical_bits(v.y),
        canonical_bits(v.z),
    ]
}

/// The spec's vector equality: every component differs by at most EPS (absolute).
#[inline]
#[must_use]
pub fn vec_approx_eq(a: Vec3, b: Vec3) -> bool {
    a.abs_diff_eq(b, robust::EPS)
}

#[inline]
pub(crate) fn triangle_surface(t: &Triangle, isect: &Intersection) -> SurfaceHit {
    let (point, point_error) = t.hit_point(isect.bary);
    SurfaceHit::new(point, point_error, t.normal(), isect.bary)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn canonical_bits_merge_signed_zeros() {
        assert_eq!(canonical_bits(0.0), canonical_bits(-0.0));
        assert_eq!(canonical_bits(f32::NAN), canonical_bits(-f32::NAN));
        assert_ne!(canonical_bits(1.0), canonical_bits(-1.0));
    }

    #[test]
    fn approx_eq_is_absolute_eps() {
        assert!(vec_approx_eq(Vec3::ZERO, Vec3::splat(1e-5)));
        assert!(!vec_approx_eq(Vec3::ZERO, Vec3::splat(2e-5)));
    }
}

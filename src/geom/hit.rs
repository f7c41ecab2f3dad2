//! What a ray hit: the nearest intersection found by the accelerator, and the surface
//! record built for it alone.
//!
//! Intersection tests only solve for the distance (and, for triangles, the barycentrics);
//! the normal, the UV and the error bound of the hit point are built afterwards for the
//! winning hit only (pbrt-v4's `Intersect` / `InteractionFromIntersection` split).

use super::triangle::Triangle;
use super::vertex_attrs::VertexAttrs;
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
///
/// `S` is what smooth shading adds to the record: nothing for [`Flat`] (a zero-sized
/// type: the tracer of a scene without smooth-shaded meshes carries, computes and checks
/// nothing for them), the shading normal and the shadow lift for [`Smooth`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceHit<S: Shading = Flat> {
    /// The hit point.
    pub point: Vec3,
    /// A conservative bound on the absolute rounding error of `point`, per axis.
    pub point_error: Vec3,
    /// The unit geometric normal, as the shape defines it (not flipped towards the ray).
    pub normal: Vec3,
    /// Texture coordinates; only computed when the hit object's shader reads them.
    pub uv: Vec2,
    /// What smooth shading adds.
    pub shading: S,
}

/// What smooth shading adds to a surface record, as the tracer's effects choose it:
/// [`Flat`] or [`Smooth`].
pub trait Shading: Copy + std::fmt::Debug + PartialEq + Send + Sync + 'static {
    /// Whether records hold a shading normal and a shadow lift.
    const SMOOTH: bool;

    /// The record of a flat surface: nothing added, or the geometric normal as the
    /// shading normal and no lift.
    fn flat(hit: SurfaceHit<Flat>) -> SurfaceHit<Self>;

    /// The record of mesh triangle `k` (`t`, hit at `bary`, flat record `hit`) with the
    /// mesh's corner attributes: the UV from its corner UVs when `needs_uv`, and with
    /// [`Smooth`] the shading normal and lift from its corner normals.
    fn mesh(
        attrs: &VertexAttrs,
        t: &Triangle,
        k: usize,
        bary: Vec2,
        hit: SurfaceHit<Flat>,
        needs_uv: bool,
    ) -> SurfaceHit<Self>;

    /// The unit normal lighting uses, given the record's geometric normal.
    fn normal(&self, geometric: Vec3) -> Vec3;

    /// The addition mapped out of an instance's object space: normals by `normal`,
    /// lifts by `vector`.
    #[must_use]
    fn map(self, normal: impl Fn(Vec3) -> Vec3, vector: impl Fn(Vec3) -> Vec3) -> Self;

    /// The geometric normal turned to the side shadow rays towards a light in direction
    /// `l` leave from, where `n` is the lighting normal and `n . l > 0`.
    fn shadow_side(hit: &SurfaceHit<Self>, n: Vec3, l: Vec3) -> Vec3;

    /// The point a shadow ray towards `light` leaves from, and its error bound.
    fn shadow_origin(hit: &SurfaceHit<Self>, light: Vec3) -> (Vec3, Vec3);
}

/// Flat shading: the geometric normal lights the surface, shadow rays leave from the hit
/// point. Nothing is stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Flat;

/// Smooth shading (meshes with corner normals; see [`crate::geom::vertex_attrs`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Smooth {
    /// The unit normal lighting uses: on a smooth-shaded mesh the corners' normals
    /// interpolated with the barycentrics and turned to the geometric normal's side; else
    /// the geometric normal.
    pub normal: Vec3,
    /// Where shadow rays towards the geometric normal's side leave from, relative to the
    /// hit point: zero but on smooth-shaded meshes, where the point is lifted towards the
    /// curved surface the corner normals describe; `point_error` then bounds the error of
    /// the lifted point too.
    pub lift: Vec3,
}

impl SurfaceHit {
    /// A flat surface record.
    #[inline]
    #[must_use]
    pub fn new(point: Vec3, point_error: Vec3, normal: Vec3, uv: Vec2) -> Self {
        Self {
            point,
            point_error,
            normal,
            uv,
            shading: Flat,
        }
    }
}

impl<S: Shading> SurfaceHit<S> {
    /// The unit normal lighting uses.
    #[inline]
    #[must_use]
    pub fn shading_normal(&self) -> Vec3 {
        self.shading.normal(self.normal)
    }

    /// The geometric normal turned to the side of direction `l`.
    #[inline]
    #[must_use]
    pub fn side_towards(&self, l: Vec3) -> Vec3 {
        if self.normal.dot(l) < 0.0 {
            -self.normal
        } else {
            self.normal
        }
    }

    /// The side of the surface shadow rays towards a light in direction `l` leave from,
    /// for lighting normal `n` with `n . l > 0`: the geometric normal turned to `l`'s side
    /// (on a flat surface that is `n` itself, which is returned as it is).
    #[inline]
    #[must_use]
    pub fn shadow_side(&self, n: Vec3, l: Vec3) -> Vec3 {
        S::shadow_side(self, n, l)
    }

    /// The point a shadow ray towards `light` leaves from, and its error bound: on a
    /// smooth-shaded mesh the hit point lifted by [`Smooth::lift`] when the light is on
    /// the shading normal's side (also where the geometric normal faces away from it: the
    /// shadow terminator); else the hit point itself.
    #[inline]
    #[must_use]
    pub fn shadow_origin(&self, light: Vec3) -> (Vec3, Vec3) {
        S::shadow_origin(self, light)
    }
}

impl Shading for Flat {
    const SMOOTH: bool = false;

    #[inline]
    fn flat(hit: SurfaceHit<Flat>) -> SurfaceHit<Flat> {
        hit
    }

    #[inline]
    fn mesh(
        attrs: &VertexAttrs,
        _: &Triangle,
        k: usize,
        bary: Vec2,
        mut hit: SurfaceHit<Flat>,
        needs_uv: bool,
    ) -> SurfaceHit<Flat> {
        if needs_uv && let Some(uv) = attrs.uv(k, bary) {
            hit.uv = uv;
        }
        hit
    }

    #[inline]
    fn normal(&self, geometric: Vec3) -> Vec3 {
        geometric
    }

    #[inline]
    fn map(self, _: impl Fn(Vec3) -> Vec3, _: impl Fn(Vec3) -> Vec3) -> Self {
        self
    }

    #[inline]
    fn shadow_side(_: &SurfaceHit<Flat>, n: Vec3, _: Vec3) -> Vec3 {
        // `n` is the geometric normal or its opposite, and on `l`'s side: exactly what
        // turning the geometric normal to `l` gives.
        n
    }

    #[inline]
    fn shadow_origin(hit: &SurfaceHit<Flat>, _: Vec3) -> (Vec3, Vec3) {
        (hit.point, hit.point_error)
    }
}

impl Shading for Smooth {
    const SMOOTH: bool = true;

    #[inline]
    fn flat(hit: SurfaceHit<Flat>) -> SurfaceHit<Smooth> {
        SurfaceHit {
            point: hit.point,
            point_error: hit.point_error,
            normal: hit.normal,
            uv: hit.uv,
            shading: Smooth {
                normal: hit.normal,
                lift: Vec3::ZERO,
            },
        }
    }

    #[inline]
    fn mesh(
        attrs: &VertexAttrs,
        t: &Triangle,
        k: usize,
        bary: Vec2,
        hit: SurfaceHit<Flat>,
        _: bool,
    ) -> SurfaceHit<Smooth> {
        if attrs.is_empty() {
            Self::flat(hit)
        } else {
            attrs.surface(t, k, bary, hit)
        }
    }

    #[inline]
    fn normal(&self, _: Vec3) -> Vec3 {
        self.normal
    }

    #[inline]
    fn map(self, normal: impl Fn(Vec3) -> Vec3, vector: impl Fn(Vec3) -> Vec3) -> Self {
        Smooth {
            normal: normal(self.normal),
            lift: vector(self.lift),
        }
    }

    #[inline]
    fn shadow_side(hit: &SurfaceHit<Smooth>, _: Vec3, l: Vec3) -> Vec3 {
        hit.side_towards(l)
    }

    #[inline]
    fn shadow_origin(hit: &SurfaceHit<Smooth>, light: Vec3) -> (Vec3, Vec3) {
        let s = &hit.shading;
        if s.lift == Vec3::ZERO || (light - hit.point).dot(s.normal) <= 0.0 {
            (hit.point, hit.point_error)
        } else {
            let p = hit.point + s.lift;
            (p, hit.point_error + p.abs() * super::robust::gamma(1))
        }
    }
}

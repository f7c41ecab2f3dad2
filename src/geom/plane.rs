//! Infinite planes in Hesse normal form (contracts.md, "Plane").

use super::bbox::Aabb;
use super::ray::Ray;
use super::robust::{gamma, is_zero, nearly_parallel};
use super::{canonical_bits, vec_approx_eq};
use crate::diagnostic::{Diagnostic, finite_vec, vec3};
use glam::{Vec2, Vec3};
use std::hash::{Hash, Hasher};

/// A plane `x . normal = distance`, with the support point its UVs are measured from.
#[derive(Debug, Clone, Copy)]
pub struct Plane {
    normal: Vec3,
    distance: f32,
    support: Vec3,
    /// The UV axes `uu`, `vv` of [`Plane::uv`], which depend on the normal alone: made
    /// once with the plane, not at every hit.
    uv_axes: [Vec3; 2],
}

impl Plane {
    /// The plane through `point` with the unit normal `normal`.
    ///
    /// The caller (the factory) guarantees that `normal` has unit length and both are
    /// finite.
    #[must_use]
    pub fn new(normal: Vec3, point: Vec3) -> Self {
        debug_assert!(normal.is_normalized());
        Self {
            normal,
            distance: normal.dot(point),
            support: point,
            uv_axes: uv_axes(normal),
        }
    }

    /// The plane through `a`, `b` and `c`: `normal = normalize((b - a) x (c - a))`, support
    /// point `a`. The caller guarantees the points are not collinear.
    ///
    /// The normal is computed in f64, so that points far apart (1e20) or close together
    /// (1e-20) do not overflow or underflow the cross product.
    #[must_use]
    pub fn from_points(a: Vec3, b: Vec3, c: Vec3) -> Self {
        let (a64, b64, c64) = (a.as_dvec3(), b.as_dvec3(), c.as_dvec3());
        let n = (b64 - a64).cross(c64 - a64).normalize();
        Self::new(n.as_vec3(), a)
    }

    /// The unit normal.
    #[must_use]
    pub fn normal(&self) -> Vec3 {
        self.normal
    }

    /// The signed distance of the plane from the origin along the normal.
    #[must_use]
    pub fn distance(&self) -> f32 {
        self.distance
    }

    /// The point UVs are measured from.
    #[must_use]
    pub fn support(&self) -> Vec3 {
        self.support
    }

    /// A plane has no finite bounds.
    #[must_use]
    pub fn bounds(&self) -> Aabb {
        Aabb::INFINITE
    }

    /// The distance `t = (d - p.n) / (dir.n)` at which `ray` meets the plane, if it lies in
    /// `[t_min, t_max]`. A ray parallel to the plane (`dir.n` zero within EPS) misses.
    #[inline]
    #[must_use]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<f32> {
        let denom = ray.dir.dot(self.normal);
        if is_zero(denom) {
            return None;
        }
        let t = (self.distance - ray.origin.dot(self.normal)) / denom;
        (t >= t_min && t <= t_max).then_some(t)
    }

    /// The hit point for distance `t`, projected back onto the plane, and a bound on its
    /// rounding error.
    #[inline]
    #[must_use]
    pub fn hit_point(&self, ray: &Ray, t: f32) -> (Vec3, Vec3) {
        let p = ray.at(t);
        // Project back onto the plane: p -= (p.n - d) n. What remains is the rounding of the
        // dot product and of the subtraction: a few ulps of |p| and |d|.
        let p = p - self.normal * (p.dot(self.normal) - self.distance);
        let error = (p.abs() + Vec3::splat(self.distance.abs())) * gamma(7);
        (p, error)
    }

    /// The UV of a point on the plane (contracts.md): `q = p - support`, `uu = n x X` (or
    /// `n x Y` when `|uu|^2 < 0.01`, not re-normalised), `vv = n x uu`, uv = (q.uu, q.vv).
    #[inline]
    #[must_use]
    pub fn uv(&self, p: Vec3) -> Vec2 {
        let [uu, vv] = self.uv_axes;
        let q = p - self.support;
        Vec2::new(q.dot(uu), q.dot(vv))
    }

    /// Whether two planes agree within EPS in normal, distance and support point
    /// (contracts.md, "Numbers").
    #[must_use]
    pub fn approx_eq(&self, other: &Plane) -> bool {
        vec_approx_eq(self.normal, other.normal)
            && is_zero(self.distance - other.distance)
            && vec_approx_eq(self.support, other.support)
    }
}

/// The UV axes of a plane with unit normal `n` (contracts.md): `uu = n x X`, or `n x Y`
/// when `|uu|^2 < 0.01` (not re-normalised), and `vv = n x uu`.
fn uv_axes(n: Vec3) -> [Vec3; 2] {
    let mut uu = n.cross(Vec3::X);
    if uu.length_squared() < 0.01 {
        uu = n.cross(Vec3::Y);
    }
    [uu, n.cross(uu)]
}

/// Exact equality of the canonical form: `-0.0 == 0.0`, so planes built from the same
/// numbers are equal and hash equally. Use [`Plane::approx_eq`] for the spec's EPS
/// comparison (a tolerance cannot define `Eq`: it is not transitive, and no hash agrees
/// with it).
impl PartialEq for Plane {
    fn eq(&self, other: &Self) -> bool {
        super::canonical_vec(self.normal) == super::canonical_vec(other.normal)
            && canonical_bits(self.distance) == canonical_bits(other.distance)
            && super::canonical_vec(self.support) == super::canonical_vec(other.support)
    }
}

impl Eq for Plane {}

impl Hash for Plane {
    fn hash<H: Hasher>(&self, state: &mut H) {
        super::canonical_vec(self.normal).hash(state);
        canonical_bits(self.distance).hash(state);
        super::canonical_vec(self.support).hash(state);
    }
}

impl Plane {
    /// The plane through `point` with normal `normal` (any length but zero; it is normalised).
    ///
    /// # Errors
    /// Invalid argument, in this order: `normal` not finite; `point` not finite; `normal` of
    /// length zero.
    pub fn try_new(normal: Vec3, point: Vec3) -> Result<Self, Diagnostic> {
        finite_vec("normal", "plane normal", normal)?;
        finite_vec("point", "plane point", point)?;
        // Normalised in f64: a direction of any length but zero is a direction (no scale is
        // assumed; (1e-7, 0, 0) is the x axis).
        let len = normal.as_dvec3().length();
        if len == 0.0 {
            return Err(Diagnostic::invalid(
                "normal",
                format!("plane normal must not be zero, found {}", vec3(normal)),
            )
            .with_label("expected a non-zero vector"));
        }
        Ok(Plane::new((normal.as_dvec3() / len).as_vec3(), point))
    }

    /// The plane through three points: normal `normalize((b - a) x (c - a))`, support point `a`.
    ///
    /// # Errors
    /// Invalid argument: a point not finite (`a`, `b`, `c` in that order), or the three points
    /// collinear (the angle at `a` is zero within EPS, or two points coincide).
    pub fn try_through(a: Vec3, b: Vec3, c: Vec3) -> Result<Self, Diagnostic> {
        finite_vec("a", "plane point a", a)?;
        finite_vec("b", "plane point b", b)?;
        finite_vec("c", "plane point c", c)?;
        if nearly_parallel(b - a, c - a) {
            return Err(Diagnostic::invalid(
                "c",
                format!(
                    "plane points must not lie on one line, found {}, {} and {}",
                    vec3(a),
                    vec3(b),
                    vec3(c)
                ),
            )
            .with_label("collinear with a and b")
            .with_help(
                "give three points that span a plane, or use `Plane(normal: ..., point: ...)`",
            ));
        }
        Ok(Plane::from_points(a, b, c))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_is_not_flipped_towards_the_ray() {
        let plane = Plane::new(Vec3::Z, Vec3::new(0.0, 0.0, 5.0));
        let ray = Ray::new(Vec3::ZERO, Vec3::Z);
        let t = plane.intersect(&ray, 1e-5, f32::INFINITY).unwrap();
        assert!((t - 5.0).abs() < 1e-6);
        assert_eq!(plane.normal(), Vec3::Z);
    }

    #[test]
    fn parallel_ray_misses() {
        let plane = Plane::new(Vec3::Y, Vec3::ZERO);
        let ray = Ray::new(Vec3::new(0.0, 1.0, 0.0), Vec3::X);
        assert_eq!(plane.intersect(&ray, 0.0, f32::INFINITY), None);
        // Almost parallel: dir.n within EPS is parallel by the spec.
        let dir = Vec3::new(1.0, 5e-6, 0.0).normalize();
        assert_eq!(
            plane.intersect(&Ray::new(Vec3::Y, dir), 0.0, f32::INFINITY),
            None
        );
    }

    #[test]
    fn plane_behind_the_ray_misses() {
        let plane = Plane::new(Vec3::Z, Vec3::new(0.0, 0.0, -5.0));
        assert_eq!(
            plane.intersect(&Ray::new(Vec3::ZERO, Vec3::Z), 1e-5, f32::INFINITY),
            None
        );
    }

    #[test]
    fn from_points_uses_b_minus_a_cross_c_minus_a() {
        let p = Plane::from_points(Vec3::ZERO, Vec3::X, Vec3::Z);
        // (1,0,0) x (0,0,1) = (0,-1,0)
        assert_eq!(p.normal(), Vec3::NEG_Y);
        assert_eq!(p.support(), Vec3::ZERO);
    }

    #[test]
    fn from_points_is_scale_free() {
        for s in [1e-20f32, 1e-10, 1.0, 1e10, 1e20] {
            let p = Plane::from_points(Vec3::ZERO, Vec3::X * s, Vec3::Z * s);
            assert_eq!(p.normal(), Vec3::NEG_Y, "scale {s}");
        }
    }

    #[test]
    fn uv_for_an_up_facing_plane_is_minus_z_minus_x() {
        let p = Plane::new(Vec3::Y, Vec3::ZERO);
        let uv = p.uv(Vec3::new(3.0, 0.0, 7.0));
        assert_eq!(uv, Vec2::new(-7.0, -3.0));
        let p = Plane::new(Vec3::Y, Vec3::new(1.0, 0.0, 1.0));
        assert_eq!(p.uv(Vec3::new(3.0, 0.0, 7.0)), Vec2::new(-6.0, -2.0));
    }

    #[test]
    fn uv_axes_made_with_the_plane_give_the_formula_at_every_point() {
        // contracts.md's UV computed at the hit, as the shader once did it.
        let at_hit = |n: Vec3, support: Vec3, p: Vec3| {
            let mut uu = n.cross(Vec3::X);
            if uu.length_squared() < 0.01 {
                uu = n.cross(Vec3::Y);
            }
            let vv = n.cross(uu);
            let q = p - support;
            Vec2::new(q.dot(uu), q.dot(vv))
        };
        let mut rng = crate::rng::Rng::seeded(7);
        for k in 0..500 {
            let mut r = || 2.0 * rng.f32() - 1.0;
            // Near the X axis too, where the other axis is taken.
            let n = if k % 3 == 0 {
                Vec3::new(1.0, r() * 0.06, r() * 0.06)
            } else {
                Vec3::new(r(), r(), r())
            };
            let Some(n) = n.try_normalize() else { continue };
            let support = Vec3::new(r(), r(), r()) * 10.0;
            let plane = Plane::new(n, support);
            let p = Vec3::new(r(), r(), r()) * 100.0;
            let (a, b) = (plane.uv(p), at_hit(n, support, p));
            assert_eq!(
                a.to_array().map(f32::to_bits),
                b.to_array().map(f32::to_bits)
            );
        }
    }

    #[test]
    fn uv_switches_axis_when_normal_is_along_x() {
        let p = Plane::new(Vec3::X, Vec3::ZERO);
        // uu = X x Y = Z, vv = X x Z = -Y
        assert_eq!(p.uv(Vec3::new(0.0, 2.0, 3.0)), Vec2::new(3.0, -2.0));
    }

    #[test]
    fn planes_from_the_same_numbers_are_equal_and_hash_equally() {
        use std::collections::hash_map::DefaultHasher;
        let hash = |p: &Plane| {
            let mut h = DefaultHasher::new();
            p.hash(&mut h);
            h.finish()
        };
        let a = Plane::new(Vec3::Y, Vec3::new(0.0, 0.0, 0.0));
        let b = Plane::new(Vec3::Y, Vec3::new(-0.0, 0.0, -0.0));
        assert_eq!(a, b);
        assert_eq!(hash(&a), hash(&b));
        for i in 0..42 {
            let x = i as f32 * 0.25;
            let p = Plane::from_points(
                Vec3::new(x, 1.0, 0.0),
                Vec3::new(x + 1.0, 1.0, 0.0),
                Vec3::new(x, 1.0, 1.0),
            );
            let q = Plane::from_points(
                Vec3::new(x, 1.0, 0.0),
                Vec3::new(x + 1.0, 1.0, 0.0),
                Vec3::new(x, 1.0, 1.0),
            );
            assert_eq!(p, q);
            assert_eq!(hash(&p), hash(&q));
        }
        assert!(a.approx_eq(&Plane::new(Vec3::Y, Vec3::new(1e-6, 0.0, 0.0))));
        assert_ne!(a, Plane::new(Vec3::NEG_Y, Vec3::ZERO));
    }
}

/// The checks of `try_new`, in the spec's order.
#[cfg(test)]
mod checks {
    use super::*;
    use crate::error::ErrorKind;
    use crate::geom::Triangle;

    #[test]
    fn plane_refuses_zero_and_non_finite_normals() {
        assert_eq!(
            Plane::try_new(Vec3::ZERO, Vec3::ZERO).unwrap_err().arg(),
            Some("normal")
        );
        assert_eq!(
            Plane::try_new(Vec3::new(1e-30, 0.0, 0.0), Vec3::ZERO)
                .unwrap()
                .normal(),
            Vec3::X
        );
        assert_eq!(
            Plane::try_new(Vec3::new(0.0, f32::NAN, 0.0), Vec3::ZERO)
                .unwrap_err()
                .arg(),
            Some("normal")
        );
        assert_eq!(
            Plane::try_new(Vec3::Y, Vec3::new(0.0, f32::NEG_INFINITY, 0.0))
                .unwrap_err()
                .arg(),
            Some("point")
        );
        let p = Plane::try_new(Vec3::new(0.0, 5.0, 0.0), Vec3::ZERO).unwrap();
        assert_eq!(p.normal(), Vec3::Y);
    }

    #[test]
    fn plane_from_collinear_points_is_refused() {
        let e = Plane::try_through(Vec3::ZERO, Vec3::X, Vec3::X * 3.0).unwrap_err();
        assert_eq!(e.kind(), Some(ErrorKind::InvalidArgument));
        assert!(Plane::try_through(Vec3::ZERO, Vec3::ZERO, Vec3::X).is_err());
        // Tiny or huge but well-shaped: accepted, the test is scale-free.
        assert!(Plane::try_through(Vec3::ZERO, Vec3::X * 1e-8, Vec3::Z * 1e-8).is_ok());
        assert!(Plane::try_through(Vec3::ZERO, Vec3::X * 1e20, Vec3::Y * 1e20).is_ok());
        assert!(Triangle::try_new(Vec3::ZERO, Vec3::X * 1e20, Vec3::Y * 1e20).is_ok());
        assert!(Triangle::try_new(Vec3::ZERO, Vec3::X * 1e-20, Vec3::Y * 1e-20).is_ok());
    }
}

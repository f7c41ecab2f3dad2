//! Spheres (contracts.md, "Sphere").

use super::bbox::Aabb;
use super::ray::Ray;
use super::robust::{gamma, is_zero, next_float_down, next_float_up};
use super::{canonical_bits, canonical_vec, vec_approx_eq};
use crate::diagnostic::{Diagnostic, finite, finite_vec, num};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;
use std::hash::{Hash, Hasher};

/// A sphere with a centre and a radius greater than EPS.
#[derive(Debug, Clone, Copy)]
pub struct Sphere {
    center: Vec3,
    radius: f32,
}

impl Sphere {
    /// The sphere around `center` with `radius`; the factory has checked that both are
    /// finite and the radius exceeds EPS.
    #[must_use]
    pub fn new(center: Vec3, radius: f32) -> Self {
        debug_assert!(radius > 0.0);
        Self { center, radius }
    }

    /// The centre.
    #[must_use]
    pub fn center(&self) -> Vec3 {
        self.center
    }

    /// The radius.
    #[must_use]
    pub fn radius(&self) -> f32 {
        self.radius
    }

    /// `center -/+ (r, r, r)`, each corner rounded one float outwards, so that the box
    /// contains the whole sphere even when rounding `c -/+ r` to nearest would lose part of
    /// it (a radius below the spacing of floats at the centre: a 1e-6 sphere at 1e6).
    #[must_use]
    pub fn bounds(&self) -> Aabb {
        let lo = self.center - Vec3::splat(self.radius);
        let hi = self.center + Vec3::splat(self.radius);
        Aabb::new(
            Vec3::new(
                next_float_down(lo.x),
                next_float_down(lo.y),
                next_float_down(lo.z),
            ),
            Vec3::new(
                next_float_up(hi.x),
                next_float_up(hi.y),
                next_float_up(hi.z),
            ),
        )
    }

    /// The smaller root of the ray/sphere quadratic, if it lies in `[t_min, t_max]`.
    ///
    /// Only the smaller root counts (contracts.md): a ray that starts inside the sphere
    /// misses it. The roots are computed in the stable form of Ray Tracing Gems ch. 7
    /// (Haines et al.): the discriminant from the perpendicular distance of the centre to
    /// the ray, and the smaller-magnitude root from `c / q`, so neither cancels
    /// catastrophically for small spheres far away.
    #[inline]
    #[must_use]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<f32> {
        let f = ray.origin - self.center;
        let b = -f.dot(ray.dir); // b' = -f.d, with a = d.d = 1
        let l = f + ray.dir * b; // f minus its component along d
        let r2 = self.radius * self.radius;
        let disc = r2 - l.length_squared();
        if disc < 0.0 {
            return None;
        }
        let c = f.length_squared() - r2;
        let q = b + disc.sqrt().copysign(b);
        // Roots c/q and q; with q == 0 (then c == 0 too) the ray starts on the sphere
        // heading along its tangent: both roots are 0.
        let (r0, r1) = if q == 0.0 { (0.0, 0.0) } else { (c / q, q) };
        let t = r0.min(r1);
        (t >= t_min && t <= t_max).then_some(t)
    }

    /// The larger root of the ray/sphere quadratic, if it is at least `t_min`: where a ray
    /// inside the sphere leaves it. Only refractive spheres are seen from inside (the
    /// tracer asks this for a ray it knows to be inside one); the stable form of
    /// [`Self::intersect`].
    #[inline]
    #[must_use]
    pub fn exit(&self, ray: &Ray, t_min: f32) -> Option<f32> {
        let f = ray.origin - self.center;
        let b = -f.dot(ray.dir);
        let l = f + ray.dir * b;
        let r2 = self.radius * self.radius;
        // Inside, the discriminant is positive; rounding may make it a hair negative for a
        // ray grazing the wall, which then leaves where it is.
        let disc = (r2 - l.length_squared()).max(0.0);
        let c = f.length_squared() - r2;
        let q = b + disc.sqrt().copysign(b);
        let (r0, r1) = if q == 0.0 { (0.0, 0.0) } else { (c / q, q) };
        let t = r0.max(r1);
        (t >= t_min).then_some(t)
    }

    /// The textbook quadratic of the assignment: `b = 2 d.(p-c)`, `k = (p-c)^2 - r^2`,
    /// `t = (-b - sqrt(b^2 - 4k)) / 2`. Kept to measure what the stable form buys.
    #[inline]
    #[must_use]
    pub fn intersect_naive(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<f32> {
        let f = ray.origin - self.center;
        let b = 2.0 * ray.dir.dot(f);
        let k = f.length_squared() - self.radius * self.radius;
        let disc = b * b - 4.0 * k;
        if disc < 0.0 {
            return None;
        }
        let t = (-b - disc.sqrt()) / 2.0;
        (t >= t_min && t <= t_max).then_some(t)
    }

    /// The hit point at distance `t`, moved back onto the sphere, with a bound on its
    /// rounding error (pbrt-v4 refines the point the same way and bounds it by
    /// `gamma(5) |p|` relative to the centre; adding the centre back costs one more rounding
    /// per axis).
    #[inline]
    #[must_use]
    pub fn hit_point(&self, ray: &Ray, t: f32) -> (Vec3, Vec3) {
        let mut local = ray.at(t) - self.center;
        let len = local.length();
        if len > 0.0 {
            local *= self.radius / len;
        }
        let p = self.center + local;
        let error = local.abs() * gamma(5) + (self.center.abs() + local.abs()) * gamma(1);
        (p, error)
    }

    /// The unit normal at a point on the sphere: `normalize(p - c)`.
    #[inline]
    #[must_use]
    pub fn normal(&self, p: Vec3) -> Vec3 {
        (p - self.center).normalize_or(Vec3::Y)
    }

    /// The UV from the unit radial vector (x, y, z) of the normal: `u = acos(z) / 2 pi`,
    /// `v = (pi - atan2(y, x)) / pi`. (Quirk fixed: the original passed the unnormalised
    /// vector and got NaN for radii other than 1.)
    #[inline]
    #[must_use]
    pub fn uv(&self, normal: Vec3) -> Vec2 {
        let u = normal.z.clamp(-1.0, 1.0).acos() / (2.0 * PI);
        let v = (PI - normal.y.atan2(normal.x)) / PI;
        Vec2::new(u, v)
    }

    /// Whether two spheres agree within EPS (contracts.md, "Numbers").
    #[must_use]
    pub fn approx_eq(&self, other: &Sphere) -> bool {
        vec_approx_eq(self.center, other.center) && is_zero(self.radius - other.radius)
    }
}

/// Exact equality of the canonical form (`-0.0 == 0.0`); see [`Sphere::approx_eq`].
impl PartialEq for Sphere {
    fn eq(&self, other: &Self) -> bool {
        canonical_vec(self.center) == canonical_vec(other.center)
            && canonical_bits(self.radius) == canonical_bits(other.radius)
    }
}

impl Eq for Sphere {}

impl Hash for Sphere {
    fn hash<H: Hasher>(&self, state: &mut H) {
        canonical_vec(self.center).hash(state);
        canonical_bits(self.radius).hash(state);
    }
}

impl Sphere {
    /// A sphere around `center` with `radius`.
    ///
    /// Any positive radius whose square f32 holds as a normal number (about 1.1e-19 to
    /// 1.8e19): the intersector works with `radius^2`. No other scale is assumed.
    ///
    /// # Errors
    /// Invalid argument, in this order: `center` not finite; `radius` not finite; `radius <=
    /// 0`; `radius^2` underflowing or overflowing f32.
    pub fn try_new(center: Vec3, radius: f32) -> Result<Self, Diagnostic> {
        finite_vec("center", "sphere center", center)?;
        finite("radius", "sphere radius", radius)?;
        if radius <= 0.0 {
            return Err(Diagnostic::invalid(
                "radius",
                format!(
                    "sphere radius must be greater than 0, found {}",
                    num(radius)
                ),
            )
            .with_label("expected a number > 0"));
        }
        let square = radius * radius;
        if !square.is_normal() {
            let (what, limit) = if square.is_infinite() {
                ("large", f32::MAX.sqrt())
            } else {
                ("small", f32::MIN_POSITIVE.sqrt())
            };
            return Err(Diagnostic::invalid(
                "radius",
                format!(
                    "sphere radius {} is too {what} for single precision: its square does not \
                     fit in f32 (radii from {:e} to {:e} work)",
                    num(radius),
                    f32::MIN_POSITIVE.sqrt(),
                    f32::MAX.sqrt()
                ),
            )
            .with_label(format!("too {what}; the limit is about {limit:e}")));
        }
        Ok(Sphere::new(center, radius))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spec_example_t_is_32_and_normal_faces_the_ray() {
        let s = Sphere::new(Vec3::new(0.0, 0.0, 42.0), 10.0);
        let ray = Ray::new(Vec3::ZERO, Vec3::Z);
        for t in [
            s.intersect(&ray, 1e-5, f32::INFINITY),
            s.intersect_naive(&ray, 1e-5, f32::INFINITY),
        ] {
            let t = t.unwrap();
            assert_eq!(t, 32.0);
            let (p, _) = s.hit_point(&ray, t);
            assert_eq!(s.normal(p), Vec3::new(0.0, 0.0, -1.0));
        }
    }

    #[test]
    fn ray_from_inside_misses() {
        let s = Sphere::new(Vec3::ZERO, 1.0);
        let ray = Ray::new(Vec3::ZERO, Vec3::X);
        assert_eq!(s.intersect(&ray, 1e-5, f32::INFINITY), None);
        assert_eq!(s.intersect_naive(&ray, 1e-5, f32::INFINITY), None);
    }

    #[test]
    fn sphere_behind_misses_and_range_is_respected() {
        let s = Sphere::new(Vec3::new(0.0, 0.0, -5.0), 1.0);
        assert_eq!(
            s.intersect(&Ray::new(Vec3::ZERO, Vec3::Z), 1e-5, f32::INFINITY),
            None
        );
        let s = Sphere::new(Vec3::new(0.0, 0.0, 5.0), 1.0);
        assert_eq!(s.intersect(&Ray::new(Vec3::ZERO, Vec3::Z), 1e-5, 3.0), None);
        assert_eq!(
            s.intersect(&Ray::new(Vec3::ZERO, Vec3::Z), 1e-5, 4.0),
            Some(4.0)
        );
    }

    #[test]
    fn uv_uses_the_unit_radial_vector() {
        let s = Sphere::new(Vec3::ZERO, 3.0);
        let uv = s.uv(s.normal(Vec3::new(0.0, 0.0, 3.0)));
        assert_eq!(uv.x, 0.0);
        assert_eq!(uv.y, 1.0);
        let uv = s.uv(s.normal(Vec3::new(0.0, 3.0, 0.0)));
        assert!((uv.x - 0.25).abs() < 1e-6 && (uv.y - 0.5).abs() < 1e-6);
        assert!(uv.is_finite());
    }

    #[test]
    fn bounds_are_center_plus_minus_radius_rounded_outwards() {
        let s = Sphere::new(Vec3::new(1.0, 2.0, 3.0), 0.5);
        let b = s.bounds();
        assert_eq!(b.min, Vec3::new(0.5, 1.5, 2.5).map(next_float_down));
        assert_eq!(b.max, Vec3::new(1.5, 2.5, 3.5).map(next_float_up));
        // A radius far below the spacing of floats at the centre still gets a box around it.
        let s = Sphere::new(Vec3::new(1e6, 0.0, 0.0), 1e-6);
        let b = s.bounds();
        assert!(b.min.x < 1e6 && b.max.x > 1e6);
    }

    #[test]
    fn spheres_from_the_same_numbers_are_equal_and_hash_equally() {
        use std::collections::HashSet;
        let mut set = HashSet::new();
        for _ in 0..42 {
            set.insert(Sphere::new(Vec3::new(0.0, -0.0, 1.5), 2.0));
            set.insert(Sphere::new(Vec3::new(-0.0, 0.0, 1.5), 2.0));
        }
        assert_eq!(set.len(), 1);
        assert!(Sphere::new(Vec3::ZERO, 1.0).approx_eq(&Sphere::new(Vec3::splat(1e-6), 1.000001)));
        assert_ne!(Sphere::new(Vec3::ZERO, 1.0), Sphere::new(Vec3::ZERO, 2.0));
    }
}

/// The checks of `try_new`, in the spec's order.
#[cfg(test)]
mod checks {
    use super::*;
    use crate::error::ErrorKind;
    use crate::geom::robust::EPS;

    #[test]
    fn sphere_radius_must_be_positive_and_squarable() {
        for r in [0.0, -0.0, -1.0, -1e-30, 1e-20, 2e19] {
            let e = Sphere::try_new(Vec3::ZERO, r).unwrap_err();
            assert_eq!(
                (e.kind(), e.arg()),
                (Some(ErrorKind::InvalidArgument), Some("radius")),
                "radius {r}"
            );
        }
        // Scale-free: tiny and huge radii are spheres like any other.
        for r in [2e-19, 1e-9, 1e-6, EPS, 2e-5, 1.0, 1e18] {
            assert!(Sphere::try_new(Vec3::ZERO, r).is_ok(), "radius {r}");
        }
    }

    #[test]
    fn sphere_checks_center_before_radius() {
        let e = Sphere::try_new(Vec3::new(f32::NAN, 0.0, 0.0), -1.0).unwrap_err();
        assert_eq!(e.arg(), Some("center"));
        let e = Sphere::try_new(Vec3::ZERO, f32::INFINITY).unwrap_err();
        assert_eq!(e.arg(), Some("radius"));
        assert!(e.message.contains("inf"), "{}", e.message);
    }
}

//! Rays: an origin and a unit direction (contracts.md, "Ray").

use super::bbox::Aabb;
use super::robust::gamma;
use glam::{BVec3A, Vec3, Vec3A};

/// A ray `origin + t * dir`, `t >= 0`, with `dir` of unit length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    /// Where the ray starts.
    pub origin: Vec3,
    /// The unit direction of travel.
    pub dir: Vec3,
}

impl Ray {
    /// A ray from `origin` along `dir`, which the caller has normalised.
    #[inline]
    #[must_use]
    pub fn new(origin: Vec3, dir: Vec3) -> Self {
        debug_assert!(
            dir.is_normalized() || !dir.is_finite(),
            "ray direction {dir} is not a unit vector"
        );
        Self { origin, dir }
    }

    /// The point at distance `t` along the ray.
    #[inline]
    #[must_use]
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.dir * t
    }
}

/// A ray prepared for box tests: the reciprocal direction, computed once per ray.
#[derive(Debug, Clone, Copy)]
pub struct RayQuery {
    /// The ray itself.
    pub ray: Ray,
    /// `1 / dir` per component (±infinity for a zero component, keeping its sign).
    pub inv_dir: Vec3,
    /// Whether each direction component is negative (its sign bit is set).
    pub dir_is_neg: [bool; 3],
}

impl RayQuery {
    /// Precomputes the reciprocal direction of `ray`.
    #[inline]
    #[must_use]
    pub fn new(ray: Ray) -> Self {
        let inv_dir = ray.dir.recip();
        Self {
            ray,
            inv_dir,
            dir_is_neg: [
                inv_dir.x.is_sign_negative(),
                inv_dir.y.is_sign_negative(),
                inv_dir.z.is_sign_negative(),
            ],
        }
    }

    /// The origin and the reciprocal direction in SSE registers, for box tests of one
    /// box at a time ([`SseRay::enters`]). Made where it is used, so that it stays in
    /// registers: read back from memory as vectors, values stored as scalars stall.
    #[inline(always)]
    #[must_use]
    pub fn sse(&self) -> SseRay {
        let inv = Vec3A::from(self.inv_dir);
        SseRay {
            origin: Vec3A::from(self.ray.origin),
            inv,
            neg: inv.cmplt(Vec3A::ZERO),
        }
    }
}

/// A ray's origin and reciprocal direction as SSE vectors ([`RayQuery::sse`]).
#[derive(Debug, Clone, Copy)]
pub struct SseRay {
    origin: Vec3A,
    inv: Vec3A,
    /// The axes whose direction is negative: there the maximum is the near plane.
    neg: BVec3A,
}

impl SseRay {
    /// Whether the ray enters `b` within `[t_min, t_max]`: the robust slab test of
    /// [`Aabb::intersect`] (on each axis the same operations, a NaN slab distance leaving
    /// the interval alone; the same answer), its three axes in the lanes of one SSE
    /// register instead of one after another.
    #[inline(always)]
    #[must_use]
    pub fn enters(&self, b: &Aabb, t_min: f32, t_max: f32) -> bool {
        self.enters_between(Vec3A::from(b.min), Vec3A::from(b.max), t_min, t_max)
    }

    /// [`Self::enters`] for the box from `lo` to `hi`, its corners already in SSE form.
    #[inline(always)]
    #[must_use]
    pub fn enters_between(&self, lo: Vec3A, hi: Vec3A, t_min: f32, t_max: f32) -> bool {
        let near_planes = Vec3A::select(self.neg, hi, lo);
        let far_planes = Vec3A::select(self.neg, lo, hi);
        let near = (near_planes - self.origin) * self.inv * (1.0 - 2.0 * gamma(3));
        let far = (far_planes - self.origin) * self.inv * (1.0 + 2.0 * gamma(3));
        // As `f32::max`/`min` skip a NaN operand, a NaN axis leaves the interval alone:
        // `if a > b { a } else { b }` is `b` when `a` is NaN (one `maxss`, whose second
        // operand wins a NaN), so folding the axes into `t_min` and `t_max` this way
        // skips them without a repair step. Otherwise it is the larger (the smaller for
        // `t1`), up to the sign of a zero, which the comparison below does not see.
        let above = |a: f32, b: f32| if a > b { a } else { b };
        let below = |a: f32, b: f32| if a < b { a } else { b };
        let t0 = above(near.z, above(near.y, above(near.x, t_min)));
        let t1 = below(far.z, below(far.y, below(far.x, t_max)));
        t0 <= t1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn at_walks_along_the_direction() {
        let r = Ray::new(Vec3::new(1.0, 2.0, 3.0), Vec3::Z);
        assert_eq!(r.at(2.0), Vec3::new(1.0, 2.0, 5.0));
    }

    /// The SSE box test answers as the scalar robust test on every kind of ray: random
    /// ones, rays inside a slab plane (a zero direction component, either sign, from an
    /// origin on the plane: `0 * inf`), rays of NaN or infinite components, and boxes
    /// that are flat, empty, infinite or behind the ray, with narrow and open ranges.
    #[test]
    fn sse_box_test_agrees_with_the_scalar_test() {
        let mut rng = crate::rng::Rng::seeded(0x243f_6a88_85a3_08d3);
        let mut p = |s: f32| (Vec3::new(rng.f32(), rng.f32(), rng.f32()) - 0.5) * s;
        let mut boxes = vec![
            Aabb::EMPTY,
            Aabb::new(Vec3::ZERO, Vec3::ONE),
            Aabb::new(Vec3::ZERO, Vec3::new(1.0, 0.0, 1.0)),
            Aabb::new(Vec3::splat(f32::NEG_INFINITY), Vec3::splat(f32::INFINITY)),
            Aabb::new(Vec3::new(-1e30, -1e-30, 5.0), Vec3::new(1e30, 1e-30, 6.0)),
        ];
        for _ in 0..40 {
            let a = p(10.0);
            boxes.push(Aabb::new(a, a + p(4.0).abs()));
        }
        let mut rays = Vec::new();
        for _ in 0..400 {
            let o = p(20.0);
            rays.push(Ray::new(o, p(2.0).normalize_or(Vec3::X)));
        }
        for o in [
            Vec3::ZERO,
            Vec3::new(0.0, 0.5, 0.5),
            Vec3::new(1.0, 1.0, -3.0),
        ] {
            for d in [
                Vec3::new(0.0, 0.0, 1.0),
                Vec3::new(-0.0, 0.0, 1.0),
                Vec3::new(0.0, -0.0, -1.0),
                Vec3::new(0.6, -0.0, 0.8),
                Vec3::new(f32::NAN, 0.0, 1.0),
                Vec3::splat(f32::NAN),
                Vec3::new(f32::INFINITY, 0.0, 0.0),
            ] {
                rays.push(Ray { origin: o, dir: d });
            }
        }
        let ranges = [
            (0.0, f32::INFINITY),
            (f32::MIN_POSITIVE, 3.0),
            (2.0, 2.0),
            (-1.0, 0.5),
        ];
        let (mut entered, mut tested) = (0, 0);
        for ray in &rays {
            let q = RayQuery::new(*ray);
            let sse = q.sse();
            for b in &boxes {
                for &(t_min, t_max) in &ranges {
                    let want = b.intersect(&q, t_min, t_max).is_some();
                    assert_eq!(
                        sse.enters(b, t_min, t_max),
                        want,
                        "{ray:?} {b:?} {t_min} {t_max}"
                    );
                    entered += usize::from(want);
                    tested += 1;
                }
            }
        }
        assert!(
            entered > 1000 && tested - entered > 1000,
            "{entered} of {tested}"
        );
    }

    #[test]
    fn query_keeps_the_sign_of_zero_components() {
        let q = RayQuery::new(Ray::new(Vec3::ZERO, Vec3::new(-0.0, 0.0, 1.0)));
        assert_eq!(q.inv_dir.x, f32::NEG_INFINITY);
        assert_eq!(q.inv_dir.y, f32::INFINITY);
        assert_eq!(q.dir_is_neg, [true, false, false]);
    }
}

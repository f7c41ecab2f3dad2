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
        let (lo, hi) = (Vec3A::from(b.min), Vec3A::from(b.max));
        let near_planes = Vec3A::select(self.neg, hi, lo);
        let far_planes = Vec3A::select(self.neg, lo, hi);
        let near = (near_planes - self.origin) * self.inv * (1.0 - 2.0 * gamma(3));
        let far = (far_planes - self.origin) * self.inv * (1.0 + 2.0 * gamma(3));
        // As `f32::max`/`min` skip a NaN operand: a NaN axis becomes the identity.
        let near = Vec3A::select(near.cmpeq(near), near, Vec3A::NEG_INFINITY);
        let far = Vec3A::select(far.cmpeq(far), far, Vec3A::INFINITY);
        // No NaN is left, so plain comparisons give `max`/`min` (up to the sign of a
        // zero, which the comparison below does not see).
        let (n, f) = (near.max_element(), far.min_element());
        let t0 = if n > t_min { n } else { t_min };
        let t1 = if f < t_max { f } else { t_max };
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

    #[test]
    fn query_keeps_the_sign_of_zero_components() {
        let q = RayQuery::new(Ray::new(Vec3::ZERO, Vec3::new(-0.0, 0.0, 1.0)));
        assert_eq!(q.inv_dir.x, f32::NEG_INFINITY);
        assert_eq!(q.inv_dir.y, f32::INFINITY);
        assert_eq!(q.dir_is_neg, [true, false, false]);
    }
}

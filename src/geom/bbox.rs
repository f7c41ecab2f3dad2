//! Axis-aligned bounding boxes (the assignment's `BBox`) and the ray/box slab test.

use super::ray::RayQuery;
use super::robust::gamma;
use glam::Vec3;

/// The minimal axis-aligned box of something: its minimum and maximum point.
///
/// An empty box has `min = +inf`, `max = -inf`, so that the union with anything is that
/// thing. A plane's box is infinite in every direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// The point with the smallest x, y and z.
    pub min: Vec3,
    /// The point with the largest x, y and z.
    pub max: Vec3,
}

impl Default for Aabb {
    /// The empty box.
    fn default() -> Self {
        Aabb::EMPTY
    }
}

impl Aabb {
    /// The box that contains nothing.
    pub const EMPTY: Aabb = Aabb {
        min: Vec3::INFINITY,
        max: Vec3::NEG_INFINITY,
    };

    /// The box that contains everything (an unbounded plane's box).
    pub const INFINITE: Aabb = Aabb {
        min: Vec3::NEG_INFINITY,
        max: Vec3::INFINITY,
    };

    /// The box with corners `min` and `max` (the caller ensures `min <= max`).
    #[inline]
    #[must_use]
    pub const fn new(min: Vec3, max: Vec3) -> Self {
        Self { min, max }
    }

    /// The smallest box containing all `points`.
    #[must_use]
    pub fn from_points(points: &[Vec3]) -> Self {
        points.iter().fold(Self::EMPTY, |b, &p| b.union_point(p))
    }

    /// The smallest box containing both boxes.
    #[inline]
    #[must_use]
    pub fn union(self, other: Aabb) -> Aabb {
        Aabb::new(self.min.min(other.min), self.max.max(other.max))
    }

    /// The smallest box containing this box and `p`.
    #[inline]
    #[must_use]
    pub fn union_point(self, p: Vec3) -> Aabb {
        Aabb::new(self.min.min(p), self.max.max(p))
    }

    /// Whether the box contains nothing.
    #[inline]
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.min.cmpgt(self.max).any()
    }

    /// Whether both corners are finite numbers.
    #[inline]
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.min.is_finite() && self.max.is_finite()
    }

    /// `max - min`.
    #[inline]
    #[must_use]
    pub fn extent(&self) -> Vec3 {
        self.max - self.min
    }

    /// The centre point.
    #[inline]
    #[must_use]
    pub fn centroid(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// The surface area (0 for an empty box), the SAH's measure of a box's hit probability.
    #[inline]
    #[must_use]
    pub fn surface_area(&self) -> f32 {
        if self.is_empty() {
            return 0.0;
        }
        let e = self.extent();
        2.0 * (e.x * e.y + e.y * e.z + e.z * e.x)
    }

    /// Whether `other` lies inside this box (boundaries included).
    #[must_use]
    pub fn contains_box(&self, other: &Aabb) -> bool {
        other.min.cmpge(self.min).all() && other.max.cmple(self.max).all()
    }

    /// Whether `p` lies inside the box or on its boundary.
    #[inline]
    #[must_use]
    pub fn contains(&self, p: Vec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }

    /// The parametric interval `[t0, t1]` in which the ray is inside the box, clipped to
    /// `[t_min, t_max]`, or `None` when the ray misses it.
    ///
    /// NaN-safe by construction (Ize, "Robust BVH Ray Traversal"): a direction component of
    /// ±0 with the origin on a slab plane gives `0 * inf = NaN`, which `f32::max`/`min`
    /// ignore, so that axis does not cut the interval. The far distance is enlarged by
    /// `1 + 2 gamma(3)` so that rounding never culls a box the ray touches, and the near
    /// distance shrunk by `1 - 2 gamma(3)` so that a box is not culled against the best hit
    /// so far (`t_max`) when a primitive inside it reports a hit a few ulps nearer than the
    /// box's own rounded entry distance (two coplanar surfaces, say).
    #[inline]
    #[must_use]
    pub fn intersect(&self, q: &RayQuery, t_min: f32, t_max: f32) -> Option<(f32, f32)> {
        let mut t0 = t_min;
        let mut t1 = t_max;
        for axis in 0..3 {
            let inv = q.inv_dir[axis];
            let o = q.ray.origin[axis];
            let (lo, hi) = if q.dir_is_neg[axis] {
                (self.max[axis], self.min[axis])
            } else {
                (self.min[axis], self.max[axis])
            };
            let near = (lo - o) * inv * (1.0 - 2.0 * gamma(3));
            let far = (hi - o) * inv * (1.0 + 2.0 * gamma(3));
            // `max`/`min` return the non-NaN operand: a NaN slab leaves the interval alone.
            // (Written as `if near > t0` comparisons this is fewer instructions, but LLVM
            // then packs the near and far steps into SSE registers whose spare lanes hold
            // whatever sits beside the box in memory, such as a small integer, which reads
            // as a subnormal float: the multiply's microcode assist on every box test made
            // spheres-planes 1.35x slower in one build (issue 17, fourth round).)
            t0 = t0.max(near);
            t1 = t1.min(far);
        }
        (t0 <= t1).then_some((t0, t1))
    }
    /// The plain slab test (Williams et al.), kept to measure what [`Self::intersect`]
    /// buys: the interval starts from the x slab, so a `0 * inf = NaN` there poisons it
    /// and the box is missed, and the far distance is not rounded up.
    #[inline]
    #[must_use]
    pub fn intersect_naive(&self, q: &RayQuery, t_min: f32, t_max: f32) -> Option<(f32, f32)> {
        let pick = |axis: usize| {
            let (lo, hi) = if q.dir_is_neg[axis] {
                (self.max[axis], self.min[axis])
            } else {
                (self.min[axis], self.max[axis])
            };
            let o = q.ray.origin[axis];
            ((lo - o) * q.inv_dir[axis], (hi - o) * q.inv_dir[axis])
        };
        let (mut t0, mut t1) = pick(0);
        for axis in 1..3 {
            let (near, far) = pick(axis);
            if t0 > far || near > t1 {
                return None;
            }
            if near > t0 {
                t0 = near;
            }
            if far < t1 {
                t1 = far;
            }
        }
        // NaN compares false here: a NaN interval is a miss.
        (t0 < t_max && t1 > t_min).then_some((t0.max(t_min), t1.min(t_max)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::ray::Ray;

    fn unit_box() -> Aabb {
        Aabb::new(Vec3::ZERO, Vec3::ONE)
    }

    #[test]
    fn union_and_empty() {
        let b = Aabb::EMPTY.union_point(Vec3::ONE).union_point(-Vec3::ONE);
        assert_eq!(b, Aabb::new(-Vec3::ONE, Vec3::ONE));
        assert!(Aabb::EMPTY.is_empty());
        assert_eq!(Aabb::EMPTY.union(b), b);
        assert_eq!(b.surface_area(), 24.0);
        assert!(!Aabb::INFINITE.is_finite());
    }

    #[test]
    fn ray_through_the_box_reports_entry_and_exit() {
        let q = RayQuery::new(Ray::new(Vec3::new(0.5, 0.5, -2.0), Vec3::Z));
        let (t0, t1) = unit_box().intersect(&q, 0.0, f32::INFINITY).unwrap();
        assert!((t0 - 2.0).abs() < 1e-6);
        assert!((t1 - 3.0).abs() < 1e-5);
    }

    #[test]
    fn ray_beside_the_box_misses() {
        let q = RayQuery::new(Ray::new(Vec3::new(2.0, 0.5, -2.0), Vec3::Z));
        assert!(unit_box().intersect(&q, 0.0, f32::INFINITY).is_none());
    }

    #[test]
    fn zero_direction_component_on_a_slab_plane_gives_no_nan() {
        // The origin lies on the plane x = 0 and the ray runs inside that plane, with both
        // +0 and -0 as the x component: 0 * inf would be NaN in a naive slab test.
        for dx in [0.0f32, -0.0] {
            let q = RayQuery::new(Ray::new(Vec3::new(0.0, 0.5, -1.0), Vec3::new(dx, 0.0, 1.0)));
            let (t0, t1) = unit_box().intersect(&q, 0.0, f32::INFINITY).unwrap();
            assert!(t0.is_finite() && t1.is_finite());
            assert!((t0 - 1.0).abs() < 1e-6 && (t1 - 2.0).abs() < 1e-5);
        }
    }

    #[test]
    fn naive_slab_misses_where_the_safe_one_hits() {
        // Origin on the plane x = 0 (the box's min face), direction x = +0: 0 * inf = NaN.
        let q = RayQuery::new(Ray::new(Vec3::new(0.0, 0.5, -1.0), Vec3::Z));
        assert!(unit_box().intersect(&q, 0.0, f32::INFINITY).is_some());
        assert!(unit_box().intersect_naive(&q, 0.0, f32::INFINITY).is_none());
        // Away from the faces both agree.
        let q = RayQuery::new(Ray::new(Vec3::new(0.5, 0.5, -1.0), Vec3::Z));
        assert!(unit_box().intersect_naive(&q, 0.0, f32::INFINITY).is_some());
        let q = RayQuery::new(Ray::new(Vec3::new(1.5, 0.5, -1.0), Vec3::Z));
        assert!(unit_box().intersect_naive(&q, 0.0, f32::INFINITY).is_none());
    }

    #[test]
    fn infinite_box_is_always_hit() {
        let q = RayQuery::new(Ray::new(Vec3::new(3.0, -7.0, 1.0), Vec3::Y));
        assert!(Aabb::INFINITE.intersect(&q, 0.0, 10.0).is_some());
    }
}

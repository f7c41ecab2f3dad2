//! Rays: an origin and a unit direction (contracts.md, "Ray").

use glam::Vec3;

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

//! The numerical choices of intersection and ray spawning, and the kernels that bake them
//! in at compile time.
//!
//! Each robustness fix can be switched back to the naive method it replaces, so its cost
//! can be measured (`ronray render --numerics`, README "Numerical robustness"). The tracer
//! and the accelerator are generic over a [`Kernel`], a type whose constants say which
//! method to use, so the choice costs nothing per ray: each configuration is its own
//! monomorphised copy of the hot path, picked once per render by [`crate::with_kernel!`].

use super::bbox::Aabb;
use super::plane::Plane;
use super::ray::{Ray, RayQuery};
use super::sphere::Sphere;
use super::sphere4::{Ray4, SpherePack};
use super::triangle::{
    TriangleHit, WatertightRay, intersect_moller_trumbore, intersect_watertight,
    intersect_watertight_prepared,
};
use glam::Vec3;

/// Which method each numerically delicate step uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Numerics {
    /// Triangles: the watertight test (Woop, Benthin, Wald 2013) instead of
    /// Moller-Trumbore with an EPS determinant test.
    pub watertight_triangles: bool,
    /// Spheres: the stable quadratic of Ray Tracing Gems ch. 7 instead of the textbook
    /// formula.
    pub stable_spheres: bool,
    /// Shadow rays: origins offset by the hit point's rounding-error bound (pbrt-v4)
    /// instead of the original's fixed 1e-4 along a triangle's normal and `t >= EPS`.
    pub error_bound_offsets: bool,
    /// Box tests: NaN-safe slabs with the far distance rounded up (Ize 2013) instead of the
    /// plain slab test.
    pub safe_boxes: bool,
}

impl Numerics {
    /// Every fix on: the default.
    pub const ROBUST: Numerics = Numerics {
        watertight_triangles: true,
        stable_spheres: true,
        error_bound_offsets: true,
        safe_boxes: true,
    };

    /// Every fix off: the textbook methods, as the original assignment had them.
    pub const NAIVE: Numerics = Numerics {
        watertight_triangles: false,
        stable_spheres: false,
        error_bound_offsets: false,
        safe_boxes: false,
    };

    /// The configurations a kernel exists for: all robust, all naive, and each fix alone
    /// switched off.
    pub const SUPPORTED: [(&'static str, Numerics); 6] = [
        ("robust", Numerics::ROBUST),
        ("naive", Numerics::NAIVE),
        (
            "naive-triangles",
            Numerics {
                watertight_triangles: false,
                ..Numerics::ROBUST
            },
        ),
        (
            "naive-spheres",
            Numerics {
                stable_spheres: false,
                ..Numerics::ROBUST
            },
        ),
        (
            "naive-offsets",
            Numerics {
                error_bound_offsets: false,
                ..Numerics::ROBUST
            },
        ),
        (
            "naive-boxes",
            Numerics {
                safe_boxes: false,
                ..Numerics::ROBUST
            },
        ),
    ];

    /// The configuration named `name` (one of [`Self::SUPPORTED`]).
    #[must_use]
    pub fn from_name(name: &str) -> Option<Numerics> {
        Self::SUPPORTED
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| *v)
    }

    /// The name of this configuration, if it is a supported one.
    #[must_use]
    pub fn name(&self) -> Option<&'static str> {
        Self::SUPPORTED
            .iter()
            .find(|(_, v)| v == self)
            .map(|(n, _)| *n)
    }
}

impl Default for Numerics {
    fn default() -> Self {
        Numerics::ROBUST
    }
}

/// A ray prepared for testing against many triangles.
#[derive(Debug, Clone, Copy)]
pub struct TriangleRay {
    /// The ray.
    pub ray: Ray,
    /// Its permutation and shear for the watertight test.
    pub watertight: WatertightRay,
}

impl TriangleRay {
    /// Prepares `ray`.
    #[inline]
    #[must_use]
    pub fn new(ray: &Ray) -> Self {
        Self {
            ray: *ray,
            watertight: WatertightRay::new(ray),
        }
    }

    /// [`Self::new`] for the ray of `q` (the same values), its shear's division taken
    /// from `q`'s reciprocal direction ([`WatertightRay::from_query`]).
    #[inline(always)]
    #[must_use]
    pub fn from_query(q: &crate::geom::RayQuery) -> Self {
        Self {
            ray: q.ray,
            watertight: WatertightRay::from_query(q),
        }
    }
}

/// A compile-time choice of [`Numerics`] for the hot path.
pub trait Kernel: Copy + Default + Send + Sync + 'static {
    /// The methods this kernel uses.
    const NUMERICS: Numerics;

    /// Ray/triangle test.
    #[inline(always)]
    fn triangle(
        a: Vec3,
        b: Vec3,
        c: Vec3,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
    ) -> Option<TriangleHit> {
        if Self::NUMERICS.watertight_triangles {
            intersect_watertight(a, b, c, ray, t_min, t_max)
        } else {
            intersect_moller_trumbore(a, b, c, ray, t_min, t_max)
        }
    }

    /// Ray/triangle test with the ray prepared once for many triangles.
    #[inline(always)]
    fn triangle_prepared(
        a: Vec3,
        b: Vec3,
        c: Vec3,
        ray: &TriangleRay,
        t_min: f32,
        t_max: f32,
    ) -> Option<TriangleHit> {
        if Self::NUMERICS.watertight_triangles {
            intersect_watertight_prepared(a, b, c, &ray.watertight, t_min, t_max)
        } else {
            intersect_moller_trumbore(a, b, c, &ray.ray, t_min, t_max)
        }
    }

    /// Ray/sphere test.
    #[inline(always)]
    fn sphere(s: &Sphere, ray: &Ray, t_min: f32, t_max: f32) -> Option<f32> {
        if Self::NUMERICS.stable_spheres {
            s.intersect(ray, t_min, t_max)
        } else {
            s.intersect_naive(ray, t_min, t_max)
        }
    }

    /// Ray/box test: does the ray enter `b` within `[t_min, t_max]`?
    #[inline(always)]
    fn aabb(b: &Aabb, q: &RayQuery, t_min: f32, t_max: f32) -> bool {
        if Self::NUMERICS.safe_boxes {
            b.intersect(q, t_min, t_max).is_some()
        } else {
            b.intersect_naive(q, t_min, t_max).is_some()
        }
    }

    /// Ray/sphere tests of a pack of four: the roots and the lanes that hit.
    #[inline(always)]
    fn sphere_pack(p: &SpherePack, ray: &Ray4, t_min: f32, t_max: f32) -> ([f32; 4], u32) {
        if Self::NUMERICS.stable_spheres {
            p.intersect(ray, t_min, t_max)
        } else {
            p.intersect_naive(ray, t_min, t_max)
        }
    }

    /// Ray/plane test (one method: the plane's formula has no cancellation to fix).
    #[inline(always)]
    fn plane(p: &Plane, ray: &Ray, t_min: f32, t_max: f32) -> Option<f32> {
        p.intersect(ray, t_min, t_max)
    }
}

macro_rules! kernel {
    ($(#[$doc:meta])* $name:ident = $value:expr) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, Default)]
        pub struct $name;
        impl Kernel for $name {
            const NUMERICS: Numerics = $value;
        }
    };
}

kernel!(
    /// Every fix on.
    Robust = Numerics::ROBUST
);
kernel!(
    /// Every fix off.
    Naive = Numerics::NAIVE
);
kernel!(
    /// Moller-Trumbore triangles, the rest robust.
    NaiveTriangles = Numerics::SUPPORTED[2].1
);
kernel!(
    /// Textbook spheres, the rest robust.
    NaiveSpheres = Numerics::SUPPORTED[3].1
);
kernel!(
    /// Fixed-epsilon shadow-ray offsets, the rest robust.
    NaiveOffsets = Numerics::SUPPORTED[4].1
);
kernel!(
    /// Plain slab box tests, the rest robust.
    NaiveBoxes = Numerics::SUPPORTED[5].1
);

/// Runs `$body` with `$k` bound to the kernel type of `$numerics` (one of
/// [`Numerics::SUPPORTED`]; anything else falls back to [`Robust`]).
#[macro_export]
macro_rules! with_kernel {
    ($numerics:expr, $k:ident => $body:expr) => {{
        use $crate::geom::numerics as __n;
        let n: __n::Numerics = $numerics;
        if n == __n::Numerics::ROBUST {
            type $k = __n::Robust;
            $body
        } else if n == __n::Numerics::NAIVE {
            type $k = __n::Naive;
            $body
        } else if n == __n::Numerics::SUPPORTED[2].1 {
            type $k = __n::NaiveTriangles;
            $body
        } else if n == __n::Numerics::SUPPORTED[3].1 {
            type $k = __n::NaiveSpheres;
            $body
        } else if n == __n::Numerics::SUPPORTED[4].1 {
            type $k = __n::NaiveOffsets;
            $body
        } else if n == __n::Numerics::SUPPORTED[5].1 {
            type $k = __n::NaiveBoxes;
            $body
        } else {
            type $k = __n::Robust;
            $body
        }
    }};
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for (name, n) in Numerics::SUPPORTED {
            assert_eq!(Numerics::from_name(name), Some(n));
            assert_eq!(n.name(), Some(name));
        }
        assert_eq!(Numerics::default(), Numerics::ROBUST);
        assert!(Numerics::from_name("fast").is_none());
    }

    #[test]
    fn dispatch_picks_the_kernel_of_the_configuration() {
        for (_, n) in Numerics::SUPPORTED {
            let got = crate::with_kernel!(n, K => K::NUMERICS);
            assert_eq!(got, n);
        }
    }
}

//! Where an area light's samples go: a stratified pattern, the same in every render.
//!
//! An area light's samples form a grid of `nu x nv` strata over its two parameters (a
//! rectangle's edges; a sphere's cone of directions, see [`super::SphereLight::sample`]).
//! On an axis with one stratum the sample sits in its middle; on an axis with `n > 1` strata
//! sample `i` sits at `(i + xi) / n`, with `xi` in `[0, 1)` from a hash of
//! (the shading point's [key](ray_key), the light's index in the scene, the stratum). The
//! key is a hash of the ray that reached the surface, which is itself a pure function of
//! the pixel and the camera sample: so a pixel's colour never depends on the thread count,
//! the tiles, or the order pixels are rendered in, and two pixels' patterns are unrelated
//! (no banding).

use crate::geom::Ray;
use crate::rng::mix64;

/// The most samples an area light may have along one axis (so at most 64 x 64 = 4096
/// shadow rays per light per shading point).
pub const MAX_SAMPLES_PER_AXIS: u32 = 64;

/// The fixed seed the keys start from.
const SEED: u64 = 0x1319_8a2e_0370_7344;

/// The key of one shading point's light samples: a hash of the bits of the ray that
/// reached the surface (origin and direction).
#[inline]
#[must_use]
pub fn ray_key(ray: &Ray) -> u64 {
    let (o, d) = (ray.origin, ray.dir);
    let a = u64::from(o.x.to_bits()) | u64::from(o.y.to_bits()) << 32;
    let b = u64::from(o.z.to_bits()) | u64::from(d.x.to_bits()) << 32;
    let c = u64::from(d.y.to_bits()) | u64::from(d.z.to_bits()) << 32;
    mix64(mix64(mix64(SEED ^ a) ^ b) ^ c)
}

/// The grid of an area light's samples: `nu x nv` strata (each 1 to
/// [`MAX_SAMPLES_PER_AXIS`], checked by the light's constructor).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Strata {
    /// Strata along the first parameter.
    pub nu: u32,
    /// Strata along the second parameter.
    pub nv: u32,
}

/// The largest f32 below 1.
const BELOW_ONE: f32 = 1.0 - f32::EPSILON / 2.0;

impl Strata {
    /// The number of samples, `nu * nv`.
    #[inline]
    #[must_use]
    pub fn count(self) -> u32 {
        self.nu * self.nv
    }

    /// The point in `[0, 1)^2` of stratum `(i, j)` (`i < nu`, `j < nv`) for the shading
    /// point of `key` and the light of index `light`.
    #[inline]
    #[must_use]
    pub fn point(self, key: u64, light: u32, i: u32, j: u32) -> (f32, f32) {
        let h = mix64(key ^ mix64(u64::from(light) << 32 | u64::from(j) << 16 | u64::from(i)));
        let unit = |bits: u64| (bits & 0xff_ffff) as f32 / (1u64 << 24) as f32;
        let axis = |k: u32, n: u32, xi: f32| {
            if n == 1 {
                0.5
            } else {
                ((k as f32 + xi) / n as f32).min(BELOW_ONE)
            }
        };
        (
            axis(i, self.nu, unit(h >> 40)),
            axis(j, self.nv, unit(h >> 16)),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn every_sample_stays_in_its_stratum_and_repeats() {
        let s = Strata { nu: 5, nv: 3 };
        let key = ray_key(&Ray::new(Vec3::new(0.0, 4.0, -10.0), Vec3::Z));
        for j in 0..3 {
            for i in 0..5 {
                let (u, v) = s.point(key, 2, i, j);
                assert_eq!((u, v), s.point(key, 2, i, j), "the same every time");
                assert!(
                    u >= i as f32 / 5.0 && u < (i + 1) as f32 / 5.0,
                    "u {u} of {i}"
                );
                assert!(
                    v >= j as f32 / 3.0 && v < (j + 1) as f32 / 3.0,
                    "v {v} of {j}"
                );
                assert_ne!((u, v), s.point(key, 3, i, j), "another light differs");
                assert_ne!((u, v), s.point(key ^ 1, 2, i, j), "another key differs");
            }
        }
        // One stratum on an axis: its middle, whatever the key.
        assert_eq!(Strata { nu: 1, nv: 1 }.point(key, 0, 0, 0), (0.5, 0.5));
        assert_eq!(Strata { nu: 4, nv: 1 }.point(key, 0, 3, 0).1, 0.5);
        // The largest grid still stays below 1.
        let big = Strata {
            nu: MAX_SAMPLES_PER_AXIS,
            nv: MAX_SAMPLES_PER_AXIS,
        };
        let last = MAX_SAMPLES_PER_AXIS - 1;
        for k in 0..1000u64 {
            let (u, v) = big.point(k, 0, last, last);
            assert!(u < 1.0 && v < 1.0 && u >= last as f32 / 64.0);
        }
    }

    #[test]
    fn jitter_is_spread_over_the_stratum() {
        // The mean of many keys' jitter in one stratum of a 2 x 2 grid is near its middle.
        let s = Strata { nu: 2, nv: 2 };
        let n = 20_000u64;
        let (mut mu, mut mv) = (0.0f64, 0.0f64);
        for k in 0..n {
            let (u, v) = s.point(mix64(k), 7, 1, 0);
            mu += f64::from(u);
            mv += f64::from(v);
        }
        let (mu, mv) = (mu / n as f64, mv / n as f64);
        assert!((mu - 0.75).abs() < 0.005, "{mu}");
        assert!((mv - 0.25).abs() < 0.005, "{mv}");
    }

    #[test]
    fn neighbouring_rays_get_unrelated_keys() {
        let a = Ray::new(Vec3::ZERO, Vec3::new(0.1, 0.2, 1.0).normalize());
        let b = Ray::new(Vec3::ZERO, Vec3::new(0.1, 0.2 + 1e-7, 1.0).normalize());
        let (ka, kb) = (ray_key(&a), ray_key(&b));
        assert_ne!(ka, kb);
        assert!((ka ^ kb).count_ones() > 16, "{ka:x} {kb:x}");
    }
}

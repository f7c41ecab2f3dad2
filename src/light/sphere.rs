//! Sphere lights: a ball of light (centre, radius, colour) seen through `samples x samples`
//! shadow rays per shading point, which gives soft shadows. Not visible to camera rays
//! (as point lights are not): it lights the scene, it does not appear in it.

use super::sampling::{MAX_SAMPLES_PER_AXIS, Strata};
use crate::diagnostic::{Diagnostic, finite, finite_vec, num};
use crate::shade::Color;
use glam::Vec3;
use std::f32::consts::TAU;

/// A sphere light.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphereLight {
    /// Its centre.
    pub center: Vec3,
    /// Its radius (> 0, its square a normal f32).
    pub radius: f32,
    /// Its colour: the light of the whole sphere, shared among its samples.
    pub color: Color,
    /// Samples per axis: `samples x samples` shadow rays per shading point.
    pub samples: u32,
}

/// Refuses a light's samples per axis outside `1..=MAX_SAMPLES_PER_AXIS`.
pub(crate) fn check_samples(arg: &'static str, what: &str, n: u32) -> Result<u32, Diagnostic> {
    if n == 0 {
        return Err(
            Diagnostic::invalid(arg, format!("{what} must be at least 1, found 0"))
                .with_label("expected at least 1 sample per axis"),
        );
    }
    if n > MAX_SAMPLES_PER_AXIS {
        return Err(Diagnostic::invalid(
            arg,
            format!(
                "{what} must be at most {MAX_SAMPLES_PER_AXIS} ({} shadow rays per light \
                 per shading point), found {n}",
                MAX_SAMPLES_PER_AXIS * MAX_SAMPLES_PER_AXIS
            ),
        )
        .with_label(format!("expected 1 to {MAX_SAMPLES_PER_AXIS}")));
    }
    Ok(n)
}

impl SphereLight {
    /// A sphere light, checked in the order of its fields: `center` finite; `radius`
    /// finite, then > 0, then its square a normal f32 (as for sphere objects); `color`
    /// finite; `samples` from 1 to [`MAX_SAMPLES_PER_AXIS`].
    ///
    /// # Errors
    /// Invalid argument, about the first field at fault.
    pub fn try_new(center: Vec3, radius: f32, rgb: Vec3, samples: u32) -> Result<Self, Diagnostic> {
        finite_vec("center", "sphere light center", center)?;
        finite("radius", "sphere light radius", radius)?;
        if radius <= 0.0 {
            return Err(Diagnostic::invalid(
                "radius",
                format!(
                    "sphere light radius must be greater than 0, found {}",
                    num(radius)
                ),
            )
            .with_label("expected a number > 0")
            .with_help("for light from a single point, write a `Point` light"));
        }
        if !(radius * radius).is_normal() {
            return Err(Diagnostic::invalid(
                "radius",
                format!(
                    "sphere light radius {} is outside single precision's range: its square \
                     does not fit in f32 (radii from {:e} to {:e} work)",
                    num(radius),
                    f32::MIN_POSITIVE.sqrt(),
                    f32::MAX.sqrt()
                ),
            )
            .with_label("out of range"));
        }
        let color = Color::try_new("color", "light colour", rgb)?;
        let samples = check_samples("samples", "sphere light samples", samples)?;
        Ok(Self {
            center,
            radius,
            color,
            samples,
        })
    }

    /// Its sample grid.
    #[inline]
    #[must_use]
    pub fn strata(&self) -> Strata {
        Strata {
            nu: self.samples,
            nv: self.samples,
        }
    }

    /// The point of the sphere that sample `u` of the pattern (in `[0, 1)^2`) picks, seen
    /// from the shading point `x`: directions uniform in the solid angle the sphere covers
    /// from `x` (`u.0` picks the angle from the centre's direction, `u.1` the turn about
    /// it), and the point where such a direction first meets the sphere. So the samples
    /// cover exactly the disc the sphere shows `x`, and a floor point's lit fraction is the
    /// fraction of that disc it sees. From inside the sphere the whole sphere is sampled,
    /// uniformly by area. The numerically careful form is pbrt-v4's (`Sphere::Sample`
    /// with a reference point).
    #[must_use]
    pub fn sample(&self, x: Vec3, u: (f32, f32)) -> Vec3 {
        let (c, r) = (self.center, self.radius);
        let phi = TAU * u.1;
        let (sin_phi, cos_phi) = phi.sin_cos();
        let to_center = c - x;
        let d2 = to_center.length_squared();
        if d2 <= r * r || !d2.is_finite() {
            // Inside (or at the surface): uniform over the sphere.
            let z = 1.0 - 2.0 * u.0;
            let rxy = (1.0 - z * z).max(0.0).sqrt();
            return c + Vec3::new(rxy * cos_phi, rxy * sin_phi, z) * r;
        }
        let w = to_center / d2.sqrt();
        let sin2_max = r * r / d2;
        let sin_max = sin2_max.sqrt();
        let cos_max = (1.0 - sin2_max).max(0.0).sqrt();
        // The angle from the centre's direction, cos(theta) uniform in [cos_max, 1]; for
        // small cones by sin^2(theta) directly, which keeps its precision.
        let (cos_t, sin2_t) = if sin2_max < 0.000_685_23 {
            let sin2_t = sin2_max * u.0;
            ((1.0 - sin2_t).sqrt(), sin2_t)
        } else {
            let cos_t = (cos_max - 1.0) * u.0 + 1.0;
            (cos_t, (1.0 - cos_t * cos_t).max(0.0))
        };
        // The angle at the centre between -w and the point met.
        let cos_a = sin2_t / sin_max + cos_t * (1.0 - sin2_t / sin2_max).max(0.0).sqrt();
        let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
        let (a, b) = w.any_orthonormal_pair();
        let n = -w * cos_a + (a * cos_phi + b * sin_phi) * sin_a;
        c + n * r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn bad_fields_are_refused_in_order() {
        let arg = |r: Result<SphereLight, Diagnostic>| r.unwrap_err().arg().map(str::to_owned);
        let nan = Vec3::new(f32::NAN, 0.0, 0.0);
        assert_eq!(
            arg(SphereLight::try_new(nan, -1.0, nan, 0)).as_deref(),
            Some("center")
        );
        for r in [f32::NAN, f32::INFINITY, 0.0, -0.0, -1.0, 1e-30, 1e30] {
            assert_eq!(
                arg(SphereLight::try_new(Vec3::ZERO, r, nan, 0)).as_deref(),
                Some("radius"),
                "{r}"
            );
        }
        assert_eq!(
            arg(SphereLight::try_new(Vec3::ZERO, 1.0, nan, 0)).as_deref(),
            Some("color")
        );
        for n in [0, MAX_SAMPLES_PER_AXIS + 1, u32::MAX] {
            assert_eq!(
                arg(SphereLight::try_new(Vec3::ZERO, 1.0, Vec3::ONE, n)).as_deref(),
                Some("samples")
            );
        }
        assert!(SphereLight::try_new(Vec3::ZERO, 2e-19, Vec3::ONE, 1).is_ok());
        assert!(SphereLight::try_new(Vec3::ZERO, 1.0, Vec3::ONE, MAX_SAMPLES_PER_AXIS).is_ok());
    }

    /// The half-angle of the cone of directions from `x` to `light`'s points, in f64.
    fn cone(light: &SphereLight, x: Vec3) -> f64 {
        let d = (light.center.as_dvec3() - x.as_dvec3()).length();
        (f64::from(light.radius) / d).asin()
    }

    #[test]
    fn samples_lie_on_the_visible_cap_and_fill_its_cone() {
        let mut rng = crate::rng::Rng::seeded(3);
        for (r, d) in [
            (1.0f32, 5.0f32),
            (0.5, 1000.0),
            (2.0, 2.001),
            (1e-3, 10.0),
            (1e4, 3e4),
        ] {
            let light = SphereLight::try_new(Vec3::new(0.0, d, 0.0), r, Vec3::ONE, 8).unwrap();
            let x = Vec3::ZERO;
            let max = cone(&light, x);
            let axis = DVec3::Y;
            let mut widest = 0.0f64;
            for _ in 0..4000 {
                let p = light.sample(x, (rng.f32(), rng.f32()));
                let off = (p.as_dvec3() - light.center.as_dvec3()).length() / f64::from(r);
                assert!((off - 1.0).abs() < 1e-3, "r {r} d {d}: {off}");
                // On the half the shading point sees.
                let facing = (p.as_dvec3() - light.center.as_dvec3()).dot(-axis);
                assert!(facing > -1e-3 * f64::from(r), "r {r} d {d}: the far side");
                let angle = p.as_dvec3().normalize().dot(axis).clamp(-1.0, 1.0).acos();
                assert!(
                    angle <= max * (1.0 + 1e-3) + 1e-6,
                    "r {r} d {d}: {angle} > {max}"
                );
                widest = widest.max(angle);
            }
            assert!(
                widest > 0.95 * max,
                "r {r} d {d}: the cone is not filled, {widest} of {max}"
            );
        }
    }

    #[test]
    fn from_inside_the_whole_sphere_is_sampled() {
        let light = SphereLight::try_new(Vec3::ZERO, 2.0, Vec3::ONE, 4).unwrap();
        let mut rng = crate::rng::Rng::seeded(9);
        let mut mean = Vec3::ZERO;
        for _ in 0..4000 {
            let p = light.sample(Vec3::new(0.1, 0.0, 0.0), (rng.f32(), rng.f32()));
            assert!((p.length() - 2.0).abs() < 1e-4);
            mean += p / 4000.0;
        }
        assert!(mean.length() < 0.15, "{mean}");
    }
}

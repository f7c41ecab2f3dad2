//! The dielectric (glass) shader: Snell's law, the exact Fresnel reflectance of a
//! dielectric, and total internal reflection (issue 12).
//!
//! Glass sits in air (index 1): a ray that meets the surface from the side its normal
//! points to enters the glass, one from the other side leaves it. Closed meshes need their
//! normals pointing out; nested or touching glass objects are not modelled. The reflected
//! part is `F` of what the mirror direction sees, the transmitted part `(1 - F) * tint` of
//! what the refracted direction sees (the tint applies once per crossing, not per length).

use super::Color;
use crate::diagnostic::{Diagnostic, num};
use glam::Vec3;

/// A dielectric: index of refraction and a tint of the light it lets through.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dielectric {
    /// The index of refraction, relative to the air outside: finite and > 0.
    pub ior: f32,
    /// Multiplies the transmitted colour at each crossing.
    pub tint: Color,
}

/// What happens to a ray meeting a dielectric surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scatter {
    /// The Fresnel reflectance `F` in [0, 1] (1: total internal reflection).
    pub reflectance: f32,
    /// The refracted unit direction, unless the reflection is total.
    pub refracted: Option<Vec3>,
    /// Whether the ray enters the glass (meets the side the normal points to).
    pub entering: bool,
}

impl Dielectric {
    /// A dielectric of index `ior` and tint `tint`, checked in that order.
    ///
    /// # Errors
    /// Invalid argument: `ior` not a finite number > 0; a tint channel not finite.
    pub fn try_new(ior: f32, tint: Vec3) -> Result<Self, Diagnostic> {
        if !(ior.is_finite() && ior > 0.0) {
            return Err(Diagnostic::invalid(
                "ior",
                format!(
                    "Dielectric index of refraction must be a finite number > 0, found {}",
                    num(ior)
                ),
            )
            .with_label("expected a finite number > 0")
            .with_help("glass is about 1.5, water 1.33, diamond 2.42"));
        }
        let tint = Color::try_new("tint", "Dielectric tint", tint)?;
        Ok(Self { ior, tint })
    }

    /// Where a ray of unit direction `d` goes at a surface of unit normal `n`.
    #[inline]
    #[must_use]
    pub fn scatter(&self, d: Vec3, n: Vec3) -> Scatter {
        let cos = -d.dot(n);
        let entering = cos > 0.0;
        // eta = n_from / n_to; `nn` faces the incoming ray.
        let (eta, nn, cos_i) = if entering {
            (1.0 / self.ior, n, cos)
        } else {
            (self.ior, -n, -cos)
        };
        let cos_i = cos_i.min(1.0);
        let sin2_t = eta * eta * (1.0 - cos_i * cos_i);
        if sin2_t >= 1.0 {
            return Scatter {
                reflectance: 1.0,
                refracted: None,
                entering,
            };
        }
        let cos_t = (1.0 - sin2_t).sqrt();
        let t = d * eta + nn * (eta * cos_i - cos_t);
        Scatter {
            reflectance: fresnel(cos_i, cos_t, eta),
            refracted: Some(crate::geom::robust::unit_or_zero(t)),
            entering,
        }
    }

    /// The colour of the surface from the reflected and transmitted colours.
    #[inline]
    #[must_use]
    pub fn mix(&self, f: f32, reflected: Color, transmitted: Color) -> Color {
        Color::from_vec(reflected.to_vec() * f + (self.tint * transmitted).to_vec() * (1.0 - f))
    }
}

/// The exact Fresnel reflectance of unpolarised light at a dielectric interface, from the
/// cosines of the incident and transmitted angles and `eta = n_from / n_to`: the mean of
/// the squared s- and p-amplitudes.
#[inline]
#[must_use]
pub fn fresnel(cos_i: f32, cos_t: f32, eta: f32) -> f32 {
    let rs = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let rp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    (0.5 * (rs * rs + rp * rp)).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn glass(ior: f32) -> Dielectric {
        Dielectric::try_new(ior, Vec3::ONE).unwrap()
    }

    #[test]
    fn bad_indices_are_refused_before_the_tint() {
        for bad in [0.0, -1.5, f32::NAN, f32::INFINITY] {
            let e = Dielectric::try_new(bad, Vec3::splat(f32::NAN)).unwrap_err();
            assert_eq!(e.arg(), Some("ior"), "{bad}");
        }
        let e = Dielectric::try_new(1.5, Vec3::new(0.0, f32::NAN, 0.0)).unwrap_err();
        assert_eq!(e.arg(), Some("tint"));
        assert!(Dielectric::try_new(0.5, Vec3::ONE).is_ok());
    }

    #[test]
    fn normal_incidence_reflects_the_textbook_share() {
        for n in [1.0f32, 1.33, 1.5, 2.42, 0.8] {
            let want = ((n - 1.0) / (n + 1.0)).powi(2);
            for (d, normal) in [(Vec3::Z, Vec3::NEG_Z), (Vec3::Z, Vec3::Z)] {
                let s = glass(n).scatter(d, normal);
                assert!((s.reflectance - want).abs() < 1e-6, "n {n}: {s:?}");
                let t = s.refracted.unwrap();
                assert!((t - Vec3::Z).length() < 1e-6, "undeviated: {t}");
            }
        }
    }

    #[test]
    fn snell_holds_and_the_reflection_is_total_beyond_the_critical_angle() {
        let g = glass(1.5);
        let critical = (1.0f32 / 1.5).asin();
        for k in 1..90 {
            let theta = (k as f32).to_radians();
            let d = Vec3::new(theta.sin(), 0.0, theta.cos());
            // Entering from outside (normal towards the ray): never total.
            let s = g.scatter(d, Vec3::NEG_Z);
            assert!(s.entering);
            let t = s.refracted.unwrap();
            assert!(
                (t.x - theta.sin() / 1.5).abs() < 1e-5,
                "Snell at {k} degrees"
            );
            assert!((0.0..=1.0).contains(&s.reflectance));
            // Leaving (the normal points out, along the ray).
            let s = g.scatter(d, Vec3::Z);
            assert!(!s.entering);
            if theta > critical + 1e-4 {
                assert_eq!((s.reflectance, s.refracted), (1.0, None), "{k} degrees");
            } else if theta < critical - 1e-4 {
                let t = s.refracted.unwrap();
                assert!((t.x - theta.sin() * 1.5).abs() < 1e-4, "{k} degrees");
                assert!(s.reflectance < 1.0);
            }
        }
    }

    #[test]
    fn the_mix_stays_in_zero_to_one() {
        let g = Dielectric::try_new(1.5, Vec3::new(1.0, 0.5, 0.2)).unwrap();
        for f in [0.0, 0.04, 0.5, 1.0] {
            let c = g.mix(f, Color::WHITE, Color::WHITE).to_vec();
            assert!(c.max_element() <= 1.0 && c.min_element() >= 0.0);
        }
    }
}

//! Rectangle lights: a parallelogram of light, `corner + s * u + t * v` for `s, t` in
//! `[0, 1]`, seen through `nu x nv` shadow rays per shading point (`nu` along `u`, `nv`
//! along `v`), which gives soft shadows. It shines on both sides, like an array of point
//! lights (POV-Ray's `area_light`), and is not visible to camera rays.

use super::sampling::Strata;
use super::sphere::check_samples;
use crate::diagnostic::{Diagnostic, finite_vec, vec3};
use crate::shade::Color;
use glam::Vec3;

/// A rectangle (parallelogram) light.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RectLight {
    /// One corner.
    pub corner: Vec3,
    /// The first edge from the corner.
    pub u: Vec3,
    /// The second edge from the corner.
    pub v: Vec3,
    /// Its colour: the light of the whole rectangle, shared among its samples.
    pub color: Color,
    /// Samples along `u` and along `v`.
    pub strata: Strata,
}

/// Edges whose angle's sine is below this are parallel: they span no area.
pub const MIN_SINE: f64 = 1e-6;

impl RectLight {
    /// A rectangle light, checked in the order of its fields: `corner`, `u`, `v` finite;
    /// `u` not zero; `v` not zero and not parallel to `u`; `color` finite; each sample count
    /// from 1 to [`super::MAX_SAMPLES_PER_AXIS`].
    ///
    /// # Errors
    /// Invalid argument, about the first field at fault.
    pub fn try_new(
        corner: Vec3,
        u: Vec3,
        v: Vec3,
        rgb: Vec3,
        samples: (u32, u32),
    ) -> Result<Self, Diagnostic> {
        finite_vec("corner", "rectangle light corner", corner)?;
        finite_vec("u", "rectangle light edge u", u)?;
        finite_vec("v", "rectangle light edge v", v)?;
        let (du, dv) = (u.as_dvec3(), v.as_dvec3());
        for (arg, e, name) in [("u", du, "u"), ("v", dv, "v")] {
            if e.length() == 0.0 {
                return Err(Diagnostic::invalid(
                    arg,
                    format!(
                        "rectangle light edge {name} must not be zero, found {}",
                        vec3(e.as_vec3())
                    ),
                )
                .with_label("expected an edge of non-zero length"));
            }
        }
        let sine = du.cross(dv).length() / (du.length() * dv.length());
        if sine < MIN_SINE {
            return Err(Diagnostic::invalid(
                "v",
                format!(
                    "rectangle light edges u {} and v {} are parallel: the light spans no area",
                    vec3(u),
                    vec3(v)
                ),
            )
            .with_label("expected an edge not parallel to `u`")
            .with_help("give `u` and `v` as two sides of the rectangle from `corner`"));
        }
        let color = Color::try_new("color", "light colour", rgb)?;
        check_samples("samples", "rectangle light samples along u", samples.0)?;
        check_samples("samples", "rectangle light samples along v", samples.1)?;
        Ok(Self {
            corner,
            u,
            v,
            color,
            strata: Strata {
                nu: samples.0,
                nv: samples.1,
            },
        })
    }

    /// The point `corner + s * u + t * v` of sample `(s, t)` of the pattern.
    #[inline]
    #[must_use]
    pub fn sample(&self, (s, t): (f32, f32)) -> Vec3 {
        self.corner + self.u * s + self.v * t
    }

    /// Its centre, `corner + u / 2 + v / 2` (where its one sample sits when it has one).
    #[inline]
    #[must_use]
    pub fn center(&self) -> Vec3 {
        self.sample((0.5, 0.5))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::light::MAX_SAMPLES_PER_AXIS;

    fn arg(r: Result<RectLight, Diagnostic>) -> String {
        r.unwrap_err().arg().unwrap().to_owned()
    }

    #[test]
    fn bad_fields_are_refused_in_order() {
        let nan = Vec3::splat(f32::NAN);
        let (x, y) = (Vec3::X, Vec3::Y);
        assert_eq!(
            arg(RectLight::try_new(nan, nan, nan, nan, (0, 0))),
            "corner"
        );
        assert_eq!(
            arg(RectLight::try_new(Vec3::ZERO, nan, nan, nan, (0, 0))),
            "u"
        );
        assert_eq!(
            arg(RectLight::try_new(Vec3::ZERO, x, nan, nan, (0, 0))),
            "v"
        );
        assert_eq!(
            arg(RectLight::try_new(
                Vec3::ZERO,
                Vec3::ZERO,
                Vec3::ZERO,
                nan,
                (0, 0)
            )),
            "u"
        );
        assert_eq!(
            arg(RectLight::try_new(Vec3::ZERO, x, Vec3::ZERO, nan, (0, 0))),
            "v"
        );
        for v in [x * 3.0, -x, Vec3::new(1.0, 1e-9, 0.0)] {
            assert_eq!(
                arg(RectLight::try_new(Vec3::ZERO, x, v, nan, (0, 0))),
                "v",
                "{v}"
            );
        }
        assert_eq!(
            arg(RectLight::try_new(Vec3::ZERO, x, y, nan, (0, 0))),
            "color"
        );
        for s in [(0, 1), (1, 0), (MAX_SAMPLES_PER_AXIS + 1, 1), (1, u32::MAX)] {
            assert_eq!(
                arg(RectLight::try_new(Vec3::ZERO, x, y, Vec3::ONE, s)),
                "samples"
            );
        }
        // Tiny, huge and slanted rectangles are fine.
        for (u, v) in [
            (x * 1e-20, y * 1e-20),
            (x * 1e20, y * 1e20),
            (x, Vec3::new(1.0, 1e-3, 0.0)),
        ] {
            assert!(RectLight::try_new(Vec3::ZERO, u, v, Vec3::ONE, (2, 3)).is_ok());
        }
    }

    #[test]
    fn samples_span_the_parallelogram() {
        let l = RectLight::try_new(Vec3::ONE, Vec3::X * 2.0, Vec3::Z, Vec3::ONE, (2, 2)).unwrap();
        assert_eq!(l.center(), Vec3::new(2.0, 1.0, 1.5));
        assert_eq!(l.sample((0.0, 0.0)), Vec3::ONE);
        assert_eq!(l.sample((1.0, 1.0)), Vec3::new(3.0, 1.0, 2.0));
    }
}

//! The mirror shader: an inner shader mixed with the colour seen along the mirror direction
//! (issue 12; the assignment's "n = infinity corresponds to a perfect mirror").

use super::{Color, ShaderId};
use crate::diagnostic::{Diagnostic, vec3};
use glam::Vec3;

/// `(1 - k) * inner + k * reflected`, per channel, with the reflectance `k` in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mirror {
    /// The shader of the part that is not reflected.
    pub inner: ShaderId,
    /// The share of the reflected colour, per channel, each in [0, 1].
    pub reflectance: Vec3,
}

impl Mirror {
    /// A mirror over `inner` (`None`: left out), checked in the order of its fields: the
    /// inner shader missing, then a reflectance channel that is not a number in [0, 1].
    ///
    /// # Errors
    /// Invalid argument, about `inner` or `reflectance`. Unlike colours, a reflectance is
    /// not clamped: a channel above 1 would add light, one below 0 take it away.
    pub fn try_new(inner: Option<ShaderId>, reflectance: Vec3) -> Result<Self, Diagnostic> {
        let inner = inner.ok_or_else(|| {
            Diagnostic::invalid(
                "inner",
                "Mirror needs an inner shader, but `inner` is missing",
            )
        })?;
        let reflectance = unit_interval("reflectance", "Mirror reflectance", reflectance)?;
        Ok(Self { inner, reflectance })
    }

    /// The colour of the surface: the inner colour and the reflected one mixed per channel.
    /// With both colours in [0, 1] and the reflectance in [0, 1] the mix is in [0, 1] too.
    #[inline]
    #[must_use]
    pub fn mix(&self, inner: Color, reflected: Color) -> Color {
        let k = self.reflectance;
        Color::from_vec(inner.to_vec() * (Vec3::ONE - k) + reflected.to_vec() * k)
    }
}

/// `v` if every channel is a number in [0, 1] (`arg`, `what` for the message).
///
/// # Errors
/// Invalid argument otherwise.
pub(crate) fn unit_interval(arg: &str, what: &str, v: Vec3) -> Result<Vec3, Diagnostic> {
    if v.to_array().iter().all(|x| (0.0..=1.0).contains(x)) {
        Ok(v)
    } else {
        Err(Diagnostic::invalid(
            arg,
            format!(
                "{what} must have every channel from 0 to 1, found {}",
                vec3(v)
            ),
        )
        .with_label("expected channels from 0 to 1"))
    }
}

/// The mirror direction of `d` about the unit normal `n`: `d - 2 (d.n) n` (either side of
/// the surface).
#[inline]
#[must_use]
pub fn reflect(d: Vec3, n: Vec3) -> Vec3 {
    d - n * (2.0 * d.dot(n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_come_in_field_order() {
        let e = Mirror::try_new(None, Vec3::splat(2.0)).unwrap_err();
        assert_eq!(e.arg(), Some("inner"));
        for bad in [
            Vec3::new(1.5, 0.0, 0.0),
            Vec3::new(0.0, -0.1, 0.0),
            Vec3::new(0.0, 0.0, f32::NAN),
            Vec3::new(f32::INFINITY, 0.0, 0.0),
        ] {
            let e = Mirror::try_new(Some(ShaderId(0)), bad).unwrap_err();
            assert_eq!(e.arg(), Some("reflectance"), "{bad}");
        }
        assert!(Mirror::try_new(Some(ShaderId(0)), Vec3::ZERO).is_ok());
        assert!(Mirror::try_new(Some(ShaderId(0)), Vec3::ONE).is_ok());
    }

    #[test]
    fn the_mix_never_leaves_zero_to_one() {
        let mut rng = crate::rng::Rng::seeded(12);
        for _ in 0..10_000 {
            let mut v = || Vec3::new(rng.f32(), rng.f32(), rng.f32());
            let m = Mirror {
                inner: ShaderId(0),
                reflectance: v(),
            };
            let (a, b) = (Color::from_vec(v()), Color::from_vec(v()));
            let c = m.mix(a, b).to_vec();
            let (lo, hi) = (a.to_vec().min(b.to_vec()), a.to_vec().max(b.to_vec()));
            assert!(c.cmpge(lo - 1e-6).all() && c.cmple(hi + 1e-6).all());
            assert!(c.max_element() <= 1.0);
        }
        let full = Mirror {
            inner: ShaderId(0),
            reflectance: Vec3::ONE,
        };
        assert_eq!(full.mix(Color::WHITE, Color::WHITE).to_vec(), Vec3::ONE);
        assert_eq!(full.mix(Color::WHITE, Color::BLACK).to_vec(), Vec3::ZERO);
    }

    #[test]
    fn reflection_keeps_the_tangent_and_flips_the_normal_part() {
        let d = Vec3::new(1.0, -1.0, 0.0).normalize();
        assert!((reflect(d, Vec3::Y) - Vec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-6);
        assert!((reflect(d, Vec3::NEG_Y) - reflect(d, Vec3::Y)).length() < 1e-6);
    }
}

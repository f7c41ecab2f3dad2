//! Colours: three channels in [0, 1], clamped whenever one is made (contracts.md,
//! "Numbers").

use glam::Vec3;
use std::ops::{Add, Mul};

/// An RGB colour whose channels are always in [0, 1].
///
/// Every constructor and every operation clamps, as the original's `Color` did; NaN
/// channels become 0, so no NaN ever reaches a pixel.
#[derive(Debug, Clone, Copy, Default)]
pub struct Color(Vec3);

/// `x` clamped into [0, 1], NaN and -0.0 to +0.0.
///
/// Written as two comparisons, not `x.max(0.0).min(1.0)`: `f32::max` must return the
/// other operand for NaN, which costs a compare and a blend beside each `maxss`/`minss`
/// (a colour operation is three channels of both, several per lit point), and it leaves
/// the sign of `max(-0.0, 0.0)` to the compiler (it gave -0.0 where inlined, +0.0 where
/// not). Here `x > 0.0` is false for NaN and for both zeros, so they become +0.0 and the
/// pair compiles to one `maxss` and one `minss`. Every other input gives what
/// `max`/`min` gave (tested).
#[inline(always)]
fn clamp01(x: f32) -> f32 {
    let x = if x > 0.0 { x } else { 0.0 };
    if x < 1.0 { x } else { 1.0 }
}

impl Color {
    /// Black.
    pub const BLACK: Color = Color(Vec3::ZERO);
    /// White.
    pub const WHITE: Color = Color(Vec3::ONE);

    /// The colour (r, g, b), each channel clamped into [0, 1].
    #[inline]
    #[must_use]
    pub fn new(r: f32, g: f32, b: f32) -> Self {
        Self::from_vec(Vec3::new(r, g, b))
    }

    /// The colour of a vector's components, clamped into [0, 1].
    #[inline]
    #[must_use]
    pub fn from_vec(v: Vec3) -> Self {
        Color(Vec3::new(clamp01(v.x), clamp01(v.y), clamp01(v.z)))
    }

    /// The channels as a vector.
    #[inline]
    #[must_use]
    pub fn to_vec(self) -> Vec3 {
        self.0
    }

    /// Red.
    #[must_use]
    pub fn r(self) -> f32 {
        self.0.x
    }

    /// Green.
    #[must_use]
    pub fn g(self) -> f32 {
        self.0.y
    }

    /// Blue.
    #[must_use]
    pub fn b(self) -> f32 {
        self.0.z
    }

    /// Every channel times `k`, clamped.
    #[inline]
    #[must_use]
    pub fn scale(self, k: f32) -> Self {
        Self::from_vec(self.0 * k)
    }

    /// The spec's colour equality: every channel within EPS.
    #[must_use]
    pub fn approx_eq(self, other: Color) -> bool {
        crate::geom::vec_approx_eq(self.0, other.0)
    }
}

impl Color {
    /// The colour `rgb` of the scene's field `arg` (`what` in messages), whose channels
    /// must be finite (they are clamped into [0, 1]).
    ///
    /// # Errors
    /// Invalid argument if a channel is NaN or infinite.
    pub fn try_new(
        arg: &str,
        what: &str,
        rgb: Vec3,
    ) -> Result<Self, crate::diagnostic::Diagnostic> {
        if rgb.is_finite() {
            Ok(Color::from_vec(rgb))
        } else {
            Err(crate::diagnostic::Diagnostic::invalid(
                arg,
                format!(
                    "{what} must have finite channels, found {}",
                    crate::diagnostic::vec3(rgb)
                ),
            )
            .with_label("expected three finite numbers")
            .with_f32_range_help(rgb.to_array().iter().any(|c| c.is_infinite())))
        }
    }
}

impl From<(f32, f32, f32)> for Color {
    fn from((r, g, b): (f32, f32, f32)) -> Self {
        Color::new(r, g, b)
    }
}

impl From<Color> for (f32, f32, f32) {
    fn from(c: Color) -> Self {
        (c.0.x, c.0.y, c.0.z)
    }
}

impl Add for Color {
    type Output = Color;
    /// Channel-wise sum, clamped.
    #[inline]
    fn add(self, rhs: Color) -> Color {
        Color::from_vec(self.0 + rhs.0)
    }
}

impl Mul for Color {
    type Output = Color;
    /// Channel-wise product (the spec's `*`), clamped.
    #[inline]
    fn mul(self, rhs: Color) -> Color {
        Color::from_vec(self.0 * rhs.0)
    }
}

/// Exact equality of the canonical channels (-0.0 cannot occur after clamping).
impl PartialEq for Color {
    fn eq(&self, other: &Self) -> bool {
        self.0 == other.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_are_clamped_when_made() {
        assert_eq!(Color::new(2.0, -1.0, 0.5), Color::new(1.0, 0.0, 0.5));
        assert_eq!(
            Color::new(f32::NAN, f32::INFINITY, f32::NEG_INFINITY),
            Color::new(0.0, 1.0, 0.0)
        );
        assert_eq!(Color::WHITE + Color::WHITE, Color::WHITE);
        assert_eq!(Color::new(0.5, 0.5, 0.5).scale(4.0), Color::WHITE);
        assert_eq!(
            Color::new(1.0, 0.5, 0.0) * Color::new(0.5, 0.5, 0.5),
            Color::new(0.5, 0.25, 0.0)
        );
    }

    /// The comparisons give what `max(0).min(1)` gives, except that a zero is always +0.0
    /// (`max` may return either zero).
    #[test]
    #[allow(clippy::manual_clamp)]
    fn clamp01_is_max_min_with_positive_zero() {
        let mut xs = vec![
            0.0,
            -0.0,
            f32::NAN,
            -f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            1.0,
            -1.0,
            f32::MIN_POSITIVE,
            -f32::MIN_POSITIVE,
            f32::from_bits(1),
            f32::from_bits(0x8000_0001),
            f32::from_bits(1.0f32.to_bits() - 1),
            f32::from_bits(1.0f32.to_bits() + 1),
            f32::MAX,
            f32::MIN,
        ];
        let mut rng = crate::rng::Rng::seeded(0x2545_f491_4f6c_dd1d);
        xs.extend((0..10_000).map(|_| (rng.f32() - 0.25) * 1.5));
        xs.extend((0..10_000).map(|_| f32::from_bits((rng.u64() >> 32) as u32)));
        for x in xs {
            let got = clamp01(x);
            let want = x.max(0.0).min(1.0);
            if want == 0.0 {
                assert_eq!(got.to_bits(), 0, "{x:e} ({:#x})", x.to_bits());
            } else {
                assert_eq!(got.to_bits(), want.to_bits(), "{x:e} ({:#x})", x.to_bits());
            }
        }
    }

    #[test]
    fn approx_eq_uses_eps() {
        assert!(Color::new(0.5, 0.5, 0.5).approx_eq(Color::new(0.500001, 0.5, 0.5)));
        assert!(!Color::new(0.5, 0.5, 0.5).approx_eq(Color::new(0.51, 0.5, 0.5)));
    }
}

//! The checkerboard shader: two shaders alternating on a grid in UV space (contracts.md,
//! "Checkerboard").

use super::ShaderId;
use crate::diagnostic::Diagnostic;
use crate::diagnostic::num;
use crate::error::ErrorKind;
use crate::geom::robust::is_zero;
use glam::Vec2;

/// Alternates `even` and `odd` on squares of side `scale` in UV space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Checkerboard {
    /// Used where `floor(u/scale) + floor(v/scale)` is even.
    pub even: ShaderId,
    /// Used where it is odd.
    pub odd: ShaderId,
    /// The side of a square; [`Checkerboard::try_new`] makes it finite and greater than EPS.
    pub scale: f32,
}

impl Checkerboard {
    /// A checkerboard of `even` and `odd` (`None`: the scene left it out), checked in the
    /// spec's order: a missing shader, then a scale that is not a finite number >= 0
    /// (invalid), then one too small to draw (unsupported).
    ///
    /// # Errors
    /// The first problem, about `even`, `odd` or `scale`.
    pub fn try_new(
        even: Option<ShaderId>,
        odd: Option<ShaderId>,
        scale: f32,
    ) -> Result<Self, Diagnostic> {
        let even = even.ok_or_else(|| {
            Diagnostic::invalid(
                "even",
                "checkerboard needs two shaders, but `even` is missing",
            )
        })?;
        let odd = odd.ok_or_else(|| {
            Diagnostic::invalid(
                "odd",
                "checkerboard needs two shaders, but `odd` is missing",
            )
        })?;
        if !scale.is_finite() || scale < 0.0 {
            return Err(Diagnostic::invalid(
                "scale",
                format!(
                    "checkerboard scale must be a finite number greater than 1e-5, found {}",
                    num(scale)
                ),
            )
            .with_label("expected a finite number > 1e-5"));
        }
        if is_zero(scale) {
            return Err(Diagnostic::about(
                ErrorKind::Unsupported,
                "scale",
                format!(
                    "checkerboard scale must be greater than 1e-5, found {}",
                    num(scale)
                ),
            )
            .with_label("too small to draw")
            .with_help("squares of side zero cannot be drawn; use a scale such as 1.0"));
        }
        Ok(Self { even, odd, scale })
    }

    /// Whether `uv` lies on an even square: `floor(u/s) + floor(v/s)` is even. `floor`,
    /// not truncation, so the parity is right for negative coordinates too.
    #[inline]
    #[must_use]
    pub fn is_even(&self, uv: Vec2) -> bool {
        let q = in_squares(uv, self.scale);
        let ku = q.x.floor() as i64;
        let kv = q.y.floor() as i64;
        (ku.wrapping_add(kv)) & 1 == 0
    }

    /// The shader to use at `uv`.
    #[inline]
    #[must_use]
    pub fn pick(&self, uv: Vec2) -> ShaderId {
        if self.is_even(uv) {
            self.even
        } else {
            self.odd
        }
    }
}

/// `uv / scale`, bit for bit, without the two divisions for scale 1 (the usual scale, and
/// the benchmark floors'), where the quotient is `uv` itself: two divisions fewer on a
/// floor's path from hit point to shader. (Multiplying by the exact reciprocal of any
/// power of two gives the same bits too, but its test cost more instructions per hit
/// than the divisions on the demo's floor of scale 2, so other scales divide.)
#[inline(always)]
#[must_use]
fn in_squares(uv: Vec2, scale: f32) -> Vec2 {
    if scale == 1.0 { uv } else { uv / scale }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The squares are those of `uv / scale` exactly, bit for bit, for scale 1 (no
    /// division), powers of two and other scales, and coordinates of every size and sign,
    /// zeros, infinities and NaN among them.
    #[test]
    fn squares_are_the_quotients_bit_for_bit() {
        let mut rng = crate::rng::Rng::seeded(0x5eed_c4ec_ce55_0001);
        let mut scales: Vec<f32> = (-17..=127).map(|e| 2f32.powi(e)).collect();
        scales.extend([1e-5, 1.5e-5, 0.1, 0.3, 1.0 / 3.0, 3.0, 10.0, 1e30, f32::MAX]);
        scales.extend([
            f32::from_bits(1.0f32.to_bits() + 1),
            f32::from_bits(253 << 23),
        ]);
        scales.extend([f32::from_bits(254 << 23), f32::from_bits(1 << 23)]);
        scales.extend([
            f32::from_bits(1),
            f32::MIN_POSITIVE,
            1.0 - f32::EPSILON / 2.0,
        ]);
        let mut coords = vec![
            0.0,
            -0.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            f32::MAX,
            -f32::MAX,
            f32::MIN_POSITIVE,
            f32::from_bits(1),
            -f32::from_bits(3),
            0.5,
            -0.5,
            1.0,
            -1.0,
        ];
        for _ in 0..2000 {
            let magnitude = 10f32.powf(rng.range(-40.0, 38.0) as f32);
            let sign = if rng.f32() < 0.5 { -1.0 } else { 1.0 };
            coords.push(sign * magnitude * rng.f32());
        }
        let mut powers = 0;
        for &scale in &scales {
            powers += usize::from(scale.to_bits() & 0x007f_ffff == 0);
            for pair in coords.chunks(2) {
                let uv = Vec2::new(pair[0], pair[pair.len() - 1]);
                let got = in_squares(uv, scale);
                let want = uv / scale;
                for (g, w) in [(got.x, want.x), (got.y, want.y)] {
                    // NaN as NaN (its payload is not the image's business); else the bits.
                    assert!(
                        g.is_nan() && w.is_nan() || g.to_bits() == w.to_bits(),
                        "{uv} / {scale}: {g} vs {w}"
                    );
                }
            }
        }
        assert!(powers > 140 && scales.contains(&1.0), "{powers}");
    }

    /// The error's kind and the argument at fault.
    fn kind_and_arg<T: std::fmt::Debug>(r: Result<T, Diagnostic>) -> (ErrorKind, Option<String>) {
        let e = r.unwrap_err();
        (e.kind().expect("an error"), e.arg().map(str::to_owned))
    }

    #[test]
    fn checkerboard_scale_rules_of_the_spec() {
        let (a, b) = (ShaderId(0), ShaderId(1));
        for s in [-1e-6, -1.0, f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            assert_eq!(
                kind_and_arg(Checkerboard::try_new(Some(a), Some(b), s)),
                (ErrorKind::InvalidArgument, Some("scale".to_owned())),
                "scale {s}"
            );
        }
        for s in [0.0, -0.0, 1e-6] {
            assert_eq!(
                kind_and_arg(Checkerboard::try_new(Some(a), Some(b), s)),
                (ErrorKind::Unsupported, Some("scale".to_owned())),
                "scale {s}"
            );
        }
        assert!(Checkerboard::try_new(Some(a), Some(b), 2e-5).is_ok());
        assert!(Checkerboard::try_new(Some(a), Some(b), 2.0).is_ok());
    }

    #[test]
    fn checkerboard_missing_shader_comes_before_unsupported_scale() {
        let a = ShaderId(0);
        assert_eq!(
            kind_and_arg(Checkerboard::try_new(None, Some(a), 0.0)),
            (ErrorKind::InvalidArgument, Some("even".to_owned()))
        );
        assert_eq!(
            kind_and_arg(Checkerboard::try_new(Some(a), None, 0.0)),
            (ErrorKind::InvalidArgument, Some("odd".to_owned()))
        );
        assert_eq!(
            kind_and_arg(Checkerboard::try_new(None, None, f32::NAN)),
            (ErrorKind::InvalidArgument, Some("even".to_owned()))
        );
    }

    #[test]
    fn parity_uses_floor_for_negative_coordinates() {
        let c = Checkerboard {
            even: ShaderId(0),
            odd: ShaderId(1),
            scale: 1.0,
        };
        assert!(c.is_even(Vec2::new(0.5, 0.5)));
        assert!(!c.is_even(Vec2::new(-0.5, 0.5)));
        assert!(c.is_even(Vec2::new(-0.5, -0.5)));
        assert!(!c.is_even(Vec2::new(1.5, 0.5)));
        let c2 = Checkerboard { scale: 2.0, ..c };
        assert!(c2.is_even(Vec2::new(1.9, 1.9)));
        assert!(!c2.is_even(Vec2::new(2.1, 1.9)));
    }
}

//! The checkerboard shader: two shaders alternating on a grid in UV space (contracts.md,
//! "Checkerboard").

use super::ShaderId;
use glam::Vec2;

/// Alternates `even` and `odd` on squares of side `scale` in UV space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Checkerboard {
    /// Used where `floor(u/scale) + floor(v/scale)` is even.
    pub even: ShaderId,
    /// Used where it is odd.
    pub odd: ShaderId,
    /// The side of a square; the factory guarantees it is finite and greater than EPS.
    pub scale: f32,
}

impl Checkerboard {
    /// Whether `uv` lies on an even square: `floor(u/s) + floor(v/s)` is even. `floor`,
    /// not truncation, so the parity is right for negative coordinates too.
    #[inline]
    #[must_use]
    pub fn is_even(&self, uv: Vec2) -> bool {
        let ku = (uv.x / self.scale).floor() as i64;
        let kv = (uv.y / self.scale).floor() as i64;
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

#[cfg(test)]
mod tests {
    use super::*;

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

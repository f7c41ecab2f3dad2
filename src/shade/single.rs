//! The single-colour shader: always its colour, whatever the light.

use super::Color;

/// A shader that returns one colour everywhere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingleColor {
    /// The colour returned.
    pub color: Color,
}

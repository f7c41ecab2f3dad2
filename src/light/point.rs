//! Point lights: a position and a colour, emitting equally in all directions with no
//! fall-off (contracts.md, "Point light").

use crate::shade::Color;
use glam::Vec3;

/// A point light.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointLight {
    /// Where the light is.
    pub position: Vec3,
    /// Its colour (intensity per channel).
    pub color: Color,
}

impl PointLight {
    /// The light at `position` with `color`.
    #[must_use]
    pub fn new(position: Vec3, color: Color) -> Self {
        Self { position, color }
    }
}

//! Light sources: point lights (the original's one kind) and the area lights, spheres and
//! rectangles, whose stratified samples give soft shadows (README, "Lights").

pub(crate) mod point;
pub(crate) mod rect;
pub mod sampling;
pub(crate) mod sphere;

pub use point::PointLight;
pub use rect::RectLight;
pub use sampling::{MAX_SAMPLES_PER_AXIS, Strata};
pub use sphere::SphereLight;

use crate::shade::Color;
use glam::Vec3;

/// A light source of the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Light {
    /// A point light.
    Point(PointLight),
    /// A sphere light.
    Sphere(SphereLight),
    /// A rectangle light.
    Rect(RectLight),
}

impl Light {
    /// The point shadow rays are aimed at for a point light; an area light's centre.
    #[must_use]
    pub fn position(&self) -> Vec3 {
        match self {
            Light::Point(p) => p.position,
            Light::Sphere(s) => s.center,
            Light::Rect(r) => r.center(),
        }
    }

    /// The light's colour (an area light's whole light, shared among its samples).
    #[must_use]
    pub fn color(&self) -> Color {
        match self {
            Light::Point(p) => p.color,
            Light::Sphere(s) => s.color,
            Light::Rect(r) => r.color,
        }
    }

    /// An area light's sample grid; `None` for a point light.
    #[inline]
    #[must_use]
    pub fn strata(&self) -> Option<Strata> {
        match self {
            Light::Point(_) => None,
            Light::Sphere(s) => Some(s.strata()),
            Light::Rect(r) => Some(r.strata),
        }
    }

    /// The most shadow rays the light costs one shading point: 1 for a point light, the
    /// number of samples for an area light.
    #[must_use]
    pub fn shadow_rays(&self) -> u32 {
        self.strata().map_or(1, Strata::count)
    }

    /// The point of sample `u` (in `[0, 1)^2`) of an area light seen from `x`; a point
    /// light's position.
    #[inline]
    #[must_use]
    pub fn sample(&self, x: Vec3, u: (f32, f32)) -> Vec3 {
        match self {
            Light::Point(p) => p.position,
            Light::Sphere(s) => s.sample(x, u),
            Light::Rect(r) => r.sample(u),
        }
    }

    /// The kind's name as the scene writes it.
    #[must_use]
    pub fn kind_name(&self) -> &'static str {
        match self {
            Light::Point(_) => "Point",
            Light::Sphere(_) => "Sphere",
            Light::Rect(_) => "Rect",
        }
    }
}

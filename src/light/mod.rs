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

/// What a scene's area lights cost, for `ronray validate`'s summary: `"1 sphere, 1 rect: up
/// to 61 shadow rays per shaded hit"`; `None` when every light is a point light (whose one
/// shadow ray each the summary does not spell out).
#[must_use]
pub fn describe_area_lights(lights: &[Light]) -> Option<String> {
    let count = |kind: &str| lights.iter().filter(|l| l.kind_name() == kind).count();
    let (spheres, rects) = (count("Sphere"), count("Rect"));
    if spheres + rects == 0 {
        return None;
    }
    let mut parts = Vec::new();
    if count("Point") > 0 {
        parts.push(format!("{} point", count("Point")));
    }
    if spheres > 0 {
        parts.push(format!("{spheres} sphere"));
    }
    if rects > 0 {
        parts.push(format!("{rects} rect"));
    }
    let rays: u64 = lights.iter().map(|l| u64::from(l.shadow_rays())).sum();
    Some(format!(
        "{}: up to {rays} shadow rays per shaded hit",
        parts.join(", ")
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn area_lights_are_described_with_their_shadow_rays() {
        let point = Light::Point(PointLight::new(Vec3::ZERO, Color::WHITE));
        assert_eq!(describe_area_lights(&[point, point]), None);
        let sphere = Light::Sphere(SphereLight::try_new(Vec3::ZERO, 1.0, Vec3::ONE, 6).unwrap());
        let rect = Light::Rect(
            RectLight::try_new(Vec3::ZERO, Vec3::X, Vec3::Z, Vec3::ONE, (6, 5)).unwrap(),
        );
        assert_eq!(
            describe_area_lights(&[point, sphere, rect]).as_deref(),
            Some("1 point, 1 sphere, 1 rect: up to 67 shadow rays per shaded hit")
        );
        assert_eq!(
            point.shadow_rays() + sphere.shadow_rays() + rect.shadow_rays(),
            67
        );
    }
}

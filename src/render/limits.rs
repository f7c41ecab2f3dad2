//! Resource caps: a farm that renders scenes it did not write refuses, before rendering,
//! a scene that would take more than it allows (`--max-pixels`, `--max-rays`,
//! `--max-triangles`).

use super::Region;
use crate::geom::Shape;
use crate::scene::Scene;

/// The most a render may take; `None` is no limit.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Limits {
    /// Pixels rendered (those of the region, with a tile or region).
    pub max_pixels: Option<u64>,
    /// Camera rays cast: pixels rendered times samples per pixel. (An upper bound of every
    /// ray, shadow rays included, needs an effect plan, which ronray does not have yet.)
    pub max_rays: Option<u64>,
    /// Triangles in the scene, single ones and those of meshes.
    pub max_triangles: Option<u64>,
}

/// What a render of a region of a scene would take.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cost {
    /// Pixels rendered.
    pub pixels: u64,
    /// Camera rays: pixels times `samples^2` (with adaptive supersampling, times the
    /// most it may cast, `(samples * 2^depth + 1)^2`).
    pub rays: u64,
    /// Triangles in the scene.
    pub triangles: u64,
}

impl Cost {
    /// The cost of rendering `region` of `scene`.
    #[must_use]
    pub fn of(scene: &Scene, region: Region) -> Self {
        let pixels = region.pixels();
        let img = &scene.image;
        // Adaptive supersampling traces at most every corner of its finest grid.
        let per_pixel = match img.adaptive {
            Some(a) => (u64::from(a.finest(img.samples)) + 1).pow(2),
            None => u64::from(img.samples).pow(2),
        };
        let triangles = scene
            .objects
            .iter()
            .map(|o| match &o.shape {
                Shape::Triangle(_) => 1,
                Shape::Mesh(m) => m.len() as u64,
                Shape::Instance(i) => i.prototype.mesh.len() as u64,
                Shape::Plane(_) | Shape::Sphere(_) => 0,
            })
            .sum();
        Self {
            pixels,
            rays: pixels.saturating_mul(per_pixel),
            triangles,
        }
    }
}

impl Limits {
    /// Checks `cost` against every limit.
    ///
    /// # Errors
    /// One sentence per limit broken, saying what the scene asks for and what is allowed.
    pub fn check(&self, cost: &Cost, samples: u32) -> Result<(), Vec<String>> {
        let mut broken = Vec::new();
        if let Some(max) = self.max_pixels
            && cost.pixels > max
        {
            broken.push(format!(
                "the render has {} pixels, more than --max-pixels {max} allows",
                cost.pixels
            ));
        }
        if let Some(max) = self.max_rays
            && cost.rays > max
        {
            let grid = cost.pixels.saturating_mul(u64::from(samples).pow(2));
            broken.push(if cost.rays == grid {
                format!(
                    "the render casts {} camera rays ({} pixels x {samples} x {samples} samples), \
                     more than --max-rays {max} allows",
                    cost.rays, cost.pixels
                )
            } else {
                format!(
                    "the render may cast {} camera rays ({} pixels x up to {} rays each, with \
                     adaptive supersampling), more than --max-rays {max} allows",
                    cost.rays,
                    cost.pixels,
                    cost.rays / cost.pixels.max(1)
                )
            });
        }
        if let Some(max) = self.max_triangles
            && cost.triangles > max
        {
            broken.push(format!(
                "the scene has {} triangles, more than --max-triangles {max} allows",
                cost.triangles
            ));
        }
        if broken.is_empty() {
            Ok(())
        } else {
            Err(broken)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_limit_is_checked_and_named() {
        let cost = Cost {
            pixels: 100,
            rays: 900,
            triangles: 12,
        };
        assert!(Limits::default().check(&cost, 3).is_ok());
        let at = Limits {
            max_pixels: Some(100),
            max_rays: Some(900),
            max_triangles: Some(12),
        };
        assert!(at.check(&cost, 3).is_ok());
        let below = Limits {
            max_pixels: Some(99),
            max_rays: Some(899),
            max_triangles: Some(11),
        };
        let broken = below.check(&cost, 3).unwrap_err();
        assert_eq!(broken.len(), 3);
        assert!(broken[0].contains("--max-pixels 99"));
        assert!(broken[1].contains("100 pixels x 3 x 3 samples"));
        assert!(broken[2].contains("12 triangles"));
    }
}

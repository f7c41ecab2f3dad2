//! Tracing: the colour of one pixel, a pure function of the scene and the pixel.
//!
//! A camera ray finds its nearest hit; only then is the surface record built, with a UV
//! only if the hit object's shader reads one. Shadow rays are cast only when a shader asks
//! (Phong, for lights in front of the surface), leave the surface through
//! [`offset_ray_origin`], and stop at the first blocker.

use super::sampler::Sampler;
use super::stats::RayCounts;
use crate::accel::{Accel, Scratch};
use crate::geom::numerics::Kernel;
use crate::geom::robust::{EPS, offset_ray_origin};
use crate::geom::{Ray, Shape, SurfaceHit};
use crate::scene::Scene;
use crate::shade::{Color, LightVisibility};
use glam::Vec3;

/// Traces rays through a built scene, with the numerical methods of kernel `K`.
#[derive(Debug)]
pub struct Tracer<'a, K: Kernel> {
    scene: &'a Scene,
    accel: &'a Accel,
    sampler: Sampler,
    adaptive: Option<super::Adaptive>,
    kernel: std::marker::PhantomData<K>,
}

/// Camera rays count hits at any positive distance. (contracts.md says t >= EPS, which
/// assumes a scale: a scene 1e-6 across would vanish. A camera ray starts at the eye, not
/// on a surface, so there is nothing to step past; the reference scene has nothing within
/// EPS of its eye and renders the same.)
pub const T_MIN_PRIMARY: f32 = f32::MIN_POSITIVE;

impl<'a, K: Kernel> Tracer<'a, K> {
    /// A tracer for `scene` with its acceleration structure.
    #[must_use]
    pub fn new(scene: &'a Scene, accel: &'a Accel) -> Self {
        let img = &scene.image;
        Self {
            scene,
            accel,
            // Adaptive sampling reads the corners of its finest grid.
            sampler: Sampler::new(
                img.width,
                img.height,
                img.adaptive.map_or(img.samples, |a| a.finest(img.samples)),
                img.pattern,
            ),
            adaptive: img.adaptive,
            kernel: std::marker::PhantomData,
        }
    }

    /// The mean colour of pixel `(px, py)` over its samples (not yet quantised).
    #[inline]
    pub fn pixel(&self, px: u32, py: u32, counts: &mut RayCounts, scratch: &mut Scratch) -> Vec3 {
        if let Some(a) = &self.adaptive {
            let samples = self.scene.image.samples;
            return super::adaptive::pixel(&self.sampler, samples, a, px, py, |x, y| {
                let ray = self.scene.camera.ray(x, y);
                self.trace(&ray, counts, scratch).to_vec()
            });
        }
        let mut sum = Vec3::ZERO;
        for (x, y) in self.sampler.points(px, py) {
            let ray = self.scene.camera.ray(x, y);
            sum += self.trace(&ray, counts, scratch).to_vec();
        }
        sum / self.sampler.per_pixel() as f32
    }

    /// The colour seen along a camera ray.
    #[inline]
    pub fn trace(&self, ray: &Ray, counts: &mut RayCounts, scratch: &mut Scratch) -> Color {
        counts.primary += 1;
        let objects = &self.scene.objects;
        let Some(isect) =
            self.accel
                .intersect::<K>(objects, ray, T_MIN_PRIMARY, f32::INFINITY, scratch)
        else {
            return self.scene.background;
        };
        counts.primary_hits += 1;
        let object = &objects[isect.object as usize];
        let needs = self.scene.shaders.needs(object.shader);
        let hit = object.shape.surface(&isect, ray, needs.uv);
        let on_triangle = matches!(
            object.shape,
            Shape::Triangle(_) | Shape::Mesh(_) | Shape::Instance(_)
        );
        let mut shadows = ShadowRays {
            tracer: self,
            counts,
            scratch,
            on_triangle,
            ray,
        };
        self.scene.shaders.shade(
            object.shader,
            &hit,
            ray.dir,
            &self.scene.lights,
            &mut shadows,
        )
    }
}

/// Casts shadow rays for the shaders, counting them.
struct ShadowRays<'t, 'a, K: Kernel> {
    tracer: &'t Tracer<'a, K>,
    counts: &'t mut RayCounts,
    scratch: &'t mut Scratch,
    on_triangle: bool,
    /// The ray that reached the surface: its bits key the area lights' samples.
    ray: &'t Ray,
}

/// The original's shadow-ray offset: triangle hit points moved 1e-4 along the normal.
pub const NAIVE_TRIANGLE_OFFSET: f32 = 1e-4;

impl<K: Kernel> LightVisibility for ShadowRays<'_, '_, K> {
    #[inline]
    fn sample_key(&self) -> u64 {
        crate::light::sampling::ray_key(self.ray)
    }

    #[inline]
    fn is_visible(&mut self, hit: &SurfaceHit, normal: Vec3, light_position: Vec3) -> bool {
        self.counts.shadow += 1;
        let (origin, t_min) = if K::NUMERICS.error_bound_offsets {
            // From an origin pushed past the hit point's error bound no re-hit of the
            // source surface is possible at t > 0, so any positive distance counts.
            // (On a smooth-shaded mesh, from the point lifted off the facet: see
            // `geom::vertex_attrs`.)
            let (point, point_error) = hit.shadow_origin(light_position);
            let w = light_position - point;
            let origin = offset_ray_origin(point, point_error, normal, w);
            (origin, f32::MIN_POSITIVE)
        } else if self.on_triangle {
            // The original: the normal as the triangle defines it, not flipped to the light.
            let (point, _) = hit.shadow_origin(light_position);
            (point + hit.normal * NAIVE_TRIANGLE_OFFSET, EPS)
        } else {
            (hit.point, EPS)
        };
        let to_light = light_position - origin;
        let distance = crate::geom::robust::length(to_light);
        if distance.is_nan() || distance <= 0.0 {
            return true;
        }
        let ray = Ray::new(origin, to_light / distance);
        let objects = &self.tracer.scene.objects;
        let blocked = self
            .tracer
            .accel
            .occluded::<K>(objects, &ray, t_min, distance, self.scratch);
        if blocked {
            self.counts.shadow_blocked += 1;
        }
        !blocked
    }
}

//! Tracing: the colour of one pixel, a pure function of the scene and the pixel.
//!
//! A camera ray finds its nearest hit; only then is the surface record built, with a UV
//! only if the hit object's shader reads one. Shadow rays are cast only when a shader asks
//! (Phong, for lights in front of the surface), leave the surface through
//! [`offset_ray_origin`], and stop at the first blocker.
//!
//! The tracer is compiled for the [`Effects`] the scene's effect plan calls for
//! ([`super::effects`]; [`super::render`] picks it): secondary rays (mirrors, glass) exist
//! only in a tracer with `SECONDARY`, so a scene without mirrors or glass runs one with no
//! generation count and no medium to track; area lights only with `AREA_LIGHTS`; shading
//! normals and shadow lifts only with smooth shading. A spawned ray is one generation deeper than the ray that hit (camera
//! rays are generation 0); one beyond the scene's ray depth is black and not cast.
//!
//! Spheres are seen only from outside (contracts.md), except refractive ones: a ray that
//! refracted into such a sphere (or a camera inside one) is inside it, and finds its way
//! out through the sphere's far side. Glass is modelled in air: entering or leaving is read
//! from the side of the surface's normal, so nested or touching glass objects are not.

use super::effects::{All, Effects, PlannedKernel};
use super::sampler::Sampler;
use super::stats::RayCounts;
use crate::accel::{Accel, Scratch};
use crate::geom::numerics::Kernel;
use crate::geom::robust::{EPS, offset_ray_origin};
use crate::geom::{Intersection, Ray, Shading, Shape, SurfaceHit};
use crate::scene::Scene;
use crate::shade::{Color, LightVisibility, Spawn};
use glam::{Vec2, Vec3};

/// The ray depth of the original: its `Trace.spawn` returned black beyond generation 4.
pub const DEFAULT_RAY_DEPTH: u32 = 4;

/// The deepest ray depth a scene may ask for: shading recurses once per generation, and a
/// glass object doubles the rays with each one.
pub const MAX_RAY_DEPTH: u32 = 32;

/// The scene's `image.ray_depth`, checked.
///
/// # Errors
/// Unsupported, about `ray_depth`, above [`MAX_RAY_DEPTH`].
pub fn check_ray_depth(depth: u32) -> Result<u32, crate::diagnostic::Diagnostic> {
    if depth > MAX_RAY_DEPTH {
        return Err(crate::diagnostic::Diagnostic::about(
            crate::error::ErrorKind::Unsupported,
            "ray_depth",
            format!("the ray depth must be at most {MAX_RAY_DEPTH}, found {depth}"),
        )
        .with_label(format!("more than {MAX_RAY_DEPTH}"))
        .with_help(
            "each generation of mirror and glass rays is traced recursively; 4 is the \
             original's depth",
        ));
    }
    Ok(depth)
}

/// Traces rays through a built scene, with the numerical methods of kernel `K` and the
/// code of effects `E` (by default all of them: a tracer for any scene).
#[derive(Debug)]
pub struct Tracer<'a, K: Kernel, E: Effects = All> {
    scene: &'a Scene,
    accel: &'a Accel,
    sampler: Sampler,
    adaptive: Option<super::Adaptive>,
    /// The deepest generation traced.
    ray_depth: u32,
    /// The refractive sphere the camera is inside, if any.
    eye_inside: Option<u32>,
    kernel: std::marker::PhantomData<(K, E)>,
}

/// Camera rays count hits at any positive distance. (contracts.md says t >= EPS, which
/// assumes a scale: a scene 1e-6 across would vanish. A camera ray starts at the eye, not
/// on a surface, so there is nothing to step past; the reference scene has nothing within
/// EPS of its eye and renders the same.)
pub const T_MIN_PRIMARY: f32 = f32::MIN_POSITIVE;

/// Where a ray is in the tree of rays of one camera ray.
#[derive(Debug, Clone, Copy)]
struct RayState {
    /// Camera rays are 0; each spawned ray one more than its parent.
    generation: u32,
    /// The refractive sphere (object index) the ray travels inside, if any.
    inside: Option<u32>,
}

impl<'a, K: Kernel, E: Effects> Tracer<'a, K, E> {
    /// A tracer for `scene` with its acceleration structure.
    ///
    /// # Panics
    /// If the scene calls for an effect `E` lacks (it would render mirrors and glass
    /// black, miss area lights or shade smooth meshes flat): use [`super::render`], which
    /// picks the tracer, or the default, [`All`].
    #[must_use]
    pub fn new(scene: &'a Scene, accel: &'a Accel) -> Self {
        assert!(
            E::covers(scene.plan.tracer()),
            "the scene calls for effects {:?}, the tracer has {:?}",
            scene.plan.tracer(),
            E::flags()
        );
        let img = &scene.image;
        let eye = scene.camera.position();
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
            ray_depth: scene.ray_depth,
            eye_inside: if E::SECONDARY {
                refractive_sphere_around(scene, eye)
            } else {
                None
            },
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
        // The samples in the order of `Sampler::points` (rows outer), as plain loops: the
        // iterator's `flat_map` cost more per pixel than the camera ray.
        let n = self.sampler.per_axis();
        if n == 1 && !self.sampler.is_jittered() {
            // One sample at a fixed place (the benchmarks' setting): the loop's sum and
            // mean, `(0 + c) / 1`, with no loop and no jitter set up around it.
            let (x, y) = self.sampler.fixed_point(px, py, 0, 0);
            let ray = self.scene.camera.ray(x, y);
            return (Vec3::ZERO + self.trace(&ray, counts, scratch).to_vec()) / 1.0;
        }
        let mut sum = Vec3::ZERO;
        for j in 0..n {
            for i in 0..n {
                let (x, y) = self.sampler.point(px, py, i, j);
                let ray = self.scene.camera.ray(x, y);
                sum += self.trace(&ray, counts, scratch).to_vec();
            }
        }
        sum / self.sampler.per_pixel() as f32
    }

    /// The colour seen along a camera ray.
    #[inline]
    pub fn trace(&self, ray: &Ray, counts: &mut RayCounts, scratch: &mut Scratch) -> Color {
        counts.primary += 1;
        let camera = RayState {
            generation: 0,
            inside: self.eye_inside,
        };
        let Some(isect) = self.nearest(ray, T_MIN_PRIMARY, camera.inside, scratch) else {
            return self.scene.background;
        };
        counts.primary_hits += 1;
        self.shade(&isect, ray, camera, counts, scratch)
    }

    /// The nearest hit along `ray` beyond `t_min`; inside a refractive sphere, its far
    /// side if nothing inside is nearer.
    #[inline(always)]
    fn nearest(
        &self,
        ray: &Ray,
        t_min: f32,
        inside: Option<u32>,
        scratch: &mut Scratch,
    ) -> Option<Intersection> {
        let objects = &self.scene.objects;
        let exit = if E::SECONDARY {
            inside.and_then(|i| match &objects[i as usize].shape {
                Shape::Sphere(s) => s.exit(ray, t_min).map(|t| Intersection {
                    t,
                    object: i,
                    triangle: 0,
                    bary: Vec2::ZERO,
                }),
                _ => None,
            })
        } else {
            None
        };
        let t_max = exit.map_or(f32::INFINITY, |e| e.t);
        self.accel
            .intersect::<PlannedKernel<K, E>>(objects, ray, t_min, t_max, scratch)
            .or(exit)
    }

    /// The colour at hit `isect` of `ray`.
    #[inline(always)]
    fn shade(
        &self,
        isect: &Intersection,
        ray: &Ray,
        state: RayState,
        counts: &mut RayCounts,
        scratch: &mut Scratch,
    ) -> Color {
        let objects = &self.scene.objects;
        let object = &objects[isect.object as usize];
        let needs = self.scene.shaders.needs(object.shader);
        let hit = object.shape.surface::<E::Shading>(isect, ray, needs.uv);
        let mut rays = Rays {
            tracer: self,
            counts,
            scratch,
            object: isect.object,
            on_triangle: matches!(
                object.shape,
                Shape::Triangle(_) | Shape::Mesh(_) | Shape::Instance(_)
            ),
            state,
            ray,
        };
        self.scene
            .shaders
            .shade(object.shader, &hit, ray.dir, &self.scene.lights, &mut rays)
    }
}

/// The origin and the least distance of a reflection or refraction ray leaving `hit` along
/// `dir`, with the numerics of kernel `K`: robust, past the hit point's error bound on the
/// side the ray leaves to (the surface cannot be hit again at t > 0, at any scale); naive,
/// the hit point itself and the original's `t >= EPS`.
#[inline]
#[must_use]
pub fn secondary_origin<K: Kernel>(hit: &SurfaceHit<impl Shading>, dir: Vec3) -> (Vec3, f32) {
    if K::NUMERICS.error_bound_offsets {
        let origin = offset_ray_origin(hit.point, hit.point_error, hit.normal, dir);
        (origin, f32::MIN_POSITIVE)
    } else {
        (hit.point, EPS)
    }
}

/// The first refractive sphere that holds `p` strictly inside.
fn refractive_sphere_around(scene: &Scene, p: Vec3) -> Option<u32> {
    scene
        .objects
        .iter()
        .enumerate()
        .find_map(|(i, o)| match &o.shape {
            Shape::Sphere(s)
                if scene.shaders.needs(o.shader).refractions > 0
                    && (p - s.center()).length() < s.radius() =>
            {
                u32::try_from(i).ok()
            }
            _ => None,
        })
}

/// Casts the shadow and secondary rays of the shaders at one hit, counting them.
struct Rays<'t, 'a, K: Kernel, E: Effects> {
    tracer: &'t Tracer<'a, K, E>,
    counts: &'t mut RayCounts,
    scratch: &'t mut Scratch,
    /// The object hit.
    object: u32,
    /// Whether it is a triangle (the naive shadow offset moves along its normal).
    on_triangle: bool,
    state: RayState,
    /// The ray that reached the surface: its bits key the area lights' samples.
    ray: &'t Ray,
}

/// The original's shadow-ray offset: triangle hit points moved 1e-4 along the normal.
pub const NAIVE_TRIANGLE_OFFSET: f32 = 1e-4;

impl<K: Kernel, E: Effects> LightVisibility<E::Shading> for Rays<'_, '_, K, E> {
    const AREA_LIGHTS: bool = E::AREA_LIGHTS;

    #[inline]
    fn sample_key(&self) -> u64 {
        crate::light::sampling::ray_key(self.ray)
    }

    #[inline]
    fn is_visible(
        &mut self,
        hit: &SurfaceHit<E::Shading>,
        normal: Vec3,
        light_position: Vec3,
    ) -> bool {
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
        let blocked = self.tracer.accel.occluded::<PlannedKernel<K, E>>(
            objects,
            &ray,
            t_min,
            distance,
            self.scratch,
        );
        if blocked {
            self.counts.shadow_blocked += 1;
        }
        !blocked
    }

    #[inline]
    fn spawn(&mut self, hit: &SurfaceHit<E::Shading>, dir: Vec3, kind: Spawn) -> Color {
        if !E::SECONDARY {
            return Color::BLACK;
        }
        let generation = self.state.generation + 1;
        if generation > self.tracer.ray_depth {
            return Color::BLACK;
        }
        let is_sphere = matches!(
            self.tracer.scene.objects[self.object as usize].shape,
            Shape::Sphere(_)
        );
        let inside = match kind {
            Spawn::Reflection => {
                self.counts.reflection += 1;
                self.state.inside
            }
            Spawn::Refraction { entering } => {
                self.counts.refraction += 1;
                (entering && is_sphere).then_some(self.object)
            }
        };
        let (origin, t_min) = secondary_origin::<K>(hit, dir);
        let ray = Ray::new(origin, dir);
        let state = RayState { generation, inside };
        match self.tracer.nearest(&ray, t_min, inside, self.scratch) {
            Some(isect) => self
                .tracer
                .shade(&isect, &ray, state, self.counts, self.scratch),
            None => self.tracer.scene.background,
        }
    }
}

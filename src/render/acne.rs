//! Shadow acne, counted: camera samples that lose a light to the very surface they lie on.
//!
//! The numerics suite (`tests/numerics.rs`) asserts that the robust methods show none, and
//! `ronray cost` reports the count for each numerical method (README, "What accuracy
//! costs in time"). A sample is *dark* when the render shows it darker, by more than one
//! 8-bit step, than the same sample with every light visible; a dark sample is *acne* when
//! the shadow ray to some light it lost, cast again with the robust origin offset and
//! stepping past every hit on the sample's own surface (its triangle, sphere or plane),
//! meets nothing else: the light should have reached it.

use super::sampler::Sampler;
use super::stats::RayCounts;
use super::tracer::Tracer;
use crate::accel::{Accel, Scratch, SplitMethod};
use crate::geom::numerics::{Kernel, Numerics, Robust};
use crate::geom::robust::{next_float_up, offset_ray_origin};
use crate::geom::{Ray, Shading, Smooth, SurfaceHit, Triangle};
use crate::scene::Scene;
use crate::shade::{Color, LightVisibility};
use glam::Vec3;
use rayon::prelude::*;

/// Every light reaches every point.
struct NoShadows;

impl<S: Shading> LightVisibility<S> for NoShadows {
    fn is_visible(&mut self, _: &SurfaceHit<S>, _: Vec3, _: Vec3) -> bool {
        true
    }
}

/// The colour along a camera ray with every light visible, and the object hit.
pub fn trace_unshadowed<K: Kernel>(
    scene: &Scene,
    accel: &Accel,
    ray: &Ray,
    scratch: &mut Scratch,
) -> (Color, Option<u32>) {
    let Some(isect) = accel.intersect::<K>(&scene.objects, ray, 1e-5, f32::INFINITY, scratch)
    else {
        return (scene.background, None);
    };
    let object = &scene.objects[isect.object as usize];
    // The record the renderer's tracer (every effect) builds.
    let hit = object.shape.surface::<Smooth>(&isect, ray, true);
    let c = scene
        .shaders
        .shade(object.shader, &hit, ray.dir, &scene.lights, &mut NoShadows);
    (c, Some(isect.object))
}

/// A camera sample that a render showed darker than the same sample without shadows, and
/// whether anything but its own surface lies between it and a light.
#[derive(Debug, Clone, Copy)]
pub struct DarkSample {
    /// Film x (0..1).
    pub x: f32,
    /// Film y (0..1).
    pub y: f32,
    /// Nothing but the surface the sample lies on blocks some light it lost: acne.
    pub acne: bool,
}

/// Every camera sample (the `samples x samples` grid of the scene's pattern) that the
/// render with kernel `K` (the renderer's own tracer) shows darker by more than one 8-bit
/// step than the same sample with every light visible, judged as the module says.
#[must_use]
pub fn dark_samples<K: Kernel>(scene: &Scene, accel: &Accel) -> Vec<DarkSample> {
    let img = &scene.image;
    let sampler = Sampler::new(img.width, img.height, img.samples, img.pattern);
    let tracer = Tracer::<K>::new(scene, accel);
    (0..img.height)
        .into_par_iter()
        .flat_map_iter(|py| {
            let mut counts = RayCounts::default();
            let mut scratch = Scratch::default();
            let mut dark = Vec::new();
            for px in 0..img.width {
                for (x, y) in sampler.points(px, py) {
                    let ray = scene.camera.ray(x, y);
                    let shadowed = tracer.trace(&ray, &mut counts, &mut scratch).to_vec();
                    let (free, _) = trace_unshadowed::<K>(scene, accel, &ray, &mut scratch);
                    if (free.to_vec() - shadowed).max_element() > 1.0 / 255.0 {
                        let acne = only_self_blocks::<K>(scene, accel, &ray, &mut scratch);
                        dark.push(DarkSample { x, y, acne });
                    }
                }
            }
            dark
        })
        .collect()
}

/// Whether some light in front of the surface hit by `ray` is blocked by nothing but that
/// surface (its own triangle, sphere or plane).
#[must_use]
pub fn only_self_blocks<K: Kernel>(
    scene: &Scene,
    accel: &Accel,
    ray: &Ray,
    scratch: &mut Scratch,
) -> bool {
    let objects = &scene.objects;
    let Some(isect) = accel.intersect::<K>(objects, ray, 1e-5, f32::INFINITY, scratch) else {
        return false;
    };
    let object = &objects[isect.object as usize];
    // The record the renderer's tracer (every effect) builds.
    let hit = object.shape.surface::<Smooth>(&isect, ray, true);
    // The side of the surface the viewer sees (what a two-sided shader lights).
    let n = if hit.normal.dot(ray.dir) > 0.0 {
        -hit.normal
    } else {
        hit.normal
    };
    scene.lights.iter().any(|light| {
        let to_light = light.position() - hit.point;
        if n.dot(to_light) <= 0.0 {
            return false;
        }
        let origin = offset_ray_origin(hit.point, hit.point_error, n, to_light);
        let distance = (light.position() - origin).length();
        let shadow = Ray::new(origin, (light.position() - origin) / distance);
        let mut t_min = f32::MIN_POSITIVE;
        loop {
            match accel.intersect::<Robust>(objects, &shadow, t_min, distance, scratch) {
                None => return true,
                Some(h) if h.object == isect.object && h.triangle == isect.triangle => {
                    t_min = next_float_up(h.t);
                }
                Some(_) => return false,
            }
        }
    })
}

/// What the numerics audit of a scene found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Audit {
    /// Camera samples that lose a light to their own surface.
    pub acne: u64,
    /// Rays that slip through a shared edge or vertex of the scene's meshes
    /// ([`crate::geom::leaks`], each mesh moved to the origin); `None` when the scene has
    /// no mesh.
    pub leaks: Option<u64>,
    /// The rays cast at shared edges and vertices.
    pub leak_rays: Option<u64>,
}

/// Rays per mesh the leak count casts at (about) this many edges and as many vertices.
pub const LEAK_TARGETS: usize = 200;

/// The acne and leak counts of `scene` under `numerics`.
#[must_use]
pub fn audit(scene: &Scene, numerics: Numerics) -> Audit {
    let mut scene = scene.clone();
    let accel = Accel::build(&mut scene.objects, SplitMethod::Sah);
    let acne = crate::with_kernel!(numerics, K => dark_samples::<K>(&scene, &accel))
        .iter()
        .filter(|s| s.acne)
        .count() as u64;
    let mut leaks: Option<(u64, u64)> = None;
    for o in &scene.objects {
        if let crate::geom::Shape::Mesh(m) = &o.shape {
            // Moved to the origin: far away, the f32 origins of the test rays would round
            // them off the edges they aim at. Subtracting the centre is exact for points
            // near it (Sterbenz), so the triangles keep their shape and their topology.
            let c = m.bounds().centroid();
            let tris: Vec<Triangle> = m
                .triangles
                .iter()
                .map(|t| Triangle::new(t.a - c, t.b - c, t.c - c))
                .collect();
            let inside = if m.is_closed() {
                crate::geom::leaks::inside_points(&tris, 3)
            } else {
                Vec::new()
            };
            let l = crate::with_kernel!(numerics, K => crate::geom::leaks::mesh_leaks::<K>(
                &tris,
                &inside,
                LEAK_TARGETS
            ));
            let e = leaks.get_or_insert((0, 0));
            e.0 += (l.outside_leaks + l.inside_leaks) as u64;
            e.1 += (l.outside + l.inside) as u64;
        }
    }
    Audit {
        acne,
        leaks: leaks.map(|l| l.0),
        leak_rays: leaks.map(|l| l.1),
    }
}

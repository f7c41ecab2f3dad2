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
use crate::shade::{Color, LightVisibility, PhongLight, PhongLights, ShaderId, Spawn};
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
    /// With one fixed sample per pixel and no adaptive sampling: the film offset's
    /// column part ([`super::Camera::film_column`]) of every column of the image and its
    /// row part of every row, so a pixel's camera ray costs one sum and a normalisation
    /// (the same bits as [`super::Camera::ray`]). Empty otherwise.
    film_columns: Vec<Vec3>,
    film_rows: Vec<Vec3>,
    /// The Phong factors of every (shader, point light) pair, made once
    /// ([`crate::shade::PhongLights`]); shaders read them through [`Rays`].
    phong_lights: PhongLights,
    /// Which camera and shadow rays cannot reach a bounded object ([`super::cull`]).
    cull: super::cull::Cull,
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
        // Adaptive sampling reads the corners of its finest grid.
        let sampler = Sampler::new(
            img.width,
            img.height,
            img.adaptive.map_or(img.samples, |a| a.finest(img.samples)),
            img.pattern,
        );
        let (film_columns, film_rows) = film_tables(&scene.camera, &sampler, img);
        let eye_inside = if E::SECONDARY {
            refractive_sphere_around(scene, eye)
        } else {
            None
        };
        let cull = cull_for::<K>(scene, accel, &sampler, !film_columns.is_empty(), eye_inside);
        Self {
            scene,
            accel,
            sampler,
            film_columns,
            film_rows,
            phong_lights: PhongLights::new(&scene.shaders, &scene.lights),
            adaptive: img.adaptive,
            ray_depth: scene.ray_depth,
            eye_inside,
            cull,
            kernel: std::marker::PhantomData,
        }
    }

    /// The mean colour of pixel `(px, py)` over its samples (not yet quantised).
    #[inline]
    pub fn pixel(&self, px: u32, py: u32, counts: &mut RayCounts, scratch: &mut Scratch) -> Vec3 {
        // Whether this pixel's camera rays may reach a bounded object: if not, they test
        // the planes alone ([`super::cull`]; the same hits, so the same colour).
        let bounded = self.cull.camera.reaches(px, py);
        if let Some(a) = &self.adaptive {
            let samples = self.scene.image.samples;
            return super::adaptive::pixel(&self.sampler, samples, a, px, py, |x, y| {
                let ray = self.scene.camera.ray(x, y);
                self.trace_camera(&ray, bounded, counts, scratch).to_vec()
            });
        }
        // The samples in the order of `Sampler::points` (rows outer), as plain loops: the
        // iterator's `flat_map` cost more per pixel than the camera ray.
        if let (Some(&column), Some(&row)) = (
            self.film_columns.get(px as usize),
            self.film_rows.get(py as usize),
        ) {
            // One fixed sample per pixel, its film offset's parts from the tables; the
            // loop's sum and mean, `(0 + c) / 1`, so the bits are the loop's.
            let ray = self.scene.camera.ray_through(column, row);
            return (Vec3::ZERO + self.trace_camera(&ray, bounded, counts, scratch).to_vec()) / 1.0;
        }
        let n = self.sampler.per_axis();
        let mut sum = Vec3::ZERO;
        for j in 0..n {
            for i in 0..n {
                let (x, y) = self.sampler.point(px, py, i, j);
                let ray = self.scene.camera.ray(x, y);
                sum += self.trace_camera(&ray, bounded, counts, scratch).to_vec();
            }
        }
        sum / self.sampler.per_pixel() as f32
    }

    /// The pixels of row `py` from column `x0` on, one a pixel of `row` (three bytes,
    /// `encoder`'s) and, when `linear` is not empty, of `linear` (three f32): each the
    /// colour [`Self::pixel`] gives it. With one fixed sample per pixel, what
    /// [`Self::pixel`] looks up for each pixel is looked up once for the row (its film
    /// row, and the camera cull's bits of its pixels, read a word at a time by
    /// [`super::cull::RowBits`]) and the film columns are read in order.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn row(
        &self,
        py: u32,
        x0: u32,
        encoder: &super::image::Encoder,
        row: &mut [u8],
        linear: &mut [f32],
        counts: &mut RayCounts,
        scratch: &mut Scratch,
    ) {
        let mut linear = linear.chunks_exact_mut(3);
        let pixels = row.chunks_exact_mut(3);
        let columns = self
            .film_columns
            .get(x0 as usize..x0 as usize + pixels.len());
        if let (None, Some(&film_row), Some(columns)) =
            (&self.adaptive, self.film_rows.get(py as usize), columns)
        {
            let camera = &self.scene.camera;
            let culled = super::cull::RowBits::new(self.cull.camera.row(py), x0);
            for ((out, &column), bounded) in pixels.zip(columns).zip(culled) {
                // As `Self::pixel` with the film tables: the same ray, the same sum and
                // mean of one sample, so the same bits.
                let ray = camera.ray_through(column, film_row);
                let c =
                    (Vec3::ZERO + self.trace_camera(&ray, bounded, counts, scratch).to_vec()) / 1.0;
                put(encoder, out, &mut linear, c);
            }
            return;
        }
        for (px, out) in (x0..).zip(pixels) {
            put(
                encoder,
                out,
                &mut linear,
                self.pixel(px, py, counts, scratch),
            );
        }
    }

    /// The colour seen along a camera ray.
    #[inline]
    pub fn trace(&self, ray: &Ray, counts: &mut RayCounts, scratch: &mut Scratch) -> Color {
        self.trace_camera(ray, true, counts, scratch)
    }

    /// [`Self::trace`] of a camera ray that, unless `bounded`, cannot reach a bounded
    /// object (its pixel is culled, [`super::cull`]): it tests the planes alone. (Camera
    /// rays are culled only when the eye is inside no refractive sphere.)
    #[inline(always)]
    fn trace_camera(
        &self,
        ray: &Ray,
        bounded: bool,
        counts: &mut RayCounts,
        scratch: &mut Scratch,
    ) -> Color {
        counts.primary += 1;
        let camera = RayState {
            generation: 0,
            inside: self.eye_inside,
        };
        let isect = if bounded {
            self.nearest(ray, T_MIN_PRIMARY, camera.inside, scratch)
        } else {
            debug_assert!(camera.inside.is_none());
            self.accel
                .intersect_planes::<PlannedKernel<K, E>>(ray, T_MIN_PRIMARY, f32::INFINITY)
        };
        let Some(isect) = isect else {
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

/// A pixel's colour `c` into its three bytes `out` and, when kept, into the next of the
/// row's linear colours. (A function, not a closure of [`Tracer::row`]'s: a closure was
/// left out of line in some builds, a call per pixel.)
#[inline(always)]
fn put(
    encoder: &super::image::Encoder,
    out: &mut [u8],
    linear: &mut std::slice::ChunksExactMut<'_, f32>,
    c: Vec3,
) {
    out.copy_from_slice(&encoder.encode_rgb(c));
    if let Some(l) = linear.next() {
        l.copy_from_slice(&c.to_array());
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

/// The column and row parts of the film offsets of an image with one fixed sample per
/// pixel (`Sampler::fixed_point`'s x depends on the column alone, its y on the row alone);
/// empty tables for any other sampling.
fn film_tables(
    camera: &super::Camera,
    sampler: &Sampler,
    img: &super::ImageSettings,
) -> (Vec<Vec3>, Vec<Vec3>) {
    if img.adaptive.is_some() || sampler.per_axis() != 1 || sampler.is_jittered() {
        return (Vec::new(), Vec::new());
    }
    let columns = (0..img.width)
        .map(|px| camera.film_column(sampler.fixed_point(px, 0, 0, 0).0))
        .collect();
    let rows = (0..img.height)
        .map(|py| camera.film_row(sampler.fixed_point(0, py, 0, 0).1))
        .collect();
    (columns, rows)
}

/// The culls of a render of `scene` ([`super::cull`]): each column's and row's range of
/// normalised film coordinates its camera rays use (the sample itself with one fixed
/// sample per pixel, `fixed`; else the pixel widened by two pixels on each side, which
/// holds every sampling pattern's and adaptive sampling's points); no camera culling with
/// the eye inside a refractive sphere.
fn cull_for<K: Kernel>(
    scene: &Scene,
    accel: &Accel,
    sampler: &Sampler,
    fixed: bool,
    eye_inside: Option<u32>,
) -> super::cull::Cull {
    let (w, h) = (scene.image.width, scene.image.height);
    let footprint = |p: u32, n: u32| {
        let n = f64::from(n);
        ((f64::from(p) - 2.0) / n, (f64::from(p) + 3.0) / n)
    };
    let (columns, rows): (Vec<_>, Vec<_>) = if fixed {
        (
            (0..w)
                .map(|px| f64::from(sampler.fixed_point(px, 0, 0, 0).0))
                .map(|x| (x, x))
                .collect(),
            (0..h)
                .map(|py| f64::from(sampler.fixed_point(0, py, 0, 0).1))
                .map(|y| (y, y))
                .collect(),
        )
    } else {
        (
            (0..w).map(|px| footprint(px, w)).collect(),
            (0..h).map(|py| footprint(py, h)).collect(),
        )
    };
    super::cull::Cull::new::<K>(
        &scene.objects,
        Some(accel),
        &scene.lights,
        &scene.camera,
        &columns,
        &rows,
        eye_inside.is_none(),
    )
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

impl<K: Kernel, E: Effects> Rays<'_, '_, K, E> {
    /// Whether nothing blocks the shadow ray from `hit` (on its side `normal`) to the
    /// light at `light_position`: scene light `light` when the caller knows it (its cone,
    /// if any, is then looked up rather than searched for; the same cone).
    #[inline(always)]
    fn shadow_ray(
        &mut self,
        hit: &SurfaceHit<E::Shading>,
        normal: Vec3,
        light_position: Vec3,
        light: Option<usize>,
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
        // A shadow ray outside the light's cone around the bounded objects cannot reach
        // one ([`super::cull`]): the planes alone give the same answer.
        let shadow = &self.tracer.cull.shadow;
        let reaches = match light {
            Some(light) => shadow.reaches_light(light, to_light, distance),
            None => shadow.reaches(light_position, to_light, distance),
        };
        // A plane cannot shadow its own points, and from a robust origin the ray does not
        // meet its plane again, which is then not tested (but for the plane test's
        // rounding in a scene a few ulps across, [`crate::accel::Accel::occluded_planes_from`]);
        // the textbook offsets can meet it, and test it.
        let source = if K::NUMERICS.error_bound_offsets {
            self.object
        } else {
            crate::accel::NO_SOURCE
        };
        let blocked = if reaches {
            self.tracer.accel.occluded_from::<PlannedKernel<K, E>>(
                objects,
                &ray,
                t_min,
                distance,
                source,
                self.scratch,
            )
        } else {
            self.tracer
                .accel
                .occluded_planes_from::<PlannedKernel<K, E>>(&ray, t_min, distance, source)
        };
        if blocked {
            self.counts.shadow_blocked += 1;
        }
        !blocked
    }
}

impl<K: Kernel, E: Effects> LightVisibility<E::Shading> for Rays<'_, '_, K, E> {
    const AREA_LIGHTS: bool = E::AREA_LIGHTS;

    #[inline(always)]
    fn phong_light(&self, shader: ShaderId, light: usize) -> Option<&PhongLight> {
        self.tracer.phong_lights.get(shader, light)
    }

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
        self.shadow_ray(hit, normal, light_position, None)
    }

    #[inline]
    fn is_point_light_visible(
        &mut self,
        hit: &SurfaceHit<E::Shading>,
        normal: Vec3,
        light: usize,
        light_position: Vec3,
    ) -> bool {
        self.shadow_ray(hit, normal, light_position, Some(light))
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::SplitMethod;
    use crate::geom::numerics::Robust;
    use crate::render::RenderingSpace;
    use crate::scene::source::SourceText;

    /// A lit sphere on a checkered plane, `image` the scene's image settings.
    /// The scene of RON `text` (files relative to the crate's root) and its trees.
    fn load(text: &str) -> (Scene, Accel) {
        let source = SourceText::new("test.ron", text);
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut scene = match crate::scene::load_str_in(source, root, RenderingSpace::Camera) {
            Ok(l) => l.scene,
            Err(e) => panic!("does not load: {e:?}"),
        };
        let accel = Accel::build(&mut scene.objects, SplitMethod::default());
        (scene, accel)
    }

    fn scene(image: &str) -> (Scene, Accel) {
        let text = format!(
            r#"Scene(
    camera: (position: (0.3, 2, -6), look_at: (0, 0.8, 0), up: (0, 1, 0), distance: 1, width: 1.3, height: 0.7),
    image: {image},
    background: (0.1, 0.2, 0.3),
    lights: [Point(position: (4, 6, -3), color: (1, 1, 1))],
    shaders: {{
        "a": Phong(inner: SingleColor((0.8, 0.2, 0.1)), ambient: (0.1, 0.1, 0.1), diffuse: 0.7, specular: 0.3, shininess: 20),
        "b": Checkerboard(even: SingleColor((0, 0, 0)), odd: SingleColor((1, 1, 1)), scale: 0.5),
    }},
    objects: [
        Plane(normal: (0, 1, 0), point: (0, 0, 0), shader: "b"),
        Sphere(center: (0, 1, 0), radius: 1, shader: "a"),
    ],
)"#
        );
        load(&text)
    }

    /// Every pixel's colour, bit for bit, is that of the camera ray through its sample
    /// point computed pixel by pixel: the film tables change no bits.
    #[test]
    fn film_tables_give_the_per_pixel_rays() {
        for image in [
            "(width: 13, height: 7, samples: 1, pattern: Centered)",
            "(width: 13, height: 7, samples: 1)",
            "(width: 1, height: 1, samples: 1, pattern: Centered)",
        ] {
            let (scene, accel) = scene(image);
            let tracer = Tracer::<Robust>::new(&scene, &accel);
            let (w, h) = (scene.image.width, scene.image.height);
            assert_eq!(
                (tracer.film_columns.len(), tracer.film_rows.len()),
                (w as usize, h as usize),
                "{image}"
            );
            let mut scratch = Scratch::default();
            for py in 0..h {
                for px in 0..w {
                    let mut counts = RayCounts::default();
                    let got = tracer.pixel(px, py, &mut counts, &mut scratch);
                    let (x, y) = tracer.sampler.fixed_point(px, py, 0, 0);
                    let ray = scene.camera.ray(x, y);
                    let want = tracer.trace(&ray, &mut RayCounts::default(), &mut scratch);
                    assert_eq!(
                        got.to_array().map(f32::to_bits),
                        want.to_vec().to_array().map(f32::to_bits),
                        "{image} ({px}, {py})"
                    );
                    assert_eq!(counts.primary, 1);
                }
            }
        }
    }

    /// `Tracer::row` gives every pixel of a row, from any first column, the bits
    /// `Tracer::pixel` gives it (and its linear colour), with the ray counts of the
    /// pixels one by one: with the film tables and culled pixels, with several samples,
    /// jitter and adaptive sampling.
    #[test]
    fn rows_are_their_pixels() {
        for (eye, image) in [
            (
                "(0.3, 2, -6)",
                "(width: 40, height: 30, samples: 1, pattern: Centered)",
            ),
            ("(0.3, 2, -6)", "(width: 33, height: 21, samples: 1)"),
            (
                "(-2, 5, -14)",
                "(width: 31, height: 23, samples: 2, pattern: Jittered)",
            ),
            (
                "(2, 1.5, -9)",
                "(width: 30, height: 20, samples: 1, pattern: Jittered, adaptive: Some((threshold: 0.05, depth: 2)))",
            ),
        ] {
            let (scene, accel) = culled_scene(eye, image);
            let tracer = Tracer::<Robust>::new(&scene, &accel);
            let encoder = crate::render::image::Encoder::new(scene.image.transfer);
            let mut scratch = Scratch::default();
            let (w, h) = (scene.image.width, scene.image.height);
            let mut culled = 0;
            for py in 0..h {
                for x0 in [0, 1, w / 2, w - 1] {
                    let n = (w - x0) as usize;
                    let (mut bytes, mut linear) = (vec![0u8; 3 * n], vec![0f32; 3 * n]);
                    let (mut a, mut b) = (RayCounts::default(), RayCounts::default());
                    tracer.row(
                        py,
                        x0,
                        &encoder,
                        &mut bytes,
                        &mut linear,
                        &mut a,
                        &mut scratch,
                    );
                    let mut only_bytes = vec![0u8; 3 * n];
                    let mut c = RayCounts::default();
                    tracer.row(
                        py,
                        x0,
                        &encoder,
                        &mut only_bytes,
                        &mut [],
                        &mut c,
                        &mut scratch,
                    );
                    assert_eq!(bytes, only_bytes, "{image} row {py} from {x0}");
                    assert_eq!(format!("{a:?}"), format!("{c:?}"));
                    for (i, px) in (x0..w).enumerate() {
                        culled += usize::from(!tracer.cull.camera.reaches(px, py));
                        let want = tracer.pixel(px, py, &mut b, &mut scratch);
                        assert_eq!(
                            linear[3 * i..3 * i + 3]
                                .iter()
                                .map(|v| v.to_bits())
                                .collect::<Vec<_>>(),
                            want.to_array().map(f32::to_bits),
                            "{image} ({px}, {py}) from {x0}"
                        );
                        assert_eq!(bytes[3 * i..3 * i + 3], encoder.encode_rgb(want));
                    }
                    assert_eq!(format!("{a:?}"), format!("{b:?}"), "{image} row {py}");
                }
            }
            assert!(culled > 0, "{image}");
        }
    }

    #[test]
    fn film_tables_only_for_one_fixed_sample_per_pixel() {
        for image in [
            "(width: 13, height: 7, samples: 2)",
            "(width: 13, height: 7, samples: 1, pattern: Jittered)",
        ] {
            let (scene, accel) = scene(image);
            let tracer = Tracer::<Robust>::new(&scene, &accel);
            assert!(
                tracer.film_columns.is_empty() && tracer.film_rows.is_empty(),
                "{image}"
            );
        }
    }

    /// A bunny, two placed copies (instances), spheres and a triangle on a checkered plane under two point lights and a
    /// sphere light, seen from `eye`, `image` the scene's image settings.
    fn culled_scene(eye: &str, image: &str) -> (Scene, Accel) {
        let text = format!(
            r#"Scene(
    camera: (position: {eye}, look_at: (0, 1, 0), up: (0, 1, 0), distance: 1, width: 1, height: 0.75),
    image: {image},
    background: (0.1, 0.2, 0.3),
    lights: [
        Point(position: (4, 6, -3), color: (0.7, 0.7, 0.7)),
        Point(position: (-5, 3, -2), color: (0.3, 0.3, 0.5)),
        Sphere(center: (-4, 7, -3), radius: 0.8, color: (0.4, 0.4, 0.4), samples: 2),
    ],
    shaders: {{
        "a": Phong(inner: SingleColor((0.8, 0.2, 0.1)), ambient: (0.1, 0.1, 0.1), diffuse: 0.7, specular: 0.3, shininess: 20),
        "b": Checkerboard(even: Phong(inner: SingleColor((0.9, 0.9, 0.9)), ambient: (0.1, 0.1, 0.1), diffuse: 0.8, specular: 0, shininess: 1), odd: SingleColor((0.2, 0.2, 0.2)), scale: 0.5),
    }},
    objects: [
        Plane(normal: (0, 1, 0), point: (0, 0, 0), shader: "b"),
        Plane(normal: (1, 0, 0.2), point: (-7, 0, 0), shader: "b"),
        Mesh(file: "models/bunny.obj", scale: 8, offset: (-0.8, -0.3, 0), shader: "a"),
        Sphere(center: (1.2, 0.6, 0.3), radius: 0.6, shader: "a"),
        Triangle(a: (0.5, 0.1, 1), b: (2, 0.1, 1.2), c: (1.2, 1.8, 1.1), shader: "a"),
        Mesh(file: "models/bunny.obj", scale: 6, offset: (0, 0, 0), shader: "a",
             transform: [Scale((1.5, 1, 0.7)), Rotate(axis: (0, 1, 0), degrees: 40), Translate((2.5, 0, 2))]),
        Mesh(file: "models/bunny.obj", scale: 6, offset: (0, 0, 0), shader: "a",
             transform: [Rotate(axis: (1, 0, 0), degrees: 10), Translate((-2.5, 0, 1.5))]),
    ],
)"#
        );
        load(&text)
    }

    /// The culls change no bit of any pixel and no ray count, with one fixed sample per
    /// pixel (the film tables), several samples, jitter and adaptive sampling, from near
    /// and far: each pixel as a tracer that culls nothing renders it. The culls are not
    /// idle: some pixels and both point lights' shadow rays are culled.
    #[test]
    fn culling_changes_no_pixel() {
        for (eye, image) in [
            (
                "(0.3, 2, -6)",
                "(width: 40, height: 30, samples: 1, pattern: Centered)",
            ),
            ("(0.3, 2, -6)", "(width: 33, height: 21, samples: 2)"),
            (
                "(-2, 5, -14)",
                "(width: 31, height: 23, samples: 2, pattern: Jittered)",
            ),
            (
                "(2, 1.5, -9)",
                "(width: 30, height: 20, samples: 1, pattern: Jittered, adaptive: Some((threshold: 0.05, depth: 2)))",
            ),
        ] {
            let (scene, accel) = culled_scene(eye, image);
            assert!(
                scene
                    .objects
                    .iter()
                    .any(|o| matches!(o.shape, Shape::Instance(_)))
            );
            let culled = Tracer::<Robust>::new(&scene, &accel);
            assert!(culled.cull.camera.culls(), "{image}");
            assert_eq!(culled.cull.shadow.cones(), 2, "{image}");
            let mut full = Tracer::<Robust>::new(&scene, &accel);
            full.cull = super::super::cull::Cull::default();
            let mut scratch = Scratch::default();
            let (w, h) = (scene.image.width, scene.image.height);
            let mut skipped = 0;
            for py in 0..h {
                for px in 0..w {
                    skipped += usize::from(!culled.cull.camera.reaches(px, py));
                    let (mut a, mut b) = (RayCounts::default(), RayCounts::default());
                    let got = culled.pixel(px, py, &mut a, &mut scratch);
                    let want = full.pixel(px, py, &mut b, &mut scratch);
                    assert_eq!(
                        got.to_array().map(f32::to_bits),
                        want.to_array().map(f32::to_bits),
                        "{image} ({px}, {py})"
                    );
                    assert_eq!(format!("{a:?}"), format!("{b:?}"));
                }
            }
            assert!(skipped > 0, "{image}");
        }
    }
}

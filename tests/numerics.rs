//! Hard cases of f32 ray tracing (README, "Numerical robustness"): each test asserts a
//! property that the naive method breaks, and checks that it does break it, so that no test
//! here can pass vacuously.

use glam::{DVec3, Vec2, Vec3};
use ronray::accel::{Accel, Scratch, SplitMethod};
use ronray::compare::Tolerance;
use ronray::geom::leaks::{Rng, inside_points, mesh_leaks};
use ronray::geom::numerics::{Kernel, Naive, NaiveOffsets, Robust};
use ronray::geom::{Ray, Shape, SurfaceHit};
use ronray::render::Tracer;
use ronray::render::acne::dark_samples;
use ronray::render::sampler::Sampler;
use ronray::render::{RayCounts, RenderOptions, RgbImage};
use ronray::scene::Scene;
use ronray::scene::source::SourceText;
use std::path::Path;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Loads a scene from text in the scene's own coordinates (`RenderingSpace::World`): for the
/// tests of what f32 does far from the origin, which the camera's rendering space would
/// otherwise move next to the origin.
fn load_text_world(name: &str, text: &str) -> Scene {
    let space = ronray::render::RenderingSpace::World;
    match ronray::scene::load_str_in(SourceText::new(name, text), root(), space) {
        Ok(loaded) => loaded.scene,
        Err(e) => panic!("{name} does not load: {e:?}"),
    }
}

// ---------------------------------------------------------------------------------------
// Shadow acne, counted by the library's `render::acne` (also what `ronray cost` reports).

/// The reference scene (`scenes/demo.ron`) with every position (camera, light, objects and
/// the mesh's offset) moved by `(d, d, d)`.
fn demo_translated(d: f64) -> String {
    let p = |x: f64, y: f64, z: f64| format!("({:?}, {:?}, {:?})", x + d, y + d, z + d);
    format!(
        r#"Scene(
    camera: (position: {cam}, look_at: {look}, up: (0, 5, 0), distance: 3, width: 4, height: 3),
    image: (width: 640, height: 480, samples: 2),
    lights: [Point(position: {light}, color: (1, 1, 1))],
    shaders: {{
        "yellow": SingleColor((1, 1, 0)),
        "black": SingleColor((0, 0, 0)),
        "white": SingleColor((1, 1, 1)),
        "floor": Checkerboard(even: "black", odd: "white", scale: 2),
        "blue": Phong(inner: SingleColor((0, 0, 1)), ambient: (0.05, 0.05, 0.05),
                      diffuse: 0.4, specular: 1.0, shininess: 15),
        "red": Phong(inner: SingleColor((1, 0, 0)), ambient: (0.05, 0.05, 0.05),
                     diffuse: 0.4, specular: 1.0, shininess: 15),
        "green": Phong(inner: SingleColor((0, 1, 0)), ambient: (0.05, 0.05, 0.05),
                       diffuse: 1.0, specular: 0.5, shininess: 50),
    }},
    objects: [
        Triangle(a: {ta}, b: {tb}, c: {tc}, shader: "yellow"),
        Plane(normal: (0, 1, 0), point: {origin}, shader: "floor"),
        Sphere(center: {s1}, radius: 1, shader: "blue"),
        Sphere(center: {s2}, radius: 1, shader: "red"),
        Mesh(file: "models/bunny.obj", scale: 25, offset: {bunny}, shader: "green"),
    ],
)"#,
        cam = p(0.0, 4.0, -10.0),
        look = p(0.0, 0.0, 0.0),
        light = p(-10.0, 10.0, -10.0),
        ta = p(-3.0, 0.5, -1.5),
        tb = p(-1.0, 2.5, -1.5),
        tc = p(1.0, 0.5, -1.5),
        origin = p(0.0, 0.0, 0.0),
        s1 = p(0.0, 1.0, 0.0),
        s2 = p(1.0, 1.3, 0.0),
        bunny = p(-3.0, 0.0, 0.0),
    )
}

/// The benchmark bunny scene (`scenes/bench/bunny.ron`) at 320 x 240, moved by `(d, d, d)`:
/// its floor is lit by Phong, so a plane's acne shows there.
fn bench_bunny_translated(d: f64) -> String {
    let p = |x: f64, y: f64, z: f64| format!("({:?}, {:?}, {:?})", x + d, y + d, z + d);
    format!(
        r#"Scene(
    camera: (position: {cam}, look_at: {look}, up: (0, 1, 0), distance: 1,
             width: 0.840796770, height: 0.630597578, handedness: Right),
    image: (width: 320, height: 240, samples: 1, pattern: Centered, transfer: Srgb),
    background: (0.05, 0.05, 0.1),
    lights: [Point(position: {light}, color: (1, 1, 1))],
    shaders: {{
        "ground": Checkerboard(
            even: Phong(inner: SingleColor((0.9, 0.9, 0.9)), ambient: (0.09, 0.09, 0.09),
                        diffuse: 0.8, specular: 0, shininess: 1, two_sided: true),
            odd: Phong(inner: SingleColor((0.15, 0.15, 0.15)), ambient: (0.015, 0.015, 0.015),
                       diffuse: 0.8, specular: 0, shininess: 1, two_sided: true),
            scale: 1,
        ),
        "bunny": Phong(inner: SingleColor((0.8, 0.7, 0.55)), ambient: (0.08, 0.07, 0.055),
                       diffuse: 0.75, specular: 0.4, shininess: 30, two_sided: true),
    }},
    objects: [
        Plane(normal: (0, 1, 0), point: {floor}, shader: "ground"),
        Mesh(file: "models/bench-bunny.obj", offset: {origin}, shader: "bunny"),
    ],
)"#,
        cam = p(3.0, 8.0, 24.0),
        look = p(0.0, 4.3, 0.0),
        light = p(12.0, 22.0, 16.0),
        floor = p(0.0, -0.0032, 0.0),
        origin = p(0.0, 0.0, 0.0),
    )
}

/// The dark samples, the acne among them, and the film position of the first acne sample,
/// for kernel `K`, of the scene moved by `d`.
fn acne<K: Kernel>(scene_at: fn(f64) -> String, d: f64) -> (usize, usize, Option<(f32, f32)>) {
    // In world space: the point is the f32 arithmetic far from the origin.
    let mut scene = load_text_world(&format!("translated by {d}"), &scene_at(d));
    let accel = Accel::build(&mut scene.objects, SplitMethod::Sah);
    let dark = dark_samples::<K>(&scene, &accel);
    let acne: Vec<_> = dark.iter().filter(|s| s.acne).collect();
    (dark.len(), acne.len(), acne.first().map(|s| (s.x, s.y)))
}

/// The reference scene and the bench bunny (its floor lit by Phong), moved by 1e3, 1e4 and
/// 1e5: no camera sample loses a light to its own surface. The original's fixed offsets
/// (`NaiveOffsets`) must show acne in every one of them, or the test proves nothing.
#[test]
fn translated_scenes_have_no_acne() {
    for (name, scene_at) in [
        ("reference scene", demo_translated as fn(f64) -> String),
        ("bench bunny", bench_bunny_translated),
    ] {
        for d in [1e3, 1e4, 1e5] {
            let (dark, robust, first) = acne::<Robust>(scene_at, d);
            let (naive_dark, naive, _) = acne::<NaiveOffsets>(scene_at, d);
            eprintln!(
                "{name} moved by {d:e}: acne in {robust} of {dark} dark samples (naive offsets: {naive} of {naive_dark})"
            );
            assert_eq!(
                robust, 0,
                "{name} moved by {d:e}: {robust} samples of acne, the first at film point {first:?}"
            );
            assert!(
                naive > 0,
                "{name} moved by {d:e}: the naive offsets show no acne"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------
// Spawned rays never re-hit their surface.

/// How the tracer leaves a surface: robust (offset past the hit point's error bound along
/// the normal flipped to the side the ray leaves, any t > 0 counts) or the original's
/// (triangle points moved 1e-4 along the triangle's own normal, spheres and planes not moved,
/// hits from t = EPS on).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Spawn {
    Robust,
    Naive,
}

impl Spawn {
    fn origin(self, hit: &SurfaceHit, w: Vec3, on_triangle: bool) -> (Vec3, f32) {
        match self {
            Spawn::Robust => (
                ronray::geom::robust::offset_ray_origin(hit.point, hit.point_error, hit.normal, w),
                f32::MIN_POSITIVE,
            ),
            Spawn::Naive if on_triangle => (hit.point + hit.normal * 1e-4, 1e-5),
            Spawn::Naive => (hit.point, 1e-5),
        }
    }
}

/// Counts of a spawning experiment.
#[derive(Debug, Default, Clone, Copy, PartialEq)]
struct Rehits {
    /// Surfaces hit by a primary ray (the others are not counted).
    surfaces: usize,
    /// Rays spawned from their hit points.
    spawned: usize,
    /// Spawned rays that hit their own surface again.
    rehits: usize,
    /// ... of them leaving against the surface's normal (where the original's offset along
    /// a triangle's own normal moves the origin the wrong way).
    rehits_against_normal: usize,
    /// Non-finite values met on the way (t, point, error bound, normal).
    non_finite: usize,
}

fn vec3(v: DVec3) -> Vec3 {
    v.as_vec3()
}

/// Directions to leave a hit by: the mirror reflection, and shadow rays towards lights
/// scattered over the sides `sides` allows (`+1` the side the ray came from, `-1` the other),
/// some of them grazing.
fn spawn_directions(rng: &mut Rng, d: Vec3, n: Vec3, sides: &[f64]) -> Vec<Vec3> {
    let n64 = n.as_dvec3();
    let front = if d.dot(n) < 0.0 { n64 } else { -n64 };
    let mut out = vec![d.reflect(n).normalize()];
    for &side in sides {
        for k in 0..6 {
            let mut w = rng.unit();
            if w.dot(front) * side < 0.0 {
                w = -w;
            }
            if k >= 4 {
                // Grazing: 1e-4 .. 1e-1 above the tangent plane.
                let tangent = (w - front * w.dot(front)).normalize();
                let lift = rng.log_uniform(-4.0, -1.0, false) * side;
                w = (tangent + front * lift).normalize();
            }
            out.push(vec3(w).normalize());
        }
    }
    out
}

fn finite(hit: &SurfaceHit, t: f32) -> bool {
    t.is_finite() && hit.point.is_finite() && hit.point_error.is_finite() && hit.normal.is_finite()
}

/// Triangles with coordinates spread log-uniformly over 1e-8 .. 1e8 (each coordinate on its
/// own, or a triangle of one size placed at one distance), hit by a ray, then left.
fn triangle_rehits(spawn: Spawn, cases: usize) -> Rehits {
    use ronray::geom::Triangle;
    use ronray::geom::triangle::{intersect_moller_trumbore, intersect_watertight};
    let mut rng = Rng::seeded(0x5eed_0001);
    let mut r = Rehits::default();
    let intersect = |tri: &Triangle, ray: &Ray, t_min: f32| match spawn {
        Spawn::Robust => intersect_watertight(tri.a, tri.b, tri.c, ray, t_min, f32::INFINITY),
        Spawn::Naive => intersect_moller_trumbore(tri.a, tri.b, tri.c, ray, t_min, f32::INFINITY),
    };
    for case in 0..cases {
        let corners: [DVec3; 3] = if case % 2 == 0 {
            std::array::from_fn(|_| {
                DVec3::new(
                    rng.log_uniform(-8.0, 8.0, true),
                    rng.log_uniform(-8.0, 8.0, true),
                    rng.log_uniform(-8.0, 8.0, true),
                )
            })
        } else {
            let size = rng.log_uniform(-8.0, 8.0, false);
            let at = rng.unit() * rng.log_uniform(-8.0, 8.0, false);
            std::array::from_fn(|_| at + rng.unit() * size)
        };
        let tri = Triangle::new(vec3(corners[0]), vec3(corners[1]), vec3(corners[2]));
        if tri.is_degenerate() {
            continue;
        }
        let size = f64::from((tri.b - tri.a).length().max((tri.c - tri.a).length()));
        // Aim at a point inside the triangle from up to 100 sizes away.
        let (u, v) = (rng.f64(), rng.f64());
        let (u, v) = if u + v > 1.0 {
            (1.0 - u, 1.0 - v)
        } else {
            (u, v)
        };
        let (a, b, c) = (tri.a.as_dvec3(), tri.b.as_dvec3(), tri.c.as_dvec3());
        let target = a + (b - a) * u + (c - a) * v;
        let distance = size * rng.log_uniform(-1.0, 2.0, false);
        let origin = vec3(target + rng.unit() * distance);
        let Some(dir) = (vec3(target) - origin).try_normalize() else {
            continue;
        };
        let ray = Ray::new(origin, dir);
        let Some(h) = intersect(&tri, &ray, 0.0) else {
            continue;
        };
        let (point, point_error) = tri.hit_point(h.bary);
        let hit = SurfaceHit::new(point, point_error, tri.normal(), h.bary);
        r.surfaces += 1;
        if !finite(&hit, h.t) {
            r.non_finite += 1;
            continue;
        }
        for w in spawn_directions(&mut rng, dir, hit.normal, &[1.0, -1.0]) {
            let (o, t_min) = spawn.origin(&hit, w, true);
            r.spawned += 1;
            if intersect(&tri, &Ray::new(o, w), t_min).is_some() {
                r.rehits += 1;
                r.rehits_against_normal += usize::from(w.dot(hit.normal) < 0.0);
            }
        }
    }
    r
}

/// Spheres of radius 1e-4 .. 1e4 with centres moved by up to 1e8 (log-uniform per
/// coordinate), hit from outside, left outwards (only outward rays can meet a sphere from
/// its surface: a ray from inside misses it by the spec).
fn sphere_rehits(spawn: Spawn, cases: usize) -> Rehits {
    use ronray::geom::Sphere;
    let mut rng = Rng::seeded(0x5eed_0002);
    let mut r = Rehits::default();
    let intersect = |s: &Sphere, ray: &Ray, t_min: f32| match spawn {
        Spawn::Robust => s.intersect(ray, t_min, f32::INFINITY),
        Spawn::Naive => s.intersect_naive(ray, t_min, f32::INFINITY),
    };
    for _ in 0..cases {
        let radius = rng.log_uniform(-4.0, 4.0, false);
        let center = DVec3::new(
            rng.log_uniform(-8.0, 8.0, true),
            rng.log_uniform(-8.0, 8.0, true),
            rng.log_uniform(-8.0, 8.0, true),
        ) * (rng.f64() * 8.0).floor().min(1.0); // one in eight at the origin
        let sphere = Sphere::new(vec3(center), radius as f32);
        // From 1.1 to 1000 radii away, aimed at a point of the visible cap.
        let toward = rng.unit();
        let origin = center + toward * radius * rng.log_uniform(0.05, 3.0, false);
        let mut on = rng.unit();
        if on.dot(toward) < 0.0 {
            on = -on;
        }
        let target = center + on * radius;
        let origin = vec3(origin);
        let Some(dir) = (vec3(target) - origin).try_normalize() else {
            continue;
        };
        let ray = Ray::new(origin, dir);
        let Some(t) = intersect(&sphere, &ray, 0.0) else {
            continue;
        };
        let (point, point_error) = sphere.hit_point(&ray, t);
        let hit = SurfaceHit::new(point, point_error, sphere.normal(point), Vec2::ZERO);
        r.surfaces += 1;
        if !finite(&hit, t) {
            r.non_finite += 1;
            continue;
        }
        for w in spawn_directions(&mut rng, dir, hit.normal, &[1.0]) {
            let (o, t_min) = spawn.origin(&hit, w, false);
            r.spawned += 1;
            if intersect(&sphere, &Ray::new(o, w), t_min).is_some() {
                r.rehits += 1;
                r.rehits_against_normal += usize::from(w.dot(hit.normal) < 0.0);
            }
        }
    }
    r
}

/// Planes at distances 1e-8 .. 1e8 from the origin, hit and left on both sides.
fn plane_rehits(spawn: Spawn, cases: usize) -> Rehits {
    use ronray::geom::Plane;
    let mut rng = Rng::seeded(0x5eed_0003);
    let mut r = Rehits::default();
    for _ in 0..cases {
        let normal = vec3(rng.unit()).normalize();
        let point = DVec3::new(
            rng.log_uniform(-8.0, 8.0, true),
            rng.log_uniform(-8.0, 8.0, true),
            rng.log_uniform(-8.0, 8.0, true),
        );
        let plane = Plane::new(normal, vec3(point));
        let scale = point.abs().max_element();
        let origin = vec3(point + rng.unit() * scale * rng.log_uniform(-3.0, 1.0, false));
        let target = vec3(point + rng.unit() * scale * rng.log_uniform(-3.0, 0.0, false));
        let Some(dir) = (target - origin).try_normalize() else {
            continue;
        };
        let ray = Ray::new(origin, dir);
        let Some(t) = plane.intersect(&ray, 0.0, f32::INFINITY) else {
            continue;
        };
        let (point, point_error) = plane.hit_point(&ray, t);
        let hit = SurfaceHit::new(point, point_error, normal, Vec2::ZERO);
        r.surfaces += 1;
        if !finite(&hit, t) {
            r.non_finite += 1;
            continue;
        }
        for w in spawn_directions(&mut rng, dir, normal, &[1.0, -1.0]) {
            let (o, t_min) = spawn.origin(&hit, w, false);
            r.spawned += 1;
            if plane
                .intersect(&Ray::new(o, w), t_min, f32::INFINITY)
                .is_some()
            {
                r.rehits += 1;
                r.rehits_against_normal += usize::from(w.dot(normal) < 0.0);
            }
        }
    }
    r
}

/// Shadow and reflection rays spawned from hit points on triangles (coordinates 1e-8 ..
/// 1e8), spheres (radius 1e-4 .. 1e4, moved by up to 1e8) and planes (through points
/// 1e-8 .. 1e8 from the origin) never meet their own surface again; with the original's
/// offsets they do.
#[test]
fn spawned_rays_never_rehit_their_surface() {
    for (name, f) in [
        ("triangles", triangle_rehits as fn(Spawn, usize) -> Rehits),
        ("spheres", sphere_rehits),
        ("planes", plane_rehits),
    ] {
        let robust = f(Spawn::Robust, 20_000);
        let naive = f(Spawn::Naive, 20_000);
        eprintln!("{name}: robust {robust:?}\n   naive {naive:?}");
        assert!(
            robust.surfaces > 10_000,
            "{name}: too few surfaces hit: {robust:?}"
        );
        assert_eq!(
            (robust.rehits, robust.non_finite),
            (0, 0),
            "{name}: {robust:?}"
        );
        assert!(
            naive.rehits > 0,
            "{name}: the naive offsets never re-hit: {naive:?}"
        );
    }
}

// ---------------------------------------------------------------------------------------
// Closed meshes: no ray slips between triangles at a shared edge or vertex.

use ronray::geom::numerics::NaiveTriangles;
use ronray::geom::{Mesh, Triangle};

fn load_mesh(file: &str, scale: f32, offset: Vec3) -> Vec<Triangle> {
    let path = root().join(file);
    let bytes = std::fs::read(&path).expect("the model is committed");
    let import =
        ronray::factory::obj::parse(&path, &bytes, ronray::shade::ShaderId(0), scale, offset)
            .expect("the model loads");
    import.mesh.triangles
}

/// A UV sphere of `stacks x slices` quads (fans at the poles), corners computed in f64 and
/// rounded to f32 once, shared by index, facing outwards by the triangle rule of the spec.
fn uv_sphere(center: DVec3, radius: f64, stacks: usize, slices: usize) -> Vec<Triangle> {
    use std::f64::consts::PI;
    let vertex = |i: usize, j: usize| -> Vec3 {
        let theta = PI * i as f64 / stacks as f64;
        let phi = 2.0 * PI * (j % slices) as f64 / slices as f64;
        let unit = DVec3::new(
            theta.sin() * phi.cos(),
            theta.cos(),
            theta.sin() * phi.sin(),
        );
        let unit = if i == 0 {
            DVec3::Y
        } else if i == stacks {
            DVec3::NEG_Y
        } else {
            unit
        };
        vec3(center + unit * radius)
    };
    let mut tris = Vec::new();
    for i in 0..stacks {
        for j in 0..slices {
            let (a, b, c, d) = (
                vertex(i, j),
                vertex(i, j + 1),
                vertex(i + 1, j),
                vertex(i + 1, j + 1),
            );
            if i > 0 {
                tris.push(Triangle::new(a, c, b));
            }
            if i + 1 < stacks {
                tris.push(Triangle::new(b, c, d));
            }
        }
    }
    tris
}

#[test]
fn closed_meshes_let_no_ray_through() {
    let meshes: Vec<(&str, Vec<Triangle>, bool)> = vec![
        (
            "pyramid",
            load_mesh("models/pyramid.obj", 1.0, Vec3::ZERO),
            true,
        ),
        (
            "pyramid far away",
            load_mesh(
                "models/pyramid.obj",
                3.7,
                Vec3::new(1234.5, -987.25, 4321.0),
            ),
            true,
        ),
        (
            "bench bunny",
            load_mesh("models/bench-bunny.obj", 1.0, Vec3::ZERO),
            true,
        ),
        (
            "bunny (open)",
            load_mesh("models/bunny.obj", 25.0, Vec3::new(-3.0, 0.0, 0.0)),
            false,
        ),
        (
            "uv sphere",
            uv_sphere(DVec3::new(0.1, -0.2, 0.3), 1.7, 24, 48),
            true,
        ),
        (
            "uv sphere far away",
            uv_sphere(DVec3::new(1e3 / 3.0, 2e3 / 7.0, -1e4 / 9.0), 0.9, 24, 48),
            true,
        ),
    ];
    for (name, tris, closed) in &meshes {
        assert_eq!(Mesh::new(tris.clone()).is_closed(), *closed, "{name}");
        let inside = if *closed {
            inside_points(tris, 3)
        } else {
            Vec::new()
        };
        assert!(
            !*closed || inside.len() == 3,
            "{name}: inside points {}",
            inside.len()
        );
        let robust = mesh_leaks::<Robust>(tris, &inside, 400);
        let naive = mesh_leaks::<NaiveTriangles>(tris, &inside, 400);
        eprintln!("{name}: robust {robust:?}\n   naive {naive:?}");
        assert!(
            robust.outside > 50,
            "{name}: too few rays cross the surface: {robust:?}"
        );
        assert!(!*closed || robust.inside > 0, "{name}: no ray from inside");
        assert_eq!(
            (robust.outside_leaks, robust.inside_leaks),
            (0, 0),
            "{name}: {robust:?}"
        );
        assert!(
            naive.outside_leaks + naive.inside_leaks > 0,
            "{name}: Moller-Trumbore leaks nowhere: {naive:?}"
        );
    }
}

// ---------------------------------------------------------------------------------------
// Spheres far away, and small: f32 agrees with an f64 reference.

/// The unit roundoff of f32.
const U: f64 = f32::EPSILON as f64 / 2.0;

/// The exact answer for the f32 ray (origin and direction taken as they are, the direction's
/// length included) and the f32 sphere, in f64: the perpendicular distance of the centre
/// from the line, and the smaller root if it is a hit at `t >= t_min`.
fn sphere_reference(center: Vec3, radius: f32, ray: &Ray, t_min: f64) -> (f64, Option<f64>) {
    let (o, d, c, r) = (
        ray.origin.as_dvec3(),
        ray.dir.as_dvec3(),
        center.as_dvec3(),
        f64::from(radius),
    );
    let f = o - c;
    let a = d.dot(d);
    let b = f.dot(d);
    let l = (f - d * (b / a)).length();
    if l > r {
        return (l, None);
    }
    let h = ((r - l) * (r + l)).sqrt();
    let t = (-b - a.sqrt() * h) / a;
    (l, (t >= t_min).then_some(t))
}

/// What one sphere configuration found.
#[derive(Debug, Default, Clone, Copy)]
struct SphereAgreement {
    rays: usize,
    /// Rays within the grazing band (where f32 may decide either way).
    grazing: usize,
    /// Hit/miss differs from the reference outside the band.
    wrong_hit: usize,
    /// Both hit, but t is further from the reference than the bound.
    wrong_t: usize,
    /// The largest error of t seen, relative to the bound.
    worst_t: f64,
    non_finite: usize,
}

/// Rays from near the origin at a sphere of `radius` whose centre is `distance` away,
/// their perpendicular distances spread over the whole sphere and packed near its rim.
fn sphere_agreement<K: Kernel>(
    radius: f32,
    distance: f64,
    rays: usize,
    seed: u64,
) -> SphereAgreement {
    let mut rng = Rng::seeded(seed);
    let mut out = SphereAgreement::default();
    let sphere_of = |c: Vec3| ronray::geom::Sphere::new(c, radius);
    let r = f64::from(radius);
    for k in 0..rays {
        let center = vec3(rng.unit() * distance);
        let sphere = sphere_of(center);
        let origin = vec3(rng.unit() * rng.f64() * (distance.min(1.0) * 0.5));
        // A point off the centre, perpendicular to the view: uniformly over the disc on half
        // the rays, within 1e-7 .. 1e-1 radii of the rim on the other half.
        let view = (center.as_dvec3() - origin.as_dvec3()).normalize();
        let side = (rng.unit() - view * rng.unit().dot(view)).normalize();
        let side = (side - view * side.dot(view)).normalize();
        let l = if k % 2 == 0 {
            r * 1.2 * rng.f64().sqrt()
        } else {
            r * (1.0 + rng.log_uniform(-7.0, -1.0, true))
        };
        let Some(dir) = (vec3(center.as_dvec3() + side * l) - origin).try_normalize() else {
            continue;
        };
        let ray = Ray::new(origin, dir);
        out.rays += 1;
        let (l64, t64) = sphere_reference(center, radius, &ray, 1e-5);
        let f = (origin - center).as_dvec3().length();
        // The f32 perpendicular distance carries a few roundings of |f|: within this band
        // of the rim, hit or miss may go either way.
        let band = 8.0 * U * (f + r);
        let t32 = K::sphere(&sphere, &ray, 1e-5, f32::INFINITY);
        if t32.is_some_and(|t| !t.is_finite()) {
            out.non_finite += 1;
        }
        if (l64 - r).abs() <= band {
            out.grazing += 1;
            continue;
        }
        match (t32, t64) {
            (Some(t32), Some(t64)) => {
                // The chord's half-length h = sqrt(r^2 - l^2) moves by l * band / h when l
                // moves within the band (at most sqrt(2 r band) at the rim).
                let h = ((r - l64) * (r + l64)).sqrt();
                let bound = 8.0 * U * t64 + (l64 * band / h).min((2.0 * r * band).sqrt());
                let err = (f64::from(t32) - t64).abs();
                out.worst_t = out.worst_t.max(err / bound);
                if err > bound {
                    out.wrong_t += 1;
                }
            }
            (None, None) => {}
            _ => out.wrong_hit += 1,
        }
    }
    out
}

/// A unit sphere 1e2, 1e3 and 1e4 away and a 1e-3 sphere 1 away, hit by rays spread over
/// the disc and packed at the rim: hit or miss is the f64 reference's outside the grazing
/// band, and t is within its bound. The textbook quadratic fails both.
#[test]
fn far_and_small_spheres_agree_with_f64() {
    use ronray::geom::numerics::NaiveSpheres;
    for (radius, distance) in [(1.0, 1e2), (1.0, 1e3), (1.0, 1e4), (1e-3, 1.0)] {
        let robust = sphere_agreement::<Robust>(radius, distance, 20_000, 0x5eed_0006);
        let naive = sphere_agreement::<NaiveSpheres>(radius, distance, 20_000, 0x5eed_0006);
        eprintln!("r {radius} at {distance:e}: robust {robust:?}\n   naive {naive:?}");
        assert!(robust.grazing < robust.rays / 2, "{robust:?}");
        assert_eq!(
            (robust.wrong_hit, robust.wrong_t, robust.non_finite),
            (0, 0, 0),
            "r {radius} at {distance:e}: {robust:?}"
        );
        assert!(
            naive.wrong_hit > 0 && naive.wrong_t > 0,
            "r {radius} at {distance:e}: {naive:?}"
        );
    }
}

// ---------------------------------------------------------------------------------------
// Axis-aligned rays with +0 and -0 components, from origins on box faces and planes.

/// The 12 triangles of the box `[lo, hi]`.
fn cube(lo: Vec3, hi: Vec3) -> Vec<Triangle> {
    let c =
        |x: usize, y: usize, z: usize| Vec3::new([lo.x, hi.x][x], [lo.y, hi.y][y], [lo.z, hi.z][z]);
    let mut out = Vec::new();
    for axis in 0..3 {
        for side in 0..2 {
            // The four corners of the face with coordinate `side` on `axis`, in a cycle.
            let corner = |u: usize, v: usize| {
                let mut i = [0; 3];
                i[axis] = side;
                i[(axis + 1) % 3] = u;
                i[(axis + 2) % 3] = v;
                c(i[0], i[1], i[2])
            };
            out.push(Triangle::new(corner(0, 0), corner(1, 0), corner(1, 1)));
            out.push(Triangle::new(corner(0, 0), corner(1, 1), corner(0, 1)));
        }
    }
    out
}

/// The exact nearest hit (t >= t_min) of an axis-aligned ray with closed boxes: a box is
/// met when the ray's line touches it (boundary included), at the first of its faces across
/// the ray's axis that lies at t >= t_min.
fn boxes_exact(
    boxes: &[(Vec3, Vec3)],
    origin: Vec3,
    axis: usize,
    sign: f32,
    t_min: f32,
) -> Option<f32> {
    let mut best: Option<f32> = None;
    for &(lo, hi) in boxes {
        let touches = (0..3)
            .filter(|&b| b != axis)
            .all(|b| lo[b] <= origin[b] && origin[b] <= hi[b]);
        if !touches {
            continue;
        }
        for face in [lo[axis], hi[axis]] {
            let t = (face - origin[axis]) * sign; // exact: small integers times powers of two
            if t >= t_min && best.is_none_or(|b| t < b) {
                best = Some(t);
            }
        }
    }
    best
}

/// What the box-face rays found.
#[derive(Debug, Default, Clone, Copy)]
struct FaceRays {
    rays: usize,
    hits: usize,
    /// A NaN or infinite t or box interval end.
    non_finite: usize,
    /// Hit where the exact answer misses, or missed where it hits.
    wrong_hit: usize,
    /// t off the exact value by more than the bound.
    wrong_t: usize,
    /// `occluded` disagreed with `intersect`.
    wrong_occluded: usize,
}

/// Rays along the axes, each zero component as +0 and as -0, from points on the faces,
/// edges and corners of a grid of boxes (one mesh, so its BVH's boxes share those faces)
/// and on a plane under them, at scale `scale`.
fn face_rays<K: Kernel>(scale: f32) -> FaceRays {
    let mut boxes = Vec::new();
    for i in 0..3 {
        for j in 0..2 {
            for k in 0..3 {
                let lo = Vec3::new(2.0 * i as f32, 2.0 * j as f32, 2.0 * k as f32) * scale;
                boxes.push((lo, lo + Vec3::splat(scale)));
            }
        }
    }
    let floor = -scale;
    let mut objects = vec![
        ronray::scene::Object {
            shape: Shape::Mesh(Mesh::new(
                boxes.iter().flat_map(|&(lo, hi)| cube(lo, hi)).collect(),
            )),
            shader: ronray::shade::ShaderId(0),
        },
        ronray::scene::Object {
            shape: Shape::Plane(ronray::geom::Plane::new(
                Vec3::Y,
                Vec3::new(0.0, floor, 0.0),
            )),
            shader: ronray::shade::ShaderId(0),
        },
    ];
    let accel = Accel::build(&mut objects, SplitMethod::Sah);
    let mut scratch = Scratch::default();
    let mut out = FaceRays::default();
    let t_min = 1e-5 * scale;
    // Points on the faces of box 0 and box 13 (the middle one), at eighths of a side,
    // boundary included, and on the plane.
    let mut origins = Vec::new();
    for &(lo, hi) in [boxes[0], boxes[13]].iter() {
        for axis in 0..3 {
            for face in [lo[axis], hi[axis]] {
                for u in [0, 1, 3, 8] {
                    for v in [0, 5, 8] {
                        let mut p = Vec3::ZERO;
                        p[axis] = face;
                        p[(axis + 1) % 3] =
                            lo[(axis + 1) % 3] + (hi - lo)[(axis + 1) % 3] * u as f32 / 8.0;
                        p[(axis + 2) % 3] =
                            lo[(axis + 2) % 3] + (hi - lo)[(axis + 2) % 3] * v as f32 / 8.0;
                        origins.push(p);
                    }
                }
            }
        }
    }
    for x in [0.0, 0.5, 2.0, 4.25] {
        for z in [0.0, 1.0, 2.5] {
            origins.push(Vec3::new(x * scale, floor, z * scale));
        }
    }
    for origin in origins {
        for axis in 0..3 {
            for sign in [1.0f32, -1.0] {
                for zeros in 0..4 {
                    let mut dir = Vec3::new(
                        if zeros & 1 == 0 { 0.0 } else { -0.0 },
                        if zeros & 2 == 0 { 0.0 } else { -0.0 },
                        0.0,
                    );
                    // Put the two signed zeros on the other axes, the unit on `axis`.
                    let (z0, z1) = (dir.x, dir.y);
                    dir[(axis + 1) % 3] = z0;
                    dir[(axis + 2) % 3] = z1;
                    dir[axis] = sign;
                    let ray = Ray::new(origin, dir);
                    out.rays += 1;
                    let q = ronray::geom::RayQuery::new(ray);
                    for &(lo, hi) in &boxes {
                        if let Some((t0, t1)) =
                            ronray::geom::Aabb::new(lo, hi).intersect(&q, t_min, f32::INFINITY)
                            && (t0.is_nan() || t1.is_nan())
                        {
                            out.non_finite += 1;
                        }
                    }
                    let mut exact = boxes_exact(&boxes, origin, axis, sign, t_min);
                    // The plane y = floor: crossed by rays along y, from off the plane.
                    if axis == 1 && origin.y != floor {
                        let t = (floor - origin.y) * sign;
                        if t >= t_min && exact.is_none_or(|e| t < e) {
                            exact = Some(t);
                        }
                    }
                    let got =
                        accel.intersect::<K>(&objects, &ray, t_min, f32::INFINITY, &mut scratch);
                    let occluded =
                        accel.occluded::<K>(&objects, &ray, t_min, f32::INFINITY, &mut scratch);
                    if occluded != got.is_some() {
                        out.wrong_occluded += 1;
                    }
                    match (got, exact) {
                        (Some(h), _) if !h.t.is_finite() || !h.bary.is_finite() => {
                            out.non_finite += 1
                        }
                        (Some(h), Some(e)) => {
                            out.hits += 1;
                            if (h.t - e).abs() > 4.0 * f32::EPSILON * e.max(scale) {
                                out.wrong_t += 1;
                            }
                        }
                        (None, None) => {}
                        _ => out.wrong_hit += 1,
                    }
                }
            }
        }
    }
    out
}

/// Axis-aligned rays with +0 and -0 components from points on box faces, edges and corners
/// and on a plane, at three scales: no NaN, hit or miss as the exact answer, t within 4
/// ulps of the exact value (`4 eps max(t, size)`). The plain slab test loses boxes.
#[test]
fn axis_aligned_rays_on_faces_and_planes() {
    use ronray::geom::numerics::NaiveBoxes;
    for scale in [1.0, 1e-3, 1e4] {
        let robust = face_rays::<Robust>(scale);
        let naive = face_rays::<NaiveBoxes>(scale);
        eprintln!("scale {scale:e}: robust {robust:?}\n   naive boxes {naive:?}");
        assert!(robust.hits > robust.rays / 2, "{robust:?}");
        assert_eq!(
            (
                robust.non_finite,
                robust.wrong_hit,
                robust.wrong_t,
                robust.wrong_occluded
            ),
            (0, 0, 0, 0),
            "scale {scale:e}: {robust:?}"
        );
        assert!(
            naive.wrong_hit > 0,
            "scale {scale:e}: the plain slab test lost nothing: {naive:?}"
        );
    }
}

// ---------------------------------------------------------------------------------------
// Degenerate input inside a mesh.

/// An octahedron (8 good triangles) with degenerate faces mixed in: repeated indices, three
/// vertices on one line, a vertex repeated under another index, a quad with a repeated
/// corner, and one very thin sliver that still has an area.
const DEGENERATE_OBJ: &str = "\
# octahedron
v 1 0 0
v -1 0 0
v 0 1 0
v 0 -1 0
v 0 0 1
v 0 0 -1
f 1 3 5
f 3 2 5
f 2 4 5
f 4 1 5
f 3 1 6
f 2 3 6
f 4 2 6
f 1 4 6
# degenerate: repeated indices
f 1 1 3
f 5 5 5
# degenerate: on one line
v 0.25 0.25 0.25
v 0.5 0.5 0.5
v 0.75 0.75 0.75
f 7 8 9
# degenerate: the same point under another index
v 1 0 0
f 1 10 3
# a quad with a repeated corner: one good triangle and one without area
f 2 4 4 6
# a sliver: an area of about 1e-7
v -0.5 1.2 0.3
v 0.5 1.2 0.3
v 0.0 1.2 0.3000001
f 11 12 13
";

/// The scene around a mesh of `DEGENERATE_OBJ` at `scale`: Phong lit, with a floor.
fn degenerate_scene(scale: f64) -> String {
    format!(
        r#"Scene(
    camera: (position: (0.3, 0.8, -4), look_at: (0, 0, 0), up: (0, 1, 0), distance: 1, width: 1, height: 0.75),
    image: (width: 160, height: 120, samples: 2),
    lights: [Point(position: (-3, 4, -5), color: (1, 1, 1)), Point(position: (2, 1, -1), color: (0.5, 0.5, 0.5))],
    shaders: {{
        "lit": Phong(inner: SingleColor((0.8, 0.3, 0.2)), ambient: (0.05, 0.05, 0.05),
                     diffuse: 0.8, specular: 0.5, shininess: 20, two_sided: true),
        "floor": Phong(inner: SingleColor((0.5, 0.5, 0.5)), ambient: (0.05, 0.05, 0.05),
                       diffuse: 0.8, specular: 0, shininess: 1),
    }},
    objects: [
        Mesh(file: "degenerate.obj", scale: {scale:?}, offset: (0, 0, 0), shader: "lit"),
        Plane(normal: (0, 1, 0), point: (0, -1.5, 0), shader: "floor"),
    ],
)"#
    )
}

/// Renders every camera sample of `scene` with kernel `K`, checking the hit record and the
/// colour; returns (samples, samples that hit the mesh, non-finite values).
fn render_checked<K: Kernel>(scene: &Scene, accel: &Accel) -> (usize, usize, usize) {
    let img = &scene.image;
    let sampler = Sampler::new(img.width, img.height, img.samples, img.pattern);
    let tracer = Tracer::<K>::new(scene, accel);
    let mut counts = RayCounts::default();
    let mut scratch = Scratch::default();
    let (mut samples, mut mesh_hits, mut bad) = (0, 0, 0);
    for py in 0..img.height {
        for px in 0..img.width {
            if !tracer.pixel(px, py, &mut counts, &mut scratch).is_finite() {
                bad += 1;
            }
            for (x, y) in sampler.points(px, py) {
                samples += 1;
                let ray = scene.camera.ray(x, y);
                if let Some(isect) =
                    accel.intersect::<K>(&scene.objects, &ray, 1e-5, f32::INFINITY, &mut scratch)
                {
                    let object = &scene.objects[isect.object as usize];
                    mesh_hits += usize::from(matches!(object.shape, Shape::Mesh(_)));
                    let hit = object.shape.surface(&isect, &ray, true);
                    if !(finite(&hit, isect.t) && hit.uv.is_finite() && isect.bary.is_finite()) {
                        bad += 1;
                    }
                    if !tracer
                        .trace(&ray, &mut counts, &mut scratch)
                        .to_vec()
                        .is_finite()
                    {
                        bad += 1;
                    }
                }
            }
        }
    }
    (samples, mesh_hits, bad)
}

/// An OBJ with zero-area faces (repeated indices, collinear corners, a point repeated under
/// another index, a quad with a repeated corner) among good ones, at scales from 1e-25 to
/// 1e12, mirrored, and collapsed by a scale of 0: the loader keeps every triangle with an
/// area and says how many it skipped; rendering meets no NaN and no panic.
#[test]
fn degenerate_meshes_render_without_nan_and_say_what_was_skipped() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("numerics");
    std::fs::create_dir_all(&dir).expect("the target folder is writable");
    std::fs::write(dir.join("degenerate.obj"), DEGENERATE_OBJ).expect("writable");
    for scale in [1.0, -1.0, 0.0, 1e-12, 1e-25, 1e12] {
        let text = degenerate_scene(scale);
        // In world space, where the sliver (1e-7 wide near the origin) keeps its area; in
        // the camera's space, 4 units away, f32 rounds it flat.
        let space = ronray::render::RenderingSpace::World;
        let loaded =
            ronray::scene::load_str_in(SourceText::new("degenerate.ron", text), &dir, space)
                .unwrap_or_else(|e| panic!("scale {scale}: {e:?}"));
        let warnings: Vec<String> = loaded
            .warnings
            .iter()
            .map(|w| format!("{}: {}", w.code, w.message))
            .collect();
        let mut scene = loaded.scene;
        let Shape::Mesh(mesh) = &scene.objects[0].shape else {
            panic!("the first object is the mesh")
        };
        let kept = mesh.len();
        let accel = Accel::build(&mut scene.objects, SplitMethod::Sah);
        let robust = render_checked::<Robust>(&scene, &accel);
        let naive = render_checked::<Naive>(&scene, &accel);
        eprintln!(
            "scale {scale:e}: kept {kept}, {warnings:?}\n   (samples, on the mesh, non-finite) robust {robust:?}, naive {naive:?}"
        );
        let has = |text: &str| warnings.iter().any(|w| w.contains(text));
        if scale == 0.0 {
            assert_eq!(kept, 0);
            assert!(
                has("nonpositive_scale: mesh scale 0.0 collapses the mesh to a point"),
                "{warnings:?}"
            );
        } else {
            // 8 faces of the octahedron, the quad's good half and the sliver.
            assert_eq!(kept, 10, "scale {scale:e}: {warnings:?}");
            assert!(
                has(
                    "degenerate_triangles: skipped 5 of 15 triangles in `degenerate.obj`: they have no area"
                ),
                "scale {scale:e}: {warnings:?}"
            );
            assert_eq!(has("nonpositive_scale"), scale < 0.0, "{warnings:?}");
        }
        if scale.abs() == 1.0 {
            assert!(robust.1 > 1000, "the mesh is in view: {robust:?}");
        }
        assert_eq!(
            (robust.2, naive.2),
            (0, 0),
            "scale {scale:e}: non-finite values"
        );
    }
}

// ---------------------------------------------------------------------------------------
// Grazing rays on planes: no NaN, hit or miss and t as an f64 reference.

/// Planes through points up to 1e6 from the origin, hit by rays from 1e-3 .. 1e3 away at
/// angles from 1e-8 to 1 radian: outside the bands where f32 rounding may decide either way
/// (`dir . n` within 4 ulps of the spec's EPS, the origin's distance from the plane within
/// the rounding of `origin . n`, t within 4 ulps of EPS), hit or miss is the f64 answer
/// of the spec's rule, and t is within the rounding of its numerator and denominator.
#[test]
fn grazing_rays_on_planes_agree_with_f64() {
    use ronray::geom::Plane;
    let eps = 1e-5f64;
    let mut rng = Rng::seeded(0x5eed_0007);
    let (mut rays, mut banded, mut hits) = (0, 0, 0);
    for _ in 0..50_000 {
        let n = vec3(rng.unit()).normalize();
        let point = vec3(rng.unit() * rng.log_uniform(-3.0, 6.0, false));
        let plane = Plane::new(n, point);
        let (n64, d64) = (n.as_dvec3(), f64::from(plane.distance()));
        // A direction at angle 10^-8 .. 1 to the plane, towards or away from it.
        let tangent = {
            let w = rng.unit();
            (w - n64 * w.dot(n64)).normalize()
        };
        let angle = rng.log_uniform(-8.0, 0.0, true);
        let dir = vec3(tangent * angle.cos() + n64 * angle.sin()).normalize();
        let height = rng.log_uniform(-3.0, 3.0, true);
        let origin = vec3(point.as_dvec3() + n64 * height + tangent * rng.range(-1e3, 1e3));
        let ray = Ray::new(origin, dir);
        rays += 1;
        let t32 = plane.intersect(&ray, 1e-5, f32::INFINITY);
        assert!(t32.is_none_or(f32::is_finite), "{ray:?}: t {t32:?}");
        let (o, d) = (origin.as_dvec3(), dir.as_dvec3());
        let denom = d.dot(n64);
        let num = d64 - o.dot(n64);
        let num_band = 4.0 * U * (o.abs().dot(n64.abs()) + d64.abs());
        let denom_band = 4.0 * U;
        let t64 = num / denom;
        if (denom.abs() - eps).abs() <= denom_band
            || num.abs() <= num_band
            || (t64 - eps).abs() <= 4.0 * U * eps
        {
            banded += 1;
            continue;
        }
        let expect = (denom.abs() > eps && t64 >= eps).then_some(t64);
        match (t32, expect) {
            (Some(t), Some(e)) => {
                hits += 1;
                let bound = num_band / denom.abs() + (denom_band / denom.abs() + 4.0 * U) * e;
                assert!(
                    (f64::from(t) - e).abs() <= bound,
                    "{ray:?}: t {t} not {e} (bound {bound})"
                );
            }
            (None, None) => {}
            (got, _) => panic!("{ray:?}: f32 says {got:?}, f64 says {expect:?}"),
        }
    }
    eprintln!("{rays} rays, {banded} in a rounding band, {hits} hits");
    assert!(hits > rays / 5 && banded < rays / 10);
}

// ---------------------------------------------------------------------------------------
// Scale-free rendering: any scale, far from the origin, no panic, no lost geometry.

/// The sweep scene: a Phong floor, a sphere, a triangle and a closed mesh (the pyramid), one
/// light, 64 x 48 with one sample per pixel. Every position is multiplied by `scale` and
/// then moved by `(moved, moved / 2, -moved)`; sizes (radius, mesh scale) are multiplied by
/// `scale`, and so is the film when `film_scaled` (else it stays `distance: 2, width: 1.6`,
/// which gives the same field of view).
fn sweep_scene(scale: f64, moved: f64, film_scaled: bool) -> String {
    let p = |x: f64, y: f64, z: f64| {
        format!(
            "({:e}, {:e}, {:e})",
            x * scale + moved,
            y * scale + moved / 2.0,
            z * scale - moved
        )
    };
    let f = if film_scaled { scale } else { 1.0 };
    format!(
        r#"Scene(
    camera: (position: {cam}, look_at: {look}, up: (0, 1, 0),
             distance: {d:e}, width: {w:e}, height: {h:e}),
    image: (width: 64, height: 48, samples: 1),
    lights: [Point(position: {light}, color: (1, 1, 1))],
    shaders: {{
        "floor": Phong(inner: SingleColor((0.8, 0.8, 0.8)), ambient: (0.1, 0.1, 0.1), diffuse: 0.8, specular: 0.3, shininess: 10),
        "red": Phong(inner: SingleColor((1, 0.1, 0.1)), ambient: (0.05, 0.05, 0.05), diffuse: 0.6, specular: 1.0, shininess: 20),
        "yellow": Phong(inner: SingleColor((1, 1, 0)), ambient: (0.05, 0.05, 0.05), diffuse: 0.7, specular: 0.5, shininess: 30),
        "orange": Phong(inner: SingleColor((1, 0.5, 0)), ambient: (0.05, 0.05, 0.05), diffuse: 0.9, specular: 0.5, shininess: 50),
    }},
    objects: [
        Plane(normal: (0, 1, 0), point: {floor}, shader: "floor"),
        Sphere(center: {center}, radius: {r:e}, shader: "red"),
        Triangle(a: {ta}, b: {tb}, c: {tc}, shader: "yellow"),
        Mesh(file: "models/pyramid.obj", scale: {ms:e}, offset: {mo}, shader: "orange"),
    ],
)"#,
        cam = p(0.5, 2.5, -6.0),
        look = p(0.0, 0.6, 0.0),
        d = 2.0 * f,
        w = 1.6 * f,
        h = 1.2 * f,
        light = p(-4.0, 6.0, -5.0),
        floor = p(0.0, 0.0, 0.0),
        center = p(1.0, 1.0, 0.5),
        r = scale,
        ta = p(-2.6, 0.3, -0.8),
        tb = p(-0.6, 0.3, -1.2),
        tc = p(-1.5, 2.1, -0.6),
        ms = 1.3 * scale,
        mo = p(-1.4, 0.0, 1.6),
    )
}

/// Renders `text` with `method`, catching a panic as an `Err` with its message.
fn render_text(name: &str, text: &str, method: SplitMethod) -> Result<RgbImage, String> {
    let mut scene = match ronray::scene::load_str(SourceText::new(name, text), root()) {
        Ok(loaded) => loaded.scene,
        Err(e) => {
            let first = e.diagnostics.first().map(|d| d.message.clone());
            return Err(format!("refused: {}", first.unwrap_or_default()));
        }
    };
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let accel = Accel::build(&mut scene.objects, method);
        ronray::render::render(&scene, &accel, &RenderOptions::default())
            .expect("the render starts")
            .image
    }))
    .map_err(|e| {
        let why = e
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| e.downcast_ref::<&str>().map(|s| (*s).to_owned()))
            .unwrap_or_default();
        format!("panicked: {why}")
    })
}

/// The sweep's tolerance: mean absolute difference at most 1/255, at most 0.5 % of the
/// pixels off by more than 16.
const SWEEP: Tolerance = Tolerance {
    threshold: 16,
    max_mean: Some(1.0),
    max_share_over: Some(0.005),
    ..Tolerance::REPORT_ONLY
};

/// What went wrong with one sweep case, or `None`.
fn sweep_case(reference: &RgbImage, scale: f64, moved: f64, film_scaled: bool) -> Option<String> {
    let name = format!("sweep scale {scale:e} moved {moved:e} film scaled {film_scaled}");
    match render_text(
        &name,
        &sweep_scene(scale, moved, film_scaled),
        SplitMethod::Sah,
    ) {
        Err(why) => Some(format!("{name}: {why}")),
        Ok(img) => {
            let v = SWEEP.check(reference, &img, None).expect("same size");
            eprintln!(
                "{name}: mean {:.3}/255, {} pixels off by > 16, largest difference {}",
                v.metrics.mean_abs, v.metrics.pixels_over, v.metrics.max_diff
            );
            (!v.violations.is_empty()).then(|| {
                format!(
                    "{name}: mean {:.2}/255, {} pixels of {} off by > 16",
                    v.metrics.mean_abs,
                    v.metrics.pixels_over,
                    img.width * img.height
                )
            })
        }
    }
}

/// The picture of the sweep scene at scale 1 at the origin, and a check that it shows
/// every object (so that no case can pass on an empty picture).
fn sweep_reference() -> RgbImage {
    let img = render_text("sweep", &sweep_scene(1.0, 0.0, true), SplitMethod::Sah)
        .expect("scale 1 renders");
    let colours: std::collections::HashSet<[u8; 3]> = (0..img.height)
        .flat_map(|y| (0..img.width).map(move |x| (x, y)))
        .map(|(x, y)| img.get(x, y))
        .collect();
    assert!(colours.len() > 100, "the sweep picture is nearly flat");
    img
}

/// The sweep scene scaled by every power of ten from 1e-18 to 1e18 (README claims 1e-9 ..
/// 1e18), with the film scaled along and with the film kept small: each renders the
/// scale-1 picture. Past that, at 1e19 and 1e20, the scene is refused or warned about
/// (`beyond_f32_range`): a wrong picture there is never a silent one.
#[test]
fn every_scale_renders_the_scale_1_picture() {
    let reference = sweep_reference();
    let failures: Vec<String> = (-18..=18)
        .flat_map(|e| [(e, true), (e, false)])
        .filter_map(|(e, film)| sweep_case(&reference, 10f64.powi(e), 0.0, film))
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    for s in [1e19, 1e20] {
        let text = sweep_scene(s, 0.0, true);
        match ronray::scene::load_str(SourceText::new("beyond", &text), root()) {
            Err(_) => {}
            Ok(loaded) => assert!(
                loaded.warnings.iter().any(|w| w.code
                    == ronray::scene::Code::Warning(ronray::scene::Warning::BeyondF32Range)),
                "scale {s:e} loads without a warning: {:?}",
                loaded.warnings
            ),
        }
    }
}

/// The bunny on a floor triangle under a point light (shadows, Phong), every length scaled
/// by `10^e` with its camera: below about 1e-23 the watertight test's edge functions
/// underflow f32 and are taken again in f64 (README, "Any scale"), so the picture is the
/// one at scale 1, byte for byte, down to 1e-33.
#[test]
fn tiny_meshes_render_the_scale_1_picture() {
    let scene = |e: i32| {
        format!(
            r#"Scene(
    camera: (position: (0, 4e{e}, -10e{e}), look_at: (0, 2e{e}, 0), up: (0, 1, 0), distance: 3e{e}, width: 4e{e}, height: 3e{e}),
    image: (width: 64, height: 48),
    lights: [Point(position: (-10e{e}, 10e{e}, -10e{e}), color: (1, 1, 1))],
    shaders: {{ "g": Phong(inner: SingleColor((0, 1, 0)), ambient: (0.05, 0.05, 0.05), diffuse: 1.0, specular: 0.5, shininess: 50) }},
    objects: [
        Mesh(file: "models/bunny.obj", scale: 25e{e}, offset: (0, 0, 0), shader: "g"),
        Triangle(a: (-30e{e}, 0, -30e{e}), b: (30e{e}, 0, -30e{e}), c: (0, 0, 30e{e}), shader: "g"),
    ],
)"#
        )
    };
    let reference = render_text("tiny 1e0", &scene(0), SplitMethod::Sah).expect("scale 1 renders");
    let lit = (0..reference.height)
        .flat_map(|y| (0..reference.width).map(move |x| (x, y)))
        .filter(|&(x, y)| reference.get(x, y)[1] > 40)
        .count();
    assert!(
        lit > 500,
        "the bunny and floor are missing at scale 1 ({lit} lit pixels)"
    );
    for e in [-25, -30, -33] {
        let img = render_text(&format!("tiny 1e{e}"), &scene(e), SplitMethod::Sah)
            .unwrap_or_else(|why| panic!("1e{e}: {why}"));
        assert!(img == reference, "scale 1e{e} renders another picture");
    }
}

/// The sweep scene moved 1e4 .. 1e7 from the origin (each power of ten and 2.5 and 5 times
/// it, film small): each renders the picture it gives at the origin.
#[test]
fn scenes_far_from_the_origin_render_the_picture_at_the_origin() {
    let reference = sweep_reference();
    let failures: Vec<String> = (4..=7)
        .flat_map(|e| [1.0, 2.5, 5.0].map(|m| m * 10f64.powi(e)))
        .filter(|&d| d <= 1e7)
        .flat_map(|d| [d, -d])
        .filter_map(|d| sweep_case(&reference, 1.0, d, false))
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The SAH and the spec's trees give the same bytes over the scale sweep and far from the
/// origin: hits at equal distance are resolved alike whatever the tree.
#[test]
fn sah_and_spec_trees_give_the_same_image_at_every_scale() {
    let cases = (-9..=18)
        .map(|e| (10f64.powi(e), 0.0))
        .chain((4..=7).map(|e| (1.0, 10f64.powi(e))));
    let mut failures = Vec::new();
    for (scale, moved) in cases {
        let text = sweep_scene(scale, moved, false);
        let name = format!("sweep scale {scale:e} moved {moved:e}");
        let (sah, spec) = match (
            render_text(&name, &text, SplitMethod::Sah),
            render_text(&name, &text, SplitMethod::Spec),
        ) {
            (Ok(sah), Ok(spec)) => (sah, spec),
            (Err(why), _) | (_, Err(why)) => {
                failures.push(format!("{name}: {why}"));
                continue;
            }
        };
        let m = ronray::compare::compare(&sah, &spec, None, 0).expect("same size");
        if m.pixels_over > 0 {
            failures.push(format!(
                "{name}: {} pixels differ, by up to {}",
                m.pixels_over, m.max_diff
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Issue 10's panic: a 5e6 cube seen from 8e7 away with a small film panicked in the BVH
/// (a NaN ray direction entered the empty slots of a wide node). It renders, with both
/// trees, and shows what the same scene a million times smaller shows.
#[test]
fn far_camera_and_huge_cube_render_without_panic() {
    let scene = |s: f64, samples: u32| {
        format!(
            r#"Scene(
    camera: (position: (0, {:e}, {:e}), look_at: (0, {:e}, 0), up: (0, 1, 0),
             distance: 2, width: 1.6, height: 1.2),
    image: (width: 32, height: 24, samples: {samples}),
    objects: [ Mesh(file: "tests/data/cube.obj", scale: {:e}, offset: (0, 0, 0), shader: SingleColor((1, 1, 1))) ],
)"#,
            3e7 * s,
            -8e7 * s,
            1e7 * s,
            5e6 * s
        )
    };
    for samples in [1, 2, 3] {
        let small = render_text("small", &scene(1e-6, samples), SplitMethod::Sah).unwrap();
        let white = small
            .pixels
            .chunks(3)
            .filter(|p| p == &[255, 255, 255])
            .count();
        assert!(
            white >= 4,
            "samples {samples}: the cube shows in {white} pixels"
        );
        for method in [SplitMethod::Sah, SplitMethod::Spec] {
            let img = render_text("issue-10-panic", &scene(1.0, samples), method)
                .unwrap_or_else(|p| panic!("samples {samples}, {method:?}: {p}"));
            let m = ronray::compare::compare(&small, &img, None, 0).unwrap();
            assert_eq!(
                m.pixels_over, 0,
                "samples {samples}, {method:?}: {} pixels differ from the scene at 1e-6",
                m.pixels_over
            );
        }
    }
}

mod scale_free_props {
    use super::*;
    use proptest::prelude::*;
    use proptest::test_runner::{Config, FileFailurePersistence, RngSeed};

    /// A random scene of the sweep's kind, lit by a point, a sphere and a rectangle light:
    /// every size and position a log-uniform scale
    /// (1e-9 .. 1e18), moved by up to 1e7 (log-uniform) times that scale along each axis,
    /// the camera anywhere around it looking at a random point near the scene, with a random
    /// up and film.
    fn scene_text(
        scale_exp: f64,
        moved: [f64; 3],
        eye: [f64; 3],
        look: [f64; 3],
        up: [f64; 3],
        film: [f64; 3],
    ) -> String {
        let s = 10f64.powf(scale_exp);
        let q = |v: [f64; 3]| {
            format!(
                "({:e}, {:e}, {:e})",
                v[0] * s + moved[0] * s,
                v[1] * s + moved[1] * s,
                v[2] * s + moved[2] * s
            )
        };
        let film_s = if film[2] > 0.0 { s } else { 1.0 };
        format!(
            r#"Scene(
    camera: (position: {eye}, look_at: {look}, up: ({:e}, {:e}, {:e}),
             distance: {:e}, width: {:e}, height: {:e}),
    image: (width: 12, height: 9, samples: 2),
    lights: [
        Point(position: {light}, color: (1, 1, 1)),
        Sphere(center: {sphere_light}, radius: {r:e}, color: (0.5, 0.5, 0.5), samples: 2),
        Rect(corner: {rect_light}, u: ({r:e}, 0, 0), v: (0, {r:e}, {r:e}), color: (0.5, 0.5, 0.5), samples: (2, 1)),
    ],
    shaders: {{ "p": Phong(inner: SingleColor((0.8, 0.7, 0.6)), ambient: (0.1, 0.1, 0.1), diffuse: 0.8, specular: 0.5, shininess: 20) }},
    objects: [
        Plane(normal: (0, 1, 0), point: {floor}, shader: "p"),
        Sphere(center: {center}, radius: {r:e}, shader: "p"),
        Triangle(a: {ta}, b: {tb}, c: {tc}, shader: "p"),
        Mesh(file: "tests/data/cube.obj", scale: {r:e}, offset: {mo}, shader: "p"),
    ],
)"#,
            up[0],
            up[1],
            up[2],
            film[0] * film_s,
            film[1] * film_s,
            film[1] * 0.75 * film_s,
            eye = q(eye),
            look = q(look),
            light = q([-4.0, 6.0, -5.0]),
            sphere_light = q([3.0, 5.0, -4.0]),
            rect_light = q([-1.0, 7.0, 2.0]),
            floor = q([0.0, 0.0, 0.0]),
            center = q([1.0, 1.0, 0.5]),
            r = s,
            ta = q([-2.6, 0.3, -0.8]),
            tb = q([-0.6, 0.3, -1.2]),
            tc = q([-1.5, 2.1, -0.6]),
            mo = q([-1.4, 0.0, 1.6]),
        )
    }

    fn signed_log(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
        prop_oneof![
            1 => Just(0.0),
            4 => (any::<bool>(), lo..hi).prop_map(|(n, e)| if n { -(10f64.powf(e)) } else { 10f64.powf(e) }),
        ]
    }

    fn vec_in(r: f64) -> impl Strategy<Value = [f64; 3]> {
        [-r..r, -r..r, -r..r]
    }

    fn config() -> Config {
        Config {
            cases: std::env::var("PROPTEST_CASES")
                .ok()
                .and_then(|c| c.parse().ok())
                .unwrap_or(2000),
            failure_persistence: Some(Box::new(FileFailurePersistence::Direct(
                "tests/numerics.proptest-regressions",
            ))),
            rng_seed: RngSeed::Fixed(0x0010_5ca1e),
            ..Config::default()
        }
    }

    proptest! {
        #![proptest_config(config())]

        /// A scene that validates renders without a panic, with unit camera rays and
        /// finite samples everywhere.
        #[test]
        fn scenes_that_validate_render_without_panic_or_nan(
            scale_exp in -9.0f64..18.0,
            moved in [signed_log(0.0, 7.0), signed_log(0.0, 7.0), signed_log(0.0, 7.0)],
            eye in vec_in(20.0),
            look in vec_in(3.0),
            up in vec_in(1.0),
            film in [0.01f64..10.0, 0.01f64..10.0, -1.0f64..1.0],
        ) {
            let text = scene_text(scale_exp, moved, eye, look, up, film);
            let Ok(loaded) = ronray::scene::load_str(SourceText::new("prop", &text), root()) else {
                // Refused (for instance an up along the view): nothing to render.
                return Ok(());
            };
            let mut scene = loaded.scene;
            let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                let accel = Accel::build(&mut scene.objects, SplitMethod::Sah);
                let img = &scene.image;
                let sampler = Sampler::new(img.width, img.height, img.samples, img.pattern);
                let tracer = Tracer::<Robust>::new(&scene, &accel);
                let (mut counts, mut scratch) = (RayCounts::default(), Scratch::default());
                let mut bad = None;
                for py in 0..img.height {
                    for px in 0..img.width {
                        for (x, y) in sampler.points(px, py) {
                            let ray = scene.camera.ray(x, y);
                            let c = tracer.trace(&ray, &mut counts, &mut scratch).to_vec();
                            let unit = (ray.dir.length() - 1.0).abs() < 1e-5;
                            if bad.is_none() && !(unit && ray.origin.is_finite() && c.is_finite()) {
                                bad = Some(format!("pixel ({px}, {py}): {ray:?} gives {c}"));
                            }
                        }
                    }
                }
                bad
            }));
            match outcome {
                Err(_) => prop_assert!(false, "panicked on\n{text}"),
                Ok(Some(bad)) => prop_assert!(false, "{bad} in\n{text}"),
                Ok(None) => {}
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// Mirrors and glass: reflection and refraction rays leave their surface for good.

/// Reflection and refraction rays spawned by the tracer ([`ronray::render::secondary_origin`])
/// from spheres (radius 1e-3 .. 1e5, centres up to ten radii from the origin) and triangles
/// of the same sizes never meet their surface again where they left it: outward rays miss
/// it, a ray refracted into a sphere starts inside and leaves it only across the chord
/// (at least half the chord's analytic length away), and so does one reflected inside.
#[test]
fn reflection_and_refraction_rays_never_rehit_their_surface() {
    use ronray::geom::triangle::intersect_watertight;
    use ronray::geom::{Sphere, Triangle};
    use ronray::render::secondary_origin;
    use ronray::shade::Dielectric;
    let glass = Dielectric::try_new(1.5, Vec3::ONE).unwrap();
    let mut rng = Rng::seeded(0x5eed_0012);
    let (mut spawned, mut rehits) = (0usize, Vec::new());
    for exp in -3..=5 {
        let scale = 10f64.powi(exp);
        for _ in 0..2_000 {
            // A sphere, hit from outside.
            let center = vec3(rng.unit() * scale * rng.f64() * 10.0);
            let radius = (scale * (0.5 + rng.f64())) as f32;
            let s = Sphere::new(center, radius);
            let c = center.as_dvec3();
            let target = c + rng.unit() * f64::from(radius);
            let mut away = rng.unit();
            if away.dot(target - c) < 0.0 {
                away = -away;
            }
            let origin = vec3(target + away * f64::from(radius) * (0.1 + 3.0 * rng.f64()));
            let Some(dir) = (vec3(target) - origin).try_normalize() else {
                continue;
            };
            let ray = Ray::new(origin, dir);
            let Some(t) = s.intersect(&ray, 0.0, f32::INFINITY) else {
                continue;
            };
            let (point, point_error) = s.hit_point(&ray, t);
            let n = s.normal(point);
            let hit = SurfaceHit::new(point, point_error, n, Vec2::ZERO);
            // Reflected outwards: no hit on the sphere at all.
            let w = dir.reflect(n).normalize();
            let (o, t_min) = secondary_origin::<Robust>(&hit, w);
            spawned += 1;
            if s.intersect(&Ray::new(o, w), t_min, f32::INFINITY).is_some() {
                rehits.push(format!("sphere r {radius} reflected"));
            }
            // Refracted inwards: inside, and out only across the chord.
            let scatter = glass.scatter(dir, n);
            if !scatter.entering {
                // A ray grazing the sphere so closely that it meets the normal at 90
                // degrees or more after rounding: it does not enter.
                continue;
            }
            let Some(w) = scatter.refracted else {
                panic!("entering glass never reflects totally");
            };
            let (o, t_min) = secondary_origin::<Robust>(&hit, w);
            spawned += 1;
            let inward = Ray::new(o, w);
            let chord = 2.0 * f64::from(radius) * f64::from(-w.dot(n)).max(0.0);
            match s.exit(&inward, t_min) {
                Some(t) if f64::from(t) >= 0.5 * chord => {}
                other => {
                    rehits.push(format!(
                        "sphere r {radius} refracted: exit {other:?}, chord {chord}"
                    ));
                    continue;
                }
            }
            if s.intersect(&inward, t_min, f32::INFINITY).is_some() {
                rehits.push(format!("sphere r {radius}: seen from inside"));
            }
        }
        for _ in 0..2_000 {
            // A triangle, hit from either side; left by reflection and refraction.
            let at = rng.unit() * scale * rng.f64() * 10.0;
            let corners: [Vec3; 3] = std::array::from_fn(|_| vec3(at + rng.unit() * scale));
            let tri = Triangle::new(corners[0], corners[1], corners[2]);
            if tri.is_degenerate() {
                continue;
            }
            let (a, b, cc) = (tri.a.as_dvec3(), tri.b.as_dvec3(), tri.c.as_dvec3());
            let (u, v) = (rng.f64() * 0.5, rng.f64() * 0.5);
            let target = a + (b - a) * u + (cc - a) * v;
            let origin = vec3(target + rng.unit() * scale * (0.1 + 3.0 * rng.f64()));
            let Some(dir) = (vec3(target) - origin).try_normalize() else {
                continue;
            };
            let ray = Ray::new(origin, dir);
            let Some(h) = intersect_watertight(tri.a, tri.b, tri.c, &ray, 0.0, f32::INFINITY)
            else {
                continue;
            };
            let (point, point_error) = tri.hit_point(h.bary);
            let hit = SurfaceHit::new(point, point_error, tri.normal(), h.bary);
            let scatter = glass.scatter(dir, hit.normal);
            let reflected = dir.reflect(hit.normal).normalize();
            for w in std::iter::once(reflected).chain(scatter.refracted) {
                let (o, t_min) = secondary_origin::<Robust>(&hit, w);
                spawned += 1;
                let again = intersect_watertight(
                    tri.a,
                    tri.b,
                    tri.c,
                    &Ray::new(o, w),
                    t_min,
                    f32::INFINITY,
                );
                if let Some(again) = again {
                    rehits.push(format!("triangle at scale {scale}: t {}", again.t));
                }
            }
        }
    }
    assert!(spawned > 40_000, "only {spawned} rays spawned");
    assert!(
        rehits.is_empty(),
        "{} of {spawned}: {:?}",
        rehits.len(),
        &rehits[..rehits.len().min(5)]
    );
}

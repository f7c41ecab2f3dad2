//! Property tests of the intersection routines (README, "Numerical robustness"):
//!
//! * a reported hit point lies on the surface: within its own error bound (projected on the
//!   normal, the distance `offset_ray_origin` moves a spawned ray's origin), and within
//!   [`REL`] of the size of its coordinates;
//! * the nearest hit through the BVHs equals the nearest hit of a brute-force loop over
//!   every object, and `occluded` agrees with it.
//!
//! The seed and the case counts are fixed, so a run is repeatable and takes well under a
//! second in a release build on two cores; `PROPTEST_CASES` runs more cases.

mod common;

use glam::{DVec3, Vec3};
use proptest::prelude::*;
use ronray::accel::{Accel, Scratch, SplitMethod};
use ronray::geom::numerics::{Kernel, Robust};
use ronray::geom::{Mesh, Plane, Ray, Shape, Sphere, Triangle};
use ronray::scene::Object;
use ronray::shade::ShaderId;

/// The stated bound on the distance of a hit point from its surface, relative to the
/// largest coordinate involved (the corners, or the centre plus the radius, or the plane's
/// point): about `sqrt(3) gamma(7)`, a little over 2^-21.
const REL: f64 = 1e-6;

fn config(cases: u32) -> proptest::test_runner::Config {
    proptest::test_runner::Config {
        max_global_rejects: 1_000_000,
        ..common::proptest_config(cases)
    }
}

/// `+-10^e`, `e` uniform in `[lo, hi]`.
fn log_uniform(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (any::<bool>(), lo..hi).prop_map(|(neg, e)| if neg { -(10f64.powf(e)) } else { 10f64.powf(e) })
}

fn log_vec(lo: f64, hi: f64) -> impl Strategy<Value = DVec3> {
    (
        log_uniform(lo, hi),
        log_uniform(lo, hi),
        log_uniform(lo, hi),
    )
        .prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

/// A unit vector (not uniform; any direction can come out).
fn unit() -> impl Strategy<Value = DVec3> {
    (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)
        .prop_filter("not too short", |(x, y, z)| x * x + y * y + z * z > 1e-3)
        .prop_map(|(x, y, z)| DVec3::new(x, y, z).normalize())
}

/// Triangles spread over 1e-8 .. 1e8: every coordinate on its own, or a triangle of one
/// size at one distance.
fn triangle() -> impl Strategy<Value = Triangle> {
    let independent = (log_vec(-8.0, 8.0), log_vec(-8.0, 8.0), log_vec(-8.0, 8.0));
    let placed =
        (log_vec(-8.0, 8.0), -8.0f64..8.0, unit(), unit(), unit()).prop_map(|(at, e, u, v, w)| {
            let size = 10f64.powf(e);
            (at + u * size, at + v * size, at + w * size)
        });
    prop_oneof![independent, placed]
        .prop_map(|(a, b, c)| Triangle::new(a.as_vec3(), b.as_vec3(), c.as_vec3()))
        .prop_filter("has an area", |t| !t.is_degenerate())
}

/// The largest absolute coordinate of some points.
fn magnitude(points: &[Vec3]) -> f64 {
    points
        .iter()
        .map(|p| f64::from(p.abs().max_element()))
        .fold(0.0, f64::max)
}

/// `sum |n_i| err_i`: how far the error box reaches along the unit normal `n`.
fn reach(n: DVec3, err: Vec3) -> f64 {
    n.abs().dot(err.as_dvec3())
}

proptest! {
    #![proptest_config(config(3000))]

    /// A watertight hit on a triangle lies inside it, on its plane within the error bound
    /// and within REL of its largest coordinate.
    #[test]
    fn triangle_hit_points_lie_on_the_triangle(
        tri in triangle(),
        (u, v) in (0.0f64..1.0, 0.0f64..1.0),
        from in unit(),
        distance in -1.0f64..2.0,
    ) {
        let (a, b, c) = (tri.a.as_dvec3(), tri.b.as_dvec3(), tri.c.as_dvec3());
        let (u, v) = if u + v > 1.0 { (1.0 - u, 1.0 - v) } else { (u, v) };
        let target = a + (b - a) * u + (c - a) * v;
        let size = (b - a).length().max((c - a).length());
        let origin = (target + from * size * 10f64.powf(distance)).as_vec3();
        let dir = (target.as_vec3() - origin).try_normalize();
        prop_assume!(dir.is_some());
        let ray = Ray::new(origin, dir.unwrap_or(Vec3::Z));
        let hit = tri.intersect(&ray, 0.0, f32::INFINITY);
        prop_assume!(hit.is_some());
        let hit = hit.unwrap();
        prop_assert!(hit.t.is_finite() && hit.t > 0.0);
        prop_assert!(hit.bary.x >= 0.0 && hit.bary.y >= 0.0, "{:?}", hit.bary);
        prop_assert!(hit.bary.x + hit.bary.y <= 1.0 + 1e-6, "{:?}", hit.bary);
        let (p, err) = tri.hit_point(hit.bary);
        prop_assert!(p.is_finite() && err.is_finite());
        let n = (c - a).cross(b - a).normalize();
        let off = n.dot(p.as_dvec3() - a).abs();
        prop_assert!(off <= reach(n, err), "{off} off the plane, bound {}", reach(n, err));
        let scale = magnitude(&[tri.a, tri.b, tri.c]);
        prop_assert!(off <= REL * scale, "{off} off the plane, {} of {scale}", off / scale);
    }

    /// A hit on a sphere (radius 1e-4 .. 1e4, centre up to 1e6 away) lies on it within the
    /// error bound and within REL of |centre| + radius.
    #[test]
    fn sphere_hit_points_lie_on_the_sphere(
        r in -4.0f64..4.0,
        center in log_vec(-8.0, 6.0),
        toward in unit(),
        on in unit(),
        distance in 0.05f64..3.0,
    ) {
        let radius = 10f64.powf(r);
        let sphere = Sphere::new(center.as_vec3(), radius as f32);
        let (c, r) = (sphere.center().as_dvec3(), f64::from(sphere.radius()));
        let origin = (c + toward * r * 10f64.powf(distance)).as_vec3();
        let on = if on.dot(toward) < 0.0 { -on } else { on };
        let dir = ((c + on * r).as_vec3() - origin).try_normalize();
        prop_assume!(dir.is_some());
        let ray = Ray::new(origin, dir.unwrap_or(Vec3::Z));
        let t = sphere.intersect(&ray, 0.0, f32::INFINITY);
        prop_assume!(t.is_some());
        let t = t.unwrap_or(0.0);
        prop_assert!(t.is_finite());
        let (p, err) = sphere.hit_point(&ray, t);
        prop_assert!(p.is_finite() && err.is_finite());
        let local = p.as_dvec3() - c;
        let off = (local.length() - r).abs();
        // The sphere passes through the error box around p: the nearest point of the box
        // to the centre lies inside the sphere, the farthest outside.
        let (lo, hi) = ((p - err).as_dvec3() - c, (p + err).as_dvec3() - c);
        let nearest = DVec3::ZERO.clamp(lo, hi).length();
        let farthest = lo.abs().max(hi.abs()).length();
        prop_assert!(nearest <= r && r <= farthest, "the sphere misses the error box: {nearest} .. {farthest}, r {r}");
        // Seen along the radius, the box reaches the surface, so a spawned ray offset by
        // that much starts outside: shown where the sphere spans at least 2^10 floats
        // (smaller ones have no meaningful normal; the box above still holds).
        if r >= f64::from(sphere.center().abs().max_element()) * 2f64.powi(-14) {
            let bound = reach(local.normalize(), err);
            prop_assert!(off <= bound, "{off} off the sphere, bound {bound}");
        }
        let scale = magnitude(&[sphere.center()]) + r;
        prop_assert!(off <= REL * scale, "{off} off the sphere, {} of {scale}", off / scale);
    }

    /// A hit on a plane (through a point with coordinates 1e-8 .. 1e8) lies on it within
    /// the error bound and within REL of the coordinates involved.
    #[test]
    fn plane_hit_points_lie_on_the_plane(
        normal in unit(),
        point in log_vec(-8.0, 8.0),
        from in unit(),
        to in unit(),
        (near, far) in (-3.0f64..1.0, -3.0f64..0.0),
    ) {
        let plane = Plane::new(normal.as_vec3().normalize(), point.as_vec3());
        let scale = f64::from(point.as_vec3().abs().max_element());
        let origin = (point + from * scale * 10f64.powf(near)).as_vec3();
        let target = (point + to * scale * 10f64.powf(far)).as_vec3();
        let dir = (target - origin).try_normalize();
        prop_assume!(dir.is_some());
        let ray = Ray::new(origin, dir.unwrap_or(Vec3::Z));
        let t = plane.intersect(&ray, 0.0, f32::INFINITY);
        prop_assume!(t.is_some());
        let t = t.unwrap_or(0.0);
        let (p, err) = plane.hit_point(&ray, t);
        prop_assert!(p.is_finite() && err.is_finite());
        // The plane is the one its f32 normal and distance define.
        let n = plane.normal().as_dvec3();
        let off = (n.dot(p.as_dvec3()) - f64::from(plane.distance())).abs() / n.length();
        prop_assert!(off <= reach(n, err), "{off} off the plane, bound {}", reach(n, err));
        let scale = magnitude(&[p, plane.support()]);
        prop_assert!(off <= REL * scale, "{off} off the plane, {} of {scale}", off / scale);
    }
}

// ---------------------------------------------------------------------------------------
// The BVH finds what brute force finds.

fn object(shape: Shape) -> Object {
    Object {
        shape,
        shader: ShaderId(0),
    }
}

/// A scene of spheres and triangles around one place at one scale, a small mesh among
/// them, and maybe a plane: sizes and positions spread so that boxes overlap, nest and
/// touch.
fn scene() -> impl Strategy<Value = Vec<Object>> {
    let sphere = (unit(), 0.0f64..1.0, -2.0f64..0.0).prop_map(|(at, d, r)| (at * d, 10f64.powf(r)));
    let tri = || {
        (unit(), 0.0f64..1.0, unit(), unit(), -2.0f64..0.0)
            .prop_map(|(at, d, u, v, s)| (at * d, u * 10f64.powf(s), v * 10f64.powf(s)))
    };
    (
        -6.0f64..6.0,
        log_vec(-3.0, 6.0),
        prop::collection::vec(sphere, 0..30),
        prop::collection::vec(tri(), 0..30),
        prop::collection::vec(tri(), 0..40),
        prop::option::of(unit()),
    )
        .prop_map(|(e, at, spheres, tris, mesh, plane)| {
            let scale = 10f64.powf(e);
            let place = |p: DVec3| (at * scale.max(1.0) + p * scale).as_vec3();
            let mut objects = Vec::new();
            for (c, r) in spheres {
                objects.push(object(Shape::Sphere(Sphere::new(
                    place(c),
                    (r * scale) as f32,
                ))));
            }
            let triangle = |(a, u, v): (DVec3, DVec3, DVec3)| {
                Triangle::new(place(a), place(a + u), place(a + v))
            };
            for t in tris {
                let t = triangle(t);
                if !t.is_degenerate() {
                    objects.push(object(Shape::Triangle(t)));
                }
            }
            let mesh: Vec<Triangle> = mesh
                .into_iter()
                .map(triangle)
                .filter(|t| !t.is_degenerate())
                .collect();
            if !mesh.is_empty() {
                objects.push(object(Shape::Mesh(Mesh::new(mesh))));
            }
            if let Some(n) = plane {
                objects.push(object(Shape::Plane(Plane::new(
                    n.as_vec3().normalize(),
                    place(DVec3::ZERO),
                ))));
            }
            objects
        })
}

/// The nearest hit by testing every object and every triangle, with kernel `K`.
fn brute_force<K: Kernel>(objects: &[Object], ray: &Ray, t_min: f32) -> Option<f32> {
    let mut best: Option<f32> = None;
    let mut consider = |t: Option<f32>| {
        if let Some(t) = t
            && best.is_none_or(|b| t < b)
        {
            best = Some(t);
        }
    };
    for o in objects {
        match &o.shape {
            Shape::Plane(p) => consider(K::plane(p, ray, t_min, f32::INFINITY)),
            Shape::Sphere(s) => consider(K::sphere(s, ray, t_min, f32::INFINITY)),
            Shape::Triangle(t) => {
                consider(K::triangle(t.a, t.b, t.c, ray, t_min, f32::INFINITY).map(|h| h.t))
            }
            Shape::Mesh(m) => {
                for t in &m.triangles {
                    consider(K::triangle(t.a, t.b, t.c, ray, t_min, f32::INFINITY).map(|h| h.t));
                }
            }
            Shape::Instance(_) => unreachable!("these scenes have no instances"),
        }
    }
    best
}

proptest! {
    #![proptest_config(config(500))]

    /// Over random scenes and rays (from anywhere around them, half aimed at an object),
    /// the BVHs' nearest hit is brute force's, to the bit, and `occluded` agrees.
    #[test]
    fn bvh_nearest_hit_is_brute_force(
        objects in scene(),
        rays in prop::collection::vec((unit(), 0.0f64..3.0, unit(), any::<prop::sample::Index>()), 40),
        sah in any::<bool>(),
    ) {
        prop_assume!(!objects.is_empty());
        let mut built = objects.clone();
        let method = if sah { SplitMethod::Sah } else { SplitMethod::Spec };
        let accel = Accel::build(&mut built, method);
        let mut scratch = Scratch::default();
        let bounds = objects.iter().filter(|o| o.shape.is_bounded()).fold(
            ronray::geom::Aabb::EMPTY,
            |b, o| b.union(o.shape.bounds()),
        );
        let (center, extent) = if bounds.is_empty() {
            (Vec3::ZERO, 1.0)
        } else {
            (bounds.centroid(), bounds.extent().length().max(1e-6))
        };
        for (k, (from, d, aim, pick)) in rays.into_iter().enumerate() {
            let origin = center + (from * d).as_vec3() * extent;
            let target = if k % 2 == 0 {
                center + (aim * 0.5).as_vec3() * extent
            } else {
                objects[pick.index(objects.len())].shape.bounds().centroid()
            };
            let Some(dir) = (target - origin).try_normalize().filter(|d| d.is_finite()) else {
                continue;
            };
            let ray = Ray::new(origin, dir);
            let t_min = 1e-5;
            let expect = brute_force::<Robust>(&objects, &ray, t_min);
            let got = accel.intersect::<Robust>(&built, &ray, t_min, f32::INFINITY, &mut scratch);
            prop_assert_eq!(got.map(|h| h.t), expect, "ray {:?}", ray);
            let blocked = accel.occluded::<Robust>(&built, &ray, t_min, f32::INFINITY, &mut scratch);
            prop_assert_eq!(blocked, expect.is_some(), "ray {:?}", ray);
        }
    }
}

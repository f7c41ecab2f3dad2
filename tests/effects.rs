//! Mirrors and glass (issue 12) against answers computed here in f64, and the leanness
//! of the effect plan: rays by kind, bytes independent of the thread count.

use glam::{DVec3, Vec3};
use ronray::accel::{Accel, Scratch, SplitMethod};
use ronray::geom::numerics::Robust;
use ronray::render::{RayCounts, RenderOptions, RenderingSpace, Tracer};
use ronray::scene::Scene;
use ronray::scene::source::SourceText;
use ronray::shade::Color;
use std::path::Path;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// `text` loaded in the scene's own coordinates, with its BVHs.
fn world(text: &str) -> (Scene, Accel) {
    let source = SourceText::new("test.ron", text);
    let mut scene = match ronray::scene::load_str_in(source, root(), RenderingSpace::World) {
        Ok(l) => l.scene,
        Err(e) => panic!("does not load: {e:?}"),
    };
    let accel = Accel::build(&mut scene.objects, SplitMethod::default());
    (scene, accel)
}

/// The colour seen along a ray, with the tracer of mirrors and glass.
fn trace(scene: &Scene, accel: &Accel, origin: Vec3, dir: Vec3) -> (Color, RayCounts) {
    let tracer = Tracer::<Robust, true>::new(scene, accel);
    let mut counts = RayCounts::default();
    let ray = ronray::geom::Ray::new(origin, dir.normalize());
    let c = tracer.trace(&ray, &mut counts, &mut Scratch::default());
    (c, counts)
}

fn render(scene: &Scene, accel: &Accel, threads: usize) -> ronray::render::Rendered {
    let options = RenderOptions {
        threads: Some(threads),
        ..RenderOptions::default()
    };
    ronray::render::render(scene, accel, &options).expect("renders")
}

// ---------------------------------------------------------------------------------------
// Mirrors.

const MIRROR_OVER_FLOOR: &str = r#"Scene(
    camera: (position: (0, 2, -6), look_at: (0, 1, 0), up: (0, 1, 0), distance: 1, width: 1, height: 1),
    image: (width: 64, height: 64),
    background: (0.5, 0.5, 0.5),
    shaders: {
        "black": SingleColor((0, 0, 0)),
        "white": SingleColor((1, 1, 1)),
        "floor": Checkerboard(even: "black", odd: "white", scale: 1),
        "mirror": Mirror(inner: SingleColor((0, 1, 0)), reflectance: (1, 1, 1)),
    },
    objects: [
        Plane(normal: (0, 1, 0), point: (0, 0, 0), shader: "floor"),
        Sphere(center: (0, 1, 0), radius: 1, shader: "mirror"),
    ],
)"#;

/// What a ray from `o` along `d` sees in [`MIRROR_OVER_FLOOR`], in f64: `None` when it
/// lands within `margin` of a tile's edge (where f32 may round either way).
fn expected_mirror(o: DVec3, d: DVec3, margin: f64) -> Option<(Vec3, bool)> {
    let c = DVec3::new(0.0, 1.0, 0.0);
    let f = o - c;
    let b = f.dot(d);
    let disc = b * b - (f.length_squared() - 1.0);
    let (o, d, reflected) = if disc > 0.0 {
        let t = -b - disc.sqrt();
        let p = o + d * t;
        let n = (p - c).normalize();
        // Stay clear of grazing hits on the sphere's rim.
        if disc < 1e-3 {
            return None;
        }
        (p, d - n * 2.0 * d.dot(n), true)
    } else {
        (o, d, false)
    };
    if d.y >= -1e-9 {
        return Some((Vec3::splat(0.5), reflected));
    }
    let p = o + d * (-o.y / d.y);
    // The plane's UV with normal +y: u = -z, v = -x (contracts.md's uu = n x X, vv = n x uu).
    let (u, v) = (-p.z, -p.x);
    let near_edge = |x: f64| (x - x.round()).abs() < margin;
    if near_edge(u) || near_edge(v) {
        return None;
    }
    let even = (u.floor() as i64 + v.floor() as i64) % 2 == 0;
    Some((if even { Vec3::ZERO } else { Vec3::ONE }, reflected))
}

#[test]
fn a_mirror_shows_the_tile_the_geometry_puts_there() {
    let (scene, accel) = world(MIRROR_OVER_FLOOR);
    let eye = Vec3::new(0.0, 2.0, -6.0);
    let (mut checked, mut in_mirror) = (0, 0);
    for j in 0..40 {
        for i in 0..40 {
            let ray = scene
                .camera
                .ray((i as f32 + 0.5) / 40.0, (j as f32 + 0.5) / 40.0);
            let Some((want, reflected)) =
                expected_mirror(ray.origin.as_dvec3(), ray.dir.as_dvec3(), 0.02)
            else {
                continue;
            };
            let (got, counts) = trace(&scene, &accel, eye, ray.dir);
            assert_eq!(
                got.to_vec(),
                want,
                "pixel ({i}, {j}), reflected {reflected}"
            );
            assert_eq!(counts.reflection, u64::from(reflected));
            checked += 1;
            in_mirror += usize::from(reflected);
        }
    }
    assert!(
        checked > 1200 && in_mirror > 100,
        "{checked} checked, {in_mirror} in the mirror"
    );
}

#[test]
fn a_mirror_never_adds_light() {
    // Reflectances and colours up to 1: every channel of every pixel stays within 0..1
    // before quantising, and the mirror part is no brighter than what it reflects.
    let text = MIRROR_OVER_FLOOR.replace("(1, 1, 1)),\n    }", "(0.7, 1, 0.3)),\n    }");
    let (scene, accel) = world(&text);
    let options = RenderOptions {
        keep_linear: true,
        ..RenderOptions::default()
    };
    let r = ronray::render::render(&scene, &accel, &options).unwrap();
    let linear = r.linear.unwrap();
    assert!(linear.iter().all(|c| (0.0..=1.0).contains(c)));
    assert!(r.counts.reflection > 0);
}

#[test]
fn mirrors_give_the_same_bytes_on_one_two_and_three_threads() {
    let text = std::fs::read_to_string(root().join("scenes/effects/mirror-spheres.ron")).unwrap();
    let text = text.replace("width: 320, height: 240", "width: 80, height: 60");
    let (scene, accel) = world(&text);
    let one = render(&scene, &accel, 1);
    for threads in [2, 3] {
        let other = render(&scene, &accel, threads);
        assert_eq!(one.image.pixels, other.image.pixels, "{threads} threads");
        assert_eq!(one.counts, other.counts, "{threads} threads");
    }
    assert!(one.counts.reflection > 0);
}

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
    let tracer = Tracer::<Robust>::new(scene, accel);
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

// ---------------------------------------------------------------------------------------
// Glass.

/// A glass sphere of index `n` at the origin, radius 1, and a tiny white target at
/// `target`; the camera at z = -5, black sky.
fn glass_sphere(n: f32, target: Vec3) -> String {
    format!(
        r#"Scene(
    camera: (position: (0, 0, -5), look_at: (0, 0, 0), up: (0, 1, 0), distance: 1, width: 1, height: 1),
    image: (width: 8, height: 8),
    shaders: {{ "glass": Dielectric(ior: {n:?}), "white": SingleColor((1, 1, 1)) }},
    objects: [
        Sphere(center: (0, 0, 0), radius: 1, shader: "glass"),
        Sphere(center: ({:?}, {:?}, {:?}), radius: 0.01, shader: "white"),
    ],
)"#,
        target.x, target.y, target.z
    )
}

#[test]
fn a_ray_through_the_centre_leaves_undeviated_losing_the_normal_reflectance_twice() {
    for n in [1.33f32, 1.5, 2.42] {
        let (scene, accel) = world(&glass_sphere(n, Vec3::new(0.0, 0.0, 5.0)));
        let (c, counts) = trace(&scene, &accel, Vec3::new(0.0, 0.0, -5.0), Vec3::Z);
        // Through both walls at normal incidence: (1 - F)^2 of the white target, F the
        // textbook ((n - 1) / (n + 1))^2. Of the light reflected inside, the part that
        // bounces twice (F^2) reaches the target at generation 4, the default ray depth;
        // every other reflected path ends in the black sky or beyond the depth.
        let f = ((f64::from(n) - 1.0) / (f64::from(n) + 1.0)).powi(2);
        let want = (1.0 - f).powi(2) * (1.0 + f * f);
        for ch in c.to_vec().to_array() {
            assert!(
                (f64::from(ch) - want).abs() < 1e-5,
                "n {n}: {c:?} vs {want}"
            );
        }
        assert!(
            counts.refraction >= 2 && counts.reflection >= 2,
            "{counts:?}"
        );
        // Moved off the axis by 0.05, the ray bends towards it and misses the target.
        let (off, _) = trace(&scene, &accel, Vec3::new(0.05, 0.0, -5.0), Vec3::Z);
        assert_eq!(off, Color::BLACK, "n {n}");
    }
}

#[test]
fn inside_glass_beyond_the_critical_angle_every_reflection_is_total() {
    // The camera inside a glass sphere (seen from inside because it is refractive), looking
    // at the wall at sin(i) = 0.9 > 1/1.5: the ray circles by total internal reflection,
    // never refracts, and ends black when the ray depth runs out.
    for depth in [0, 1, 4, 7] {
        let text = glass_sphere(1.5, Vec3::new(0.0, 0.0, 50.0))
            .replace("position: (0, 0, -5)", "position: (0.9, 0, 0)")
            .replace("height: 8)", &format!("height: 8, ray_depth: {depth})"));
        let (scene, accel) = world(&text);
        let (c, counts) = trace(&scene, &accel, Vec3::new(0.9, 0.0, 0.0), Vec3::Z);
        assert_eq!(c, Color::BLACK);
        assert_eq!(
            (counts.reflection, counts.refraction),
            (depth, 0),
            "depth {depth}"
        );
        assert_eq!(counts.primary_hits, 1);
    }
    // Below the critical angle the same camera sees out.
    let text = glass_sphere(1.5, Vec3::new(0.0, 0.0, 50.0))
        .replace("position: (0, 0, -5)", "position: (0.5, 0, 0)");
    let (scene, accel) = world(&text);
    let (_, counts) = trace(&scene, &accel, Vec3::new(0.5, 0.0, 0.0), Vec3::Z);
    assert!(counts.refraction >= 1);
}

#[test]
fn a_slab_shifts_a_ray_parallel_to_itself_by_the_analytic_offset() {
    // A slab of glass 1 thick between z = 0 and z = 1 (two planes, normals out).
    let (n, thick, theta) = (1.5f64, 1.0f64, 30f64.to_radians());
    let d = DVec3::new(theta.sin(), 0.0, theta.cos());
    let o = DVec3::new(0.0, 0.0, -5.0);
    let theta_r = (theta.sin() / n).asin();
    // pbrt and every optics text: the lateral shift of a parallel slab.
    let shift = thick * (theta - theta_r).sin() / theta_r.cos();
    // The undeviated line at distance 10 from the eye, moved by `shift` perpendicular to
    // the ray, in the plane of incidence, to the side the refracted ray bends to (-x).
    let perp = DVec3::new(-d.z, 0.0, d.x);
    let at = o + d * 10.0 + perp * shift;
    let target = |p: DVec3| {
        format!(
            r#"Scene(
    camera: (position: (0, 0, -5), look_at: (0, 0, 0), up: (0, 1, 0), distance: 1, width: 1, height: 1),
    image: (width: 8, height: 8),
    shaders: {{ "glass": Dielectric(ior: 1.5), "white": SingleColor((1, 1, 1)) }},
    objects: [
        Plane(normal: (0, 0, -1), point: (0, 0, 0), shader: "glass"),
        Plane(normal: (0, 0, 1), point: (0, 0, 1), shader: "glass"),
        Sphere(center: ({:?}, {:?}, {:?}), radius: 0.002, shader: "white"),
    ],
)"#,
            p.x, p.y, p.z
        )
    };
    let (scene, accel) = world(&target(at));
    let (c, counts) = trace(&scene, &accel, o.as_vec3(), d.as_vec3());
    // Fresnel at entry and exit are equal for a slab: the target shows (1 - F)^2.
    let cos_i = theta.cos();
    let cos_t = theta_r.cos();
    let eta = 1.0 / n;
    let rs = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let rp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    let f = 0.5 * (rs * rs + rp * rp);
    assert!(
        (f64::from(c.r()) - (1.0 - f).powi(2)).abs() < 1e-4,
        "{c:?} vs {}",
        (1.0 - f).powi(2)
    );
    assert!(counts.refraction >= 2);
    // Not shifted (or shifted by half), the ray misses a target of radius 0.002.
    for wrong in [o + d * 10.0, o + d * 10.0 + perp * (shift * 0.5)] {
        let (scene, accel) = world(&target(wrong));
        let (c, _) = trace(&scene, &accel, o.as_vec3(), d.as_vec3());
        assert_eq!(c, Color::BLACK);
    }
}

#[test]
fn glass_gives_the_same_bytes_on_one_two_and_three_threads() {
    for name in ["glass-sphere", "glass-bunny"] {
        let path = root().join(format!("scenes/effects/{name}.ron"));
        let text = std::fs::read_to_string(&path)
            .unwrap()
            .replace("width: 320, height: 240", "width: 64, height: 48")
            .replace("../../models/", "models/");
        let (scene, accel) = world(&text);
        let one = render(&scene, &accel, 1);
        for threads in [2, 3] {
            let other = render(&scene, &accel, threads);
            assert_eq!(
                one.image.pixels, other.image.pixels,
                "{name}, {threads} threads"
            );
            assert_eq!(one.counts, other.counts, "{name}, {threads} threads");
        }
        assert!(one.counts.refraction > 0);
    }
}

// ---------------------------------------------------------------------------------------
// The effect plan: leanness and bounds.

fn load_file(path: &str) -> (Scene, Accel) {
    let mut scene = match ronray::scene::load(&root().join(path)) {
        Ok(l) => l.scene,
        Err(e) => panic!("{path} does not load: {e:?}"),
    };
    let accel = Accel::build(&mut scene.objects, SplitMethod::default());
    (scene, accel)
}

#[test]
fn a_flat_colour_scene_casts_exactly_one_ray_per_sample() {
    use ronray::scene::plan::EffectKind;
    for (path, samples) in [
        ("scenes/stages/stage4-spheres.ron", 2u64),
        ("scenes/stages/stage1-triangle.ron", 0),
    ] {
        let (scene, accel) = load_file(path);
        let s = if samples == 0 {
            u64::from(scene.image.samples)
        } else {
            samples
        };
        let r = render(&scene, &accel, 2);
        let pixels = u64::from(scene.image.width) * u64::from(scene.image.height);
        assert_eq!(r.counts.total(), pixels * s * s, "{path}");
        assert_eq!(r.counts.primary, pixels * s * s, "{path}");
        assert!(!scene.plan.has(EffectKind::Shadows) && !scene.plan.secondary());
        assert_eq!(scene.plan.rays_per_pixel.shadow, 0);
    }
}

#[test]
fn the_reference_scene_keeps_its_counts_and_plan() {
    use ronray::scene::plan::EffectKind;
    let (scene, accel) = load_file("scenes/demo.ron");
    let r = render(&scene, &accel, 2);
    // The counts `ronray render --stats` printed for it at 33cf70a, before mirrors and
    // glass: primary 1228800 (1112067 hit), shadow 116439 (6670 blocked).
    let c = r.counts;
    assert_eq!((c.primary, c.primary_hits), (1_228_800, 1_112_067));
    assert_eq!((c.shadow, c.shadow_blocked), (116_439, 6_670));
    assert_eq!((c.reflection, c.refraction), (0, 0));
    let kinds: Vec<EffectKind> = scene.plan.effects.iter().map(|e| e.effect).collect();
    assert_eq!(
        kinds,
        [
            EffectKind::Shadows,
            EffectKind::Uv,
            EffectKind::Supersampling
        ]
    );
    assert!(!scene.plan.secondary());
    let b = scene.plan.rays_per_pixel;
    assert_eq!(
        (b.primary, b.shadow, b.reflection, b.refraction),
        (4, 4, 0, 0)
    );
}

#[test]
fn no_pixel_casts_more_than_the_plan_bounds() {
    for path in [
        "scenes/effects/mirror-spheres.ron",
        "scenes/effects/glass-sphere.ron",
        "scenes/demo.ron",
    ] {
        let (mut scene, _) = load_file(path);
        scene.image.width = 40;
        scene.image.height = 30;
        let accel = Accel::build(&mut scene.objects, SplitMethod::default());
        let b = scene.plan.rays_per_pixel;
        let tracer = Tracer::<Robust>::new(&scene, &accel);
        let mut scratch = Scratch::default();
        for py in 0..30 {
            for px in 0..40 {
                let mut c = RayCounts::default();
                tracer.pixel(px, py, &mut c, &mut scratch);
                assert!(
                    c.primary <= b.primary && c.shadow <= b.shadow,
                    "{path} {c:?} {b:?}"
                );
                assert!(c.reflection <= b.reflection && c.refraction <= b.refraction);
            }
        }
    }
}

#[test]
fn inspect_prints_the_plan_as_text_and_json() {
    let run = |args: &[&str]| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_ronray"))
            .args(args)
            .current_dir(root())
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stdout).unwrap()
    };
    let text = run(&["inspect", "scenes/effects/glass-sphere.ron"]);
    assert!(text.contains("reflection"), "{text}");
    assert!(
        text.contains("objects[1] (Sphere, shader \"glass\")"),
        "{text}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&run(&["inspect", "--json", "scenes/demo.ron"])).unwrap();
    assert_eq!(json["objects"]["meshes"], 1);
    assert!(json["objects"]["all_triangles"].as_u64().unwrap() > 4000);
    assert!(json["bvh_bytes"].as_u64().unwrap() > 0);
    assert_eq!(json["plan"]["rays_per_pixel"]["primary"], 4);
}

/// The tracer each scene's plan picks has only the effects the scene calls for, and
/// renders exactly what the tracer with every effect renders (the same linear colours,
/// the same rays by kind), at a small size.
#[test]
fn the_plans_tracer_has_only_the_effects_called_for_and_renders_as_the_full_one() {
    use ronray::render::effects::{All, Effects};
    use ronray::scene::plan::TracerEffects;
    let none = TracerEffects::default();
    let on = |secondary, area_lights, smooth| TracerEffects {
        secondary,
        area_lights,
        smooth,
    };
    for (path, expect) in [
        ("scenes/demo.ron", none),
        ("scenes/bench/spheres-planes.ron", none),
        ("scenes/bench/bunny.ron", none),
        ("scenes/meshes/instances.ron", none),
        ("scenes/meshes/uv-checker.ron", on(false, false, true)),
        ("scenes/meshes/smooth-spheres.ron", on(false, false, true)),
        ("scenes/effects/mirror-spheres.ron", on(true, false, false)),
        ("scenes/effects/glass-bunny.ron", on(true, false, false)),
        ("scenes/effects/room.ron", on(false, true, false)),
        ("scenes/effects/soft-shadows.ron", on(false, true, false)),
    ] {
        let (mut scene, accel) = load_file(path);
        assert_eq!(scene.plan.tracer(), expect, "{path}");
        // A 40 x 30 image of the same view (the camera maps the film, not pixels).
        scene.image.width = 40;
        scene.image.height = 30;
        let planned = ronray::render::render(
            &scene,
            &accel,
            &RenderOptions {
                threads: Some(2),
                keep_linear: true,
                ..RenderOptions::default()
            },
        )
        .expect("renders");
        let full = Tracer::<Robust, All>::new(&scene, &accel);
        assert!(All::covers(expect));
        let (mut counts, mut scratch) = (RayCounts::default(), Scratch::default());
        let linear = planned.linear.as_deref().expect("kept");
        for py in 0..30 {
            for px in 0..40 {
                let c = full.pixel(px, py, &mut counts, &mut scratch);
                let i = (py * 40 + px) as usize * 3;
                assert_eq!(
                    c.to_array(),
                    [linear[i], linear[i + 1], linear[i + 2]],
                    "{path}: pixel ({px}, {py})"
                );
            }
        }
        assert_eq!(counts, planned.counts, "{path}");
    }
}

/// A tracer lacking an effect the scene calls for refuses the scene rather than render
/// it wrong.
#[test]
#[should_panic(expected = "calls for effects")]
fn a_tracer_without_area_lights_refuses_a_scene_with_them() {
    let (scene, accel) = load_file("scenes/effects/room.ron");
    let _ = Tracer::<Robust, ronray::render::effects::Original>::new(&scene, &accel);
}

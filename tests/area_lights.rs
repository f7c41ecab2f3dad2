//! Area lights (README, "Lights"): soft shadows with known answers. One sample is a point
//! light; the penumbra under a sphere light is where the umbra/penumbra construction puts
//! it; a small sphere light is a point light; the bytes do not depend on threads or tiles;
//! shadow rays to light samples never re-hit their surface at any scale.

mod common;

use glam::{DVec3, Vec3};
use ronray::accel::{Accel, Scratch, SplitMethod};
use ronray::compare::Tolerance;
use ronray::geom::Ray;
use ronray::geom::numerics::Robust;
use ronray::render::{RayCounts, RenderOptions, RenderingSpace, RgbImage, Tracer};
use ronray::scene::Scene;
use ronray::scene::source::SourceText;
use std::path::Path;
use std::process::Command;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn load(name: &str, text: &str, space: RenderingSpace) -> Scene {
    match ronray::scene::load_str_in(SourceText::new(name, text), root(), space) {
        Ok(loaded) => loaded.scene,
        Err(e) => panic!("{name} does not load: {e:?}"),
    }
}

fn render_with(text: &str, options: &RenderOptions) -> (RgbImage, RayCounts) {
    let mut scene = load("scene", text, RenderingSpace::default());
    let accel = Accel::build(&mut scene.objects, SplitMethod::Sah);
    let r = ronray::render::render(&scene, &accel, options).expect("the render starts");
    (r.image, r.counts)
}

fn render(text: &str) -> (RgbImage, RayCounts) {
    render_with(text, &RenderOptions::default())
}

/// A small scene of the three kinds of surface (plane, sphere, mesh) lit by `light`.
fn scene_with(light: &str, size: (u32, u32)) -> String {
    format!(
        r#"Scene(
    camera: (position: (0, 4, -10), look_at: (0, 0.8, 0), up: (0, 1, 0), distance: 3, width: 4, height: 3),
    image: (width: {w}, height: {h}, samples: 2),
    lights: [{light}],
    shaders: {{
        "floor": Checkerboard(
            even: Phong(inner: SingleColor((0.85, 0.85, 0.85)), ambient: (0.06, 0.06, 0.06), diffuse: 0.9, specular: 0, shininess: 1),
            odd: Phong(inner: SingleColor((0.55, 0.6, 0.7)), ambient: (0.04, 0.04, 0.05), diffuse: 0.9, specular: 0, shininess: 1),
            scale: 2,
        ),
        "red": Phong(inner: SingleColor((1, 0.1, 0.1)), ambient: (0.05, 0.05, 0.05), diffuse: 0.6, specular: 0.6, shininess: 25),
        "orange": Phong(inner: SingleColor((1, 0.5, 0)), ambient: (0.05, 0.05, 0.05), diffuse: 0.9, specular: 0.3, shininess: 40),
    }},
    objects: [
        Plane(normal: (0, 1, 0), point: (0, 0, 0), shader: "floor"),
        Sphere(center: (-0.3, 1, 0.5), radius: 1, shader: "red"),
        Sphere(center: (2.2, 2.2, -0.5), radius: 0.35, shader: "red"),
        Mesh(file: "models/pyramid.obj", scale: 1.3, offset: (-3.2, 0, 1.2), shader: "orange"),
    ],
)"#,
        w = size.0,
        h = size.1,
    )
}

const SPHERE: &str = "Sphere(center: (-4, 7, -3), radius: 0.8, color: (1, 1, 1), samples: 5)";
const RECT: &str = "Rect(corner: (-5, 7, -4), u: (2, 0, 0), v: (0, 0.5, 1.5), color: (1, 0.9, 0.8), samples: (4, 3))";

#[test]
fn one_sample_is_a_point_light_at_the_centre_byte_for_byte() {
    let point = |p: &str, c: &str| format!("Point(position: {p}, color: {c})");
    for (area, centre, color) in [
        (
            "Sphere(center: (-4, 7, -3), radius: 0.8, color: (1, 1, 1), samples: 1)",
            "(-4, 7, -3)",
            "(1, 1, 1)",
        ),
        (
            "Rect(corner: (-5, 7, -4), u: (2, 0, 0), v: (0, 0, 2), color: (1, 0.9, 0.8), samples: (1, 1))",
            "(-4, 7, -3)",
            "(1, 0.9, 0.8)",
        ),
    ] {
        let (a, ca) = render(&scene_with(area, (80, 60)));
        let (p, cp) = render(&scene_with(&point(centre, color), (80, 60)));
        assert!(a == p, "{area}: not the point light's picture");
        assert_eq!(
            ca.shadow, cp.shadow,
            "{area}: one shadow ray as a point light"
        );
        assert_eq!(ca.shadow_blocked, cp.shadow_blocked);
        assert!(cp.shadow_blocked > 0, "the test scene has shadows");
    }
}

#[test]
fn area_lights_cast_their_samples_and_soften_the_shadow() {
    let (p, cp) = render(&scene_with(
        "Point(position: (-4, 7, -3), color: (1, 1, 1))",
        (80, 60),
    ));
    let (s, cs) = render(&scene_with(SPHERE, (80, 60)));
    // 25 samples per shading point that faces the light: about 25 times the point light's
    // shadow rays (at grazing points some samples fall behind the surface, or in front of
    // a surface that has the centre behind it).
    let ratio = cs.shadow as f64 / cp.shadow as f64;
    assert!((24.0..=25.5).contains(&ratio), "{ratio}");
    // Soft: some pixels lie between the point light's lit and shadowed values.
    let grey = |img: &RgbImage| -> Vec<u32> {
        (0..img.height)
            .flat_map(|y| (0..img.width).map(move |x| (x, y)))
            .map(|(x, y)| img.get(x, y).iter().map(|&c| u32::from(c)).sum())
            .collect()
    };
    let (gp, gs) = (grey(&p), grey(&s));
    let changed = gp.iter().zip(&gs).filter(|(a, b)| a != b).count();
    assert!(
        changed > 50,
        "only {changed} pixels differ from the point light's"
    );
    let (_, cr) = render(&scene_with(RECT, (80, 60)));
    let ratio = cr.shadow as f64 / cp.shadow as f64;
    assert!((11.0..=12.5).contains(&ratio), "{ratio}");
}

fn threads(n: usize) -> RenderOptions {
    RenderOptions {
        threads: Some(n),
        ..RenderOptions::default()
    }
}

#[test]
fn same_bytes_with_1_2_and_3_threads() {
    for light in [SPHERE, RECT] {
        let text = scene_with(light, (61, 47));
        let (one, _) = render_with(&text, &threads(1));
        for n in [2, 3] {
            assert!(
                render_with(&text, &threads(n)).0 == one,
                "{light}: {n} threads"
            );
        }
    }
}

fn ronray(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_ronray"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("ronray runs");
    assert!(
        out.status.success(),
        "ronray {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn tiles_assemble_to_the_whole_render_byte_for_byte() {
    let dir = common::scratch("area-lights", "tiles");
    for (k, light) in [SPHERE, RECT].iter().enumerate() {
        let scene = dir.join(format!("scene-{k}.ron"));
        let text = scene_with(light, (61, 47))
            .replace("models/", &format!("{}/models/", root().display()));
        std::fs::write(&scene, text).unwrap();
        let s = scene.to_str().unwrap();
        let whole = dir.join(format!("whole-{k}.png"));
        ronray(&["render", s, "-o", whole.to_str().unwrap()]);
        let mut parts = Vec::new();
        for t in 0..3 {
            let part = dir.join(format!("part-{k}-{t}.png"));
            let spec = format!("{t}/3");
            ronray(&["render", s, "-o", part.to_str().unwrap(), "--tile", &spec]);
            parts.push(part);
        }
        let out = dir.join(format!("assembled-{k}.png"));
        let mut args = vec!["assemble", out.to_str().unwrap()];
        args.extend(parts.iter().map(|p| p.to_str().unwrap()));
        ronray(&args);
        assert!(
            std::fs::read(&out).unwrap() == std::fs::read(&whole).unwrap(),
            "{light}: 3 tiles assemble to other bytes than the whole render"
        );
    }
}

#[test]
fn a_small_sphere_light_is_a_point_light() {
    let point = scene_with("Point(position: (-4, 7, -3), color: (1, 1, 1))", (160, 120));
    let (p, _) = render(&point);
    for radius in ["1e-3", "1e-5"] {
        let light =
            format!("Sphere(center: (-4, 7, -3), radius: {radius}, color: (1, 1, 1), samples: 4)");
        let (s, _) = render(&scene_with(&light, (160, 120)));
        // Off by a rounding step at most, but for a few pixels on shadow edges.
        let tolerance = Tolerance {
            threshold: 2,
            max_mean: Some(0.05),
            max_share_over: Some(0.002),
            ..Tolerance::REPORT_ONLY
        };
        let v = tolerance.check(&p, &s, None).expect("same size");
        assert!(
            v.violations.is_empty(),
            "radius {radius}: mean {:.4}, {} pixels off by > 2, largest {}",
            v.metrics.mean_abs,
            v.metrics.pixels_over,
            v.metrics.max_diff
        );
    }
}

// ---------------------------------------------------------------------------------------
// The penumbra under a sphere light, against the umbra/penumbra construction in f64.

/// The sphere light of the penumbra test (centre height, radius) and its occluder.
const LIGHT_Y: f64 = 10.0;
const LIGHT_R: f64 = 1.0;
const BALL_Y: f64 = 2.0;
const BALL_R: f64 = 0.5;

fn penumbra_scene(occluder: bool, samples: u32) -> String {
    let ball = if occluder {
        format!("Sphere(center: (0, {BALL_Y:?}, 0), radius: {BALL_R:?}, shader: \"floor\"),")
    } else {
        String::new()
    };
    format!(
        r#"Scene(
    camera: (position: (0, 20, -1), look_at: (0, 0, 0), up: (0, 1, 0), distance: 1, width: 1, height: 1),
    image: (width: 8, height: 8),
    lights: [Sphere(center: (0, {LIGHT_Y:?}, 0), radius: {LIGHT_R:?}, color: (1, 1, 1), samples: {samples})],
    shaders: {{
        "floor": Phong(inner: SingleColor((1, 1, 1)), ambient: (0, 0, 0), diffuse: 1, specular: 0, shininess: 1),
    }},
    objects: [
        Plane(normal: (0, 1, 0), point: (0, 0, 0), shader: "floor"),
        {ball}
    ],
)"#
    )
}

/// The floor point at distance `rho` from the axis sees the light and the ball as discs
/// of angular radius `a_l`, `a_b`, their centres `theta` apart: in the umbra the ball's
/// disc covers the light's (`theta + a_l <= a_b`), outside the penumbra the discs are apart
/// (`theta >= a_l + a_b`). Returns `(theta + a_l - a_b, theta - a_l - a_b)`.
fn construction(rho: f64) -> (f64, f64) {
    let x = DVec3::new(rho, 0.0, 0.0);
    let (to_l, to_b) = (
        DVec3::new(0.0, LIGHT_Y, 0.0) - x,
        DVec3::new(0.0, BALL_Y, 0.0) - x,
    );
    let a_l = (LIGHT_R / to_l.length()).asin();
    let a_b = (BALL_R / to_b.length()).asin();
    let theta = to_l.angle_between(to_b);
    (theta + a_l - a_b, theta - a_l - a_b)
}

/// The root of an increasing `f` on `[lo, hi]`, by bisection.
fn root_of(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    assert!(f(lo) < 0.0 && f(hi) > 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 { lo = mid } else { hi = mid }
    }
    0.5 * (lo + hi)
}

/// The red channel (linear, unquantised) a ray straight down onto the floor at `rho` sees.
fn floor_light(tracer: &Tracer<'_, Robust>, rho: f32) -> f32 {
    let (mut counts, mut scratch) = (RayCounts::default(), Scratch::default());
    let ray = Ray::new(Vec3::new(rho, 0.25, 0.0), Vec3::NEG_Y);
    tracer.trace(&ray, &mut counts, &mut scratch).r()
}

#[test]
fn the_penumbra_under_a_sphere_light_is_where_the_construction_puts_it() {
    let umbra = root_of(|r| construction(r).0, 0.0, 5.0);
    let outer = root_of(|r| construction(r).1, 0.0, 5.0);
    let width = outer - umbra;
    assert!(umbra > 0.1 && width > 0.3, "umbra {umbra}, outer {outer}");
    let samples = 16;
    let space = RenderingSpace::World;
    let mut lit = load("occluded", &penumbra_scene(true, samples), space);
    let mut open = load("open", &penumbra_scene(false, samples), space);
    let lit_accel = Accel::build(&mut lit.objects, SplitMethod::Sah);
    let open_accel = Accel::build(&mut open.objects, SplitMethod::Sah);
    let (t_lit, t_open) = (
        Tracer::<Robust>::new(&lit, &lit_accel),
        Tracer::<Robust>::new(&open, &open_accel),
    );
    // The same ray keys the same light samples in both scenes: their ratio is the share of
    // the samples the ball hides (weighted by N.L, which varies little over the light).
    let step = 1e-3;
    let (mut first_lit, mut first_full) = (None, None);
    for k in 0..4000 {
        let rho = k as f64 * step;
        let (a, b) = (
            floor_light(&t_lit, rho as f32),
            floor_light(&t_open, rho as f32),
        );
        assert!(b > 0.0 && a <= b, "rho {rho}: {a} of {b}");
        if first_lit.is_none() && a > 0.0 {
            first_lit = Some(rho);
        }
        if a < b {
            first_full = None;
        } else if first_full.is_none() {
            first_full = Some(rho);
        }
    }
    let (first_lit, first_full) = (first_lit.unwrap(), first_full.unwrap());
    // A sample lies in each of the 16 x 16 strata of the light's cone, so the measured
    // edges are inside the geometric ones by at most the width of a sliver of the disc
    // that holds no sample: within 5 % of the penumbra's width (and never outside).
    let tolerance = 0.05 * width;
    eprintln!(
        "umbra edge {umbra:.4} (measured {first_lit:.4}), penumbra edge {outer:.4} \
         (measured {first_full:.4}), width {width:.4}, tolerance {tolerance:.4}"
    );
    assert!(
        first_lit >= umbra - step && first_lit - umbra <= tolerance,
        "umbra edge: measured {first_lit}, constructed {umbra}"
    );
    assert!(
        first_full <= outer + step && outer - first_full <= tolerance,
        "penumbra edge: measured {first_full}, constructed {outer}"
    );
    // Halfway across the penumbra, about half the light is hidden.
    let mid = (0.5 * (umbra + outer)) as f32;
    let share = floor_light(&t_lit, mid) / floor_light(&t_open, mid);
    assert!(
        (0.3..0.7).contains(&share),
        "share {share} in the middle of the penumbra"
    );
}

// ---------------------------------------------------------------------------------------
// Numerics: shadow rays to light samples leave their surface through the robust offset.

/// One convex object (`kind`), seen and lit from the same side by `light`, everything
/// scaled by `scale` and moved by `(d, d/2, -d)`: no shadow ray can be blocked but by the
/// object it leaves.
fn convex_scene(kind: &str, light: &str, scale: f64, d: f64) -> String {
    let p = |x: f64, y: f64, z: f64| {
        format!(
            "({:e}, {:e}, {:e})",
            x * scale + d,
            y * scale + d / 2.0,
            z * scale - d
        )
    };
    let v = |x: f64, y: f64, z: f64| format!("({:e}, {:e}, {:e})", x * scale, y * scale, z * scale);
    let object = match kind {
        "plane" => format!(
            "Plane(normal: (0, 1, 0), point: {}, shader: \"s\")",
            p(0.0, 0.0, 0.0)
        ),
        "sphere" => format!(
            "Sphere(center: {}, radius: {:e}, shader: \"s\")",
            p(0.0, 1.0, 0.0),
            scale
        ),
        _ => format!(
            "Mesh(file: \"models/pyramid.obj\", scale: {:e}, offset: {}, shader: \"s\")",
            2.0 * scale,
            p(0.0, 0.0, 0.0)
        ),
    };
    let light = match light {
        "sphere" => format!(
            "Sphere(center: {}, radius: {:e}, color: (1, 1, 1), samples: 3)",
            p(-3.0, 6.0, -5.0),
            1.5 * scale
        ),
        _ => format!(
            "Rect(corner: {}, u: {}, v: {}, color: (1, 1, 1), samples: (3, 2))",
            p(-4.0, 6.0, -6.0),
            v(3.0, 0.0, 0.0),
            v(0.0, 1.0, 2.0)
        ),
    };
    format!(
        r#"Scene(
    camera: (position: {cam}, look_at: {look}, up: (0, 1, 0), distance: 1, width: 1.2, height: 0.9),
    image: (width: 40, height: 30),
    lights: [{light}],
    shaders: {{ "s": Phong(inner: SingleColor((0.8, 0.8, 0.8)), ambient: (0.1, 0.1, 0.1), diffuse: 0.8, specular: 0.5, shininess: 20) }},
    objects: [{object}],
)"#,
        cam = p(0.5, 3.0, -6.0),
        look = p(0.0, 0.6, 0.0),
    )
}

/// Shadow rays cast and blocked rendering `text` in world space with `numerics`.
fn shadow_counts(text: &str, numerics: ronray::geom::numerics::Numerics) -> (u64, u64) {
    let mut scene = load("convex", text, RenderingSpace::World);
    let accel = Accel::build(&mut scene.objects, SplitMethod::Sah);
    let options = RenderOptions {
        numerics,
        ..RenderOptions::default()
    };
    let c = ronray::render::render(&scene, &accel, &options)
        .expect("renders")
        .counts;
    (c.shadow, c.shadow_blocked)
}

/// Scales 1e-3 to 1e5 at the origin and scenes moved 1e3 to 1e5 away, for a plane, a
/// sphere and a closed convex mesh under both kinds of area light: not one of the shadow
/// rays to their samples is blocked. The original's fixed offsets must fail somewhere in
/// the same sweep, or the test proves nothing.
#[test]
fn shadow_rays_to_light_samples_never_rehit_their_surface() {
    use ronray::geom::numerics::Numerics;
    let naive = Numerics {
        error_bound_offsets: false,
        ..Numerics::ROBUST
    };
    let mut failures = Vec::new();
    let mut naive_blocked = 0;
    let cases = (-3..=5)
        .map(|e| (10f64.powi(e), 0.0))
        .chain([1e3, 1e4, 1e5].map(|d| (1.0, d)));
    for (scale, d) in cases {
        for kind in ["plane", "sphere", "mesh"] {
            for light in ["sphere", "rect"] {
                let text = convex_scene(kind, light, scale, d);
                let (cast, blocked) = shadow_counts(&text, Numerics::ROBUST);
                if cast < 200 || blocked > 0 {
                    failures.push(format!("{kind} under a {light} light, scale {scale:e}, moved {d:e}: {blocked} of {cast} shadow rays blocked"));
                }
                naive_blocked += shadow_counts(&text, naive).1;
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(
        naive_blocked > 0,
        "the original's offsets never failed: the sweep tests nothing"
    );
}

// ---------------------------------------------------------------------------------------
// The penumbra of a straight edge under a rectangle light.

/// A 2-wide rectangle light at height 10 over a floor, its `u` edge across a straight
/// occluder edge along z at x = 0, height 5 (a large triangle covering x < 0).
fn edge_scene(occluder: bool) -> String {
    let tri = if occluder {
        r#"Triangle(a: (0, 5, -100), b: (0, 5, 100), c: (-200, 5, 0), shader: "floor"),"#
    } else {
        ""
    };
    format!(
        r#"Scene(
    camera: (position: (0, 20, -1), look_at: (0, 0, 0), up: (0, 1, 0), distance: 1, width: 1, height: 1),
    image: (width: 8, height: 8),
    lights: [Rect(corner: (-1, 10, -3), u: (2, 0, 0), v: (0, 0, 6), color: (1, 1, 1), samples: (16, 1))],
    shaders: {{
        "floor": Phong(inner: SingleColor((1, 1, 1)), ambient: (0, 0, 0), diffuse: 1, specular: 0, shininess: 1),
    }},
    objects: [
        Plane(normal: (0, 1, 0), point: (0, 0, 0), shader: "floor"),
        {tri}
    ],
)"#
    )
}

/// The light's samples lie at `x = s` for `s` in [-1, 1] (one per sixteenth; `v` has one
/// stratum, so `z = 0`); the segment from the floor point `(x, 0, 0)` to one crosses the
/// occluder's plane at `(x + s) / 2`, blocked when that is below 0. So the lit share is
/// `(1 + x) / 2` on `[-1, 1]` (a penumbra of width `w h / (H - h) = 2`), 0 before, 1 after;
/// sixteen strata give it within 1/16, and N.L varies by less than 1 % over the light.
#[test]
fn a_straight_edge_under_a_rectangle_light_has_the_linear_penumbra_of_the_construction() {
    let space = RenderingSpace::World;
    let mut lit = load("edge", &edge_scene(true), space);
    let mut open = load("open", &edge_scene(false), space);
    let lit_accel = Accel::build(&mut lit.objects, SplitMethod::Sah);
    let open_accel = Accel::build(&mut open.objects, SplitMethod::Sah);
    let t_lit = Tracer::<Robust>::new(&lit, &lit_accel);
    let t_open = Tracer::<Robust>::new(&open, &open_accel);
    let mut worst = 0.0f64;
    for k in -300..=300 {
        let x = f64::from(k) * 0.005;
        let share = f64::from(floor_light(&t_lit, x as f32) / floor_light(&t_open, x as f32));
        let expected = ((1.0 + x) / 2.0).clamp(0.0, 1.0);
        if x < -1.0 - 1e-6 {
            assert_eq!(share, 0.0, "x {x}: in the umbra");
        } else if x > 1.0 + 1e-6 {
            assert_eq!(share, 1.0, "x {x}: outside the penumbra");
        } else {
            worst = worst.max((share - expected).abs());
        }
    }
    assert!(
        worst <= 1.0 / 16.0 + 0.01,
        "the lit share is off by {worst}"
    );
}

#[test]
fn validate_says_what_the_area_lights_cost() {
    let out = Command::new(env!("CARGO_BIN_EXE_ronray"))
        .args([
            "validate",
            "scenes/effects/soft-shadows.ron",
            "scenes/effects/room.ron",
            "scenes/demo.ron",
        ])
        .current_dir(root())
        .output()
        .expect("ronray runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    assert!(
        stdout.contains("; 1 light (1 sphere: up to 36 shadow rays per shaded hit);"),
        "{stdout}"
    );
    assert!(
        stdout.contains("; 1 light (1 rect: up to 30 shadow rays per shaded hit);"),
        "{stdout}"
    );
    assert!(
        stdout.contains("demo.ron: 640 x 480, 2 x 2 samples; 1 light; "),
        "{stdout}"
    );
}

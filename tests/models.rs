//! The models ronray writes itself, and what smooth shading does with them.
//!
//! * `models/cube-ccw.obj` (with `cube-ccw.mtl`): a cube as Blender exports one: faces
//!   counter-clockwise seen from outside, quads, `v/vt/vn` corners, `mtllib`, `usemtl`,
//!   `s off`; each face carries the whole unit square of UVs.
//! * `models/uv-sphere.obj`: a smooth (`s 1`) UV sphere of radius 1, 32 segments by 16
//!   rings, quads and pole triangles, `v/vt/vn`, counter-clockwise.
//!
//! Both are written by the generators below; `generated_models_are_current` checks the
//! committed files, and `UPDATE_MODELS=1 cargo test --release --test models` rewrites them.

mod common;

use glam::{Vec2, Vec3};
use ronray::accel::{Accel, Scratch, SplitMethod};
use ronray::factory::obj::parse_with;
use ronray::factory::obj_attrs::{MeshSettings, MeshUv, Normals};
use ronray::geom::numerics::Robust;
use ronray::geom::robust::offset_ray_origin;
use ronray::geom::{Ray, Shape, Winding};
use ronray::render::{RayCounts, Tracer};
use ronray::scene::source::SourceText;
use ronray::shade::ShaderId;
use std::fmt::Write as _;
use std::path::Path;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

const HEADER: &str = "# Written by ronray's tests/models.rs; regenerate with\n# UPDATE_MODELS=1 cargo test --release --test models\n";

/// The cube from -1 to 1, Blender-style.
fn cube_obj() -> String {
    let mut s = format!("{HEADER}mtllib cube-ccw.mtl\no Cube\n");
    let corner = |i: usize| {
        Vec3::new(
            if i & 1 == 0 { -1.0 } else { 1.0 },
            if i & 2 == 0 { -1.0 } else { 1.0 },
            if i & 4 == 0 { -1.0 } else { 1.0 },
        )
    };
    for i in 0..8 {
        let v = corner(i);
        writeln!(s, "v {:.6} {:.6} {:.6}", v.x, v.y, v.z).unwrap();
    }
    for uv in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
        writeln!(s, "vt {:.6} {:.6}", uv.0, uv.1).unwrap();
    }
    // Each face: its outward normal and its corners counter-clockwise seen from outside.
    let faces: [(Vec3, [usize; 4]); 6] = [
        (Vec3::NEG_Z, [0, 2, 3, 1]),
        (Vec3::Z, [4, 5, 7, 6]),
        (Vec3::NEG_Y, [0, 1, 5, 4]),
        (Vec3::Y, [2, 6, 7, 3]),
        (Vec3::NEG_X, [0, 4, 6, 2]),
        (Vec3::X, [1, 3, 7, 5]),
    ];
    for (n, _) in &faces {
        writeln!(s, "vn {:.4} {:.4} {:.4}", n.x, n.y, n.z).unwrap();
    }
    s.push_str("usemtl Material\ns off\n");
    for (k, (_, q)) in faces.iter().enumerate() {
        let corners: Vec<String> = q
            .iter()
            .enumerate()
            .map(|(c, &v)| format!("{}/{}/{}", v + 1, c + 1, k + 1))
            .collect();
        writeln!(s, "f {}", corners.join(" ")).unwrap();
    }
    s
}

const CUBE_MTL: &str = "# Written by ronray's tests/models.rs (ronray ignores materials)\nnewmtl Material\nKd 0.800000 0.800000 0.800000\n";

/// A UV sphere of radius 1 around the origin, `segments` around by `rings` from pole to
/// pole, smooth, counter-clockwise seen from outside.
fn sphere_obj(segments: usize, rings: usize) -> String {
    use std::f64::consts::PI;
    let mut s = format!("{HEADER}mtllib uv-sphere.mtl\no Sphere\n");
    // Vertices: the north pole, rings 1..rings-1 of `segments` each, the south pole.
    let point = |ring: usize, seg: usize| {
        let theta = PI * ring as f64 / rings as f64;
        let phi = 2.0 * PI * seg as f64 / segments as f64;
        [
            theta.sin() * phi.cos(),
            theta.cos(),
            -theta.sin() * phi.sin(),
        ]
    };
    let mut points = vec![[0.0, 1.0, 0.0]];
    for ring in 1..rings {
        for seg in 0..segments {
            points.push(point(ring, seg));
        }
    }
    points.push([0.0, -1.0, 0.0]);
    let clean = |x: f64| if x.abs() < 5e-7 { 0.0 } else { x };
    for p in &points {
        writeln!(
            s,
            "v {:.6} {:.6} {:.6}",
            clean(p[0]),
            clean(p[1]),
            clean(p[2])
        )
        .unwrap();
    }
    // UVs: a grid of (segments + 1) x (rings + 1), the seam column doubled.
    for ring in 0..=rings {
        for seg in 0..=segments {
            let (u, v) = (
                seg as f64 / segments as f64,
                1.0 - ring as f64 / rings as f64,
            );
            writeln!(s, "vt {u:.6} {v:.6}").unwrap();
        }
    }
    // Normals: the unit positions.
    for p in &points {
        writeln!(
            s,
            "vn {:.6} {:.6} {:.6}",
            clean(p[0]),
            clean(p[1]),
            clean(p[2])
        )
        .unwrap();
    }
    s.push_str("usemtl Material\ns 1\n");
    let v = |ring: usize, seg: usize| match ring {
        0 => 1,
        r if r == rings => points.len(),
        r => 2 + (r - 1) * segments + seg % segments,
    };
    let vt = |ring: usize, seg: usize| 1 + ring * (segments + 1) + seg;
    let corner = |ring: usize, seg: usize| {
        let i = v(ring, seg);
        format!("{i}/{}/{i}", vt(ring, seg))
    };
    for ring in 0..rings {
        for seg in 0..segments {
            // Counter-clockwise seen from outside: down the meridian, then east (phi
            // grows westwards here, as seen from outside with y up).
            let (a, b, c, d) = (
                corner(ring, seg),
                corner(ring + 1, seg),
                corner(ring + 1, seg + 1),
                corner(ring, seg + 1),
            );
            let face = if ring == 0 {
                format!("f {a} {b} {c}")
            } else if ring + 1 == rings {
                format!("f {a} {b} {d}")
            } else {
                format!("f {a} {b} {c} {d}")
            };
            writeln!(s, "{face}").unwrap();
        }
    }
    s
}

const SPHERE_MTL: &str = "# Written by ronray's tests/models.rs (ronray ignores materials)\nnewmtl Material\nKd 0.800000 0.800000 0.800000\n";

fn generated() -> Vec<(&'static str, String)> {
    vec![
        ("models/cube-ccw.obj", cube_obj()),
        ("models/cube-ccw.mtl", CUBE_MTL.to_owned()),
        ("models/uv-sphere.obj", sphere_obj(32, 16)),
        ("models/uv-sphere.mtl", SPHERE_MTL.to_owned()),
    ]
}

#[test]
fn generated_models_are_current() {
    let update = std::env::var_os("UPDATE_MODELS").is_some_and(|v| !v.is_empty() && v != "0");
    let mut stale = Vec::new();
    for (file, text) in generated() {
        let path = root().join(file);
        if std::fs::read_to_string(&path).ok().as_deref() != Some(text.as_str()) {
            if update {
                std::fs::write(&path, &text).unwrap();
            } else {
                stale.push(file);
            }
        }
    }
    assert!(
        stale.is_empty(),
        "{stale:?} differ from their generators: UPDATE_MODELS=1 cargo test --release --test models"
    );
}

fn read(text: &str, settings: MeshSettings) -> ronray::factory::obj::ObjImport {
    parse_with(
        Path::new("gen.obj"),
        text.as_bytes(),
        ShaderId(0),
        1.0,
        Vec3::ZERO,
        settings,
    )
    .unwrap()
}

fn settings(winding: Winding, normals: Normals, uv: MeshUv) -> MeshSettings {
    MeshSettings {
        winding,
        normals,
        uv,
    }
}

#[test]
fn generated_models_are_closed_counter_clockwise_and_carry_their_attributes() {
    use ronray::geom::winding::{Orientation, orientation};
    for text in [cube_obj(), sphere_obj(32, 16), sphere_obj(7, 3)] {
        let cw = read(&text, MeshSettings::default());
        assert!(matches!(
            orientation(&cw.mesh.triangles),
            Orientation::Inward(_)
        ));
        let ccw = read(
            &text,
            settings(
                Winding::CounterClockwise,
                Normals::FromFile,
                MeshUv::FromFile,
            ),
        );
        assert_eq!(ccw.skipped_degenerate, 0);
        assert!(matches!(
            orientation(&ccw.mesh.triangles),
            Orientation::Outward(_)
        ));
        // Read so, every file normal points to its triangle's front.
        for (t, n) in ccw.mesh.triangles.iter().zip(&ccw.mesh.attrs.normals) {
            for n in n {
                assert!(n.dot(t.normal()) > 0.0);
            }
        }
        assert_eq!(ccw.mesh.attrs.uvs.len(), ccw.mesh.len());
    }
    let cube = read(
        &cube_obj(),
        settings(Winding::CounterClockwise, Normals::Flat, MeshUv::FromFile),
    );
    assert_eq!((cube.vertices, cube.mesh.len()), (8, 12));
    for uv in cube.mesh.attrs.uvs.iter().flatten() {
        assert!([Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y].contains(uv));
    }
}

/// The largest angle, in degrees, between the shading normal at hits on the sphere mesh
/// and the analytic sphere's normal at the same point, over rays aimed at many points.
fn worst_angle(text: &str, normals: Normals) -> f32 {
    let m = read(
        text,
        settings(Winding::CounterClockwise, normals, MeshUv::Barycentric),
    );
    let mut rng = ronray::rng::Rng::seeded(14);
    let mut worst = 0f32;
    let mut hits = 0;
    for _ in 0..3000 {
        let target = rng.unit().as_vec3() * 0.9;
        let origin = rng.unit().as_vec3().normalize() * 4.0;
        let ray = Ray::new(origin, (target - origin).normalize());
        let best = m
            .mesh
            .triangles
            .iter()
            .enumerate()
            .filter_map(|(k, t)| t.intersect(&ray, 0.0, f32::INFINITY).map(|h| (k, h)))
            .min_by(|a, b| a.1.t.total_cmp(&b.1.t));
        let Some((k, h)) = best else { continue };
        hits += 1;
        let t = &m.mesh.triangles[k];
        let (p, e) = t.hit_point(h.bary);
        let flat = ronray::geom::SurfaceHit::new(p, e, t.normal(), h.bary);
        let hit = m.mesh.attrs.surface(t, k, h.bary, flat);
        let angle = hit
            .shading_normal()
            .angle_between(p.normalize())
            .to_degrees();
        worst = worst.max(angle);
    }
    assert!(hits > 2500, "{hits}");
    worst
}

/// Smooth normals of a generated sphere agree with the analytic sphere's normal at the
/// hit point: within 0.1 degrees from the file's `vn` (for a unit sphere the interpolated
/// vertex normals point exactly along the hit point; what remains is f32 rounding), within
/// 0.5 (32 x 16) and 0.15 degrees (64 x 32) angle-weighted, and 2.5 and 1.2 degrees
/// area-weighted (the big quads of the equator outweigh the thin pole triangles). Flat
/// normals are off by more than 5 and 2.5 degrees. (Measured: 0.03; 0.34 and 0.09; 1.9 and
/// 0.94; flat 7.8 and 3.9.)
#[test]
fn smooth_normals_of_a_sphere_mesh_agree_with_the_sphere() {
    for (segments, rings, bound, flat_at_least) in [
        (32, 16, [0.1, 0.5, 2.5], 5.0),
        (64, 32, [0.1, 0.15, 1.2], 2.5),
    ] {
        let text = sphere_obj(segments, rings);
        for normals in [
            Normals::FromFile,
            Normals::AngleWeighted,
            Normals::AreaWeighted,
        ] {
            let worst = worst_angle(&text, normals);
            eprintln!("{segments} x {rings}, {normals:?}: {worst} degrees");
            assert!(
                worst < bound[normals as usize - 1],
                "{segments} x {rings}, {normals:?}: {worst} degrees"
            );
        }
        let flat = worst_angle(&text, Normals::Flat);
        eprintln!("{segments} x {rings}, flat: {flat} degrees");
        assert!(flat > flat_at_least, "flat: {flat} degrees");
    }
}

/// The shadow terminator: on a coarse smooth sphere lit from the side, every pixel whose
/// smooth normal faces the light is lit, also where its facet's geometric normal faces
/// away (the shadow rays there leave from the lifted point); from the unlifted point most
/// of those shadow rays would be blocked by the sphere itself.
#[test]
fn no_black_facets_at_the_shadow_terminator() {
    let dir = common::scratch("models", "terminator");
    std::fs::write(dir.join("coarse.obj"), sphere_obj(10, 5)).unwrap();
    let scene_text = r#"Scene(
    camera: (position: (0, 0.5, -5), look_at: (0, 0, 0), up: (0, 1, 0), distance: 1, width: 0.6, height: 0.6),
    image: (width: 120, height: 120),
    lights: [ Point(position: (10, 3, 1), color: (1, 1, 1)) ],
    shaders: { "matte": Phong(inner: SingleColor((1, 1, 1)), ambient: (0, 0, 0), diffuse: 1, specular: 0, shininess: 1) },
    objects: [ Mesh(file: "coarse.obj", offset: (0, 0, 0), shader: "matte", winding: CounterClockwise, normals: FromFile) ],
)"#;
    let mut scene = ronray::scene::load_str(SourceText::new("terminator.ron", scene_text), &dir)
        .map_err(|e| format!("{:?}", e.diagnostics))
        .unwrap()
        .scene;
    let accel = Accel::build(&mut scene.objects, SplitMethod::Sah);
    let tracer = Tracer::<Robust>::new(&scene, &accel);
    let light = scene.lights[0].position();
    let (mut counts, mut scratch) = (RayCounts::default(), Scratch::default());
    let (mut lit_by_smooth, mut terminator, mut black, mut blocked_unlifted) = (0, 0, 0, 0);
    let n = 120;
    for py in 0..n {
        for px in 0..n {
            let (x, y) = ((px as f32 + 0.5) / n as f32, (py as f32 + 0.5) / n as f32);
            let ray = scene.camera.ray(x, y);
            let Some(isect) =
                accel.intersect::<Robust>(&scene.objects, &ray, 0.0, f32::INFINITY, &mut scratch)
            else {
                continue;
            };
            let object = &scene.objects[isect.object as usize];
            assert!(matches!(object.shape, Shape::Mesh(_)));
            let hit = object
                .shape
                .surface::<ronray::geom::Smooth>(&isect, &ray, false);
            let l = (light - hit.point).normalize();
            // Lit by the shading normal, clearly (a diffuse term of at least 2 %).
            if hit.shading_normal().dot(l) < 0.02 {
                continue;
            }
            lit_by_smooth += 1;
            let colour = tracer.trace(&ray, &mut counts, &mut scratch);
            if colour.to_vec().max_element() == 0.0 {
                black += 1;
            }
            if hit.normal.dot(l) < 0.0 {
                terminator += 1;
                let side = -hit.normal;
                let o = offset_ray_origin(hit.point, hit.point_error, side, light - hit.point);
                let to = light - o;
                let shadow = Ray::new(o, to.normalize());
                if accel.occluded::<Robust>(
                    &scene.objects,
                    &shadow,
                    f32::MIN_POSITIVE,
                    to.length(),
                    &mut scratch,
                ) {
                    blocked_unlifted += 1;
                }
            }
        }
    }
    eprintln!(
        "{lit_by_smooth} pixels lit by the smooth normal, {terminator} of them at the terminator; \
         {black} black; {blocked_unlifted} blocked without the lift"
    );
    assert!(lit_by_smooth > 1000, "{lit_by_smooth}");
    assert!(
        terminator > 50,
        "only {terminator} pixels at the terminator"
    );
    assert_eq!(
        black, 0,
        "{black} of {lit_by_smooth} pixels lit by the smooth normal are black"
    );
    assert!(
        blocked_unlifted * 2 > terminator,
        "without the lift {blocked_unlifted} of {terminator} would be black"
    );
}

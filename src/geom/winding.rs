//! Which way a mesh's faces point: the winding setting, and the orientation of a closed
//! mesh told from the sign of its enclosed volume.
//!
//! A triangle's normal is the original's `(c - a) x (b - a)`: its front is the side from
//! which its corners run clockwise. Most OBJ files (Blender's among them) wind their faces
//! the other way, counter-clockwise seen from outside; `winding: CounterClockwise` reads
//! them so, by storing each face as `(a, c, b)`.
//!
//! A mesh is **closed** here when every directed edge `p -> q` between two corner
//! positions (exact, with `-0.0 == 0.0`) belongs to exactly one triangle and its reverse
//! `q -> p` to exactly one other: every edge is shared by exactly two faces, wound in
//! opposite directions along it, as the faces of a consistently oriented closed surface
//! are. Then the signed volume `V = -1/6 sum (a - o) . ((b - o) x (c - o))` (for any `o`)
//! is positive when the normals point out and negative when they point in. A mesh of
//! several closed parts is judged by its total volume (so a hollow shell, whose inner wall
//! faces its cavity, counts as outward).

use super::triangle::Triangle;
use crate::diagnostic::{Diagnostic, Warning};
use crate::shade::{Shader, ShaderId, ShaderTable};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// Which way round a mesh's faces list their corners, seen from the front.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
pub enum Winding {
    /// The original's: corners `a, b, c` run clockwise seen from the front, and the normal
    /// is `(c - a) x (b - a)` (the shipped `bunny.obj` and `pyramid.obj` are wound so).
    #[default]
    Clockwise,
    /// Counter-clockwise seen from the front, the normal `(b - a) x (c - a)`: as Blender
    /// and most OBJ exporters write faces.
    CounterClockwise,
}

impl Winding {
    /// The name as a scene writes it.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Winding::Clockwise => "Clockwise",
            Winding::CounterClockwise => "CounterClockwise",
        }
    }

    /// The other winding.
    #[must_use]
    pub fn other(self) -> Winding {
        match self {
            Winding::Clockwise => Winding::CounterClockwise,
            Winding::CounterClockwise => Winding::Clockwise,
        }
    }
}

/// Which way a mesh's faces point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Orientation {
    /// Not closed (see the module's rule): no inside to point to.
    Open,
    /// Closed, the normals pointing out; the enclosed volume.
    Outward(f64),
    /// Closed, the normals pointing in; the enclosed volume (positive).
    Inward(f64),
    /// Closed but enclosing no volume to speak of (`|V|` below 1e-9 of the sum of the
    /// terms' magnitudes), such as a sheet and its reverse.
    Flat,
}

/// The orientation of the mesh `triangles` (corners as stored, normal `(c - a) x (b - a)`).
#[must_use]
pub fn orientation(triangles: &[Triangle]) -> Orientation {
    if triangles.len() < 4 || !is_closed(triangles) {
        return Orientation::Open;
    }
    let o = triangles
        .iter()
        .fold(super::Aabb::EMPTY, |b, t| b.union(t.bounds()))
        .centroid()
        .as_dvec3();
    let (mut sum, mut magnitude) = (0.0f64, 0.0f64);
    for t in triangles {
        let (a, b, c) = (t.a.as_dvec3() - o, t.b.as_dvec3() - o, t.c.as_dvec3() - o);
        let term = a.dot(b.cross(c));
        sum += term;
        magnitude += term.abs();
    }
    // Six times the volume, with the sign of the stored normals: (c - a) x (b - a) points
    // out of a solid when a . (b x c) is negative.
    let volume = -sum / 6.0;
    let negligible = volume.is_nan() || volume.abs() <= 1e-9 * magnitude / 6.0;
    if negligible {
        Orientation::Flat
    } else if volume > 0.0 {
        Orientation::Outward(volume)
    } else {
        Orientation::Inward(-volume)
    }
}

/// Whether every directed edge has exactly one triangle and its reverse exactly one
/// other (the module's rule).
#[must_use]
pub fn is_closed(triangles: &[Triangle]) -> bool {
    let mut ids: HashMap<[u32; 3], u32> = HashMap::with_capacity(triangles.len() / 2 + 3);
    let mut id = |p: glam::Vec3| {
        let n = ids.len() as u32;
        *ids.entry(super::canonical_vec(p)).or_insert(n)
    };
    let mut edges: Vec<u64> = Vec::with_capacity(triangles.len() * 3);
    for t in triangles {
        let (a, b, c) = (id(t.a), id(t.b), id(t.c));
        for (p, q) in [(a, b), (b, c), (c, a)] {
            edges.push(u64::from(p) << 32 | u64::from(q));
        }
    }
    edges.sort_unstable();
    if edges.windows(2).any(|w| w[0] == w[1]) {
        return false;
    }
    edges
        .iter()
        .all(|&e| edges.binary_search(&e.rotate_right(32)).is_ok())
}

/// The warning for a closed mesh (`triangles` as stored, read with `winding`, scaled by
/// `scale`) whose faces point inward, about the mesh item (its `file`, or its `winding`
/// when that is not the default); `None` when it is open, flat or faces outward.
#[must_use]
pub fn inward_warning(triangles: &[Triangle], winding: Winding, scale: f32) -> Option<Diagnostic> {
    let note = (scale < 0.0).then(|| {
        format!(
            "its scale {} mirrors the mesh, which turns its faces inside out",
            crate::diagnostic::num(scale)
        )
    });
    inward_warning_of(orientation(triangles), winding, note)
}

impl Orientation {
    /// The orientation once placed by a map that mirrors (`mirrors`: its linear part's
    /// determinant is negative) or not: a mirror swaps which side of each face is out.
    #[must_use]
    pub fn placed(self, mirrors: bool) -> Orientation {
        match self {
            Orientation::Outward(v) if mirrors => Orientation::Inward(v),
            Orientation::Inward(v) if mirrors => Orientation::Outward(v),
            o => o,
        }
    }
}

/// The warning for a placed mesh of orientation `placed` (as [`Orientation::placed`]
/// gives it for an instance), read with `winding`; `note` says what mirrors it, if
/// anything does. `None` unless it faces inward.
#[must_use]
pub fn inward_warning_of(
    placed: Orientation,
    winding: Winding,
    note: Option<String>,
) -> Option<Diagnostic> {
    let Orientation::Inward(_) = placed else {
        return None;
    };
    let field = if winding == Winding::default() {
        "file"
    } else {
        "winding"
    };
    let how = match winding {
        Winding::Clockwise => {
            "read with `winding: Clockwise` (the default, the original's normal (c - a) x (b - a))"
        }
        Winding::CounterClockwise => {
            "read with `winding: CounterClockwise` (normal (b - a) x (c - a))"
        }
    };
    let fix = winding.other();
    let help = match fix {
        Winding::CounterClockwise => format!(
            "add `winding: {}` to this mesh: its file lists each face's corners counter-clockwise seen from outside, as Blender and most exporters do",
            fix.name()
        ),
        Winding::Clockwise => format!(
            "write `winding: {}` (or leave `winding` out): its file lists each face's corners clockwise seen from outside, as the original's models do",
            fix.name()
        ),
    };
    let mut d = Diagnostic::warning(
        Warning::FacesInward,
        format!(
            "this closed mesh faces inward: {how}, its faces point into the volume they enclose, so its shader lights it from inside"
        ),
    )
    .field(field)
    .with_label("faces point inward")
    .with_help(help);
    if let Some(note) = note {
        d = d.with_note(note);
    }
    Some(d)
}

/// Whether shader `id` shades a surface's front and back differently, so that faces
/// pointing the wrong way change the picture: Phong lights only the front unless it is
/// two-sided, glass enters from the front (a single colour, or a checkerboard of such, looks
/// the same from both).
#[must_use]
pub fn shader_tells_sides(table: &ShaderTable, id: ShaderId) -> bool {
    match *table.get(id) {
        Shader::SingleColor(_) => false,
        Shader::Checkerboard(c) => {
            shader_tells_sides(table, c.even) || shader_tells_sides(table, c.odd)
        }
        Shader::Phong(p) => !p.two_sided || shader_tells_sides(table, p.inner),
        // A mirror reflects alike on both sides; glass enters on the side the normal
        // points to, so inward faces turn it inside out.
        Shader::Mirror(m) => shader_tells_sides(table, m.inner),
        Shader::Dielectric(_) => true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// The unit cube, faces counter-clockwise seen from outside (as Blender writes them).
    fn ccw_cube() -> Vec<Triangle> {
        let v = |i: usize| Vec3::new((i & 1) as f32, (i >> 1 & 1) as f32, (i >> 2 & 1) as f32);
        // Quads, counter-clockwise from outside.
        let quads = [
            [0, 2, 3, 1], // z = 0
            [4, 5, 7, 6], // z = 1
            [0, 1, 5, 4], // y = 0
            [2, 6, 7, 3], // y = 1
            [0, 4, 6, 2], // x = 0
            [1, 3, 7, 5], // x = 1
        ];
        quads
            .iter()
            .flat_map(|q| {
                [
                    Triangle::new(v(q[0]), v(q[1]), v(q[2])),
                    Triangle::new(v(q[0]), v(q[2]), v(q[3])),
                ]
            })
            .collect()
    }

    fn flipped(ts: &[Triangle]) -> Vec<Triangle> {
        ts.iter().map(|t| Triangle::new(t.a, t.c, t.b)).collect()
    }

    #[test]
    fn a_ccw_cube_faces_inward_until_its_corners_are_swapped() {
        let cube = ccw_cube();
        for t in &cube {
            let centre = (t.a + t.b + t.c) / 3.0 - Vec3::splat(0.5);
            assert!(
                t.normal().dot(centre) < 0.0,
                "CCW read as the original: inward"
            );
        }
        assert_eq!(orientation(&cube), Orientation::Inward(1.0));
        assert_eq!(orientation(&flipped(&cube)), Orientation::Outward(1.0));
    }

    #[test]
    fn open_and_inconsistent_meshes_are_not_closed() {
        let mut cube = ccw_cube();
        cube.pop();
        assert_eq!(orientation(&cube), Orientation::Open);
        // One face turned over: its edges run the same way as its neighbours'.
        let mut cube = ccw_cube();
        cube[0] = Triangle::new(cube[0].a, cube[0].c, cube[0].b);
        assert!(!is_closed(&cube));
        // A face given twice: an edge with three faces.
        let mut cube = ccw_cube();
        cube.push(cube[0]);
        assert!(!is_closed(&cube));
        assert_eq!(orientation(&[]), Orientation::Open);
    }

    #[test]
    fn a_sheet_and_its_reverse_is_closed_but_flat() {
        // Two triangles, each with its reverse: every edge has its two faces, but no volume.
        let t = Triangle::new(Vec3::ZERO, Vec3::X, Vec3::Y);
        let u = Triangle::new(
            Vec3::Z * 3.0,
            Vec3::X + Vec3::Z * 3.0,
            Vec3::Y + Vec3::Z * 3.0,
        );
        let both = vec![
            t,
            u,
            Triangle::new(t.a, t.c, t.b),
            Triangle::new(u.a, u.c, u.b),
        ];
        assert!(is_closed(&both));
        assert_eq!(orientation(&both), Orientation::Flat);
        // A square and its reverse: the diagonal has four faces, so it is not closed.
        let sheet = ccw_cube()[..2].to_vec();
        let mut square = sheet.clone();
        square.extend(flipped(&sheet));
        assert!(!is_closed(&square));
    }

    #[test]
    fn a_hollow_shell_counts_as_outward() {
        let outer = flipped(&ccw_cube());
        // The cavity's wall faces the cavity: wound as the outer cube turned over.
        let inner: Vec<Triangle> = ccw_cube()
            .iter()
            .map(|t| {
                let m = |p: Vec3| p * 0.5 + Vec3::splat(0.25);
                Triangle::new(m(t.a), m(t.b), m(t.c))
            })
            .collect();
        let mut shell = outer;
        shell.extend(inner);
        assert_eq!(orientation(&shell), Orientation::Outward(1.0 - 0.125));
    }

    #[test]
    fn far_from_the_origin_the_sign_still_holds() {
        let cube: Vec<Triangle> = ccw_cube()
            .iter()
            .map(|t| {
                let m = |p: Vec3| p * 1e-3 + Vec3::splat(1e4);
                Triangle::new(m(t.a), m(t.b), m(t.c))
            })
            .collect();
        assert!(matches!(orientation(&cube), Orientation::Inward(_)));
    }

    /// The shipped models as read with the default winding: the pyramid's base is wound
    /// against its sides (it faces in, they face out), so by this module's rule it is not
    /// closed, though every edge has two faces; `bunny.obj` is open; so neither is ever
    /// warned about. The test cube is wound counter-clockwise and faces inward.
    #[test]
    fn shipped_models_orientation() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let read = |file: &str| {
            let path = root.join(file);
            let bytes = std::fs::read(&path).unwrap();
            let m =
                crate::factory::obj::parse(&path, &bytes, ShaderId(0), 1.0, Vec3::ZERO).unwrap();
            orientation(&m.mesh.triangles)
        };
        assert_eq!(read("models/pyramid.obj"), Orientation::Open);
        assert_eq!(read("models/bunny.obj"), Orientation::Open);
        assert!(
            matches!(read("tests/data/cube.obj"), Orientation::Inward(v) if (v - 1.0).abs() < 1e-9)
        );
        // The benchmark's bunny is closed and wound counter-clockwise (its scene's shader is
        // two-sided, which hides that, and is not warned about).
        assert!(matches!(
            read("models/bench-bunny.obj"),
            Orientation::Inward(_)
        ));
    }
}

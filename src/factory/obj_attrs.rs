//! What a mesh takes from an OBJ file besides positions: the winding of its faces, its
//! normals (flat, the file's `vn`, or computed from the faces) and its UVs (the
//! barycentrics, or the file's `vt`). Every setting is opt-in; the defaults are the
//! original's (clockwise, flat, barycentric).
//!
//! `vn` and `vt` lines, and the `vt`/`vn` parts of face corners, are read only when a
//! setting asks for them; then every problem in them is an error at the OBJ file's line,
//! as the reader's other errors are. Otherwise they are ignored, as before.

use crate::geom::Winding;
use crate::geom::vertex_attrs::VertexAttrs;
use glam::{DVec3, Vec2, Vec3};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The normals a mesh is shaded with.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
pub enum Normals {
    /// Each triangle's own normal (the original's).
    #[default]
    Flat,
    /// The file's `vn` normals, interpolated across each triangle; every face corner must
    /// name one (`v//vn` or `v/vt/vn`).
    FromFile,
    /// Per-vertex normals computed from the faces around each vertex (by `v` index), each
    /// face weighted by its angle at the vertex; interpolated across each triangle.
    AngleWeighted,
    /// As `AngleWeighted`, each face weighted by its area.
    AreaWeighted,
}

impl Normals {
    /// The name as a scene writes it.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Normals::Flat => "Flat",
            Normals::FromFile => "FromFile",
            Normals::AngleWeighted => "AngleWeighted",
            Normals::AreaWeighted => "AreaWeighted",
        }
    }
}

/// The UV coordinates of a mesh's triangles, which checkerboards read.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
pub enum MeshUv {
    /// The barycentric weights of each triangle's second and third corner (the original's).
    #[default]
    Barycentric,
    /// The file's `vt` coordinates, interpolated across each triangle; every face corner
    /// must name one (`v/vt` or `v/vt/vn`).
    FromFile,
}

/// How a mesh reads its file: the three settings together.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MeshSettings {
    /// Which way round faces list their corners.
    pub winding: Winding,
    /// The shading normals.
    pub normals: Normals,
    /// The UVs.
    pub uv: MeshUv,
}

impl MeshSettings {
    /// Whether `vn` lines and indices are read.
    #[must_use]
    pub fn reads_vn(&self) -> bool {
        self.normals == Normals::FromFile
    }

    /// Whether `vt` lines and indices are read.
    #[must_use]
    pub fn reads_vt(&self) -> bool {
        self.uv == MeshUv::FromFile
    }
}

/// A problem on an attribute line: the word at fault (index among the line's words, or
/// `None` for the end of the line), the message, the label.
pub(crate) type WordError = (Option<usize>, String, &'static str);

/// `vn x y z`: a unit normal. Exactly three finite numbers, not all zero.
pub(crate) fn parse_normal<'a>(words: impl Iterator<Item = &'a str>) -> Result<Vec3, WordError> {
    let values = numbers(words, "vn", "normal component", 3, 3)?;
    let n = Vec3::new(values[0], values[1], values[2]);
    if !n.is_finite() {
        return Err((
            Some(1),
            format!(
                "normal {} is not finite: `vn` needs finite numbers",
                crate::diagnostic::vec3(n)
            ),
            "not finite",
        ));
    }
    let unit = crate::geom::robust::unit_or_zero(n);
    if unit == Vec3::ZERO {
        return Err((
            Some(1),
            "normal (0, 0, 0) has no direction: a `vn` must not be zero".into(),
            "zero normal",
        ));
    }
    Ok(unit)
}

/// `vt u [v [w]]`: `(u, v)`, `v` 0 when left out, `w` ignored; finite numbers.
pub(crate) fn parse_texcoord<'a>(words: impl Iterator<Item = &'a str>) -> Result<Vec2, WordError> {
    let values = numbers(words, "vt", "texture coordinate", 1, 3)?;
    if let Some(k) = values.iter().position(|x| !x.is_finite()) {
        return Err((
            Some(k + 1),
            format!(
                "texture coordinate {} is {}: `vt` needs finite numbers",
                k + 1,
                crate::diagnostic::num(values[k])
            ),
            "not finite",
        ));
    }
    Ok(Vec2::new(values[0], values.get(1).copied().unwrap_or(0.0)))
}

/// Between `min` and `max` numbers after a `keyword`.
fn numbers<'a>(
    words: impl Iterator<Item = &'a str>,
    keyword: &str,
    what: &str,
    min: usize,
    max: usize,
) -> Result<Vec<f32>, WordError> {
    let mut out = Vec::with_capacity(max);
    for (k, w) in words.enumerate() {
        if k == max {
            let expected = if min == max {
                format!("{max}")
            } else {
                format!("{min} to {max}")
            };
            return Err((
                Some(k + 1),
                format!("`{keyword}` takes {expected} numbers, found more"),
                "unexpected value",
            ));
        }
        out.push(w.parse::<f32>().map_err(|_| {
            (
                Some(k + 1),
                format!("{what} {} is not a number, found `{w}`", k + 1),
                "expected a number",
            )
        })?);
    }
    if out.len() < min {
        let needs = if min == 1 {
            "a number".to_owned()
        } else {
            format!("{min} numbers")
        };
        return Err((
            None,
            format!("`{keyword}` needs {needs}, found {}", out.len()),
            "expected a number here",
        ));
    }
    Ok(out)
}

/// One index part of a face corner: `None` when absent or empty, `Some(Err(text))` when not
/// an integer.
pub(crate) type CornerPart<'a> = Option<Result<i64, &'a str>>;

/// The `vt` and `vn` parts of a face corner (`v`, `v/vt`, `v//vn`, `v/vt/vn`), as written.
pub(crate) fn corner_parts(w: &str) -> (CornerPart<'_>, CornerPart<'_>) {
    let mut parts = w.splitn(3, '/').skip(1);
    let mut part = || {
        parts
            .next()
            .filter(|p| !p.is_empty())
            .map(|p| p.parse::<i64>().map_err(|_| p))
    };
    let vt = part();
    let vn = part();
    (vt, vn)
}

/// Per-vertex normals computed from `faces` (indices into `positions`, corners as stored:
/// the front normal is `(c - a) x (b - a)`), weighted by angle or area; zero for a vertex
/// no face with an area touches.
#[must_use]
pub fn vertex_normals(positions: &[Vec3], faces: &[[u32; 3]], by_angle: bool) -> Vec<Vec3> {
    let mut sums = vec![DVec3::ZERO; positions.len()];
    for f in faces {
        let p = f.map(|i| positions[i as usize].as_dvec3());
        let cross = (p[2] - p[0]).cross(p[1] - p[0]);
        let len = cross.length();
        if !(len > 0.0 && len.is_finite()) {
            continue;
        }
        for corner in 0..3 {
            let weight = if by_angle {
                let (u, v) = (
                    p[(corner + 1) % 3] - p[corner],
                    p[(corner + 2) % 3] - p[corner],
                );
                u.angle_between(v) / len
            } else {
                1.0
            };
            sums[f[corner] as usize] += cross * weight;
        }
    }
    sums.iter()
        .map(|s| s.try_normalize().map_or(Vec3::ZERO, DVec3::as_vec3))
        .collect()
}

/// The corner attributes of the triangles `faces` (kept ones only: `keep`), from the
/// per-corner indices into `normals` and `uvs`.
pub(crate) fn gather(
    keep: &[bool],
    normals: Option<(&[Vec3], &[[u32; 3]])>,
    uvs: Option<(&[Vec2], &[[u32; 3]])>,
) -> VertexAttrs {
    fn pick<T: Copy>(values: &[T], index: &[[u32; 3]], keep: &[bool]) -> Vec<[T; 3]> {
        index
            .iter()
            .zip(keep)
            .filter(|(_, k)| **k)
            .map(|(f, _)| f.map(|i| values[i as usize]))
            .collect()
    }
    VertexAttrs {
        normals: normals.map_or_else(Vec::new, |(v, i)| pick(v, i, keep)),
        uvs: uvs.map_or_else(Vec::new, |(v, i)| pick(v, i, keep)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_lines_are_read_and_checked() {
        let n = parse_normal("0 0 2".split_whitespace()).unwrap();
        assert_eq!(n, Vec3::Z);
        let e = parse_normal("0 0".split_whitespace()).unwrap_err();
        assert_eq!(e.0, None);
        assert!(e.1.contains("needs 3 numbers, found 2"), "{}", e.1);
        let e = parse_normal("0 x 1".split_whitespace()).unwrap_err();
        assert_eq!(e.0, Some(2));
        assert!(parse_normal("0 0 0".split_whitespace()).is_err());
        assert!(parse_normal("0 0 1 1".split_whitespace()).is_err());
        assert!(parse_normal("nan 0 1".split_whitespace()).is_err());
        // Tiny and huge normals keep their direction.
        assert_eq!(
            parse_normal("0 1e-30 0".split_whitespace()).unwrap(),
            Vec3::Y
        );
        assert_eq!(
            parse_normal("0 1e30 0".split_whitespace()).unwrap(),
            Vec3::Y
        );
    }

    #[test]
    fn texcoord_lines_take_one_to_three_numbers() {
        assert_eq!(
            parse_texcoord("0.5".split_whitespace()).unwrap(),
            Vec2::new(0.5, 0.0)
        );
        assert_eq!(
            parse_texcoord("0.5 0.25 1".split_whitespace()).unwrap(),
            Vec2::new(0.5, 0.25)
        );
        assert!(parse_texcoord("".split_whitespace()).is_err());
        assert!(parse_texcoord("1 2 3 4".split_whitespace()).is_err());
        assert!(parse_texcoord("1 inf".split_whitespace()).is_err());
    }

    #[test]
    fn corner_parts_of_every_form() {
        assert_eq!(corner_parts("7"), (None, None));
        assert_eq!(corner_parts("7/2"), (Some(Ok(2)), None));
        assert_eq!(corner_parts("7//3"), (None, Some(Ok(3))));
        assert_eq!(corner_parts("7/2/-1"), (Some(Ok(2)), Some(Ok(-1))));
        assert_eq!(corner_parts("7/x/3"), (Some(Err("x")), Some(Ok(3))));
    }

    #[test]
    fn computed_normals_weigh_faces_by_angle_or_area() {
        // A vertex at the origin shared by a big face in z = 0 and a small one in x = 0.
        let p = [
            Vec3::ZERO,
            Vec3::new(4.0, 0.0, 0.0),
            Vec3::new(0.0, 4.0, 0.0),
            Vec3::new(0.0, 0.0, -1.0),
        ];
        // Front normals (c - a) x (b - a): +z for the first, -x for the second.
        let faces = [[0, 2, 1], [0, 3, 2]];
        let area = vertex_normals(&p, &faces, false)[0];
        let angle = vertex_normals(&p, &faces, true)[0];
        let n0 = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
        assert_eq!(n0, Vec3::Z);
        let f0 = (p[1] - p[0]).cross(p[2] - p[0]);
        let f1 = (p[2] - p[0]).cross(p[3] - p[0]);
        assert!(area.abs_diff_eq((f0 + f1).normalize(), 1e-6), "{area}");
        // Both faces have a right angle at the vertex: equal weights.
        assert!(
            angle.abs_diff_eq((f0.normalize() + f1.normalize()).normalize(), 1e-6),
            "{angle}"
        );
    }
}

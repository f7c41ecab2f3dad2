//! Importing Wavefront OBJ meshes (contracts.md, "OBJ files"), through `tobj`.
//!
//! Only `v` and `f` lines count; every other keyword and comment is ignored, so the text is
//! filtered to those two before tobj sees it (tobj would otherwise refuse a malformed `vt`
//! line that the spec says to ignore). Polygons of more than three vertices are
//! triangulated as fans. Each vertex becomes `p * scale + offset`, scale first, per
//! component. Triangles without area are skipped and counted.
//!
//! tobj's errors say what went wrong but not where, so when it refuses a file the importer
//! scans the text itself to find the line and column and to say what it found there.

use super::{FactoryError, FileLocation, num, vec3};
use crate::error::ErrorKind;
use crate::geom::{Mesh, Triangle};
use crate::shade::ShaderId;
use glam::Vec3;
use std::io::Cursor;
use std::path::{Path, PathBuf};

/// What the scene gives an OBJ import.
#[derive(Debug, Clone)]
pub struct ObjArgs {
    /// The file, already resolved against the scene file's folder.
    pub file: Option<PathBuf>,
    /// How the file was written in the scene, for messages.
    pub file_as_written: Option<String>,
    /// The shader of every triangle.
    pub shader: Option<ShaderId>,
    /// The uniform scale (applied first). A scale <= 0 is legal (the spec says so).
    pub scale: f32,
    /// The offset (applied after the scale).
    pub offset: Option<Vec3>,
}

/// An imported mesh and what the import saw.
#[derive(Debug, Clone)]
pub struct ObjImport {
    /// The triangles, transformed.
    pub mesh: Mesh,
    /// The shader of the mesh.
    pub shader: ShaderId,
    /// `v` lines read.
    pub vertices: usize,
    /// Triangles after triangulation, degenerate ones included.
    pub triangles: usize,
    /// Triangles skipped because they have no area (after scaling).
    pub skipped_degenerate: usize,
}

/// Imports an OBJ file.
///
/// # Errors
/// In the order of contracts.md: invalid argument if the file, the shader or the offset is
/// missing, an offset component is not finite, or the scale is not finite; not found if the
/// file does not exist (naming the path tried); then parse errors with the OBJ file's line
/// and column: malformed `v` or `f` lines, face indices out of range, vertices that are not
/// finite after scaling.
pub fn import(args: &ObjArgs) -> Result<ObjImport, FactoryError> {
    let path = args.file.as_deref().ok_or_else(|| {
        FactoryError::invalid("file", "mesh needs an OBJ file, but `file` is missing")
    })?;
    let shader = args.shader.ok_or_else(|| {
        FactoryError::invalid("shader", "mesh needs a shader, but `shader` is missing")
    })?;
    let offset = args.offset.ok_or_else(|| {
        FactoryError::invalid("offset", "mesh needs an offset, but `offset` is missing")
    })?;
    if !offset.is_finite() {
        return Err(FactoryError::invalid(
            "offset",
            format!(
                "mesh offset must have finite components, found {}",
                vec3(offset)
            ),
        )
        .with_label("expected three finite numbers"));
    }
    if !args.scale.is_finite() {
        return Err(FactoryError::invalid(
            "scale",
            format!(
                "mesh scale must be a finite number, found {}",
                num(args.scale)
            ),
        )
        .with_label("expected a finite number"));
    }
    let bytes = read(path, args.file_as_written.as_deref())?;
    parse(path, &bytes, shader, args.scale, offset)
}

fn read(path: &Path, as_written: Option<&str>) -> Result<Vec<u8>, FactoryError> {
    std::fs::read(path).map_err(|e| {
        let shown = path.display();
        let (kind, message) = match e.kind() {
            std::io::ErrorKind::NotFound => {
                (ErrorKind::NotFound, format!("OBJ file not found: {shown}"))
            }
            _ => (ErrorKind::Io, format!("cannot read OBJ file {shown}: {e}")),
        };
        let mut err = FactoryError::new(kind, Some("file"), message).with_label("this file");
        if let Some(w) = as_written
            && Path::new(w).is_relative()
        {
            err = err.with_help(format!(
                "`{w}` is resolved relative to the scene file's folder"
            ));
        }
        err
    })
}

/// Keeps the `v` and `f` lines and blanks every other one (so line numbers stay the same).
fn filter_v_and_f(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for line in text.split_inclusive('\n') {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") | Some("f") => out.push_str(line),
            _ => out.push('\n'),
        }
    }
    out
}

/// Parses OBJ `bytes` read from `path` into a mesh.
///
/// # Errors
/// Parse errors with the line and column (see [`import`]).
pub fn parse(
    path: &Path,
    bytes: &[u8],
    shader: ShaderId,
    scale: f32,
    offset: Vec3,
) -> Result<ObjImport, FactoryError> {
    let text = match std::str::from_utf8(bytes) {
        Ok(t) => t,
        Err(e) => {
            let valid = &bytes[..e.valid_up_to()];
            let line = valid.iter().filter(|&&b| b == b'\n').count() + 1;
            let line_start = valid.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
            let prefix = String::from_utf8_lossy(&bytes[line_start..e.valid_up_to()]);
            let end = bytes[line_start..]
                .iter()
                .position(|&b| b == b'\n')
                .map_or(bytes.len(), |i| line_start + i);
            return Err(located(
                path,
                line,
                prefix.chars().count() + 1,
                1,
                String::from_utf8_lossy(&bytes[line_start..end]).into_owned(),
                "OBJ file is not valid UTF-8 text".into(),
                "invalid byte",
            ));
        }
    };
    let filtered = filter_v_and_f(text);
    let options = tobj::LoadOptions {
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    let loaded = tobj::load_obj_buf(&mut Cursor::new(filtered.as_bytes()), &options, |_| {
        Ok((Vec::new(), Default::default()))
    });
    let models = match loaded {
        Ok((models, _materials)) => models,
        Err(e) => return Err(locate_error(path, text, e)),
    };
    let mut triangles = Vec::new();
    let mut total = 0usize;
    for model in &models {
        let m = &model.mesh;
        for face in m.indices.chunks_exact(3) {
            total += 1;
            let corner = |i: u32| {
                let i = i as usize * 3;
                Vec3::new(m.positions[i], m.positions[i + 1], m.positions[i + 2]) * scale + offset
            };
            let tri = Triangle::new(corner(face[0]), corner(face[1]), corner(face[2]));
            if !(tri.a.is_finite() && tri.b.is_finite() && tri.c.is_finite()) {
                return Err(locate_non_finite(path, text, scale, offset));
            }
            if !tri.is_degenerate() {
                triangles.push(tri);
            }
        }
    }
    let vertices = text
        .lines()
        .filter(|l| l.split_whitespace().next() == Some("v"))
        .count();
    let skipped_degenerate = total - triangles.len();
    Ok(ObjImport {
        mesh: Mesh::new(triangles),
        shader,
        vertices,
        triangles: total,
        skipped_degenerate,
    })
}

fn located(
    path: &Path,
    line: usize,
    column: usize,
    len: usize,
    line_text: String,
    message: String,
    label: &str,
) -> FactoryError {
    let mut e = FactoryError::new(ErrorKind::Parse, Some("file"), message).with_label(label);
    e.file_location = Some(Box::new(FileLocation {
        path: path.to_path_buf(),
        line,
        column,
        len: len.max(1),
        line_text,
    }));
    e
}

/// The words of a line with their char columns (1-based).
fn words_with_columns(line: &str) -> Vec<(usize, &str)> {
    let mut out = Vec::new();
    let mut start: Option<(usize, usize)> = None; // (byte, col)
    for (col, (byte, ch)) in (1..).zip(line.char_indices()) {
        if ch.is_whitespace() {
            if let Some((b, c)) = start.take() {
                out.push((c, &line[b..byte]));
            }
        } else if start.is_none() {
            start = Some((byte, col));
        }
    }
    if let Some((b, c)) = start {
        out.push((c, &line[b..]));
    }
    out
}

/// Finds the line tobj refused and says what is wrong there.
fn locate_error(path: &Path, text: &str, e: tobj::LoadError) -> FactoryError {
    let total_vertices = text
        .lines()
        .filter(|l| l.split_whitespace().next() == Some("v"))
        .count();
    let mut seen_vertices = 0usize;
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let words = words_with_columns(raw);
        let at = |col: usize, len: usize, message: String, label: &str| {
            located(path, line_no, col, len, raw.to_owned(), message, label)
        };
        match words.first().map(|w| w.1) {
            Some("v") => {
                seen_vertices += 1;
                let coords = &words[1..];
                for (k, &(col, w)) in coords.iter().take(3).enumerate() {
                    if w.parse::<f32>().is_err() {
                        return at(
                            col,
                            w.chars().count(),
                            format!("vertex coordinate {} is not a number, found `{w}`", k + 1),
                            "expected a number",
                        );
                    }
                }
                if coords.len() < 3 {
                    let col = raw.chars().count() + 1;
                    return at(
                        col,
                        1,
                        format!("`v` needs three coordinates, found {}", coords.len()),
                        "expected a coordinate here",
                    );
                }
                match coords.len() {
                    3 | 6 => {}
                    4 => {
                        let (col, w) = coords[3];
                        match w.parse::<f32>() {
                            Ok(0.0) => {
                                return at(
                                    col,
                                    w.chars().count(),
                                    "vertex weight w must not be 0".into(),
                                    "w = 0",
                                );
                            }
                            Ok(_) => {}
                            Err(_) => {
                                return at(
                                    col,
                                    w.chars().count(),
                                    format!("vertex weight is not a number, found `{w}`"),
                                    "expected a number",
                                );
                            }
                        }
                    }
                    _ => {
                        let (col, w) = coords[3];
                        return at(
                            col,
                            w.chars().count(),
                            format!(
                                "`v` takes three coordinates (and optionally w or r g b), found {} values",
                                coords.len()
                            ),
                            "unexpected value",
                        );
                    }
                }
            }
            Some("f") => {
                for &(col, w) in &words[1..] {
                    let index_text = w.split('/').next().unwrap_or("");
                    let len = w.chars().count();
                    let Ok(index) = index_text.parse::<i64>() else {
                        return at(
                            col,
                            len,
                            format!("face index is not an integer, found `{w}`"),
                            "expected a vertex index",
                        );
                    };
                    if index == 0 {
                        return at(
                            col,
                            len,
                            "face index 0 is out of range: OBJ indices start at 1".into(),
                            "out of range",
                        );
                    }
                    let resolved = if index < 0 {
                        seen_vertices as i64 + index + 1
                    } else {
                        index
                    };
                    if resolved < 1 || resolved as usize > total_vertices {
                        return at(
                            col,
                            len,
                            format!(
                                "face index {index} is out of range: the file defines {total_vertices} vertices"
                            ),
                            "out of range",
                        );
                    }
                }
            }
            _ => {}
        }
    }
    FactoryError::new(
        ErrorKind::Parse,
        Some("file"),
        format!("cannot read OBJ file {}: {e}", path.display()),
    )
}

/// Finds the first vertex that is not finite after `p * scale + offset`.
fn locate_non_finite(path: &Path, text: &str, scale: f32, offset: Vec3) -> FactoryError {
    for (i, raw) in text.lines().enumerate() {
        let words = words_with_columns(raw);
        if words.first().map(|w| w.1) != Some("v") {
            continue;
        }
        let parsed: Vec<f32> = words[1..]
            .iter()
            .take(3)
            .filter_map(|(_, w)| w.parse().ok())
            .collect();
        if parsed.len() == 3 {
            let p = Vec3::new(parsed[0], parsed[1], parsed[2]);
            let q = p * scale + offset;
            if !q.is_finite() {
                let col = words[1].0;
                let len = raw.chars().count() + 1 - col;
                let what = if p.is_finite() {
                    format!(
                        "vertex {} becomes {} after scale {} and offset {}",
                        vec3(p),
                        vec3(q),
                        num(scale),
                        vec3(offset)
                    )
                } else {
                    format!("vertex {} is not finite", vec3(p))
                };
                return located(
                    path,
                    i + 1,
                    col,
                    len,
                    raw.to_owned(),
                    format!("{what}: coordinates must be finite numbers"),
                    "not finite",
                );
            }
        }
    }
    FactoryError::new(
        ErrorKind::Parse,
        Some("file"),
        format!(
            "OBJ file {} has a vertex that is not finite",
            path.display()
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_str(text: &str, scale: f32, offset: Vec3) -> Result<ObjImport, FactoryError> {
        parse(
            Path::new("test.obj"),
            text.as_bytes(),
            ShaderId(0),
            scale,
            offset,
        )
    }

    const SQUARE: &str =
        "# comment\nv 0.0 0.0 0.0\nv 1.0 0.0 0.0\nv 0.0 1.0 0.0\nv 1.0 1.0 0.0\nf 1 2 3\nf 3 2 4\n";

    #[test]
    fn reads_the_square_of_the_assignment() {
        let m = parse_str(SQUARE, 1.0, Vec3::ZERO).unwrap();
        assert_eq!(m.vertices, 4);
        assert_eq!(m.mesh.len(), 2);
        assert_eq!(
            m.mesh.triangles[0],
            Triangle::new(Vec3::ZERO, Vec3::X, Vec3::Y)
        );
    }

    #[test]
    fn scale_then_offset() {
        let m = parse_str(SQUARE, 25.0, Vec3::new(-3.0, 0.0, 0.0)).unwrap();
        let t = m.mesh.triangles[1];
        assert_eq!(t.a, Vec3::new(-3.0, 25.0, 0.0));
        assert_eq!(t.b, Vec3::new(22.0, 0.0, 0.0));
        assert_eq!(t.c, Vec3::new(22.0, 25.0, 0.0));
    }

    #[test]
    fn shipped_models_have_the_documented_sizes() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
        for (file, vertices, triangles) in [
            ("simple.obj", 3, 1),
            ("pyramid.obj", 5, 6),
            ("bunny.obj", 2503, 4968),
        ] {
            let path = dir.join(file);
            let bytes = std::fs::read(&path).unwrap();
            let m = parse(&path, &bytes, ShaderId(0), 1.0, Vec3::ZERO).unwrap();
            assert_eq!(
                (m.vertices, m.triangles, m.skipped_degenerate),
                (vertices, triangles, 0),
                "{file}"
            );
        }
    }

    #[test]
    fn exponents_and_runs_of_whitespace() {
        let m = parse_str(
            "v  -3.4101800e-003\t0 0\nv 1   0 0\nv 0 1 0\nf 1  2\t3\n",
            1.0,
            Vec3::ZERO,
        )
        .unwrap();
        assert!((m.mesh.triangles[0].a.x + 3.41018e-3).abs() < 1e-9);
    }

    #[test]
    fn polygons_are_triangulated_and_other_keywords_ignored() {
        let text = "mtllib x.mtl\no thing\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt what ever\nvn 0 0\nusemtl y\ns off\nf 1/1/1 2/2/2 3/3/3 4/4/4\nl 1 2\n";
        let m = parse_str(text, 1.0, Vec3::ZERO).unwrap();
        assert_eq!(m.mesh.len(), 2);
        assert_eq!(m.triangles, 2);
    }

    #[test]
    fn negative_scale_is_legal_and_degenerate_triangles_are_skipped() {
        let m = parse_str(SQUARE, -2.0, Vec3::ZERO).unwrap();
        assert_eq!(m.mesh.len(), 2);
        let m = parse_str(SQUARE, 0.0, Vec3::ZERO).unwrap();
        assert_eq!((m.mesh.len(), m.skipped_degenerate), (0, 2));
        let m = parse_str(
            "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\nf 1 1 1\n",
            1.0,
            Vec3::ZERO,
        )
        .unwrap();
        assert_eq!((m.mesh.len(), m.skipped_degenerate), (1, 2));
    }

    fn loc(e: &FactoryError) -> (usize, usize) {
        let l = e.file_location.as_ref().expect("a location");
        (l.line, l.column)
    }

    #[test]
    fn broken_vertex_line_is_located() {
        let e = parse_str("v 0 0 0\nv 1 abc 0\n", 1.0, Vec3::ZERO).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Parse);
        assert_eq!(loc(&e), (2, 5));
        assert!(e.message.contains("`abc`"), "{}", e.message);
        let e = parse_str("v 0 0 0\nv 1 2\n", 1.0, Vec3::ZERO).unwrap_err();
        assert_eq!(loc(&e).0, 2);
    }

    #[test]
    fn face_index_out_of_range_is_located() {
        let e = parse_str(
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 7\n",
            1.0,
            Vec3::ZERO,
        )
        .unwrap_err();
        assert_eq!(loc(&e), (5, 7));
        assert!(
            e.message.contains("7") && e.message.contains("3 vertices"),
            "{}",
            e.message
        );
        let e = parse_str("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", 1.0, Vec3::ZERO).unwrap_err();
        assert_eq!(loc(&e), (4, 3));
        let e = parse_str("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 x 2\n", 1.0, Vec3::ZERO).unwrap_err();
        assert_eq!(loc(&e), (4, 5));
    }

    #[test]
    fn non_finite_vertices_are_refused_with_their_line() {
        let e = parse_str("v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n", 1.0, Vec3::ZERO).unwrap_err();
        assert_eq!(loc(&e).0, 3);
        let e = parse_str("v 0 0 0\nv 1 0 0\nv 1e30 1 0\nf 1 2 3\n", 1e10, Vec3::ZERO).unwrap_err();
        assert_eq!(loc(&e).0, 3);
        assert!(e.message.contains("after scale"), "{}", e.message);
    }

    #[test]
    fn not_utf8_is_located() {
        let e = parse(
            Path::new("x.obj"),
            b"v 0 0 0\nv \xff 0 0\n",
            ShaderId(0),
            1.0,
            Vec3::ZERO,
        )
        .unwrap_err();
        assert_eq!(loc(&e), (2, 3));
    }

    #[test]
    fn argument_errors_come_in_the_spec_order() {
        let args = ObjArgs {
            file: None,
            file_as_written: None,
            shader: None,
            scale: f32::NAN,
            offset: None,
        };
        assert_eq!(import(&args).unwrap_err().arg, Some("file"));
        let args = ObjArgs {
            file: Some("nope.obj".into()),
            ..args
        };
        assert_eq!(import(&args).unwrap_err().arg, Some("shader"));
        let args = ObjArgs {
            shader: Some(ShaderId(0)),
            ..args
        };
        assert_eq!(import(&args).unwrap_err().arg, Some("offset"));
        let args = ObjArgs {
            offset: Some(Vec3::new(0.0, f32::INFINITY, 0.0)),
            ..args
        };
        assert_eq!(import(&args).unwrap_err().arg, Some("offset"));
        let args = ObjArgs {
            offset: Some(Vec3::ZERO),
            ..args
        };
        assert_eq!(import(&args).unwrap_err().arg, Some("scale"));
        let args = ObjArgs { scale: 1.0, ..args };
        let e = import(&args).unwrap_err();
        assert_eq!(e.kind, ErrorKind::NotFound);
        assert!(e.message.contains("nope.obj"));
    }
}

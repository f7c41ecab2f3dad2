//! Importing Wavefront OBJ meshes (contracts.md, "OBJ files").
//!
//! `v` and `f` lines always count. `vn` and `vt` lines, and the normal and texture parts
//! of face corners (`v/vt/vn`), are read when the mesh asks for them (`normals: FromFile`,
//! `uv: FromFile`, see [`super::obj_attrs`]) and ignored otherwise. Every other keyword
//! (`o`, `g`, `s`, `mtllib`, `usemtl`, `l`, ...) is ignored, and so is everything from a
//! `#` to the end of its line, on any line. Faces may refer to vertices (and normals and
//! texture coordinates) by 1-based or negative (relative) index, and polygons of more than
//! three vertices are triangulated as fans around their first corner. Each vertex becomes
//! `p * scale + offset`, scale first, per component. Triangles without area are skipped
//! and counted. Every problem is reported with the OBJ file's line and column.
//!
//! The reader is ronray's own rather than `tobj`'s: tobj takes 0.47 s for the benchmark's
//! 1M-triangle mesh on the project machine (a `String` and hash-map lookups per line and
//! corner) and its errors carry no position, while this reader parses chunks of lines on
//! every core and knows where it is. `tobj` stays as the test oracle: a property test
//! checks that both read the same triangles, normals and texture coordinates from the
//! same files.

use super::decimal::{PlainDecimal, plain_decimal};
use super::obj_attrs::{self, MeshSettings, Normals};
use super::{Diagnostic, Location, num, vec3};
use crate::error::ErrorKind;
use crate::geom::{Mesh, Triangle};
use crate::shade::ShaderId;
use glam::{Vec2, Vec3};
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
    /// Winding, normals and UVs.
    pub settings: MeshSettings,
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
    /// The `f` line of the first triangle skipped, if any.
    pub first_degenerate: Option<Location>,
}

/// Imports an OBJ file.
///
/// # Errors
/// In the order of contracts.md: invalid argument if the file, the shader or the offset is
/// missing, an offset component is not finite, or the scale is not finite; not found if the
/// file does not exist (naming the path tried); then parse errors with the OBJ file's line
/// and column: malformed `v` or `f` lines, face indices out of range, vertices that are not
/// finite after scaling.
pub fn import(args: &ObjArgs) -> Result<ObjImport, Diagnostic> {
    let (path, shader, offset) = check_args(args)?;
    let bytes = read(path, args.file_as_written.as_deref())?;
    parse_with(path, &bytes, shader, args.scale, offset, args.settings)
}

/// The checks of [`import`] that come before the file is read, in their order: the file,
/// the shader and the offset given, the offset and the scale finite.
///
/// # Errors
/// The first of them that fails.
pub fn check_args(args: &ObjArgs) -> Result<(&Path, ShaderId, Vec3), Diagnostic> {
    let path = super::file_given(
        args.file.as_deref(),
        args.file_as_written.as_deref(),
        "mesh needs an OBJ file",
        "an OBJ file",
    )?;
    let shader = args.shader.ok_or_else(|| {
        Diagnostic::invalid("shader", "mesh needs a shader, but `shader` is missing")
    })?;
    let offset = args.offset.ok_or_else(|| {
        Diagnostic::invalid("offset", "mesh needs an offset, but `offset` is missing")
    })?;
    if !offset.is_finite() {
        return Err(Diagnostic::invalid(
            "offset",
            format!(
                "mesh offset must have finite components, found {}",
                vec3(offset)
            ),
        )
        .with_label("expected three finite numbers")
        .with_f32_range_help(offset.to_array().iter().any(|c| c.is_infinite())));
    }
    if !args.scale.is_finite() {
        return Err(Diagnostic::invalid(
            "scale",
            format!(
                "mesh scale must be a finite number, found {}",
                num(args.scale)
            ),
        )
        .with_label("expected a finite number")
        .with_f32_range_help(args.scale.is_infinite()));
    }
    Ok((path, shader, offset))
}

fn read(path: &Path, as_written: Option<&str>) -> Result<Vec<u8>, Diagnostic> {
    std::fs::read(path).map_err(|e| {
        let shown = path.display();
        let (kind, message) = match e.kind() {
            std::io::ErrorKind::NotFound => {
                (ErrorKind::NotFound, format!("OBJ file not found: {shown}"))
            }
            _ => (ErrorKind::Io, format!("cannot read OBJ file {shown}: {e}")),
        };
        let mut err = Diagnostic::about(kind, "file", message).with_label("this file");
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

/// Files smaller than this are parsed on one thread (splitting costs more than it saves:
/// a trip through the pool and the runs' results joined, tens of microseconds, against
/// about 3M instructions, most of a millisecond, for 64 KiB of lines; the bench bunny's
/// 110 KB took 5.6M on one thread before this was lowered from 1 MiB).
const PARALLEL_BYTES: usize = 1 << 16;

/// Parses OBJ `bytes` read from `path` into a mesh, with the default settings.
///
/// # Errors
/// Parse errors with the line and column (see [`import`]).
pub fn parse(
    path: &Path,
    bytes: &[u8],
    shader: ShaderId,
    scale: f32,
    offset: Vec3,
) -> Result<ObjImport, Diagnostic> {
    parse_with(path, bytes, shader, scale, offset, MeshSettings::default())
}

/// Parses OBJ `bytes` read from `path` into a mesh, with `settings`.
///
/// # Errors
/// Parse errors with the line and column (see [`import`]).
pub fn parse_with(
    path: &Path,
    bytes: &[u8],
    shader: ShaderId,
    scale: f32,
    offset: Vec3,
    settings: MeshSettings,
) -> Result<ObjImport, Diagnostic> {
    // Pass 1, per run of lines on every core: the UTF-8 check, the line count, and the
    // vertices (and normals and texture coordinates), so that pass 2 can resolve
    // relative indices and check every index against the file's counts.
    let chunks = match split_lines(bytes) {
        Ok(c) => c,
        Err(valid) => return Err(not_utf8(path, bytes, valid)),
    };
    let counts: Vec<Counts> = chunks.iter().map(|c| c.counts).collect();
    // The whole file as text, for the messages that search it (they are rare, and every
    // run of its lines is checked to be UTF-8 already, so this cannot fail).
    let whole_text = || std::str::from_utf8(bytes).unwrap_or_default();
    let mut total = Counts::default();
    let mut first = Vec::with_capacity(chunks.len());
    for c in &counts {
        first.push(total);
        total = total.add(*c);
    }
    // Pass 2: parse, transform, triangulate.
    let parsed: Vec<Result<Parsed, LineError>> = map_chunks_indexed(&chunks, |i, c| {
        let ctx = ChunkContext {
            first: first[i],
            total,
            scale,
            offset,
            settings,
        };
        parse_chunk(c.text, &ctx)
    });
    let mut all = Parsed::default();
    all.vertices.reserve(total.v);
    let parsed_faces = |f: fn(&Parsed) -> usize| -> usize {
        parsed.iter().filter_map(|r| r.as_ref().ok()).map(f).sum()
    };
    all.faces.reserve_exact(parsed_faces(|p| p.faces.len()));
    all.face_normals
        .reserve_exact(parsed_faces(|p| p.face_normals.len()));
    all.face_uvs
        .reserve_exact(parsed_faces(|p| p.face_uvs.len()));
    for (chunk, result) in chunks.iter().zip(parsed) {
        match result {
            Ok(p) => all.append(p),
            Err(e) => return Err(e.locate(path, whole_text(), chunk.first_line)),
        }
    }
    let Parsed {
        vertices,
        normals,
        texcoords,
        mut faces,
        mut face_normals,
        mut face_uvs,
    } = all;
    if settings.winding == crate::geom::Winding::CounterClockwise {
        // Stored as (a, c, b), whose normal (c - a) x (b - a) is the file's front.
        for f in faces
            .iter_mut()
            .chain(&mut face_normals)
            .chain(&mut face_uvs)
        {
            f.swap(1, 2);
        }
    }
    let corners = |f: &[u32; 3]| {
        Triangle::new(
            vertices[f[0] as usize],
            vertices[f[1] as usize],
            vertices[f[2] as usize],
        )
    };
    let (all, keep) = triangles_of(&faces, &vertices);
    let mesh = if settings.normals == Normals::Flat && !settings.reads_vt() {
        Mesh::new(kept(all, &keep))
    } else {
        let computed;
        let normals = match settings.normals {
            Normals::Flat => None,
            Normals::FromFile => Some((normals.as_slice(), face_normals.as_slice())),
            Normals::AngleWeighted | Normals::AreaWeighted => {
                let kept: Vec<[u32; 3]> = faces
                    .iter()
                    .zip(&keep)
                    .filter_map(|(f, k)| k.then_some(*f))
                    .collect();
                let by_angle = settings.normals == Normals::AngleWeighted;
                computed = obj_attrs::vertex_normals(&vertices, &kept, by_angle);
                Some((computed.as_slice(), faces.as_slice()))
            }
        };
        let uvs = settings
            .reads_vt()
            .then_some((texcoords.as_slice(), face_uvs.as_slice()));
        let attrs = obj_attrs::gather(&keep, normals, uvs);
        Mesh::with_attrs(kept(all, &keep), attrs)
    };
    let skipped_degenerate = faces.len() - mesh.len();
    let first_degenerate = if skipped_degenerate > 0 {
        faces
            .iter()
            .position(|f| corners(f).is_degenerate())
            .and_then(|k| face_line(path, whole_text(), k))
    } else {
        None
    };
    Ok(ObjImport {
        mesh,
        shader,
        vertices: total.v,
        triangles: faces.len(),
        skipped_degenerate,
        first_degenerate,
    })
}

/// The triangles of `faces` (corner indices into `vertices`), and for each whether it has
/// an area (is kept), made on every core for big meshes (on one core the million
/// triangles of the benchmark's mesh and their f64 area test took 40 ms).
fn triangles_of(faces: &[[u32; 3]], vertices: &[Vec3]) -> (Vec<Triangle>, Vec<bool>) {
    use rayon::prelude::*;
    let triangle = |f: &[u32; 3]| {
        let t = Triangle::new(
            vertices[f[0] as usize],
            vertices[f[1] as usize],
            vertices[f[2] as usize],
        );
        (t, !t.is_degenerate())
    };
    let (mut all, mut keep) = (Vec::new(), Vec::new());
    if faces.len() < PARALLEL_FACES {
        (all, keep) = faces.iter().map(triangle).unzip();
    } else {
        faces
            .par_iter()
            .with_min_len(PARALLEL_FACES / 4)
            .map(triangle)
            .unzip_into_vecs(&mut all, &mut keep);
    }
    (all, keep)
}

/// Meshes with fewer faces than this make their triangles on one core.
const PARALLEL_FACES: usize = 1 << 14;

/// The triangles of `all` that `keep` keeps, in order (`all` itself when it keeps all).
fn kept(all: Vec<Triangle>, keep: &[bool]) -> Vec<Triangle> {
    if keep.iter().all(|&k| k) {
        return all;
    }
    all.into_iter()
        .zip(keep)
        .filter_map(|(t, &k)| k.then_some(t))
        .collect()
}

/// The `f` line that gives triangle `k` of the file (faces are fans of `n - 2` triangles),
/// marked from the `f` to the end of its last corner.
fn face_line(path: &Path, text: &str, mut k: usize) -> Option<Location> {
    for (i, raw) in text.lines().enumerate() {
        let words = words_with_columns(strip_comment(raw));
        if words.first().map(|w| w.1) != Some("f") {
            continue;
        }
        let triangles = words.len().saturating_sub(3);
        if k < triangles {
            let (col, _) = words[0];
            let (last_col, last) = words[words.len() - 1];
            return Some(Location {
                file: path.display().to_string(),
                line: i + 1,
                column: col,
                len: last_col + last.chars().count() - col,
                line_text: raw.to_owned(),
            });
        }
        k -= triangles;
    }
    None
}

fn not_utf8(path: &Path, bytes: &[u8], valid: usize) -> Diagnostic {
    let before = &bytes[..valid];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let line_start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |i| i + 1);
    let prefix = String::from_utf8_lossy(&bytes[line_start..valid]);
    let end = bytes[line_start..]
        .iter()
        .position(|&b| b == b'\n')
        .map_or(bytes.len(), |i| line_start + i);
    located(
        path,
        line,
        prefix.chars().count() + 1,
        1,
        String::from_utf8_lossy(&bytes[line_start..end]).into_owned(),
        "OBJ file is not valid UTF-8 text".into(),
        "invalid byte",
    )
}

/// A run of whole lines of the file.
struct Chunk<'a> {
    text: &'a str,
    /// 1-based number of its first line.
    first_line: usize,
    /// Its `v`, `vt` and `vn` lines.
    counts: Counts,
}

/// Cuts the file into runs of whole lines, about one per thread (and a few more for
/// balance; one run for small files), and checks, counts and numbers them on every core.
/// A run ends after a `\n`, which UTF-8 never uses inside a character, so the file is
/// UTF-8 exactly when every run is, and the first invalid byte of the first run that is
/// not is the file's first.
///
/// # Errors
/// The offset of the file's first byte that is not UTF-8.
fn split_lines(bytes: &[u8]) -> Result<Vec<Chunk<'_>>, usize> {
    use rayon::prelude::*;
    let pieces = if bytes.len() < PARALLEL_BYTES {
        1
    } else {
        4 * rayon::current_num_threads()
    };
    let target = bytes.len() / pieces + 1;
    let mut ranges = Vec::with_capacity(pieces);
    let mut start = 0;
    while start < bytes.len() {
        let mut end = (start + target).min(bytes.len());
        while end < bytes.len() && bytes[end - 1] != b'\n' {
            end += 1;
        }
        ranges.push(start..end);
        start = end;
    }
    let scan = |r: &std::ops::Range<usize>| {
        let piece = &bytes[r.clone()];
        let text = std::str::from_utf8(piece).map_err(|e| r.start + e.valid_up_to())?;
        let lines = piece.iter().filter(|&&b| b == b'\n').count();
        Ok((text, lines, count_elements(text)))
    };
    let scanned: Vec<Result<(&str, usize, Counts), usize>> = if ranges.len() == 1 {
        vec![scan(&ranges[0])]
    } else {
        ranges.par_iter().map(scan).collect()
    };
    let mut chunks = Vec::with_capacity(scanned.len());
    let mut line = 1;
    for s in scanned {
        let (text, lines, counts) = s?;
        chunks.push(Chunk {
            text,
            first_line: line,
            counts,
        });
        line += lines;
    }
    Ok(chunks)
}

fn map_chunks_indexed<T: Send>(
    chunks: &[Chunk<'_>],
    f: impl Fn(usize, &Chunk<'_>) -> T + Sync + Send,
) -> Vec<T> {
    use rayon::prelude::*;
    if chunks.len() == 1 {
        return vec![f(0, &chunks[0])];
    }
    chunks
        .par_iter()
        .enumerate()
        .map(|(i, c)| f(i, c))
        .collect()
}

/// The lines of `text`, cut at each `\n` by a plain byte search (a `\r` before it stays,
/// and is whitespace to every reader of a line); as `str::lines`, no empty last line.
#[inline]
fn lines(text: &str) -> Lines<'_> {
    Lines { text, pos: 0 }
}

struct Lines<'a> {
    text: &'a str,
    pos: usize,
}

impl<'a> Iterator for Lines<'a> {
    type Item = &'a str;

    #[inline]
    fn next(&mut self) -> Option<&'a str> {
        let bytes = self.text.as_bytes();
        if self.pos >= bytes.len() {
            return None;
        }
        let end = memchr::memchr(b'\n', &bytes[self.pos..]).map_or(bytes.len(), |i| self.pos + i);
        // `\n` is ASCII, so both ends are char boundaries.
        let line = &self.text[self.pos..end];
        self.pos = end + 1;
        Some(line)
    }
}

/// How many `v`, `vt` and `vn` lines a run of lines has (or, summed, precedes a chunk).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
struct Counts {
    v: usize,
    vt: usize,
    vn: usize,
}

impl Counts {
    fn add(self, o: Counts) -> Counts {
        Counts {
            v: self.v + o.v,
            vt: self.vt + o.vt,
            vn: self.vn + o.vn,
        }
    }
}

fn count_elements(text: &str) -> Counts {
    let mut c = Counts::default();
    for line in lines(text) {
        let b = trim_start(line).as_bytes();
        if b.first() != Some(&b'v') {
            continue;
        }
        let space = |i: usize| b.get(i).is_none_or(|c| c.is_ascii_whitespace());
        match b.get(1) {
            _ if space(1) => c.v += 1,
            Some(b't') if space(2) => c.vt += 1,
            Some(b'n') if space(2) => c.vn += 1,
            _ => {}
        }
    }
    c
}

/// `line.trim_start()`, with the common case (leading ASCII) done bytewise: `char`'s
/// whitespace among ASCII is the space, `\t`, `\n`, vertical tab, form feed and `\r`.
#[inline]
fn trim_start(line: &str) -> &str {
    let b = line.as_bytes();
    let lead = b
        .iter()
        .position(|&c| !matches!(c, b' ' | b'\t' | b'\n' | 0x0b | 0x0c | b'\r'))
        .unwrap_or(b.len());
    if b.get(lead).is_some_and(|&c| !c.is_ascii()) {
        return line.trim_start();
    }
    // `lead` follows only ASCII bytes, so it is a char boundary.
    &line[lead..]
}

/// The line without its comment: everything from the first `#` on.
#[inline]
fn strip_comment(line: &str) -> &str {
    match line.as_bytes().iter().position(|&b| b == b'#') {
        Some(i) => &line[..i],
        None => line,
    }
}

/// The vertex index at the start of a face corner (`7`, `7/2`, `-1//3`).
#[inline]
fn corner_index(w: &str) -> Option<i64> {
    let head = match w.as_bytes().iter().position(|&b| b == b'/') {
        Some(i) => &w[..i],
        None => w,
    };
    parse_integer(head)
}

/// `w` as `i64`'s parser reads it. Plain runs of up to 18 digits, optionally signed (all
/// an OBJ writer emits), are read directly; anything else goes to the standard parser.
#[inline]
fn parse_integer(w: &str) -> Option<i64> {
    let b = w.as_bytes();
    let (negative, digits) = match b.first() {
        Some(b'-') => (true, &b[1..]),
        Some(b'+') => (false, &b[1..]),
        _ => (false, b),
    };
    if digits.is_empty() || digits.len() > 18 {
        return w.parse().ok();
    }
    let mut m = 0i64;
    for &c in digits {
        if !c.is_ascii_digit() {
            return w.parse().ok();
        }
        m = m * 10 + i64::from(c - b'0');
    }
    Some(if negative { -m } else { m })
}

/// `w` as `f32`'s parser reads it (the nearest `f32`, ties to even).
///
/// The common form, an optional sign and digits with an optional point among them, is
/// read directly when the digits make an integer `m` of at most 2^24 with `k <= 10` of
/// them after the point: then `m` and `10^k` are exact `f32`s, so the one rounding of
/// `m / 10^k` is the nearest `f32` to the decimal (Clinger's fast path, which the standard
/// parser takes too). Everything else (exponents, `inf`, `nan`, long mantissas) goes to
/// the standard parser.
#[inline]
fn parse_coordinate(b: &[u8]) -> Option<f32> {
    const POW10: [f32; 11] = [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10];
    let standard = || std::str::from_utf8(b).ok()?.parse().ok();
    let Some(PlainDecimal {
        negative,
        mantissa: m,
        after,
    }) = plain_decimal(b)
    else {
        return standard();
    };
    if m > 1 << 24 || after >= POW10.len() {
        return standard();
    }
    let v = m as f32 / POW10[after];
    Some(if negative { -v } else { v })
}

/// What a chunk holds: its vertices (transformed), normals and texture coordinates (when
/// read), and its triangles (0-based indices into the file's vertices, and per corner into
/// its normals and texture coordinates when read).
#[derive(Default)]
struct Parsed {
    vertices: Vec<Vec3>,
    normals: Vec<Vec3>,
    texcoords: Vec<Vec2>,
    faces: Vec<[u32; 3]>,
    face_normals: Vec<[u32; 3]>,
    face_uvs: Vec<[u32; 3]>,
}

impl Parsed {
    fn append(&mut self, p: Parsed) {
        self.vertices.extend(p.vertices);
        self.normals.extend(p.normals);
        self.texcoords.extend(p.texcoords);
        self.faces.extend(p.faces);
        self.face_normals.extend(p.face_normals);
        self.face_uvs.extend(p.face_uvs);
    }
}

/// A problem on a line of a chunk: the 0-based line within the chunk, the word at fault (by
/// index among the line's words, or `None` for the end of the line), and what is wrong.
struct LineError {
    line: usize,
    word: Option<usize>,
    /// Mark from the word to the end of the line.
    to_end: bool,
    message: String,
    label: &'static str,
}

impl LineError {
    fn locate(self, path: &Path, text: &str, first_line: usize) -> Diagnostic {
        let line_no = first_line + self.line;
        let raw = text.lines().nth(line_no - 1).unwrap_or("");
        // Columns are counted in the line as written; its end is where a comment starts.
        let code = strip_comment(raw);
        let words = words_with_columns(code);
        let end = code.trim_end().chars().count() + 1;
        let (col, len) = match self.word.and_then(|w| words.get(w)) {
            Some(&(col, _)) if self.to_end => (col, end - col),
            Some(&(col, w)) => (col, w.chars().count()),
            None if code.len() < raw.len() => (end, 1),
            None => (raw.chars().count() + 1, 1),
        };
        located(
            path,
            line_no,
            col,
            len,
            raw.to_owned(),
            self.message,
            self.label,
        )
    }
}

/// What every chunk's parse shares: where the chunk starts among the file's elements,
/// the file's totals, the transform and the settings.
struct ChunkContext {
    first: Counts,
    total: Counts,
    scale: f32,
    offset: Vec3,
    settings: MeshSettings,
}

/// An index of a face corner (`word`, the corner's place on the line), 1-based or
/// negative, resolved against `seen` elements so far and checked against `total`; `what`
/// names the element for messages (`""`, `"normal "`, `"texture "`).
fn resolve_index(
    index: i64,
    seen: usize,
    total: usize,
    what: &str,
    defines: &str,
) -> Result<u32, (String, &'static str)> {
    if index == 0 {
        return Err((
            format!("face {what}index 0 is out of range: OBJ indices start at 1"),
            "out of range",
        ));
    }
    // Negative indices count back from the last element defined so far.
    let resolved = if index < 0 {
        seen as i64 + index + 1
    } else {
        index
    };
    if resolved < 1 || resolved as usize > total {
        let defines = match (total, defines) {
            (1, "vertices") => "vertex",
            (1, "normals (`vn`)") => "normal (`vn`)",
            (1, "texture coordinates (`vt`)") => "texture coordinate (`vt`)",
            _ => defines,
        };
        return Err((
            format!("face {what}index {index} is out of range: the file defines {total} {defines}"),
            "out of range",
        ));
    }
    Ok((resolved - 1) as u32)
}

fn parse_chunk(text: &str, ctx: &ChunkContext) -> Result<Parsed, LineError> {
    let error =
        |line: usize, word: Option<usize>, message: String, label: &'static str| LineError {
            line,
            word,
            to_end: false,
            message,
            label,
        };
    let (scale, offset, total) = (ctx.scale, ctx.offset, ctx.total);
    let (read_vn, read_vt) = (ctx.settings.reads_vn(), ctx.settings.reads_vt());
    let mut out = Parsed::default();
    let mut corners: Vec<u32> = Vec::with_capacity(8);
    let mut corner_vn: Vec<u32> = Vec::with_capacity(8);
    let mut corner_vt: Vec<u32> = Vec::with_capacity(8);
    let plain_faces = !read_vn && !read_vt;
    for (i, line) in lines(text).enumerate() {
        // The plain forms first (what the general reading below makes of them, without
        // its comment search and word iterator): `v x y z` of plain decimals whose point is
        // finite, and, when no normals or UVs are read, `f` of in-range 1-based indices.
        match line.as_bytes() {
            [b'v', b' ', rest @ ..] => {
                if let Some(p) = plain_vertex(rest) {
                    let q = p * scale + offset;
                    if q.is_finite() {
                        out.vertices.push(q);
                        continue;
                    }
                }
            }
            [b'f', b' ', rest @ ..] if plain_faces && plain_face(rest, total.v, &mut corners) => {
                for k in 1..corners.len() - 1 {
                    out.faces.push([corners[0], corners[k], corners[k + 1]]);
                }
                continue;
            }
            _ => {}
        }
        let mut words = strip_comment(line).split_ascii_whitespace();
        match words.next() {
            Some("v") => {
                let p = parse_vertex(words)
                    .map_err(|(word, message, label)| error(i, word, message, label))?;
                let q = p * scale + offset;
                if !q.is_finite() {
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
                    let message = format!("{what}: coordinates must be finite numbers");
                    return Err(LineError {
                        to_end: true,
                        ..error(i, Some(1), message, "not finite")
                    });
                }
                out.vertices.push(q);
            }
            Some("vn") if read_vn => {
                let n = obj_attrs::parse_normal(words)
                    .map_err(|(word, message, label)| error(i, word, message, label))?;
                out.normals.push(n);
            }
            Some("vt") if read_vt => {
                let t = obj_attrs::parse_texcoord(words)
                    .map_err(|(word, message, label)| error(i, word, message, label))?;
                out.texcoords.push(t);
            }
            Some("f") => {
                corners.clear();
                corner_vn.clear();
                corner_vt.clear();
                let seen = ctx.first.v + out.vertices.len();
                for (k, w) in words.enumerate() {
                    let word = Some(k + 1);
                    let Some(index) = corner_index(w) else {
                        return Err(error(
                            i,
                            word,
                            format!("face index is not an integer, found `{w}`"),
                            "expected a vertex index",
                        ));
                    };
                    let v = resolve_index(index, seen, total.v, "", "vertices")
                        .map_err(|(m, l)| error(i, word, m, l))?;
                    corners.push(v);
                    if read_vn || read_vt {
                        let (vt, vn) = obj_attrs::corner_parts(w);
                        let part = |p: obj_attrs::CornerPart<'_>,
                                    what: &str,
                                    defines: &str,
                                    seen: usize,
                                    total: usize,
                                    setting: &str,
                                    form: &str|
                         -> Result<u32, LineError> {
                            match p {
                                None => Err(error(
                                    i,
                                    word,
                                    format!(
                                        "face corner `{w}` names no {what}: `{setting}` needs one on every corner ({form})"
                                    ),
                                    "no index here",
                                )),
                                Some(Err(x)) => Err(error(
                                    i,
                                    word,
                                    format!(
                                        "face {what} index is not an integer, found `{x}` in `{w}`"
                                    ),
                                    "expected an index",
                                )),
                                Some(Ok(index)) => {
                                    resolve_index(index, seen, total, &format!("{what} "), defines)
                                        .map_err(|(m, l)| error(i, word, m, l))
                                }
                            }
                        };
                        if read_vt {
                            corner_vt.push(part(
                                vt,
                                "texture",
                                "texture coordinates (`vt`)",
                                ctx.first.vt + out.texcoords.len(),
                                total.vt,
                                "uv: FromFile",
                                "`v/vt` or `v/vt/vn`",
                            )?);
                        }
                        if read_vn {
                            corner_vn.push(part(
                                vn,
                                "normal",
                                "normals (`vn`)",
                                ctx.first.vn + out.normals.len(),
                                total.vn,
                                "normals: FromFile",
                                "`v//vn` or `v/vt/vn`",
                            )?);
                        }
                    }
                }
                if corners.len() < 3 {
                    return Err(error(
                        i,
                        None,
                        format!(
                            "a face needs at least three vertices, found {}",
                            corners.len()
                        ),
                        "expected another vertex index",
                    ));
                }
                // Polygons become fans around their first vertex.
                for k in 1..corners.len() - 1 {
                    out.faces.push([corners[0], corners[k], corners[k + 1]]);
                    if read_vn {
                        out.face_normals
                            .push([corner_vn[0], corner_vn[k], corner_vn[k + 1]]);
                    }
                    if read_vt {
                        out.face_uvs
                            .push([corner_vt[0], corner_vt[k], corner_vt[k + 1]]);
                    }
                }
            }
            _ => {}
        }
    }
    Ok(out)
}

/// The next word of `b` from `*pos` on, split at ASCII whitespace as
/// `split_ascii_whitespace` splits (`None` at the end).
#[inline]
fn next_word<'a>(b: &'a [u8], pos: &mut usize) -> Option<&'a [u8]> {
    let mut i = *pos;
    while i < b.len() && b[i].is_ascii_whitespace() {
        i += 1;
    }
    if i == b.len() {
        *pos = i;
        return None;
    }
    let start = i;
    while i < b.len() && !b[i].is_ascii_whitespace() {
        i += 1;
    }
    *pos = i;
    Some(&b[start..i])
}

/// The words after `v ` when they are exactly three plain decimals (no comment, weight or
/// colour): the point [`parse_vertex`] reads from them. `None` for anything else, which
/// the general reading then reads (or reports).
#[inline]
fn plain_vertex(rest: &[u8]) -> Option<Vec3> {
    let mut pos = 0;
    let mut p = [0f32; 3];
    for slot in &mut p {
        let w = next_word(rest, &mut pos)?;
        if w.contains(&b'#') {
            return None;
        }
        *slot = parse_coordinate(w)?;
    }
    next_word(rest, &mut pos)
        .is_none()
        .then(|| Vec3::from_array(p))
}

/// Fills `corners` with the 0-based vertices of the words after `f ` when they are at
/// least three plain positive indices of at most `total`, the file's vertex count (no
/// comment, `/` or sign), and says whether they were; the general reading takes every
/// other line.
#[inline]
fn plain_face(rest: &[u8], total: usize, corners: &mut Vec<u32>) -> bool {
    corners.clear();
    let mut pos = 0;
    while let Some(w) = next_word(rest, &mut pos) {
        if w.len() > 18 || !w.iter().all(u8::is_ascii_digit) {
            return false;
        }
        let index = w
            .iter()
            .fold(0usize, |m, &c| m * 10 + usize::from(c - b'0'));
        if index == 0 || index > total {
            return false;
        }
        corners.push((index - 1) as u32);
    }
    corners.len() >= 3
}

/// `x y z`, optionally followed by a weight `w` (the point is divided by it) or a colour
/// `r g b` (ignored), as OBJ allows.
fn parse_vertex<'a>(
    mut words: impl Iterator<Item = &'a str>,
) -> Result<Vec3, (Option<usize>, String, &'static str)> {
    let mut p = [0f32; 3];
    for (k, slot) in p.iter_mut().enumerate() {
        let Some(w) = words.next() else {
            return Err((
                None,
                format!("`v` needs three coordinates, found {k}"),
                "expected a coordinate here",
            ));
        };
        *slot = parse_coordinate(w.as_bytes()).ok_or_else(|| {
            (
                Some(k + 1),
                format!("vertex coordinate {} is not a number, found `{w}`", k + 1),
                "expected a number",
            )
        })?;
    }
    let rest: Vec<&str> = words.collect();
    let p = Vec3::from_array(p);
    match rest.as_slice() {
        [] => Ok(p),
        [w] => match w.parse::<f32>() {
            Ok(0.0) => Err((Some(4), "vertex weight w must not be 0".into(), "w = 0")),
            Ok(weight) => Ok(p / weight),
            Err(_) => Err((
                Some(4),
                format!("vertex weight is not a number, found `{w}`"),
                "expected a number",
            )),
        },
        [_, _, _] => Ok(p),
        _ => Err((
            Some(4),
            format!(
                "`v` takes three coordinates (and optionally w or r g b), found {} values",
                3 + rest.len()
            ),
            "unexpected value",
        )),
    }
}

fn located(
    path: &Path,
    line: usize,
    column: usize,
    len: usize,
    line_text: String,
    message: String,
    label: &str,
) -> Diagnostic {
    Diagnostic::about(ErrorKind::Parse, "file", message)
        .with_label(label)
        .in_file(Location {
            file: path.display().to_string(),
            line,
            column,
            len: len.max(1),
            line_text,
        })
}

/// The words of a line with their char columns (1-based).
fn words_with_columns(line: &str) -> Vec<(usize, &str)> {
    let mut out = Vec::new();
    let mut start: Option<(usize, usize)> = None; // (byte, col)
    for (col, (byte, ch)) in (1..).zip(line.char_indices()) {
        if ch.is_ascii_whitespace() {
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

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_str(text: &str, scale: f32, offset: Vec3) -> Result<ObjImport, Diagnostic> {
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

    /// tobj's triangles for `text` (its models concatenated), scaled and offset, with the
    /// corners' normals and texture coordinates when every corner has them.
    fn tobj_read(
        text: &str,
        scale: f32,
        offset: Vec3,
    ) -> (Vec<Triangle>, Vec<[Vec3; 3]>, Vec<[Vec2; 3]>) {
        let options = tobj::LoadOptions {
            triangulate: true,
            single_index: true,
            ignore_points: true,
            ignore_lines: true,
        };
        let (models, _) = tobj::load_obj_buf(&mut std::io::Cursor::new(text), &options, |_| {
            Ok((Vec::new(), Default::default()))
        })
        .expect("tobj reads the generated file");
        let (mut tris, mut normals, mut uvs) = (Vec::new(), Vec::new(), Vec::new());
        for m in &models {
            let (p, n, t) = (&m.mesh.positions, &m.mesh.normals, &m.mesh.texcoords);
            let at = |i: u32| {
                let i = i as usize * 3;
                Vec3::new(p[i], p[i + 1], p[i + 2]) * scale + offset
            };
            for f in m.mesh.indices.chunks_exact(3) {
                let tri = Triangle::new(at(f[0]), at(f[1]), at(f[2]));
                if tri.is_degenerate() {
                    continue;
                }
                tris.push(tri);
                if n.len() == p.len() {
                    normals.push([f[0], f[1], f[2]].map(|i| {
                        let i = i as usize * 3;
                        Vec3::new(n[i], n[i + 1], n[i + 2]).normalize()
                    }));
                }
                if t.len() / 2 == p.len() / 3 {
                    uvs.push([f[0], f[1], f[2]].map(|i| {
                        let i = i as usize * 2;
                        Vec2::new(t[i], t[i + 1])
                    }));
                }
            }
        }
        (tris, normals, uvs)
    }

    fn tobj_triangles(text: &str, scale: f32, offset: Vec3) -> Vec<Triangle> {
        tobj_read(text, scale, offset).0
    }

    #[test]
    fn a_file_read_in_runs_of_lines_on_every_core_reads_as_tobj_reads_it() {
        // Over PARALLEL_BYTES, so it is cut into runs of lines, and relative indices
        // reach back across the cuts.
        let side = 60usize;
        let mut lines = vec!["# a grid".to_owned()];
        for j in 0..side {
            for i in 0..side {
                let z = ((i * 7 + j * 3) % 11) as f32 * 0.1;
                lines.push(format!("v {} {} {z}", i as f32 * 0.5, j as f32 * 0.25));
            }
        }
        let n = (side * side) as i64;
        for j in 0..side - 1 {
            for i in 0..side - 1 {
                let a = (j * side + i + 1) as i64;
                let (b, c) = (a + 1, a + side as i64);
                if (i + j) % 2 == 0 {
                    lines.push(format!("f {a} {b} {} {c}", c + 1));
                } else {
                    lines.push(format!("f {} {} {}", a - n - 1, b - n - 1, c - n - 1));
                }
            }
        }
        let text = lines.join("\n") + "\n";
        assert!(text.len() > PARALLEL_BYTES, "{} bytes", text.len());
        let offset = Vec3::new(1.0, -2.0, 0.5);
        let ours = parse_str(&text, 1.5, offset).unwrap();
        assert_eq!(ours.mesh.triangles, tobj_triangles(&text, 1.5, offset));
        // 1,741 quads of two triangles and 1,740 triangles.
        assert_eq!(ours.mesh.triangles.len(), 2 * 1741 + 1740);
    }

    proptest::proptest! {
        #![proptest_config(crate::rng::proptest_config(300))]

        /// The reader and tobj, the well-kept crate it replaces for speed, read the same
        /// triangles from the same files: vertices with weights, polygons,
        /// relative indices, `v/vt/vn` corners, and the keywords both ignore. Our reader
        /// also reads the file with a `#` comment at the end of some lines (tobj reads it
        /// without them: it refuses them).
        #[test]
        fn reads_what_tobj_reads(
            // (tobj refuses colours on only some vertices, so none are generated here.)
            vertices in proptest::collection::vec((-1e3f32..1e3, -1e3f32..1e3, -1e3f32..1e3, 0u8..3), 3..40),
            faces in proptest::collection::vec((proptest::collection::vec(0usize..1000, 3..7), proptest::bool::ANY, 0u8..3), 1..40),
            junk in proptest::collection::vec(0usize..6, 0..10),
            comments in proptest::collection::vec(proptest::bool::ANY, 0..100),
            scale in -3f32..3.0,
        ) {
            let mut lines = vec!["# generated".to_owned()];
            for (x, y, z, kind) in &vertices {
                lines.push(match kind {
                    0 => format!("v {x} {y} {z}"),
                    1 => format!("v {x:e}   {y}\t{z}"),
                    _ => format!("v {x} {y} {z} 2.0"),
                });
            }
            let n = vertices.len();
            for (corners, relative, style) in &faces {
                let refs: Vec<String> = corners
                    .iter()
                    .map(|&c| {
                        let i = c % n;
                        let index = if *relative { -((n - i) as i64) } else { i as i64 + 1 };
                        match style {
                            0 => format!("{index}"),
                            1 => format!("{index}/1"),
                            _ => format!("{index}//1"),
                        }
                    })
                    .collect();
                lines.push(format!("f {}", refs.join(" ")));
            }
            let keywords = ["vt 0.5 0.5", "vn 0 1 0", "o part", "g group", "s off", "usemtl red"];
            for (k, j) in junk.iter().enumerate() {
                lines.insert(1 + (k * 7) % lines.len(), keywords[*j].to_owned());
            }
            let text = lines.join("\n") + "\n";
            let commented = with_comments(&lines, &comments);
            let offset = Vec3::new(1.0, -2.0, 0.5);
            let expected = tobj_triangles(&text, scale, offset);
            let ours = parse_str(&text, scale, offset).unwrap();
            proptest::prop_assert_eq!(&ours.mesh.triangles, &expected);
            let ours = parse_str(&commented, scale, offset).unwrap();
            proptest::prop_assert_eq!(&ours.mesh.triangles, &expected);
        }

        /// With `normals: FromFile` and `uv: FromFile`, the reader and tobj read the same
        /// corner normals and texture coordinates: `v/vt/vn` corners with absolute and
        /// relative indices, `vt` with one to three numbers, polygons, comments at the end
        /// of lines (for our reader only).
        #[test]
        fn reads_the_normals_and_uvs_tobj_reads(
            vertices in proptest::collection::vec((-1e3f32..1e3, -1e3f32..1e3, -1e3f32..1e3), 3..30),
            normals in proptest::collection::vec((-1f32..1.0, -1f32..1.0, 0.1f32..1.0), 1..20),
            texcoords in proptest::collection::vec((-4f32..4.0, -4f32..4.0, 0u8..3), 1..20),
            faces in proptest::collection::vec((proptest::collection::vec((0usize..1000, 0usize..1000, 0usize..1000), 3..6), proptest::bool::ANY), 1..30),
            comments in proptest::collection::vec(proptest::bool::ANY, 0..100),
        ) {
            let mut lines = vec!["mtllib scene.mtl".to_owned(), "o thing".to_owned()];
            lines.extend(vertices.iter().map(|(x, y, z)| format!("v {x} {y} {z}")));
            lines.extend(normals.iter().map(|(x, y, z)| format!("vn {x} {y} {z}")));
            // tobj reads two numbers of a `vt`: a third (w) is ignored by both, and the
            // second is always given (tobj refuses `vt u`).
            lines.extend(texcoords.iter().map(|(u, v, kind)| match kind {
                0 => format!("vt {u} {v}"),
                _ => format!("vt {u} {v} 0"),
            }));
            lines.push("usemtl stuff".into());
            lines.push("s 1".into());
            let (nv, nn, nt) = (vertices.len(), normals.len(), texcoords.len());
            for (corners, relative) in &faces {
                let refs: Vec<String> = corners
                    .iter()
                    .map(|&(v, t, n)| {
                        let idx = |i: usize, count: usize| {
                            let i = i % count;
                            if *relative { -((count - i) as i64) } else { i as i64 + 1 }
                        };
                        format!("{}/{}/{}", idx(v, nv), idx(t, nt), idx(n, nn))
                    })
                    .collect();
                lines.push(format!("f {}", refs.join(" ")));
            }
            let text = lines.join("\n") + "\n";
            let (tris, tobj_normals, tobj_uvs) = tobj_read(&text, 1.0, Vec3::ZERO);
            let settings = MeshSettings {
                normals: Normals::FromFile,
                uv: obj_attrs::MeshUv::FromFile,
                ..MeshSettings::default()
            };
            for file in [text.clone(), with_comments(&lines, &comments)] {
                let ours = parse_with(Path::new("t.obj"), file.as_bytes(), ShaderId(0), 1.0, Vec3::ZERO, settings).unwrap();
                proptest::prop_assert_eq!(&ours.mesh.triangles, &tris);
                proptest::prop_assert_eq!(ours.mesh.attrs.normals.len(), tobj_normals.len());
                for (a, b) in ours.mesh.attrs.normals.iter().zip(&tobj_normals) {
                    for k in 0..3 {
                        proptest::prop_assert!(a[k].abs_diff_eq(b[k], 1e-6), "{:?} vs {:?}", a, b);
                    }
                }
                proptest::prop_assert_eq!(&ours.mesh.attrs.uvs, &tobj_uvs);
            }
        }
    }

    /// `lines` joined, with a `#` comment after the lines `comments` picks (right after
    /// the last word or after a space, some with a `#` inside).
    fn with_comments(lines: &[String], comments: &[bool]) -> String {
        let mut out = String::new();
        for (k, line) in lines.iter().enumerate() {
            out.push_str(line);
            if comments.get(k).copied().unwrap_or(false) {
                out.push_str(match k % 3 {
                    0 => " # a comment",
                    1 => "# glued # twice",
                    _ => "\t#",
                });
            }
            out.push('\n');
        }
        out
    }

    fn parse_set(text: &str, settings: MeshSettings) -> Result<ObjImport, Diagnostic> {
        parse_with(
            Path::new("test.obj"),
            text.as_bytes(),
            ShaderId(0),
            1.0,
            Vec3::ZERO,
            settings,
        )
    }

    const FROM_FILE: MeshSettings = MeshSettings {
        winding: crate::geom::Winding::Clockwise,
        normals: Normals::FromFile,
        uv: obj_attrs::MeshUv::FromFile,
    };

    #[test]
    fn comments_end_any_line() {
        let text =
            "v 0 0 0 # origin\nv 1 0 0#x\nv 0 1 0\t# y\nf 1 2 3 # c\nf 1 3 2# glued\n# f 1 2 9\n";
        let m = parse_str(text, 1.0, Vec3::ZERO).unwrap();
        assert_eq!((m.vertices, m.mesh.len()), (3, 2));
        // Columns of errors still count the line as written; the end of a line is where
        // its comment starts.
        let e = parse_str("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 # 3\n", 1.0, Vec3::ZERO).unwrap_err();
        assert_eq!(loc(&e), (4, 6));
        let e = parse_str("v 0 0 0 # ok\nv 1 x 0 # bad\n", 1.0, Vec3::ZERO).unwrap_err();
        assert_eq!(loc(&e), (2, 5));
    }

    #[test]
    fn normals_and_uvs_follow_the_corners() {
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 -2\nvn 0 1 -1\nvt 0 0\nvt 1 0\nvt 0 1 0.5\nf 1/1/1 2/2/1 3/3/2\n";
        let m = parse_set(text, FROM_FILE).unwrap();
        let s = std::f32::consts::FRAC_1_SQRT_2;
        assert_eq!(
            m.mesh.attrs.normals,
            vec![[Vec3::NEG_Z, Vec3::NEG_Z, Vec3::new(0.0, s, -s)]]
        );
        assert_eq!(m.mesh.attrs.uvs, vec![[Vec2::ZERO, Vec2::X, Vec2::Y]]);
        // Counter-clockwise: the second and third corners trade places, attributes too.
        let ccw = MeshSettings {
            winding: crate::geom::Winding::CounterClockwise,
            ..FROM_FILE
        };
        let m = parse_set(text, ccw).unwrap();
        assert_eq!(
            m.mesh.triangles[0],
            Triangle::new(Vec3::ZERO, Vec3::Y, Vec3::X)
        );
        assert_eq!(m.mesh.attrs.uvs, vec![[Vec2::ZERO, Vec2::Y, Vec2::X]]);
        // Not asked for: nothing read, bad `vn` lines and indices ignored as before.
        let m = parse_str(
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn x\nf 1//9 2//9 3//9\n",
            1.0,
            Vec3::ZERO,
        )
        .unwrap();
        assert!(m.mesh.attrs.is_empty());
    }

    #[test]
    fn attribute_indices_out_of_range_are_located() {
        let head = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvt 0 0\n";
        let cases = [
            (
                "f 1/1/1 2/1/1 3/1/2\n",
                (6, 15),
                "face normal index 2 is out of range: the file defines 1 normal (`vn`)",
            ),
            (
                "f 1/1/1 2/3/1 3/1/1\n",
                (6, 9),
                "face texture index 3 is out of range: the file defines 1 texture coordinate (`vt`)",
            ),
            (
                "f 1/1/1 2/1/0 3/1/1\n",
                (6, 9),
                "face normal index 0 is out of range: OBJ indices start at 1",
            ),
            (
                "f 1/1/1 2/1/-2 3/1/1\n",
                (6, 9),
                "face normal index -2 is out of range",
            ),
            (
                "f 1/1/1 2//1 3/1/1\n",
                (6, 9),
                "face corner `2//1` names no texture: `uv: FromFile` needs one",
            ),
            (
                "f 1/1 2/1 3/1\n",
                (6, 3),
                "face corner `1/1` names no normal: `normals: FromFile` needs one",
            ),
            (
                "f 1/a/1 2/1/1 3/1/1\n",
                (6, 3),
                "face texture index is not an integer, found `a` in `1/a/1`",
            ),
        ];
        for (face, at, message) in cases {
            let e = parse_set(&format!("{head}{face}"), FROM_FILE).unwrap_err();
            assert_eq!(e.kind(), Some(ErrorKind::Parse));
            assert_eq!(loc(&e), at, "{face}");
            assert!(e.message.starts_with(message), "{face}: {}", e.message);
        }
        let e = parse_set("vn 0 0\n", FROM_FILE).unwrap_err();
        assert_eq!(loc(&e), (1, 7));
        let e = parse_set("vt 0 nan\n", FROM_FILE).unwrap_err();
        assert_eq!(loc(&e), (1, 6));
    }

    #[test]
    fn computed_normals_are_shared_by_vertex_index() {
        // Two triangles folded along the edge 2-3: the shared corners get the weighted mean
        // normal. At vertex 2 the first has an angle of 45 degrees and area 1/2, the
        // second 60 degrees and area sqrt(3)/2.
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 1\nf 1 3 2\nf 2 3 4\n";
        for (normals, w0, w1) in [
            (Normals::AngleWeighted, 45.0, 60.0),
            (Normals::AreaWeighted, 0.5, 0.75f32.sqrt()),
        ] {
            let settings = MeshSettings {
                normals,
                ..MeshSettings::default()
            };
            let m = parse_set(text, settings).unwrap();
            let [t0, t1] = [m.mesh.triangles[0], m.mesh.triangles[1]];
            let [n0, n1] = [&m.mesh.attrs.normals[0], &m.mesh.attrs.normals[1]];
            assert!(n0[0].abs_diff_eq(t0.normal(), 1e-6));
            assert!(n1[2].abs_diff_eq(t1.normal(), 1e-6));
            let mean = (t0.normal() * w0 + t1.normal() * w1).normalize();
            // Corner 2 of the file (index 1) is the third of t0 and the first of t1.
            assert!(n0[2].abs_diff_eq(mean, 1e-6), "{normals:?}: {}", n0[2]);
            assert_eq!(n0[2], n1[0]);
            assert!(m.mesh.attrs.uvs.is_empty());
        }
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
    fn numbers_read_as_the_standard_parsers_read_them() {
        let mut rng = crate::rng::Rng::seeded(17);
        let mut words: Vec<String> = [
            "0",
            "-0",
            "+0",
            "-0.000000",
            "1.",
            ".5",
            "-.5",
            "+.25",
            "16777216",
            "16777217",
            "0.16777217",
            "-16777216.0",
            "0.0000000001",
            "0.00000000001",
            "1e3",
            "-2.5E-3",
            "inf",
            "-inf",
            "NaN",
            "nan",
            ".",
            "-",
            "+",
            "",
            "1.2.3",
            "1-2",
            "0x10",
            "--1",
            "00000000000000000000000001",
            "12345678901234567890",
            "3.4028235e38",
            "1,5",
        ]
        .iter()
        .map(|w| (*w).to_owned())
        .collect();
        for _ in 0..20_000 {
            let x = (rng.f64() - 0.5) * 10f64.powi((rng.u64() % 12) as i32 - 4);
            let digits = (rng.u64() % 12) as usize;
            words.push(format!("{x:.digits$}"));
            words.push(format!("{}", x as f32));
        }
        for w in &words {
            let ours = parse_coordinate(w.as_bytes()).map(f32::to_bits);
            let std = w.parse::<f32>().ok().map(f32::to_bits);
            assert_eq!(ours, std, "`{w}`");
        }
        let mut ints: Vec<String> = ["0", "-0", "+7", "-12", "", "-", "+", "1/2", "1.0", "x"]
            .iter()
            .map(|w| (*w).to_owned())
            .collect();
        ints.extend(
            [
                "999999999999999999",
                "9999999999999999999",
                "-9223372036854775808",
            ]
            .map(String::from),
        );
        for _ in 0..2_000 {
            ints.push(format!("{}", rng.u64() as i64 >> (rng.u64() % 64)));
        }
        for w in &ints {
            assert_eq!(parse_integer(w), w.parse::<i64>().ok(), "`{w}`");
        }
    }

    #[test]
    fn leading_whitespace_is_trimmed_as_str_trims_it() {
        for line in [
            "",
            " ",
            "v 1",
            "  \tv",
            "\x0b\x0cvn",
            "\r\nvt",
            "\u{a0}v",
            " \u{2003}v 1",
            "\u{85}x",
            "é",
            " é",
            "\x1fv",
        ] {
            assert_eq!(trim_start(line), line.trim_start(), "{line:?}");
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

    #[test]
    fn the_first_degenerate_triangle_is_found_at_its_line() {
        // A quad (two triangles), a comment, an indented degenerate fan inside a pentagon:
        // triangle 3 of the file is (1, 3, 4), the second of the pentagon's fan.
        let text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 2 2 0\nv 0 1 0\n\
                    f 1 2 3 5\n# a comment\n  f 1 2 3 4 5 # pentagon\nf 1 1 2\n";
        let m = parse_str(text, 1.0, Vec3::ZERO).unwrap();
        assert_eq!(m.skipped_degenerate, 2);
        let l = m.first_degenerate.expect("a place");
        assert_eq!((l.line, l.column, l.len), (8, 3, 11));
        assert_eq!(l.line_text, "  f 1 2 3 4 5 # pentagon");
        let m = parse_str(SQUARE, 1.0, Vec3::ZERO).unwrap();
        assert!(m.first_degenerate.is_none());
    }

    fn loc(e: &Diagnostic) -> (usize, usize) {
        let l = e.location.as_ref().expect("a location");
        (l.line, l.column)
    }

    #[test]
    fn broken_vertex_line_is_located() {
        let e = parse_str("v 0 0 0\nv 1 abc 0\n", 1.0, Vec3::ZERO).unwrap_err();
        assert_eq!(e.kind(), Some(ErrorKind::Parse));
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
            settings: MeshSettings::default(),
        };
        assert_eq!(import(&args).unwrap_err().arg(), Some("file"));
        let args = ObjArgs {
            file: Some("nope.obj".into()),
            ..args
        };
        assert_eq!(import(&args).unwrap_err().arg(), Some("shader"));
        let args = ObjArgs {
            shader: Some(ShaderId(0)),
            ..args
        };
        assert_eq!(import(&args).unwrap_err().arg(), Some("offset"));
        let args = ObjArgs {
            offset: Some(Vec3::new(0.0, f32::INFINITY, 0.0)),
            ..args
        };
        assert_eq!(import(&args).unwrap_err().arg(), Some("offset"));
        let args = ObjArgs {
            offset: Some(Vec3::ZERO),
            ..args
        };
        assert_eq!(import(&args).unwrap_err().arg(), Some("scale"));
        let args = ObjArgs { scale: 1.0, ..args };
        let e = import(&args).unwrap_err();
        assert_eq!(e.kind(), Some(ErrorKind::NotFound));
        assert!(e.message.contains("nope.obj"));
    }
}

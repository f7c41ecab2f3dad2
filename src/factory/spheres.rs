//! Importing many spheres from a text file: one sphere per line, `x y z radius index`,
//! where `index` (0-based) picks one of the shaders the scene lists. Blank lines and lines
//! starting with `#` are skipped. The format is the peer benchmark's
//! (`spheres_100k.txt`), and a RON list of 100,000 `Sphere(...)` objects takes ten times
//! longer to read.

use super::decimal::{PlainDecimal, plain_decimal};
use super::{Diagnostic, Location};
use crate::error::ErrorKind;
use crate::geom::Sphere;
use crate::shade::ShaderId;
use glam::DVec3;
use std::path::{Path, PathBuf};

/// What the scene gives a sphere-list import.
#[derive(Debug, Clone)]
pub struct SpheresArgs {
    /// The file, resolved against the scene file's folder.
    pub file: Option<PathBuf>,
    /// How the file was written in the scene, for messages.
    pub file_as_written: Option<String>,
    /// The shaders a line's index picks from (at least one).
    pub shaders: Vec<ShaderId>,
    /// The origin of the rendering space, in scene coordinates: every centre is moved by
    /// `-origin` in f64, as it is read, before it becomes f32 (as every other position of
    /// the scene is), so that a list far from the origin keeps its precision.
    pub origin: DVec3,
}

/// Reads a sphere list.
///
/// # Errors
/// Invalid argument if the file is missing or no shader is given; not found if the file
/// does not exist; parse errors with the line and column: a line that is not five numbers,
/// a non-finite coordinate, an index with no shader; and at the same place a radius that
/// [`Sphere::try_new`] refuses (the rule of `Sphere` objects).
pub fn import(args: &SpheresArgs) -> Result<Vec<(Sphere, ShaderId)>, Diagnostic> {
    let path = super::file_given(
        args.file.as_deref(),
        args.file_as_written.as_deref(),
        "sphere list needs a file",
        "a sphere file",
    )?;
    if args.shaders.is_empty() {
        return Err(Diagnostic::invalid(
            "shaders",
            "sphere list needs at least one shader, but `shaders` is empty",
        )
        .with_label("expected a list of shader names"));
    }
    let bytes = std::fs::read(path).map_err(|e| {
        let (kind, message) = match e.kind() {
            std::io::ErrorKind::NotFound => (
                ErrorKind::NotFound,
                format!("sphere file not found: {}", path.display()),
            ),
            _ => (
                ErrorKind::Io,
                format!("cannot read sphere file {}: {e}", path.display()),
            ),
        };
        let mut err = Diagnostic::about(kind, "file", message).with_label("this file");
        if let Some(w) = args.file_as_written.as_deref()
            && Path::new(w).is_relative()
        {
            err = err.with_help(format!(
                "`{w}` is resolved relative to the scene file's folder"
            ));
        }
        err
    })?;
    // `from_utf8` first: its check is several times faster than the lossy one's, which
    // only a file with invalid bytes needs.
    let text = match std::str::from_utf8(&bytes) {
        Ok(t) => std::borrow::Cow::Borrowed(t),
        Err(_) => String::from_utf8_lossy(&bytes),
    };
    parse(path, &text, &args.shaders, args.origin)
}

/// Parses the text of a sphere list.
///
/// # Errors
/// As [`import`], for the contents; centres are moved by `-origin` (see
/// [`SpheresArgs::origin`]).
pub fn parse(
    path: &Path,
    text: &str,
    shaders: &[ShaderId],
    origin: DVec3,
) -> Result<Vec<(Sphere, ShaderId)>, Diagnostic> {
    use rayon::prelude::*;
    // Runs of whole lines parsed on every core; the runs keep the file's order, so the
    // spheres come out in it and the first bad line of the file is the one reported.
    // Each run is read as if it began the file; a run's error is then moved down by the
    // lines of the runs before it, which all were read whole.
    let chunks = line_runs(text);
    if chunks.len() == 1 {
        return parse_lines(path, text, 0, shaders, origin).map(|(spheres, _)| spheres);
    }
    let parts: Vec<_> = chunks
        .par_iter()
        .map(|&run| parse_lines(path, run, 0, shaders, origin))
        .collect();
    let mut out = Vec::with_capacity(text.len() / 40);
    let mut lines_before = 0;
    for part in parts {
        match part {
            Ok((spheres, lines)) => {
                out.extend(spheres);
                lines_before += lines;
            }
            Err(mut e) => {
                if let Some(at) = e.location.as_mut() {
                    at.line += lines_before;
                }
                return Err(e);
            }
        }
    }
    Ok(out)
}

/// Below this size a sphere list is parsed on one thread.
const PARALLEL_BYTES: usize = 1 << 18;

/// `text` cut into runs of whole lines, a few per thread (every run but the last ends
/// with a line break).
fn line_runs(text: &str) -> Vec<&str> {
    if text.len() < PARALLEL_BYTES {
        return vec![text];
    }
    let target = text.len() / (4 * rayon::current_num_threads()) + 1;
    let bytes = text.as_bytes();
    let (mut runs, mut start) = (Vec::new(), 0);
    while start < text.len() {
        let mut end = (start + target).min(text.len());
        while end < text.len() && bytes[end - 1] != b'\n' {
            end += 1;
        }
        runs.push(&text[start..end]);
        start = end;
    }
    runs
}

/// Parses the lines of `text`, the first of which is line `lines_before + 1` of the file;
/// returns the spheres and the number of lines.
fn parse_lines(
    path: &Path,
    text: &str,
    lines_before: usize,
    shaders: &[ShaderId],
    origin: DVec3,
) -> Result<(Vec<(Sphere, ShaderId)>, usize), Diagnostic> {
    let mut out = Vec::with_capacity(text.len() / 40);
    let mut lines = 0;
    for (i, line) in (lines_before..).zip(text.lines()) {
        lines += 1;
        let trimmed = line.trim_start();
        if trimmed.is_empty() || trimmed.starts_with('#') {
            continue;
        }
        let place = |col: usize, len: usize| Location {
            file: path.display().to_string(),
            line: i + 1,
            column: col,
            len: len.max(1),
            line_text: line.to_owned(),
        };
        let fail = |col: usize, len: usize, message: String, label: &str| {
            Diagnostic::about(ErrorKind::Parse, "file", message)
                .with_label(label)
                .in_file(place(col, len))
        };
        let mut values = [0f64; 4];
        let mut words = line.split_ascii_whitespace();
        let col_of = |w: &str| {
            line[..(w.as_ptr() as usize - line.as_ptr() as usize)]
                .chars()
                .count()
                + 1
        };
        for (k, v) in values.iter_mut().enumerate() {
            let Some(w) = words.next() else {
                return Err(fail(
                    line.chars().count() + 1,
                    1,
                    format!("expected 5 values (x y z radius shader), found {k}"),
                    "line ends here",
                ));
            };
            *v = parse_number(w).ok_or_else(|| {
                fail(
                    col_of(w),
                    w.chars().count(),
                    format!("expected a number, found `{w}`"),
                    "not a number",
                )
            })?;
            if !v.is_finite() || !(*v as f32).is_finite() {
                return Err(fail(
                    col_of(w),
                    w.chars().count(),
                    format!("sphere values must be finite numbers within f32's range, found `{w}`"),
                    "not finite",
                ));
            }
        }
        let Some(w) = words.next() else {
            return Err(fail(
                line.chars().count() + 1,
                1,
                "expected 5 values (x y z radius shader), found 4".into(),
                "line ends here",
            ));
        };
        let index = parse_index(w).ok_or_else(|| {
            fail(
                col_of(w),
                w.chars().count(),
                format!("expected a shader index, found `{w}`"),
                "not an index",
            )
        })?;
        let Some(&shader) = shaders.get(index) else {
            return Err(fail(
                col_of(w),
                w.chars().count(),
                format!(
                    "shader index {index} is out of range: the scene lists {} shaders",
                    shaders.len()
                ),
                "no such shader",
            ));
        };
        if let Some(extra) = words.next() {
            return Err(fail(
                col_of(extra),
                extra.chars().count(),
                format!("unexpected `{extra}` after the shader index"),
                "extra value",
            ));
        }
        let center = (DVec3::new(values[0], values[1], values[2]) - origin).as_vec3();
        let sphere = Sphere::try_new(center, values[3] as f32).map_err(|e| {
            let w = line.split_ascii_whitespace().nth(3).unwrap_or("");
            e.at_path(&crate::diagnostic::ScenePath::root().field("file"))
                .in_file(place(col_of(w), w.chars().count()))
        })?;
        out.push((sphere, shader));
    }
    Ok((out, lines))
}

/// `w` as Rust's `f64` parser reads it (the nearest `f64`, ties to even).
///
/// The common form, an optional sign and at most 19 digits with an optional point among
/// them, is read directly: the digits as an integer `m` below 2^53 and `k` digits after
/// the point (k <= 22) make `m` and `10^k` exact `f64`s, so the one rounding of `m / 10^k`
/// is the nearest `f64` to the decimal (Clinger's fast path, which the standard parser
/// takes too). Everything else (exponents, `inf`, long mantissas) goes to the standard
/// parser.
#[inline]
fn parse_number(w: &str) -> Option<f64> {
    const POW10: [f64; 23] = [
        1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
        1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
    ];
    let Some(PlainDecimal {
        negative,
        mantissa: m,
        after,
    }) = plain_decimal(w.as_bytes())
    else {
        return w.parse().ok();
    };
    if m > 1 << 53 {
        return w.parse().ok();
    }
    let v = if after == 0 {
        m as f64
    } else {
        m as f64 / POW10[after]
    };
    Some(if negative { -v } else { v })
}

/// `w` as a shader index (what `usize`'s parser accepts).
#[inline]
fn parse_index(w: &str) -> Option<usize> {
    match w.as_bytes() {
        [c @ b'0'..=b'9'] => Some(usize::from(c - b'0')),
        _ => w.parse().ok(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ids() -> Vec<ShaderId> {
        vec![ShaderId(0), ShaderId(1)]
    }

    #[test]
    fn reads_lines_and_picks_shaders() {
        let s = parse(
            Path::new("s.txt"),
            "# x y z r k\n0 1 2 0.5 1\n\n-1 -2 -3 1e-1 0\n",
            &ids(),
            DVec3::ZERO,
        )
        .unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].0, Sphere::new(glam::Vec3::new(0.0, 1.0, 2.0), 0.5));
        assert_eq!(s[0].1, ShaderId(1));
        assert_eq!(s[1].1, ShaderId(0));
    }

    #[test]
    fn broken_lines_are_located() {
        let loc = |t: &str| {
            let e = parse(Path::new("s.txt"), t, &ids(), DVec3::ZERO).unwrap_err();
            let l = e.location.unwrap();
            (l.line, l.column)
        };
        assert_eq!(loc("0 0 0 1 0\n0 x 0 1 0\n"), (2, 3));
        assert_eq!(loc("0 0 0 1 7\n"), (1, 9));
        assert_eq!(loc("0 0 0 0 0\n"), (1, 7));
        assert_eq!(loc("0 0 0\n"), (1, 6));
        assert_eq!(loc("0 0 inf 1 0\n"), (1, 5));
        assert_eq!(loc("0 0 0 1 0 9\n"), (1, 11));
        assert_eq!(loc("0 0 0 1e39 0\n"), (1, 7));
    }

    /// A list large enough to be parsed in runs on several threads: the same spheres, in
    /// the same order, as one pass over its lines; and the first bad line of the file (not
    /// of whichever run finishes first) is the one reported, at its own line number.
    #[test]
    fn large_lists_parse_in_runs_as_in_one_pass() {
        let mut text = String::from("# header\r\n");
        let mut k = 0u32;
        while text.len() < 3 * PARALLEL_BYTES {
            k += 1;
            let blank = if k.is_multiple_of(97) {
                "\n   \n# note\n"
            } else {
                ""
            };
            text.push_str(&format!(
                "{}.25 -{} {}e-2 0.{} {}{}\r\n",
                k % 1000,
                k % 77,
                k,
                1 + k % 9,
                k % 2,
                blank
            ));
        }
        let runs = line_runs(&text);
        assert!(runs.len() > 1, "the test must cover several runs");
        let joined: String = runs.concat();
        assert_eq!(joined, text, "runs cover the text exactly once, in order");
        let (one_pass, lines) =
            parse_lines(Path::new("s.txt"), &text, 0, &ids(), DVec3::ZERO).unwrap();
        assert_eq!(lines, text.lines().count());
        let in_runs = parse(Path::new("s.txt"), &text, &ids(), DVec3::ZERO).unwrap();
        assert_eq!(in_runs, one_pass);
        assert!(in_runs.len() > 10_000);
        // Break a line in the middle of the second run and one near the end: the earlier
        // is reported, with its line number in the whole file.
        let lines: Vec<&str> = text.lines().collect();
        let early = runs[0].lines().count() + runs[1].lines().count() / 2;
        let late = lines.len() - 3;
        let broken = |bad: &[usize]| -> String {
            lines
                .iter()
                .enumerate()
                .map(|(i, l)| {
                    if bad.contains(&(i + 1)) {
                        "1 2 x 4 0\n".to_owned()
                    } else {
                        format!("{l}\n")
                    }
                })
                .collect()
        };
        let located = |bad: &[usize]| {
            let e = parse(Path::new("s.txt"), &broken(bad), &ids(), DVec3::ZERO).unwrap_err();
            let loc = e.location.unwrap();
            (loc.line, loc.column, loc.line_text)
        };
        assert_eq!(located(&[early, late]), (early, 5, "1 2 x 4 0".into()));
        // The last run's line, counted through every run before it; and the first line
        // of a run.
        assert_eq!(located(&[late]), (late, 5, "1 2 x 4 0".into()));
        let second_start = runs[0].lines().count() + 1;
        assert_eq!(
            located(&[second_start]),
            (second_start, 5, "1 2 x 4 0".into())
        );
    }

    /// The direct reading of plain decimals is the standard parser's, bit for bit, at
    /// every length, sign and point position, and at the edges of its fast path (19
    /// digits, 2^53, 22 digits after the point); anything else is the standard parser's
    /// answer, errors included.
    #[test]
    fn numbers_read_as_the_standard_parser_reads_them() {
        let check = |w: &str| {
            let std = w.parse::<f64>().ok();
            assert_eq!(
                parse_number(w).map(f64::to_bits),
                std.map(f64::to_bits),
                "`{w}`"
            );
        };
        let mut rng = crate::rng::Rng::seeded(0x0dec_14a1);
        for _ in 0..200_000 {
            let len = 1 + (rng.f32() * 20.0) as usize;
            let mut w: String = (0..len)
                .map(|_| char::from(b'0' + (rng.f32() * 10.0) as u8 % 10))
                .collect();
            let point = (rng.f32() * (len + 2) as f32) as usize;
            if point <= len {
                w.insert(point, '.');
            }
            match (rng.f32() * 3.0) as u32 {
                0 => w.insert(0, '-'),
                1 => w.insert(0, '+'),
                _ => {}
            }
            check(&w);
        }
        for w in [
            "0",
            "-0",
            "+0",
            "-0.000000",
            "0.",
            ".0",
            ".",
            "-",
            "+",
            "",
            "1.5",
            "-2.666117",
            "9007199254740992",
            "9007199254740993",
            "9007199254740993.0",
            "900719925474099.3",
            "9999999999999999999",
            "99999999999999999999",
            "1234567890123456789.",
            "0.0000000000000000000001",
            "0.00000000000000000000001",
            "1e5",
            "1E-3",
            "inf",
            "-inf",
            "NaN",
            "nan",
            "1..2",
            "1.2.3",
            "--1",
            "+-1",
            "1-",
            "0x10",
            "1_0",
            " 1",
            "1 ",
            "١",
            "3.4028236e38",
            "1.7976931348623157e308",
            "0.1",
            "0.2",
            "0.3",
            "123456.789012",
            "-9.999999",
            "5.000000",
        ] {
            check(w);
        }
        for w in [
            "0",
            "3",
            "9",
            "10",
            "007",
            "+1",
            "-1",
            "",
            "x",
            "1.0",
            "99999999999999999999999",
        ] {
            assert_eq!(parse_index(w), w.parse().ok(), "`{w}`");
        }
    }

    #[test]
    fn radii_follow_the_rule_of_sphere_objects() {
        let one = |t: &str| parse(Path::new("s.txt"), t, &ids(), DVec3::ZERO);
        assert!(one("0 0 0 1e-6 0\n").is_ok());
        let e = one("0 0 0 -1 0\n").unwrap_err();
        assert_eq!(e.kind(), Some(ErrorKind::InvalidArgument));
        assert_eq!(
            e.message,
            Sphere::try_new(glam::Vec3::ZERO, -1.0).unwrap_err().message
        );
        assert_eq!(e.location.unwrap().column, 7);
        assert!(one("0 0 0 1e25 0\n").is_err());
    }

    #[test]
    fn centres_move_to_the_rendering_space_in_f64() {
        // 1e7 + 0.5 is not an f32; moved in f64 first, the offset from the camera is exact.
        let s = parse(
            Path::new("s.txt"),
            "10000002 10000000.5 10000000 0.5 0\n",
            &ids(),
            DVec3::splat(1e7),
        )
        .unwrap();
        assert_eq!(s[0].0.center(), glam::Vec3::new(2.0, 0.5, 0.0));
    }
}

//! Parts of an image rendered apart and put together: the sidecar a part is written with,
//! and `assemble`, which checks that parts belong together and cover the image exactly
//! once before it writes the whole.
//!
//! A part `tile.png` comes with `tile.png.json`, its [`Sidecar`]: the scene's content hash
//! (the scene file and every file it imports), the settings that change pixels, the
//! region, and the SHA-256 of the PNG it describes. The PNG is written first and the
//! sidecar second, each atomically, so a task that is killed and run again leaves either
//! its old pair, its new pair, or a new image with an old sidecar, which `assemble`
//! detects by the hash and refuses.

use super::camera::RenderingSpace;
use super::error::RenderError;
use super::image::{RgbImage, check_png_path, write_atomically};
use super::output::Picture;
use super::{ImageSettings, Region, SamplePattern, TileSpec, Transfer};
use crate::accel::SplitMethod;
use crate::error::ErrorKind;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The `format` of every sidecar this version writes and reads.
pub const FORMAT: &str = "ronray-part/1";

/// What a part of an image was rendered from, and where it goes.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sidecar {
    /// [`FORMAT`].
    pub format: String,
    /// The ronray version that rendered it (pixels may change between versions).
    pub ronray: String,
    /// The scene.
    pub scene: SceneId,
    /// The settings that change pixels.
    pub settings: PixelSettings,
    /// The pixels of the full image this part holds.
    pub region: Region,
    /// The tile, when the part was rendered with `--tile K/N`.
    pub tile: Option<TileSpec>,
    /// SHA-256 (hex) of the PNG file this sidecar describes.
    pub png_sha256: String,
}

impl Sidecar {
    /// The sidecar of a part rendered from `scene_file` (which imported `imports`) with
    /// `settings`; the PNG's hash is filled in by [`write_part`].
    ///
    /// # Errors
    /// If a file of the scene cannot be read (for its hash).
    pub fn new(
        scene_file: &Path,
        imports: &[PathBuf],
        settings: PixelSettings,
        region: Region,
        tile: Option<TileSpec>,
    ) -> Result<Self, RenderError> {
        Ok(Self {
            format: FORMAT.into(),
            ronray: env!("CARGO_PKG_VERSION").into(),
            scene: scene_id(scene_file, imports)?,
            settings,
            region,
            tile,
            png_sha256: String::new(),
        })
    }
}

/// A scene, by content.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneId {
    /// The scene file as named on the command line (informative only: parts rendered from
    /// copies of the scene at other paths belong together).
    pub file: String,
    /// SHA-256 (hex) of the scene file and every file it imports, in order.
    pub sha256: String,
    /// How many files the hash covers (the scene file and its imports).
    pub files: usize,
}

/// The settings that decide a pixel's value, beyond the scene's content.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PixelSettings {
    /// Width of the full image.
    pub width: u32,
    /// Height of the full image.
    pub height: u32,
    /// Samples per axis.
    pub samples: u32,
    /// The sample pattern.
    pub pattern: String,
    /// The transfer function.
    pub transfer: String,
    /// The numerical methods (`render --numerics`).
    pub numerics: String,
    /// The rendering space (`render --space`): `camera` or `world`.
    pub space: String,
    /// The BVH builder (`render --bvh`): `sah` or `spec`. Only surfaces hit at exactly the
    /// same distance can differ between the two, but parts must not mix them.
    pub bvh: String,
}

impl PixelSettings {
    /// The settings of a scene's image rendered with `numerics` in `space`, through BVHs
    /// built by `bvh`.
    #[must_use]
    pub fn new(
        image: &ImageSettings,
        numerics: &str,
        space: RenderingSpace,
        bvh: SplitMethod,
    ) -> Self {
        Self {
            width: image.width,
            height: image.height,
            samples: image.samples,
            pattern: match image.pattern {
                SamplePattern::Spec => "spec",
                SamplePattern::Centered => "centered",
                SamplePattern::Jittered => "jittered",
                SamplePattern::JitteredCorner => "jittered-corner",
            }
            .into(),
            transfer: match image.transfer {
                Transfer::Linear => "linear",
                Transfer::Srgb => "srgb",
            }
            .into(),
            numerics: numerics.into(),
            space: match space {
                RenderingSpace::Camera => "camera",
                RenderingSpace::World => "world",
            }
            .into(),
            bvh: match bvh {
                SplitMethod::Sah => "sah",
                SplitMethod::Spec => "spec",
            }
            .into(),
        }
    }
}

/// Lower-case hex of a digest.
fn hex(bytes: &[u8]) -> String {
    use std::fmt::Write;
    bytes.iter().fold(String::with_capacity(64), |mut s, b| {
        let _ = write!(s, "{b:02x}");
        s
    })
}

/// The scene's identity: SHA-256 over the scene file and each imported file, each as its
/// length (8 bytes, little-endian) then its bytes.
///
/// # Errors
/// If a file cannot be read.
pub fn scene_id(scene_file: &Path, imports: &[PathBuf]) -> Result<SceneId, RenderError> {
    let mut h = Sha256::new();
    h.update(FORMAT.as_bytes());
    for path in std::iter::once(scene_file).chain(imports.iter().map(PathBuf::as_path)) {
        let bytes = std::fs::read(path).map_err(|e| RenderError::Read {
            path: path.to_path_buf(),
            message: e.to_string(),
            kind: ErrorKind::Io,
        })?;
        h.update((bytes.len() as u64).to_le_bytes());
        h.update(&bytes);
    }
    Ok(SceneId {
        file: scene_file.display().to_string(),
        sha256: hex(&h.finalize()),
        files: 1 + imports.len(),
    })
}

/// Where the sidecar of the part image `png` is: `png` with `.json` appended.
#[must_use]
pub fn sidecar_path(png: &Path) -> PathBuf {
    let mut s = png.as_os_str().to_owned();
    s.push(".json");
    PathBuf::from(s)
}

/// Writes a part image (its PNG, as encoded while rendering if it was) and then its
/// sidecar, each atomically. `sidecar.png_sha256` is filled in here.
///
/// # Errors
/// If the path is not a `.png`, or a file cannot be written.
pub fn write_part(picture: Picture, path: &Path, mut sidecar: Sidecar) -> Result<(), RenderError> {
    let encoded;
    let png = match picture.png {
        Some(png) => {
            check_png_path(path)?;
            png
        }
        None => {
            encoded = picture.image.png_bytes_for(path)?;
            &encoded
        }
    };
    sidecar.png_sha256 = hex(&Sha256::digest(png));
    write_atomically(path, png)?;
    let mut json = serde_json::to_string_pretty(&sidecar).expect("sidecars serialise");
    json.push('\n');
    write_atomically(&sidecar_path(path), json.as_bytes()).inspect_err(|_| {
        // A part without its sidecar cannot be assembled and would only puzzle: the
        // image goes too, so a failed task leaves nothing behind.
        let _ = std::fs::remove_file(path);
    })
}

/// Removes the sidecar next to `png` if there is one that this ronray wrote: after a
/// whole image is written at `png`, an old part's sidecar there would describe a picture
/// that is gone. A `.json` file that is not a ronray sidecar is left alone.
pub fn remove_stale_sidecar(png: &Path) {
    let side = sidecar_path(png);
    let ours = std::fs::read_to_string(&side)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .is_some_and(|v| v["format"] == FORMAT);
    if ours {
        let _ = std::fs::remove_file(side);
    }
}

/// Why parts could not be put together.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum AssembleError {
    /// A part or its sidecar could not be read (each message names the file).
    Unreadable(Vec<String>),
    /// The parts do not make one image: a part is foreign, missing, duplicated, overlaps
    /// another or does not match its sidecar (each message names the part).
    Mismatch(Vec<String>),
}

impl AssembleError {
    /// The messages.
    #[must_use]
    pub fn messages(&self) -> &[String] {
        match self {
            AssembleError::Unreadable(m) | AssembleError::Mismatch(m) => m,
        }
    }
}

/// A part read back.
#[derive(Debug)]
struct Part {
    path: PathBuf,
    sidecar: Sidecar,
    image: RgbImage,
}

/// The part image a command-line argument names: `x.png` itself, or `x.png` for its
/// sidecar `x.png.json`.
fn image_path(arg: &Path) -> PathBuf {
    match arg.to_str().and_then(|s| s.strip_suffix(".json")) {
        Some(png) if png.to_ascii_lowercase().ends_with(".png") => PathBuf::from(png),
        _ => arg.to_path_buf(),
    }
}

fn read_part(arg: &Path) -> Result<Result<Part, String>, String> {
    let path = image_path(arg);
    let side = sidecar_path(&path);
    let shown = path.display();
    if !path.exists() && !side.exists() {
        return Err(format!("part {shown} does not exist"));
    }
    let json = std::fs::read_to_string(&side).map_err(|e| {
        format!(
            "cannot read the sidecar of part {shown}: {}: {e}",
            side.display()
        )
    })?;
    let png = std::fs::read(&path).map_err(|e| format!("cannot read part {shown}: {e}"))?;
    let sidecar: Sidecar = match serde_json::from_str(&json) {
        Ok(s) => s,
        Err(e) => {
            return Ok(Err(format!(
                "{} is not a ronray part sidecar ({e}); expected the `.json` that \
                 `ronray render --tile/--region` writes beside each part",
                side.display()
            )));
        }
    };
    if sidecar.format != FORMAT {
        return Ok(Err(format!(
            "part {shown} has sidecar format `{}`; this ronray reads `{FORMAT}`",
            sidecar.format
        )));
    }
    if hex(&Sha256::digest(&png)) != sidecar.png_sha256 {
        return Ok(Err(format!(
            "part {shown} does not match its sidecar {} (the image changed after the \
             sidecar was written, e.g. by an interrupted rerun); render this part again",
            side.display()
        )));
    }
    let decoded = match image::load_from_memory_with_format(&png, image::ImageFormat::Png) {
        Ok(i) => i.to_rgb8(),
        Err(e) => return Ok(Err(format!("part {shown} is not a PNG image: {e}"))),
    };
    let r = sidecar.region;
    if (decoded.width(), decoded.height()) != (r.width(), r.height()) {
        return Ok(Err(format!(
            "part {shown} is {} x {} pixels, but its region {r} is {} x {}",
            decoded.width(),
            decoded.height(),
            r.width(),
            r.height()
        )));
    }
    Ok(Ok(Part {
        path,
        sidecar,
        image: RgbImage {
            width: decoded.width(),
            height: decoded.height(),
            pixels: decoded.into_raw(),
        },
    }))
}

/// How part `b` differs from part `a` in what it was rendered from, if it does.
fn foreign(a: &Sidecar, b: &Sidecar) -> Option<String> {
    if a.scene.sha256 != b.scene.sha256 {
        return Some(format!(
            "another scene (content hash {} of {}, not {} of {})",
            short(&b.scene.sha256),
            b.scene.file,
            short(&a.scene.sha256),
            a.scene.file
        ));
    }
    if a.ronray != b.ronray {
        return Some(format!("ronray {}, not {}", b.ronray, a.ronray));
    }
    let (x, y) = (&a.settings, &b.settings);
    let mut d = Vec::new();
    if (x.width, x.height) != (y.width, y.height) {
        d.push(format!(
            "image size {} x {} (not {} x {})",
            y.width, y.height, x.width, x.height
        ));
    }
    let mut field = |name: &str, p: &dyn std::fmt::Display, q: &dyn std::fmt::Display| {
        let (p, q) = (p.to_string(), q.to_string());
        if p != q {
            d.push(format!("{name} {q} (not {p})"));
        }
    };
    field("samples", &x.samples, &y.samples);
    field("pattern", &x.pattern, &y.pattern);
    field("transfer", &x.transfer, &y.transfer);
    field("numerics", &x.numerics, &y.numerics);
    field("space", &x.space, &y.space);
    field("bvh", &x.bvh, &y.bvh);
    (!d.is_empty()).then(|| format!("other settings: {}", d.join(", ")))
}

fn short(hash: &str) -> &str {
    hash.get(..12).unwrap_or(hash)
}

/// Reads the parts named by `args` (part images or their sidecars), checks that they
/// come from one scene and settings and cover its image exactly once, and puts them
/// together.
///
/// # Errors
/// [`AssembleError::Unreadable`] if a file cannot be read; else
/// [`AssembleError::Mismatch`] with every problem found, each naming its part.
pub fn assemble(args: &[PathBuf]) -> Result<RgbImage, AssembleError> {
    if args.is_empty() {
        return Err(AssembleError::Mismatch(vec!["no parts given".into()]));
    }
    let mut unreadable = Vec::new();
    let mut problems = Vec::new();
    let mut parts = Vec::new();
    let mut seen = BTreeSet::new();
    for arg in args {
        let key = std::fs::canonicalize(image_path(arg)).unwrap_or_else(|_| image_path(arg));
        if !seen.insert(key) {
            problems.push(format!("part {} is given twice", image_path(arg).display()));
            continue;
        }
        match read_part(arg) {
            Err(e) => unreadable.push(e),
            Ok(Err(e)) => problems.push(e),
            Ok(Ok(p)) => parts.push(p),
        }
    }
    if !unreadable.is_empty() {
        return Err(AssembleError::Unreadable(unreadable));
    }
    let Some(first) = parts.first() else {
        return Err(AssembleError::Mismatch(problems));
    };
    let reference = first.sidecar.clone();
    let reference_path = first.path.clone();
    let (width, height) = (reference.settings.width, reference.settings.height);
    parts.retain(|p| {
        if let Some(why) = foreign(&reference, &p.sidecar) {
            problems.push(format!(
                "part {} is foreign: it was rendered from {why} than part {}",
                p.path.display(),
                reference_path.display()
            ));
            return false;
        }
        if let Err(e) = p.sidecar.region.check_within(width, height) {
            problems.push(format!("part {}: {e}", p.path.display()));
            return false;
        }
        true
    });
    // Overlaps and duplicates, pairwise after sorting by rows.
    parts.sort_by_key(|p| (p.sidecar.region.y0, p.sidecar.region.x0));
    let mut overlapping = vec![false; parts.len()];
    for i in 0..parts.len() {
        let a = parts[i].sidecar.region;
        for j in i + 1..parts.len() {
            let b = parts[j].sidecar.region;
            if b.y0 >= a.y1 {
                break;
            }
            if a.overlaps(&b) {
                overlapping[j] = true;
                let what = if a == b {
                    format!(
                        "duplicates part {}: both hold region {a}",
                        parts[i].path.display()
                    )
                } else {
                    format!(
                        "overlaps part {}: regions {b} and {a} share pixels",
                        parts[i].path.display()
                    )
                };
                problems.push(format!("part {} {what}", parts[j].path.display()));
            }
        }
    }
    problems.extend(missing(&parts, width, height));
    if !problems.is_empty() {
        return Err(AssembleError::Mismatch(problems));
    }
    let mut out = RgbImage {
        width,
        height,
        pixels: vec![0; width as usize * height as usize * 3],
    };
    for p in &parts {
        let r = p.sidecar.region;
        let row = r.width() as usize * 3;
        for (k, src) in p.image.pixels.chunks_exact(row).enumerate() {
            let start = ((r.y0 as usize + k) * width as usize + r.x0 as usize) * 3;
            out.pixels[start..start + row].copy_from_slice(src);
        }
    }
    Ok(out)
}

/// The pixels no part covers, as sentences: the missing tiles by number when the parts
/// are tiles of one split, else the first uncovered pixel and the count.
fn missing(parts: &[Part], width: u32, height: u32) -> Vec<String> {
    let counts: BTreeSet<u32> = parts
        .iter()
        .filter_map(|p| p.sidecar.tile.map(|t| t.count))
        .collect();
    let all_tiles = parts.iter().all(|p| p.sidecar.tile.is_some());
    if all_tiles && counts.len() == 1 {
        let count = *counts.first().expect("one count");
        let have: BTreeSet<u32> = parts
            .iter()
            .filter_map(|p| p.sidecar.tile.map(|t| t.index))
            .collect();
        let absent: Vec<String> = (0..count)
            .filter(|k| !have.contains(k))
            .map(|index| {
                let t = TileSpec { index, count };
                match t.region(width, height) {
                    Ok(r) => format!("tile {t} (rows {}..{}) is missing", r.y0, r.y1),
                    Err(_) => format!("tile {t} is missing"),
                }
            })
            .collect();
        if !absent.is_empty() {
            return absent;
        }
    }
    // Row by row: merge the column spans of the parts that cross the row.
    let mut uncovered = 0u64;
    let mut first = None;
    let mut spans = Vec::new();
    for y in 0..height {
        spans.clear();
        spans.extend(
            parts
                .iter()
                .map(|p| p.sidecar.region)
                .filter(|r| r.y0 <= y && y < r.y1)
                .map(|r| (r.x0, r.x1)),
        );
        spans.sort_unstable();
        let mut x = 0;
        for &(x0, x1) in &spans {
            if x0 > x {
                uncovered += u64::from(x0 - x);
                first.get_or_insert((x, y));
            }
            x = x.max(x1);
        }
        if x < width {
            uncovered += u64::from(width - x);
            first.get_or_insert((x, y));
        }
    }
    match first {
        None => Vec::new(),
        Some((x, y)) => vec![format!(
            "parts are missing: {uncovered} of the {width} x {height} image's pixels are in \
             no part, the first at column {x}, row {y}"
        )],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sidecars_sit_beside_their_parts_and_name_them() {
        assert_eq!(
            sidecar_path(Path::new("t/tile-3.png")),
            Path::new("t/tile-3.png.json")
        );
        assert_eq!(image_path(Path::new("t/a.png.json")), Path::new("t/a.png"));
        assert_eq!(image_path(Path::new("t/a.PNG.json")), Path::new("t/a.PNG"));
        assert_eq!(image_path(Path::new("t/a.png")), Path::new("t/a.png"));
        assert_eq!(hex(&[0, 15, 255]), "000fff");
    }

    #[test]
    fn the_scene_hash_covers_every_file_and_their_boundaries() {
        let dir = std::env::temp_dir().join(format!("ronray-tile-hash-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (a, b) = (dir.join("a"), dir.join("b"));
        let id = |x: &str, y: &str| {
            std::fs::write(&a, x).unwrap();
            std::fs::write(&b, y).unwrap();
            scene_id(&a, std::slice::from_ref(&b)).unwrap()
        };
        let base = id("scene", "mesh");
        assert_eq!(base.files, 2);
        assert_eq!(base.sha256.len(), 64);
        assert_eq!(id("scene", "mesh"), base);
        assert_ne!(id("scene", "mesh2").sha256, base.sha256);
        // Moving bytes from one file to the next is another scene.
        assert_ne!(id("scen", "emesh").sha256, base.sha256);
        assert!(scene_id(&dir.join("none"), &[]).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn foreign_names_what_differs() {
        let side = Sidecar {
            format: FORMAT.into(),
            ronray: "1".into(),
            scene: SceneId {
                file: "s.ron".into(),
                sha256: "ab".repeat(32),
                files: 1,
            },
            settings: PixelSettings {
                width: 4,
                height: 3,
                samples: 2,
                pattern: "spec".into(),
                transfer: "linear".into(),
                numerics: "robust".into(),
                space: "camera".into(),
                bvh: "sah".into(),
            },
            region: Region::full(4, 3),
            tile: None,
            png_sha256: String::new(),
        };
        assert_eq!(foreign(&side, &side), None);
        let mut other = side.clone();
        other.settings.samples = 3;
        other.settings.width = 5;
        assert_eq!(
            foreign(&side, &other).unwrap(),
            "other settings: image size 5 x 3 (not 4 x 3), samples 3 (not 2)"
        );
        let mut world = side.clone();
        world.settings.space = "world".into();
        assert_eq!(
            foreign(&side, &world).unwrap(),
            "other settings: space world (not camera)"
        );
        let mut spec = side.clone();
        spec.settings.bvh = "spec".into();
        assert_eq!(
            foreign(&side, &spec).unwrap(),
            "other settings: bvh spec (not sah)"
        );
        other.scene.sha256 = "cd".repeat(32);
        assert!(foreign(&side, &other).unwrap().starts_with("another scene"));
    }
}

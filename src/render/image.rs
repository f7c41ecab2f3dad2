//! Turning colours into pixels and pixels into a PNG file; every file written atomically.

use super::error::RenderError;
use glam::Vec3;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// How a colour channel in [0, 1] becomes an 8-bit value: the scene's `image.transfer`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[schemars(description = "Colour to 8-bit conversion.")]
pub enum Transfer {
    /// `floor(c * 255)`, no gamma.
    // The original's (contracts.md, "Numbers").
    #[default]
    Linear,
    /// The sRGB transfer function, rounded to nearest.
    // The peer benchmark's output.
    Srgb,
}

impl Transfer {
    /// The 8-bit value of channel `c` (clamped into [0, 1] first).
    #[inline]
    #[must_use]
    pub fn encode(self, c: f32) -> u8 {
        // Not `clamp`: it keeps NaN, and NaN must become 0.
        #[allow(clippy::manual_clamp)]
        let c = c.max(0.0).min(1.0);
        match self {
            Transfer::Linear => (c * 255.0).floor() as u8,
            Transfer::Srgb => srgb_encode(c),
        }
    }

    /// The 8-bit RGB of a colour.
    #[inline]
    #[must_use]
    pub fn encode_rgb(self, c: Vec3) -> [u8; 3] {
        [self.encode(c.x), self.encode(c.y), self.encode(c.z)]
    }
}

/// The sRGB curve, rounded to 8 bits (half away from zero): what the tables give, without them.
#[cfg(test)]
fn srgb_exact(c: f32) -> u8 {
    let s = if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round() as u8
}

/// For each 8-bit value `v` in 1..=255, the bits of the smallest `c` in [0, 1] that
/// [`srgb_exact`] maps to `v` or more. Encoding is then a table look-up, with exactly the
/// results of the formula but no `powf` per channel. Written out rather than found at run
/// time: the search ([`srgb_thresholds_by_bisection`], which a test compares with this
/// table) and the cell table made from it took about 1.3M instructions at the start of
/// every render, before its threads could begin.
const SRGB_THRESHOLD_BITS: [u32; 255] = [
    0x391f22b4, 0x39eeb40e, 0x3a46eb61, 0x3a8b3e5d, 0x3ab3070b, 0x3adacfb7, 0x3b014c32, 0x3b153089,
    0x3b2914df, 0x3b3cf936, 0x3b50f2d1, 0x3b65fb9a, 0x3b7c3404, 0x3b89d060, 0x3b962333, 0x3ba314be,
    0x3bb0a731, 0x3bbedcb6, 0x3bcdb76c, 0x3bdd3966, 0x3bed64ae, 0x3bfe3b44, 0x3c07df90, 0x3c10f919,
    0x3c1a6b32, 0x3c2436c7, 0x3c2e5cc7, 0x3c38de19, 0x3c43bba3, 0x3c4ef646, 0x3c5a8ee2, 0x3c668654,
    0x3c72dd73, 0x3c7f9512, 0x3c865703, 0x3c8d1490, 0x3c940396, 0x3c9b247c, 0x3ca277a8, 0x3ca9fd79,
    0x3cb1b654, 0x3cb9a299, 0x3cc1c2a9, 0x3cca16e3, 0x3cd29fa4, 0x3cdb5d4d, 0x3ce45034, 0x3ced78b6,
    0x3cf6d72f, 0x3d0035fc, 0x3d051bb6, 0x3d0a1cee, 0x3d0f39d1, 0x3d14728a, 0x3d19c745, 0x3d1f382b,
    0x3d24c56a, 0x3d2a6f24, 0x3d303586, 0x3d3618b9, 0x3d3c18e6, 0x3d423634, 0x3d4870cb, 0x3d4ec8d3,
    0x3d553e74, 0x3d5bd1d3, 0x3d628319, 0x3d69526a, 0x3d703fee, 0x3d774bce, 0x3d7e7627, 0x3d82df92,
    0x3d869374, 0x3d8a56cc, 0x3d8e29ad, 0x3d920c28, 0x3d95fe50, 0x3d9a0036, 0x3d9e11ec, 0x3da23384,
    0x3da66510, 0x3daaa6a0, 0x3daef847, 0x3db35a17, 0x3db7cc1d, 0x3dbc4e6c, 0x3dc0e116, 0x3dc5842a,
    0x3dca37ba, 0x3dcefbd7, 0x3dd3d090, 0x3dd8b5f6, 0x3dddac19, 0x3de2b30a, 0x3de7cad9, 0x3decf395,
    0x3df22d4f, 0x3df7781a, 0x3dfcd3fe, 0x3e012088, 0x3e03dfaf, 0x3e06a77c, 0x3e0977f7, 0x3e0c5127,
    0x3e0f3314, 0x3e121dc6, 0x3e151144, 0x3e180d95, 0x3e1b12c2, 0x3e1e20d1, 0x3e2137cb, 0x3e2457b7,
    0x3e27809a, 0x3e2ab27c, 0x3e2ded67, 0x3e313160, 0x3e347e6f, 0x3e37d49d, 0x3e3b33ed, 0x3e3e9c68,
    0x3e420e14, 0x3e4588fa, 0x3e490d21, 0x3e4c9a8f, 0x3e50314b, 0x3e53d15c, 0x3e577ac9, 0x3e5b2d99,
    0x3e5ee9d2, 0x3e62af7c, 0x3e667e9d, 0x3e6a5740, 0x3e6e3963, 0x3e722512, 0x3e761a53, 0x3e7a192d,
    0x3e7e21a6, 0x3e8119e2, 0x3e8327c8, 0x3e853a87, 0x3e875222, 0x3e896e9e, 0x3e8b8ffc, 0x3e8db641,
    0x3e8fe170, 0x3e92118b, 0x3e944696, 0x3e968094, 0x3e98bf89, 0x3e9b0377, 0x3e9d4c61, 0x3e9f9a4b,
    0x3ea1ed38, 0x3ea4452a, 0x3ea6a225, 0x3ea9042d, 0x3eab6b43, 0x3eadd76b, 0x3eb048a9, 0x3eb2bf01,
    0x3eb53a72, 0x3eb7bb01, 0x3eba40b2, 0x3ebccb86, 0x3ebf5b82, 0x3ec1f0a7, 0x3ec48afa, 0x3ec72a7d,
    0x3ec9cf32, 0x3ecc791e, 0x3ecf2842, 0x3ed1dca2, 0x3ed49641, 0x3ed75521, 0x3eda1945, 0x3edce2b1,
    0x3edfb167, 0x3ee2856a, 0x3ee55ebc, 0x3ee83d62, 0x3eeb215c, 0x3eee0aaf, 0x3ef0f95d, 0x3ef3ed69,
    0x3ef6e6d6, 0x3ef9e5a6, 0x3efce9e0, 0x3efff37f, 0x3f018145, 0x3f030b82, 0x3f049878, 0x3f062827,
    0x3f07ba92, 0x3f094fba, 0x3f0ae79f, 0x3f0c8244, 0x3f0e1faa, 0x3f0fbfd2, 0x3f1162be, 0x3f13086e,
    0x3f14b0e4, 0x3f165c22, 0x3f180a29, 0x3f19baf9, 0x3f1b6e95, 0x3f1d24fe, 0x3f1ede35, 0x3f209a3b,
    0x3f225912, 0x3f241abb, 0x3f25df37, 0x3f27a688, 0x3f2970ae, 0x3f2b3dac, 0x3f2d0d84, 0x3f2ee033,
    0x3f30b5be, 0x3f328e25, 0x3f346969, 0x3f36478c, 0x3f38288f, 0x3f3a0c73, 0x3f3bf33a, 0x3f3ddce5,
    0x3f3fc975, 0x3f41b8eb, 0x3f43ab48, 0x3f45a08f, 0x3f4798bf, 0x3f4993da, 0x3f4b91e2, 0x3f4d92d8,
    0x3f4f96bd, 0x3f519d91, 0x3f53a758, 0x3f55b410, 0x3f57c3bd, 0x3f59d65e, 0x3f5bebf6, 0x3f5e0485,
    0x3f60200d, 0x3f623e91, 0x3f64600b, 0x3f668486, 0x3f68abfa, 0x3f6ad671, 0x3f6d03e3, 0x3f6f345b,
    0x3f7167d0, 0x3f739e4d, 0x3f75d7ca, 0x3f781452, 0x3f7a53db, 0x3f7c9671, 0x3f7edc0e,
];

/// The thresholds of [`SRGB_THRESHOLD_BITS`] found by bisection on the formula itself.
#[cfg(test)]
fn srgb_thresholds_by_bisection() -> [f32; 255] {
    let mut t = [0f32; 255];
    for (i, slot) in t.iter_mut().enumerate() {
        let v = i as u8 + 1;
        // Non-negative floats order like their bits: bisect on the bits.
        let (mut lo, mut hi) = (0u32, 1.0f32.to_bits());
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if srgb_exact(f32::from_bits(mid)) >= v {
                hi = mid;
            } else {
                lo = mid + 1;
            }
        }
        *slot = f32::from_bits(lo);
    }
    t
}

/// The thresholds of [`SRGB_THRESHOLD_BITS`] as floats.
#[cfg(test)]
fn srgb_thresholds() -> [f32; 255] {
    SRGB_THRESHOLD_BITS.map(f32::from_bits)
}

/// The thresholds with `+inf` after the last: `SRGB_STEPS[v]` is where value `v` ends, for
/// every `v` a `u8` can be, so the encoder's step needs no bounds check.
static SRGB_STEPS: [f32; 256] = {
    let mut s = [f32::INFINITY; 256];
    let mut i = 0;
    while i < 255 {
        s[i] = f32::from_bits(SRGB_THRESHOLD_BITS[i]);
        i += 1;
    }
    s
};

/// Cells of the first guess of [`srgb_encode`] are runs of floats that share their bits
/// above the lowest [`SRGB_CELL_SHIFT`]: the cell of a `c` in [0, 1] is `c.to_bits() >>
/// SRGB_CELL_SHIFT`, a shift instead of a float-to-integer conversion. A cell spans 2^16
/// floats: in [0.5, 1) 2.4e-4 wide, against gaps of 6e-3 and more between two thresholds
/// there; each binade below halves the cells while the gaps shrink more slowly (to 3e-4
/// at the least, in the curve's linear part), so a cell holds at most one threshold and a guess is at most
/// one step below the answer (a test checks every cell).
const SRGB_CELL_SHIFT: u32 = 16;

/// The number of cells: the cell of 1.0 is the last.
const SRGB_CELLS: usize = (1.0f32.to_bits() >> SRGB_CELL_SHIFT) as usize + 1;

/// The lowest float of cell `k`.
#[cfg(test)]
fn srgb_cell_start(k: usize) -> f32 {
    f32::from_bits((k as u32) << SRGB_CELL_SHIFT)
}

/// The lowest 8-bit value in each cell of [0, 1] (see [`SRGB_CELL_SHIFT`]): the number of
/// thresholds at or below the cell's first float, counted on the bits (non-negative floats
/// order like their bits) when the program is compiled.
static SRGB_GUESSES: [u8; SRGB_CELLS] = {
    let mut g = [0u8; SRGB_CELLS];
    let (mut k, mut below) = (0usize, 0usize);
    while k < SRGB_CELLS {
        let start = (k as u32) << SRGB_CELL_SHIFT;
        while below < 255 && SRGB_THRESHOLD_BITS[below] <= start {
            below += 1;
        }
        g[k] = below as u8;
        k += 1;
    }
    g
};

/// [`srgb_exact`] of `c` in [0, 1], by table: a guess from the cell of `c`, then a step
/// up for each threshold `c` reaches.
#[inline]
fn srgb_encode(c: f32) -> u8 {
    Encoder::new(Transfer::Srgb).encode(c)
}

/// A [`Transfer`] with its tables at hand, for encoding many pixels.
#[derive(Debug, Clone, Copy)]
pub struct Encoder {
    transfer: Transfer,
    steps: &'static [f32; 256],
    guesses: &'static [u8; SRGB_CELLS],
}

impl Encoder {
    /// An encoder for `transfer`.
    #[must_use]
    pub fn new(transfer: Transfer) -> Self {
        Self {
            transfer,
            steps: &SRGB_STEPS,
            guesses: &SRGB_GUESSES,
        }
    }

    /// The 8-bit value of channel `c`, exactly as [`Transfer::encode`] gives it.
    #[inline]
    #[must_use]
    pub fn encode(&self, c: f32) -> u8 {
        // Not `clamp`: it keeps NaN, and NaN must become 0.
        #[allow(clippy::manual_clamp)]
        let c = c.max(0.0).min(1.0);
        match self.transfer {
            Transfer::Linear => (c * 255.0).floor() as u8,
            Transfer::Srgb => {
                // `c` is in [0, 1] or is -0.0, whose sign bit is cleared: its cell is 0.
                let cell = ((c.to_bits() & 0x7fff_ffff) >> SRGB_CELL_SHIFT) as usize;
                let v = self.guesses[cell.min(SRGB_CELLS - 1)];
                v + u8::from(c >= self.steps[usize::from(v)])
            }
        }
    }

    /// The 8-bit RGB of a colour.
    #[inline]
    #[must_use]
    pub fn encode_rgb(&self, c: Vec3) -> [u8; 3] {
        [self.encode(c.x), self.encode(c.y), self.encode(c.z)]
    }
}

/// An 8-bit RGB image, rows top to bottom.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RgbImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 3` bytes, row-major.
    pub pixels: Vec<u8>,
}

impl RgbImage {
    /// The pixel at `(x, y)`.
    #[must_use]
    pub fn get(&self, x: u32, y: u32) -> [u8; 3] {
        let i = (y as usize * self.width as usize + x as usize) * 3;
        [self.pixels[i], self.pixels[i + 1], self.pixels[i + 2]]
    }

    /// Encodes the image as PNG bytes.
    ///
    /// # Errors
    /// If the encoder fails (`path` only names the file in the message).
    pub fn to_png(&self, path: &Path) -> Result<Vec<u8>, RenderError> {
        use image::ImageEncoder;
        let raw = self.pixels.len() + self.height as usize;
        let mut out = Vec::with_capacity(png_capacity(raw));
        // Fast deflate (the `image` default) with the Sub filter on every row: against the
        // adaptive choice per row, 20-38 % less encoding time on the bench images for 3-7 %
        // more bytes (3 % fewer on many-spheres); README, "Performance", has the figures.
        image::codecs::png::PngEncoder::new_with_quality(
            &mut out,
            image::codecs::png::CompressionType::Fast,
            image::codecs::png::FilterType::Sub,
        )
        .write_image(
            &self.pixels,
            self.width,
            self.height,
            image::ExtendedColorType::Rgb8,
        )
        .map_err(|e| RenderError::Encode {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        Ok(out)
    }

    /// Writes the image as PNG to `path`, atomically: the bytes go to a temporary file in
    /// the same folder, which is renamed over `path` only once complete, so a failed or
    /// interrupted write never leaves a partial image behind.
    ///
    /// # Errors
    /// If the extension is not `.png`, or the file cannot be written.
    pub fn write_png(&self, path: &Path) -> Result<(), RenderError> {
        let bytes = self.png_bytes_for(path)?;
        write_atomically(path, &bytes)
    }

    /// The PNG bytes of the image, to be written to `path`.
    ///
    /// # Errors
    /// If the extension of `path` is not `.png`, or the encoder fails.
    pub fn png_bytes_for(&self, path: &Path) -> Result<Vec<u8>, RenderError> {
        check_png_path(path)?;
        self.to_png(path)
    }
}

/// Room for the largest PNG stream of `raw` filtered bytes (the rows, each with its
/// filter byte): stored blocks, which the encoder falls back to when compression would
/// not pay. A buffer that big never grows and copies; its pages not written are never
/// touched.
pub(super) fn png_capacity(raw: usize) -> usize {
    raw + raw / 16_384 * 5 + 1024
}

/// Checks that `path` names a PNG file (by its extension, in any case).
///
/// # Errors
/// Unsupported, if the extension is not `.png`.
pub fn check_png_path(path: &Path) -> Result<(), RenderError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if ext.as_deref() == Some("png") {
        Ok(())
    } else {
        Err(RenderError::Unsupported {
            path: path.to_path_buf(),
            message: "only PNG output is supported; name the file *.png".into(),
        })
    }
}

/// Writes `bytes` to `path` whole or not at all ([`crate::atomic_write`]).
///
/// # Errors
/// If the temporary file cannot be written or renamed.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), RenderError> {
    crate::atomic_write::write_atomically(path, bytes).map_err(|source| RenderError::Write {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_truncates() {
        assert_eq!(Transfer::Linear.encode(1.0), 255);
        assert_eq!(Transfer::Linear.encode(0.999), 254);
        assert_eq!(Transfer::Linear.encode(0.0), 0);
        assert_eq!(Transfer::Linear.encode(0.05), 12);
        assert_eq!(Transfer::Linear.encode(f32::NAN), 0);
    }

    #[test]
    fn srgb_table_gives_the_formula_exactly() {
        for i in 0..=100_000u32 {
            let c = i as f32 / 100_000.0;
            assert_eq!(Transfer::Srgb.encode(c), srgb_exact(c), "c = {c}");
        }
        for t in srgb_thresholds() {
            assert_eq!(Transfer::Srgb.encode(t), srgb_exact(t));
            let below = f32::from_bits(t.to_bits() - 1);
            assert_eq!(Transfer::Srgb.encode(below), srgb_exact(below));
        }
    }

    #[test]
    fn the_written_srgb_thresholds_are_the_formulas() {
        let found = srgb_thresholds_by_bisection();
        for (v, (&written, found)) in SRGB_THRESHOLD_BITS.iter().zip(found).enumerate() {
            assert_eq!(
                written,
                found.to_bits(),
                "value {}: write 0x{:08x}",
                v + 1,
                found.to_bits()
            );
        }
        // The cell table counts the thresholds at or below each cell's start.
        let t = srgb_thresholds();
        for (k, &guess) in SRGB_GUESSES.iter().enumerate() {
            let c = srgb_cell_start(k);
            assert_eq!(
                usize::from(guess),
                t.partition_point(|&x| x <= c),
                "cell {k}"
            );
        }
        assert_eq!(SRGB_STEPS[..255], t);
        assert_eq!(SRGB_STEPS[255], f32::INFINITY);
    }

    #[test]
    fn every_srgb_guess_cell_holds_at_most_one_threshold() {
        let t = srgb_thresholds();
        for k in 0..SRGB_CELLS {
            // The floats of cell k are those from its start up to the next cell's start.
            let (lo, hi) = (srgb_cell_start(k), srgb_cell_start(k + 1));
            let inside = t.iter().filter(|&&x| lo < x && x < hi).count();
            assert!(inside <= 1, "cell {k} holds {inside} thresholds");
        }
        assert_eq!(
            srgb_cell_start(SRGB_CELLS - 1),
            1.0,
            "1.0 starts the last cell"
        );
    }

    #[test]
    fn srgb_table_is_exact_at_every_cell_edge_and_for_signed_zero() {
        let enc = Encoder::new(Transfer::Srgb);
        for k in 0..SRGB_CELLS {
            let lo = srgb_cell_start(k);
            for c in [lo, f32::from_bits(lo.to_bits().saturating_sub(1)), {
                f32::from_bits(lo.to_bits() + (1 << (SRGB_CELL_SHIFT - 1)))
            }] {
                if (0.0..=1.0).contains(&c) {
                    assert_eq!(enc.encode(c), srgb_exact(c), "c = {c:e}");
                }
            }
        }
        assert_eq!(enc.encode(-0.0), 0);
        assert_eq!(enc.encode(f32::MIN_POSITIVE / 2.0), 0);
        assert_eq!(enc.encode(f32::NAN), 0);
        assert_eq!(enc.encode(2.0), 255);
        assert_eq!(enc.encode(-1.0), 0);
    }

    #[test]
    fn srgb_matches_the_benchmark_background() {
        assert_eq!(
            Transfer::Srgb.encode_rgb(Vec3::new(0.05, 0.05, 0.1)),
            [63, 63, 89]
        );
        assert_eq!(Transfer::Srgb.encode(1.0), 255);
    }

    #[test]
    fn write_refuses_other_formats_and_leaves_nothing_behind() {
        let dir = std::env::temp_dir().join(format!("ronray-image-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let img = RgbImage {
            width: 1,
            height: 1,
            pixels: vec![1, 2, 3],
        };
        assert!(matches!(
            img.write_png(&dir.join("x.jpg")),
            Err(RenderError::Unsupported { .. })
        ));
        let missing = dir.join("no-such-dir").join("x.png");
        assert!(img.write_png(&missing).is_err());
        img.write_png(&dir.join("ok.png")).unwrap();
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("ok.png")]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

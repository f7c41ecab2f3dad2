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

/// The sRGB curve, rounded to 8 bits (half away from zero).
fn srgb_exact(c: f32) -> u8 {
    let s = if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round() as u8
}

/// For each 8-bit value `v` in 1..=255, the smallest `c` in [0, 1] that [`srgb_exact`]
/// maps to `v` or more. Encoding is then a binary search, with exactly the results of
/// the formula but no `powf` per channel.
fn srgb_thresholds() -> &'static [f32; 255] {
    static TABLE: std::sync::OnceLock<[f32; 255]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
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
    })
}

/// [`srgb_thresholds`] with `+inf` after the last: `steps[v]` is where value `v` ends, for
/// every `v` a `u8` can be, so the encoder's step needs no bounds check.
fn srgb_steps() -> &'static [f32; 256] {
    static TABLE: std::sync::OnceLock<[f32; 256]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let mut s = [f32::INFINITY; 256];
        s[..255].copy_from_slice(srgb_thresholds());
        s
    })
}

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
fn srgb_cell_start(k: usize) -> f32 {
    f32::from_bits((k as u32) << SRGB_CELL_SHIFT)
}

/// The lowest 8-bit value in each cell of [0, 1] (see [`SRGB_CELL_SHIFT`]).
fn srgb_guesses() -> &'static [u8; SRGB_CELLS] {
    static TABLE: std::sync::OnceLock<[u8; SRGB_CELLS]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let t = srgb_thresholds();
        let mut g = [0u8; SRGB_CELLS];
        for (k, slot) in g.iter_mut().enumerate() {
            let c = srgb_cell_start(k);
            *slot = t.partition_point(|&x| x <= c) as u8;
        }
        g
    })
}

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
            steps: srgb_steps(),
            guesses: srgb_guesses(),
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
        let mut out = Vec::new();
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
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        if ext.as_deref() != Some("png") {
            return Err(RenderError::Unsupported {
                path: path.to_path_buf(),
                message: "only PNG output is supported; name the file *.png".into(),
            });
        }
        self.to_png(path)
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
        for &t in srgb_thresholds() {
            assert_eq!(Transfer::Srgb.encode(t), srgb_exact(t));
            let below = f32::from_bits(t.to_bits() - 1);
            assert_eq!(Transfer::Srgb.encode(below), srgb_exact(below));
        }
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

//! Comparing two images: the metrics behind `ronray compare`, the golden tests and the
//! reference-image test, and a difference image a person can look at.

use super::error::RenderError;
use super::image::RgbImage;
use crate::error::ErrorKind;
use serde::Serialize;
use std::path::Path;

/// How two images differ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Metrics {
    /// Pixels compared (outside the mask, if one was given).
    pub pixels: u64,
    /// Mean absolute difference per channel, in 8-bit units (0..255).
    pub mean_abs: f64,
    /// Root mean square difference per channel, in 8-bit units.
    pub rmse: f64,
    /// Peak signal-to-noise ratio in dB (infinite for identical images).
    pub psnr_db: f64,
    /// The largest difference of any channel, in 8-bit units.
    pub max_diff: u8,
    /// The threshold used for `pixels_over`.
    pub threshold: u8,
    /// Pixels with some channel off by more than `threshold`.
    pub pixels_over: u64,
}

impl Metrics {
    /// `pixels_over` as a share of `pixels`.
    #[must_use]
    pub fn share_over(&self) -> f64 {
        if self.pixels == 0 {
            0.0
        } else {
            self.pixels_over as f64 / self.pixels as f64
        }
    }
}

/// Reads a PNG (or any format the `image` crate was built with) as 8-bit RGB.
///
/// # Errors
/// If the file is missing or not an image.
pub fn read_rgb(path: &Path) -> Result<RgbImage, RenderError> {
    let img = image::ImageReader::open(path)
        .map_err(|e| RenderError::Read {
            path: path.to_path_buf(),
            message: e.to_string(),
            kind: if e.kind() == std::io::ErrorKind::NotFound {
                ErrorKind::NotFound
            } else {
                ErrorKind::Io
            },
        })?
        .with_guessed_format()
        .map_err(|e| RenderError::Read {
            path: path.to_path_buf(),
            message: e.to_string(),
            kind: ErrorKind::Io,
        })?
        .decode()
        .map_err(|e| RenderError::Read {
            path: path.to_path_buf(),
            message: e.to_string(),
            kind: ErrorKind::Parse,
        })?
        .to_rgb8();
    Ok(RgbImage {
        width: img.width(),
        height: img.height(),
        pixels: img.into_raw(),
    })
}

/// Reads a mask: pixels whose red channel is above 127 are masked out of comparisons.
///
/// # Errors
/// As [`read_rgb`].
pub fn read_mask(path: &Path) -> Result<Vec<bool>, RenderError> {
    let m = read_rgb(path)?;
    Ok(m.pixels.chunks_exact(3).map(|p| p[0] > 127).collect())
}

/// Compares `a` with `b`, skipping pixels where `mask` is true; `threshold` sets what
/// counts as a pixel "over".
///
/// # Errors
/// If the sizes (or the mask's) differ.
pub fn compare(
    a: &RgbImage,
    b: &RgbImage,
    mask: Option<&[bool]>,
    threshold: u8,
) -> Result<Metrics, String> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(format!(
            "the images differ in size: {} x {} and {} x {}",
            a.width, a.height, b.width, b.height
        ));
    }
    let n = a.width as usize * a.height as usize;
    if let Some(m) = mask
        && m.len() != n
    {
        return Err(format!("the mask has {} pixels, the images {}", m.len(), n));
    }
    let (mut sum, mut sum_sq, mut max, mut over, mut pixels) = (0u64, 0u64, 0u8, 0u64, 0u64);
    for i in 0..n {
        if mask.is_some_and(|m| m[i]) {
            continue;
        }
        pixels += 1;
        let mut pixel_max = 0u8;
        for c in 0..3 {
            let d = a.pixels[i * 3 + c].abs_diff(b.pixels[i * 3 + c]);
            sum += u64::from(d);
            sum_sq += u64::from(d) * u64::from(d);
            pixel_max = pixel_max.max(d);
        }
        max = max.max(pixel_max);
        if pixel_max > threshold {
            over += 1;
        }
    }
    let samples = (pixels * 3).max(1) as f64;
    let mse = sum_sq as f64 / samples;
    Ok(Metrics {
        pixels,
        mean_abs: sum as f64 / samples,
        rmse: mse.sqrt(),
        psnr_db: if mse == 0.0 {
            f64::INFINITY
        } else {
            10.0 * (255.0f64 * 255.0 / mse).log10()
        },
        max_diff: max,
        threshold,
        pixels_over: over,
    })
}

/// A difference image: unchanged pixels are shown as a dimmed grey copy of `a`, changed
/// pixels in red, brighter the larger the difference (amplified 4x, at least half
/// brightness so single-step changes stay visible).
#[must_use]
pub fn diff_image(a: &RgbImage, b: &RgbImage) -> RgbImage {
    let mut pixels = Vec::with_capacity(a.pixels.len());
    for (pa, pb) in a.pixels.chunks_exact(3).zip(b.pixels.chunks_exact(3)) {
        let d = (0..3).map(|c| pa[c].abs_diff(pb[c])).max().unwrap_or(0);
        if d == 0 {
            let grey = (u16::from(pa[0]) + u16::from(pa[1]) + u16::from(pa[2])) / 3;
            let dim = (grey / 4) as u8;
            pixels.extend_from_slice(&[dim, dim, dim]);
        } else {
            let v = (u16::from(d) * 4).clamp(128, 255) as u8;
            pixels.extend_from_slice(&[v, 0, if d > 64 { v } else { 0 }]);
        }
    }
    RgbImage {
        width: a.width,
        height: a.height,
        pixels,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(pixels: Vec<u8>) -> RgbImage {
        RgbImage {
            width: (pixels.len() / 3) as u32,
            height: 1,
            pixels,
        }
    }

    #[test]
    fn identical_images_have_zero_difference() {
        let a = img(vec![1, 2, 3, 4, 5, 6]);
        let m = compare(&a, &a, None, 0).unwrap();
        assert_eq!((m.mean_abs, m.max_diff, m.pixels_over), (0.0, 0, 0));
        assert!(m.psnr_db.is_infinite());
    }

    #[test]
    fn metrics_of_a_known_difference() {
        let a = img(vec![0, 0, 0, 0, 0, 0]);
        let b = img(vec![30, 0, 0, 0, 0, 6]);
        let m = compare(&a, &b, None, 16).unwrap();
        assert_eq!(m.mean_abs, 6.0);
        assert_eq!(m.max_diff, 30);
        assert_eq!(m.pixels_over, 1);
        assert!((m.rmse - (936.0f64 / 6.0).sqrt()).abs() < 1e-12);
        let masked = compare(&a, &b, Some(&[true, false]), 16).unwrap();
        assert_eq!(
            (masked.pixels, masked.max_diff, masked.pixels_over),
            (1, 6, 0)
        );
    }

    #[test]
    fn size_mismatch_is_an_error() {
        assert!(compare(&img(vec![0; 3]), &img(vec![0; 6]), None, 0).is_err());
    }

    #[test]
    fn diff_image_dims_equal_pixels_and_marks_changes() {
        let a = img(vec![200, 200, 200, 0, 0, 0]);
        let b = img(vec![200, 200, 200, 1, 0, 0]);
        let d = diff_image(&a, &b);
        assert_eq!(d.get(0, 0), [50, 50, 50]);
        assert_eq!(d.get(1, 0), [128, 0, 0]);
    }
}

//! A PNG encoded while its image renders: rows are filtered and compressed in order as the
//! blocks holding them are finished ([`super::schedule::InOrder`] hands them on), so when
//! the last row is traced only the last block is left to compress, and the threads that
//! traced the image have done the rest between blocks. Encoding after the render was a
//! serial tail on every render (about 4.5 ms for a 1024 x 768 image, while the other
//! threads waited).
//!
//! The bytes are exactly those of [`RgbImage::to_png`], which stays the encoder for every
//! image not rendered this way. That encoder (the `image` crate's PNG encoder with fast
//! compression and the Sub filter, over `png`'s `Writer::write_image_data`) filters each
//! row and hands it, filter byte first, to one `fdeflate::Compressor::write_data` call,
//! then writes the compressed stream as IDAT chunks after the header; when the stream
//! came out larger than the stored (uncompressed) blocks would be, it writes those
//! instead. This module does the same steps with the same crates, row by row; its tests
//! compare the bytes with `to_png`'s on images of many sizes and contents.

use super::image::RgbImage;

/// The PNG filter type byte of the Sub filter: each byte less the byte one pixel to its
/// left.
const SUB: u8 = 1;

/// Bytes per pixel (8-bit RGB): how far left the Sub filter looks.
const BPP: usize = 3;

/// The longest IDAT chunk `png` writes (it splits longer streams).
const MAX_IDAT_CHUNK_LEN: usize = (u32::MAX >> 1) as usize;

/// The PNG of a `width x height` RGB image, fed its rows top to bottom.
pub struct PngStream {
    width: u32,
    height: u32,
    /// Rows compressed so far.
    rows: u32,
    /// Whether bytes that are not the image's next rows were given: rows past its last,
    /// or a part of a row.
    misfit: bool,
    compressor: fdeflate::Compressor<Vec<u8>>,
    /// One filtered row: the filter type byte, then the row's differences.
    line: Vec<u8>,
}

impl std::fmt::Debug for PngStream {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PngStream")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("rows", &self.rows)
            .finish_non_exhaustive()
    }
}

impl PngStream {
    /// An encoder for an image of `width x height` pixels, no row given yet.
    #[must_use]
    pub fn new(width: u32, height: u32) -> Self {
        let row_bytes = width as usize * BPP;
        let raw = (row_bytes + 1) * height as usize;
        let out = Vec::with_capacity(super::image::png_capacity(raw));
        Self {
            width,
            height,
            rows: 0,
            misfit: false,
            compressor: fdeflate::Compressor::new(out).expect("writing to memory does not fail"),
            line: vec![0; row_bytes + 1],
        }
    }

    /// Compresses the next rows, `width * 3` bytes each, in order (after those given
    /// before). Bytes that are not whole rows, and rows past the image's last, are not
    /// compressed, and [`Self::finish`] then gives no PNG, as it does for an image short
    /// of rows.
    pub fn push(&mut self, pixels: &[u8]) {
        let row_bytes = self.line.len() - 1;
        if row_bytes == 0 || !pixels.len().is_multiple_of(row_bytes) {
            self.misfit = true;
            return;
        }
        for row in pixels.chunks_exact(row_bytes) {
            if self.rows == self.height {
                self.misfit = true;
                return;
            }
            let (kind, out) = self.line.split_at_mut(1);
            kind[0] = SUB;
            out[..BPP].copy_from_slice(&row[..BPP]);
            for ((o, &c), &left) in out[BPP..].iter_mut().zip(&row[BPP..]).zip(row) {
                *o = c.wrapping_sub(left);
            }
            self.compressor
                .write_data(&self.line)
                .expect("writing to memory does not fail");
            self.rows += 1;
        }
    }

    /// The PNG file's bytes, once every row of `image` (the image the rows came from) has
    /// been given; its pixels are read again only in the rare case where stored blocks
    /// are the smaller. `None` if the rows given were not exactly the image's, or if the
    /// image has another size: the caller then encodes `image` with
    /// [`RgbImage::to_png`], which reports whatever is wrong.
    #[must_use]
    pub fn finish(self, image: &RgbImage) -> Option<Vec<u8>> {
        if self.misfit
            || self.rows != self.height
            || (image.width, image.height) != (self.width, self.height)
        {
            return None;
        }
        let raw = self.line.len() * self.height as usize;
        let compressed = self.compressor.finish().ok()?;
        let zlib = if compressed.len() > fdeflate::StoredOnlyCompressor::<()>::compressed_size(raw)
        {
            // What `png` writes when compression does not pay: the rows unfiltered
            // (filter type 0) in stored blocks.
            let mut stored =
                fdeflate::StoredOnlyCompressor::new(std::io::Cursor::new(Vec::new())).ok()?;
            for row in image.pixels.chunks_exact(self.line.len() - 1) {
                stored.write_data(&[0]).ok()?;
                stored.write_data(row).ok()?;
            }
            stored.finish().ok()?.into_inner()
        } else {
            compressed
        };
        let mut out = Vec::with_capacity(zlib.len() + 64);
        let mut encoder = png::Encoder::new(&mut out, self.width, self.height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().ok()?;
        for chunk in zlib.chunks(MAX_IDAT_CHUNK_LEN) {
            writer.write_chunk(png::chunk::IDAT, chunk).ok()?;
        }
        writer.finish().ok()?;
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// An image whose pixels `pixel(x, y)` gives.
    fn image(width: u32, height: u32, pixel: impl Fn(u32, u32) -> [u8; 3]) -> RgbImage {
        let mut pixels = Vec::with_capacity(width as usize * height as usize * 3);
        for y in 0..height {
            for x in 0..width {
                pixels.extend_from_slice(&pixel(x, y));
            }
        }
        RgbImage {
            width,
            height,
            pixels,
        }
    }

    /// The stream's PNG of `img`, its rows given `block` at a time.
    fn streamed(img: &RgbImage, block: usize) -> Option<Vec<u8>> {
        let mut s = PngStream::new(img.width, img.height);
        for rows in img.pixels.chunks(block * img.width as usize * 3) {
            s.push(rows);
        }
        s.finish(img)
    }

    /// The colour of each pixel.
    type Pixels = Box<dyn Fn(u32, u32) -> [u8; 3]>;

    /// A few contents: flat (long zero runs after filtering), gradients, noise (which
    /// does not compress, so the stored blocks win) and noise beside flat areas.
    fn contents() -> Vec<(&'static str, Pixels)> {
        let hash = |x: u32, y: u32, c: u32| {
            let mut h = x.wrapping_mul(0x9e37_79b9) ^ y.wrapping_mul(0x85eb_ca6b) ^ c;
            h ^= h >> 15;
            h = h.wrapping_mul(0x2c1b_3c6d);
            (h ^ (h >> 12)) as u8
        };
        vec![
            ("black", Box::new(|_, _| [0, 0, 0])),
            ("flat", Box::new(|_, _| [12, 200, 7])),
            (
                "gradient",
                Box::new(|x, y| [(x * 3) as u8, (y * 5) as u8, (x + y) as u8]),
            ),
            (
                "noise",
                Box::new(move |x, y| [hash(x, y, 1), hash(x, y, 2), hash(x, y, 3)]),
            ),
            (
                "half noise",
                Box::new(move |x, y| {
                    if (x / 4 + y / 3) % 2 == 0 {
                        [hash(x, y, 1), hash(x, y, 2), 0]
                    } else {
                        [40, 40, 40]
                    }
                }),
            ),
        ]
    }

    #[test]
    fn same_bytes_as_the_image_encoder() {
        let path = Path::new("x.png");
        let mut stored = 0;
        for (name, pixel) in contents() {
            for (w, h) in [
                (1, 1),
                (1, 9),
                (2, 1),
                (3, 4),
                (7, 5),
                (16, 16),
                (33, 17),
                (300, 7),
            ] {
                let img = image(w, h, &pixel);
                let expect = img.to_png(path).unwrap();
                let raw = (w as usize * 3 + 1) * h as usize;
                if expect.len() > raw {
                    stored += 1;
                }
                for block in [1, 2, 3, h as usize] {
                    assert_eq!(
                        streamed(&img, block).as_deref(),
                        Some(expect.as_slice()),
                        "{name} {w} x {h}, {block} rows at a time"
                    );
                }
            }
        }
        // The stored fallback was taken (noise compresses to more than its raw size).
        assert!(stored > 0);
    }

    #[test]
    fn a_large_image_has_the_same_bytes() {
        let img = image(1024, 300, |x, y| {
            [(x ^ y) as u8, (x / 7) as u8, ((x * y) >> 6) as u8]
        });
        assert_eq!(
            streamed(&img, 37),
            Some(img.to_png(Path::new("x.png")).unwrap())
        );
    }

    #[test]
    fn missing_extra_or_misfit_rows_give_no_png() {
        let img = image(5, 4, |x, y| [x as u8, y as u8, 9]);
        let row = 5 * 3;
        let mut short = PngStream::new(5, 4);
        short.push(&img.pixels[..3 * row]);
        assert_eq!(short.finish(&img), None);

        let mut long = PngStream::new(5, 4);
        long.push(&img.pixels);
        long.push(&img.pixels[..row]);
        assert_eq!(long.finish(&img), None);

        let mut other = PngStream::new(4, 5);
        other.push(&img.pixels);
        assert_eq!(other.finish(&img), None);
    }
}

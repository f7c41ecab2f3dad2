//! Image output: the format a file's extension names, checks of every output path before a
//! render starts, and the encoders (through the `image` crate).
//!
//! The 8-bit formats (PNG, JPEG, BMP, TIFF) store the pixels the scene's transfer made;
//! OpenEXR stores the linear colours before they were quantised, as 32-bit floats. Colours
//! are clamped into [0, 1] whenever one is made (as in the original), so EXR values stay in
//! [0, 1] too.

use super::error::RenderError;
use super::image::{RgbImage, write_atomically};
use crate::error::ErrorKind;
use std::io::Cursor;
use std::path::{Path, PathBuf};

/// An image format ronray writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputFormat {
    /// PNG, 8 bits per channel (`.png`).
    Png,
    /// JPEG at quality 95 (`.jpg`, `.jpeg`).
    Jpeg,
    /// Uncompressed BMP (`.bmp`).
    Bmp,
    /// TIFF, 8 bits per channel (`.tif`, `.tiff`).
    Tiff,
    /// OpenEXR, 32-bit linear floats (`.exr`).
    Exr,
}

/// The extensions ronray writes, and their formats (matched without regard to case).
pub const EXTENSIONS: [(&str, OutputFormat); 7] = [
    ("png", OutputFormat::Png),
    ("jpg", OutputFormat::Jpeg),
    ("jpeg", OutputFormat::Jpeg),
    ("bmp", OutputFormat::Bmp),
    ("tif", OutputFormat::Tiff),
    ("tiff", OutputFormat::Tiff),
    ("exr", OutputFormat::Exr),
];

/// JPEG quality (1..100).
pub const JPEG_QUALITY: u8 = 95;

impl OutputFormat {
    /// The format `path`'s extension names.
    ///
    /// # Errors
    /// Unsupported, listing the known extensions, when the extension is missing or unknown.
    pub fn from_path(path: &Path) -> Result<Self, RenderError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let known = || {
            EXTENSIONS
                .iter()
                .map(|(e, _)| format!(".{e}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        match ext {
            Some(ext) => EXTENSIONS
                .iter()
                .find(|(e, _)| *e == ext)
                .map(|(_, f)| *f)
                .ok_or_else(|| RenderError::Unsupported {
                    path: path.to_path_buf(),
                    message: format!(
                        "unknown image format `.{ext}`; the known extensions are {}",
                        known()
                    ),
                }),
            None => Err(RenderError::Unsupported {
                path: path.to_path_buf(),
                message: format!(
                    "the file name has no extension to choose the image format by; the known \
                     extensions are {}",
                    known()
                ),
            }),
        }
    }

    /// Whether the format stores linear floats (and so needs them kept while rendering).
    #[must_use]
    pub fn is_linear(self) -> bool {
        self == OutputFormat::Exr
    }

    /// The `image` crate's name for the format.
    fn image_format(self) -> image::ImageFormat {
        match self {
            OutputFormat::Png => image::ImageFormat::Png,
            OutputFormat::Jpeg => image::ImageFormat::Jpeg,
            OutputFormat::Bmp => image::ImageFormat::Bmp,
            OutputFormat::Tiff => image::ImageFormat::Tiff,
            OutputFormat::Exr => image::ImageFormat::OpenExr,
        }
    }
}

/// A rendered picture: the 8-bit pixels, and the linear colours when they were kept.
#[derive(Debug, Clone, Copy)]
pub struct Picture<'a> {
    /// The 8-bit pixels.
    pub image: &'a RgbImage,
    /// `width * height * 3` linear channels in [0, 1], row-major, when kept.
    pub linear: Option<&'a [f32]>,
    /// The image's PNG file when it was encoded while rendering
    /// ([`super::RenderOptions::stream_png`]), written as it is instead of encoding the
    /// image again.
    pub png: Option<&'a [u8]>,
}

/// Encodes `picture` in `format` (`path` only names the file in messages).
///
/// # Errors
/// If the encoder fails, or the format needs linear colours that were not kept.
pub fn encode(picture: Picture, format: OutputFormat, path: &Path) -> Result<Vec<u8>, RenderError> {
    let img = picture.image;
    let fail = |message: String| RenderError::Encode {
        path: path.to_path_buf(),
        message,
    };
    let mut out = Cursor::new(Vec::new());
    match format {
        OutputFormat::Png => {
            return picture
                .png
                .map_or_else(|| img.to_png(path), |png| Ok(png.to_vec()));
        }
        OutputFormat::Jpeg => {
            use image::ImageEncoder;
            image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, JPEG_QUALITY)
                .write_image(
                    &img.pixels,
                    img.width,
                    img.height,
                    image::ExtendedColorType::Rgb8,
                )
                .map_err(|e| fail(e.to_string()))?;
        }
        OutputFormat::Bmp | OutputFormat::Tiff => {
            let buf = image::RgbImage::from_raw(img.width, img.height, img.pixels.clone())
                .ok_or_else(|| fail("the pixel buffer does not match the image size".into()))?;
            buf.write_to(&mut out, format.image_format())
                .map_err(|e| fail(e.to_string()))?;
        }
        OutputFormat::Exr => {
            let linear = picture
                .linear
                .ok_or_else(|| fail("the linear colours were not kept for OpenEXR".into()))?;
            let buf = image::Rgb32FImage::from_raw(img.width, img.height, linear.to_vec())
                .ok_or_else(|| fail("the colour buffer does not match the image size".into()))?;
            buf.write_to(&mut out, image::ImageFormat::OpenExr)
                .map_err(|e| fail(e.to_string()))?;
        }
    }
    Ok(out.into_inner())
}

/// Encodes `picture` in the format of `path`'s extension and writes it atomically (see
/// [`write_atomically`]).
///
/// # Errors
/// An unknown extension, an encoder failure, or a file that cannot be written.
pub fn write_picture(picture: Picture, path: &Path) -> Result<(), RenderError> {
    let format = OutputFormat::from_path(path)?;
    if let (OutputFormat::Png, Some(png)) = (format, picture.png) {
        // Not copied by `encode`.
        return write_atomically(path, png);
    }
    let bytes = encode(picture, format, path)?;
    write_atomically(path, &bytes)
}

/// Checks, before any work is done, that a file can be written at `path`: its folder
/// exists and is a folder, `path` is not a folder, and a file can be created there (a
/// probe file is created and removed at once).
///
/// # Errors
/// [`RenderError::Output`] saying which of these fails.
pub fn check_writable(path: &Path) -> Result<(), RenderError> {
    let fail = |kind: ErrorKind, message: String| RenderError::Output {
        path: path.to_path_buf(),
        message,
        kind,
    };
    if path.file_name().is_none() {
        return Err(fail(
            ErrorKind::InvalidArgument,
            "the path names no file".into(),
        ));
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    match std::fs::metadata(&dir) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => {
            return Err(fail(
                ErrorKind::InvalidArgument,
                format!("{} is not a folder", dir.display()),
            ));
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(fail(
                ErrorKind::NotFound,
                format!("the folder {} does not exist", dir.display()),
            ));
        }
        Err(e) => {
            return Err(fail(
                ErrorKind::Io,
                format!("cannot reach the folder {}: {e}", dir.display()),
            ));
        }
    }
    if path.is_dir() {
        return Err(fail(
            ErrorKind::InvalidArgument,
            "it is a folder, not a file".into(),
        ));
    }
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let probe = dir.join(format!(".{name}.ronray-{}.probe", std::process::id()));
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
    {
        Ok(f) => {
            drop(f);
            let _ = std::fs::remove_file(&probe);
        }
        // A probe left by an earlier run of this process id: the folder is writable.
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            let _ = std::fs::remove_file(&probe);
        }
        Err(e) => {
            return Err(fail(
                ErrorKind::Io,
                format!("cannot create files in the folder {}: {e}", dir.display()),
            ));
        }
    }
    // An existing file at `path` is replaced by a rename, which needs only the folder's
    // permission: nothing more to check.
    Ok(())
}

/// Checks an image output path: a known extension and a writable place. Returns the format.
///
/// # Errors
/// As [`OutputFormat::from_path`] and [`check_writable`].
pub fn check_image_output(path: &Path) -> Result<OutputFormat, RenderError> {
    let format = OutputFormat::from_path(path)?;
    check_writable(path)?;
    Ok(format)
}

/// The image a scene renders to when no output is given: the scene's path with `.png`.
#[must_use]
pub fn default_output(scene: &Path) -> PathBuf {
    scene.with_extension("png")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("ronray-output-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn formats_by_extension_in_any_case() {
        for (name, f) in [
            ("a.png", OutputFormat::Png),
            ("a.JPG", OutputFormat::Jpeg),
            ("a.jpeg", OutputFormat::Jpeg),
            ("a.bmp", OutputFormat::Bmp),
            ("a.Tif", OutputFormat::Tiff),
            ("a.tiff", OutputFormat::Tiff),
            ("dir.x/a.exr", OutputFormat::Exr),
        ] {
            assert_eq!(
                OutputFormat::from_path(Path::new(name)).unwrap(),
                f,
                "{name}"
            );
        }
        for bad in ["a.gif", "a", "a.png.txt", ".png"] {
            let e = OutputFormat::from_path(Path::new(bad)).unwrap_err();
            let text = e.to_string();
            assert!(
                text.contains(".png, .jpg, .jpeg, .bmp, .tif, .tiff, .exr"),
                "{bad}: {text}"
            );
            assert_eq!(e.kind(), ErrorKind::Unsupported);
        }
    }

    #[test]
    fn writability_is_checked_without_leaving_files() {
        let dir = scratch("check");
        assert!(check_writable(&dir.join("x.png")).is_ok());
        let e = check_writable(&dir.join("missing").join("x.png")).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::NotFound);
        assert!(e.to_string().contains("does not exist"), "{e}");
        std::fs::write(dir.join("file"), b"").unwrap();
        let e = check_writable(&dir.join("file").join("x.png")).unwrap_err();
        assert!(e.to_string().contains("is not a folder"), "{e}");
        std::fs::create_dir(dir.join("sub.png")).unwrap();
        let e = check_writable(&dir.join("sub.png")).unwrap_err();
        assert!(e.to_string().contains("folder, not a file"), "{e}");
        let mut names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["file", "sub.png"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn default_output_is_next_to_the_scene() {
        assert_eq!(
            default_output(Path::new("scenes/demo.ron")),
            PathBuf::from("scenes/demo.png")
        );
        assert_eq!(default_output(Path::new("a")), PathBuf::from("a.png"));
    }
}

//! Output formats: each extension writes its format, and each file reads back to the
//! render's pixels (exactly for the lossless formats; within JPEG's loss; the linear
//! colours for OpenEXR, which quantise to the PNG's bytes).

mod common;

use std::path::Path;
use std::process::Command;

fn render(scene: &str, out: &Path) {
    let o = Command::new(env!("CARGO_BIN_EXE_ronray"))
        .args(["render", scene, "-o", out.to_str().unwrap(), "--quiet"])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{}: {}",
        out.display(),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Stage 5 has Phong shading (smooth gradients) and hard edges; stage 3 a checkerboard.
const SCENES: [&str; 2] = [
    "scenes/stages/stage5-phong.ron",
    "scenes/stages/stage3-checkerboard.ron",
];

#[test]
fn lossless_formats_read_back_to_the_png_pixels() {
    let dir = common::scratch("formats", "lossless");
    for scene in SCENES {
        let png = dir.join("a.png");
        render(scene, &png);
        let reference = image::open(&png).unwrap().to_rgb8();
        for ext in ["bmp", "tif", "tiff", "PNG"] {
            let out = dir.join(format!("a.{ext}"));
            render(scene, &out);
            let format = image::ImageFormat::from_path(&out).unwrap();
            let bytes = std::fs::read(&out).unwrap();
            assert_eq!(
                image::guess_format(&bytes).unwrap(),
                format,
                "{scene}: {ext} holds another format"
            );
            let back = image::load_from_memory(&bytes).unwrap().to_rgb8();
            assert_eq!(back.dimensions(), reference.dimensions(), "{scene}: {ext}");
            assert!(
                back == reference,
                "{scene}: {ext} pixels differ from the PNG's"
            );
        }
    }
}

#[test]
fn jpeg_reads_back_close_to_the_png() {
    let dir = common::scratch("formats", "jpeg");
    for scene in SCENES {
        let png = dir.join("a.png");
        render(scene, &png);
        let reference = image::open(&png).unwrap().to_rgb8();
        for ext in ["jpg", "jpeg"] {
            let out = dir.join(format!("a.{ext}"));
            render(scene, &out);
            let bytes = std::fs::read(&out).unwrap();
            assert_eq!(
                image::guess_format(&bytes).unwrap(),
                image::ImageFormat::Jpeg
            );
            let back = image::load_from_memory(&bytes).unwrap().to_rgb8();
            assert_eq!(back.dimensions(), reference.dimensions());
            let total: u64 = back
                .as_raw()
                .iter()
                .zip(reference.as_raw())
                .map(|(a, b)| u64::from(a.abs_diff(*b)))
                .sum();
            let mean = total as f64 / back.as_raw().len() as f64;
            // Quality 95: on these scenes about one step of 255 on average (the
            // checkerboard's edges cost the most); a wrong channel order or a
            // half-written file is far above.
            assert!(mean < 3.0, "{scene}: {ext} mean difference {mean}");
            assert!(
                mean > 0.0,
                "{scene}: a JPEG identical to the PNG is suspicious"
            );
        }
    }
}

#[test]
fn exr_holds_the_linear_colours_before_quantising() {
    let dir = common::scratch("formats", "exr");
    for scene in SCENES {
        let png = dir.join("a.png");
        render(scene, &png);
        let reference = image::open(&png).unwrap().to_rgb8();
        let exr = dir.join("a.exr");
        render(scene, &exr);
        let bytes = std::fs::read(&exr).unwrap();
        assert_eq!(
            image::guess_format(&bytes).unwrap(),
            image::ImageFormat::OpenExr
        );
        let back = image::load_from_memory(&bytes).unwrap();
        assert!(
            matches!(
                back,
                image::DynamicImage::ImageRgb32F(_) | image::DynamicImage::ImageRgba32F(_)
            ),
            "{scene}: not float pixels"
        );
        let back = back.to_rgb32f();
        assert_eq!(back.dimensions(), reference.dimensions());
        let mut fractional = 0usize;
        for (f, b) in back.as_raw().iter().zip(reference.as_raw()) {
            assert!((0.0..=1.0).contains(f), "{scene}: {f} outside [0, 1]");
            // The scenes use the original's transfer, floor(c * 255): the PNG's byte is
            // the float quantised.
            assert_eq!((f * 255.0).floor() as u8, *b, "{scene}: {f} vs {b}");
            if (f * 255.0).fract() != 0.0 {
                fractional += 1;
            }
        }
        // Linear floats, not bytes divided by 255: most shaded values fall between steps.
        assert!(
            fractional > back.as_raw().len() / 10,
            "{scene}: {fractional}"
        );
    }
}

/// The PNG encoded while rendering (`RenderOptions::stream_png`, which `ronray render`
/// asks for when it writes a PNG) is byte for byte the PNG of the finished image, on
/// any number of threads and for a region of the image, on scenes of several sizes
/// (odd widths and heights among them; rows of one pixel; blocks of many short rows).
#[test]
fn the_png_encoded_while_rendering_is_the_finished_images() {
    use ronray::accel::{Accel, SplitMethod};
    use ronray::render::{Region, RenderOptions, render_region};
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let path = Path::new("x.png");
    for (scene, size) in [
        ("scenes/stages/stage5-phong.ron", None),
        ("scenes/stages/stage3-checkerboard.ron", Some((97, 61))),
        ("scenes/stages/stage3-checkerboard.ron", Some((1, 700))),
        ("scenes/stages/stage5-phong.ron", Some((1500, 3))),
    ] {
        let mut scene = ronray::scene::load(&root.join(scene))
            .unwrap_or_else(|e| panic!("{scene}: {e:?}"))
            .scene;
        if let Some((w, h)) = size {
            scene.image.width = w;
            scene.image.height = h;
        }
        let (w, h) = (scene.image.width, scene.image.height);
        let accel = Accel::build(&mut scene.objects, SplitMethod::default());
        let regions = [
            Region::full(w, h),
            Region {
                x0: w / 3,
                y0: h / 4,
                x1: w - w / 5,
                y1: h - h / 3,
            },
        ];
        for region in regions {
            for threads in [1, 2, 3] {
                let options = RenderOptions {
                    threads: Some(threads),
                    stream_png: true,
                    ..RenderOptions::default()
                };
                let r = render_region(&scene, &accel, &options, region).unwrap();
                let expect = r.image.to_png(path).unwrap();
                assert!(
                    r.png.as_deref() == Some(expect.as_slice()),
                    "{w} x {h}, {region:?}, {threads} threads"
                );
            }
        }
        // Without being asked for, no PNG is made.
        let r = render_region(&scene, &accel, &RenderOptions::default(), regions[0]).unwrap();
        assert!(r.png.is_none());
    }
}

//! The reference scene reproduces the original's reference image (contracts.md, "The
//! reference scene", and issue 2's thresholds).

use ronray::accel::{Accel, SplitMethod};
use ronray::render::compare::{compare, read_mask, read_rgb};
use ronray::render::{RenderOptions, render};
use std::path::Path;

fn render_demo(method: SplitMethod) -> ronray::render::RgbImage {
    let mut scene = ronray::scene::load(Path::new("scenes/demo.ron"))
        .expect("the demo scene loads")
        .scene;
    let accel = Accel::build(&mut scene.objects, method);
    render(&scene, &accel, &RenderOptions::default())
        .expect("renders")
        .image
}

#[test]
fn demo_matches_the_reference_image() {
    let ours = render_demo(SplitMethod::Spec);
    let reference = read_rgb(Path::new("tests/data/demo-reference-640x480.png")).unwrap();
    let mask = read_mask(Path::new("tests/data/demo-tie-mask.png")).unwrap();
    let outside = compare(&ours, &reference, Some(&mask), 16).unwrap();
    let whole = compare(&ours, &reference, None, 16).unwrap();
    eprintln!("outside the tie mask: {outside:?}");
    eprintln!("whole image: {whole:?}");
    assert!(
        outside.mean_abs <= 0.6,
        "mean outside the mask {} > 0.6/255",
        outside.mean_abs
    );
    assert!(
        outside.pixels_over <= 30,
        "{} pixels off by more than 16 outside the mask",
        outside.pixels_over
    );
    assert!(
        whole.mean_abs <= 1.0,
        "mean over the whole image {} > 1.0/255",
        whole.mean_abs
    );
}

#[test]
fn demo_sample_pixels_of_the_spec() {
    let img = render_demo(SplitMethod::Spec);
    let near = |p: [u8; 3], q: [u8; 3]| p.iter().zip(q).all(|(a, b)| a.abs_diff(b) <= 8);
    assert!(
        near(img.get(320, 240), [255, 255, 0]),
        "{:?}",
        img.get(320, 240)
    );
    assert!(
        near(img.get(100, 120), [13, 226, 13]),
        "{:?}",
        img.get(100, 120)
    );
    assert!(
        near(img.get(20, 300), [255, 255, 255]),
        "{:?}",
        img.get(20, 300)
    );
    assert!(
        near(img.get(320, 400), [0, 0, 0]),
        "{:?}",
        img.get(320, 400)
    );
}

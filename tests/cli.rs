//! The `ronray` binary: commands, exit codes, determinism and atomic output.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn ronray(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ronray"))
        .args(args)
        .output()
        .expect("ronray runs")
}

#[test]
fn same_bytes_whatever_the_thread_count() {
    let dir = common::scratch("cli", "threads");
    let mut images = Vec::new();
    for threads in ["1", "2", "3"] {
        let out = dir.join(format!("demo-{threads}.png"));
        let o = ronray(&[
            "render",
            "scenes/demo.ron",
            "-o",
            out.to_str().unwrap(),
            "--threads",
            threads,
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        images.push(std::fs::read(&out).unwrap());
    }
    let env_out = dir.join("demo-env.png");
    let o = Command::new(env!("CARGO_BIN_EXE_ronray"))
        .args(["render", "scenes/demo.ron", "-o", env_out.to_str().unwrap()])
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .unwrap();
    assert!(o.status.success());
    images.push(std::fs::read(&env_out).unwrap());
    assert!(
        images.windows(2).all(|w| w[0] == w[1]),
        "renders differ between thread counts"
    );
    // The file, encoded while the image rendered, is the PNG encoder's own file of its
    // pixels (`RgbImage::to_png`, which encodes a finished image).
    let decoded = image::load_from_memory(&images[0]).unwrap().to_rgb8();
    let finished = ronray::render::RgbImage {
        width: decoded.width(),
        height: decoded.height(),
        pixels: decoded.into_raw(),
    };
    assert!(
        finished.to_png(Path::new("demo.png")).unwrap() == images[0],
        "the file is not the PNG encoder's"
    );
}

#[test]
fn stats_report_rays_bvh_and_phases() {
    let dir = common::scratch("cli", "stats");
    let out = dir.join("s.png");
    let json = dir.join("s.json");
    let o = ronray(&[
        "render",
        "scenes/stages/stage6-pyramid.ron",
        "-o",
        out.to_str().unwrap(),
        "--stats",
        "--stats-json",
        json.to_str().unwrap(),
        "--threads",
        "2",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).unwrap();
    for word in [
        "primary",
        "shadow",
        "inner nodes",
        "leaves",
        "depth",
        "largest leaf",
        "load",
        "build",
        "render",
        "write",
    ] {
        assert!(
            text.contains(word),
            "--stats output lacks `{word}`:\n{text}"
        );
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    // 320 x 240 pixels, 2 x 2 samples each.
    assert_eq!(v["rays"]["primary"], 320 * 240 * 4);
    assert!(v["rays"]["shadow"].as_u64().unwrap() > 0);
    assert_eq!(v["threads"], 2);
    for phase in ["load_s", "build_s", "render_s", "write_s"] {
        assert!(v["time"][phase].as_f64().unwrap() >= 0.0);
    }
    assert_eq!(v["bvh"]["meshes"][0][1]["items"], 6);
}

#[test]
fn a_scene_without_lights_casts_no_shadow_rays() {
    let dir = common::scratch("cli", "lean");
    let json = dir.join("s.json");
    let o = ronray(&[
        "render",
        "scenes/stages/stage4-spheres.ron",
        "-o",
        dir.join("s.png").to_str().unwrap(),
        "--stats-json",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["rays"]["shadow"], 0);
}

#[test]
fn invalid_scene_renders_nothing_and_exits_1() {
    let dir = common::scratch("cli", "invalid");
    let scene = dir.join("bad.ron");
    std::fs::write(
        &scene,
        std::fs::read_to_string("scenes/stages/stage1-triangle.ron")
            .unwrap()
            .replace("width: 320", "width: 0"),
    )
    .unwrap();
    let out = dir.join("out.png");
    std::fs::write(&out, b"previous image").unwrap();
    let o = ronray(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("image.width") && err.contains("bad.ron:"),
        "{err}"
    );
    assert_eq!(
        std::fs::read(&out).unwrap(),
        b"previous image",
        "a failed render must not touch the output"
    );
    assert_eq!(common::files_in(&dir), vec!["bad.ron", "out.png"]);
}

#[test]
fn unwritable_output_exits_2_and_leaves_no_file() {
    let dir = common::scratch("cli", "unwritable");
    let out = dir.join("no-such-folder").join("x.png");
    let o = ronray(&[
        "render",
        "scenes/stages/stage1-triangle.ron",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot write"));
    assert!(common::files_in(&dir).is_empty());
    let o = ronray(&[
        "render",
        "scenes/stages/stage1-triangle.ron",
        "-o",
        dir.join("x.gif").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("unknown image format `.gif`")
            && err.contains(".png, .jpg, .jpeg, .bmp, .tif, .tiff, .exr"),
        "{err}"
    );
    assert!(common::files_in(&dir).is_empty());
}

/// A scene that is invalid: an output problem must be reported before the scene is read.
const INVALID: &str = "Scene(camera: (position: (0, 0, 0)), image: (width: 0, height: 1))";

#[test]
fn outputs_are_checked_before_the_scene_is_read_or_rendered() {
    let dir = common::scratch("cli", "preflight");
    let scene = dir.join("bad.ron");
    std::fs::write(&scene, INVALID).unwrap();
    // A missing folder, an unknown extension: exit 2 with the output's problem, and not a
    // word about the (also broken) scene, which was never read.
    for (out, expect) in [
        (dir.join("missing").join("x.png"), "does not exist"),
        (dir.join("x.webp"), "unknown image format `.webp`"),
        (dir.join("x"), "no extension"),
        (dir.clone(), "no extension"),
    ] {
        let o = ronray(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{}: {err}", out.display());
        assert!(err.contains(expect), "{}: {err}", out.display());
        assert!(!err.contains("image.width"), "the scene was read: {err}");
    }
    // A bad --stats-json folder on a valid scene: exit 2 and no image either.
    let png = dir.join("ok.png");
    let o = ronray(&[
        "render",
        "scenes/stages/stage1-triangle.ron",
        "-o",
        png.to_str().unwrap(),
        "--stats-json",
        dir.join("nope").join("s.json").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("does not exist"));
    // The image and the statistics in one file.
    let o = ronray(&[
        "render",
        "scenes/stages/stage1-triangle.ron",
        "-o",
        png.to_str().unwrap(),
        "--stats-json",
        png.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("one file"));
    assert_eq!(common::files_in(&dir), vec!["bad.ron"]);
}

#[test]
fn a_render_says_what_it_wrote_unless_quiet() {
    let dir = common::scratch("cli", "summary");
    let out = dir.join("s.png");
    let o = ronray(&[
        "render",
        "scenes/stages/stage4-spheres.ron",
        "-o",
        out.to_str().unwrap(),
        "--progress",
        "never",
    ]);
    assert!(o.status.success());
    let err = String::from_utf8(o.stderr).unwrap();
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "{err}");
    let line = lines[0];
    assert!(
        line.starts_with(&format!(
            "wrote {}: 320 x 240, 2 x 2 samples, ",
            out.display()
        )),
        "{line}"
    );
    // 320 x 240 pixels, 4 samples each, no lights so no shadow rays.
    assert!(
        line.contains(" 307200 rays (307200 primary), ") && line.ends_with(" s"),
        "{line}"
    );
    assert!(o.stdout.is_empty());
    let o = ronray(&[
        "render",
        "scenes/stages/stage4-spheres.ron",
        "-o",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success());
    assert!(
        o.stderr.is_empty() && o.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn without_an_output_the_image_goes_next_to_the_scene() {
    let dir = common::scratch("cli", "default-output");
    let scene = dir.join("my scene.ron");
    std::fs::copy("scenes/stages/stage1-triangle.ron", &scene).unwrap();
    let o = ronray(&["render", scene.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(common::files_in(&dir), vec!["my scene.png", "my scene.ron"]);
    let img = image::open(dir.join("my scene.png")).unwrap();
    assert_eq!((img.width(), img.height()), (320, 240));
    assert!(String::from_utf8_lossy(&o.stderr).contains("my scene.png"));
}

#[test]
fn progress_always_shows_off_a_terminal() {
    let dir = common::scratch("cli", "progress");
    let out = dir.join("p.png");
    let o = ronray(&[
        "render",
        "scenes/stages/stage1-triangle.ron",
        "-o",
        out.to_str().unwrap(),
        "--progress",
        "always",
        "--quiet",
    ]);
    assert!(o.status.success());
    let err = String::from_utf8(o.stderr).unwrap();
    let lines: Vec<&str> = err.lines().collect();
    // A line at every tenth of the 240 rows; they arrive from several threads, so their
    // order may vary, but each tenth appears once.
    assert_eq!(lines.len(), 10, "{err}");
    for p in (10..=100).step_by(10) {
        let expect = format!("rendering: {p}% ({} of 240 rows)", p * 240 / 100);
        assert!(lines.contains(&expect.as_str()), "no `{expect}` in:\n{err}");
    }
    // `auto` off a terminal and `never` show nothing.
    for when in ["auto", "never"] {
        let o = ronray(&[
            "render",
            "scenes/stages/stage1-triangle.ron",
            "-o",
            out.to_str().unwrap(),
            "--progress",
            when,
            "--quiet",
        ]);
        assert!(o.status.success() && o.stderr.is_empty(), "{when}");
    }
}

#[test]
fn ctrl_c_during_a_render_leaves_no_file() {
    let dir = common::scratch("cli", "interrupt");
    let scene = dir.join("big.ron");
    // Large enough to take seconds on a loaded machine (2000 x 2000, 16 samples a pixel).
    std::fs::write(
        &scene,
        std::fs::read_to_string("scenes/stages/stage5-phong.ron")
            .unwrap()
            .replace(
                "width: 320, height: 240, samples: 2",
                "width: 2000, height: 2000, samples: 4",
            ),
    )
    .unwrap();
    let out = dir.join("big.png");
    let child = Command::new(env!("CARGO_BIN_EXE_ronray"))
        .args([
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(400));
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let o = child.wait_with_output().unwrap();
    // If the render finished before the signal (an unloaded fast machine), the image is
    // whole; either way there is no temporary file.
    let files = common::files_in(&dir);
    if o.status.code() == Some(130) {
        assert_eq!(files, vec!["big.ron"]);
        assert!(String::from_utf8_lossy(&o.stderr).contains("interrupted"));
    } else {
        assert!(o.status.success(), "{:?}", o.status);
        assert_eq!(files, vec!["big.png", "big.ron"]);
    }
}

#[test]
fn validate_exit_codes() {
    let o = ronray(&[
        "validate",
        "scenes/demo.ron",
        "scenes/stages/stage6-pyramid.ron",
    ]);
    assert_eq!(o.status.code(), Some(0));
    // A line per valid scene, counting what it holds.
    assert_eq!(
        String::from_utf8_lossy(&o.stdout),
        "ok: scenes/demo.ron: 640 x 480, 2 x 2 samples; 1 light; 5 objects (1 plane, 2 \
         spheres, 1 triangle, 1 mesh of 4968 triangles); 1 imported file\n\
         ok: scenes/stages/stage6-pyramid.ron: 320 x 240, 2 x 2 samples; 1 light; 5 objects \
         (1 plane, 2 spheres, 1 triangle, 1 mesh of 6 triangles); 1 imported file\n"
    );
    let dir = common::scratch("cli", "validate");
    let bad = dir.join("bad.ron");
    std::fs::write(
        &bad,
        "Scene(camera: (position: (0, 0, 0)), image: (width: 1, height: 1))",
    )
    .unwrap();
    let o = ronray(&["validate", "scenes/demo.ron", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stdout).contains("bad.ron:1:"));
    let o = ronray(&["validate", dir.join("missing.ron").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stdout).contains("missing.ron"));
    let o = ronray(&["validate"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn every_shipped_scene_is_valid_without_warnings() {
    let mut scenes = Vec::new();
    let mut stack = vec![PathBuf::from("scenes")];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                // Benchmark scenes need generated models that a fresh clone lacks.
                if p.file_name().is_some_and(|n| n != "bench") {
                    stack.push(p);
                }
            } else if p.extension().is_some_and(|x| x == "ron") {
                scenes.push(p);
            }
        }
    }
    assert!(scenes.len() >= 7);
    for s in scenes {
        let o = ronray(&["validate", s.to_str().unwrap()]);
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success() && text.starts_with("ok: ") && text.lines().count() == 1,
            "{}: {}",
            s.display(),
            text
        );
    }
}

#[test]
fn schema_command_prints_the_committed_schema() {
    let o = ronray(&["schema"]);
    assert!(o.status.success());
    assert_eq!(
        String::from_utf8(o.stdout).unwrap(),
        std::fs::read_to_string("schema/scene.schema.json").unwrap()
    );
}

#[test]
fn help_documents_the_exit_codes() {
    let o = ronray(&["--help"]);
    assert!(o.status.success());
    let help = String::from_utf8(o.stdout).unwrap();
    assert!(help.contains("Exit codes"), "{help}");
}

/// A tiny scene (a sphere in front of the camera), written to `dir`.
fn tiny_scene(dir: &Path, name: &str, color: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(
        &path,
        format!(
            "Scene(camera: (position: (0, 0, -5), look_at: (0, 0, 0), up: (0, 1, 0), \
             distance: 1, width: 1, height: 1), image: (width: 8, height: 6), \
             objects: [Sphere(center: (0, 0, 0), radius: 1, shader: SingleColor({color}))])"
        ),
    )
    .unwrap();
    path
}

#[test]
fn compare_exit_codes() {
    let dir = common::scratch("cli", "compare");
    let (white, red) = (
        tiny_scene(&dir, "white.ron", "(1, 1, 1)"),
        tiny_scene(&dir, "red.ron", "(1, 0, 0)"),
    );
    let (a, b) = (dir.join("a.png"), dir.join("b.png"));
    for (scene, out) in [(&white, &a), (&red, &b)] {
        let o = ronray(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(0), "{o:?}");
    }
    let (a, b) = (a.to_str().unwrap(), b.to_str().unwrap());
    // No limit given: 0, even for different images; a limit they keep: 0.
    assert_eq!(ronray(&["compare", a, b]).status.code(), Some(0));
    assert_eq!(
        ronray(&["compare", a, a, "--max-diff", "0"]).status.code(),
        Some(0)
    );
    // A limit broken: 1, with the broken limit named on stdout.
    let o = ronray(&["compare", a, b, "--max-diff", "0"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("broken"),
        "{o:?}"
    );
    // A file that cannot be read, a usage error: 2.
    let missing = dir.join("missing.png");
    assert_eq!(
        ronray(&["compare", a, missing.to_str().unwrap()])
            .status
            .code(),
        Some(2)
    );
    assert_eq!(ronray(&["compare", a]).status.code(), Some(2));
}

#[test]
fn bench_exit_codes() {
    let dir = common::scratch("cli", "bench");
    let scene = tiny_scene(&dir, "tiny.ron", "(1, 1, 1)");
    let scene = scene.to_str().unwrap();
    let json = dir.join("bench.json");
    let o = ronray(&[
        "bench",
        scene,
        "--runs",
        "1",
        "--threads",
        "1",
        "--ray-scene",
        scene,
        "--json",
        json.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{o:?}");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("tiny") && stdout.contains("ray casting"),
        "{stdout}"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["scenes"].as_array().map(Vec::len), Some(1));
    // A scene that does not load: 2, with the error on stderr.
    let missing = dir.join("missing.ron");
    let o = ronray(&[
        "bench",
        missing.to_str().unwrap(),
        "--runs",
        "1",
        "--no-rays",
    ]);
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("missing.ron"), "{stderr}");
    // One `error:` of bench's own; the child's report is quoted, indented.
    assert_eq!(
        stderr.lines().filter(|l| l.contains("error:")).count(),
        1,
        "{stderr}"
    );
    // A failed scene does not stop the others: the good one is still timed.
    let o = ronray(&[
        "bench",
        missing.to_str().unwrap(),
        scene,
        "--runs",
        "1",
        "--no-rays",
    ]);
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    assert!(String::from_utf8_lossy(&o.stdout).contains("tiny"), "{o:?}");
    // `--runs 0` would time nothing: a usage error.
    assert_eq!(
        ronray(&["bench", scene, "--runs", "0"]).status.code(),
        Some(2)
    );
    // A usage error: 2.
    assert_eq!(
        ronray(&["bench", "--rays-only", "--no-rays"]).status.code(),
        Some(2)
    );
}

/// Issue 10: the scene that panicked 17 render threads (exit 101) renders with exit 0,
/// nothing on standard error, and the PNG written; `--space world` renders it too.
#[test]
fn far_camera_scene_renders_with_exit_0() {
    let dir = common::scratch("cli", "issue-10");
    let cube = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/cube.obj");
    let scene = dir.join("far.ron");
    std::fs::write(
        &scene,
        format!(
            r#"Scene(
    camera: (position: (0, 3e7, -8e7), look_at: (0, 1e7, 0), up: (0, 1, 0),
             distance: 2, width: 1.6, height: 1.2),
    image: (width: 32, height: 24, samples: 2),
    objects: [ Mesh(file: {cube:?}, scale: 5e6, offset: (0, 0, 0), shader: SingleColor((1, 1, 1))) ],
)"#
        ),
    )
    .unwrap();
    for space in ["camera", "world"] {
        let out = dir.join(format!("far-{space}.png"));
        let o = ronray(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--space",
            space,
            "--progress",
            "never",
            // No summary line: standard error must hold nothing else (no warning).
            "--quiet",
        ]);
        assert_eq!(
            o.status.code(),
            Some(0),
            "--space {space}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(
            o.stderr.is_empty(),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(out.is_file());
    }
}

#[test]
fn tiles_are_png_whatever_the_whole_image_may_be() {
    let dir = common::scratch("cli", "tile-format");
    let o = ronray(&[
        "render",
        "scenes/stages/stage1-triangle.ron",
        "-o",
        dir.join("part.jpg").to_str().unwrap(),
        "--tile",
        "1/2",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("a tile or region is written as PNG"), "{err}");
    assert!(common::files_in(&dir).is_empty());
}

//! Rendering beyond one process: `render --tile/--region`, `ronray assemble`, and the
//! farm's guards (`--allow-dir`, `--max-pixels`, `--max-rays`, `--max-triangles`).

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn ronray(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ronray"))
        .args(args)
        .output()
        .expect("ronray runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn ok(o: &Output) {
    assert!(o.status.success(), "ronray failed: {}", stderr(o));
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A scene of every kind of object, an odd image size and 3 x 3 samples, importing a mesh
/// and a sphere list from `dir/models`; `mesh` is the mesh's `file` as written.
fn scene_text(width: u32, height: u32, mesh: &str) -> String {
    format!(
        r#"Scene(
    camera: (position: (0, 4, -10), look_at: (0, 0, 0), up: (0, 5, 0), distance: 3, width: 4, height: 3),
    image: (width: {width}, height: {height}, samples: 3),
    background: (0.1, 0.1, 0.2),
    lights: [Point(position: (-10, 10, -10), color: (1, 1, 1))],
    shaders: {{
        "white": SingleColor((1, 1, 1)),
        "black": SingleColor((0, 0, 0)),
        "floor": Checkerboard(even: "black", odd: "white", scale: 2),
        "green": Phong(inner: SingleColor((0, 1, 0)), ambient: (0.05, 0.05, 0.05), diffuse: 1.0, specular: 0.5, shininess: 50),
    }},
    objects: [
        Triangle(a: (-3, 0.5, -1.5), b: (-1, 2.5, -1.5), c: (1, 0.5, -1.5), shader: "white"),
        Plane(normal: (0, 1, 0), point: (0, 0, 0), shader: "floor"),
        Sphere(center: (0, 1, 0), radius: 1, shader: "green"),
        Mesh(file: "{mesh}", scale: 25, offset: (-3, 0, 0), shader: "green"),
        Spheres(file: "models/balls.txt", shaders: ["green", "white"]),
    ],
)
"#
    )
}

/// Writes the scene and its imports into `dir`; returns the scene's path.
fn write_scene(dir: &Path, width: u32, height: u32) -> PathBuf {
    std::fs::create_dir_all(dir.join("models")).unwrap();
    std::fs::copy("models/bunny.obj", dir.join("models/bunny.obj")).unwrap();
    std::fs::write(
        dir.join("models/balls.txt"),
        "2 0.5 1 0.5 0\n-1 0.3 -2 0.3 1\n",
    )
    .unwrap();
    let path = dir.join("scene.ron");
    std::fs::write(&path, scene_text(width, height, "models/bunny.obj")).unwrap();
    path
}

fn render(scene: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["render", s(scene), "-o", s(out), "--threads", "2"];
    args.extend_from_slice(extra);
    ronray(&args)
}

fn assemble(out: &Path, parts: &[PathBuf]) -> Output {
    let mut args = vec!["assemble".to_string(), s(out).to_string()];
    args.extend(parts.iter().map(|p| s(p).to_string()));
    Command::new(env!("CARGO_BIN_EXE_ronray"))
        .args(&args)
        .output()
        .unwrap()
}

fn tiles(scene: &Path, dir: &Path, n: u32, extra: &[&str]) -> Vec<PathBuf> {
    (0..n)
        .map(|k| {
            let part = dir.join(format!("tile-{k}-of-{n}.png"));
            let spec = format!("{k}/{n}");
            let mut args = vec!["--tile", spec.as_str()];
            args.extend_from_slice(extra);
            ok(&render(scene, &part, &args));
            assert!(part.with_extension("png.json").exists(), "no sidecar");
            part
        })
        .collect()
}

#[test]
fn tiles_and_regions_assemble_to_the_single_render_byte_for_byte() {
    let dir = common::scratch("tile", "equal");
    let scene = write_scene(&dir, 61, 47);
    let full = dir.join("full.png");
    ok(&render(&scene, &full, &[]));
    let full_bytes = std::fs::read(&full).unwrap();
    for n in [1, 2, 3, 7] {
        let parts = tiles(&scene, &dir, n, &[]);
        // Parts are listed in any order.
        let mut shuffled = parts.clone();
        shuffled.reverse();
        let out = dir.join(format!("assembled-{n}.png"));
        ok(&assemble(&out, &shuffled));
        assert!(
            std::fs::read(&out).unwrap() == full_bytes,
            "{n} tiles assemble to other bytes than the single render"
        );
    }
    // Regions in an uneven 3 x 2 grid, named by their sidecars.
    let cuts_x = [0, 1, 30, 61];
    let cuts_y = [0, 46, 47];
    let mut parts = Vec::new();
    for (i, xs) in cuts_x.windows(2).enumerate() {
        for (j, ys) in cuts_y.windows(2).enumerate() {
            let part = dir.join(format!("region-{i}-{j}.png"));
            let region = format!("{},{},{},{}", xs[0], ys[0], xs[1], ys[1]);
            ok(&render(&scene, &part, &["--region", &region]));
            parts.push(part.with_extension("png.json"));
        }
    }
    let out = dir.join("assembled-regions.png");
    ok(&assemble(&out, &parts));
    assert!(std::fs::read(&out).unwrap() == full_bytes);
}

#[test]
fn assemble_refuses_foreign_missing_duplicate_and_stale_parts() {
    let dir = common::scratch("tile", "refuse");
    let a = dir.join("a");
    let scene = write_scene(&a, 40, 30);
    let parts = tiles(&scene, &a, 3, &[]);
    let out = dir.join("out.png");

    // A tile of another scene: the same scene file, but its imported mesh differs.
    let b = dir.join("b");
    let other = write_scene(&b, 40, 30);
    let obj = std::fs::read_to_string(b.join("models/bunny.obj")).unwrap();
    std::fs::write(b.join("models/bunny.obj"), obj.replacen("v ", "v  ", 1)).unwrap();
    let foreign = b.join("foreign.png");
    ok(&render(&other, &foreign, &["--tile", "1/3"]));
    let o = assemble(&out, &[parts[0].clone(), foreign.clone(), parts[2].clone()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains(&format!("part {} is foreign", s(&foreign))),
        "{e}"
    );
    assert!(e.contains("another scene"), "{e}");
    assert!(!out.exists(), "assemble wrote an image from a foreign part");

    // A tile of other settings.
    let naive = a.join("naive.png");
    ok(&render(
        &scene,
        &naive,
        &["--tile", "1/3", "--numerics", "naive"],
    ));
    let o = assemble(&out, &[parts[0].clone(), naive.clone(), parts[2].clone()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("numerics naive (not robust)"),
        "{}",
        stderr(&o)
    );

    // A missing tile is named with its rows.
    let o = assemble(&out, &[parts[0].clone(), parts[2].clone()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("tile 1/3 (rows 10..20) is missing"),
        "{}",
        stderr(&o)
    );
    // A missing region is located.
    let r = a.join("r.png");
    ok(&render(&scene, &r, &["--region", "0,0,40,29"]));
    let o = assemble(&out, std::slice::from_ref(&r));
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains(
            "40 of the 40 x 30 image's pixels are in no part, the first at column 0, row 29"
        ),
        "{}",
        stderr(&o)
    );

    // A duplicate under another name, and the same file twice.
    let copy = a.join("copy.png");
    std::fs::copy(&parts[1], &copy).unwrap();
    std::fs::copy(
        parts[1].with_extension("png.json"),
        copy.with_extension("png.json"),
    )
    .unwrap();
    let mut with_copy = parts.clone();
    with_copy.push(copy.clone());
    let o = assemble(&out, &with_copy);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.contains("duplicates part"), "{e}");
    assert!(e.contains(s(&copy)) && e.contains(s(&parts[1])), "{e}");
    let mut twice = parts.clone();
    twice.push(parts[0].clone());
    let o = assemble(&out, &twice);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("is given twice"), "{}", stderr(&o));
    // Overlapping regions.
    let o = assemble(
        &out,
        &[
            parts[0].clone(),
            parts[1].clone(),
            parts[2].clone(),
            r.clone(),
        ],
    );
    assert!(stderr(&o).contains("overlaps part"), "{}", stderr(&o));

    // A part whose image was replaced after its sidecar was written.
    std::fs::copy(&parts[0], &parts[2]).unwrap();
    let o = assemble(&out, &parts);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("does not match its sidecar"),
        "{}",
        stderr(&o)
    );

    // A missing sidecar is a read error (exit 2) naming the file.
    std::fs::remove_file(parts[0].with_extension("png.json")).unwrap();
    let o = assemble(&out, &parts);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains(s(&parts[0])), "{}", stderr(&o));

    // A part that does not exist at all is named as such, not as a missing sidecar.
    let nowhere = parts[1].with_file_name("no-such-part.png");
    let o = assemble(&out, &[parts[1].clone(), nowhere.clone()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains(&format!("part {} does not exist", s(&nowhere))),
        "{}",
        stderr(&o)
    );

    // A forgotten output would overwrite a part: refused.
    let o = assemble(&parts[1], &[parts[2].clone()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("it is a part, not an output"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists());
}

/// A whole render over an old part removes the part's sidecar (it described a picture
/// that is gone), but not a `.json` of someone else's; a part whose sidecar cannot be
/// written is removed with it, so a failed task leaves nothing behind.
#[test]
fn sidecars_never_outlive_or_go_missing_from_their_part() {
    let dir = common::scratch("tile", "sidecar-life");
    let scene = write_scene(&dir, 31, 17);
    let out = dir.join("x.png");
    let side = dir.join("x.png.json");
    ok(&render(&scene, &out, &["--tile", "0/2"]));
    assert!(side.exists());
    ok(&render(&scene, &out, &[]));
    assert!(
        out.exists() && !side.exists(),
        "the old part's sidecar stayed"
    );
    std::fs::write(&side, "{\"mine\": true}\n").unwrap();
    ok(&render(&scene, &out, &[]));
    assert!(side.exists(), "a .json ronray did not write was removed");
    std::fs::remove_file(&side).unwrap();

    let part = dir.join("y.png");
    std::fs::create_dir_all(dir.join("y.png.json")).unwrap();
    let o = render(&scene, &part, &["--tile", "1/2"]);
    assert!(!o.status.success(), "{o:?}");
    assert!(stderr(&o).contains("y.png.json"), "{}", stderr(&o));
    assert!(!part.exists(), "a part without its sidecar was left");
}

#[test]
fn tiles_and_regions_must_fit_the_image() {
    let dir = common::scratch("tile", "fit");
    let scene = write_scene(&dir, 20, 5);
    let part = dir.join("p.png");
    let o = render(&scene, &part, &["--tile", "0/6"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("at most 5 tiles"), "{}", stderr(&o));
    let o = render(&scene, &part, &["--region", "0,0,21,5"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("outside the 20 x 5 image"),
        "{}",
        stderr(&o)
    );
    for bad in [
        ["--tile", "3/3"],
        ["--region", "5,0,5,1"],
        ["--region", "1,2,3"],
    ] {
        let o = render(&scene, &part, &bad);
        assert_eq!(o.status.code(), Some(2), "{bad:?}");
    }
    let o = render(&scene, &part, &["--tile", "0/2", "--region", "0,0,1,1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!part.exists());
}

/// Runs ronray and kills it if it takes longer than a minute (a read of a FIFO blocks).
fn ronray_within_a_minute(args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_ronray"))
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(60) {
            child.kill().unwrap();
            let _ = child.wait();
            panic!("ronray still running after 60 s: it opened a file it must not read");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

#[test]
fn allow_dir_refuses_parent_paths_absolute_paths_and_links_out() {
    let dir = common::scratch("tile", "allow");
    let jobs = dir.join("jobs");
    let scene = write_scene(&jobs, 16, 12);
    std::fs::copy("models/bunny.obj", dir.join("outside.obj")).unwrap();
    let outside = std::fs::canonicalize(dir.join("outside.obj")).unwrap();
    #[cfg(unix)]
    std::os::unix::fs::symlink(&outside, jobs.join("models/link.obj")).unwrap();
    let out = jobs.join("out.png");

    // Inside: renders as without the flag, with any spelling of the folder.
    let free = jobs.join("free.png");
    ok(&render(&scene, &free, &[]));
    let allowed = format!("{}/../jobs/./", s(&jobs));
    ok(&render(&scene, &out, &["--allow-dir", &allowed]));
    assert!(std::fs::read(&out).unwrap() == std::fs::read(&free).unwrap());
    std::fs::remove_file(&out).unwrap();

    let mut cases = vec![
        ("parent", "../outside.obj".to_string()),
        ("absolute", s(&outside).to_string()),
        ("dotdot-inside-out", "models/../../outside.obj".to_string()),
    ];
    if cfg!(unix) {
        cases.push(("link", "models/link.obj".to_string()));
    }
    for (name, file) in cases {
        let scene = jobs.join(format!("{name}.ron"));
        std::fs::write(&scene, scene_text(16, 12, &file)).unwrap();
        // Without --allow-dir the scene renders.
        ok(&render(&scene, &out, &[]));
        std::fs::remove_file(&out).unwrap();
        let o = render(&scene, &out, &["--allow-dir", s(&jobs), "--color", "never"]);
        assert_eq!(o.status.code(), Some(1), "{name}: {}", stderr(&o));
        let e = stderr(&o);
        // At the scene line that names the file: line 16 is the Mesh.
        assert!(e.contains(&format!("{name}.ron:16:")), "{name}: {e}");
        assert!(
            e.contains("outside the folders the scene may read"),
            "{name}: {e}"
        );
        assert!(e.contains("objects[3].file"), "{name}: {e}");
        assert!(!out.exists(), "{name}: an image was written");
    }

    // Nothing is read once one file is refused: a FIFO among the allowed imports would
    // block the first read of it forever.
    #[cfg(unix)]
    {
        let fifo = jobs.join("models/pipe.txt");
        let made = Command::new("mkfifo").arg(&fifo).status().unwrap();
        assert!(made.success());
        let text =
            scene_text(16, 12, "../outside.obj").replace("models/balls.txt", "models/pipe.txt");
        // The sphere list (the FIFO) comes after the refused mesh; put one before it too.
        let text = text.replace(
            "objects: [",
            "objects: [\n        Spheres(file: \"models/pipe.txt\", shaders: [\"green\"]),",
        );
        let scene = jobs.join("fifo.ron");
        std::fs::write(&scene, text).unwrap();
        let o =
            ronray_within_a_minute(&["render", s(&scene), "-o", s(&out), "--allow-dir", s(&jobs)]);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        assert!(stderr(&o).contains("outside the folders"), "{}", stderr(&o));
    }

    // validate refuses the same scenes with the same error.
    let link = jobs.join("parent.ron");
    let o = ronray(&[
        "validate",
        s(&link),
        "--allow-dir",
        s(&jobs),
        "--color",
        "never",
    ]);
    assert_eq!(o.status.code(), Some(1));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("parent.ron:16:"), "{text}");
    assert!(
        text.contains("outside the folders the scene may read"),
        "{text}"
    );
    ok(&ronray(&["validate", s(&link)]));

    // A folder that does not exist is a usage error.
    let o = render(&scene, &out, &["--allow-dir", s(&dir.join("none"))]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--allow-dir"), "{}", stderr(&o));
}

#[test]
fn caps_refuse_a_scene_before_rendering() {
    let dir = common::scratch("tile", "caps");
    let scene = write_scene(&dir, 30, 20);
    let out = dir.join("out.png");
    let triangles = 1 + std::fs::read_to_string("models/bunny.obj")
        .unwrap()
        .lines()
        .filter(|l| l.starts_with("f "))
        .count() as u64;
    let refuse = |flag: &str, n: u64, words: &str| {
        let o = render(&scene, &out, &[flag, &n.to_string()]);
        assert_eq!(o.status.code(), Some(1), "{flag} {n}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains(words), "{flag} {n}: {e}");
        assert!(e.contains("nothing was rendered"), "{e}");
        assert!(!out.exists());
    };
    refuse(
        "--max-pixels",
        599,
        "the render has 600 pixels, more than --max-pixels 599",
    );
    refuse(
        "--max-rays",
        5399,
        "casts 5400 camera rays (600 pixels x 3 x 3 samples), more than --max-rays 5399",
    );
    refuse(
        "--max-triangles",
        triangles - 1,
        &format!("the scene has {triangles} triangles"),
    );
    let n = |v: u64| v.to_string();
    let (p, r, t) = (n(600), n(5400), n(triangles));
    ok(&render(
        &scene,
        &out,
        &["--max-pixels", &p, "--max-rays", &r, "--max-triangles", &t],
    ));
    // With a tile, the caps count the tile's pixels.
    let part = dir.join("part.png");
    ok(&render(
        &scene,
        &part,
        &["--tile", "0/2", "--max-pixels", "300"],
    ));
    let o = render(&scene, &part, &["--tile", "0/3", "--max-rays", "10"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("(180 pixels x 3 x 3 samples)"),
        "{}",
        stderr(&o)
    );
}

/// A part's summary line and `--stats` name the part and the full image it belongs to, not
/// the full image alone; adaptive sampling names its finest grid.
#[test]
fn a_part_and_adaptive_sampling_say_what_was_rendered() {
    let dir = common::scratch("tile", "summary");
    let scene = write_scene(&dir, 41, 31);
    let part = dir.join("part.png");
    let o = render(&scene, &part, &["--tile", "1/3", "--stats"]);
    ok(&o);
    // Tile 1 of 3 holds rows floor(31/3) = 10 up to floor(62/3) = 20.
    let want = "41 x 10 part of 41 x 31, columns 0..41, rows 10..20, 3 x 3 samples";
    assert!(stderr(&o).contains(want), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains(want));
    let o = render(&scene, &part, &["--region", "5,6,17,9"]);
    ok(&o);
    assert!(
        stderr(&o).contains("12 x 3 part of 41 x 31, columns 5..17, rows 6..9,"),
        "{}",
        stderr(&o)
    );
    let adaptive = dir.join("adaptive.ron");
    let text = std::fs::read_to_string(&scene).unwrap().replace(
        "samples: 3)",
        "samples: 1, adaptive: Some((threshold: 0.1, depth: 2)))",
    );
    std::fs::write(&adaptive, text).unwrap();
    let o = render(&adaptive, &dir.join("adaptive.png"), &[]);
    ok(&o);
    assert!(
        stderr(&o).contains("41 x 31, 1 x 1 samples, adaptive up to 4 x 4,"),
        "{}",
        stderr(&o)
    );
}

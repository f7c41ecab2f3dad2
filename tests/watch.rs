//! `ronray watch`: renders, renders again on every edit of the scene or of a file it
//! imports (edits in place and editors' save-by-rename), keeps the last good image when an
//! edit breaks the scene, serves the live page, and leaves no partial file on Ctrl-C.
//!
//! Every wait is generous (the machine may be loaded): a test fails only when the change
//! has not shown up after a minute.

mod common;

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const PATIENCE: Duration = Duration::from_secs(60);

/// A `ronray watch` child, killed when dropped (whatever way the test ends).
struct Watcher {
    child: Child,
    log: PathBuf,
}

impl Watcher {
    fn start(dir: &Path, args: &[&str]) -> Self {
        let log = dir.join("watch.log");
        let child = Command::new(env!("CARGO_BIN_EXE_ronray"))
            .arg("watch")
            .args(args)
            .current_dir(dir)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(&log).unwrap())
            .spawn()
            .expect("ronray watch starts");
        Self { child, log }
    }

    fn log(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// Waits until `done` holds, failing with the log after [`PATIENCE`].
    fn wait_for(&mut self, what: &str, mut done: impl FnMut(&str) -> bool) {
        let start = Instant::now();
        loop {
            let log = self.log();
            if done(&log) {
                return;
            }
            if let Ok(Some(status)) = self.child.try_wait() {
                panic!("ronray watch exited ({status}) waiting for {what}:\n{log}");
            }
            assert!(
                start.elapsed() < PATIENCE,
                "no {what} after {PATIENCE:?}:\n{log}"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Waits until the log has not grown for a second (a render under way has finished).
    fn settle(&mut self) {
        let mut last = self.log();
        let mut since = Instant::now();
        let start = Instant::now();
        while since.elapsed() < Duration::from_secs(1) {
            std::thread::sleep(Duration::from_millis(100));
            let now = self.log();
            if now != last {
                last = now;
                since = Instant::now();
            }
            assert!(start.elapsed() < PATIENCE, "the log never settled:\n{last}");
        }
    }

    /// Sends Ctrl-C (SIGINT) and waits for the exit code.
    fn interrupt(&mut self) -> Option<i32> {
        let sent = Command::new("kill")
            .args(["-INT", &self.child.id().to_string()])
            .status()
            .unwrap();
        assert!(sent.success());
        let start = Instant::now();
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                return status.code();
            }
            assert!(
                start.elapsed() < PATIENCE,
                "watch ignored Ctrl-C:\n{}",
                self.log()
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

impl Drop for Watcher {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The colour of a pixel of the image at `path`, if it can be read at the moment.
fn pixel(path: &Path, x: u32, y: u32) -> Option<[u8; 3]> {
    let img = image::open(path).ok()?.to_rgb8();
    Some(img.get_pixel(x, y).0)
}

/// Writes `text` to `path` the way many editors save: a new file renamed over the old.
fn save_by_rename(path: &Path, text: &str) {
    let tmp = path.with_extension("swp");
    std::fs::write(&tmp, text).unwrap();
    std::fs::rename(&tmp, path).unwrap();
}

/// A scene of a background and one triangle from an OBJ file, 200 x 150 (so a preview
/// pass comes first): the top-left pixel shows the background, (100, 75) the triangle.
fn scene(background: &str) -> String {
    format!(
        "Scene(
    camera: (position: (0, 0, -5), look_at: (0, 0, 0), up: (0, 1, 0), distance: 1, width: 4, height: 3),
    image: (width: 200, height: 150),
    background: {background},
    objects: [
        Mesh(file: \"tri.obj\", offset: (0, 0, 0), shader: SingleColor((1, 1, 1))),
    ],
)
"
    )
}

const TRIANGLE: &str = "v -10 -10 0\nv 10 -10 0\nv 0 10 0\nf 1 2 3\n";
/// The same triangle moved far right: (100, 75) shows the background.
const TRIANGLE_AWAY: &str = "v 90 -10 0\nv 110 -10 0\nv 100 10 0\nf 1 2 3\n";

#[test]
fn edits_render_again_and_a_broken_edit_keeps_the_last_good_image() {
    let dir = common::scratch("watch", "loop");
    let scene_path = dir.join("scene.ron");
    let out = dir.join("out.png");
    std::fs::write(&scene_path, scene("(1, 0, 0)")).unwrap();
    std::fs::write(dir.join("tri.obj"), TRIANGLE).unwrap();
    let mut w = Watcher::start(&dir, &["scene.ron", "-o", "out.png", "--debounce-ms", "50"]);
    w.wait_for("the first image", |log| {
        log.contains("wrote out.png: 200 x 150")
    });
    assert!(
        w.log().contains("preview out.png: 200 x 150 drawn at "),
        "{}",
        w.log()
    );
    assert!(
        w.log().contains("watching scene.ron and 1 imported file"),
        "{}",
        w.log()
    );
    assert_eq!(pixel(&out, 0, 0), Some([255, 0, 0]));
    assert_eq!(pixel(&out, 100, 75), Some([255, 255, 255]));

    // Saved by rename: the background turns blue.
    save_by_rename(&scene_path, &scene("(0, 0, 1)"));
    w.wait_for("the blue image", |_| pixel(&out, 0, 0) == Some([0, 0, 255]));

    // Written in place: green.
    std::fs::write(&scene_path, scene("(0, 1, 0)")).unwrap();
    w.wait_for("the green image", |_| {
        pixel(&out, 0, 0) == Some([0, 255, 0])
    });

    // The imported OBJ changes: the triangle leaves the centre.
    save_by_rename(&dir.join("tri.obj"), TRIANGLE_AWAY);
    w.wait_for("the triangle moved", |_| {
        pixel(&out, 100, 75) == Some([0, 255, 0])
    });

    // A broken edit: the diagnostics with file:line:column, and the old image stays.
    w.settle();
    let before = std::fs::read(&out).unwrap();
    let renders = w.log().matches("wrote out.png").count();
    save_by_rename(
        &scene_path,
        &scene("(0, 1, 0)").replace("width: 200", "width: -3"),
    );
    w.wait_for("the diagnostics", |log| {
        log.contains("scene.ron is not a valid scene; out.png keeps the last good image")
    });
    let log = w.log();
    assert!(log.contains("--> scene.ron:3:20"), "{log}");
    assert!(log.contains("image.width"), "{log}");
    std::thread::sleep(Duration::from_millis(500));
    assert_eq!(
        std::fs::read(&out).unwrap(),
        before,
        "the last good image was touched"
    );
    assert_eq!(w.log().matches("wrote out.png").count(), renders);

    // Fixed again: red, and only then.
    std::fs::write(&scene_path, scene("(1, 0, 0)")).unwrap();
    w.wait_for("the red image", |_| pixel(&out, 0, 0) == Some([255, 0, 0]));

    // Ctrl-C: exit 130, nothing but the scene, the model, the image and the log.
    assert_eq!(w.interrupt(), Some(130));
    assert_eq!(
        common::files_in(&dir),
        ["out.png", "scene.ron", "tri.obj", "watch.log"]
    );
}

/// Edits in quick succession, the second often landing while the first one's quick pass
/// renders (one thread, a full image large enough to have a quick pass that takes a
/// while): however they fall, once the file settles the output is the full image of its
/// final text, byte for byte what `ronray render` makes of it (not a preview of it, not an
/// older version). Before the fix, an edit that cut the quick pass short was dropped.
#[test]
fn an_edit_during_a_render_is_never_lost() {
    let dir = common::scratch("watch", "rapid");
    let scene_path = dir.join("scene.ron");
    let out = dir.join("out.png");
    let text = |background: &str| {
        format!(
            "Scene(
    camera: (position: (0, 0, -5), look_at: (0, 0, 0), up: (0, 1, 0), distance: 1, width: 4, height: 3),
    image: (width: 800, height: 600, samples: 2),
    background: {background},
    objects: [Sphere(center: (0, 0, 0), radius: 0.5, shader: SingleColor((1, 1, 1)))],
)
"
        )
    };
    let backgrounds = ["(1, 0, 0)", "(0, 1, 0)"];
    let mut want = Vec::new();
    for (i, bg) in backgrounds.iter().enumerate() {
        std::fs::write(&scene_path, text(bg)).unwrap();
        let name = format!("want-{i}.png");
        let o = Command::new(env!("CARGO_BIN_EXE_ronray"))
            .args(["render", "scene.ron", "-o", &name])
            .current_dir(&dir)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        want.push(std::fs::read(dir.join(&name)).unwrap());
    }
    std::fs::write(&scene_path, text(backgrounds[0])).unwrap();
    let args = [
        "scene.ron",
        "-o",
        "out.png",
        "--threads",
        "1",
        "--debounce-ms",
        "20",
    ];
    let mut w = Watcher::start(&dir, &args);
    w.wait_for("the first image", |_| {
        std::fs::read(&out).is_ok_and(|b| b == want[0])
    });
    for i in 1..=16u64 {
        let last = usize::from(i % 2 == 1);
        std::fs::write(&scene_path, text("(0, 0, 1)")).unwrap();
        std::thread::sleep(Duration::from_millis(2 * (i % 8)));
        std::fs::write(&scene_path, text(backgrounds[last])).unwrap();
        w.wait_for(&format!("the full image of edit {i}"), |_| {
            std::fs::read(&out).is_ok_and(|b| b == want[last])
        });
    }
}

#[test]
fn a_scene_broken_from_the_start_renders_once_fixed() {
    let dir = common::scratch("watch", "broken-start");
    let scene_path = dir.join("scene.ron");
    std::fs::write(
        &scene_path,
        scene("(1, 0, 0)").replace("tri.obj", "missing.obj"),
    )
    .unwrap();
    std::fs::write(dir.join("tri.obj"), TRIANGLE).unwrap();
    let mut w = Watcher::start(&dir, &["scene.ron", "--no-preview", "--debounce-ms", "50"]);
    w.wait_for("the diagnostics", |log| {
        log.contains("keeps the last good image")
    });
    assert!(w.log().contains("missing.obj"), "{}", w.log());
    // The missing file appears: rendered (the default output is scene.png).
    std::fs::write(dir.join("missing.obj"), TRIANGLE).unwrap();
    let out = dir.join("scene.png");
    w.wait_for("the image", |_| pixel(&out, 0, 0) == Some([255, 0, 0]));
    assert!(!w.log().contains("preview"), "{}", w.log());
}

/// `watch` takes `render`'s --allow-dir, --bvh, --numerics and --space: a mesh outside
/// the allowed folder is refused at its line (and nothing is drawn), the other settings
/// render the same picture.
#[test]
fn watch_takes_the_render_settings() {
    let dir = common::scratch("watch", "settings");
    std::fs::create_dir_all(dir.join("jail")).unwrap();
    std::fs::write(dir.join("scene.ron"), scene("(1, 0, 0)")).unwrap();
    std::fs::write(dir.join("tri.obj"), TRIANGLE).unwrap();
    let mut w = Watcher::start(&dir, &["scene.ron", "--no-preview", "--allow-dir", "jail"]);
    w.wait_for("the refusal", |log| {
        log.contains("keeps the last good image")
    });
    assert!(w.log().contains("tri.obj"), "{}", w.log());
    assert!(!dir.join("scene.png").exists());
    assert_eq!(w.interrupt(), Some(130));
    let mut w = Watcher::start(
        &dir,
        &[
            "scene.ron",
            "--no-preview",
            "--allow-dir",
            ".",
            "--bvh",
            "spec",
            "--numerics",
            "naive",
            "--space",
            "world",
        ],
    );
    let out = dir.join("scene.png");
    w.wait_for("the image", |_| {
        pixel(&out, 100, 75) == Some([255, 255, 255])
    });
    assert_eq!(pixel(&out, 0, 0), Some([255, 0, 0]));
    assert_eq!(w.interrupt(), Some(130));
}

#[test]
fn outputs_and_addresses_are_checked_before_watching() {
    let dir = common::scratch("watch", "refused");
    std::fs::write(dir.join("scene.ron"), scene("(1, 0, 0)")).unwrap();
    for (args, expect) in [
        (vec!["scene.ron", "-o", "no/x.png"], "does not exist"),
        (vec!["scene.ron", "-o", "x.gif"], "unknown image format"),
        (vec!["missing.ron"], "scene file not found"),
        (
            vec!["scene.ron", "--allow-dir", "no-such-dir"],
            "no-such-dir",
        ),
        (vec!["scene.ron", "--bvh", "median"], "median"),
        (vec!["scene.ron", "--serve", "0.0.0.0:0"], "--allow-remote"),
        (
            vec!["scene.ron", "--serve", "not an address"],
            "expected PORT or HOST:PORT",
        ),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_ronray"))
            .arg("watch")
            .args(&args)
            .current_dir(&dir)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(expect), "{args:?}: {err}");
    }
    assert_eq!(common::files_in(&dir), ["scene.ron"]);
}

/// A GET request to the live page; (status line, body).
fn get(addr: &str, path: &str) -> (String, Vec<u8>) {
    let mut s = std::net::TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(PATIENCE)).unwrap();
    write!(s, "GET {path} HTTP/1.0\r\nHost: {addr}\r\n\r\n").unwrap();
    let mut bytes = Vec::new();
    s.read_to_end(&mut bytes).unwrap();
    let split = bytes
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .expect("a header");
    let head = String::from_utf8_lossy(&bytes[..split]).into_owned();
    let status = head.lines().next().unwrap_or("").to_owned();
    (status, bytes[split + 4..].to_vec())
}

#[test]
fn the_live_page_serves_the_state_and_the_newest_image() {
    let dir = common::scratch("watch", "serve");
    let scene_path = dir.join("scene.ron");
    std::fs::write(&scene_path, scene("(1, 0, 0)")).unwrap();
    std::fs::write(dir.join("tri.obj"), TRIANGLE).unwrap();
    // A TIFF output: the page still gets a PNG.
    let mut w = Watcher::start(
        &dir,
        &[
            "scene.ron",
            "-o",
            "out.tif",
            "--serve",
            "127.0.0.1:0",
            "--debounce-ms",
            "50",
        ],
    );
    w.wait_for("the first image", |log| log.contains("wrote out.tif"));
    let log = w.log();
    let url = log
        .lines()
        .find_map(|l| l.strip_prefix("live page at http://"))
        .unwrap_or_else(|| panic!("no address in:\n{log}"));
    let addr = url.trim_end_matches('/').to_owned();
    assert!(
        addr.starts_with("127.0.0.1:") && !addr.ends_with(":0"),
        "{addr}"
    );

    let (status, page) = get(&addr, "/");
    assert!(status.contains("200"), "{status}");
    assert!(String::from_utf8_lossy(&page).contains("<title>ronray watch</title>"));
    let (_, state) = get(&addr, "/state");
    let v: serde_json::Value = serde_json::from_slice(&state).unwrap();
    assert_eq!(v["status"], "ok");
    assert_eq!(v["pass"], "full");
    assert_eq!(
        (v["width"].as_u64(), v["height"].as_u64()),
        (Some(200), Some(150))
    );
    let (status, png) = get(&addr, "/image.png");
    assert!(status.contains("200"), "{status}");
    let img = image::load_from_memory_with_format(&png, image::ImageFormat::Png)
        .unwrap()
        .to_rgb8();
    assert_eq!(img.get_pixel(0, 0).0, [255, 0, 0]);
    assert!(get(&addr, "/nothing").0.contains("404"));

    // Broken: the state carries the diagnostics with file:line:column.
    std::fs::write(
        &scene_path,
        scene("(1, 0, 0)").replace("width: 4,", "width: 0,"),
    )
    .unwrap();
    let start = Instant::now();
    let v = loop {
        let (_, state) = get(&addr, "/state");
        let v: serde_json::Value = serde_json::from_slice(&state).unwrap();
        if v["status"] == "error" {
            break v;
        }
        assert!(start.elapsed() < PATIENCE, "no error state:\n{}", w.log());
        std::thread::sleep(Duration::from_millis(50));
    };
    let d = &v["diagnostics"][0];
    assert_eq!(d["severity"], "error");
    assert_eq!(d["place"], "scene.ron:2:91");
    assert_eq!(d["path"], "camera.width");
    assert!(
        v["text"].as_str().unwrap().contains("--> scene.ron:2:91"),
        "{v}"
    );
    // The last good image is still served.
    let (_, png) = get(&addr, "/image.png");
    let img = image::load_from_memory(&png).unwrap().to_rgb8();
    assert_eq!(img.get_pixel(0, 0).0, [255, 0, 0]);
}

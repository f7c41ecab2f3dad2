//! `ronray inspect SCENE [--json]` on two scenes, the reference scene and the glass sphere:
//! the whole output compared with a stored snapshot (`tests/snapshots/`, insta), and the
//! text as README.md shows it ("The effect plan and `ronray inspect`").
//!
//! The BVH's bytes are computed from the nodes' and leaves' sizes (`Accel::memory_bytes`),
//! not measured, so they are the same on every run; a change of the node layout changes
//! them, and the snapshot with it. To accept changed output after checking it:
//! `INSTA_UPDATE=always cargo test --release --test inspect`, then read the diff of
//! `tests/snapshots/` (and bring README.md's copy up to date).

use std::process::Command;

/// The two scenes README.md shows the output of, and their snapshots' names.
const SCENES: [(&str, &str); 2] = [
    ("scenes/demo.ron", "inspect-demo"),
    ("scenes/effects/glass-sphere.ron", "inspect-glass-sphere"),
];

/// Runs the binary from the crate root; it must succeed and print nothing on stderr.
fn ronray(args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_ronray"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("ronray runs");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "ronray {args:?} failed: {stderr}");
    assert!(stderr.is_empty(), "ronray {args:?} warned: {stderr}");
    String::from_utf8(o.stdout).expect("stdout is UTF-8")
}

#[test]
fn inspect_prints_what_the_snapshots_hold() {
    for (scene, name) in SCENES {
        let text = ronray(&["inspect", scene]);
        let json = ronray(&["inspect", "--json", scene]);
        // The JSON says what the text says.
        let v: serde_json::Value = serde_json::from_str(&json).expect("inspect --json is JSON");
        assert_eq!(v["scene"], scene);
        assert!(
            text.contains(&format!("bvh      {} bytes\n", v["bvh_bytes"])),
            "{text}"
        );
        insta::with_settings!({
            snapshot_path => "snapshots",
            prepend_module_to_snapshot => false,
            omit_expression => true,
        }, {
            insta::assert_snapshot!(name, format!("$ ronray inspect {scene}\n{text}"));
            insta::assert_snapshot!(format!("{name}-json"), json);
        });
    }
}

#[test]
fn readme_shows_the_output_of_inspect() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md"))
        .expect("README.md reads");
    for (scene, _) in SCENES {
        let shown = format!("$ ronray inspect {scene}\n{}", ronray(&["inspect", scene]));
        assert!(
            readme.contains(&shown),
            "README.md does not show what `ronray inspect {scene}` prints:\n{shown}"
        );
    }
}

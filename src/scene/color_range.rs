//! The `color_out_of_range` warning: a colour channel outside 0..1, such as
//! `(255, 255, 255)` written for white. Colours are clamped into [0, 1] (as in the
//! original), so such a colour renders, but rarely as its author meant.

use super::diagnostic::{Diagnostic, Warning};
use super::format::{Maybe, RgbDef, SceneDef, ShaderDef, ShaderRef};
use super::path::ScenePath;

/// A warning for every colour of `def` with a channel outside [0, 1], in file order.
#[must_use]
pub fn check(def: &SceneDef) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    let root = ScenePath::root();
    color(&def.background, &root.field("background"), &mut out);
    for (i, l) in def.lights.iter().enumerate() {
        color(
            l.color(),
            &root.field("lights").index(i).field("color"),
            &mut out,
        );
    }
    for (name, s) in &def.shaders.0 {
        shader(s, &root.field("shaders").key(name), &mut out);
    }
    for (i, o) in def.objects.iter().enumerate() {
        let path = root.field("objects").index(i);
        if let super::format::ObjectDef::Spheres { shaders, .. } = o {
            for (k, r) in shaders.iter().enumerate() {
                shader_ref(r, &path.field("shaders").index(k), &mut out);
            }
        } else if let Maybe::Present(r) = o.shader() {
            shader_ref(r, &path.field("shader"), &mut out);
        }
    }
    out
}

fn shader_ref(r: &ShaderRef, path: &ScenePath, out: &mut Vec<Diagnostic>) {
    if let ShaderRef::Inline(s) = r {
        shader(s, path, out);
    }
}

fn shader(s: &ShaderDef, path: &ScenePath, out: &mut Vec<Diagnostic>) {
    for (field, r) in s.shader_fields() {
        if let Maybe::Present(r) = r {
            shader_ref(r, &path.field(field), out);
        }
    }
    for (field, c) in s.colors() {
        match field {
            Some(f) => color(c, &path.field(f), out),
            None => color(c, path, out),
        }
    }
}

fn color(c: &RgbDef, path: &ScenePath, out: &mut Vec<Diagnostic>) {
    let channels = [c.0, c.1, c.2];
    // NaN and infinities are errors, reported by the factory.
    if channels.iter().any(|x| !x.is_finite()) || channels.iter().all(|x| (0.0..=1.0).contains(x)) {
        return;
    }
    let written = |x: f32| format!("{x}");
    let found = format!("({}, {}, {})", written(c.0), written(c.1), written(c.2));
    let max = channels.iter().copied().fold(0.0f32, f32::max);
    let help = if max > 1.0 && max <= 255.0 && channels.iter().all(|x| *x >= 0.0) {
        let scaled = |x: f32| {
            let v = (x / 255.0 * 1000.0).round() / 1000.0;
            written(v)
        };
        format!(
            "colours are 0..1, not 0..255: for this colour write ({}, {}, {})",
            scaled(c.0),
            scaled(c.1),
            scaled(c.2)
        )
    } else {
        "colours are 0..1: channels below 0 count as 0, above 1 as 1".to_owned()
    };
    out.push(
        Diagnostic::warning(
            Warning::ColorOutOfRange,
            format!("colour {found} has channels outside 0..1; they are clamped into 0..1"),
        )
        .at_path(path)
        .with_label("outside 0..1")
        .with_help(help),
    );
}

//! Shader names are strings in quotes, wherever they are written: as a key of `shaders`
//! (`{ "red": ... }`) and where a shader is referred to (`shader: "red"`). RON reads a bare
//! word such as `red` as a unit value, which serde would quietly take for the string in
//! some places and not in others; ronray refuses it in both, with the same message.

use super::diagnostic::Diagnostic;
use super::format::shader_fields;
use super::load::span_location;
use super::outline::{Node, NodeKind, Outline};
use super::path::ScenePath;
use super::source::SourceText;
use crate::error::ErrorKind;

/// The message for a shader name written without quotes (shared with the `shaders` map's
/// keys, so both places read alike).
#[must_use]
pub fn unquoted_message(word: &str) -> String {
    format!("a shader name must be a string in quotes, found `{word}`")
}

/// An error for every shader reference written as a bare word, in file order.
#[must_use]
pub fn unquoted(outline: &Outline, source: &SourceText) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    walk(outline.root(), &ScenePath::root(), source, false, &mut out);
    out
}

fn is_bare_word(text: &str) -> bool {
    text.starts_with(|c: char| c.is_alphabetic() || c == '_')
        && text.chars().all(|c| c.is_alphanumeric() || c == '_')
        && !matches!(text, "true" | "false" | "None" | "inf" | "NaN")
}

fn check(node: &Node, path: &ScenePath, source: &SourceText, out: &mut Vec<Diagnostic>) {
    let text = node.text(source.text());
    if matches!(node.kind, NodeKind::Atom) && is_bare_word(text) {
        let mut d = Diagnostic::error(ErrorKind::Parse, unquoted_message(text))
            .with_label("expected a string");
        d.help = Some(format!("write the name in quotes: \"{text}\""));
        d.path = path.clone();
        d.location = Some(span_location(source, node.span.start, node.span.end));
        d.order = node.span.start;
        out.push(d);
    }
}

fn walk(
    node: &Node,
    path: &ScenePath,
    source: &SourceText,
    in_spheres: bool,
    out: &mut Vec<Diagnostic>,
) {
    match &node.kind {
        NodeKind::Struct { fields, .. } => {
            let spheres = node.name(source.text()) == Some("Spheres");
            for f in fields {
                let p = path.field(&f.name);
                if shader_fields().contains(&f.name.as_str()) {
                    check(&f.value, &p, source, out);
                }
                walk(&f.value, &p, source, spheres && f.name == "shaders", out);
            }
        }
        NodeKind::List(items) => {
            for (i, item) in items.iter().enumerate() {
                let p = path.index(i);
                if in_spheres {
                    check(item, &p, source, out);
                }
                walk(item, &p, source, false, out);
            }
        }
        NodeKind::Tuple { items, .. } => {
            for item in items {
                walk(item, path, source, false, out);
            }
        }
        NodeKind::Map(entries) => {
            for e in entries {
                let p = match &e.key_text {
                    Some(k) => path.key(k),
                    None => path.clone(),
                };
                walk(&e.value, &p, source, false, out);
            }
        }
        NodeKind::Atom => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unquoted_in(text: &str) -> Vec<(String, String)> {
        let source = SourceText::new("t.ron".to_owned(), text.to_owned());
        let outline = Outline::parse(text).unwrap();
        unquoted(&outline, &source)
            .into_iter()
            .map(|d| {
                (
                    if d.path.is_root() {
                        String::new()
                    } else {
                        d.path.to_string()
                    },
                    d.message,
                )
            })
            .collect()
    }

    #[test]
    fn bare_words_are_found_where_shaders_go_and_nowhere_else() {
        let found = unquoted_in(
            r#"Scene(objects: [
                Sphere(shader: red), Sphere(shader: "red"), Sphere(shader: r"red"),
                Mesh(file: obj, shader: SingleColor((1, 1, 1))),
                Spheres(file: "l.txt", shaders: ["a", b, Phong(inner: c)]),
                Plane(shader: Checkerboard(even: d, odd: "e", scale: 1), two_sided: true),
            ])"#,
        );
        let paths: Vec<&str> = found.iter().map(|(p, _)| p.as_str()).collect();
        assert_eq!(
            paths,
            [
                "objects[0].shader",
                "objects[4].shaders[1]",
                "objects[4].shaders[2].inner",
                "objects[5].shader.even"
            ]
        );
        assert_eq!(
            found[0].1,
            "a shader name must be a string in quotes, found `red`"
        );
    }

    #[test]
    fn keywords_are_not_names() {
        for word in ["true", "false", "None", "inf", "NaN"] {
            assert!(is_bare_word("red") && !is_bare_word(word), "{word}");
        }
        assert!(!is_bare_word("1.5") && !is_bare_word("\"red\"") && !is_bare_word("r#\"x\"#"));
    }
}

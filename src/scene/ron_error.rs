//! Turning `ron`'s errors into diagnostics, and finding every one of them.
//!
//! `ron` stops at the first error. A syntax error leaves nothing sound to continue from,
//! so it is reported alone, with what was expected at its place. A data error (an unknown
//! field, a missing one, a string where a number belongs) leaves the text well-formed, so
//! the file is then cut into its items with the [`Outline`] and each item (the camera, each
//! light, each shader, each object) is deserialised on its own: every broken item is
//! reported, each at its own line and column.

use super::error::Diagnostic;
use super::format::{
    CameraDef, ImageDef, LightDef, OBJECT_VARIANTS, ObjectDef, RgbDef, SCENE_FIELDS,
    SHADER_VARIANTS, ShaderDef,
};
use super::load::{Locator, span_location};
use super::outline::{Node, NodeKind, Outline};
use super::source::SourceText;
use super::suggest::nearest;
use crate::error::ErrorKind;
use ron::error::{Error as RonError, SpannedError};
use serde::de::DeserializeOwned;
use std::cell::OnceCell;

/// Every diagnostic for a file that `ron` refused with `err`.
pub(crate) fn diagnose(
    source: &SourceText,
    err: SpannedError,
    outline: &OnceCell<Option<Outline>>,
) -> Vec<Diagnostic> {
    let locator = Locator { source, outline };
    let start = source.offset_of(err.span.start.line, err.span.start.col);
    let end = source.offset_of(err.span.end.line, err.span.end.col);
    if is_syntax(&err.code) {
        return vec![syntax(source, &err.code, start)];
    }
    let Some(outline) = locator.outline() else {
        return vec![data(source, &err.code, start, end.max(start + 1), None)];
    };
    let mut diags = per_item(source, outline);
    if diags.is_empty() {
        diags.push(data(
            source,
            &err.code,
            start,
            end.max(start + 1),
            Some(outline),
        ));
    }
    super::load::sort_in_file_order(&mut diags);
    diags
}

fn options(outline: &Outline) -> ron::Options {
    use ron::extensions::Extensions;
    let mut o = ron::Options::default();
    for e in outline.extensions() {
        let ext = match e.as_str() {
            "implicit_some" => Extensions::IMPLICIT_SOME,
            "unwrap_newtypes" => Extensions::UNWRAP_NEWTYPES,
            "unwrap_variant_newtypes" => Extensions::UNWRAP_VARIANT_NEWTYPES,
            "explicit_struct_names" => Extensions::EXPLICIT_STRUCT_NAMES,
            _ => continue,
        };
        o = o.with_default_extension(ext);
    }
    o
}

/// Deserialises one node's text as `T`; on failure, the diagnostic in file coordinates.
fn piece<T: DeserializeOwned>(
    source: &SourceText,
    outline: &Outline,
    node: &Node,
) -> Option<Diagnostic> {
    let text = &source.text()[node.span.clone()];
    let err = options(outline).from_str::<T>(text).err()?;
    let local = SourceText::new("", text);
    let start = node.span.start + local.offset_of(err.span.start.line, err.span.start.col);
    let end = node.span.start + local.offset_of(err.span.end.line, err.span.end.col);
    if is_syntax(&err.code) {
        return Some(syntax(source, &err.code, start));
    }
    if let RonError::Message(m) = &err.code
        && m.contains("untagged enum ShaderRef")
    {
        return Some(shader_ref_problem(source, outline, node, start));
    }
    Some(data(
        source,
        &err.code,
        start,
        end.max(start + 1),
        Some(outline),
    ))
}

/// Checks each item of the scene on its own.
fn per_item(source: &SourceText, outline: &Outline) -> Vec<Diagnostic> {
    let root = outline.root();
    let src = source.text();
    let mut diags = Vec::new();
    let NodeKind::Struct { fields, .. } = &root.kind else {
        return diags;
    };
    if let Some(name) = root.name(src)
        && name != "Scene"
    {
        let span = root.name_span().cloned().unwrap_or(root.span.clone());
        diags.push(
            located(
                source,
                ErrorKind::Parse,
                span.start,
                span.end,
                format!("expected the scene to start with `Scene(`, found `{name}(`"),
            )
            .with_label("expected `Scene`"),
        );
    }
    let mut seen: Vec<&str> = Vec::new();
    for field in fields {
        let name = field.name.as_str();
        if seen.contains(&name) {
            diags.push(
                located(
                    source,
                    ErrorKind::Parse,
                    field.name_span.start,
                    field.name_span.end,
                    format!("field `{name}` is given twice"),
                )
                .with_label("second definition"),
            );
            continue;
        }
        seen.push(name);
        let value = outline.unwrap_some(&field.value);
        match name {
            "camera" => diags.extend(piece::<CameraDef>(source, outline, value)),
            "image" => diags.extend(piece::<ImageDef>(source, outline, value)),
            "background" => diags.extend(piece::<RgbDef>(source, outline, value)),
            "lights" => diags.extend(list::<LightDef>(source, outline, value, "lights")),
            "objects" => diags.extend(list::<ObjectDef>(source, outline, value, "objects")),
            "shaders" => diags.extend(shader_map(source, outline, value)),
            other => {
                let mut d = located(
                    source,
                    ErrorKind::Parse,
                    field.name_span.start,
                    field.name_span.end,
                    format!("unknown field `{other}` in the scene"),
                )
                .with_label("unknown field");
                d = match nearest(other, SCENE_FIELDS.iter().copied()) {
                    Some(s) => d.with_help(format!("did you mean `{s}`?")),
                    None => d.with_note(format!(
                        "the scene's fields are {}",
                        list_names(SCENE_FIELDS)
                    )),
                };
                diags.push(d);
            }
        }
    }
    for required in ["camera", "image"] {
        if !seen.contains(&required) {
            let head = root
                .name_span()
                .cloned()
                .unwrap_or(root.span.start..root.span.start + 1);
            diags.push(
                located(source, ErrorKind::Parse, head.start, head.end, format!("the scene has no `{required}`"))
                    .with_label(format!("`{required}` is missing here"))
                    .with_help(match required {
                        "camera" => "add `camera: (position: (0, 0, -10), look_at: (0, 0, 0), up: (0, 1, 0), distance: 1, width: 1, height: 1)`",
                        _ => "add `image: (width: 640, height: 480, samples: 1)`",
                    }),
            );
        }
    }
    diags
}

fn list<T: DeserializeOwned>(
    source: &SourceText,
    outline: &Outline,
    node: &Node,
    field: &str,
) -> Vec<Diagnostic> {
    match &node.kind {
        NodeKind::List(items) => items
            .iter()
            .filter_map(|item| piece::<T>(source, outline, item))
            .collect(),
        _ => vec![
            located(
                source,
                ErrorKind::Parse,
                node.span.start,
                node.span.end,
                format!(
                    "`{field}` must be a list `[...]`, found `{}`",
                    short(node.text(source.text()))
                ),
            )
            .with_label("expected a list"),
        ],
    }
}

fn shader_map(source: &SourceText, outline: &Outline, node: &Node) -> Vec<Diagnostic> {
    let src = source.text();
    let NodeKind::Map(entries) = &node.kind else {
        return vec![
            located(
                source,
                ErrorKind::Parse,
                node.span.start,
                node.span.end,
                format!(
                    "`shaders` must be a map `{{ \"name\": shader, ... }}`, found `{}`",
                    short(node.text(src))
                ),
            )
            .with_label("expected a map"),
        ];
    };
    let mut diags = Vec::new();
    let mut names: Vec<&str> = Vec::new();
    for entry in entries {
        let key_text = entry.key.text(src);
        if !key_text.starts_with('"') {
            diags.push(
                located(
                    source,
                    ErrorKind::Parse,
                    entry.key.span.start,
                    entry.key.span.end,
                    format!("a shader name must be a string, found `{key_text}`"),
                )
                .with_label("expected a string")
                .with_help(format!(
                    "write the name in quotes: \"{}\"",
                    key_text.trim_matches('"')
                )),
            );
            continue;
        }
        let name = entry.key_text.as_deref().unwrap_or("");
        if names.contains(&name) {
            diags.push(
                located(
                    source,
                    ErrorKind::Parse,
                    entry.key.span.start,
                    entry.key.span.end,
                    format!("shader `{name}` is defined twice"),
                )
                .with_label("second definition")
                .with_help("give each shader its own name"),
            );
            continue;
        }
        names.push(name);
        diags.extend(piece::<ShaderDef>(source, outline, &entry.value));
    }
    diags
}

/// What is wrong with a value that should have been a shader (a name or a definition).
fn shader_ref_problem(
    source: &SourceText,
    outline: &Outline,
    item: &Node,
    pos: usize,
) -> Diagnostic {
    let src = source.text();
    // The deepest named node around the error that calls itself a shader: its own error is
    // the real one.
    let mut chain = Vec::new();
    collect_containing(item, pos, &mut chain);
    for node in chain.iter().rev() {
        let Some(name) = node.name(src) else { continue };
        if SHADER_VARIANTS.contains(&name)
            && let Some(d) = piece_no_refine::<ShaderDef>(source, outline, node)
        {
            return d;
        }
    }
    // No shader there: a value that is neither a name nor a known shader kind.
    let bad = chain.iter().rev().find(|n| {
        !matches!(n.kind, NodeKind::Atom)
            || n.text(src).starts_with(|c: char| {
                c.is_ascii_alphabetic() || c.is_ascii_digit() || c == '-' || c == '(' || c == '['
            })
    });
    let node = bad.copied().unwrap_or(item);
    if let Some(name) = node.name(src) {
        let span = node.name_span().cloned().unwrap_or(node.span.clone());
        let mut d = located(
            source,
            ErrorKind::Parse,
            span.start,
            span.end,
            format!("unknown shader kind `{name}`"),
        )
        .with_label("not a shader kind")
        .with_note(format!("shaders are {}", list_names(SHADER_VARIANTS)));
        if let Some(s) = nearest(name, SHADER_VARIANTS.iter().copied()) {
            d = d.with_help(format!("did you mean `{s}`?"));
        }
        return d;
    }
    located(source, ErrorKind::Parse, node.span.start, node.span.end, format!("expected a shader, found `{}`", short(node.text(src))))
        .with_label("expected a shader")
        .with_help("name a shader in quotes (\"floor\"), or write one in place, such as SingleColor((1, 1, 1))")
}

/// Like [`piece`], but reports an untagged-enum failure as it is (no further refinement).
fn piece_no_refine<T: DeserializeOwned>(
    source: &SourceText,
    outline: &Outline,
    node: &Node,
) -> Option<Diagnostic> {
    let text = &source.text()[node.span.clone()];
    let err = options(outline).from_str::<T>(text).err()?;
    let local = SourceText::new("", text);
    let start = node.span.start + local.offset_of(err.span.start.line, err.span.start.col);
    let end = node.span.start + local.offset_of(err.span.end.line, err.span.end.col);
    if let RonError::Message(m) = &err.code
        && m.contains("untagged enum ShaderRef")
    {
        // The problem is in a nested shader reference; the caller goes on to the next
        // node outwards only if this one parsed, so look deeper here.
        let mut chain = Vec::new();
        collect_containing(node, start, &mut chain);
        for inner in chain.iter().rev() {
            if std::ptr::eq(*inner, node) {
                continue;
            }
            if inner
                .name(source.text())
                .is_some_and(|n| SHADER_VARIANTS.contains(&n))
                && let Some(d) = piece_no_refine::<T>(source, outline, inner)
            {
                return Some(d);
            }
        }
        return Some(shader_ref_problem_leaf(source, node, start));
    }
    if is_syntax(&err.code) {
        return Some(syntax(source, &err.code, start));
    }
    Some(data(
        source,
        &err.code,
        start,
        end.max(start + 1),
        Some(outline),
    ))
}

fn shader_ref_problem_leaf(source: &SourceText, node: &Node, pos: usize) -> Diagnostic {
    let src = source.text();
    let mut chain = Vec::new();
    collect_containing(node, pos, &mut chain);
    let leaf = chain.last().copied().unwrap_or(node);
    if let Some(name) = leaf.name(src) {
        let span = leaf.name_span().cloned().unwrap_or(leaf.span.clone());
        let mut d = located(
            source,
            ErrorKind::Parse,
            span.start,
            span.end,
            format!("unknown shader kind `{name}`"),
        )
        .with_label("not a shader kind");
        if let Some(s) = nearest(name, SHADER_VARIANTS.iter().copied()) {
            d = d.with_help(format!("did you mean `{s}`?"));
        }
        return d;
    }
    located(source, ErrorKind::Parse, leaf.span.start, leaf.span.end, format!("expected a shader, found `{}`", short(leaf.text(src))))
        .with_label("expected a shader")
        .with_help("name a shader in quotes (\"floor\"), or write one in place, such as SingleColor((1, 1, 1))")
}

/// The nodes whose span contains `pos` (or ends right at it), outermost first.
fn collect_containing<'n>(node: &'n Node, pos: usize, out: &mut Vec<&'n Node>) {
    if !(node.span.start <= pos && pos <= node.span.end) {
        return;
    }
    out.push(node);
    for child in node.children() {
        if child.span.start <= pos && pos <= child.span.end {
            collect_containing(child, pos, out);
            return;
        }
    }
}

fn located(
    source: &SourceText,
    kind: ErrorKind,
    start: usize,
    end: usize,
    message: String,
) -> Diagnostic {
    let mut d = Diagnostic::error(kind, message);
    d.location = Some(span_location(source, start, end));
    d.order = start;
    d
}

fn list_names(names: &[&str]) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("`{n}`")).collect();
    match quoted.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} and {last}", rest.join(", ")),
        _ => quoted.join(""),
    }
}

fn short(text: &str) -> String {
    let first_line = text.lines().next().unwrap_or("");
    if first_line.chars().count() > 40 || text.contains('\n') {
        let s: String = first_line.chars().take(40).collect();
        format!("{s}...")
    } else {
        first_line.to_owned()
    }
}

/// The word (or character) at byte `pos`, for "found ..." in syntax errors.
fn token_at(src: &str, pos: usize) -> (String, usize) {
    let rest = &src[pos.min(src.len())..];
    let Some(c) = rest.chars().next() else {
        return ("end of file".into(), 0);
    };
    if c.is_alphanumeric() || c == '_' {
        let len: usize = rest
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == '.')
            .map(char::len_utf8)
            .sum();
        (format!("`{}`", &rest[..len]), len)
    } else if c == '\n' || c == '\r' {
        ("end of line".into(), 0)
    } else {
        (format!("`{c}`"), c.len_utf8())
    }
}

fn is_syntax(e: &RonError) -> bool {
    !matches!(
        e,
        RonError::Message(_)
            | RonError::InvalidValueForType { .. }
            | RonError::ExpectedDifferentLength { .. }
            | RonError::NoSuchEnumVariant { .. }
            | RonError::NoSuchStructField { .. }
            | RonError::MissingStructField { .. }
            | RonError::DuplicateStructField { .. }
            | RonError::ExpectedDifferentStructName { .. }
            | RonError::ExpectedFloat
            | RonError::ExpectedInteger
            | RonError::ExpectedBoolean
            | RonError::ExpectedString
            | RonError::ExpectedChar
            | RonError::ExpectedArray
            | RonError::ExpectedMap
            | RonError::ExpectedStructLike
            | RonError::ExpectedNamedStructLike(_)
            | RonError::ExpectedUnit
            | RonError::ExpectedOption
            | RonError::ExpectedIdentifier
            | RonError::IntegerOutOfBounds
            | RonError::ExpectedStructName(_)
    )
}

/// A syntax error at byte `pos`: what was expected there and what was found.
fn syntax(source: &SourceText, e: &RonError, pos: usize) -> Diagnostic {
    let src = source.text();
    let (found, len) = token_at(src, pos);
    let (message, label) = match e {
        RonError::Eof => (
            "unexpected end of file".to_owned(),
            "the scene ends here; a bracket is not closed".to_owned(),
        ),
        RonError::ExpectedComma => (
            format!("expected `,` between values, found {found}"),
            "expected `,`".to_owned(),
        ),
        RonError::ExpectedMapColon => (
            format!("expected `:` after a key, found {found}"),
            "expected `:`".to_owned(),
        ),
        RonError::ExpectedStructLikeEnd => (
            format!("expected `,` or `)`, found {found}"),
            "expected `,` or `)`".to_owned(),
        ),
        RonError::ExpectedArrayEnd => (
            format!("expected `,` or `]`, found {found}"),
            "expected `,` or `]`".to_owned(),
        ),
        RonError::ExpectedMapEnd => (
            format!("expected `,` or `}}`, found {found}"),
            "expected `,` or `}`".to_owned(),
        ),
        RonError::ExpectedStringEnd => (
            "unterminated string".to_owned(),
            "this string has no closing `\"`".to_owned(),
        ),
        RonError::UnexpectedChar(c) => (
            format!("unexpected character `{c}`"),
            "not expected here".to_owned(),
        ),
        RonError::TrailingCharacters => (
            format!("unexpected {found} after the end of the scene"),
            "the scene ended before this".to_owned(),
        ),
        RonError::UnclosedBlockComment => (
            "unclosed block comment".to_owned(),
            "this `/*` has no `*/`".to_owned(),
        ),
        RonError::ExpectedAttributeEnd | RonError::ExpectedAttribute => (
            "malformed `#![...]` attribute".to_owned(),
            "expected `#![enable(...)]`".to_owned(),
        ),
        RonError::NoSuchExtension(x) => (
            format!("unknown RON extension `{x}`"),
            "unknown extension".to_owned(),
        ),
        RonError::InvalidEscape(m) => (
            format!("invalid escape in string: {}", m.to_lowercase()),
            "invalid escape".to_owned(),
        ),
        RonError::FloatUnderscore
        | RonError::UnderscoreAtBeginning
        | RonError::InvalidIntegerDigit { .. } => (
            format!("malformed number {found}"),
            "not a number".to_owned(),
        ),
        other => (lower_first(&other.to_string()), format!("found {found}")),
    };
    let mut d = located(source, ErrorKind::Parse, pos, pos + len.max(1), message).with_label(label);
    if matches!(
        e,
        RonError::ExpectedComma
            | RonError::ExpectedStructLikeEnd
            | RonError::ExpectedArrayEnd
            | RonError::ExpectedMapEnd
    ) {
        // The usual cause: a comma forgotten at the end of the previous value.
        d = d.with_help("is a `,` missing after the previous value?");
    }
    d
}

fn lower_first(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_lowercase().collect::<String>() + c.as_str(),
        None => String::new(),
    }
}

/// How the format types' Rust names read to a scene author.
fn type_words(outer: &str) -> &str {
    match outer {
        "ObjectDef" => "object",
        "ShaderDef" => "shader",
        "LightDef" => "light",
        "PatternDef" => "sample pattern",
        "TransferDef" => "transfer",
        "HandednessDef" => "handedness",
        "CameraDef" => "camera",
        "ImageDef" => "image",
        "Scene" | "SceneDef" => "scene",
        other => other,
    }
}

/// A data error at `start..end`.
fn data(
    source: &SourceText,
    e: &RonError,
    start: usize,
    end: usize,
    outline: Option<&Outline>,
) -> Diagnostic {
    let src = source.text();
    let (found, _) = token_at(src, start);
    let d = match e {
        RonError::NoSuchStructField {
            expected,
            found,
            outer,
        } => {
            let within = outer
                .as_deref()
                .map(|o| format!(" in `{}`", type_words(o)))
                .unwrap_or_default();
            let d = located(
                source,
                ErrorKind::Parse,
                start,
                end,
                format!("unknown field `{found}`{within}"),
            )
            .with_label("unknown field");
            match nearest(found, expected.iter().copied()) {
                Some(s) => d.with_help(format!("did you mean `{s}`?")),
                None => d.with_note(format!("expected one of {}", list_names(expected))),
            }
        }
        RonError::NoSuchEnumVariant {
            expected,
            found,
            outer,
        } => {
            let what = outer.as_deref().map(type_words).unwrap_or("variant");
            let d = located(
                source,
                ErrorKind::Parse,
                start,
                end,
                format!("unknown {what} kind `{found}`"),
            )
            .with_label(format!("not a {what} kind"));
            let d = d.with_note(format!("expected one of {}", list_names(expected)));
            match nearest(found, expected.iter().copied()) {
                Some(s) => d.with_help(format!("did you mean `{s}`?")),
                None => d,
            }
        }
        RonError::MissingStructField { field, outer } => {
            let within = outer
                .as_deref()
                .map(|o| format!(" in `{}`", type_words(o)))
                .unwrap_or_default();
            // ron points at the closing bracket; point at the item's name instead if we can.
            let (s, e) = outline
                .and_then(|o| innermost_named(o.root(), start))
                .and_then(|n| n.name_span().cloned())
                .map_or((start, end), |r| (r.start, r.end));
            located(
                source,
                ErrorKind::Parse,
                s,
                e,
                format!("missing field `{field}`{within}"),
            )
            .with_label(format!("`{field}` is required"))
        }
        RonError::DuplicateStructField { field, outer } => {
            let within = outer
                .as_deref()
                .map(|o| format!(" in `{}`", type_words(o)))
                .unwrap_or_default();
            located(
                source,
                ErrorKind::Parse,
                start,
                end,
                format!("field `{field}` is given twice{within}"),
            )
            .with_label("second definition")
        }
        RonError::InvalidValueForType { expected, found } => located(
            source,
            ErrorKind::Parse,
            start,
            end,
            format!("expected {expected}, found {found}"),
        )
        .with_label(format!("expected {expected}")),
        RonError::ExpectedDifferentLength { expected, found } => located(
            source,
            ErrorKind::Parse,
            start,
            end,
            format!("expected {expected}, found {found} elements"),
        )
        .with_label(format!("expected {expected}")),
        RonError::ExpectedFloat => located(
            source,
            ErrorKind::Parse,
            start,
            end,
            format!("expected a number, found {found}"),
        )
        .with_label("expected a number"),
        RonError::ExpectedInteger => located(
            source,
            ErrorKind::Parse,
            start,
            end,
            format!("expected a whole number, found {found}"),
        )
        .with_label("expected a whole number"),
        RonError::IntegerOutOfBounds => located(
            source,
            ErrorKind::Parse,
            start,
            end,
            format!("number {found} is out of range"),
        )
        .with_label("out of range"),
        RonError::ExpectedString => located(
            source,
            ErrorKind::Parse,
            start,
            end,
            format!("expected a string in quotes, found {found}"),
        )
        .with_label("expected a string"),
        RonError::ExpectedBoolean => located(
            source,
            ErrorKind::Parse,
            start,
            end,
            format!("expected `true` or `false`, found {found}"),
        )
        .with_label("expected a boolean"),
        RonError::ExpectedDifferentStructName { expected, found } => located(
            source,
            ErrorKind::Parse,
            start,
            end,
            format!("expected `{expected}(...)`, found `{found}(...)`"),
        )
        .with_label(format!("expected `{expected}`")),
        other => located(
            source,
            ErrorKind::Parse,
            start,
            end,
            lower_first(&other.to_string()),
        )
        .with_label(format!("found {found}")),
    };
    // Name the variants a misspelled object or shader kind could have been.
    if let RonError::NoSuchEnumVariant {
        outer: None, found, ..
    } = e
        && let Some(s) = nearest(
            found,
            OBJECT_VARIANTS.iter().chain(SHADER_VARIANTS).copied(),
        )
    {
        return d.with_help(format!("did you mean `{s}`?"));
    }
    d
}

/// The innermost node with a name whose span contains `pos`.
fn innermost_named(root: &Node, pos: usize) -> Option<&Node> {
    let mut chain = Vec::new();
    collect_containing(root, pos, &mut chain);
    chain.into_iter().rev().find(|n| n.name_span().is_some())
}

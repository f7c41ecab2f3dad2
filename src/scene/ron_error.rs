//! Turning `ron`'s errors into diagnostics, and finding every one of them.
//!
//! `ron` stops at the first error, and what it calls a syntax error is sometimes a type
//! error in disguise (`640.5` where a whole number belongs reads as `640` followed by a
//! stray `.`). So whether the file's *syntax* is sound is judged by the [`Outline`], which
//! reads any RON without knowing the scene's types:
//!
//! * If the outline fails, the file has a syntax error. It is reported with what was
//!   expected at its place (and the bracket left open, for an unexpected end of file),
//!   after a data error `ron` found earlier in the file, if there is one.
//! * Otherwise the file is cut into its items (the camera, the image, the background, each
//!   light, each named shader, each object) and each is deserialised on its own: every
//!   broken item is reported, at its own line and column, with its path. The items that
//!   did parse are assembled into a partial scene for the semantic checks of the factory
//!   layer, with [`Gaps`] saying what was left out, so that one run reports both a typo in
//!   one object and a negative radius in another.

use super::build::Gaps;
use super::diagnostic::Diagnostic;
use super::format::{
    CameraDef, ImageDef, LightDef, ObjectDef, RgbDef, SceneDef, ShaderDef, names_of, shader_fields,
};
use super::load::{Locator, span_location};
use super::outline::{Node, NodeKind, Outline, OutlineError};
use super::path::ScenePath;
use super::source::SourceText;
use super::suggest::nearest;
use crate::error::ErrorKind;
use crate::scene::format::NamedMap;
use ron::error::{Error as RonError, SpannedError};
use serde::de::DeserializeOwned;
use std::cell::OnceCell;

/// What is wrong with a file that `ron` refused.
pub(crate) struct Diagnosis {
    /// The problems, in file order.
    pub diagnostics: Vec<Diagnostic>,
    /// The items that did parse, to be checked further, and what is missing from them.
    pub partial: Option<(SceneDef, Gaps)>,
}

/// Every diagnostic for a file that `ron` refused with `err`.
pub(crate) fn diagnose(
    source: &SourceText,
    err: &SpannedError,
    outline: &OnceCell<Option<Outline>>,
) -> Diagnosis {
    let locator = Locator { source, outline };
    let start = skip_trivia(
        source.text(),
        source.offset_of(err.span.start.line, err.span.start.col),
    );
    let end = source.offset_of(err.span.end.line, err.span.end.col);
    let Some(outline) = locator.outline() else {
        let outline_err = Outline::parse(source.text()).err();
        let mut diagnostics = syntax_mode(source, err, outline_err.as_ref());
        super::load::sort_in_file_order(&mut diagnostics);
        return Diagnosis {
            diagnostics,
            partial: None,
        };
    };
    let mut reader = Reader {
        source,
        outline,
        diagnostics: Vec::new(),
        gaps: Gaps::default(),
    };
    let def = reader.scene();
    let mut diagnostics = reader.diagnostics;
    if diagnostics.is_empty() {
        // ron refused the file as a whole, though every item reads on its own.
        diagnostics.push(explain(source, Some(outline), &err.code, start, end));
        return Diagnosis {
            diagnostics,
            partial: None,
        };
    }
    super::load::sort_in_file_order(&mut diagnostics);
    Diagnosis {
        diagnostics,
        partial: def.map(|def| (def, reader.gaps)),
    }
}

/// The diagnostics for a file whose syntax is broken (`outline_err` is where the outline
/// failed, if it did).
fn syntax_mode(
    source: &SourceText,
    err: &SpannedError,
    outline_err: Option<&OutlineError>,
) -> Vec<Diagnostic> {
    let src = source.text();
    if src[skip_trivia(src, 0)..].is_empty() {
        return vec![
            located(
                source,
                ErrorKind::Parse,
                src.len(),
                src.len(),
                "the scene file is empty, expected `Scene(...)`".into(),
            )
            .with_label("expected `Scene(`")
            .with_help("a scene file holds one `Scene(camera: (...), image: (...), ...)`"),
        ];
    }
    let raw = source.offset_of(err.span.start.line, err.span.start.col);
    let pos = if matches!(err.code, RonError::Eof | RonError::ExpectedStringEnd) {
        raw
    } else {
        skip_trivia(src, raw)
    };
    let from_ron = if is_syntax(&err.code) {
        Some(syntax(source, &err.code, pos, raw, outline_err))
    } else if field_before_paren(src, pos) {
        // `shader: "blue",  Sphere(` read as a field named `Sphere`: a `)` is missing, which
        // the outline reports better.
        None
    } else {
        let end = source.offset_of(err.span.end.line, err.span.end.col);
        Some(explain(source, None, &err.code, pos, end))
    };
    let from_outline = outline_err.map(|e| outline_syntax(source, e));
    match (from_ron, from_outline) {
        (Some(_), Some((o, offset)))
            if offset == pos
                && matches!(
                    err.code,
                    RonError::ExpectedComma
                        | RonError::ExpectedStructLikeEnd
                        | RonError::ExpectedArrayEnd
                        | RonError::ExpectedMapEnd
                ) =>
        {
            // Both saw the same place; the outline knows which bracket it is in.
            vec![o]
        }
        (Some(d), Some((o, offset))) => {
            // The outline's error is a second problem only if it lies on a later line.
            let later = source.line_col(offset).0 > source.line_col(pos).0
                && !matches!(err.code, RonError::Eof);
            if later { vec![d, o] } else { vec![d] }
        }
        (Some(d), None) => vec![d],
        (None, Some((o, _))) => vec![o],
        (None, None) => vec![explain(source, None, &err.code, pos, pos + 1)],
    }
}

/// Whether `pos` is at an identifier followed by `(` (not by `:`).
fn field_before_paren(src: &str, pos: usize) -> bool {
    let rest = &src[pos.min(src.len())..];
    let len = rest
        .find(|c: char| !(c.is_alphanumeric() || c == '_'))
        .unwrap_or(rest.len());
    len > 0 && rest[skip_trivia(rest, len)..].starts_with('(')
}

/// The outline's syntax error as a diagnostic, and its offset.
fn outline_syntax(source: &SourceText, e: &OutlineError) -> (Diagnostic, usize) {
    let src = source.text();
    let innermost = e.open.last();
    if e.message.starts_with("expected `:` after field name") && src[e.offset..].starts_with('(') {
        // `Sphere(a: 1, b: 2,  Sphere(` : the first `(` was not closed.
        let name_end = src[..e.offset].trim_end_matches(is_ws).len();
        let name_start = after_last(&src[..name_end], |c| !(c.is_alphanumeric() || c == '_'));
        let name = &src[name_start..name_end];
        let mut d = located(
            source,
            ErrorKind::Parse,
            name_start,
            name_end,
            format!("expected a field name, found `{name}(`"),
        )
        .with_label("expected `field: value` or `)`");
        if let Some(open) = innermost {
            let owner = bracket_owner(src, open.start, open.bracket);
            d = d
                .with_related(
                    span_location(source, open.bracket, open.bracket + 1),
                    "this `(` is not closed",
                )
                .with_help(format!(
                    "is a `)` missing at the end of the `{owner}` on line {}?",
                    source.line_col(open.bracket).0
                ));
        }
        return (d, name_start);
    }
    if e.message.starts_with("unclosed") {
        let bracket = src[e.offset..].chars().next().unwrap_or('(');
        let close = closing(bracket);
        let d = located(
            source,
            ErrorKind::Parse,
            e.offset,
            e.offset + bracket.len_utf8(),
            format!("unexpected end of file, expected `{close}`"),
        )
        .with_label(format!("this `{bracket}` is never closed"));
        return (d, e.offset);
    }
    let (found, len) = token_at(src, e.offset);
    let label = e.message.split(", found").next().unwrap_or("").to_owned();
    let label = match label.strip_suffix(" after a field value") {
        Some(l) => l.to_owned(),
        None => label,
    };
    let mut d = located(
        source,
        ErrorKind::Parse,
        e.offset,
        e.offset + len,
        if e.message.contains(", found") {
            e.message.clone()
        } else {
            format!("{}, found {found}", e.message)
        },
    );
    if !label.is_empty() {
        d = d.with_label(label);
    }
    if e.message.starts_with("expected `,` or") {
        let before = previous_token(src, e.offset);
        let after_value =
            before.ends_with(|c: char| c.is_alphanumeric() || matches!(c, '"' | ')' | ']' | '}'));
        let next = src[e.offset..].chars().next();
        if after_value && next.is_some_and(starts_value) {
            d = d.with_help("is a `,` missing after the previous value?");
        } else if let (Some(c @ (')' | ']' | '}')), Some(open)) = (next, innermost) {
            let b = src[open.bracket..].chars().next().unwrap_or('(');
            if closing(b) != c {
                d = d.with_related(
                    span_location(source, open.bracket, open.bracket + 1),
                    format!("this `{b}` is still open"),
                );
                d.help = Some(format!(
                    "`{c}` cannot close the `{b}`: is a `{}` missing, or is this `{c}` one too many?",
                    closing(b)
                ));
            } else if e.message.contains("after a list item") || b == '[' {
                d.help = Some(format!("remove the extra `{c}`"));
            }
        }
    }
    (d, e.offset)
}

/// Whether `c` can start a value (a name, a number, a string, a bracket).
fn starts_value(c: char) -> bool {
    c.is_alphanumeric() || matches!(c, '"' | '(' | '[' | '{' | '-' | '+' | '_' | '.' | '\'')
}

/// The closing bracket of `open`.
fn closing(open: char) -> char {
    match open {
        '[' => ']',
        '{' => '}',
        _ => ')',
    }
}

/// How a bracket's value reads: `Sphere(` or `(`.
fn bracket_owner(src: &str, start: usize, bracket: usize) -> String {
    let name = src.get(start..bracket).unwrap_or("").trim();
    let b = src[bracket..].chars().next().unwrap_or('(');
    format!("{name}{b}")
}

/// The extensions `#![enable(...)]` may name.
const KNOWN_EXTENSIONS: &[&str] = &[
    "implicit_some",
    "unwrap_newtypes",
    "unwrap_variant_newtypes",
    "explicit_struct_names",
];

/// The ron options matching the file's `#![enable(...)]` header, for reading its items.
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
fn parse_piece<T: DeserializeOwned>(
    source: &SourceText,
    outline: &Outline,
    node: &Node,
) -> Result<T, Box<Diagnostic>> {
    let text = node.text(source.text());
    let err = match options(outline).from_str::<T>(text) {
        Ok(v) => return Ok(v),
        Err(e) => e,
    };
    let local = SourceText::new("", text);
    let start = node.span.start + local.offset_of(err.span.start.line, err.span.start.col);
    let end = node.span.start + local.offset_of(err.span.end.line, err.span.end.col);
    let start = skip_trivia(source.text(), start).min(node.span.end);
    if let RonError::Message(m) = &err.code
        && m.contains("untagged enum ShaderRef")
    {
        return Err(Box::new(shader_ref_problem(source, outline, start)));
    }
    Err(Box::new(explain(
        source,
        Some(outline),
        &err.code,
        start,
        end,
    )))
}

/// Reads a scene file item by item.
struct Reader<'a> {
    source: &'a SourceText,
    outline: &'a Outline,
    diagnostics: Vec<Diagnostic>,
    gaps: Gaps,
}

impl Reader<'_> {
    /// `node` as a `T`, or `None` with its problem recorded.
    fn piece<T: DeserializeOwned>(&mut self, node: &Node) -> Option<T> {
        match parse_piece::<T>(self.source, self.outline, node) {
            Ok(v) => Some(v),
            Err(d) => {
                self.diagnostics.push(*d);
                self.refer_from(node);
                None
            }
        }
    }

    /// Records every string inside `node` as a possible shader name in use.
    fn refer_from(&mut self, node: &Node) {
        let src = self.source.text();
        let mut stack = vec![node];
        while let Some(n) = stack.pop() {
            if matches!(n.kind, NodeKind::Atom) {
                let t = n.text(src);
                if let Some(s) = t.strip_prefix('"').and_then(|t| t.strip_suffix('"')) {
                    self.gaps.referenced.push(s.to_owned());
                }
            }
            stack.extend(n.children());
        }
    }

    fn error(&mut self, start: usize, end: usize, message: String) -> &mut Diagnostic {
        let d = located(self.source, ErrorKind::Parse, start, end, message);
        self.diagnostics.push(d);
        self.diagnostics.last_mut().expect("just pushed")
    }

    /// The scene's items that parse, each problem recorded on the way.
    fn scene(&mut self) -> Option<SceneDef> {
        let outline = self.outline;
        let src = self.source.text();
        let root = outline.root();
        let fields = match &root.kind {
            NodeKind::Struct { fields, .. } => fields.as_slice(),
            NodeKind::Tuple { items, .. } if items.is_empty() => &[],
            _ => {
                let found = describe_node(src, root);
                let span = head(root);
                self.error(
                    span.0,
                    span.1,
                    format!(
                        "expected the scene `Scene(camera: ..., image: ..., ...)`, found {found}"
                    ),
                )
                .label = Some("expected `Scene(`".into());
                if matches!(root.kind, NodeKind::Map(_)) {
                    let d = self.diagnostics.last_mut().expect("just pushed");
                    d.help = Some(JSON_HELP.into());
                }
                return None;
            }
        };
        // Extensions ron does not know: `options` leaves them out, ron refuses them.
        let header = &src[..root.span.start];
        for e in outline.extensions() {
            if KNOWN_EXTENSIONS.contains(&e.as_str()) {
                continue;
            }
            let at = header.rfind(e.as_str()).unwrap_or(0);
            let d = self.error(at, at + e.len(), format!("unknown RON extension `{e}`"));
            d.label = Some("unknown extension".into());
            d.notes.push(format!(
                "RON's extensions are {}",
                list_names(KNOWN_EXTENSIONS)
            ));
            if let Some(s) = nearest(e, KNOWN_EXTENSIONS.iter().copied()) {
                d.help = Some(format!("did you mean `{s}`?"));
            }
        }
        if let Some(name) = root.name(src)
            && name != "Scene"
        {
            let span = root.name_span().cloned().unwrap_or(root.span.clone());
            let d = self.error(
                span.start,
                span.end,
                format!("expected the scene to start with `Scene(`, found `{name}(`"),
            );
            d.label = Some("expected `Scene`".into());
            if nearest(name, ["Scene"]).is_some() {
                d.help = Some("did you mean `Scene`?".into());
            }
        }
        let mut def = SceneDef {
            camera: stand_in_camera(),
            image: ImageDef {
                width: 1,
                height: 1,
                samples: 1,
                pattern: Default::default(),
                transfer: Default::default(),
                adaptive: None,
                ray_depth: 4,
            },
            background: RgbDef(0.0, 0.0, 0.0),
            lights: Vec::new(),
            shaders: NamedMap::default(),
            objects: Vec::new(),
        };
        let mut seen: Vec<&str> = Vec::new();
        let (mut camera, mut image) = (false, false);
        for field in fields {
            let name = field.name.as_str();
            if let Some(first) = fields.iter().find(|f| f.name == name)
                && seen.contains(&name)
            {
                let first = span_location(self.source, first.name_span.start, first.name_span.end);
                let d = self.error(
                    field.name_span.start,
                    field.name_span.end,
                    format!("field `{name}` is given twice in the scene"),
                );
                d.label = Some("given again here".into());
                d.related.push(super::diagnostic::Related {
                    location: Some(first),
                    path: ScenePath::root(),
                    label: "first given here".into(),
                });
                self.refer_from(&field.value);
                continue;
            }
            seen.push(name);
            let value = &field.value;
            match name {
                "camera" => {
                    if let Some(c) = self.piece::<CameraDef>(value) {
                        def.camera = c;
                        camera = true;
                    }
                }
                "image" => {
                    if let Some(i) = self.piece::<ImageDef>(value) {
                        def.image = i;
                        image = true;
                    }
                }
                "background" => {
                    if let Some(b) = self.piece::<RgbDef>(value) {
                        def.background = b;
                    }
                }
                "lights" => {
                    for (i, item) in self.list(value, "lights").into_iter().enumerate() {
                        if let Some(l) = item.and_then(|n| self.piece::<LightDef>(n)) {
                            def.lights.push(l);
                            self.gaps.light_index.push(i);
                        }
                    }
                }
                "objects" => match self.list_items(value, "objects") {
                    Some(items) => {
                        for (i, n) in items.iter().enumerate() {
                            if let Some(o) = self.piece::<ObjectDef>(n) {
                                def.objects.push(o);
                                self.gaps.object_index.push(i);
                            }
                        }
                    }
                    None => self.gaps.no_objects = true,
                },
                "shaders" => self.shader_map(value, &mut def.shaders),
                other => {
                    let d = self.error(
                        field.name_span.start,
                        field.name_span.end,
                        format!("unknown field `{other}` in the scene"),
                    );
                    d.label = Some("unknown field".into());
                    match nearest(other, names_of::<SceneDef>().iter().copied()) {
                        Some(s) => d.help = Some(format!("did you mean `{s}`?")),
                        None => d.notes.push(format!(
                            "the scene's fields are {}",
                            list_names(names_of::<SceneDef>())
                        )),
                    }
                    self.refer_from(value);
                }
            }
        }
        for (required, present, help) in [
            (
                "camera",
                seen.contains(&"camera"),
                "add `camera: (position: (0, 0, -10), look_at: (0, 0, 0), up: (0, 1, 0), distance: 1, width: 1, height: 1)`",
            ),
            (
                "image",
                seen.contains(&"image"),
                "add `image: (width: 640, height: 480, samples: 1)`",
            ),
        ] {
            if !present {
                let (s, e) = head(root);
                let d = self.error(s, e, format!("the scene has no `{required}`"));
                d.label = Some(format!("`{required}` is missing"));
                d.help = Some(help.into());
            }
        }
        self.gaps.no_camera = !camera;
        // Without the real image settings nothing depends on the stand-in; without the
        // camera, only the camera warnings do (see `Gaps::no_camera`).
        let _ = image;
        Some(def)
    }

    /// The items of a list field, or `None` (reported) if the value is not a list.
    fn list_items<'n>(&mut self, node: &'n Node, field: &str) -> Option<&'n [Node]> {
        match &node.kind {
            NodeKind::List(items) => Some(items),
            _ => {
                let found = describe_node(self.source.text(), node);
                let (s, e) = first_line(self.source.text(), node);
                let d = self.error(
                    s,
                    e,
                    format!("`{field}` must be a list `[...]`, found {found}"),
                );
                d.label = Some("expected `[`".into());
                d.path = ScenePath::root().field(field);
                self.refer_from(node);
                None
            }
        }
    }

    /// Like [`Reader::list_items`], as options to iterate over.
    fn list<'n>(&mut self, node: &'n Node, field: &str) -> Vec<Option<&'n Node>> {
        self.list_items(node, field)
            .map(|items| items.iter().map(Some).collect())
            .unwrap_or_default()
    }

    fn shader_map(&mut self, node: &Node, out: &mut NamedMap<ShaderDef>) {
        let src = self.source.text();
        let NodeKind::Map(entries) = &node.kind else {
            let found = describe_node(src, node);
            let (s, e) = first_line(src, node);
            let d = self.error(
                s,
                e,
                format!("`shaders` must be a map `{{ \"name\": shader, ... }}`, found {found}"),
            );
            d.label = Some("expected `{`".into());
            d.path = ScenePath::root().field("shaders");
            self.gaps.no_shaders = true;
            self.refer_from(node);
            return;
        };
        let mut names: std::collections::HashMap<&str, (usize, usize)> = Default::default();
        for entry in entries {
            let key_text = entry.key.text(src);
            if !key_text.starts_with('"') {
                let d = self.error(
                    entry.key.span.start,
                    entry.key.span.end,
                    format!("a shader name must be a string in quotes, found `{key_text}`"),
                );
                d.label = Some("expected a string".into());
                d.help = Some(format!(
                    "write the name in quotes: \"{}\"",
                    key_text.trim_matches('"')
                ));
                if let Some(k) = &entry.key_text {
                    self.gaps.broken_shaders.push(k.clone());
                }
                self.refer_from(&entry.value);
                continue;
            }
            let name = entry.key_text.as_deref().unwrap_or("");
            if let Some(&(s, e)) = names.get(name) {
                let first = span_location(self.source, s, e);
                let d = self.error(
                    entry.key.span.start,
                    entry.key.span.end,
                    format!("shader `{name}` is defined twice"),
                );
                d.label = Some("defined again here".into());
                d.help = Some("give each shader its own name".into());
                d.path = ScenePath::root().field("shaders").key(name);
                d.related.push(super::diagnostic::Related {
                    location: Some(first),
                    path: ScenePath::root(),
                    label: "first defined here".into(),
                });
                self.refer_from(&entry.value);
                continue;
            }
            names.insert(name, (entry.key.span.start, entry.key.span.end));
            match self.piece::<ShaderDef>(&entry.value) {
                Some(s) => out.0.push((name.to_owned(), s)),
                None => self.gaps.broken_shaders.push(name.to_owned()),
            }
        }
    }
}

/// A valid camera standing in for one that failed to parse.
fn stand_in_camera() -> CameraDef {
    use super::format::Vec3Def;
    CameraDef {
        position: Vec3Def(0.0, 0.0, -1.0),
        look_at: Vec3Def(0.0, 0.0, 0.0),
        up: Vec3Def(0.0, 1.0, 0.0),
        distance: 1.0,
        width: 1.0,
        height: 1.0,
        handedness: Default::default(),
    }
}

/// The nodes containing `pos` from the root inwards, each with the field name (or map key)
/// it is the value of, and whether it is an item of a list.
fn chain_at<'n>(outline: &'n Outline, src: &str, pos: usize) -> Vec<(Option<String>, &'n Node)> {
    let contains = |n: &Node| n.span.start <= pos && pos < n.span.end.max(n.span.start + 1);
    let mut chain = vec![(None, outline.root())];
    loop {
        let (_, node) = *chain.last().expect("starts with the root");
        let node = outline.unwrap_some(node);
        let next = match &node.kind {
            NodeKind::Struct { fields, .. } => fields
                .iter()
                .find(|f| contains(&f.value))
                .map(|f| (Some(f.name.clone()), &f.value)),
            NodeKind::Tuple { items, .. } | NodeKind::List(items) => {
                items.iter().find(|n| contains(n)).map(|n| (None, n))
            }
            NodeKind::Map(entries) => entries.iter().find_map(|e| {
                if contains(&e.value) {
                    Some((
                        Some(e.key_text.clone().unwrap_or_else(|| e.key.text(src).into())),
                        &e.value,
                    ))
                } else if contains(&e.key) {
                    Some((None, &e.key))
                } else {
                    None
                }
            }),
            NodeKind::Atom => None,
        };
        match next {
            Some(n) => chain.push(n),
            None => return chain,
        }
    }
}

/// The scene path of the value at byte `pos`: struct fields, list items and map keys, not
/// the items of tuples (`objects[2].center`, not `objects[2].center[1]`).
fn path_at(outline: &Outline, src: &str, pos: usize) -> ScenePath {
    let mut path = ScenePath::root();
    let chain = chain_at(outline, src, pos);
    for w in chain.windows(2) {
        let parent = outline.unwrap_some(w[0].1);
        let (name, child) = &w[1];
        match (&parent.kind, name) {
            (NodeKind::Struct { .. }, Some(n)) => path = path.field(n),
            (NodeKind::Map(_), Some(k)) => path = path.key(k),
            (NodeKind::List(items), _) => {
                let Some(i) = items.iter().position(|n| std::ptr::eq(n, *child)) else {
                    break;
                };
                path = path.index(i);
            }
            _ => break,
        }
    }
    path
}

/// What is wrong with a value that should have been a shader (a name or a definition),
/// for an untagged-enum failure reported at `pos`.
fn shader_ref_problem(source: &SourceText, outline: &Outline, pos: usize) -> Diagnostic {
    let src = source.text();
    let chain = chain_at(outline, src, pos);
    // The innermost value of a shader field (or an item of a sphere list's `shaders`).
    let at = chain.iter().enumerate().rev().find(|(i, (name, _))| {
        name.as_deref()
            .is_some_and(|n| shader_fields().contains(&n))
            || (*i >= 1
                && chain[i - 1].0.as_deref() == Some("shaders")
                && matches!(chain[i - 1].1.kind, NodeKind::List(_)))
    });
    let Some((_, (_, node))) = at else {
        let (found, len) = token_at(src, pos);
        return located(
            source,
            ErrorKind::Parse,
            pos,
            pos + len,
            format!("expected a shader, found {found}"),
        )
        .with_label("expected a shader");
    };
    let node = *node;
    let path = path_at(outline, src, node.span.start);
    let mut d = match node.name(src) {
        Some(name) if names_of::<ShaderDef>().contains(&name) => {
            match parse_piece::<ShaderDef>(source, outline, node) {
                Err(d) => return *d,
                // Should not happen: the variant reads on its own.
                Ok(_) => not_a_shader(source, node),
            }
        }
        Some("Some") => {
            let inner = node.item(0).map_or("", |n| n.text(src));
            let span = head(node);
            located(
                source,
                ErrorKind::Parse,
                span.0,
                span.1,
                format!("expected a shader, found `Some({})`", short(inner)),
            )
            .with_label("`Some(...)` is not needed here")
            .with_help(format!("write the shader itself: `{}`", short(inner)))
        }
        Some(name) => {
            let span = head(node);
            let mut d = located(
                source,
                ErrorKind::Parse,
                span.0,
                span.1,
                format!("unknown shader kind `{name}`"),
            )
            .with_label("not a shader kind")
            .with_note(format!(
                "shaders are {}, or the name of one in `shaders`",
                list_names(names_of::<ShaderDef>())
            ));
            if let Some(s) = nearest(name, names_of::<ShaderDef>().iter().copied()) {
                d = d.with_help(format!("did you mean `{s}`?"));
            }
            d
        }
        None => not_a_shader(source, node),
    };
    d.path = path;
    d
}

/// The help for a scene written as JSON (a top-level `{ ... }`).
const JSON_HELP: &str = "scene files are RON, not JSON: write `Scene(camera: (...), image: (...), \
    objects: [...])`, field names without quotes; schema/scene.schema.json lists every field \
    and its type (README, \"Editor support\")";

fn not_a_shader(source: &SourceText, node: &Node) -> Diagnostic {
    let src = source.text();
    let (s, e) = first_line(src, node);
    let text = node.text(src);
    let mut d = located(
        source,
        ErrorKind::Parse,
        s,
        e,
        format!("expected a shader, found {}", describe_node(src, node)),
    )
    .with_label("expected a shader");
    d.help = Some(
        if matches!(node.kind, NodeKind::Atom) && text.starts_with(|c: char| c.is_alphabetic()) {
            format!("a shader's name is written in quotes: \"{text}\"")
        } else {
            "name a shader in quotes (\"floor\"), or write one in place, such as `SingleColor((1, 1, 1))`".into()
        },
    );
    d
}

/// A diagnostic of `kind` at byte span `start..end`.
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

/// `` `a`, `b` and `c` ``.
fn list_names(names: &[&str]) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("`{n}`")).collect();
    match quoted.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} and {last}", rest.join(", ")),
        _ => quoted.join(""),
    }
}

/// At most 40 chars of the first line of `text`.
fn short(text: &str) -> String {
    let first_line = text.lines().next().unwrap_or("");
    if first_line.chars().count() > 40 || text.contains('\n') {
        let s: String = first_line.chars().take(40).collect();
        format!("{}...", s.trim_end())
    } else {
        first_line.to_owned()
    }
}

/// The offset just after the last char of `s` that matches `f` (0 if none does).
fn after_last(s: &str, f: impl Fn(char) -> bool) -> usize {
    s.char_indices()
        .rev()
        .find(|&(_, c)| f(c))
        .map_or(0, |(i, c)| i + c.len_utf8())
}

fn is_ws(c: char) -> bool {
    c.is_whitespace()
}

/// The offset of the first byte from `pos` that is not whitespace or a comment.
fn skip_trivia(src: &str, pos: usize) -> usize {
    let mut pos = pos.min(src.len());
    while !src.is_char_boundary(pos) {
        pos -= 1;
    }
    loop {
        let rest = &src[pos..];
        let trimmed = rest.trim_start_matches(is_ws);
        pos += rest.len() - trimmed.len();
        if trimmed.starts_with("//") {
            pos += trimmed.find('\n').unwrap_or(trimmed.len());
        } else if trimmed.starts_with("/*") {
            match trimmed.find("*/") {
                Some(i) => pos += i + 2,
                None => return pos,
            }
        } else {
            return pos;
        }
    }
}

/// The token at byte `pos`, described for "found ...", and its length in bytes (0 at the end
/// of the file).
fn token_at(src: &str, pos: usize) -> (String, usize) {
    let rest = &src[pos.min(src.len())..];
    let Some(c) = rest.chars().next() else {
        return ("end of file".into(), 0);
    };
    if c == '"' {
        let mut escaped = false;
        let mut end = None;
        for (i, ch) in rest.char_indices().skip(1) {
            match ch {
                '\n' => break,
                '\\' if !escaped => escaped = true,
                '"' if !escaped => {
                    end = Some(i + 1);
                    break;
                }
                _ => escaped = false,
            }
        }
        let len = end.unwrap_or_else(|| rest.find('\n').unwrap_or(rest.len()));
        return (format!("`{}`", short(&rest[..len])), len);
    }
    if c.is_alphanumeric() || c == '_' || ((c == '-' || c == '+' || c == '.') && rest.len() > 1) {
        let len: usize = rest
            .char_indices()
            .take_while(|&(_, c)| c.is_alphanumeric() || matches!(c, '_' | '.' | '-' | '+'))
            .map(|(_, c)| c.len_utf8())
            .sum();
        if len > 0 {
            return (format!("`{}`", &rest[..len]), len);
        }
    }
    if c == '\n' || c == '\r' {
        ("end of line".into(), 0)
    } else {
        (format!("`{c}`"), c.len_utf8())
    }
}

/// How a value reads in "found ...": `` `"one"` ``, `` `(0, 1)` ``, `` `Sphere(...)` ``.
fn describe_node(src: &str, node: &Node) -> String {
    let text = node.text(src);
    match &node.kind {
        NodeKind::Atom => format!("`{}`", short(text)),
        NodeKind::List(_) if text.len() > 40 || text.contains('\n') => "a list `[...]`".into(),
        NodeKind::Map(_) if text.len() > 40 || text.contains('\n') => "a map `{...}`".into(),
        _ if text.len() <= 40 && !text.contains('\n') => format!("`{text}`"),
        _ => match node.name(src) {
            Some(name) => format!("`{name}(...)`"),
            None => "`(...)`".into(),
        },
    }
}

/// Where a value's head is: the name of `Sphere(...)`, else its first bracket or token.
fn head(node: &Node) -> (usize, usize) {
    match node.name_span() {
        Some(n) => (n.start, n.end),
        None if matches!(node.kind, NodeKind::Atom) => (node.span.start, node.span.end),
        None => (node.span.start, node.span.start + 1),
    }
}

/// A node's span cut to its first line.
fn first_line(src: &str, node: &Node) -> (usize, usize) {
    let text = node.text(src);
    let len = text.find('\n').unwrap_or(text.len());
    (
        node.span.start,
        node.span.start + len.max(1).min(text.len().max(1)),
    )
}

/// Whether ron's error is about the text's syntax rather than its types.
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
            | RonError::IntegerOutOfBounds
            | RonError::ExpectedStructName(_)
    )
}

/// The text just before `pos`, without trailing whitespace and comments: the end of the
/// previous token.
fn previous_token(src: &str, pos: usize) -> &str {
    src[..pos.min(src.len())].trim_end_matches(is_ws)
}

/// A syntax error at byte `pos` (`raw` before skipping whitespace): what was expected there
/// and what was found.
fn syntax(
    source: &SourceText,
    e: &RonError,
    pos: usize,
    raw: usize,
    outline_err: Option<&OutlineError>,
) -> Diagnostic {
    let src = source.text();
    let (found, len) = token_at(src, pos);
    let before = previous_token(src, pos);
    let after_value = before.ends_with(|c: char| {
        c.is_alphanumeric() || matches!(c, '"' | ')' | ']' | '}' | '\'' | '_' | '.')
    });
    let innermost = outline_err.and_then(|o| o.open.last().copied());
    let mut help = None;
    let mut related = None;
    let (message, label) = match e {
        RonError::Eof => {
            let unclosed = outline_err
                .filter(|o| o.message.starts_with("unclosed"))
                .map(|o| o.offset)
                .or(innermost.map(|o| o.bracket));
            match unclosed {
                Some(b) => {
                    let bracket = src[b..].chars().next().unwrap_or('(');
                    related = Some((
                        span_location(source, b, b + 1),
                        format!("this `{bracket}` is never closed"),
                    ));
                    (
                        format!("unexpected end of file, expected `{}`", closing(bracket)),
                        "the file ends here".to_owned(),
                    )
                }
                None => (
                    "unexpected end of file".to_owned(),
                    "the file ends here".to_owned(),
                ),
            }
        }
        RonError::ExpectedComma
        | RonError::ExpectedStructLikeEnd
        | RonError::ExpectedArrayEnd
        | RonError::ExpectedMapEnd
        | RonError::ExpectedOptionEnd => {
            if let Some(d) = number_problem(source, pos) {
                return d;
            }
            let expected = match e {
                RonError::ExpectedComma => "`,`",
                RonError::ExpectedArrayEnd => "`,` or `]`",
                RonError::ExpectedMapEnd => "`,` or `}`",
                _ => "`,` or `)`",
            };
            let starts_value = src[pos..].starts_with(|c: char| {
                c.is_alphanumeric() || matches!(c, '"' | '(' | '[' | '{' | '-' | '_')
            });
            help = if after_value && starts_value {
                Some("is a `,` missing after the previous value?".to_owned())
            } else if src[pos..].starts_with([';', '.', '|']) {
                Some("values are separated by `,`".to_owned())
            } else {
                None
            };
            (
                format!("expected {expected}, found {found}"),
                format!("expected {expected}"),
            )
        }
        RonError::ExpectedMapColon => {
            if let Some(inner) = before.strip_suffix('"') {
                let start = inner.rfind('"').unwrap_or(0);
                let key = &before[start..];
                if key.contains([':', '(', ',', '\n']) {
                    let (line, _) = source.line_col(pos);
                    let (key_line, _) = source.line_col(start);
                    let runs = if key_line == line {
                        "the name that starts here ends just before the error".to_owned()
                    } else {
                        format!("the name that starts here runs to line {line}")
                    };
                    related = Some((span_location(source, start, start + 1), runs));
                    help = Some("is the closing `\"` of this name missing?".to_owned());
                }
            }
            let after = if before.ends_with('"') {
                "a shader name"
            } else {
                "a field name"
            };
            (
                format!("expected `:` after {after}, found {found}"),
                "expected `:`".to_owned(),
            )
        }
        RonError::ExpectedStringEnd => {
            let start = if src[raw.min(src.len())..].starts_with('"') {
                raw
            } else {
                src[..raw.min(src.len())].rfind('"').unwrap_or(raw)
            };
            return located(
                source,
                ErrorKind::Parse,
                start,
                start + 1,
                "unterminated string".into(),
            )
            .with_label("this string has no closing `\"`");
        }
        RonError::UnexpectedChar(c) => (
            format!("unexpected character `{c}`"),
            "not expected here".to_owned(),
        ),
        RonError::TrailingCharacters => {
            let end = previous_token(src, raw).len();
            if end > 0 {
                related = Some((
                    span_location(source, end - 1, end),
                    "the scene ends here".to_owned(),
                ));
            }
            help =
                Some("remove what follows the scene, or check the brackets before it".to_owned());
            (
                format!("unexpected {found} after the end of the scene"),
                "expected nothing more".to_owned(),
            )
        }
        RonError::UnclosedBlockComment => {
            let start = src[..pos.min(src.len())].rfind("/*").unwrap_or(pos);
            return located(
                source,
                ErrorKind::Parse,
                start,
                start + 2,
                "unclosed block comment".into(),
            )
            .with_label("this `/*` has no `*/`");
        }
        RonError::ExpectedAttributeEnd | RonError::ExpectedAttribute => (
            "malformed `#![...]` attribute".to_owned(),
            "expected `#![enable(...)]`".to_owned(),
        ),
        RonError::NoSuchExtension(x) => (
            format!("unknown RON extension `{x}`"),
            "unknown extension".to_owned(),
        ),
        RonError::InvalidEscape(m) => {
            // ron's span starts before the escape: find the first escape from there that is
            // not one of RON's.
            let mut backslash = pos;
            let mut chars = src[pos.min(src.len())..].char_indices();
            while let Some((i, c)) = chars.next() {
                if c == '\\' {
                    match chars.next() {
                        Some((_, 'n' | 'r' | 't' | '\\' | '"' | '\'' | '0' | 'x' | 'u' | '\n')) => {
                        }
                        _ => {
                            backslash = pos + i;
                            break;
                        }
                    }
                }
            }
            let escape: String = src[backslash..].chars().take(2).collect();
            return located(
                source,
                ErrorKind::Parse,
                backslash,
                backslash + escape.len(),
                format!("invalid escape `{escape}` in a string: {}", m.to_lowercase()),
            )
            .with_label("invalid escape")
            .with_help("write `\\\\` for a backslash, or `/` between folders; RON's escapes are \\n, \\r, \\t, \\\\, \\\", \\0, \\xNN and \\u{...}");
        }
        RonError::ExpectedIdentifier => (
            format!("expected a field name, found {found}"),
            "expected a field name".to_owned(),
        ),
        RonError::FloatUnderscore
        | RonError::UnderscoreAtBeginning
        | RonError::InvalidIntegerDigit { .. }
        | RonError::ExpectedFloat
        | RonError::ExpectedInteger => (
            format!("malformed number {found}"),
            "not a number".to_owned(),
        ),
        RonError::ExceededRecursionLimit => (
            "values are nested too deeply".to_owned(),
            "too deep".to_owned(),
        ),
        other => (lower_first(&other.to_string()), format!("found {found}")),
    };
    let mut d = located(source, ErrorKind::Parse, pos, pos + len, message).with_label(label);
    d.help = help;
    if let Some((l, label)) = related {
        d = d.with_related(l, label);
    }
    d
}

/// A number where a whole number belongs (`640.5`, `1e3`) that ron reads as a number
/// followed by a stray `.` or letter at `pos`.
fn number_problem(source: &SourceText, pos: usize) -> Option<Diagnostic> {
    let src = source.text();
    let rest = &src[pos..];
    if !(rest.starts_with(['.', 'e', 'E'])) {
        return None;
    }
    let before = &src[..pos];
    let start = after_last(before, |c| {
        !(c.is_ascii_digit() || c == '_' || c == '-' || c == '+')
    });
    if start == pos || !before[start..].chars().any(|c| c.is_ascii_digit()) {
        return None;
    }
    let len = rest
        .find(|c: char| !(c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-' | '+')))
        .unwrap_or(rest.len());
    let number = &src[start..pos + len];
    Some(
        located(
            source,
            ErrorKind::Parse,
            start,
            pos + len,
            format!("expected a whole number, found `{number}`"),
        )
        .with_label("expected a whole number"),
    )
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
        "SamplePattern" => "sample pattern",
        "Transfer" => "transfer",
        "Handedness" => "handedness",
        "CameraDef" => "camera",
        "ImageDef" => "image",
        "Scene" | "SceneDef" => "scene",
        other => other,
    }
}

/// What a type expects, in the words of the format: `a colour `(r, g, b)``.
fn expected_words(type_name: &str) -> Option<&'static str> {
    Some(match type_name {
        "RgbDef" => "a colour `(r, g, b)`",
        "Vec3Def" => "three numbers `(x, y, z)`",
        "CameraDef" => "the camera `(position: ..., look_at: ..., ...)`",
        "ImageDef" => "the image `(width: ..., height: ...)`",
        "Scene" | "SceneDef" => "`Scene(...)`",
        "f32" | "f64" | "a float" => "a number",
        "u32" | "u64" | "usize" | "an unsigned integer" | "an integer" => "a whole number",
        "a string" | "string" => "a string in quotes",
        "a boolean" | "bool" => "`true` or `false`",
        _ => return None,
    })
}

/// `"a" or "an"`, for a word.
fn article(word: &str) -> &'static str {
    if word.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    }
}

/// The innermost node at `pos` (`start <= pos < end`), if the outline is known.
fn node_at<'n>(outline: Option<&'n Outline>, src: &str, pos: usize) -> Option<&'n Node> {
    let outline = outline?;
    chain_at(outline, src, pos).last().map(|(_, n)| *n)
}

/// The value at `pos` for "found ...": the outline's node there if it starts there, else the
/// token; with the span to mark.
fn found_at(source: &SourceText, outline: Option<&Outline>, pos: usize) -> (String, usize, usize) {
    let src = source.text();
    if let Some(node) = node_at(outline, src, pos)
        && node.span.start == pos
    {
        let (s, e) = match node.kind {
            NodeKind::Atom => (node.span.start, node.span.end),
            _ => first_line(src, node),
        };
        return (describe_node(src, node), s, e);
    }
    let (found, len) = token_at(src, pos);
    (found, pos, pos + len)
}

/// A data error (or a type error that ron reports as syntax) at `start..end`, explained in
/// the words of the format; `outline` is the file's outline when its syntax is sound.
fn explain(
    source: &SourceText,
    outline: Option<&Outline>,
    e: &RonError,
    start: usize,
    end: usize,
) -> Diagnostic {
    let src = source.text();
    let (found, fs, fe) = found_at(source, outline, start);
    let at = |message: String, label: String| {
        located(source, ErrorKind::Parse, fs, fe, message).with_label(label)
    };
    let mut d = match e {
        RonError::NoSuchStructField {
            expected,
            found,
            outer,
        } => {
            let within = outer
                .as_deref()
                .map(|o| format!(" in `{}`", type_words(o)))
                .unwrap_or_default();
            let field_end = start + found.len().min(src.len() - start);
            let d = located(
                source,
                ErrorKind::Parse,
                start,
                field_end,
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
            let what = outer.as_deref().map_or("variant", type_words);
            // Objects, shaders and lights come in kinds; a handedness or a sample pattern is
            // one of a few words.
            let kinds = matches!(what, "object" | "shader" | "light" | "variant");
            let name_end = start + found.len().min(src.len() - start);
            let (message, label) = if kinds {
                (
                    format!("unknown {what} kind `{found}`"),
                    format!("not {} {what} kind", article(what)),
                )
            } else {
                let words: Vec<String> = expected.iter().map(|e| format!("`{e}`")).collect();
                (
                    format!("unknown {what} `{found}`"),
                    format!("expected {}", words.join(" or ")),
                )
            };
            let mut d =
                located(source, ErrorKind::Parse, start, name_end, message).with_label(label);
            if found == "Some" {
                d = d.with_help("`Some(...)` is not needed here: write the value itself");
            } else {
                d = match expected {
                    _ if !kinds => d,
                    [only] => d.with_note(format!("the only {what} kind is `{only}`")),
                    _ => d.with_note(format!("expected one of {}", list_names(expected))),
                };
                let candidates: Vec<&str> = if outer.is_none() {
                    names_of::<ObjectDef>()
                        .iter()
                        .chain(names_of::<ShaderDef>())
                        .copied()
                        .collect()
                } else {
                    expected.to_vec()
                };
                if let Some(s) = nearest(found, candidates) {
                    d = d.with_help(format!("did you mean `{s}`?"));
                }
            }
            d
        }
        RonError::MissingStructField { field, outer } => {
            let within = outer
                .as_deref()
                .filter(|o| !o.ends_with("Def") && *o != "Scene")
                .map(|o| format!(" in `{o}`"))
                .unwrap_or_default();
            let (s, e) = missing_field_place(outline, src, start).unwrap_or((start, end));
            located(
                source,
                ErrorKind::Parse,
                s,
                e.max(s + 1),
                format!("missing field `{field}`{within}"),
            )
            .with_label(format!("`{field}` is required"))
        }
        RonError::DuplicateStructField { field, outer } => {
            let within = outer
                .as_deref()
                .map(|o| format!(" in `{}`", type_words(o)))
                .unwrap_or_default();
            let mut d = located(
                source,
                ErrorKind::Parse,
                start,
                start + field.len().min(src.len() - start),
                format!("field `{field}` is given twice{within}"),
            )
            .with_label("given again here");
            if let Some(first) = first_field(outline, src, start, field) {
                d = d.with_related(span_location(source, first.0, first.1), "first given here");
            }
            d
        }
        RonError::InvalidValueForType { expected, found } => {
            let exp = expected_words(expected).map_or_else(|| expected.clone(), str::to_owned);
            at(
                format!("expected {exp}, found {found}"),
                format!("expected {exp}"),
            )
        }
        RonError::ExpectedDifferentLength { expected, found: n } => {
            let tuple = tuple_around(outline, src, start);
            let (s, e) = tuple.map_or((fs, fe), |t| first_line(src, t));
            let (what, exp) = if expected.contains("Vec3Def") {
                ("numbers", "3 numbers `(x, y, z)`".to_owned())
            } else if expected.contains("RgbDef") {
                ("numbers", "3 numbers `(r, g, b)`".to_owned())
            } else {
                ("elements", expected.clone())
            };
            let shown = tuple.map_or_else(|| found.clone(), |t| describe_node(src, t));
            located(
                source,
                ErrorKind::Parse,
                s,
                e,
                format!("expected {exp}, found {n} {what}: {shown}"),
            )
            .with_label(format!("expected {exp}"))
        }
        RonError::ExpectedFloat => at(
            format!("expected a number, found {found}"),
            "expected a number".into(),
        ),
        RonError::ExpectedInteger => at(
            format!("expected a whole number, found {found}"),
            "expected a whole number".into(),
        ),
        RonError::IntegerOutOfBounds => {
            let (found, fs, fe) = signed_number(source, outline, start, (found.clone(), fs, fe));
            if found.starts_with("`-") {
                // The field's own minimum (samples: 1), as the schema gives it.
                let min = outline
                    .and_then(|o| super::schema::minimum_at(&path_at(o, source.text(), fs)))
                    .unwrap_or(0.0);
                located(
                    source,
                    ErrorKind::Parse,
                    fs,
                    fe,
                    format!("expected a whole number >= {min}, found {found}"),
                )
                .with_label(format!("expected a whole number >= {min}"))
            } else {
                located(
                    source,
                    ErrorKind::Parse,
                    fs,
                    fe,
                    format!("number {found} is too large for this field"),
                )
                .with_label("too large")
            }
        }
        RonError::ExpectedString => {
            let d = at(
                format!("expected a string in quotes, found {found}"),
                "expected a string".into(),
            );
            let text = src.get(fs..fe).unwrap_or("");
            if text.starts_with(|c: char| c.is_alphabetic()) {
                d.with_help(format!("write it in quotes: \"{text}\""))
            } else {
                d
            }
        }
        RonError::ExpectedBoolean => at(
            format!("expected `true` or `false`, found {found}"),
            "expected `true` or `false`".into(),
        ),
        RonError::ExpectedNamedStructLike(name) => {
            let exp = expected_words(name).map_or_else(|| format!("`{name}(...)`"), str::to_owned);
            at(
                format!("expected {exp}, found {found}"),
                format!("expected {exp}"),
            )
        }
        RonError::ExpectedStructLike => at(
            format!("expected `(...)`, found {found}"),
            "expected `(`".into(),
        ),
        RonError::ExpectedOption => {
            // An optional setting given bare, as `adaptive: (threshold: 0.1)`: ron wants it
            // wrapped (the README writes `Some(...)`), unless `implicit_some` is enabled.
            let text = src.get(fs..fe).unwrap_or("");
            let short = if text.len() <= 60 && !text.contains('\n') {
                text
            } else {
                "..."
            };
            at(
                format!("expected `Some(...)` or `None`, found {found}"),
                "expected `Some(...)`".into(),
            )
            .with_help(format!(
                "wrap the value: `Some({short})`, or put `#![enable(implicit_some)]` at the top of the file"
            ))
        }
        RonError::ExpectedArray => at(
            format!("expected a list `[...]`, found {found}"),
            "expected `[`".into(),
        ),
        RonError::ExpectedMap => at(
            format!("expected a map `{{ ... }}`, found {found}"),
            "expected `{`".into(),
        ),
        RonError::ExpectedDifferentStructName { expected, .. }
            if expected_words(expected).is_some() && *expected != "Scene" =>
        {
            let exp = expected_words(expected).unwrap_or_default();
            at(
                format!("expected {exp}, found {found}"),
                format!("expected {exp}"),
            )
        }
        RonError::ExpectedDifferentStructName { expected, found } => {
            let d = at(
                format!("expected `{expected}(...)`, found `{found}(...)`"),
                format!("expected `{expected}`"),
            );
            if nearest(found, [*expected]).is_some() {
                d.with_help(format!("did you mean `{expected}`?"))
            } else {
                d
            }
        }
        RonError::Message(m) => at(lower_first(m), format!("found {found}")),
        other if is_syntax(other) => match too_many_items(source, outline, start) {
            Some(d) => d,
            None => syntax(source, other, start, start, None),
        },
        other => at(lower_first(&other.to_string()), format!("found {found}")),
    };
    // A value wrapped in `Some(...)` where the format wants it plain.
    if found.starts_with("`Some(") && d.help.is_none() {
        d = d.with_help("`Some(...)` is not needed here: write the value itself");
    }
    if let Some(outline) = outline {
        let path = path_at(outline, src, start.min(src.len()));
        d.path = path;
    }
    d
}

/// A tuple with more items than its type takes (`(1, 1, 1, 1)` for a colour), which ron
/// reports as a missing `)` at the first item too many, `pos`.
fn too_many_items(
    source: &SourceText,
    outline: Option<&Outline>,
    pos: usize,
) -> Option<Diagnostic> {
    let src = source.text();
    let chain = chain_at(outline?, src, pos);
    let (_, tuple) = chain
        .iter()
        .rev()
        .find(|(_, n)| matches!(n.kind, NodeKind::Tuple { .. }))?;
    let NodeKind::Tuple { items, .. } = &tuple.kind else {
        return None;
    };
    let k = items.iter().position(|n| n.span.start == pos)?;
    if k == 0 {
        return None;
    }
    let what = if items.iter().all(|n| matches!(n.kind, NodeKind::Atom)) {
        "numbers"
    } else {
        "values"
    };
    let (s, e) = first_line(src, tuple);
    Some(
        located(
            source,
            ErrorKind::Parse,
            s,
            e,
            format!(
                "expected {k} {what}, found {}: {}",
                items.len(),
                describe_node(src, tuple)
            ),
        )
        .with_label(format!("expected {k} {what}")),
    )
}

/// Where to point for a missing field reported at `pos` (the closing bracket): the item's
/// name (`Sphere`), else the field holding it (`camera`), else the opening bracket.
fn missing_field_place(outline: Option<&Outline>, src: &str, pos: usize) -> Option<(usize, usize)> {
    let outline = outline?;
    let chain = chain_at(outline, src, pos);
    let i = chain
        .iter()
        .rposition(|(_, n)| matches!(n.kind, NodeKind::Struct { .. } | NodeKind::Tuple { .. }))?;
    let (name, node) = &chain[i];
    if let Some(n) = node.name_span() {
        return Some((n.start, n.end));
    }
    if let (Some(name), Some((_, parent))) = (name, i.checked_sub(1).map(|j| &chain[j]))
        && let Some(f) = parent.field(name)
    {
        return Some((f.name_span.start, f.name_span.end));
    }
    Some((node.span.start, node.span.start + 1))
}

/// The first occurrence of field `field` in the struct around `pos`.
fn first_field(
    outline: Option<&Outline>,
    src: &str,
    pos: usize,
    field: &str,
) -> Option<(usize, usize)> {
    let chain = chain_at(outline?, src, pos);
    chain.iter().rev().find_map(|(_, n)| {
        let f = n.field(field)?;
        (f.name_span.start < pos).then_some((f.name_span.start, f.name_span.end))
    })
}

/// The innermost tuple around `pos`.
fn tuple_around<'n>(outline: Option<&'n Outline>, src: &str, pos: usize) -> Option<&'n Node> {
    let chain = chain_at(outline?, src, pos);
    chain
        .into_iter()
        .rev()
        .map(|(_, n)| n)
        .find(|n| matches!(n.kind, NodeKind::Tuple { .. }))
}

/// The number at `pos`, with a sign before it that ron skipped.
fn signed_number(
    source: &SourceText,
    outline: Option<&Outline>,
    pos: usize,
    fallback: (String, usize, usize),
) -> (String, usize, usize) {
    let src = source.text();
    if let Some(n) = node_at(outline, src, pos)
        && matches!(n.kind, NodeKind::Atom)
    {
        return (format!("`{}`", n.text(src)), n.span.start, n.span.end);
    }
    if pos > 0 && src[..pos].ends_with('-') {
        let (found, _, e) = fallback;
        return (format!("`-{}", found.trim_start_matches('`')), pos - 1, e);
    }
    fallback
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Diagnostic, load_str};
    use std::path::Path;

    const CAMERA: &str = "camera: (position: (0, 0, -10), look_at: (0, 0, 0), up: (0, 1, 0), \
                          distance: 1, width: 1, height: 1)";

    /// The diagnostics of `text` as `(path, kind, line, column)`, in the order reported.
    fn diagnose(text: &str) -> Vec<(String, String, usize, usize)> {
        let d: Vec<Diagnostic> = match load_str(SourceText::new("t.ron", text), Path::new(".")) {
            Ok(l) => l.warnings,
            Err(e) => e.diagnostics,
        };
        d.into_iter()
            .map(|d| {
                let l = d.location.expect("every diagnostic here has a place");
                (
                    if d.path.is_root() {
                        String::new()
                    } else {
                        d.path.to_string()
                    },
                    d.code.as_str().to_owned(),
                    l.line,
                    l.column,
                )
            })
            .collect()
    }

    fn scene(body: &str) -> String {
        format!("Scene(\n{CAMERA},\nimage: (width: 4, height: 3),\n{body})\n")
    }

    #[test]
    fn a_typo_does_not_hide_a_semantic_error_elsewhere() {
        let text = scene(
            "objects: [\n\
             Sphere(center: (0, 0, 0), radus: 1, shader: SingleColor((1, 1, 1))),\n\
             Sphere(center: (0, 0, 0), radius: -1, shader: SingleColor((1, 1, 1))),\n]",
        );
        assert_eq!(
            diagnose(&text),
            [
                ("objects[0]".into(), "parse".into(), 5, 27),
                ("objects[1].radius".into(), "invalid_argument".into(), 6, 35),
            ]
        );
    }

    #[test]
    fn items_after_a_broken_one_keep_their_indices() {
        let text = scene(
            "lights: [Point(position: (0, 0, 0)), Point(position: (0, inf, 0), color: (1, 1, 1))],\n\
             objects: [\n\
             Sphere(radius: 1),\n\
             Sphere(center: (0, 0, 0), radius: 1),\n]",
        );
        let d = diagnose(&text);
        let paths: Vec<&str> = d.iter().map(|d| d.0.as_str()).collect();
        assert_eq!(
            paths,
            [
                "lights[0]",
                "lights[1].position",
                "objects[0]",
                "objects[1].shader"
            ]
        );
    }

    #[test]
    fn what_follows_from_a_broken_item_is_not_reported() {
        // `white`'s only user fails to parse: not unused. `broken` fails to parse: its user
        // does not report it unknown. `spare` is really unused.
        let text = scene(
            "shaders: {\"white\": SingleColor((1, 1, 1)), \"broken\": SingleColor(1), \
             \"spare\": SingleColor((0, 0, 0))},\n\
             objects: [\n\
             Sphere(center: (0, 0, 0), radius: 1, shader: \"white\", colour: 1),\n\
             Sphere(center: (0, 0, 0), radius: 1, shader: \"broken\"),\n]",
        );
        let d = diagnose(&text);
        let found: Vec<(&str, &str)> = d.iter().map(|d| (d.0.as_str(), d.1.as_str())).collect();
        assert_eq!(
            found,
            [
                ("shaders.broken", "parse"),
                ("shaders.spare", "unused_shader"),
                ("objects[0]", "parse"),
            ]
        );
    }

    #[test]
    fn a_broken_camera_gives_no_camera_warnings() {
        // The stand-in camera looks along +z from z = -1: the sphere at z = -5 would be
        // "behind" it.
        let text = "Scene(camera: (position: (0, 0, 10)), image: (width: 4, height: 3), \
                    objects: [Sphere(center: (0, 0, -5), radius: 1, shader: SingleColor((1, 1, 1)))])";
        let d = diagnose(text);
        assert_eq!(d.len(), 1, "{d:?}");
        assert_eq!(d[0].0, "camera");
    }

    #[test]
    fn syntax_errors_at_the_start_middle_and_end() {
        let start = diagnose("]Scene()");
        assert_eq!((start[0].2, start[0].3), (1, 1));
        let middle = scene("objects: [Sphere(center: (0, 0, 0) radius: 1)],\n");
        assert_eq!(diagnose(&middle), [(String::new(), "parse".into(), 4, 36)]);
        let end = "Scene(\n  objects: [\n";
        let d = match load_str(SourceText::new("e.ron", end), Path::new(".")) {
            Err(e) => e.diagnostics,
            Ok(_) => panic!("loads"),
        };
        assert_eq!(d.len(), 1);
        let l = d[0].location.as_ref().unwrap();
        assert_eq!((l.line, l.column), (2, 13), "just after the last token");
        let r = d[0].related[0].location.as_ref().unwrap();
        assert_eq!((r.line, r.column), (2, 12), "the `[` left open");
    }

    #[test]
    fn implicit_some_keeps_positions() {
        let text = format!(
            "#![enable(implicit_some)]\n{}",
            scene(
                "objects: [Sphere(center: (0, 0, 0), radius: 0, shader: SingleColor((1, 1, 1)))],\n"
            )
        );
        assert_eq!(
            diagnose(&text),
            [("objects[0].radius".into(), "invalid_argument".into(), 5, 45)]
        );
    }

    #[test]
    fn tokens_and_trivia() {
        assert_eq!(token_at("\"one\", 2", 0), ("`\"one\"`".into(), 5));
        assert_eq!(token_at("-640)", 0), ("`-640`".into(), 4));
        assert_eq!(token_at("", 0), ("end of file".into(), 0));
        assert_eq!(token_at(";x", 0), ("`;`".into(), 1));
        assert_eq!(skip_trivia("  // c\n /* d */ x", 0), 16);
        assert_eq!(skip_trivia("/* open", 0), 0);
        assert!(field_before_paren("Sphere (a: 1)", 0));
        assert!(!field_before_paren("radius: 1", 0));
        assert_eq!(after_last("ab é(c", |c| c == 'é'), 5);
    }

    #[test]
    fn paths_of_positions() {
        let src = "Scene(objects: [Sphere(center: (0, 1)), Plane()], shaders: {\"a b\": X(1)})";
        let outline = Outline::parse(src).unwrap();
        let at = |needle: &str| path_at(&outline, src, src.find(needle).unwrap()).to_string();
        assert_eq!(at("1)"), "objects[0].center");
        assert_eq!(at("Plane"), "objects[1]");
        assert_eq!(at("X("), "shaders[\"a b\"]");
        assert_eq!(at("Scene"), "(scene)");
    }
}

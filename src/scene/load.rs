//! Reading a scene file: bytes -> text -> RON -> format types -> built scene, with every
//! problem turned into a located [`Diagnostic`].

use super::access::ReadPolicy;
use super::build::{build_full, build_with_gaps};
use super::diagnostic::{Diagnostic, Location, SceneError, Severity};
use super::format::SceneDef;
use super::outline::{Node, Outline};
use super::path::ScenePath;
use super::source::{SourceText, utf8_error_position};
use super::{Scene, ron_error};
use crate::error::ErrorKind;
use crate::render::camera::RenderingSpace;
use std::cell::OnceCell;
use std::path::{Path, PathBuf};

/// A scene that loaded, with the warnings found on the way.
#[derive(Debug)]
pub struct Loaded {
    /// The scene.
    pub scene: Scene,
    /// Warnings (never errors), in file order.
    pub warnings: Vec<Diagnostic>,
    /// The files the scene imported (OBJ meshes, sphere lists), in object order.
    pub imports: Vec<PathBuf>,
}

/// Loads the scene file at `path`; OBJ files are resolved relative to its folder.
///
/// # Errors
/// Every error found (the file missing, RON syntax, unknown fields, invalid values, broken
/// OBJ files), each located, in file order, with the warnings.
pub fn load(path: &Path) -> Result<Loaded, SceneError> {
    load_with(path, &ReadPolicy::anything())
}

/// Loads the scene file at `path` into the rendering space `space`.
///
/// # Errors
/// As [`load`].
pub fn load_in(path: &Path, space: RenderingSpace) -> Result<Loaded, SceneError> {
    load_in_with(path, &ReadPolicy::anything(), space)
}

/// Loads the scene file at `path`, reading only the imported files `policy` allows.
///
/// # Errors
/// As [`load`]; a file the scene names outside the allowed folders is an error at the
/// line that names it, and then no imported file is read.
pub fn load_with(path: &Path, policy: &ReadPolicy) -> Result<Loaded, SceneError> {
    load_in_with(path, policy, RenderingSpace::default())
}

/// Loads the scene file at `path` into the rendering space `space`, reading only the
/// imported files `policy` allows.
///
/// # Errors
/// As [`load_with`].
pub fn load_in_with(
    path: &Path,
    policy: &ReadPolicy,
    space: RenderingSpace,
) -> Result<Loaded, SceneError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| {
        let (kind, message) = match e.kind() {
            std::io::ErrorKind::NotFound => {
                (ErrorKind::NotFound, format!("scene file not found: {name}"))
            }
            _ => (ErrorKind::Io, format!("cannot read scene file {name}: {e}")),
        };
        SceneError {
            diagnostics: vec![Diagnostic::error(kind, message)],
        }
    })?;
    // A byte-order mark (Windows editors write one) is not part of the text; editors do not
    // count it as a column either.
    let bytes = match bytes.strip_prefix(b"\xef\xbb\xbf") {
        Some(rest) => rest.to_vec(),
        None => bytes,
    };
    if let Some((_, line, col)) = utf8_error_position(&bytes) {
        let lossy = String::from_utf8_lossy(&bytes);
        let source = SourceText::new(name.clone(), lossy.into_owned());
        let mut d = Diagnostic::error(ErrorKind::Parse, "scene file is not valid UTF-8 text")
            .with_label("invalid byte");
        d.location = Some(Location {
            file: name,
            line,
            column: col,
            len: 1,
            line_text: source.line_text(line).to_owned(),
        });
        d.help = Some("save the file as UTF-8".into());
        return Err(SceneError {
            diagnostics: vec![d],
        });
    }
    let text = String::from_utf8(bytes).expect("checked to be UTF-8");
    let base = path.parent().unwrap_or(Path::new("."));
    load_str_in_with(SourceText::new(name, text), base, policy, space)
}

/// Loads a scene from its text; `base_dir` is where relative OBJ paths start.
///
/// # Errors
/// As [`load`].
pub fn load_str(source: SourceText, base_dir: &Path) -> Result<Loaded, SceneError> {
    load_str_with(source, base_dir, &ReadPolicy::anything())
}

/// Loads a scene from its text into the rendering space `space` ([`load_str`] uses the
/// camera's: the scene translated so that the camera is at the origin).
///
/// # Errors
/// As [`load`].
pub fn load_str_in(
    source: SourceText,
    base_dir: &Path,
    space: RenderingSpace,
) -> Result<Loaded, SceneError> {
    load_str_in_with(source, base_dir, &ReadPolicy::anything(), space)
}

/// Loads a scene from its text, reading only the imported files `policy` allows.
///
/// # Errors
/// As [`load_with`].
pub fn load_str_with(
    source: SourceText,
    base_dir: &Path,
    policy: &ReadPolicy,
) -> Result<Loaded, SceneError> {
    load_str_in_with(source, base_dir, policy, RenderingSpace::default())
}

/// Loads a scene from its text into the rendering space `space`, reading only the
/// imported files `policy` allows.
///
/// # Errors
/// As [`load_with`].
pub fn load_str_in_with(
    source: SourceText,
    base_dir: &Path,
    policy: &ReadPolicy,
    space: RenderingSpace,
) -> Result<Loaded, SceneError> {
    let outline = OnceCell::new();
    let locator = Locator {
        source: &source,
        outline: &outline,
    };
    let def: SceneDef = match ron::from_str(source.text()) {
        Ok(def) => def,
        Err(e) => {
            // Report what could not be read, and check what could (the items that did
            // parse) as if it were the whole scene.
            let diagnosis = ron_error::diagnose(&source, &e, &outline);
            let mut diagnostics = diagnosis.diagnostics;
            if let Some((partial, gaps)) = diagnosis.partial {
                let built = build_with_gaps(&partial, base_dir, policy, &gaps);
                diagnostics.extend(built.findings.into_iter().map(|f| locator.locate(f)));
            }
            sort_in_file_order(&mut diagnostics);
            return Err(SceneError { diagnostics });
        }
    };
    let mut built = build_full(&def, base_dir, policy, &Default::default(), space);
    built.findings.extend(super::color_range::check(&def));
    let mut diagnostics: Vec<Diagnostic> = built
        .findings
        .into_iter()
        .map(|f| locator.locate(f))
        .collect();
    if let Some(outline) = locator.outline() {
        let unquoted = super::shader_names::unquoted(outline, &source);
        // The bare word is the problem: what it might have named comes second.
        let places: Vec<_> = unquoted.iter().map(|d| d.order).collect();
        diagnostics.retain(|d| d.location.is_none() || !places.contains(&d.order));
        diagnostics.extend(unquoted);
    }
    sort_in_file_order(&mut diagnostics);
    match built.scene {
        Some(scene) if !diagnostics.iter().any(Diagnostic::is_error) => Ok(Loaded {
            scene,
            warnings: diagnostics,
            imports: built.imports.into_iter().flatten().collect(),
        }),
        _ => Err(SceneError { diagnostics }),
    }
}

/// Sorts diagnostics by their position in the scene file (errors before warnings at the
/// same place); the sort is stable, so items keep the order they were checked in.
pub fn sort_in_file_order(d: &mut [Diagnostic]) {
    d.sort_by_key(|d| (d.order, d.severity() != Severity::Error));
}

/// Turns scene paths into lines and columns, parsing the outline only when first needed.
pub(crate) struct Locator<'a> {
    pub source: &'a SourceText,
    pub outline: &'a OnceCell<Option<Outline>>,
}

impl Locator<'_> {
    pub(crate) fn outline(&self) -> Option<&Outline> {
        self.outline
            .get_or_init(|| Outline::parse(self.source.text()).ok())
            .as_ref()
    }

    /// The location of byte span `start..end` of the scene file.
    pub(crate) fn location_of_span(&self, start: usize, end: usize) -> Location {
        span_location(self.source, start, end)
    }

    /// The node at `path` (or the nearest existing parent), with the byte span to mark.
    pub(crate) fn node_span(&self, path: &ScenePath, at_key: bool) -> Option<(usize, usize)> {
        let outline = self.outline()?;
        let (node, matched) = outline.lookup_nearest(path);
        let node = outline.unwrap_some(node);
        if matched == path.segments().len() {
            if at_key && let Some(super::path::Segment::Key(k)) = path.segments().last() {
                let parent = outline.lookup(&path.parent())?;
                if let Some(entry) = outline.entry(parent, k) {
                    return Some((entry.key.span.start, entry.key.span.end));
                }
            }
            // An item (`objects[2]`, `shaders.floor`) is marked at its name, not whole.
            if node.name_span().is_some()
                && matches!(
                    path.segments().last(),
                    Some(super::path::Segment::Index(_) | super::path::Segment::Key(_))
                )
            {
                return Some(item_head(node));
            }
            return Some((node.span.start, node.span.end));
        }
        // The value is absent: point at the name of the item that lacks it.
        Some(item_head(node))
    }

    /// `d` (found by the builder, with a scene path) with its line and column, and its
    /// related values located.
    pub(crate) fn locate(&self, mut d: Diagnostic) -> Diagnostic {
        let span = self.node_span(&d.path, d.at_key);
        if let Some((start, end)) = span {
            d.order = start;
            // The value is written `inf`: f32's range is not the reason.
            let text = self.source.text().get(start..end).unwrap_or("");
            if d.help.as_deref() == Some(crate::diagnostic::F32_RANGE_HELP)
                && text.to_ascii_lowercase().contains("inf")
            {
                d.help = None;
            }
        }
        // A value the scene leaves out is marked at its item's name: say which.
        if d.label.is_none()
            && let Some(super::path::Segment::Field(name)) = d.path.segments().last()
            && self.outline().is_some_and(|o| o.lookup(&d.path).is_none())
        {
            d.label = Some(format!("`{name}` is missing"));
        }
        let related = std::mem::take(&mut d.related);
        for r in related {
            match r.location {
                Some(_) => d.related.push(r),
                None => {
                    if let Some((s, e)) = self.node_span(&r.path, false) {
                        d = d.with_related(self.location_of_span(s, e), r.label);
                    }
                }
            }
        }
        if d.location.is_some() {
            // The problem is in an imported file: show the scene object that imported it.
            if let Some((start, end)) = span {
                let item = d.path.segments().iter().take(2).cloned();
                let item = item.fold(ScenePath::root(), |p, s| match s {
                    super::path::Segment::Field(n) => p.field(&n),
                    super::path::Segment::Index(i) => p.index(i),
                    super::path::Segment::Key(k) => p.key(&k),
                });
                let l = self.location_of_span(start, end);
                d = d.with_related(l, format!("imported by `{item}`"));
            }
        } else {
            d.location = span.map(|(s, e)| self.location_of_span(s, e));
        }
        d
    }
}

/// Where an item's head is: its name (`Sphere`) if it has one, else its opening bracket.
fn item_head(node: &Node) -> (usize, usize) {
    match node.name_span() {
        Some(n) => (n.start, n.end),
        None => (node.span.start, node.span.start + 1),
    }
}

/// The location of a byte span, limited to its first line.
pub(crate) fn span_location(source: &SourceText, start: usize, end: usize) -> Location {
    let (line, column) = source.line_col(start);
    let line_span = source.line_span(line);
    let end = end.min(line_span.end).max(start);
    let len = source
        .text()
        .get(start..end)
        .map_or(1, |s| s.chars().count())
        .max(1);
    Location {
        file: source.name().to_owned(),
        line,
        column,
        len,
        line_text: source.line_text(line).to_owned(),
    }
}

//! Printing diagnostics the way rustc does: the message, ` --> file:line:column`, the
//! source line with a caret under the value, and `= help:` / `= note:` lines.
//!
//! Rendering goes through annotate-snippets, kept behind this module: the rest of ronray
//! only knows [`Diagnostic`].

use super::error::{Diagnostic, Severity};
use annotate_snippets::{AnnotationKind, Group, Level, Renderer, Snippet};

/// Whether to colour the output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// No escape codes (files, pipes, tests).
    Plain,
    /// ANSI colours (terminals).
    Color,
}

/// The title line: the path, then the message.
fn title(d: &Diagnostic) -> String {
    match &d.path {
        Some(p) if !d.message.contains(p.as_str()) => format!("{p}: {}", d.message),
        _ => d.message.clone(),
    }
}

/// `d` as rustc would print it, ending in a newline.
#[must_use]
pub fn render(d: &Diagnostic, style: Style) -> String {
    let renderer = match style {
        Style::Plain => Renderer::plain(),
        Style::Color => Renderer::styled(),
    };
    let level = match d.severity {
        Severity::Error => Level::ERROR,
        Severity::Warning => Level::WARNING,
    };
    let title = title(d);
    let mut group = Group::with_title(level.primary_title(title.as_str()).id(d.kind.as_str()));
    if let Some(loc) = &d.location {
        let text = loc.line_text.as_str();
        // Columns count chars; annotate-snippets wants a byte range of the line.
        let start = text
            .char_indices()
            .nth(loc.column.saturating_sub(1))
            .map_or(text.len(), |(b, _)| b);
        let end = text[start..]
            .char_indices()
            .nth(loc.len)
            .map_or(text.len(), |(b, _)| start + b);
        let end = if end == start {
            (start + 1).min(text.len().max(start))
        } else {
            end
        };
        let mut annotation = AnnotationKind::Primary.span(start..end.max(start));
        if let Some(label) = &d.label {
            annotation = annotation.label(label.as_str());
        }
        group = group.element(
            Snippet::source(text)
                .line_start(loc.line)
                .path(loc.file.as_str())
                .annotation(annotation),
        );
    }
    for note in &d.notes {
        group = group.element(Level::NOTE.message(note.as_str()));
    }
    if let Some(help) = &d.help {
        group = group.element(Level::HELP.message(help.as_str()));
    }
    let mut out = renderer.render(&[group]);
    out.push('\n');
    out
}

/// `d` in the one-line form `file:line:column: error[kind]: message`.
#[must_use]
pub fn render_short(d: &Diagnostic) -> String {
    let sev = match d.severity {
        Severity::Error => "error",
        Severity::Warning => "warning",
    };
    let place = d
        .location
        .as_ref()
        .map(|l| format!("{}:{}:{}: ", l.file, l.line, l.column))
        .unwrap_or_default();
    format!("{place}{sev}[{}]: {}\n", d.kind, title(d))
}

/// `d` as one line of JSON: severity, kind, message, file, line, column, path (and help,
/// notes).
#[must_use]
pub fn render_json(d: &Diagnostic) -> String {
    let loc = d.location.as_ref();
    let value = serde_json::json!({
        "severity": d.severity,
        "kind": d.kind,
        "message": d.message,
        "file": loc.map(|l| l.file.as_str()),
        "line": loc.map(|l| l.line),
        "column": loc.map(|l| l.column),
        "path": d.path,
        "help": d.help,
        "notes": d.notes,
    });
    let mut s = value.to_string();
    s.push('\n');
    s
}

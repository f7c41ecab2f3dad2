//! A positional outline of a RON scene file.
//!
//! Scene files are deserialized with `serde` and `ron`, but `ron` only reports positions for
//! *syntax* errors: once a value has been parsed, its location is gone, so a semantic error
//! found later (a negative radius, an unknown shader name, a missing field) could only be
//! reported by path, not by line and column. [`Outline`] fills that gap: it is a small,
//! tolerant, syntax-only parser for the RON dialect `ron` 0.12 accepts, which records the byte
//! [`Span`] of every value, struct name, field name and map key. The loader deserializes the
//! file with `ron` as usual and, when it needs to point at a value, looks the value's
//! [`ScenePath`] (such as `objects[3].radius`) up in the outline with [`Outline::lookup`] and
//! turns the span into a line and column with [`crate::scene::source::SourceText`].
//!
//! The outline does not interpret values: numbers, strings, chars, booleans and bare
//! identifiers are all [`NodeKind::Atom`]s, and number literals are only scanned far enough to
//! find where they end. It never panics; brackets are tracked on an explicit stack instead of
//! by recursion, and nesting deeper than [`MAX_DEPTH`] levels is rejected.

use std::collections::HashMap;
use std::fmt;

use crate::scene::path::{ScenePath, Segment};

/// A range of byte offsets into the source text.
pub type Span = std::ops::Range<usize>;

/// The deepest nesting of `(`, `[` and `{` that [`Outline::parse`] accepts.
pub const MAX_DEPTH: usize = 256;

/// The parsed shape of a RON document, with the byte span of every value.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Outline {
    /// The document's single top-level value.
    root: Node,
    /// Extension names from `#![enable(...)]` attributes, in order.
    extensions: Vec<String>,
    /// Sorted start offsets of the `Some(x)` nodes, which lookups see through.
    options: Vec<usize>,
    /// For maps of many entries (a scene's shaders), the entry of each key, by the map's
    /// start offset and the key: lookups stay fast however many shaders a scene has.
    keys: HashMap<(usize, String), usize>,
}

/// Maps with more entries than this get an index in [`Outline`]'s `keys`.
const INDEXED_MAP: usize = 16;

/// One value of the document and where it is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Node {
    /// The whole value's text: for `Name(...)` from the name to the closing paren, for strings
    /// including the quotes.
    pub span: Span,
    /// What kind of value it is, with its children.
    pub kind: NodeKind,
}

/// The syntactic kind of a [`Node`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NodeKind {
    /// `Name(a: 1, b: 2)` or `(a: 1)`: named fields. `name` is the span of the identifier, if
    /// any.
    Struct {
        /// Span of the struct or variant name before the `(`.
        name: Option<Span>,
        /// The fields in source order.
        fields: Vec<Field>,
    },
    /// `Name(1, 2)`, `(1, 2)`, `Some(x)`, `()`: positional items.
    Tuple {
        /// Span of the tuple struct or variant name before the `(`.
        name: Option<Span>,
        /// The items in source order.
        items: Vec<Node>,
    },
    /// `[a, b]`
    List(Vec<Node>),
    /// `{ k: v, ... }`
    Map(Vec<Entry>),
    /// A number (or number range), string, byte string, char, bool, or a bare identifier
    /// (unit variant / unit struct / `None`).
    Atom,
}

/// A named field of a [`NodeKind::Struct`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Field {
    /// The field name; for a raw identifier `r#type` this is `type`.
    pub name: String,
    /// Span of the field name as written (including any `r#`).
    pub name_span: Span,
    /// The field's value.
    pub value: Node,
}

/// An entry of a [`NodeKind::Map`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Entry {
    /// The key, which may be any value.
    pub key: Node,
    /// The key's value when it is a string literal (unescaped) or a bare identifier.
    pub key_text: Option<String>,
    /// The entry's value.
    pub value: Node,
}

/// A syntax error found while outlining a document.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutlineError {
    /// Byte offset of the offending text (for an unclosed bracket or literal: of its start).
    pub offset: usize,
    /// A lower-case sentence saying what was expected and what was found.
    pub message: String,
    /// The brackets still open where the error was found, outermost first.
    pub open: Vec<OpenBracket>,
}

/// A bracket that was open when an [`OutlineError`] was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OpenBracket {
    /// Where its value starts: at the name of `Sphere(`, else at the bracket.
    pub start: usize,
    /// Byte offset of the bracket itself.
    pub bracket: usize,
}

impl fmt::Display for OutlineError {
    /// Writes the message only; the offset is for the caller to turn into a line and column.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for OutlineError {}

impl Outline {
    /// Outlines the RON document `src`.
    ///
    /// # Errors
    ///
    /// Returns the first syntax error, with the offset of the offending byte.
    pub fn parse(src: &str) -> Result<Outline, OutlineError> {
        let mut parser = Parser {
            src,
            pos: 0,
            options: Vec::new(),
        };
        let extensions = parser.attributes()?;
        let root = parser.document_value()?;
        parser.skip_ws()?;
        if parser.peek().is_some() {
            return Err(parser.error_here("expected end of input after the root value"));
        }
        let mut options = parser.options;
        options.sort_unstable();
        let mut keys = HashMap::new();
        let mut stack = vec![&root];
        while let Some(node) = stack.pop() {
            if let NodeKind::Map(entries) = &node.kind
                && entries.len() > INDEXED_MAP
            {
                for (i, e) in entries.iter().enumerate().rev() {
                    if let Some(k) = &e.key_text {
                        keys.insert((node.span.start, k.clone()), i);
                    }
                }
            }
            stack.extend(node.children());
        }
        Ok(Outline {
            root,
            extensions,
            options,
            keys,
        })
    }

    /// The document's top-level value.
    #[must_use]
    pub fn root(&self) -> &Node {
        &self.root
    }

    /// Names enabled by `#![enable(a, b)]` attributes before the root value (e.g.
    /// `implicit_some`), in order of appearance.
    #[must_use]
    pub fn extensions(&self) -> &[String] {
        &self.extensions
    }

    /// The node at `path`, or `None` if some segment does not exist.
    ///
    /// A [`Segment::Field`] selects a struct field, a [`Segment::Index`] a list or tuple item,
    /// a [`Segment::Key`] the map entry whose [`Entry::key_text`] matches. `Some(x)` is
    /// transparent: lookup descends through it before applying the next segment. Lookup is
    /// lenient: fields and keys are interchangeable between structs and maps, and a name
    /// segment applied to a one-item tuple such as `Wrapper((a: 1))` looks inside the item.
    #[must_use]
    pub fn lookup(&self, path: &ScenePath) -> Option<&Node> {
        let (node, matched) = self.lookup_nearest(path);
        (matched == path.segments().len()).then_some(node)
    }

    /// The deepest node that exists along `path`, and how many segments were matched (for
    /// reporting a missing field at its parent struct).
    #[must_use]
    pub fn lookup_nearest(&self, path: &ScenePath) -> (&Node, usize) {
        let mut node = &self.root;
        for (matched, segment) in path.segments().iter().enumerate() {
            match self.step(node, segment) {
                Some(child) => node = child,
                None => return (node, matched),
            }
        }
        (node, path.segments().len())
    }

    /// The entry of map `node` (a node of this outline) whose key is `key`, as
    /// [`Node::entry`] finds it, but in constant time for large maps.
    #[must_use]
    pub fn entry<'n>(&self, node: &'n Node, key: &str) -> Option<&'n Entry> {
        let NodeKind::Map(entries) = &node.kind else {
            return None;
        };
        if entries.len() > INDEXED_MAP {
            let i = self.keys.get(&(node.span.start, key.to_owned()))?;
            return entries.get(*i);
        }
        node.entry(key)
    }

    /// Whether `node`, a node of this outline, is an option `Some(x)`.
    #[must_use]
    pub fn is_some_wrapper(&self, node: &Node) -> bool {
        matches!(&node.kind, NodeKind::Tuple { name: Some(_), items } if items.len() == 1)
            && self.options.binary_search(&node.span.start).is_ok()
    }

    /// `node` with any `Some(...)` wrappers around it removed.
    #[must_use]
    pub fn unwrap_some<'n>(&self, mut node: &'n Node) -> &'n Node {
        while self.is_some_wrapper(node) {
            match node.item(0) {
                Some(inner) => node = inner,
                None => break,
            }
        }
        node
    }

    /// Applies one path segment to `node`.
    fn step<'n>(&self, node: &'n Node, segment: &Segment) -> Option<&'n Node> {
        let mut node = self.unwrap_some(node);
        loop {
            let found = match (segment, &node.kind) {
                (Segment::Index(i), _) => node.item(*i),
                (Segment::Field(name) | Segment::Key(name), NodeKind::Struct { .. }) => {
                    node.field(name).map(|f| &f.value)
                }
                (Segment::Field(name) | Segment::Key(name), NodeKind::Map(_)) => {
                    self.entry(node, name).map(|e| &e.value)
                }
                (_, NodeKind::Tuple { items, .. }) if items.len() == 1 => {
                    // A newtype wrapper: look for the name inside it.
                    node = self.unwrap_some(items.first()?);
                    continue;
                }
                _ => None,
            };
            return found;
        }
    }
}

impl Node {
    /// The field `name` of a struct, or `None` (also for other kinds of nodes).
    #[must_use]
    pub fn field(&self, name: &str) -> Option<&Field> {
        match &self.kind {
            NodeKind::Struct { fields, .. } => fields.iter().find(|f| f.name == name),
            _ => None,
        }
    }

    /// Item `i` of a list or tuple, or `None`.
    #[must_use]
    pub fn item(&self, i: usize) -> Option<&Node> {
        match &self.kind {
            NodeKind::List(items) | NodeKind::Tuple { items, .. } => items.get(i),
            _ => None,
        }
    }

    /// The entry of a map whose [`Entry::key_text`] is `key`, or `None`.
    #[must_use]
    pub fn entry(&self, key: &str) -> Option<&Entry> {
        match &self.kind {
            NodeKind::Map(entries) => entries.iter().find(|e| e.key_text.as_deref() == Some(key)),
            _ => None,
        }
    }

    /// The span of the name of a named struct or tuple (`Sphere` in `Sphere(...)`).
    #[must_use]
    pub fn name_span(&self) -> Option<&Span> {
        match &self.kind {
            NodeKind::Struct { name, .. } | NodeKind::Tuple { name, .. } => name.as_ref(),
            _ => None,
        }
    }

    /// The text of the name of a named struct or tuple, read from the parsed source `src`.
    #[must_use]
    pub fn name<'a>(&self, src: &'a str) -> Option<&'a str> {
        src.get(self.name_span()?.clone())
    }

    /// The source text of the whole node, read from the parsed source `src`.
    #[must_use]
    pub fn text<'a>(&self, src: &'a str) -> &'a str {
        src.get(self.span.clone()).unwrap_or("")
    }

    /// The direct child values: field values, items, or map keys and values in source order.
    pub fn children(&self) -> impl Iterator<Item = &Node> {
        let (fields, items, entries): (&[Field], &[Node], &[Entry]) = match &self.kind {
            NodeKind::Struct { fields, .. } => (fields, &[], &[]),
            NodeKind::Tuple { items, .. } | NodeKind::List(items) => (&[], items, &[]),
            NodeKind::Map(entries) => (&[], &[], entries),
            NodeKind::Atom => (&[], &[], &[]),
        };
        fields
            .iter()
            .map(|f| &f.value)
            .chain(items)
            .chain(entries.iter().flat_map(|e| [&e.key, &e.value]))
    }
}

/// Whitespace as `ron` defines it.
const fn is_ws_char(c: char) -> bool {
    matches!(
        c,
        ' ' | '\t'
            | '\n'
            | '\r'
            | '\x0B'
            | '\x0C'
            | '\u{85}'
            | '\u{200E}'
            | '\u{200F}'
            | '\u{2028}'
            | '\u{2029}'
    )
}

/// An approximation of `_ | XID_Start` with the standard library.
fn is_ident_start(c: char) -> bool {
    c == '_'
        || c.is_ascii_alphabetic()
        || (!c.is_ascii()
            && (c.is_alphabetic()
                || matches!(
                    c,
                    '\u{1885}' | '\u{1886}' | '\u{2118}' | '\u{212E}' | '\u{309B}' | '\u{309C}'
                )))
}

/// A superset of `XID_Continue`: every non-ASCII char that is not whitespace is accepted, which
/// cannot change where an identifier of valid RON ends.
fn is_ident_continue(c: char) -> bool {
    c == '_' || c.is_ascii_alphanumeric() || (!c.is_ascii() && !is_ws_char(c) && !c.is_whitespace())
}

/// A char of a raw identifier `r#...`.
fn is_raw_ident_char(c: char) -> bool {
    matches!(c, '.' | '+' | '-') || is_ident_continue(c)
}

/// Identifiers that are float literals, and may start a range.
const FLOAT_IDENTS: [&str; 6] = ["inf", "inff32", "inff64", "NaN", "NaNf32", "NaNf64"];

/// Prefixes that start a (byte) string or byte literal rather than an identifier.
const LITERAL_PREFIXES: [&str; 7] = ["b\"", "b'", "br\"", "br#", "r\"", "r#\"", "r##"];

/// Which literal an escape sequence is in.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Literal {
    /// A string or byte string, which allows line continuations.
    String,
    /// A char or byte literal.
    Char,
}

impl Literal {
    fn unterminated(self) -> &'static str {
        match self {
            Literal::String => "unterminated string",
            Literal::Char => "unterminated character literal",
        }
    }
}

/// What [`Parser::value_start`] found.
enum Start {
    /// A complete atom, with its text if it is a string or a bare identifier.
    Value(Node, Option<String>),
    /// A bracket at the current position; `start` is where the value starts (at its name,
    /// if any).
    Open {
        /// Start of the value.
        start: usize,
        /// The name before a `(`.
        name: Option<Span>,
    },
}

/// An open bracket whose contents are being parsed.
struct Frame {
    /// Start of the value (at its name, if any).
    start: usize,
    /// Offset of the opening bracket.
    open: usize,
    /// The name before a `(`.
    name: Option<Span>,
    /// Whether the name is `Some`.
    is_some: bool,
    /// The elements parsed so far.
    contents: Contents,
}

/// The elements of a [`Frame`].
enum Contents {
    /// Fields so far, and the name of the field whose value is being parsed.
    Struct(Vec<Field>, Option<(Span, String)>),
    /// Items so far.
    Tuple(Vec<Node>),
    /// Items so far.
    List(Vec<Node>),
    /// Entries so far, and the key (with its text) whose value is being parsed.
    Map(Vec<Entry>, Option<(Node, Option<String>)>),
}

impl Contents {
    /// The closing bracket.
    fn close(&self) -> char {
        match self {
            Contents::Struct(..) | Contents::Tuple(_) => ')',
            Contents::List(_) => ']',
            Contents::Map(..) => '}',
        }
    }

    /// What may follow an element.
    fn expected_separator(&self) -> &'static str {
        match self {
            Contents::Struct(..) => "expected `,` or `)` after a field value",
            Contents::Tuple(_) => "expected `,` or `)` after a tuple item",
            Contents::List(_) => "expected `,` or `]` after a list item",
            Contents::Map(..) => "expected `,` or `}` after a map value",
        }
    }
}

/// The parser behind [`Outline::parse`].
struct Parser<'a> {
    src: &'a str,
    /// Current byte offset, always on a char boundary.
    pos: usize,
    /// Start offsets of `Some(x)` nodes.
    options: Vec<usize>,
}

type PResult<T> = Result<T, OutlineError>;

impl<'a> Parser<'a> {
    // ----- low-level cursor -------------------------------------------------------------

    fn rest(&self) -> &'a str {
        self.src.get(self.pos..).unwrap_or("")
    }

    fn peek(&self) -> Option<char> {
        self.rest().chars().next()
    }

    fn starts_with(&self, s: &str) -> bool {
        self.rest().starts_with(s)
    }

    fn bump(&mut self) -> Option<char> {
        let c = self.peek()?;
        self.pos += c.len_utf8();
        Some(c)
    }

    fn eat(&mut self, c: char) -> bool {
        if self.peek() == Some(c) {
            self.pos += c.len_utf8();
            true
        } else {
            false
        }
    }

    fn eat_str(&mut self, s: &str) -> bool {
        if self.starts_with(s) {
            self.pos += s.len();
            true
        } else {
            false
        }
    }

    // ----- errors -----------------------------------------------------------------------

    fn error(offset: usize, message: impl Into<String>) -> OutlineError {
        OutlineError {
            offset,
            message: message.into(),
            open: Vec::new(),
        }
    }

    /// "`expected`, found X" at the current position.
    fn error_here(&self, expected: &str) -> OutlineError {
        Self::error(self.pos, format!("{expected}, found {}", self.found()))
    }

    /// Describes the text at the current position for an error message.
    fn found(&self) -> String {
        let rest = self.rest();
        let Some(c) = rest.chars().next() else {
            return "end of input".to_owned();
        };
        match c {
            '"' => "a string".to_owned(),
            c if is_ident_continue(c) => {
                let word: String = rest
                    .chars()
                    .take_while(|&c| is_ident_continue(c))
                    .take(24)
                    .collect();
                format!("`{word}`")
            }
            c if c.is_control() => format!("`{}`", c.escape_debug()),
            c => format!("`{c}`"),
        }
    }

    fn unclosed(&self, open: usize) -> OutlineError {
        let bracket = self
            .src
            .get(open..)
            .and_then(|s| s.chars().next())
            .unwrap_or('(');
        Self::error(open, format!("unclosed `{bracket}` opened here"))
    }

    // ----- whitespace, comments and attributes -------------------------------------------

    /// Skips whitespace and (nested) comments.
    fn skip_ws(&mut self) -> PResult<()> {
        loop {
            let rest = self.rest();
            let trimmed = rest.trim_start_matches(is_ws_char);
            self.pos += rest.len() - trimmed.len();
            if trimmed.starts_with("//") {
                self.pos += trimmed.find('\n').unwrap_or(trimmed.len());
            } else if trimmed.starts_with("/*") {
                self.block_comment()?;
            } else {
                return Ok(());
            }
        }
    }

    /// Skips a nested block comment starting at the current `/*`.
    fn block_comment(&mut self) -> PResult<()> {
        let start = self.pos;
        self.pos += 2;
        let mut level = 1_usize;
        while level > 0 {
            let Some(i) = self.rest().find(['/', '*']) else {
                return Err(Self::error(start, "unterminated block comment"));
            };
            self.pos += i;
            if self.eat_str("/*") {
                level += 1;
            } else if self.eat_str("*/") {
                level -= 1;
            } else {
                self.pos += 1;
            }
        }
        Ok(())
    }

    /// Skips whitespace inside the bracket opened at `open`, and returns the next char.
    fn ws_in(&mut self, open: usize) -> PResult<char> {
        self.skip_ws()?;
        self.peek().ok_or_else(|| self.unclosed(open))
    }

    /// Parses the leading whitespace and `#![...]` attributes, returning enabled extensions.
    fn attributes(&mut self) -> PResult<Vec<String>> {
        let mut extensions = Vec::new();
        self.skip_ws()?;
        while self.eat('#') {
            self.skip_ws()?;
            if !self.eat('!') {
                return Err(self.error_here("expected `!` after `#` in an attribute"));
            }
            self.skip_ws()?;
            if !self.eat('[') {
                return Err(self.error_here("expected `[` after `#!` in an attribute"));
            }
            self.skip_ws()?;
            let name_start = self.pos;
            match self.identifier().map(|(_, name)| name).as_deref() {
                Some("enable") => {
                    self.skip_ws()?;
                    if !self.eat('(') {
                        return Err(self.error_here("expected `(` after `enable`"));
                    }
                    loop {
                        self.skip_ws()?;
                        if self.eat(')') {
                            break;
                        }
                        let Some((_, name)) = self.identifier() else {
                            return Err(self.error_here("expected an extension name"));
                        };
                        extensions.push(name);
                        self.skip_ws()?;
                        if !self.eat(',') {
                            if self.eat(')') {
                                break;
                            }
                            return Err(
                                self.error_here("expected `,` or `)` after an extension name")
                            );
                        }
                    }
                }
                Some("type" | "schema") => {
                    self.skip_ws()?;
                    if !self.eat('=') {
                        return Err(self.error_here("expected `=` in the attribute"));
                    }
                    self.skip_ws()?;
                    let start = self.pos;
                    if self.peek() == Some('"') {
                        self.escaped_string(start)?;
                    } else if self.starts_with("r\"") || self.starts_with("r#") {
                        self.raw_string(start)?;
                    } else {
                        return Err(self.error_here("expected a string in the attribute"));
                    }
                }
                _ => {
                    self.pos = name_start;
                    return Err(
                        self.error_here("expected `enable`, `type` or `schema` in an attribute")
                    );
                }
            }
            self.skip_ws()?;
            if !self.eat(']') {
                return Err(self.error_here("expected `]` to close the attribute"));
            }
            self.skip_ws()?;
        }
        Ok(extensions)
    }

    // ----- values -----------------------------------------------------------------------

    /// Consumes an identifier (plain or raw) if one starts here: its span and its name
    /// without any `r#`.
    fn identifier(&mut self) -> Option<(Span, String)> {
        let rest = self.rest();
        if LITERAL_PREFIXES.iter().any(|p| rest.starts_with(p)) {
            return None;
        }
        let start = self.pos;
        let (skip, len) = if let Some(raw) = rest.strip_prefix("r#") {
            (2, raw.find(|c| !is_raw_ident_char(c)).unwrap_or(raw.len()))
        } else {
            let first = rest.chars().next().filter(|&c| is_ident_start(c))?;
            let tail = rest.get(first.len_utf8()..).unwrap_or("");
            let len = tail.find(|c| !is_ident_continue(c)).unwrap_or(tail.len());
            (0, first.len_utf8() + len)
        };
        if len == 0 {
            return None;
        }
        let name = rest.get(skip..skip + len)?.to_owned();
        self.pos += skip + len;
        Some((start..self.pos, name))
    }

    /// Parses the value at the current position (after whitespace), including everything
    /// nested in it.
    ///
    /// Brackets are tracked on an explicit stack of [`Frame`]s rather than by recursion, so
    /// the parser's own stack use does not grow with the nesting of the input.
    fn document_value(&mut self) -> PResult<Node> {
        let mut stack: Vec<Frame> = Vec::new();
        self.values(&mut stack).map_err(|mut e| {
            e.open = stack
                .iter()
                .map(|f| OpenBracket {
                    start: f.start,
                    bracket: f.open,
                })
                .collect();
            e
        })
    }

    /// The loop of [`Parser::document_value`], with the open brackets on `stack`.
    fn values(&mut self, stack: &mut Vec<Frame>) -> PResult<Node> {
        loop {
            // At the start of a value.
            let mut done = match self.value_start()? {
                Start::Value(node, text) => Some((node, text)),
                Start::Open { start, name } => {
                    if stack.len() >= MAX_DEPTH {
                        return Err(Self::error(
                            self.pos,
                            format!(
                                "values are nested too deeply: more than {MAX_DEPTH} levels of brackets"
                            ),
                        ));
                    }
                    let frame = self.open(start, name)?;
                    stack.push(frame);
                    let Some(frame) = stack.last_mut() else {
                        continue;
                    };
                    let closed = !self.element_prelude(frame)?;
                    closed.then(|| self.close(stack))
                }
            };
            // Hand finished values to their containers until one wants another value.
            while let Some((node, text)) = done.take() {
                let Some(frame) = stack.last_mut() else {
                    return Ok(node);
                };
                if self.accept(frame, node, text)? {
                    done = Some(self.close(stack));
                }
            }
        }
    }

    /// Looks at the start of a value: an atom is scanned completely, a bracket is left for
    /// [`Parser::open`]. Atoms come with their text if they are a string or bare identifier.
    fn value_start(&mut self) -> PResult<Start> {
        let start = self.pos;
        let Some(c) = self.peek() else {
            return Err(self.error_here("expected a value"));
        };
        let mut text = None;
        match c {
            '(' | '[' | '{' => return Ok(Start::Open { start, name: None }),
            '"' => {
                let bytes = self.escaped_string(start)?;
                text = Some(String::from_utf8_lossy(&bytes).into_owned());
            }
            '\'' => self.char_literal(start)?,
            '0'..='9' | '+' | '-' | '.' => self.number_or_range()?,
            'b' if self.starts_with("b'") => self.number_or_range()?,
            'b' if self.starts_with("b\"") => {
                self.pos += 1;
                self.escaped_string(start)?;
            }
            'b' if self.starts_with("br\"") || self.starts_with("br#") => {
                self.pos += 1;
                self.raw_string(start)?;
            }
            'r' if self.starts_with("r\"")
                || self.starts_with("r#\"")
                || self.starts_with("r##") =>
            {
                text = Some(self.raw_string(start)?);
            }
            _ => {
                let Some((name_span, name)) = self.identifier() else {
                    return Err(self.error_here("expected a value"));
                };
                if FLOAT_IDENTS.contains(&name.as_str()) && name_span.len() == name.len() {
                    self.range_tail()?;
                } else {
                    let after_name = self.pos;
                    self.skip_ws()?;
                    if self.peek() == Some('(') {
                        return Ok(Start::Open {
                            start,
                            name: Some(name_span),
                        });
                    }
                    self.pos = after_name;
                    text = Some(name);
                }
            }
        }
        let node = Node {
            span: start..self.pos,
            kind: NodeKind::Atom,
        };
        Ok(Start::Value(node, text))
    }

    /// Consumes the bracket at the current position and starts its frame; for `(`, decides
    /// between a struct and a tuple by looking for `identifier :`.
    fn open(&mut self, start: usize, name: Option<Span>) -> PResult<Frame> {
        let open = self.pos;
        let bracket = self.bump();
        let contents = match bracket {
            Some('[') => Contents::List(Vec::new()),
            Some('{') => Contents::Map(Vec::new(), None),
            _ => {
                self.skip_ws()?;
                let first = self.pos;
                let is_struct = self.identifier().is_some() && {
                    self.skip_ws()?;
                    self.peek() == Some(':')
                };
                self.pos = first;
                if is_struct {
                    Contents::Struct(Vec::new(), None)
                } else {
                    Contents::Tuple(Vec::new())
                }
            }
        };
        let is_some = name
            .as_ref()
            .is_some_and(|n| self.src.get(n.clone()) == Some("Some"));
        Ok(Frame {
            start,
            open,
            name,
            is_some,
            contents,
        })
    }

    /// Skips to the next element of `frame`, after its opening bracket or a comma: returns
    /// `false` if the closing bracket (now consumed) comes instead. For a struct this also
    /// reads the field name and its `:`.
    fn element_prelude(&mut self, frame: &mut Frame) -> PResult<bool> {
        if self.ws_in(frame.open)? == frame.contents.close() {
            self.pos += 1;
            return Ok(false);
        }
        if let Contents::Struct(_, pending) = &mut frame.contents {
            let Some(field_name) = self.identifier() else {
                return Err(self.error_here("expected a field name"));
            };
            if self.ws_in(frame.open)? != ':' {
                return Err(self.error_here("expected `:` after field name"));
            }
            self.pos += 1;
            *pending = Some(field_name);
        }
        self.ws_in(frame.open)?;
        Ok(true)
    }

    /// Stores a finished value in `frame` and reads on to its next element: returns `true`
    /// when the frame's closing bracket has been consumed instead.
    fn accept(&mut self, frame: &mut Frame, node: Node, text: Option<String>) -> PResult<bool> {
        let open = frame.open;
        match &mut frame.contents {
            Contents::Map(_, pending @ None) => {
                // That was a key; its value follows the `:`.
                *pending = Some((node, text));
                if self.ws_in(open)? != ':' {
                    return Err(self.error_here("expected `:` after map key"));
                }
                self.pos += 1;
                self.ws_in(open)?;
                return Ok(false);
            }
            Contents::Map(entries, pending) => {
                if let Some((key, key_text)) = pending.take() {
                    entries.push(Entry {
                        key,
                        key_text,
                        value: node,
                    });
                }
            }
            Contents::Struct(fields, pending) => {
                if let Some((name_span, name)) = pending.take() {
                    fields.push(Field {
                        name,
                        name_span,
                        value: node,
                    });
                }
            }
            Contents::Tuple(items) | Contents::List(items) => items.push(node),
        }
        let close = frame.contents.close();
        match self.ws_in(open)? {
            ',' => {
                self.pos += 1;
                Ok(!self.element_prelude(frame)?)
            }
            c if c == close => {
                self.pos += 1;
                Ok(true)
            }
            _ => Err(self.error_here(frame.contents.expected_separator())),
        }
    }

    /// Pops the innermost frame, whose closing bracket has been consumed, into a node.
    fn close(&mut self, stack: &mut Vec<Frame>) -> (Node, Option<String>) {
        let Some(frame) = stack.pop() else {
            // Unreachable: only called right after a frame was pushed or found on the stack.
            let node = Node {
                span: self.pos..self.pos,
                kind: NodeKind::Atom,
            };
            return (node, None);
        };
        let name = frame.name;
        let kind = match frame.contents {
            Contents::Struct(fields, _) => NodeKind::Struct { name, fields },
            Contents::Tuple(items) => {
                if frame.is_some && items.len() == 1 {
                    self.options.push(frame.start);
                }
                NodeKind::Tuple { name, items }
            }
            Contents::List(items) => NodeKind::List(items),
            Contents::Map(entries, _) => NodeKind::Map(entries),
        };
        let node = Node {
            span: frame.start..self.pos,
            kind,
        };
        (node, None)
    }

    // ----- literals ---------------------------------------------------------------------

    /// Scans a number, or a range such as `1..5`, `0.0..=1.0`, `..3` or `..`.
    fn number_or_range(&mut self) -> PResult<()> {
        if !self.starts_with("..") {
            self.number()?;
        }
        self.range_tail()
    }

    /// Scans an optional `..end` or `..=end` after a number.
    fn range_tail(&mut self) -> PResult<()> {
        if self.eat_str("..=") {
            if !self.at_number_start() {
                return Err(self.error_here("expected a number after `..=`"));
            }
            self.number()
        } else if self.eat_str("..") {
            if self.at_number_start() {
                self.number()
            } else {
                Ok(())
            }
        } else {
            Ok(())
        }
    }

    fn at_number_start(&self) -> bool {
        match self.peek() {
            Some('0'..='9' | '+' | '-' | '.') => true,
            Some(_) => {
                self.starts_with("b'")
                    || FLOAT_IDENTS.iter().any(|f| {
                        self.rest()
                            .strip_prefix(f)
                            .is_some_and(|tail| !tail.starts_with(is_ident_continue))
                    })
            }
            None => false,
        }
    }

    /// Scans one number literal without validating it: a sign, then `inf`/`NaN`, a byte
    /// literal `b'x'`, or digits, letters, `_` and `.` (and a sign after an exponent `e`).
    fn number(&mut self) -> PResult<()> {
        let start = self.pos;
        if self.starts_with("b'") {
            self.pos += 1;
            return self.char_literal(start);
        }
        let sign = self.eat('+') || self.eat('-');
        if self.peek().is_some_and(is_ident_start) {
            // `inf`, `-inf`, `+NaN`, `-inff64`, ... (after a sign or `..`)
            self.identifier();
            return Ok(());
        }
        let body = self.pos;
        let hex = self.starts_with("0x") || self.starts_with("0X");
        let mut prev = None;
        let mut digits = false;
        while let Some(c) = self.peek() {
            let take = match c {
                '.' => !self.rest().get(1..).is_some_and(|r| r.starts_with('.')),
                '+' | '-' => !hex && matches!(prev, Some('e' | 'E')),
                c => c.is_ascii_alphanumeric() || c == '_',
            };
            if !take {
                break;
            }
            digits |= c.is_ascii_digit();
            prev = Some(c);
            self.pos += 1;
        }
        if !digits {
            self.pos = body;
            let after = if sign { " after the sign" } else { "" };
            return Err(self.error_here(&format!("expected a number{after}")));
        }
        Ok(())
    }

    /// Scans a `"..."` string (or the `"..."` of a `b"..."`) at the current `"`, returning the
    /// unescaped bytes. `start` is where the literal starts, for errors.
    fn escaped_string(&mut self, start: usize) -> PResult<Vec<u8>> {
        self.pos += 1;
        let mut bytes = Vec::new();
        loop {
            let rest = self.rest();
            let Some(i) = rest.find(['"', '\\']) else {
                return Err(Self::error(start, Literal::String.unterminated()));
            };
            bytes.extend_from_slice(rest.as_bytes().get(..i).unwrap_or_default());
            self.pos += i;
            if self.eat('"') {
                return Ok(bytes);
            }
            self.pos += 1;
            self.escape(start, Literal::String, &mut bytes)?;
        }
    }

    /// Scans a raw string `r#"..."#` with any number of `#`, at the current `r`, returning
    /// its contents.
    fn raw_string(&mut self, start: usize) -> PResult<String> {
        self.pos += 1;
        let hashes = self.rest().len() - self.rest().trim_start_matches('#').len();
        self.pos += hashes;
        if !self.eat('"') {
            return Err(self.error_here("expected `\"` to start the raw string"));
        }
        let mut end = String::with_capacity(hashes + 1);
        end.push('"');
        end.extend(std::iter::repeat_n('#', hashes));
        let rest = self.rest();
        let Some(i) = rest.find(&end) else {
            return Err(Self::error(start, "unterminated raw string"));
        };
        self.pos += i + end.len();
        Ok(rest.get(..i).unwrap_or_default().to_owned())
    }

    /// Scans a char literal `'c'` at the current `'`; `start` is where the literal starts.
    fn char_literal(&mut self, start: usize) -> PResult<()> {
        self.pos += 1;
        match self.bump() {
            None => return Err(Self::error(start, Literal::Char.unterminated())),
            Some('\\') => self.escape(start, Literal::Char, &mut Vec::new())?,
            Some('\'') => return Err(Self::error(start, "empty character literal")),
            Some(_) => {}
        }
        if self.eat('\'') {
            Ok(())
        } else if self.peek().is_none() {
            Err(Self::error(start, Literal::Char.unterminated()))
        } else {
            Err(self.error_here("expected `'` to close the character literal"))
        }
    }

    /// Decodes the escape sequence after a `\` (already consumed) into `out`.
    fn escape(&mut self, start: usize, literal: Literal, out: &mut Vec<u8>) -> PResult<()> {
        let backslash = self.pos - 1;
        let eof = || Self::error(start, literal.unterminated());
        let c = self.bump().ok_or_else(eof)?;
        match c {
            '\'' | '"' | '\\' => out.push(c as u8),
            'n' => out.push(b'\n'),
            'r' => out.push(b'\r'),
            't' => out.push(b'\t'),
            '0' => out.push(0),
            'x' => {
                let mut byte = 0_u32;
                for _ in 0..2 {
                    let digit = self.bump().ok_or_else(eof)?;
                    let Some(value) = digit.to_digit(16) else {
                        return Err(Self::error(
                            backslash,
                            "invalid escape sequence, expected two hex digits after `\\x`",
                        ));
                    };
                    byte = byte * 16 + value;
                }
                out.push(u8::try_from(byte).unwrap_or(u8::MAX));
            }
            'u' => {
                let invalid =
                    |what: &str| Self::error(backslash, format!("invalid unicode escape, {what}"));
                if !self.eat('{') {
                    return Err(invalid("expected `{` after `\\u`"));
                }
                let mut value = 0_u32;
                let mut digits = 0;
                loop {
                    let digit = self.bump().ok_or_else(eof)?;
                    if digit == '}' {
                        break;
                    }
                    match digit.to_digit(16) {
                        Some(d) if digits < 6 => value = value * 16 + d,
                        _ => return Err(invalid("expected 1 to 6 hex digits in `\\u{...}`")),
                    }
                    digits += 1;
                }
                if digits == 0 {
                    return Err(invalid("expected 1 to 6 hex digits in `\\u{...}`"));
                }
                let Some(ch) = char::from_u32(value) else {
                    return Err(invalid(&format!(
                        "`{value:X}` is not a unicode scalar value"
                    )));
                };
                let mut buf = [0; 4];
                out.extend_from_slice(ch.encode_utf8(&mut buf).as_bytes());
            }
            '\n' | '\r' if literal == Literal::String => {
                // A line continuation: `\` before LF or CRLF skips the line break and the
                // whitespace after it.
                if c == '\r' && !self.eat('\n') {
                    return Err(Self::error(backslash, "unknown escape sequence `\\r`"));
                }
                let rest = self.rest();
                self.pos += rest.len() - rest.trim_start_matches([' ', '\t', '\n', '\r']).len();
            }
            c => {
                return Err(Self::error(
                    backslash,
                    format!("unknown escape sequence `\\{}`", c.escape_debug()),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::source::SourceText;
    use proptest::prelude::*;

    const DEMO: &str = r#"// demo
#![enable(implicit_some)]
Scene(
    camera: (position: (0, 4, -10), look_at: (0, 0, 0), up: (0, 5, 0), distance: 3, width: 4, height: 3),
    shaders: { "floor": Checkerboard(even: "black", odd: "white", scale: 2.0), black: SingleColor((0, 0, 0)) },
    objects: [
        Sphere(center: (0, 1, 0), radius: 1.0, shader: "blue"),
        /* nested /* comment */ */ Mesh(file: "models/bunny.obj", scale: 25, offset: (-3, 0, 0), shader: Some("green")),
    ],
)
"#;

    fn parse(src: &str) -> Outline {
        match Outline::parse(src) {
            Ok(outline) => outline,
            Err(e) => panic!("{src:?} failed at {}: {e}", e.offset),
        }
    }

    fn parse_err(src: &str) -> OutlineError {
        match Outline::parse(src) {
            Ok(outline) => panic!("{src:?} parsed: {outline:?}"),
            Err(e) => e,
        }
    }

    /// Builds a path from `a.b[2]["k"]`-like pieces: `f:` field, `i:` index, `k:` key.
    fn path(segments: &[&str]) -> ScenePath {
        segments.iter().fold(ScenePath::root(), |p, s| {
            if let Some(i) = s.strip_prefix("i:") {
                p.index(i.parse().unwrap())
            } else if let Some(k) = s.strip_prefix("k:") {
                p.key(k)
            } else {
                p.field(s)
            }
        })
    }

    fn text_at<'a>(src: &'a str, outline: &Outline, segments: &[&str]) -> &'a str {
        let node = outline
            .lookup(&path(segments))
            .unwrap_or_else(|| panic!("no node at {segments:?}"));
        &src[node.span.clone()]
    }

    fn root_text(src: &str) -> &str {
        let outline = parse(src);
        &src[outline.root().span.clone()]
    }

    /// Checks that every span lies in `src` on char boundaries, nests in its parent, and that
    /// siblings are in source order without overlapping.
    fn check_spans(src: &str, node: &Node) {
        let in_text = |span: &Span| {
            assert!(
                span.start <= span.end && span.end <= src.len(),
                "{span:?} in {src:?}"
            );
            assert!(src.is_char_boundary(span.start) && src.is_char_boundary(span.end));
        };
        let within = |inner: &Span, outer: &Span| {
            in_text(inner);
            assert!(outer.start <= inner.start && inner.end <= outer.end);
        };
        in_text(&node.span);
        let mut spans: Vec<Span> = Vec::new();
        if let Some(name) = node.name_span() {
            within(name, &node.span);
            assert_eq!(name.start, node.span.start);
            spans.push(name.clone());
        }
        if let NodeKind::Struct { fields, .. } = &node.kind {
            for field in fields {
                within(&field.name_span, &node.span);
                spans.push(field.name_span.clone());
                spans.push(field.value.span.clone());
            }
        } else {
            spans.extend(node.children().map(|c| c.span.clone()));
        }
        for pair in spans.windows(2) {
            assert!(pair[0].end <= pair[1].start, "{pair:?} out of order");
        }
        for child in node.children() {
            within(&child.span, &node.span);
            assert!(
                child.span.start > node.span.start,
                "child starts after its parent"
            );
            check_spans(src, child);
        }
    }

    #[test]
    fn demo_scene_lookups() {
        let outline = parse(DEMO);
        check_spans(DEMO, outline.root());
        assert_eq!(outline.extensions(), ["implicit_some"]);
        assert!(outline.extensions().iter().any(|e| e == "implicit_some"));
        assert_eq!(outline.root().name(DEMO), Some("Scene"));
        assert!(DEMO[outline.root().span.clone()].starts_with("Scene("));
        assert!(DEMO[outline.root().span.clone()].ends_with("],\n)"));

        assert_eq!(
            text_at(DEMO, &outline, &["objects", "i:1", "offset"]),
            "(-3, 0, 0)"
        );
        assert_eq!(
            text_at(DEMO, &outline, &["objects", "i:0", "radius"]),
            "1.0"
        );
        assert_eq!(
            text_at(DEMO, &outline, &["shaders", "k:floor", "scale"]),
            "2.0"
        );
        assert_eq!(
            text_at(DEMO, &outline, &["shaders", "k:black"]),
            "SingleColor((0, 0, 0))"
        );
        assert_eq!(
            text_at(DEMO, &outline, &["camera", "position", "i:2"]),
            "-10"
        );
        assert_eq!(
            text_at(DEMO, &outline, &["objects", "i:1", "shader"]),
            "Some(\"green\")"
        );
        assert_eq!(
            text_at(DEMO, &outline, &["objects", "i:0", "shader"]),
            "\"blue\""
        );
        assert_eq!(
            text_at(DEMO, &outline, &["objects", "i:1"])
                .split('(')
                .next(),
            Some("Mesh")
        );
        // Lenient: a field segment on a map, and an index into a newtype variant.
        assert_eq!(
            text_at(DEMO, &outline, &["shaders", "floor", "even"]),
            "\"black\""
        );
        assert_eq!(
            text_at(DEMO, &outline, &["shaders", "k:black", "i:0", "i:1"]),
            "0"
        );

        let object = outline.lookup(&path(&["objects", "i:1"])).unwrap();
        assert_eq!(object.name(DEMO), Some("Mesh"));
        let field = object.field("offset").unwrap();
        assert_eq!(&DEMO[field.name_span.clone()], "offset");
        assert!(object.field("radius").is_none());
        let shaders = outline.lookup(&path(&["shaders"])).unwrap();
        let floor = shaders.entry("floor").unwrap();
        assert_eq!(&DEMO[floor.key.span.clone()], "\"floor\"");
        assert_eq!(
            shaders.entry("black").unwrap().key_text.as_deref(),
            Some("black")
        );

        let shader = outline
            .lookup(&path(&["objects", "i:1", "shader"]))
            .unwrap();
        assert!(outline.is_some_wrapper(shader));
        assert_eq!(&DEMO[outline.unwrap_some(shader).span.clone()], "\"green\"");

        // The position of a value, as a line and column.
        let source = SourceText::new("demo.ron", DEMO);
        let radius = outline
            .lookup(&path(&["objects", "i:0", "radius"]))
            .unwrap();
        assert_eq!(source.line_col(radius.span.start), (7, 43));
    }

    #[test]
    fn missing_values() {
        let outline = parse(DEMO);
        let missing = path(&["objects", "i:0", "material", "color"]);
        assert_eq!(outline.lookup(&missing), None);
        let (node, matched) = outline.lookup_nearest(&missing);
        assert_eq!(matched, 2);
        assert_eq!(node.name(DEMO), Some("Sphere"));

        for segments in [
            &["objects", "i:2"][..],
            &["camera", "position", "i:3"],
            &["shaders", "k:white"],
            &["camera", "i:0"],
            &["objects", "fov"],
            &["objects", "i:0", "radius", "x"],
        ] {
            assert_eq!(outline.lookup(&path(segments)), None, "{segments:?}");
        }
        let (root, matched) = outline.lookup_nearest(&path(&["lights"]));
        assert_eq!((root.name(DEMO), matched), (Some("Scene"), 0));
        let (node, matched) = outline.lookup_nearest(&ScenePath::root());
        assert_eq!(
            (node.span.clone(), matched),
            (outline.root().span.clone(), 0)
        );
        assert_eq!(outline.lookup(&ScenePath::root()), Some(outline.root()));
    }

    #[test]
    fn some_is_transparent() {
        let src =
            "(light: Some((color: (1, 1, 1), power: 2)), list: Some(Some([10, 20])), n: None)";
        let outline = parse(src);
        assert_eq!(text_at(src, &outline, &["light", "power"]), "2");
        assert_eq!(text_at(src, &outline, &["light", "color", "i:1"]), "1");
        assert_eq!(text_at(src, &outline, &["list", "i:1"]), "20");
        assert_eq!(text_at(src, &outline, &["list"]), "Some(Some([10, 20]))");
        assert_eq!(text_at(src, &outline, &["n"]), "None");
        // A tuple variant named `Some` with two items is not an option.
        let src = "Some(1, 2)";
        let outline = parse(src);
        assert!(!outline.is_some_wrapper(outline.root()));
        // Whitespace and comments may separate a name from its parenthesis.
        let src = "(a: Some /* x */ ((b: 1)))";
        let outline = parse(src);
        assert_eq!(text_at(src, &outline, &["a", "b"]), "1");
        assert_eq!(text_at(src, &outline, &["a"]), "Some /* x */ ((b: 1))");
    }

    #[test]
    fn structs_and_tuples() {
        let outline = parse("()");
        assert_eq!(
            outline.root().kind,
            NodeKind::Tuple {
                name: None,
                items: vec![]
            }
        );
        let outline = parse("Unit()");
        assert_eq!(
            outline.root().kind,
            NodeKind::Tuple {
                name: Some(0..4),
                items: vec![]
            }
        );
        assert_eq!(parse("Unit").root().kind, NodeKind::Atom);

        let src = "(1, 2,)";
        match &parse(src).root().kind {
            NodeKind::Tuple { name: None, items } => {
                assert_eq!(
                    items
                        .iter()
                        .map(|n| &src[n.span.clone()])
                        .collect::<Vec<_>>(),
                    ["1", "2"]
                );
            }
            other => panic!("{other:?}"),
        }
        let src = "(a)";
        assert!(
            matches!(&parse(src).root().kind, NodeKind::Tuple { items, .. } if items.len() == 1)
        );

        let src = "( /* c */ a /* c */ : 1, b: (x),)";
        let outline = parse(src);
        let NodeKind::Struct { name: None, fields } = &outline.root().kind else {
            panic!("{:?}", outline.root());
        };
        let names: Vec<_> = fields.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(names, ["a", "b"]);
        assert_eq!(text_at(src, &outline, &["b"]), "(x)");

        let src = "Point(x: 1, y: 2)";
        let outline = parse(src);
        assert_eq!(outline.root().name(src), Some("Point"));
        assert!(matches!(outline.root().kind, NodeKind::Struct { .. }));
        assert_eq!(outline.root().span, 0..src.len());
        assert_eq!(outline.root().children().count(), 2);

        // Lenient: a key segment on a struct, a field segment inside a newtype.
        let src = "(shader: SingleColor((color: \"red\")))";
        let outline = parse(src);
        assert_eq!(text_at(src, &outline, &["k:shader", "color"]), "\"red\"");
    }

    #[test]
    fn lists_and_maps() {
        let src = "[1, [2, 3], {}, [], {(1, 2): \"pair\", [1]: [2],},]";
        let outline = parse(src);
        check_spans(src, outline.root());
        assert_eq!(text_at(src, &outline, &["i:1", "i:1"]), "3");
        assert_eq!(text_at(src, &outline, &["i:2"]), "{}");
        let map = outline.lookup(&path(&["i:4"])).unwrap();
        let NodeKind::Map(entries) = &map.kind else {
            panic!()
        };
        assert_eq!(entries.len(), 2);
        assert_eq!(&src[entries[0].key.span.clone()], "(1, 2)");
        assert_eq!(entries[0].key_text, None);
        assert_eq!(&src[entries[1].value.span.clone()], "[2]");
        assert_eq!(parse("[]").root().kind, NodeKind::List(vec![]));
    }

    #[test]
    fn map_key_texts() {
        let src = r##"{"a\"b\\": 1, "\u{1F600}\x41\n": 2, r#"raw "q""#: 3, ident: 4, r#type: 5,
            b"bytes": 6, 'c': 7, 8: 8, r"plain": 9, "con\
                 tinued": 10, None: 11}"##;
        let outline = parse(src);
        let NodeKind::Map(entries) = &outline.root().kind else {
            panic!()
        };
        let keys: Vec<_> = entries.iter().map(|e| e.key_text.as_deref()).collect();
        assert_eq!(
            keys,
            [
                Some("a\"b\\"),
                Some("😀A\n"),
                Some("raw \"q\""),
                Some("ident"),
                Some("type"),
                None,
                None,
                None,
                Some("plain"),
                Some("continued"),
                Some("None"),
            ]
        );
        assert_eq!(text_at(src, &outline, &["k:😀A\n"]), "2");
        assert_eq!(text_at(src, &outline, &["k:type"]), "5");
        assert_eq!(text_at(src, &outline, &["k:raw \"q\""]), "3");
    }

    #[test]
    fn number_literals() {
        for number in [
            "1",
            "-2.5",
            "+3",
            "1e-6",
            "1E+6",
            "-3.4101800e-003",
            "0x1F",
            "0xfe",
            "-0x1e",
            "0b101",
            "0o7",
            "1_000",
            "1_000.000_1",
            ".5",
            "-.5",
            "1.",
            "inf",
            "-inf",
            "+inf",
            "NaN",
            "-NaN",
            "+NaN",
            "inff32",
            "NaNf64",
            "-inff64",
            "1.5f32",
            "2f64",
            "7u8",
            "-7i64",
            "255_u8",
            "b'a'",
            "b'\\x7F'",
            "b'\\''",
            "1..5",
            "1..=5",
            "0.0..inf",
            "..",
            "..3",
            "..=3",
            "-1..",
            "b'a'..=b'z'",
            "1...5",
        ] {
            let outline = parse(number);
            assert_eq!(outline.root().kind, NodeKind::Atom, "{number}");
            assert_eq!(outline.root().span, 0..number.len(), "{number}");
            let list = format!("[{number}, {number},{number}]");
            let outline = parse(&list);
            assert_eq!(text_at(&list, &outline, &["i:2"]), number);
        }
        let src = "(a: -1, b: 2.0e10,)";
        let outline = parse(src);
        assert_eq!(text_at(src, &outline, &["a"]), "-1");
        assert_eq!(text_at(src, &outline, &["b"]), "2.0e10");
    }

    #[test]
    fn string_and_char_literals() {
        for literal in [
            r#""""#,
            r#""plain""#,
            r#""esc \" \\ \n \r \t \0 \' \x41 \u{1F600} \u{e9}""#,
            "\"multi\nline\"",
            "\"cont\\\n   inued\"",
            "\"cont\\\r\n   inued\"",
            r#""unicode é 😀""#,
            r#"r"raw \ string""#,
            r###"r#"raw "with" quotes"#"###,
            r####"r##"raw "# still"##"####,
            r#"b"bytes \xff""#,
            r##"br#"raw "bytes""#"##,
            r#"br"raw bytes""#,
            "'a'",
            r"'\''",
            r"'\\'",
            r"'\u{1F600}'",
            "'é'",
            "'\"'",
            "'('",
            "true",
            "false",
            "r#type",
            "r#foo.bar-baz+1",
            "_private",
            "héllo",
            "Ünïcödé",
        ] {
            let outline = parse(literal);
            assert_eq!(outline.root().kind, NodeKind::Atom, "{literal}");
            assert_eq!(outline.root().span, 0..literal.len(), "{literal}");
            let wrapped = format!("Wrapper(value: {literal}, next: 1)");
            let outline = parse(&wrapped);
            assert_eq!(text_at(&wrapped, &outline, &["value"]), literal);
            assert_eq!(text_at(&wrapped, &outline, &["next"]), "1");
        }
        // Brackets inside strings, chars and comments do not count.
        let src = r##"(a: ")]}", b: ')', /* ) */ c: r#")"#, // )
            d: 1)"##;
        let outline = parse(src);
        assert_eq!(text_at(src, &outline, &["d"]), "1");
    }

    #[test]
    fn raw_identifiers() {
        let src = "r#Struct(r#type: 1, r#match: r#enum, plain: 2)";
        let outline = parse(src);
        assert_eq!(outline.root().name(src), Some("r#Struct"));
        let field = outline.root().field("type").unwrap();
        assert_eq!(&src[field.name_span.clone()], "r#type");
        assert_eq!(text_at(src, &outline, &["match"]), "r#enum");
        assert_eq!(text_at(src, &outline, &["plain"]), "2");
    }

    #[test]
    fn comments() {
        let src =
            "/* a /* nested */ comment */ // line\n[ /**/ 1 /***/, /* /* */ */ 2 // x\n ] // end";
        let outline = parse(src);
        assert_eq!(text_at(src, &outline, &["i:1"]), "2");
        assert!(src[outline.root().span.clone()].starts_with('['));
        assert!(src[outline.root().span.clone()].ends_with(']'));
        assert_eq!(root_text("1 // no newline at the end"), "1");
        assert_eq!(root_text("/*/ still a comment */ 1"), "1");
        assert_eq!(root_text("\u{200E}\u{2028}\x0B\x0C 1 \u{85}"), "1");
    }

    #[test]
    fn attributes() {
        let src = "// header\n#![enable(implicit_some, unwrap_newtypes,)]\n# ! [ enable ( explicit_struct_names ) ]\n#![type = \"ronray::Scene\"]\n/* c */ #![schema = r\"x\"] Scene()";
        let outline = parse(src);
        assert_eq!(
            outline.extensions(),
            ["implicit_some", "unwrap_newtypes", "explicit_struct_names"]
        );
        assert_eq!(root_text(src), "Scene()");
        assert!(parse("1").extensions().is_empty());

        let e = parse_err("#![enable(implicit_some) 1");
        assert_eq!(e.message, "expected `]` to close the attribute, found `1`");
        assert_eq!(e.offset, 25);
        let e = parse_err("#![disable(x)] 1");
        assert_eq!(
            e.message,
            "expected `enable`, `type` or `schema` in an attribute, found `disable`"
        );
        assert_eq!(e.offset, 3);
        let e = parse_err("#[enable(x)] 1");
        assert_eq!(
            (e.offset, e.message.as_str()),
            (1, "expected `!` after `#` in an attribute, found `[`")
        );
        let e = parse_err("1 #![enable(x)]");
        assert_eq!(e.offset, 2);
    }

    #[test]
    fn unicode_positions() {
        let src = "Scene(name: \"é\", radius: 2.5, ünï: 'ß')";
        let outline = parse(src);
        let radius = outline.lookup(&path(&["radius"])).unwrap();
        assert_eq!(&src[radius.span.clone()], "2.5");
        let source = SourceText::new("u.ron", src);
        // `é` is two bytes but one column.
        assert_eq!(radius.span.start, 26);
        assert_eq!(source.line_col(radius.span.start), (1, 26));
        assert_eq!(text_at(src, &outline, &["ünï"]), "'ß'");
        let e = parse_err("(é: \"x)");
        assert_eq!(e.offset, 5);
        assert_eq!(SourceText::new("u", "(é: \"x)").line_col(e.offset), (1, 5));
    }

    #[test]
    fn crlf_line_endings() {
        let src = DEMO.replace('\n', "\r\n");
        let outline = parse(&src);
        check_spans(&src, outline.root());
        assert_eq!(
            text_at(&src, &outline, &["objects", "i:1", "offset"]),
            "(-3, 0, 0)"
        );
        let source = SourceText::new("crlf.ron", src.as_str());
        let radius = outline
            .lookup(&path(&["objects", "i:0", "radius"]))
            .unwrap();
        assert_eq!(source.line_col(radius.span.start), (7, 43));
        assert_eq!(source.line_text(3), "Scene(");
        assert_eq!(root_text("(\r\n  a: 1,\r\n)\r\n"), "(\r\n  a: 1,\r\n)");
    }

    #[test]
    fn syntax_errors() {
        let cases: &[(&str, usize, &str)] = &[
            ("", 0, "expected a value, found end of input"),
            (
                "  // only a comment",
                19,
                "expected a value, found end of input",
            ),
            ("(a: \"abc)", 4, "unterminated string"),
            ("[r#\"abc\"]", 1, "unterminated raw string"),
            ("(a: 'x", 4, "unterminated character literal"),
            (
                "(a: 'xy')",
                6,
                "expected `'` to close the character literal, found `y`",
            ),
            ("''", 0, "empty character literal"),
            ("Scene(a: (1, 2)", 5, "unclosed `(` opened here"),
            ("[1, [2, 3]", 0, "unclosed `[` opened here"),
            ("{\"a\": 1, ", 0, "unclosed `{` opened here"),
            (
                "(a: [1, 2)",
                9,
                "expected `,` or `]` after a list item, found `)`",
            ),
            (
                "(1, 2]",
                5,
                "expected `,` or `)` after a tuple item, found `]`",
            ),
            ("(a: 1, b)", 8, "expected `:` after field name, found `)`"),
            ("(a: 1, b 2)", 9, "expected `:` after field name, found `2`"),
            ("(a: 1, 2)", 7, "expected a field name, found `2`"),
            (
                "(a: 1 b: 2)",
                6,
                "expected `,` or `)` after a field value, found `b`",
            ),
            ("(a: 1, b: )", 10, "expected a value, found `)`"),
            ("{1 2}", 3, "expected `:` after map key, found `2`"),
            (
                "{1: 2 3: 4}",
                6,
                "expected `,` or `}` after a map value, found `3`",
            ),
            (
                "(a: 1))",
                6,
                "expected end of input after the root value, found `)`",
            ),
            (
                "Scene() Scene()",
                8,
                "expected end of input after the root value, found `Scene`",
            ),
            (
                "1 2",
                2,
                "expected end of input after the root value, found `2`",
            ),
            ("/* a /* b */", 0, "unterminated block comment"),
            ("[1, /* x ]", 4, "unterminated block comment"),
            ("\"\\q\"", 1, "unknown escape sequence `\\q`"),
            (
                "\"\\u{110000}\"",
                1,
                "invalid unicode escape, `110000` is not a unicode scalar value",
            ),
            (
                "\"\\u{}\"",
                1,
                "invalid unicode escape, expected 1 to 6 hex digits in `\\u{...}`",
            ),
            (
                "\"\\xZZ\"",
                1,
                "invalid escape sequence, expected two hex digits after `\\x`",
            ),
            ("[-]", 2, "expected a number after the sign, found `]`"),
            ("[.]", 1, "expected a number, found `.`"),
            ("(a: @)", 4, "expected a value, found `@`"),
            (
                "1..=",
                4,
                "expected a number after `..=`, found end of input",
            ),
            ("r#\"", 0, "unterminated raw string"),
            (
                "r##x",
                3,
                "expected `\"` to start the raw string, found `x`",
            ),
        ];
        for &(src, offset, message) in cases {
            let e = parse_err(src);
            assert_eq!((e.offset, e.message.as_str()), (offset, message), "{src:?}");
            assert_eq!(e.to_string(), message);
        }
    }

    #[test]
    fn nesting_depth_is_limited() {
        let ok = format!("{}{}", "[".repeat(MAX_DEPTH), "]".repeat(MAX_DEPTH));
        parse(&ok);
        let mixed = format!(
            "{}1{}",
            "Some((a: {k: ".repeat(MAX_DEPTH / 3),
            "}))".repeat(MAX_DEPTH / 3)
        );
        parse(&mixed);
        let deep = format!("{}{}", "[".repeat(MAX_DEPTH + 1), "]".repeat(MAX_DEPTH + 1));
        let e = parse_err(&deep);
        assert_eq!(e.offset, MAX_DEPTH);
        assert!(e.message.contains("nested too deeply"), "{}", e.message);
        // Unclosed, very deep input fails on depth before the end of input.
        let e = parse_err(&"(".repeat(100_000));
        assert_eq!(e.offset, MAX_DEPTH);
        // Brackets live on the heap, not the call stack: full depth needs little stack.
        let deepest = format!(
            "{}1{}",
            "Some((a: {k: [".repeat(MAX_DEPTH / 4),
            "]}))".repeat(MAX_DEPTH / 4)
        );
        let small_stack = std::thread::Builder::new().stack_size(256 * 1024);
        let outline = small_stack
            .spawn(move || Outline::parse(&deepest).map(|_| ()))
            .unwrap();
        assert_eq!(outline.join().unwrap(), Ok(()));
    }

    #[test]
    fn accepts_what_ron_accepts() {
        let documents = [
            DEMO,
            "Scene(objects: [], lights: [Point(position: (1, 2, 3), color: (1, 1, 1))])",
            "#![enable(unwrap_newtypes)] [1, 2.5, -3e2, 0x10, b'x', 'y', \"z\", r#\"w\"#]",
            "{ \"a\": (1, 2), 3: [true, false], (): None, Some(1): Some(Some(2)) }",
            "(a: 1..=5, b: .., c: ..3, d: 0.5.., e: inf, f: -NaN, g: 1_000u32)",
            "/* /* */ */ r#type(r#match: b\"bytes\", x: br##\"raw\"##,)",
            "(\u{2028}a\u{85}:\u{200E}1)",
        ];
        for document in documents {
            ron::from_str::<ron::Value>(document)
                .unwrap_or_else(|e| panic!("ron rejects {document:?}: {e}"));
            let outline = parse(document);
            check_spans(document, outline.root());
        }
    }

    /// Byte-level edits of the demo text, re-read as (lossy) UTF-8.
    fn mutated_demo() -> impl Strategy<Value = String> {
        let edit = (
            any::<prop::sample::Index>(),
            0u8..3,
            prop::sample::select(b"()[]{},:\"'#!/*\\r.-+e_0 \n\xc3\xa9x".to_vec()),
        );
        prop::collection::vec(edit, 1..6).prop_map(|edits| {
            let mut bytes = DEMO.as_bytes().to_vec();
            for (at, op, byte) in edits {
                let i = at.index(bytes.len() + 1);
                match op {
                    0 if i < bytes.len() => {
                        bytes.remove(i);
                    }
                    1 if i < bytes.len() => bytes[i] = byte,
                    _ => bytes.insert(i, byte),
                }
            }
            String::from_utf8_lossy(&bytes).into_owned()
        })
    }

    /// Checks the invariants of [`Outline::parse`] on any input.
    fn check_any(src: &str) -> Result<(), TestCaseError> {
        let ron_ok = ron::from_str::<ron::Value>(src).is_ok();
        match Outline::parse(src) {
            Ok(outline) => {
                check_spans(src, outline.root());
                // Every value's text is a document of its own.
                let mut stack = vec![outline.root()];
                while let Some(node) = stack.pop() {
                    let text = &src[node.span.clone()];
                    let alone = Outline::parse(text);
                    prop_assert!(alone.is_ok(), "{text:?} from {src:?}: {alone:?}");
                    prop_assert_eq!(alone.unwrap().root().span.clone(), 0..text.len());
                    stack.extend(node.children());
                }
            }
            Err(e) => {
                prop_assert!(!ron_ok, "ron accepts {src:?}, outline fails: {e:?}");
                prop_assert!(e.offset <= src.len() && src.is_char_boundary(e.offset));
                prop_assert!(!e.message.is_empty());
            }
        }
        Ok(())
    }

    /// A generated value: its text, and the text expected at each path below it.
    type Generated = (String, Vec<(Vec<Segment>, String)>);

    fn separator() -> impl Strategy<Value = &'static str> {
        prop::sample::select(vec![
            "",
            " ",
            "\n",
            "/* c */",
            "// c\n",
            "\r\n",
            "\t",
            " /* /* n */ */ ",
        ])
    }

    fn leaf() -> impl Strategy<Value = Generated> {
        prop::sample::select(vec![
            "1",
            "-2.5",
            "+3",
            "1e-6",
            "-3.4101800e-003",
            "0x1F",
            "0b101",
            "0o7",
            "1_000",
            ".5",
            "inf",
            "-inf",
            "NaN",
            "+inf",
            "1.0f32",
            "7u8",
            "1..5",
            "..=3",
            "true",
            "false",
            "\"str\"",
            "\"esc \\\" \\u{1F600}\"",
            "r#\"raw\"#",
            "b\"bytes\"",
            "br\"raw\"",
            "'c'",
            "'\\''",
            "b'x'",
            "Foo",
            "None",
            "r#match",
            "\"é\"",
            "()",
        ])
        .prop_map(|t| (t.to_owned(), vec![(vec![], t.to_owned())]))
    }

    /// Joins `items` (text, separator before, separator after) with commas between `open` and
    /// `close`.
    fn join(open: &str, close: &str, items: &[(String, &str, &str)], trailing: bool) -> String {
        let mut text = open.to_owned();
        for (i, (item, before, after)) in items.iter().enumerate() {
            text.push_str(before);
            text.push_str(item);
            text.push_str(after);
            if i + 1 < items.len() || trailing {
                text.push(',');
            }
        }
        text.push_str(close);
        text
    }

    /// Prefixes the expected paths of `child` with `segment`.
    fn nest(out: &mut Vec<(Vec<Segment>, String)>, segment: Option<Segment>, child: &Generated) {
        for (path, text) in &child.1 {
            if segment.is_none() && path.is_empty() {
                continue;
            }
            out.push((
                segment
                    .iter()
                    .cloned()
                    .chain(path.iter().cloned())
                    .collect(),
                text.clone(),
            ));
        }
    }

    fn generated_value() -> impl Strategy<Value = Generated> {
        leaf().prop_recursive(4, 40, 4, |inner| {
            let items = prop::collection::vec((inner.clone(), separator(), separator()), 0..4);
            let name = prop::sample::select(vec!["", "Name", "r#type", "Ünï", "Some"]);
            let kind = 0u8..4;
            (items, name, separator(), any::<bool>(), kind).prop_map(
                |(items, name, gap, trailing, kind)| {
                    let mut paths = Vec::new();
                    let name = if name.is_empty() {
                        String::new()
                    } else {
                        format!("{name}{gap}")
                    };
                    let text = match kind {
                        // A list, or a (named) tuple.
                        0 | 1 => {
                            let parts: Vec<_> = items
                                .iter()
                                .map(|(v, b, a)| (v.0.clone(), *b, *a))
                                .collect();
                            for (i, (child, _, _)) in items.iter().enumerate() {
                                nest(&mut paths, Some(Segment::Index(i)), child);
                            }
                            if kind == 0 {
                                join("[", "]", &parts, trailing)
                            } else {
                                let name = if name.starts_with("Some") {
                                    String::new()
                                } else {
                                    name
                                };
                                join(
                                    &format!("{name}("),
                                    ")",
                                    &parts,
                                    trailing && !parts.is_empty(),
                                )
                            }
                        }
                        // A (named) struct.
                        2 => {
                            let parts: Vec<_> = items
                                .iter()
                                .enumerate()
                                .map(|(i, (v, b, a))| (format!("f{i}{a}:{b}{}", v.0), *b, *a))
                                .collect();
                            for (i, (child, _, _)) in items.iter().enumerate() {
                                nest(&mut paths, Some(Segment::Field(format!("f{i}"))), child);
                            }
                            let name = if name.starts_with("Some") {
                                String::new()
                            } else {
                                name
                            };
                            join(
                                &format!("{name}("),
                                ")",
                                &parts,
                                trailing && !parts.is_empty(),
                            )
                        }
                        // A map with identifier and string keys, or `Some(x)`.
                        _ if items.is_empty() || !name.starts_with("Some") => {
                            let parts: Vec<_> = items
                                .iter()
                                .enumerate()
                                .map(|(i, (v, b, a))| {
                                    let key = if i % 2 == 0 {
                                        format!("k{i}")
                                    } else {
                                        format!("\"key {i}\"")
                                    };
                                    (format!("{key}{a}:{b}{}", v.0), *b, *a)
                                })
                                .collect();
                            for (i, (child, _, _)) in items.iter().enumerate() {
                                let key = if i % 2 == 0 {
                                    format!("k{i}")
                                } else {
                                    format!("key {i}")
                                };
                                nest(&mut paths, Some(Segment::Key(key)), child);
                            }
                            join("{", "}", &parts, trailing)
                        }
                        _ => {
                            let (child, before, after) = &items[0];
                            nest(&mut paths, None, child);
                            format!("{name}({before}{}{after})", child.0)
                        }
                    };
                    paths.push((vec![], text.clone()));
                    (text, paths)
                },
            )
        })
    }

    proptest! {
        #![proptest_config(crate::rng::proptest_config(2000))]

        #[test]
        fn mutations_of_the_demo_never_panic(src in mutated_demo()) {
            check_any(&src)?;
        }

        #[test]
        fn ron_like_strings_never_panic(src in "[a-zA-Z0-9(){}\\[\\],:\"'#!/*\\\\ .+_\n-]{0,40}") {
            check_any(&src)?;
        }

        #[test]
        fn generated_documents_outline_exactly(
            (value, expected) in generated_value(),
            attribute in any::<bool>(),
            before in separator(),
            after in separator(),
        ) {
            let prefix = if attribute { "#![enable(implicit_some)]" } else { "" };
            let src = format!("{prefix}{before}{value}{after}");
            let ron = ron::from_str::<ron::Value>(&src);
            prop_assert!(ron.is_ok(), "ron rejects {:?}: {:?}", src, ron);
            let outline = Outline::parse(&src);
            prop_assert!(outline.is_ok(), "{:?}: {:?}", src, outline);
            let outline = outline.unwrap();
            check_spans(&src, outline.root());
            for (segments, text) in expected {
                let path = segments.iter().fold(ScenePath::root(), |p, s| match s {
                    Segment::Field(f) => p.field(f),
                    Segment::Index(i) => p.index(*i),
                    Segment::Key(k) => p.key(k),
                });
                let node = outline.lookup(&path);
                prop_assert!(node.is_some(), "{} not found in {:?}", path, src);
                prop_assert_eq!(node.unwrap().text(&src), text.as_str(), "at {} in {:?}", path, src);
            }
        }

        #[test]
        fn arbitrary_strings_never_panic(src in "\\PC{0,40}") {
            check_any(&src)?;
        }
    }
}

/// Why this module exists, measured on the `ron` this crate builds with (0.12.3): each test
/// pins one thing `ron` cannot do that the scene diagnostics need. If a `ron` upgrade makes
/// one of them fail, the part of the outline it justifies may be able to go (issue 11).
#[cfg(test)]
mod what_ron_cannot_do {
    use ron::value::RawValue;
    use serde::{Deserialize, de};

    /// A validating newtype, the way issue 11 proposed checking values in serde.
    #[derive(Debug)]
    struct Positive;
    impl<'de> Deserialize<'de> for Positive {
        fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            let v = f32::deserialize(d)?;
            if v > 0.0 {
                Ok(Positive)
            } else {
                Err(de::Error::custom(format!("must be > 0, found {v}")))
            }
        }
    }

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    enum Shader {
        Checkerboard {
            #[serde(default)]
            even: Option<String>,
            #[serde(default)]
            odd: Option<String>,
            scale: Positive,
        },
    }

    #[derive(Debug, Deserialize)]
    #[allow(dead_code)]
    struct Items<'a> {
        #[serde(borrow)]
        objects: Vec<&'a RawValue>,
    }

    /// contracts.md: a checkerboard missing a shader reports the missing shader, even with
    /// a zero or NaN scale. A newtype checked during deserialisation fails first, at the
    /// scale: the spec's order needs the checks after deserialisation, and so the
    /// positions of values that were deserialised (which `ron` does not keep).
    #[test]
    fn a_validating_newtype_breaks_the_spec_error_order() {
        for src in [
            "Checkerboard(scale: NaN)",
            "Checkerboard(even: Some(\"w\"), scale: 0)",
        ] {
            let e = ron::from_str::<Shader>(src).unwrap_err();
            assert!(e.code.to_string().contains("must be > 0"), "{src}: {e}");
        }
    }

    /// `RawValue` cuts a list into items with byte offsets, and a newtype's error inside
    /// one item has an exact span: this much `ron` can do.
    #[test]
    fn raw_values_give_items_and_offsets() {
        let src = "(objects: [Checkerboard(even: Some(\"w\"), odd: Some(\"b\"), scale: 0), \
                   Checkerboard(even: Some(\"w\"), odd: Some(\"b\"), scale: 1)])";
        let items = ron::from_str::<Items>(src).unwrap();
        let offsets: Vec<usize> = items
            .objects
            .iter()
            .map(|r| r.get_ron().as_ptr() as usize - src.as_ptr() as usize)
            .collect();
        let second = src.rfind("Checkerboard").unwrap();
        assert_eq!(offsets, [11, second]);
        let e = items.objects[0].into_rust::<Shader>().unwrap_err();
        // Columns are 1-based, within the item's own text.
        let zero = items.objects[0].get_ron().find("0)").unwrap() + 1;
        assert_eq!((e.span.start.col, e.span.end.col), (zero, zero + 1));
        assert!(items.objects[1].into_rust::<Shader>().is_ok());
    }

    /// One syntax error anywhere loses every item: no item is recovered, so errors in the
    /// items before it cannot be reported from `ron` alone.
    #[test]
    fn a_syntax_error_loses_every_item() {
        let src = "(objects: [Checkerboard(scale: 0), Checkerboard(scale 1)])";
        assert!(ron::from_str::<Items>(src).is_err());
    }

    /// An unclosed `(` is reported where `ron` gave up (at the end of the file), with no
    /// record of where the bracket was opened: the outline's bracket stack is what lets
    /// the diagnostic say "this `(` is not closed" at its line.
    #[test]
    fn an_unclosed_bracket_is_reported_at_the_end() {
        let src = "(objects: [Checkerboard(scale: 1), Checkerboard(scale: 2)\n\n\n";
        let e = ron::from_str::<Items>(src).unwrap_err();
        assert_eq!(e.span.end.line, 4, "{e}");
        assert!(!e.to_string().contains("1:11"), "{e}");
    }
}

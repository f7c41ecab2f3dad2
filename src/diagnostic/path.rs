//! A path to a value inside a scene file, such as `objects[3].radius` or
//! `shaders.floor.scale`.
//!
//! Paths name values the way a scene author reads them: struct fields with a dot, list
//! elements with `[i]`, and map entries (named shaders) with a dot when the key is a plain
//! identifier and `["key"]` otherwise. The loader turns a path back into a line and column
//! through [`crate::scene::outline::Outline::lookup`].

use std::fmt;

/// One step of a [`ScenePath`].
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Segment {
    /// A named field of a struct or struct-like variant: `.radius`.
    Field(String),
    /// An element of a list or tuple: `[3]`.
    Index(usize),
    /// An entry of a map, by its key: `.floor` or `["my floor"]`.
    Key(String),
}

/// A path from the root of a scene file to one value in it.
///
/// Shared, not copied, when cloned: every sphere of a 100,000-sphere list carries its
/// list's path, and copying the segments for each took half the list's load time.
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash)]
pub struct ScenePath {
    segments: std::sync::Arc<[Segment]>,
}

impl ScenePath {
    /// The path of the whole file.
    #[must_use]
    pub fn root() -> Self {
        Self::default()
    }

    /// The segments from the root, outermost first.
    #[must_use]
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Whether this is the path of the whole file.
    #[must_use]
    pub fn is_root(&self) -> bool {
        self.segments.is_empty()
    }

    /// This path extended by a struct field.
    #[must_use]
    pub fn field(&self, name: &str) -> Self {
        self.with(Segment::Field(name.to_owned()))
    }

    /// This path extended by a list index.
    #[must_use]
    pub fn index(&self, i: usize) -> Self {
        self.with(Segment::Index(i))
    }

    /// This path extended by a map key.
    #[must_use]
    pub fn key(&self, key: &str) -> Self {
        self.with(Segment::Key(key.to_owned()))
    }

    /// This path extended by all segments of `tail`.
    #[must_use]
    pub fn join(&self, tail: &ScenePath) -> Self {
        let mut segments = self.segments.to_vec();
        segments.extend(tail.segments.iter().cloned());
        Self {
            segments: segments.into(),
        }
    }

    /// The path without its last segment (the root stays the root).
    #[must_use]
    pub fn parent(&self) -> Self {
        let mut segments = self.segments.to_vec();
        segments.pop();
        Self {
            segments: segments.into(),
        }
    }

    fn with(&self, segment: Segment) -> Self {
        let mut segments = self.segments.to_vec();
        segments.push(segment);
        Self {
            segments: segments.into(),
        }
    }
}

fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

impl fmt::Display for ScenePath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.segments.is_empty() {
            return f.write_str("(scene)");
        }
        for (i, segment) in self.segments.iter().enumerate() {
            match segment {
                Segment::Field(name) if i == 0 => write!(f, "{name}")?,
                Segment::Field(name) => write!(f, ".{name}")?,
                Segment::Index(index) => write!(f, "[{index}]")?,
                Segment::Key(key) if is_identifier(key) => write!(f, ".{key}")?,
                Segment::Key(key) => write!(f, "[{key:?}]")?,
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn displays_fields_indices_and_keys() {
        let p = ScenePath::root().field("objects").index(3).field("radius");
        assert_eq!(p.to_string(), "objects[3].radius");
        let p = ScenePath::root()
            .field("shaders")
            .key("floor")
            .field("scale");
        assert_eq!(p.to_string(), "shaders.floor.scale");
        let p = ScenePath::root().field("shaders").key("my floor");
        assert_eq!(p.to_string(), "shaders[\"my floor\"]");
        assert_eq!(ScenePath::root().to_string(), "(scene)");
    }

    #[test]
    fn parent_and_join() {
        let a = ScenePath::root().field("objects").index(1);
        let b = ScenePath::root().field("radius");
        assert_eq!(a.join(&b).to_string(), "objects[1].radius");
        assert_eq!(a.join(&b).parent(), a);
    }
}

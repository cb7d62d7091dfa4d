//! Places in a motion spec: JSON paths like `motions[1].poses[3].weight`, kept as segments.

use std::fmt;

/// One step of a [`FieldPath`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Segment {
    /// An object member.
    Key(String),
    /// An array element.
    Index(usize),
}

/// A place in a spec, from the top level down (empty: the top level itself).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FieldPath(Vec<Segment>);

impl FieldPath {
    /// The top level.
    pub fn root() -> FieldPath {
        FieldPath(Vec::new())
    }

    /// The member `key` of the top level.
    pub fn key(key: &str) -> FieldPath {
        FieldPath::root().then_key(key)
    }

    /// This path, then the member `key`.
    pub fn then_key(mut self, key: &str) -> FieldPath {
        self.0.push(Segment::Key(key.to_string()));
        self
    }

    /// This path, then the element `index`.
    pub fn then_index(mut self, index: usize) -> FieldPath {
        self.0.push(Segment::Index(index));
        self
    }

    /// This path, then `rest`.
    pub fn join(mut self, rest: FieldPath) -> FieldPath {
        self.0.extend(rest.0);
        self
    }

    /// The segments, from the top level down.
    pub fn segments(&self) -> &[Segment] {
        &self.0
    }

    /// Whether this is the top level.
    pub fn is_root(&self) -> bool {
        self.0.is_empty()
    }

    /// The path as serde_path_to_error reports it, taken apart into segments.
    pub(crate) fn from_serde(path: &serde_path_to_error::Path) -> FieldPath {
        use serde_path_to_error::Segment as S;
        let mut out = FieldPath::root();
        for s in path.iter() {
            out = match s {
                S::Seq { index } => out.then_index(*index),
                S::Map { key } => out.then_key(key),
                S::Enum { variant } => out.then_key(variant),
                S::Unknown => out,
            };
        }
        out
    }
}

impl fmt::Display for FieldPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, s) in self.0.iter().enumerate() {
            match s {
                Segment::Key(k) if i == 0 => write!(f, "{k}")?,
                Segment::Key(k) => write!(f, ".{k}")?,
                Segment::Index(n) => write!(f, "[{n}]")?,
            }
        }
        Ok(())
    }
}

/// A check that spans several fields failed: where, and what is wrong.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct FieldError {
    /// Where, relative to the motion object.
    pub path: FieldPath,
    /// What is wrong and what was expected.
    pub message: String,
}

impl FieldError {
    /// The error at `path`.
    pub fn at(path: FieldPath, message: impl fmt::Display) -> FieldError {
        FieldError {
            path,
            message: message.to_string(),
        }
    }
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.path.is_root() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "{}: {}", self.path, self.message)
        }
    }
}

//! Where a field is in spec text: the line and column of the value a [`FieldPath`] names, for
//! the errors of checks that span several fields (which serde reports at the end of the
//! object, or of the file). A small scanner of JSON text, independent of serde: it walks
//! down the path, skipping what lies before, and gives up (`None`) on text it cannot read.

use super::field::{FieldPath, Segment};

/// How deep the scanner goes (serde_json's own limit is 128).
const MAX_DEPTH: usize = 256;

/// The line and column (1-based, the column in bytes as serde_json counts it) of the value at
/// the deepest prefix of `path` that the text holds: a missing field is placed at the object
/// that lacks it.
pub(crate) fn locate(text: &[u8], path: &FieldPath) -> Option<(usize, usize)> {
    let mut s = Scanner { text, at: 0 };
    s.space();
    for seg in path.segments() {
        let start = s.at;
        let found = match seg {
            Segment::Key(k) => s.member(k),
            Segment::Index(i) => s.element(*i),
        };
        if found.is_none() {
            s.at = start;
            break;
        }
    }
    Some(line_column(text, s.at))
}

fn line_column(text: &[u8], at: usize) -> (usize, usize) {
    let before = &text[..at.min(text.len())];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let column = before.iter().rev().take_while(|&&b| b != b'\n').count() + 1;
    (line, column)
}

struct Scanner<'a> {
    text: &'a [u8],
    at: usize,
}

impl Scanner<'_> {
    fn peek(&self) -> Option<u8> {
        self.text.get(self.at).copied()
    }

    fn space(&mut self) {
        while matches!(self.peek(), Some(b' ' | b'\t' | b'\n' | b'\r')) {
            self.at += 1;
        }
    }

    fn eat(&mut self, b: u8) -> Option<()> {
        self.space();
        (self.peek() == Some(b)).then(|| self.at += 1)
    }

    /// In an object at the cursor, moves to the value of member `key`.
    fn member(&mut self, key: &str) -> Option<()> {
        self.eat(b'{')?;
        self.space();
        if self.peek() == Some(b'}') {
            return None;
        }
        loop {
            self.space();
            let name = self.string()?;
            self.eat(b':')?;
            self.space();
            if name == key {
                return Some(());
            }
            self.value(0)?;
            self.space();
            match self.peek()? {
                b',' => self.at += 1,
                _ => return None,
            }
        }
    }

    /// In an array at the cursor, moves to element `index`.
    fn element(&mut self, index: usize) -> Option<()> {
        self.eat(b'[')?;
        for _ in 0..index {
            self.space();
            if self.peek() == Some(b']') {
                return None;
            }
            self.value(0)?;
            self.eat(b',')?;
        }
        self.space();
        (self.peek() != Some(b']')).then_some(())
    }

    /// A string at the cursor, its escapes decoded (`\u` escapes as written).
    fn string(&mut self) -> Option<String> {
        if self.peek() != Some(b'"') {
            return None;
        }
        self.at += 1;
        let mut out = Vec::new();
        loop {
            let b = self.peek()?;
            self.at += 1;
            match b {
                b'"' => return String::from_utf8(out).ok(),
                b'\\' => {
                    let e = self.peek()?;
                    self.at += 1;
                    out.push(match e {
                        b'n' => b'\n',
                        b't' => b'\t',
                        b'r' => b'\r',
                        b'b' => 8,
                        b'f' => 12,
                        other => other,
                    });
                }
                other => out.push(other),
            }
        }
    }

    /// Skips the value at the cursor.
    fn value(&mut self, depth: usize) -> Option<()> {
        if depth > MAX_DEPTH {
            return None;
        }
        self.space();
        match self.peek()? {
            b'"' => self.string().map(|_| ()),
            open @ (b'{' | b'[') => {
                let close = if open == b'{' { b'}' } else { b']' };
                self.at += 1;
                self.space();
                if self.peek() == Some(close) {
                    self.at += 1;
                    return Some(());
                }
                loop {
                    if open == b'{' {
                        self.space();
                        self.string()?;
                        self.eat(b':')?;
                    }
                    self.value(depth + 1)?;
                    self.space();
                    match self.peek()? {
                        b',' => self.at += 1,
                        c if c == close => {
                            self.at += 1;
                            return Some(());
                        }
                        _ => return None,
                    }
                }
            }
            _ => {
                // A number or a literal: up to the next delimiter.
                let start = self.at;
                while self.peek().is_some_and(|b| {
                    !matches!(b, b',' | b']' | b'}' | b' ' | b'\t' | b'\n' | b'\r')
                }) {
                    self.at += 1;
                }
                (self.at > start).then_some(())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path(p: &[Segment]) -> FieldPath {
        p.iter().fold(FieldPath::root(), |f, s| match s {
            Segment::Key(k) => f.then_key(k),
            Segment::Index(i) => f.then_index(*i),
        })
    }

    #[test]
    fn a_field_is_found_at_its_value_and_a_missing_one_at_its_object() {
        let text = b"{\n \"name\": \"a,b\",\n \"poses\": [\n  {\"translation\": [1, 2, 3]},\n  {\"node\": \"x\\\"y\", \"rotate\": {\"axis\": [0, 0, 1]}}\n ]\n}\n";
        let k = |s: &str| Segment::Key(s.to_string());
        // poses[1].rotate: line 5, at the `{` after `"rotate": `.
        let at = locate(text, &path(&[k("poses"), Segment::Index(1), k("rotate")])).unwrap();
        let line5 = "  {\"node\": \"x\\\"y\", \"rotate\": ";
        assert_eq!(at, (5, line5.len() + 1));
        // poses[0].time is missing: the pose itself, line 4 column 3.
        assert_eq!(
            locate(text, &path(&[k("poses"), Segment::Index(0), k("time")])),
            Some((4, 3))
        );
        // poses[7]: no such pose: the list, line 3.
        assert_eq!(
            locate(text, &path(&[k("poses"), Segment::Index(7)])),
            Some((3, 11))
        );
        assert_eq!(locate(text, &FieldPath::root()), Some((1, 1)));
    }
}

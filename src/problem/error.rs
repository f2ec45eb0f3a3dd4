//! Input errors: each names the file, the line and column, and the key, and
//! says what is wrong.

use std::fmt;

/// Bad input (a problem file that cannot be read, parsed or validated).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum InputError {
    /// The file could not be read.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A section the command needs is absent.
    #[error("{path}: {message}")]
    Missing {
        /// The file.
        path: String,
        /// What is missing.
        message: String,
    },
    /// The file is not valid TOML/JSON or does not match the schema.
    #[error("{path}:{at}: {message}")]
    Syntax {
        /// The file.
        path: String,
        /// Where in it.
        at: Location,
        /// What is wrong.
        message: String,
    },
    /// A value is out of range or refers to something that does not exist.
    #[error("{path}:{at}: {key}: {message}")]
    Invalid {
        /// The file.
        path: String,
        /// Where in it.
        at: Location,
        /// The key path, e.g. `phase[2].steering.pitch.variable`.
        key: String,
        /// What is wrong.
        message: String,
    },
}

/// Line and column (1-based), when known.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Location {
    /// Line, 1-based (0 = unknown).
    pub line: usize,
    /// Column, 1-based.
    pub column: usize,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            write!(f, "?")
        } else {
            write!(f, "{}:{}", self.line, self.column)
        }
    }
}

impl Location {
    /// Location of byte offset `offset` in `text`.
    pub fn of_offset(text: &str, offset: usize) -> Location {
        let offset = offset.min(text.len());
        let before = &text[..offset];
        let line = before.matches('\n').count() + 1;
        let column = before.rfind('\n').map_or(offset, |nl| offset - nl - 1) + 1;
        Location { line, column }
    }
}

/// One step of a key path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Seg {
    /// A table key.
    Key(String),
    /// An array index.
    Index(usize),
}

/// A dotted key path such as `phase[2].steering.pitch.variable`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct KeyPath(pub Vec<Seg>);

impl KeyPath {
    /// Extends the path by a key.
    pub fn key(&self, k: &str) -> KeyPath {
        let mut p = self.clone();
        p.0.push(Seg::Key(k.to_string()));
        p
    }
    /// Extends the path by an array index.
    pub fn index(&self, i: usize) -> KeyPath {
        let mut p = self.clone();
        p.0.push(Seg::Index(i));
        p
    }
}

impl fmt::Display for KeyPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, s) in self.0.iter().enumerate() {
            match s {
                Seg::Key(k) if i == 0 => write!(f, "{k}")?,
                Seg::Key(k) => write!(f, ".{k}")?,
                Seg::Index(n) => write!(f, "[{n}]")?,
            }
        }
        Ok(())
    }
}

/// Finds where a key path's value starts in a TOML document.
pub fn locate_toml(text: &str, path: &KeyPath) -> Location {
    let Ok(root) = toml::de::DeTable::parse(text) else {
        return Location::default();
    };
    let mut best = Location::default();
    let mut cur: Option<&toml::Spanned<toml::de::DeValue>> = None;
    for seg in &path.0 {
        let next = match (seg, cur) {
            (Seg::Key(k), None) => root.get_ref().get(k.as_str()),
            (Seg::Key(k), Some(v)) => v.get_ref().get(k.as_str()),
            (Seg::Index(i), Some(v)) => v.get_ref().get(*i),
            (Seg::Index(_), None) => None,
        };
        match next {
            Some(n) => {
                cur = Some(n);
                best = Location::of_offset(text, n.span().start);
            }
            None => break,
        }
    }
    best
}

/// The closest of `candidates` to `word` (edit distance ≤ 3), for "did you mean".
pub fn suggest<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    fn dist(a: &str, b: &str) -> usize {
        let b: Vec<char> = b.chars().collect();
        let mut row: Vec<usize> = (0..=b.len()).collect();
        for (i, ca) in a.chars().enumerate() {
            let mut prev = row[0];
            row[0] = i + 1;
            for (j, cb) in b.iter().enumerate() {
                let cur = row[j + 1];
                row[j + 1] = (prev + usize::from(ca != *cb)).min(row[j] + 1).min(cur + 1);
                prev = cur;
            }
        }
        row[b.len()]
    }
    candidates
        .into_iter()
        .map(|c| (dist(word, c), c))
        .filter(|(d, _)| *d <= 3)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locates_nested_keys() {
        let text = "a = 1\n[[phase]]\nname = \"x\"\n[[phase]]\nstep_s = -1\n";
        let p = KeyPath::default().key("phase").index(1).key("step_s");
        assert_eq!(
            locate_toml(text, &p),
            Location {
                line: 5,
                column: 10
            }
        );
        assert_eq!(p.to_string(), "phase[1].step_s");
    }

    #[test]
    fn suggests_close_names() {
        assert_eq!(
            suggest("altitud_m", ["altitude_m", "mach"]),
            Some("altitude_m")
        );
        assert_eq!(suggest("zzzzzzzz", ["altitude_m"]), None);
    }
}

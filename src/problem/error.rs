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
    #[error("{path}{at}: {message}")]
    Syntax {
        /// The file.
        path: String,
        /// Where in it.
        at: Location,
        /// What is wrong.
        message: String,
    },
    /// A value is out of range or refers to something that does not exist.
    #[error("{path}{at}: {}{message}", key_prefix(key))]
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

/// `:LINE:COLUMN` after a file name, or nothing when the place is not known
/// (a file struct built with no text, a command-line argument).
impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            Ok(())
        } else {
            write!(f, ":{}:{}", self.line, self.column)
        }
    }
}

/// `KEY: ` before a message, or nothing for an empty key.
fn key_prefix(key: &str) -> String {
    if key.is_empty() {
        String::new()
    } else {
        format!("{key}: ")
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

/// Makes the errors of one input text: each names the text's file, the
/// place of the key in it (when the text is at hand) and the key.
#[derive(Clone, Copy, Debug)]
pub struct Locator<'a> {
    /// The file name, for messages.
    pub name: &'a str,
    /// The TOML text (empty: a file struct with no text, no line known).
    pub text: &'a str,
}

impl Locator<'_> {
    /// An [`InputError::Invalid`] at `path`.
    pub fn invalid(&self, path: &KeyPath, message: impl Into<String>) -> InputError {
        InputError::Invalid {
            path: self.name.to_string(),
            at: if self.text.is_empty() {
                Location::default()
            } else {
                locate_toml(self.text, path)
            },
            key: path.to_string(),
            message: message.into(),
        }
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
    // A key given without its unit suffix (`azimuth` for `azimuth_deg`)
    // is as near as a one-letter slip.
    let distance = |c: &str| {
        if c.strip_prefix(word)
            .is_some_and(|rest| rest.starts_with('_'))
        {
            1
        } else {
            dist(word, c)
        }
    };
    candidates
        .into_iter()
        .map(|c| (distance(c), c))
        .filter(|(d, _)| *d <= 3)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// " (did you mean 'x'?)" for the closest candidate, or nothing.
pub fn did_you_mean<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> String {
    suggest(word, candidates)
        .map(|s| format!(" (did you mean '{s}'?)"))
        .unwrap_or_default()
}

/// Deserializes a `T` from `de` (the value at `base` of the text `loc`
/// holds), an error naming the key where the schema was not met, with the
/// keys that table takes (and the nearest) for an unknown one.
pub fn deserialize_at<'de, T, D>(loc: &Locator, base: &KeyPath, de: D) -> Result<T, InputError>
where
    T: serde::Deserialize<'de>,
    D: serde::Deserializer<'de, Error = toml::de::Error>,
{
    serde_path_to_error::deserialize(de).map_err(|e| {
        let mut path = base.clone();
        for seg in e.path() {
            match seg {
                serde_path_to_error::Segment::Seq { index } => path = path.index(*index),
                serde_path_to_error::Segment::Map { key } => path = path.key(key),
                serde_path_to_error::Segment::Enum { variant } => path = path.key(variant),
                serde_path_to_error::Segment::Unknown => {}
            }
        }
        let inner = e.into_inner();
        let raw = inner.message().trim();
        let message = match unknown_field(raw) {
            Some((field, expected)) => {
                let hint = did_you_mean(field, expected.iter().copied());
                if path.0.last() != Some(&Seg::Key(field.to_string())) {
                    path = path.key(field);
                }
                match expected.is_empty() {
                    true => format!("unknown key{hint}; this table takes no keys"),
                    false => format!(
                        "unknown key{hint}; this table takes {}",
                        expected.join(", ")
                    ),
                }
            }
            None => plain_types(raw),
        };
        let at = match inner.span() {
            Some(span) if !loc.text.is_empty() => Location::of_offset(loc.text, span.start),
            _ if !loc.text.is_empty() => locate_toml(loc.text, &path),
            _ => Location::default(),
        };
        if path.0.is_empty() {
            InputError::Syntax {
                path: loc.name.to_string(),
                at,
                message,
            }
        } else {
            InputError::Invalid {
                path: loc.name.to_string(),
                at,
                key: path.to_string(),
                message,
            }
        }
    })
}

/// The field and the expected fields of serde's "unknown field `x`,
/// expected one of `a`, `b`" (or "expected `a`", "there are no fields").
fn unknown_field(message: &str) -> Option<(&str, Vec<&str>)> {
    let rest = message.strip_prefix("unknown field `")?;
    let (field, rest) = rest.split_once('`')?;
    let expected = rest
        .split('`')
        .skip(1)
        .step_by(2)
        .filter(|k| !k.is_empty())
        .collect();
    Some((field, expected))
}

/// serde's type names in words a problem file's author uses.
fn plain_types(message: &str) -> String {
    message
        .replace("expected f64", "expected a number")
        .replace("expected usize", "expected a whole number at least 0")
        .replace("expected i64", "expected a whole number")
        .replace("expected u64", "expected a whole number at least 0")
        .replace("a sequence", "an array")
        .replace("invalid type: map", "invalid type: a table")
        .replace("invalid type: sequence", "invalid type: an array")
}

/// The message for a key that names no catalogue variable.
pub fn unknown_state_variable(key: &str) -> String {
    let hint = did_you_mean(key, crate::state::Var::ALL.iter().map(|v| v.key()));
    format!("unknown state variable '{key}'{hint}")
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
    fn schema_errors_name_the_key_and_the_keys_a_table_takes() {
        #[derive(Debug, serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        #[allow(dead_code)]
        struct Inner {
            azimuth_deg: f64,
            step_s: Option<f64>,
        }
        #[derive(Debug, serde::Deserialize)]
        #[allow(dead_code)]
        struct Outer {
            phase: Vec<Inner>,
        }
        let parse = |text: &str| {
            let loc = Locator {
                name: "f.toml",
                text,
            };
            let de = toml::Deserializer::parse(text).unwrap();
            deserialize_at::<Outer, _>(&loc, &KeyPath::default(), de)
                .unwrap_err()
                .to_string()
        };
        assert_eq!(
            parse("[[phase]]\nazimuth_deg = 1.0\n[[phase]]\nazimuth = 90.0\n"),
            "f.toml:4:1: phase[1].azimuth: unknown key (did you mean 'azimuth_deg'?); this table takes azimuth_deg, step_s"
        );
        assert_eq!(
            parse("[[phase]]\nazimuth_deg = 1.0\nstep_s = \"two\"\n"),
            "f.toml:3:10: phase[0].step_s: invalid type: string \"two\", expected a number"
        );
    }

    #[test]
    fn suggests_close_names() {
        assert_eq!(
            suggest("altitud_m", ["altitude_m", "mach"]),
            Some("altitude_m")
        );
        assert_eq!(suggest("zzzzzzzz", ["altitude_m"]), None);
        assert_eq!(
            suggest("dynamic_pressure", ["dynamic_pressure_pa", "density_kgpm3"]),
            Some("dynamic_pressure_pa")
        );
    }
}

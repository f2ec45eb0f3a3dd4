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
        let (at, key) = place(self.text, path);
        InputError::Invalid {
            path: self.name.to_string(),
            at,
            key,
            message: message.into(),
        }
    }
}

/// Where a key path's value starts in a TOML document (or, for a key the
/// text lacks, the nearest table around it that it has; the file's start
/// when none), and the path as a message names it.
fn place(text: &str, path: &KeyPath) -> (Location, String) {
    if text.is_empty() {
        return (Location::default(), path.to_string());
    }
    match toml::de::DeTable::parse(text) {
        Ok(root) => (locate_in(text, &root, path), named(root.get_ref(), path)),
        Err(_) => (Location { line: 1, column: 1 }, path.to_string()),
    }
}

/// Finds where a key path's value starts in a TOML document.
pub fn locate_toml(text: &str, path: &KeyPath) -> Location {
    match toml::de::DeTable::parse(text) {
        Ok(root) => locate_in(text, &root, path),
        Err(_) => Location::default(),
    }
}

fn locate_in(text: &str, root: &toml::Spanned<toml::de::DeTable>, path: &KeyPath) -> Location {
    let mut best = Location { line: 1, column: 1 };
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

/// `path` with the name of the phase or vehicle it is in, where the file
/// gives one: `phase[2] "max_q".steering.pitch.c1` (an index alone is hard
/// to count to).
fn named(root: &toml::de::DeTable, path: &KeyPath) -> String {
    let mut key = path.to_string();
    if let [Seg::Key(table), Seg::Index(i), ..] = path.0.as_slice()
        && (table == "phase" || table == "vehicle")
        && let Some(name) = root
            .get(table.as_str())
            .and_then(|p| p.get_ref().get(*i))
            .and_then(|p| p.get_ref().get("name"))
            .and_then(|n| n.get_ref().as_str())
    {
        key.insert_str(format!("{table}[{i}]").len(), &format!(" \"{name}\""));
    }
    key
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
    serde_path_to_error::deserialize(de).map_err(|e| serde_error(loc, base, e))
}

/// The key path of a serde error (below `base`).
pub(crate) fn error_path(
    base: &KeyPath,
    e: &serde_path_to_error::Error<toml::de::Error>,
) -> KeyPath {
    let mut path = base.clone();
    for seg in e.path() {
        match seg {
            serde_path_to_error::Segment::Seq { index } => path = path.index(*index),
            serde_path_to_error::Segment::Map { key } => path = path.key(key),
            serde_path_to_error::Segment::Enum { variant } => path = path.key(variant),
            serde_path_to_error::Segment::Unknown => {}
        }
    }
    path
}

/// A serde error as an input error naming the key.
pub(crate) fn serde_error(
    loc: &Locator,
    base: &KeyPath,
    e: serde_path_to_error::Error<toml::de::Error>,
) -> InputError {
    {
        let mut path = error_path(base, &e);
        let inner = e.into_inner();
        let raw = inner.message().trim();
        let message = if let Some((field, expected)) = unknown_field(raw) {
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
        } else if let Some(field) = missing_field(raw) {
            // The key itself is named; the place is the table that lacks it.
            path = path.key(field);
            "required, but not given".to_string()
        } else {
            plain_words(raw)
        };
        let (found, key) = place(loc.text, &path);
        let at = match inner.span() {
            Some(span) if !loc.text.is_empty() => Location::of_offset(loc.text, span.start),
            _ => found,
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
                key,
                message,
            }
        }
    }
}

/// The field and the expected fields of serde's "unknown field `x`,
/// expected one of `a`, `b`" (or "expected `a`", "there are no fields").
fn unknown_field(message: &str) -> Option<(&str, Vec<&str>)> {
    let rest = message.strip_prefix("unknown field `")?;
    let (field, rest) = rest.split_once('`')?;
    Some((field, quoted(rest)))
}

/// The field of serde's "missing field `x`".
fn missing_field(message: &str) -> Option<&str> {
    message
        .strip_prefix("missing field `")?
        .split_once('`')
        .map(|(f, _)| f)
}

/// The names serde quotes in backticks.
fn quoted(message: &str) -> Vec<&str> {
    message
        .split('`')
        .skip(1)
        .step_by(2)
        .filter(|k| !k.is_empty())
        .collect()
}

/// serde's and toml's messages in the words of a problem file's author:
/// "expected a number, found the string "x"" for "invalid type: string
/// "x", expected f64", the choices of an unknown name, no Rust type names.
fn plain_words(message: &str) -> String {
    if let Some(rest) = message.strip_prefix("unknown variant `")
        && let Some((value, rest)) = rest.split_once('`')
    {
        let choices: Vec<String> = quoted(rest).iter().map(|c| format!("\"{c}\"")).collect();
        return match choices.as_slice() {
            [] => format!("unknown value \"{value}\""),
            [one] => format!("unknown value \"{value}\"; the only choice is {one}"),
            [init @ .., last] => format!(
                "unknown value \"{value}\"; expected {} or {last}",
                init.join(", ")
            ),
        };
    }
    // toml's, for a name in [optimize] given as something else than a string.
    if message == "invalid type: unit variant, expected string only" {
        return "expected a name in quotes (a string)".into();
    }
    for prefix in ["invalid type: ", "invalid value: "] {
        if let Some(rest) = message.strip_prefix(prefix)
            && let Some((found, expected)) = rest.split_once(", expected ")
        {
            return format!(
                "expected {}, found {}",
                expected_words(expected),
                found_words(found)
            );
        }
    }
    if let Some(rest) = message.strip_prefix("invalid length ")
        && let Some((n, expected)) = rest.split_once(", expected ")
    {
        return format!("expected {}, found {n} values", expected_words(expected));
    }
    match message {
        // toml's for a name given as something else than a string.
        "wanted string or table" => "expected a name in quotes (a string)".into(),
        "integer number overflowed" | "floating-point number overflowed" => {
            "the number is too large".into()
        }
        m => m.to_string(),
    }
}

/// What serde says it expected (a Rust type, or a visitor's own words).
fn expected_words(expected: &str) -> String {
    let words = match expected {
        "f64" | "f32" => "a number",
        "i8" | "i16" | "i32" | "i64" | "i128" | "isize" => "a whole number",
        "u8" | "u16" | "u32" | "u64" | "u128" | "usize" => "a whole number, not negative",
        "a boolean" => "true or false",
        "a string" | "string only" => "a string",
        "a sequence" => "an array",
        "a map" => "a table",
        e => match e.strip_prefix("struct ") {
            Some(name) => table_words(name),
            None => return e.to_string(),
        },
    };
    words.to_string()
}

/// The table a file struct reads, by the struct's name.
fn table_words(name: &str) -> &'static str {
    match name {
        "AngleFile" => {
            "a steering law: a table { variable = ..., c0 = ..., c1 = ... }, { variable = ..., values = [...], angles_deg = [...] } or { a = ..., b = ... }"
        }
        "EndFile" => "an end condition { variable = ..., value = ... }",
        "AxisFile" => "a table axis { variable = ..., values = [...] }",
        "JettisonFile" => "a jettisoned mass { name = ..., mass_kg = ... }",
        "EngineFile" => "an engine { thrust_vac_n = ..., isp_vac_s = ... }",
        _ => "a table",
    }
}

/// What serde says it found: `integer `1``, `string "x"`, `map`, ...
fn found_words(found: &str) -> String {
    let backticked = |prefix: &str| {
        found
            .strip_prefix(prefix)
            .and_then(|r| r.strip_prefix('`'))
            .and_then(|r| r.split_once('`'))
            .map(|(v, _)| v.to_string())
    };
    if let Some(v) = backticked("integer ").or_else(|| backticked("floating point ")) {
        return format!("the number {v}");
    }
    if let Some(v) = backticked("boolean ") {
        return v;
    }
    if let Some(s) = found.strip_prefix("string ") {
        return format!("the string {s}");
    }
    match found {
        "map" => "a table",
        "sequence" => "an array",
        "unit value" => "nothing",
        f => return f.to_string(),
    }
    .to_string()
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
            "f.toml:3:10: phase[0].step_s: expected a number, found the string \"two\""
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

//! Design parameters and expressions. `[design]` names scalars: a number, an
//! expression in other design parameters, or a table over them. Any numeric
//! field that a problem path names may be an expression (a string): in
//! design parameters, in the fields of its own vehicle (and engine), in `g0`,
//! and in any field by its problem path in braces (`{vehicle.stage2.propellant_mass_kg}`).
//! Expressions are evaluated each time the problem is built, so a
//! variable's finite differences see the coupling.
//!
//! The expressions are read by exmex. Two of its rules differ from the usual
//! ones and are settled here: numbers may carry an exponent (`6e6`), and a
//! minus sign in front of a power (`-x^2`, which exmex reads as `(-x)^2`) is
//! refused as ambiguous.

use std::collections::BTreeMap;

use exmex::prelude::*;
use exmex::{FloatOpsFactory, MakeOperators, MatchLiteral, literal_matcher_from_pattern};

use super::DesignValue;
use super::error::{InputError, KeyPath, Locator, Seg, did_you_mean, error_path, serde_error};
use super::file::{
    DesignFile, ExtrapolateFile, FieldExpression, InterpolationFile, ProblemFile, TableFile,
};
use super::paths::{EngineField, Slot, VehicleField};
use crate::models::aero::bracket;

literal_matcher_from_pattern!(Number, r"^(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?");

type Expr = FlatEx<f64, FloatOpsFactory<f64>, Number>;

/// A file's expressions, read, and its design tables' data, flattened:
/// made once when the file is read, shared by every problem built from it
/// (a sizing solve builds one per point; reading them each time cost half
/// its instructions).
#[derive(Debug, Default)]
pub struct Compiled {
    expressions: std::collections::HashMap<String, Expr>,
    tables: std::collections::HashMap<String, Vec<f64>>,
}

/// Standard gravity, the name `g0` in expressions (Isp in s × g0 = exhaust
/// speed in m/s).
pub const G0_MPS2: f64 = 9.80665;

/// Most expressions a file may hold (each is found by one more pass of the
/// reader over the file).
const MAX_EXPRESSIONS: usize = 2_000;

/// Whether a deserialization error is a string where a number belongs: an
/// expression, if it reads as one.
fn string_for_number(e: &serde_path_to_error::Error<toml::de::Error>) -> bool {
    let m = e.inner().message();
    m.starts_with("invalid type: string")
        && (m.contains("expected f64")
            || m.contains("expected a number")
            || m.contains(": a number"))
}

/// Deserializes a problem file whose numeric fields may be expressions:
/// each is recorded with its place and path, and a placeholder (0) stands in
/// the struct until the problem is built.
pub(crate) fn read(loc: &Locator, text: &str) -> Result<ProblemFile, InputError> {
    let de = toml::Deserializer::parse(text).map_err(|e| syntax(loc, e))?;
    let first = match serde_path_to_error::deserialize::<_, ProblemFile>(de) {
        Ok(f) => return checked(loc, f),
        Err(e) if string_for_number(&e) => e,
        Err(e) => return Err(serde_error(loc, &KeyPath::default(), e)),
    };
    let mut tree: toml::Value = toml::from_str(text).map_err(|e| syntax(loc, e))?;
    let design_names: Vec<String> = tree
        .get("design")
        .and_then(toml::Value::as_table)
        .map(|d| d.keys().cloned().collect())
        .unwrap_or_default();
    let mut found: Vec<(KeyPath, String)> = Vec::new();
    let mut err = first;
    loop {
        let at = error_path(&KeyPath::default(), &err);
        let Some(v) = value_at_mut(&mut tree, &at) else {
            return Err(serde_error(loc, &KeyPath::default(), err));
        };
        let toml::Value::String(s) = v else {
            return Err(serde_error(loc, &KeyPath::default(), err));
        };
        if is_plain_word(s) && !names_something(&design_names, s) {
            // A word where a number belongs, not an expression: serde's
            // own message says so best.
            return Err(serde_error(loc, &KeyPath::default(), err));
        }
        let expression = std::mem::take(s);
        *v = toml::Value::Float(0.0);
        found.push((at, expression));
        if found.len() > MAX_EXPRESSIONS {
            return Err(loc.invalid(
                &KeyPath::default(),
                format!("more than {MAX_EXPRESSIONS} expressions"),
            ));
        }
        match serde_path_to_error::deserialize::<_, ProblemFile>(tree.clone()) {
            Ok(f) => return attach(loc, f, found),
            Err(e) if string_for_number(&e) => err = e,
            Err(e) => return Err(serde_error(loc, &KeyPath::default(), e)),
        }
    }
}

fn is_plain_word(s: &str) -> bool {
    let mut c = s.chars();
    c.next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && c.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// Whether an expression that is one word may name something: a design
/// parameter of the file, `g0`, or a vehicle's or engine's field.
/// A near miss counts: its message is the expression's, with the name meant.
fn names_something(design: &[String], word: &str) -> bool {
    let mut names: Vec<&str> = design.iter().map(String::as_str).collect();
    for n in VehicleField::keys().chain(EngineField::keys()) {
        names.push(n);
    }
    word == "g0" || names.contains(&word) || !did_you_mean(word, names).is_empty()
}

fn syntax(loc: &Locator, e: toml::de::Error) -> InputError {
    InputError::Syntax {
        path: loc.name.to_string(),
        at: e
            .span()
            .map(|s| super::error::Location::of_offset(loc.text, s.start))
            .unwrap_or_default(),
        message: e.message().trim().to_string(),
    }
}

/// The file with its expressions, each read (syntax) and placed (a field
/// that a problem path names).
fn attach(
    loc: &Locator,
    mut file: ProblemFile,
    found: Vec<(KeyPath, String)>,
) -> Result<ProblemFile, InputError> {
    for (at, text) in found {
        let Some(path) = problem_path(&file, &at) else {
            return Err(loc.invalid(&at, "an expression stands only in a numeric field"));
        };
        let slot = Slot::address(&file, &path).map_err(|m| {
            loc.invalid(
                &at,
                format!(
                    "an expression stands only in a numeric field that a problem path names (the fields an optimization variable may set, listed in the guide), and '{path}' is none ({m})"
                ),
            )
        })?;
        file.expressions.push(FieldExpression {
            at,
            path,
            text,
            slot,
        });
    }
    checked(loc, file)
}

/// Checks the names of `[design]` and reads its expressions.
fn checked(loc: &Locator, file: ProblemFile) -> Result<ProblemFile, InputError> {
    let mut compiled = Compiled::default();
    let ops: Vec<String> = FloatOpsFactory::<f64>::make()
        .iter()
        .map(|o| o.repr().to_string())
        .collect();
    for (name, d) in &file.design {
        let at = KeyPath::default().key("design").key(name);
        let mut chars = name.chars();
        let identifier = chars
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            && chars.all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !identifier {
            return Err(loc.invalid(
                &at,
                "a design parameter's name is letters, digits and '_', starting with a letter or '_' (it stands in expressions)",
            ));
        }
        if name == "g0" {
            return Err(loc.invalid(
                &at,
                "'g0' is standard gravity (9.80665 m/s²) in expressions; name the parameter otherwise",
            ));
        }
        if ops.iter().any(|o| o == name) {
            return Err(loc.invalid(
                &at,
                format!(
                    "'{name}' is an expression's function or constant; name the parameter otherwise"
                ),
            ));
        }
        match d {
            DesignFile::Value(v) if !v.is_finite() => {
                return Err(loc.invalid(&at, format!("must be a finite number (got {v})")));
            }
            DesignFile::Expression(text) => {
                let e = parse(text).map_err(|m| loc.invalid(&at, m))?;
                compiled.expressions.insert(text.clone(), e);
            }
            DesignFile::Table(t) => {
                let dims: Vec<usize> = t.axes.iter().map(|a| a.values.len()).collect();
                let mut data = Vec::with_capacity(dims.iter().product());
                super::build::flatten(&t.data, &dims, &mut data)
                    .map_err(|m| loc.invalid(&at.key("data"), m))?;
                compiled.tables.insert(name.clone(), data);
            }
            DesignFile::Value(_) => {}
        }
    }
    for e in &file.expressions {
        if !compiled.expressions.contains_key(&e.text) {
            let x = parse(&e.text).map_err(|m| loc.invalid(&e.at, m))?;
            compiled.expressions.insert(e.text.clone(), x);
        }
    }
    let mut file = file;
    if !(file.design.is_empty() && file.expressions.is_empty()) {
        file.compiled = Some(std::sync::Arc::new(compiled));
    }
    Ok(file)
}

/// Reads an expression; the message says what is wrong with it.
fn parse(text: &str) -> Result<Expr, String> {
    if let Some(i) = minus_before_power(text) {
        return Err(format!(
            "\"{text}\": the minus sign at character {} stands before a power; write -(x^2) or (-x)^2",
            i + 1
        ));
    }
    if let Some(i) = power_of_power(text) {
        return Err(format!(
            "\"{text}\": the power at character {} raises a power; write a^(b^c) or (a^b)^c",
            i + 1
        ));
    }
    if let Some(hint) = misread(text) {
        return Err(format!("\"{text}\": {hint}"));
    }
    Expr::parse(&braced(text)).map_err(|e| {
        format!("\"{text}\" is neither a number nor an expression that can be read ({e})")
    })
}

/// The expression with every bare name in braces, so that exmex reads it
/// as one variable whatever it begins with (`max_q` would otherwise be its
/// operator `max` and `_q`); functions (a name before `(`) and constants
/// Where the number starting at `i` of `b` ends: digits and points, and an
/// exponent (`e`/`E` followed by a digit or a sign).
fn number_end(b: &[u8], mut i: usize) -> usize {
    while i < b.len()
        && (b[i].is_ascii_digit()
            || b[i] == b'.'
            || ((b[i] == b'e' || b[i] == b'E')
                && b.get(i + 1)
                    .is_some_and(|n| n.is_ascii_digit() || *n == b'+' || *n == b'-')))
    {
        i += if b[i] == b'e' || b[i] == b'E' { 2 } else { 1 };
    }
    i
}

/// stay as written.
fn braced(text: &str) -> String {
    let constants: Vec<String> = FloatOpsFactory::<f64>::make()
        .iter()
        .filter(|o| o.constant().is_some())
        .map(|o| o.repr().to_string())
        .collect();
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len() + 8);
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c == b'{' {
            let end = text[i..].find('}').map_or(b.len(), |k| i + k + 1);
            out.push_str(&text[i..end]);
            i = end;
        } else if c.is_ascii_digit() || c == b'.' {
            let start = i;
            i = number_end(b, i);
            out.push_str(&text[start..i]);
        } else if c.is_ascii_alphabetic() || c == b'_' {
            let start = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            let word = &text[start..i];
            let call = text[i..].trim_start().starts_with('(');
            if call || constants.iter().any(|k| k == word) {
                out.push_str(word);
            } else {
                out.push('{');
                out.push_str(word);
                out.push('}');
            }
        } else {
            let ch = text[i..].chars().next().unwrap_or(' ');
            out.push(ch);
            i += ch.len_utf8();
        }
    }
    out
}

/// What is wrong with an expression the parser would only garble: a
/// thousands separator, an unknown function, a number before a parenthesis.
fn misread(text: &str) -> Option<String> {
    let b = text.as_bytes();
    for i in 1..b.len().saturating_sub(1) {
        // `1,000`: three digits after a comma between digits.
        let three = b.len() >= i + 4
            && b[i + 1..i + 4].iter().all(u8::is_ascii_digit)
            && b.get(i + 4).is_none_or(|c| !c.is_ascii_digit());
        if b[i] == b',' && b[i - 1].is_ascii_digit() && three {
            return Some("a number has no thousands separators: write 18000 or 18e3".into());
        }
    }
    let all = FloatOpsFactory::<f64>::make();
    let ops: Vec<String> = all.iter().map(|o| o.repr().to_string()).collect();
    // Named functions (not constants, not infix operators such as `min`).
    let functions_of_one: Vec<&str> = all
        .iter()
        .filter(|o| o.constant().is_none() && o.has_unary() && !o.has_bin())
        .map(|o| o.repr())
        .filter(|r| r.chars().all(|c| c.is_ascii_alphanumeric()))
        .collect();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'{' {
            while i < b.len() && b[i] != b'}' {
                i += 1;
            }
        } else if b[i].is_ascii_alphabetic() || b[i] == b'_' {
            let start = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            let word = &text[start..i];
            if b.get(i) == Some(&b'.') || b.get(i) == Some(&b'[') {
                let mut end = i;
                while end < b.len() && (b[end].is_ascii_alphanumeric() || b"._[]".contains(&b[end]))
                {
                    end += 1;
                }
                return Some(format!(
                    "a path stands in braces: write {{{}}}",
                    &text[start..end]
                ));
            }
            let mut k = i;
            while k < b.len() && b[k].is_ascii_whitespace() {
                k += 1;
            }
            if b.get(k) != Some(&b'(') && functions_of_one.contains(&word) {
                return Some(format!("'{word}' is a function: write {word}(...)"));
            }
            if b.get(k) == Some(&b'(') && !ops.iter().any(|o| o == word) {
                let functions = ops
                    .iter()
                    .filter(|o| o.chars().all(|c| c.is_ascii_alphanumeric()))
                    .map(String::as_str);
                return Some(format!(
                    "unknown function '{word}'{}; the functions are {}",
                    did_you_mean(word, functions.clone()),
                    functions.collect::<Vec<_>>().join(", ")
                ));
            }
            continue;
        } else if b[i].is_ascii_digit() || b[i] == b'.' {
            // A number (with its exponent) directly before a parenthesis.
            i = number_end(b, i);
            let mut k = i;
            while k < b.len() && b[k].is_ascii_whitespace() {
                k += 1;
            }
            if b.get(k) == Some(&b'(') {
                return Some(format!(
                    "a number stands before the parenthesis at character {}: write the multiplication, 2*(...)",
                    k + 1
                ));
            }
            continue;
        }
        i += 1;
    }
    None
}

/// The byte index of a unary minus whose operand is raised to a power
/// (`-x^2`, `2*-{a}^2`), if any.
fn minus_before_power(text: &str) -> Option<usize> {
    let b = text.as_bytes();
    let skip = |mut i: usize| {
        while i < b.len() && b[i].is_ascii_whitespace() {
            i += 1;
        }
        i
    };
    let mut operand_before = false;
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        if c == b'-' && !operand_before {
            // The operand: a number, a name (with a call's parentheses), a
            // braced name or a parenthesized group.
            let mut j = skip(i + 1);
            let closing = |j: usize, open: u8, close: u8| {
                let mut depth = 0usize;
                let mut k = j;
                while k < b.len() {
                    if b[k] == open {
                        depth += 1;
                    } else if b[k] == close {
                        depth = depth.saturating_sub(1);
                        if depth == 0 {
                            return k + 1;
                        }
                    }
                    k += 1;
                }
                k
            };
            match b.get(j) {
                Some(b'(') => j = closing(j, b'(', b')'),
                Some(b'{') => j = closing(j, b'{', b'}'),
                Some(d) if d.is_ascii_digit() || *d == b'.' => {
                    while j < b.len()
                        && (b[j].is_ascii_digit()
                            || b[j] == b'.'
                            || ((b[j] == b'e' || b[j] == b'E')
                                && b.get(j + 1).is_some_and(|n| {
                                    n.is_ascii_digit() || *n == b'+' || *n == b'-'
                                })))
                    {
                        j += if b[j] == b'e' || b[j] == b'E' { 2 } else { 1 };
                    }
                }
                Some(d) if d.is_ascii_alphabetic() || *d == b'_' => {
                    while j < b.len() && (b[j].is_ascii_alphanumeric() || b[j] == b'_') {
                        j += 1;
                    }
                    let k = skip(j);
                    if b.get(k) == Some(&b'(') {
                        j = closing(k, b'(', b')');
                    }
                }
                _ => {}
            }
            if b.get(skip(j)) == Some(&b'^') {
                return Some(i);
            }
            i += 1;
            continue;
        }
        operand_before =
            c.is_ascii_alphanumeric() || c == b')' || c == b'}' || c == b'_' || c == b'.';
        i += 1;
    }
    None
}

/// The byte index of a `^` whose base is itself a power at the same
/// depth (`a^b^c`, which exmex reads as `(a^b)^c`), if any.
fn power_of_power(text: &str) -> Option<usize> {
    // Per parenthesis depth: whether a `^` was seen since the last
    // other binary operator.
    let mut after_power = vec![false];
    let mut prev = b' ';
    for (i, c) in text.bytes().enumerate() {
        match c {
            b'(' | b'{' => after_power.push(false),
            b')' | b'}' if after_power.len() > 1 => {
                after_power.pop();
            }
            b'^' => {
                let top = after_power.last_mut()?;
                if *top {
                    return Some(i);
                }
                *top = true;
            }
            // A sign right after `^` belongs to the exponent.
            b'+' | b'-' if prev == b'^' => {}
            b'+' | b'-' | b'*' | b'/' | b',' => *after_power.last_mut()? = false,
            _ => {}
        }
        if !c.is_ascii_whitespace() {
            prev = c;
        }
    }
    None
}

/// The value at a key path of a TOML tree.
fn value_at_mut<'a>(v: &'a mut toml::Value, at: &KeyPath) -> Option<&'a mut toml::Value> {
    at.0.iter().try_fold(v, |v, seg| match seg {
        Seg::Key(k) => v.as_table_mut()?.get_mut(k),
        Seg::Index(i) => v.as_array_mut()?.get_mut(*i),
    })
}

/// The problem path of a place in the file: `vehicle[2].engine[0].isp_vac_s`
/// is `vehicle.NAME.engine[0].isp_vac_s`, `phase[1].end.value` is
/// `phase.NAME.end[0].value`.
fn problem_path(file: &ProblemFile, at: &KeyPath) -> Option<String> {
    let segs = &at.0;
    let mut out = String::new();
    let mut i = 0;
    while i < segs.len() {
        match &segs[i] {
            Seg::Key(k) => {
                if !out.is_empty() {
                    out.push('.');
                }
                out.push_str(k);
                if i == 0
                    && let Some(Seg::Index(j)) = segs.get(1)
                {
                    let name = match k.as_str() {
                        "vehicle" => file.vehicles.get(*j)?.name.clone(),
                        "phase" => file.phase_name(*j),
                        _ => return None,
                    };
                    out.push('.');
                    out.push_str(&name);
                    i = 2;
                    continue;
                }
            }
            Seg::Index(j) => out.push_str(&format!("[{j}]")),
        }
        i += 1;
    }
    if let Some(stem) = out.strip_suffix(".end.value") {
        out = format!("{stem}.end[0].value");
    }
    Some(out)
}

/// Where an expression stands: its vehicle and engine, whose fields it
/// names without a path.
#[derive(Clone, Copy, Default)]
struct Scope {
    vehicle: Option<usize>,
    engine: Option<usize>,
}

impl Scope {
    fn of(at: &KeyPath) -> Scope {
        let s = &at.0;
        let index = |k: usize| match s.get(k) {
            Some(Seg::Index(i)) => Some(*i),
            _ => None,
        };
        let key = |k: usize, name: &str| matches!(s.get(k), Some(Seg::Key(x)) if x == name);
        let vehicle = if key(0, "vehicle") { index(1) } else { None };
        let engine = if vehicle.is_some() && key(2, "engine") {
            index(3)
        } else {
            None
        };
        Scope { vehicle, engine }
    }
}

#[derive(Clone, Copy)]
enum State {
    Todo,
    Busy,
    Done(f64),
}

/// A failed evaluation, at the entry where it failed.
type Fail = (KeyPath, String);

struct Eval<'a> {
    file: &'a ProblemFile,
    design: BTreeMap<&'a str, State>,
    fields: Vec<State>,
    /// The entries being evaluated, outermost first (for a cycle's message).
    chain: Vec<String>,
}

/// The file with every expression evaluated and written into its field,
/// and the values of the design parameters and expressions.
pub(crate) fn evaluate(file: &ProblemFile) -> Result<(ProblemFile, Vec<DesignValue>), Fail> {
    let mut ev = Eval {
        file,
        design: file
            .design
            .keys()
            .map(|k| (k.as_str(), State::Todo))
            .collect(),
        fields: vec![State::Todo; file.expressions.len()],
        chain: Vec::new(),
    };
    let mut values = Vec::with_capacity(file.design.len() + file.expressions.len());
    for (name, d) in &file.design {
        let value = ev.design(name)?;
        let expression = match d {
            DesignFile::Value(_) => None,
            DesignFile::Expression(t) => Some(t.clone()),
            DesignFile::Table(t) => Some(format!(
                "table over {}",
                t.axes
                    .iter()
                    .map(|a| a.variable.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
        };
        values.push(DesignValue {
            path: format!("design.{name}"),
            expression,
            value,
        });
    }
    let mut out = file.clone();
    for (i, e) in file.expressions.iter().enumerate() {
        let value = ev.field(i)?;
        e.slot.set(&mut out, value);
        values.push(DesignValue {
            path: e.path.clone(),
            expression: Some(e.text.clone()),
            value,
        });
    }
    Ok((out, values))
}

impl<'a> Eval<'a> {
    fn design(&mut self, name: &str) -> Result<f64, Fail> {
        let at = KeyPath::default().key("design").key(name);
        let (key, d) = match self.file.design.get_key_value(name) {
            Some(kd) => kd,
            None => return Err((at, format!("no design parameter is named '{name}'"))),
        };
        match self.design.get(key.as_str()).copied() {
            Some(State::Done(v)) => return Ok(v),
            Some(State::Busy) => return Err(self.cycle(&at, &format!("design.{name}"))),
            _ => {}
        }
        self.design.insert(key.as_str(), State::Busy);
        self.chain.push(format!("design.{name}"));
        let v = match d {
            DesignFile::Value(v) => Ok(*v),
            DesignFile::Expression(text) => self.expression(text, Scope::default(), &at),
            DesignFile::Table(t) => self.table(t, &at),
        }?;
        self.chain.pop();
        self.design.insert(key.as_str(), State::Done(v));
        Ok(v)
    }

    fn field(&mut self, i: usize) -> Result<f64, Fail> {
        let e = &self.file.expressions[i];
        match self.fields[i] {
            State::Done(v) => return Ok(v),
            State::Busy => return Err(self.cycle(&e.at, &e.path)),
            State::Todo => {}
        }
        self.fields[i] = State::Busy;
        self.chain.push(e.path.clone());
        let v = self.expression(&e.text, Scope::of(&e.at), &e.at)?;
        self.chain.pop();
        self.fields[i] = State::Done(v);
        Ok(v)
    }

    fn cycle(&self, at: &KeyPath, name: &str) -> Fail {
        let from = self.chain.iter().position(|c| c == name).unwrap_or(0);
        let mut names: Vec<&str> = self.chain[from..].iter().map(String::as_str).collect();
        names.push(name);
        (
            at.clone(),
            format!("depends on itself: {}", names.join(" → ")),
        )
    }

    fn expression(&mut self, text: &str, scope: Scope, at: &KeyPath) -> Result<f64, Fail> {
        let file = self.file;
        let parsed;
        let expr = match file.compiled.as_ref().and_then(|c| c.expressions.get(text)) {
            Some(e) => e,
            None => {
                parsed = parse(text).map_err(|m| (at.clone(), m))?;
                &parsed
            }
        };
        let mut inputs = Vec::with_capacity(expr.var_names().len());
        for name in expr.var_names() {
            let v = self
                .reference(name, scope)
                .map_err(|m| (at.clone(), format!("\"{text}\": {m}")))??;
            inputs.push(v);
        }
        let v = expr
            .eval(&inputs)
            .map_err(|e| (at.clone(), format!("\"{text}\" cannot be evaluated: {e}")))?;
        if !v.is_finite() {
            let given: Vec<String> = expr
                .var_names()
                .iter()
                .zip(&inputs)
                .map(|(n, x)| format!("{n} = {x}"))
                .collect();
            return Err((
                at.clone(),
                format!(
                    "\"{text}\" evaluates to {v}{}",
                    if given.is_empty() {
                        String::new()
                    } else {
                        format!(" with {}", given.join(", "))
                    }
                ),
            ));
        }
        Ok(v)
    }

    /// The value a name of an expression stands for. The outer error is the
    /// name's (unknown, ambiguous); the inner one an entry's it depends on.
    fn reference(&mut self, name: &str, scope: Scope) -> Result<Result<f64, Fail>, String> {
        let file = self.file;
        if name.contains('.') || name.contains('[') {
            if let Some(d) = name.strip_prefix("design.") {
                if !file.design.contains_key(d) {
                    return Err(format!(
                        "no design parameter is named '{d}'{}",
                        did_you_mean(d, file.design.keys().map(String::as_str))
                    ));
                }
                return Ok(self.design(d));
            }
            let path = match (name.starts_with("engine"), scope.vehicle) {
                (true, Some(v)) => format!("vehicle.{}.{name}", file.vehicles[v].name),
                _ => name.to_string(),
            };
            let slot = Slot::address(file, &path).map_err(|m| format!("{{{name}}}: {m}"))?;
            return self.slot(slot, &path);
        }
        if scope.vehicle.is_some()
            && file.design.contains_key(name)
            && (VehicleField::from_key(name).is_some() || EngineField::from_key(name).is_some())
        {
            return Err(format!(
                "'{name}' is both a field of this vehicle and a design parameter: write {{design.{name}}} for the parameter or {{vehicle.NAME.{name}}} (or {{engine[i].{name}}}) for the field"
            ));
        }
        if let (Some(v), Some(e)) = (scope.vehicle, scope.engine)
            && let Some(f) = EngineField::from_key(name)
        {
            return self.slot(Slot::Engine(v, e, f), name);
        }
        if let Some(v) = scope.vehicle {
            if let Some(f) = VehicleField::from_key(name) {
                return self.slot(Slot::Vehicle(v, f), name);
            }
            if let Some(f) = EngineField::from_key(name) {
                let vehicle = &file.vehicles[v];
                return match vehicle.engines.len() {
                    1 => self.slot(Slot::Engine(v, 0, f), name),
                    n => Err(format!(
                        "vehicle '{}' has {n} engines: say {{engine[i].{name}}}",
                        vehicle.name
                    )),
                };
            }
        }
        if file.design.contains_key(name) {
            return Ok(self.design(name));
        }
        if name == "g0" {
            return Ok(Ok(G0_MPS2));
        }
        let mut known: Vec<&str> = file.design.keys().map(String::as_str).collect();
        if scope.vehicle.is_some() {
            for k in VehicleField::keys().chain(EngineField::keys()) {
                known.push(k);
            }
        }
        known.push("g0");
        Err(format!(
            "unknown name '{name}'{}; an expression names design parameters, g0, the fields of its own vehicle and engine, and other fields by their path in braces ({{vehicle.NAME.FIELD}})",
            did_you_mean(name, known.into_iter())
        ))
    }

    fn slot(&mut self, slot: Slot, path: &str) -> Result<Result<f64, Fail>, String> {
        if let Some(i) = self.file.expressions.iter().position(|e| e.slot == slot) {
            return Ok(self.field(i));
        }
        if let Slot::Design(name) = &slot {
            return Ok(self.design(name));
        }
        slot.get(self.file)
            .map(Ok)
            .ok_or_else(|| format!("'{path}' has no value in the file"))
    }

    /// A design table: multilinear in its axes; beyond the breakpoints only
    /// when `extrapolate` says how.
    fn table(&mut self, t: &TableFile, at: &KeyPath) -> Result<f64, Fail> {
        let fail = |k: KeyPath, m: String| (k, m);
        if !(1..=3).contains(&t.axes.len()) {
            return Err(fail(at.key("axes"), "a table has 1, 2 or 3 axes".into()));
        }
        let mut cells: Vec<Vec<(usize, f64)>> = Vec::with_capacity(t.axes.len());
        let mut dims = Vec::with_capacity(t.axes.len());
        for (k, a) in t.axes.iter().enumerate() {
            let ap = at.key("axes").index(k);
            let xs = &a.values;
            if xs.is_empty()
                || xs.iter().any(|x| !x.is_finite())
                || xs.windows(2).any(|w| w[1] <= w[0])
            {
                return Err(fail(
                    ap.key("values"),
                    "breakpoints must be finite and strictly increasing (at least one)".into(),
                ));
            }
            let x = self
                .reference(&a.variable, Scope::default())
                .map_err(|m| {
                    (
                        ap.key("variable"),
                        format!("{m} (a design table's axes are design parameters, or fields by their {{path}}; a state variable such as mach belongs in an aerodynamic table)"),
                    )
                })??;
            let (lo, hi) = (xs[0], xs[xs.len() - 1]);
            let (i, w) = match t.extrapolate {
                None if x < lo || x > hi => {
                    return Err(fail(
                        ap.key("variable"),
                        format!(
                            "{} = {x} lies outside the table's {lo} … {hi}: give extrapolate = \"clamp\" or \"linear\" to look beyond",
                            a.variable
                        ),
                    ));
                }
                Some(ExtrapolateFile::Linear) if xs.len() > 1 && (x < lo || x > hi) => {
                    let i = if x < lo { 0 } else { xs.len() - 2 };
                    (i, (x - xs[i]) / (xs[i + 1] - xs[i]))
                }
                _ => bracket(xs, x),
            };
            let outside = x < lo || x > hi;
            cells.push(match t.interpolation {
                Some(InterpolationFile::Cubic) if xs.len() > 2 && !outside => hermite(xs, i, w),
                _ if xs.len() == 1 => vec![(0, 1.0)],
                _ => vec![(i, 1.0 - w), (i + 1, w)],
            });
            dims.push(xs.len());
        }
        let name = match at.0.last() {
            Some(Seg::Key(k)) => k.as_str(),
            _ => "",
        };
        let file = self.file;
        let flat;
        let data = match file.compiled.as_ref().and_then(|c| c.tables.get(name)) {
            Some(d) => d,
            None => {
                let mut d = Vec::with_capacity(dims.iter().product());
                super::build::flatten(&t.data, &dims, &mut d).map_err(|m| (at.key("data"), m))?;
                flat = d;
                &flat
            }
        };
        // The sum over every combination of the axes' weighted nodes.
        let mut sum = 0.0;
        let mut pick = vec![0usize; cells.len()];
        loop {
            let (mut weight, mut off) = (1.0, 0);
            for (k, &j) in pick.iter().enumerate() {
                let (node, w) = cells[k][j];
                weight *= w;
                off += node * dims[k + 1..].iter().product::<usize>();
            }
            if weight != 0.0 {
                sum += weight * data[off];
            }
            // The next combination, last axis fastest.
            let mut k = cells.len();
            loop {
                if k == 0 {
                    return Ok(sum);
                }
                k -= 1;
                pick[k] += 1;
                if pick[k] < cells[k].len() {
                    break;
                }
                pick[k] = 0;
            }
        }
    }
}

/// The weights of the nodes of a cubic Hermite interpolation at `w` of the
/// way through interval `i` of `xs` (at least three points), the slope at
/// each node the centred difference (one-sided at the ends).
fn hermite(xs: &[f64], i: usize, w: f64) -> Vec<(usize, f64)> {
    let n = xs.len();
    let slope = |k: usize| -> [(usize, f64); 2] {
        let (a, b) = if k == 0 {
            (0, 1)
        } else if k == n - 1 {
            (n - 2, n - 1)
        } else {
            (k - 1, k + 1)
        };
        let d = xs[b] - xs[a];
        [(a, -1.0 / d), (b, 1.0 / d)]
    };
    let dx = xs[i + 1] - xs[i];
    let (t2, t3) = (w * w, w * w * w);
    let (h00, h10, h01, h11) = (
        2.0 * t3 - 3.0 * t2 + 1.0,
        t3 - 2.0 * t2 + w,
        -2.0 * t3 + 3.0 * t2,
        t3 - t2,
    );
    let mut out = vec![(i, h00), (i + 1, h01)];
    out.extend(slope(i).map(|(k, c)| (k, h10 * dx * c)));
    out.extend(slope(i + 1).map(|(k, c)| (k, h11 * dx * c)));
    out
}

impl ProblemFile {
    /// The file as TOML text, its expressions written back where they stand.
    pub fn to_toml(&self) -> Result<String, String> {
        let mut tree = toml::Value::try_from(self).map_err(|e| e.to_string())?;
        for e in &self.expressions {
            if let Some(v) = value_at_mut(&mut tree, &e.at) {
                *v = toml::Value::String(e.text.clone());
            }
        }
        toml::to_string_pretty(&tree).map_err(|e| e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eval(text: &str, vars: &[f64]) -> f64 {
        parse(text).unwrap().eval(vars).unwrap()
    }

    #[test]
    fn numbers_take_exponents_and_powers_bind_as_usual() {
        assert_eq!(eval("6.0e6 / 2E3 + 1e-1", &[]), 3000.1);
        assert_eq!(eval("(2^3)^2", &[]), 64.0);
        assert_eq!(eval("2^(3^2)", &[]), 512.0);
        assert_eq!(eval("8 / 2 / 2 + 2 - 3 - 4", &[]), -3.0);
        assert_eq!(eval("2 * 3^2 / 3", &[]), 6.0);
        assert_eq!(eval("2 - x^2", &[3.0]), -7.0);
        assert_eq!(eval("-(x^2)", &[3.0]), -9.0);
        assert_eq!(eval("(-x)^2", &[3.0]), 9.0);
        assert_eq!(eval("x*-2", &[3.0]), -6.0);
    }

    #[test]
    fn names_that_begin_like_an_operator_are_names() {
        let e = parse("max_q / minimum + sin(x) * PI + 1e3").unwrap();
        assert_eq!(e.var_names(), ["max_q", "minimum", "x"]);
        let v = e.eval(&[6.0, 3.0, 0.0]).unwrap();
        assert_eq!(v, 1002.0);
        assert_eq!(braced("a+{b.c}*2e-3"), "{a}+{b.c}*2e-3");
        let e = parse("2 * design.mixture_ratio").unwrap_err();
        assert!(e.contains("write {design.mixture_ratio}"), "{e}");
        let e = parse("engine[0].isp_vac_s * g0").unwrap_err();
        assert!(e.contains("write {engine[0].isp_vac_s}"), "{e}");
    }

    #[test]
    fn a_power_of_a_power_is_refused() {
        for s in ["2^3^2", "x ^ 2 ^ y", "(a+1)^2^3", "x^-2^3"] {
            assert!(power_of_power(s).is_some(), "{s}");
            assert!(parse(s).is_err(), "{s}");
        }
        for s in [
            "2^(3^2)",
            "(2^3)^2",
            "x^2*y^2",
            "x^2 + y^3",
            "sqrt(x^2)^0.5",
            "{a}^2-{b}^2",
        ] {
            assert!(power_of_power(s).is_none(), "{s}");
        }
    }

    #[test]
    fn a_minus_before_a_power_is_refused() {
        for s in [
            "-x^2",
            "1 + -x ^ 2",
            "-{a.b}^2",
            "-(x+1)^2",
            "-2^2",
            "-sqrt(x)^2",
            "2*(-x^3)",
        ] {
            assert!(minus_before_power(s).is_some(), "{s}");
        }
        for s in [
            "x - y^2", "-(x^2)", "(-x)^2", "-x * 2", "2e-3^2", "x^-2", "-1e-3",
        ] {
            assert!(minus_before_power(s).is_none(), "{s}");
        }
    }
}

//! The problem-file fuzzer's engine, shared by `examples/fuzz_problems.rs`
//! (the timed campaign CI runs), `tests/fuzz_smoke.rs` (a fixed handful of
//! cases in the suite) and `tests/input_error_messages.rs` (the message
//! rules and the plain edits). Included with `#[path]`, so it depends on
//! nothing of `tests/common/mod.rs`.
//!
//! A case takes a library file, applies one to three random mutations to
//! its text (the message test's edits: wrong types, deleted and misspelt
//! keys; and valid-but-extreme ones: tiny and huge steps, durations, masses
//! and thrusts, `nan`/`inf`, dense tables, empty arrays, deep nesting, keys
//! inserted into phases), reads it as `post-opt simulate` does, and flies
//! what builds. Findings: a panic, a case over the time bound, an Ok run
//! with a non-finite position, velocity, mass or altitude, and a refusal
//! whose message breaks the rules of [`fault`].
//!
//! Case `i` of seed `s` is a pure function of `(s, i)`, so a finding is
//! reproduced by `--seed s --case i` whatever the time budget was.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use post_opt::problem::InputError;
use post_opt::problem::build::parse_toml;
use post_opt::state::Var;
use post_opt::{Run, RunOptions, SimError, Simulator};
use toml::Spanned;
use toml::de::{DeTable, DeValue};

// ---------------------------------------------------------------- edits

/// Words of the program's types, not of the problem file.
pub const INTERNAL: &[&str] = &[
    "f64", "i128", "i64", "u64", "usize", "untagged", "enum", "variant", "struct", "Option", "Vec",
    "sequence", "map",
];

/// One edit: replace `text[start..end]` by `with`.
#[derive(Clone, Debug)]
pub struct Edit {
    pub start: usize,
    pub end: usize,
    pub with: String,
}

/// Every plain edit the generator knows for the document at `text` (the
/// message test's: mostly refusals).
pub fn edits(text: &str) -> Vec<Edit> {
    let doc = DeTable::parse(text).unwrap_or_else(|e| panic!("{e}"));
    let mut out = Vec::new();
    table_edits(text, doc.get_ref(), &mut out);
    out
}

fn replace(out: &mut Vec<Edit>, span: std::ops::Range<usize>, with: &str) {
    out.push(Edit {
        start: span.start,
        end: span.end,
        with: with.to_string(),
    });
}

fn table_edits(text: &str, table: &DeTable, out: &mut Vec<Edit>) {
    for (key, value) in table.iter() {
        let ks = key.span();
        // A key written where its span says (not a header's implicit table).
        let written = text.get(ks.clone()) == Some(key.get_ref().as_ref());
        let vs = value.span();
        let inline = matches!(text.as_bytes().get(vs.start), Some(b'{' | b'['))
            && !is_array_of_tables(text, value);
        let scalar = !matches!(value.get_ref(), DeValue::Table(_) | DeValue::Array(_));
        let same_line = text
            .get(ks.end..vs.start)
            .is_some_and(|s| !s.contains('\n'));
        if written && (scalar || inline) && same_line {
            // Misspelt, and deleted (with a comma after it in an inline table).
            let name = key.get_ref().as_ref();
            replace(out, ks.clone(), &format!("{name}x"));
            if name.len() > 2 {
                replace(out, ks.clone(), &name[..name.len() - 1]);
            }
            let rest = &text[vs.end..];
            let comma = rest.len() - rest.trim_start_matches([' ', ',']).len();
            replace(out, ks.start..vs.end + comma, "");
        } else if written && !same_line {
            // A `[table]` or `[[table]]` header: its name misspelt, and the
            // section deleted up to the next header.
            replace(out, ks.clone(), &format!("{}x", key.get_ref()));
            let start = text[..ks.start].rfind('\n').map_or(0, |n| n + 1);
            let end = text[ks.end..]
                .find("\n[")
                .map_or(text.len(), |n| ks.end + n + 1);
            replace(out, start..end, "");
        }
        match value.get_ref() {
            DeValue::Integer(_) | DeValue::Float(_) => {
                for with in ["\"x\"", "-1", "0", "true", "[1]", "{ a = 1 }", "1.5"] {
                    replace(out, vs.clone(), with);
                }
            }
            DeValue::String(_) => {
                for with in ["1", "\"zzz_bogus\"", "true", "[\"a\"]"] {
                    replace(out, vs.clone(), with);
                }
            }
            DeValue::Boolean(_) => {
                for with in ["\"yes\"", "1"] {
                    replace(out, vs.clone(), with);
                }
            }
            DeValue::Datetime(_) => {}
            DeValue::Array(items) => {
                if inline {
                    for with in ["1", "[\"a\"]", "[]", "{ a = 1 }"] {
                        replace(out, vs.clone(), with);
                    }
                }
                for item in items.iter() {
                    item_edits(text, item, out);
                }
            }
            DeValue::Table(t) => {
                if inline {
                    for with in ["1", "\"x\"", "[1]"] {
                        replace(out, vs.clone(), with);
                    }
                }
                table_edits(text, t, out);
            }
        }
    }
}

/// `[[name]]` entries rather than an inline array.
fn is_array_of_tables(text: &str, value: &Spanned<DeValue>) -> bool {
    match value.get_ref() {
        DeValue::Array(items) => items.first().is_some_and(|i| {
            matches!(i.get_ref(), DeValue::Table(_))
                && text.as_bytes().get(i.span().start) != Some(&b'{')
        }),
        _ => false,
    }
}

fn item_edits(text: &str, item: &Spanned<DeValue>, out: &mut Vec<Edit>) {
    let s = item.span();
    match item.get_ref() {
        DeValue::Integer(_) | DeValue::Float(_) => {
            for with in ["\"x\"", "-1", "true"] {
                replace(out, s.clone(), with);
            }
        }
        DeValue::String(_) => replace(out, s, "1"),
        DeValue::Table(t) => table_edits(text, t, out),
        DeValue::Array(items) => {
            replace(out, s.clone(), "1");
            for i in items.iter() {
                item_edits(text, i, out);
            }
        }
        _ => {}
    }
}

/// A mutation: edits applied together (a dense table rewrites its
/// breakpoints and its data at once).
pub type Mutation = Vec<Edit>;

/// Numbers valid as TOML but extreme for a trajectory: what a value,
/// whatever its key, is set to.
const EXTREME_NUMBERS: &[&str] = &[
    "1e-9",
    "1e-300",
    "5e-324",
    "1e9",
    "1e300",
    "-1e300",
    "1.7976931348623157e308",
    "nan",
    "+inf",
    "-inf",
    "-0.0",
    "0.0",
    "9223372036854775807",
    "-9223372036854775808",
    "1e-6",
    "1e6",
    "\"NaN\"",
    "\"inf\"",
    "\"1e999\"",
];

/// Keys a phase may carry, inserted under a `[[phase]]` header with extreme
/// values (a key the phase has already is a duplicate: a refusal, checked too).
const PHASE_LINES: &[&str] = &[
    "step_s = 1e-6",
    "step_s = 1e-5",
    "step_s = 3e-4",
    "step_s = 1e4",
    "step_s = 1e300",
    "max_duration_s = 1e-9",
    "max_duration_s = 1e12",
    "max_duration_s = 0.0",
    "max_duration_s = -5.0",
    "max_duration_s = nan",
    "integrator = \"dopri5\"",
    "integrator = \"dopri5\"\ntolerance = 1e-15",
    "integrator = \"dopri5\"\ntolerance = 0.9",
    "integrator = \"dopri5\"\nmax_step_s = 1e-6",
    "integrator = \"dopri5\"\nmax_step_s = 1e9",
    "integrator = \"dopri5\"\nstep_s = 1e-6\nmax_step_s = 1e-6",
    "throttle = 0.0",
    "throttle = 1e-12",
    "throttle = 1.0",
    "min_throttle = 1.0",
    "max_sensed_acceleration_mps2 = 1e-6",
    "max_sensed_acceleration_mps2 = 0.0",
    "max_dynamic_pressure_pa = 1e-3",
    "max_dynamic_pressure_pa = 0.0",
    "locate_switches = false",
    "reload_propellant = true",
    "steering.pitch = { c0 = 1e300 }",
    "steering.pitch = { variable = \"time_since_phase_s\", c3 = 1e30 }",
    "steering.alpha = { c0 = 90.0 }",
    "steering.pitch = { variable = \"time_since_phase_s\", c0 = 1.0, c1 = 1.0, c2 = 0.0, c3 = 0.0 }",
    "engines = []",
    "end = []",
    "end = { variable = \"altitude_m\", value = 1e12 }",
    "end = { variable = \"time_s\", value = -1.0 }",
    "end = { variable = \"time_since_phase_s\", value = 1e-12 }",
    "end = { variable = \"mass_kg\", value = 0.0 }",
    "end = { variable = \"velocity_inertial_norm_mps\", value = 1e300 }",
];

/// Keys a vehicle or an engine may carry, inserted under its header.
const VEHICLE_LINES: &[&str] = &[
    "structure_mass_kg = 0.0",
    "structure_mass_kg = 1e-30",
    "propellant_mass_kg = 1e30",
    "reference_area_m2 = 1e9",
];
const ENGINE_LINES: &[&str] = &[
    "thrust_vac_n = 1e15",
    "thrust_vac_n = 0.0",
    "isp_vac_s = 1e-9",
    "isp_vac_s = 1e9",
    "exit_area_m2 = 1e6",
];

/// Every valid-but-extreme mutation of the document at `text`.
pub fn extreme_mutations(text: &str) -> Vec<Mutation> {
    let doc = DeTable::parse(text).unwrap_or_else(|e| panic!("{e}"));
    let mut out = Vec::new();
    extreme_table(text, doc.get_ref(), &mut out);
    // Keys inserted on the line after a header.
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let header = line.split('#').next().unwrap_or("").trim();
        let lines: &[&str] = match header {
            "[[phase]]" => PHASE_LINES,
            "[[vehicle]]" => VEHICLE_LINES,
            "[[vehicle.engine]]" => ENGINE_LINES,
            _ => &[],
        };
        let at = offset + line.len();
        for l in lines {
            out.push(vec![Edit {
                start: at,
                end: at,
                with: format!("{l}\n"),
            }]);
        }
        offset = at;
    }
    out
}

fn one(span: std::ops::Range<usize>, with: String) -> Mutation {
    vec![Edit {
        start: span.start,
        end: span.end,
        with,
    }]
}

fn number(v: &DeValue) -> Option<f64> {
    match v {
        DeValue::Integer(i) => i.as_str().replace('_', "").parse().ok(),
        DeValue::Float(f) => f.as_str().replace('_', "").parse().ok(),
        _ => None,
    }
}

/// A number written so that TOML reads it as a float.
fn float_text(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        format!("{x:e}")
    }
}

/// A numeric inline array: where it is written, and its numbers.
type NumericArray = (std::ops::Range<usize>, Vec<f64>);

fn extreme_table(text: &str, table: &DeTable, out: &mut Vec<Mutation>) {
    // Numeric inline arrays of this table and of the tables in its inline
    // arrays (an aero table's `axes`), grouped by length: a group is a
    // table's breakpoints and data, densified together.
    let mut groups: BTreeMap<usize, Vec<NumericArray>> = BTreeMap::new();
    let mut collect = |v: &Spanned<DeValue>| {
        if let DeValue::Array(items) = v.get_ref() {
            let xs: Option<Vec<f64>> = items.iter().map(|i| number(i.get_ref())).collect();
            if let Some(xs) = xs.filter(|xs| xs.len() >= 2) {
                groups.entry(xs.len()).or_default().push((v.span(), xs));
            }
        }
    };
    for (_, value) in table.iter() {
        collect(value);
        if let DeValue::Array(items) = value.get_ref() {
            for item in items.iter() {
                if let DeValue::Table(t) = item.get_ref() {
                    for (_, v) in t.iter() {
                        collect(v);
                    }
                }
            }
        }
    }
    for arrays in groups.values() {
        for total in [2_000, 40_000] {
            let mutation = arrays
                .iter()
                .map(|(span, xs)| {
                    let per = (total / xs.len()).max(2);
                    let mut dense = Vec::new();
                    for w in xs.windows(2) {
                        for k in 0..per {
                            let f = k as f64 / per as f64;
                            dense.push(float_text(w[0] + f * (w[1] - w[0])));
                        }
                    }
                    dense.push(float_text(xs[xs.len() - 1]));
                    Edit {
                        start: span.start,
                        end: span.end,
                        with: format!("[{}]", dense.join(", ")),
                    }
                })
                .collect();
            out.push(mutation);
        }
    }
    for (_, value) in table.iter() {
        let vs = value.span();
        let inline = matches!(text.as_bytes().get(vs.start), Some(b'{' | b'['))
            && !is_array_of_tables(text, value);
        extreme_value(text, value, inline, out);
        if inline {
            // Deep nesting where a value was.
            for depth in [64, 5_000] {
                out.push(one(
                    vs.clone(),
                    format!("{}1{}", "[".repeat(depth), "]".repeat(depth)),
                ));
                out.push(one(
                    vs.clone(),
                    format!("{}1{}", "{ a = ".repeat(depth), " }".repeat(depth)),
                ));
            }
        }
    }
}

fn extreme_value(text: &str, value: &Spanned<DeValue>, inline: bool, out: &mut Vec<Mutation>) {
    let vs = value.span();
    match value.get_ref() {
        v @ (DeValue::Integer(_) | DeValue::Float(_)) => {
            for with in EXTREME_NUMBERS {
                out.push(one(vs.clone(), with.to_string()));
            }
            if let Some(x) = number(v) {
                for f in [1e-6, 1e-3, 1e3, 1e6, -1.0, 1.0 + 1e-12] {
                    out.push(one(vs.clone(), float_text(x * f)));
                }
            }
        }
        DeValue::String(_) => {
            for with in [
                "\"\"".to_string(),
                "\"NaN\"".to_string(),
                "\"  \"".to_string(),
                "\"\u{e9}\u{2603}\"".to_string(),
                format!("\"{}\"", "x".repeat(10_000)),
            ] {
                out.push(one(vs.clone(), with));
            }
        }
        DeValue::Array(items) => {
            if inline {
                out.push(one(vs.clone(), "[]".into()));
                let xs: Option<Vec<f64>> = items.iter().map(|i| number(i.get_ref())).collect();
                if let Some(xs) = xs.filter(|xs| !xs.is_empty()) {
                    let t = |xs: &[f64]| {
                        let s: Vec<String> = xs.iter().map(|x| float_text(*x)).collect();
                        format!("[{}]", s.join(", "))
                    };
                    let mut rev = xs.clone();
                    rev.reverse();
                    out.push(one(vs.clone(), t(&rev)));
                    out.push(one(vs.clone(), t(&xs[..1])));
                    let mut dup = xs.clone();
                    dup.insert(0, xs[0]);
                    out.push(one(vs.clone(), t(&dup)));
                }
            }
            for item in items.iter() {
                match item.get_ref() {
                    DeValue::Table(t) => extreme_table(text, t, out),
                    _ => extreme_value(text, item, true, out),
                }
            }
        }
        DeValue::Table(t) => extreme_table(text, t, out),
        _ => {}
    }
}

/// Applies the edits (none overlapping, else None) to `text`.
pub fn apply(text: &str, edits: &[&Edit]) -> Option<String> {
    let mut sorted: Vec<&&Edit> = edits.iter().collect();
    sorted.sort_by_key(|e| (e.start, e.end));
    if sorted.windows(2).any(|w| w[0].end > w[1].start) {
        return None;
    }
    let mut out = String::with_capacity(text.len());
    let mut at = 0;
    for e in sorted {
        out.push_str(&text[at..e.start]);
        out.push_str(&e.with);
        at = e.end;
    }
    out.push_str(&text[at..]);
    Some(out)
}

// ---------------------------------------------------------------- randomness

/// A fixed-seed linear congruential generator (Knuth's MMIX constants):
/// the same sample on every run.
pub struct Lcg(pub u64);

impl Lcg {
    pub fn below(&mut self, n: usize) -> usize {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 33) % n as u64) as usize
    }
    /// The generator of case `i` of seed `seed` (SplitMix64's finalizer,
    /// so that neighbouring cases do not share a stream).
    pub fn for_case(seed: u64, i: u64) -> Lcg {
        let mut z = seed ^ i.wrapping_mul(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        Lcg(z ^ (z >> 31))
    }
}

// ---------------------------------------------------------------- messages

/// What is wrong with a refusal's message, if anything.
pub fn fault(mutant: &str, e: &InputError) -> Option<String> {
    let shown = e.to_string();
    let words = shown
        .split(|c: char| !c.is_ascii_alphanumeric())
        .collect::<Vec<_>>();
    if let Some(w) = INTERNAL.iter().find(|w| words.contains(w)) {
        return Some(format!("internal word '{w}'"));
    }
    let syntax = DeTable::parse(mutant).is_err();
    match e {
        InputError::Syntax { at, .. } if syntax && at.line > 0 => None,
        InputError::Syntax { .. } if syntax => Some("no line".into()),
        InputError::Invalid { at, key, .. } => {
            if at.line == 0 {
                return Some("no line".into());
            }
            if key.is_empty() {
                return Some("no key".into());
            }
            // serde quotes its field and type names so.
            if shown.contains('`') {
                return Some("serde's wording".into());
            }
            phase_unnamed(mutant, key)
        }
        _ => Some("no key (not a syntax error)".into()),
    }
}

/// A key inside `phase[i]` whose phase has a name must give it.
fn phase_unnamed(mutant: &str, key: &str) -> Option<String> {
    let rest = key.strip_prefix("phase[")?;
    let i: usize = rest.split(']').next()?.parse().ok()?;
    let doc = DeTable::parse(mutant).ok()?;
    let phase = doc.get_ref().get("phase")?.get_ref().get(i)?;
    let name = phase.get_ref().get("name")?.get_ref().as_str()?;
    (!key.starts_with(&format!("phase[{i}] \"{name}\""))).then(|| "no phase name".to_string())
}

/// Reads a mutant as `post-opt simulate` does: built, and its [optimize]
/// checked.
pub fn read(name: &str, text: &str) -> Result<post_opt::Problem, InputError> {
    let (problem, file) = parse_toml(name, text)?;
    if file.optimize.is_some() {
        post_opt::nlp::SimNlp::check(name, text, &file)?;
    }
    Ok(problem)
}

// ---------------------------------------------------------------- cases

/// A library file and its mutation candidates.
pub struct Source {
    pub name: String,
    pub text: String,
    pub plain: Vec<Edit>,
    pub extreme: Vec<Mutation>,
}

/// The library: problems/*.toml and docs/example.toml, sorted.
pub fn library(repo: &Path) -> Vec<Source> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(repo.join("problems"))
        .unwrap_or_else(|e| panic!("problems/: {e}"))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files.push(repo.join("docs/example.toml"));
    files
        .iter()
        .map(|p| {
            let text =
                std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            Source {
                name: p
                    .file_name()
                    .map_or(String::new(), |n| n.to_string_lossy().into()),
                plain: edits(&text),
                extreme: extreme_mutations(&text),
                text,
            }
        })
        .collect()
}

/// Case `i` of `seed`: (source index, mutant text, what was done).
pub fn mutant(lib: &[Source], seed: u64, i: u64) -> (usize, String, String) {
    let mut rng = Lcg::for_case(seed, i);
    let s = rng.below(lib.len());
    let src = &lib[s];
    // Mostly one mutation, sometimes two or three.
    let n = [1, 1, 1, 1, 2, 2, 3][rng.below(7)];
    let mut chosen: Vec<Edit> = Vec::new();
    let mut what = Vec::new();
    for _ in 0..n {
        // The extreme ones twice as often: the plain ones are refusals.
        let m: Mutation = if rng.below(3) == 0 {
            vec![src.plain[rng.below(src.plain.len())].clone()]
        } else {
            src.extreme[rng.below(src.extreme.len())].clone()
        };
        let overlaps = m.iter().any(|e| {
            chosen
                .iter()
                .any(|c| e.start < c.end.max(c.start + 1) && c.start < e.end.max(e.start + 1))
        });
        if overlaps {
            continue;
        }
        for e in &m {
            let was = &src.text[e.start..e.end];
            let short = |s: &str| {
                if s.len() > 60 {
                    format!(
                        "{}… ({} chars)",
                        &s[..(0..=60).rev().find(|&k| s.is_char_boundary(k)).unwrap_or(0)],
                        s.len()
                    )
                } else {
                    s.to_string()
                }
            };
            what.push(format!(
                "at byte {}: {:?} -> {:?}",
                e.start,
                short(was),
                short(&e.with)
            ));
        }
        chosen.extend(m);
    }
    let refs: Vec<&Edit> = chosen.iter().collect();
    let text = apply(&src.text, &refs).unwrap_or_else(|| src.text.clone());
    (s, text, what.join("; "))
}

/// How a case ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Refused at input, the message fine.
    Refused,
    /// Flown: a run status or a simulation error's kind.
    Flown(&'static str),
    /// A finding: its class and what happened.
    Finding(&'static str, String),
}

/// The kind of a simulation error, as the table counts it.
pub fn sim_error_kind(e: &SimError) -> &'static str {
    match e {
        SimError::NonFinite { .. } => "error:non_finite",
        SimError::NonPositiveMass { .. } => "error:non_positive_mass",
        SimError::Diverged { .. } => "error:diverged",
        SimError::StepTooSmall { .. } => "error:step_too_small",
        SimError::TooManySteps { .. } => "error:too_many_steps",
        SimError::SteeringSingular { .. } => "error:steering_singular",
        SimError::TooManySwitches { .. } => "error:too_many_switches",
    }
}

/// The state variables an Ok run must keep finite.
const FINITE: &[Var] = &[
    Var::PositionInertialX,
    Var::PositionInertialY,
    Var::PositionInertialZ,
    Var::VelocityInertialX,
    Var::VelocityInertialY,
    Var::VelocityInertialZ,
    Var::Mass,
    Var::Altitude,
];

/// The first non-finite state value of an Ok run (phase ends, then the
/// recorded trajectory).
fn non_finite(run: &Run) -> Option<String> {
    for p in &run.phases {
        if let Some(v) = FINITE.iter().find(|v| !p.end.get(**v).is_finite()) {
            return Some(format!(
                "{} = {} at the end of phase '{}'",
                v.key(),
                p.end.get(*v),
                p.name
            ));
        }
    }
    for (k, pt) in run.trajectory.iter().enumerate() {
        if let Some(v) = FINITE.iter().find(|v| !pt.values[v.index()].is_finite()) {
            return Some(format!(
                "{} = {} at recorded point {k}",
                v.key(),
                pt.values[v.index()]
            ));
        }
    }
    None
}

thread_local! {
    /// The last panic's message and place, kept by the hook [`run_case`] installs.
    static PANIC: std::cell::RefCell<Option<String>> = const { std::cell::RefCell::new(None) };
}

/// Keeps panics' messages for the report instead of printing them (once).
pub fn quiet_panics() {
    std::panic::set_hook(Box::new(|info| {
        let msg = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_default();
        let at = info
            .location()
            .map_or(String::new(), |l| format!(" at {}:{}", l.file(), l.line()));
        PANIC.with(|p| *p.borrow_mut() = Some(format!("{msg}{at}")));
    }));
}

/// Reads, checks and flies one mutant, and classifies how it ended.
pub fn run_case(name: &str, text: &str, bound: Duration) -> Outcome {
    let start = Instant::now();
    let outcome = catch_unwind(AssertUnwindSafe(|| match read(name, text) {
        Err(e) => match fault(text, &e) {
            Some(why) => Outcome::Finding("bad_message", format!("{why}: {e}")),
            None => Outcome::Refused,
        },
        Ok(problem) => {
            let source = problem.source.clone();
            match Simulator::new(problem).run(RunOptions { record: true }) {
                Err(e) => {
                    // What `simulate --json` prints of a failure.
                    let _ = post_opt::report::failed_run_json(&source, &e.to_string(), None);
                    Outcome::Flown(sim_error_kind(&e))
                }
                Ok(run) => {
                    // What `simulate` and `simulate --json` print.
                    let _ = post_opt::report::summary(&run);
                    let _ = post_opt::report::run_json(&source, &run);
                    match non_finite(&run) {
                        Some(what) => Outcome::Finding(
                            "non_finite_ok_run",
                            format!("status {}: {what}", run.status.name()),
                        ),
                        None => Outcome::Flown(run.status.name()),
                    }
                }
            }
        }
    }));
    let outcome = outcome.unwrap_or_else(|_| {
        let msg = PANIC.with(|p| p.borrow_mut().take()).unwrap_or_default();
        Outcome::Finding("panic", msg)
    });
    let took = start.elapsed();
    if took > bound && !matches!(outcome, Outcome::Finding(..)) {
        return Outcome::Finding(
            "over_time_bound",
            format!(
                "{:.2} s (bound {:.0} s), outcome {outcome:?}",
                took.as_secs_f64(),
                bound.as_secs_f64()
            ),
        );
    }
    outcome
}

// ---------------------------------------------------------------- campaign

/// What a campaign counted.
#[derive(Default, Debug)]
pub struct Tally {
    pub tried: u64,
    pub refused: u64,
    /// Flown, by run status or simulation error kind.
    pub flown: BTreeMap<&'static str, u64>,
    /// Findings by class.
    pub findings: BTreeMap<&'static str, u64>,
    /// Where each finding's mutant was written.
    pub finding_files: Vec<String>,
    /// The slowest case and its time.
    pub slowest: (u64, f64),
}

impl Tally {
    pub fn total_findings(&self) -> u64 {
        self.findings.values().sum()
    }
    /// The end-of-campaign table.
    pub fn table(&self, seed: u64, elapsed_s: f64) -> String {
        let mut s = format!(
            "fuzz_problems: seed {seed}, {:.1} s\n{:<28} {:>8}\n",
            elapsed_s, "outcome", "mutants"
        );
        let row = |s: &mut String, k: &str, n: u64| *s += &format!("{k:<28} {n:>8}\n");
        row(&mut s, "tried", self.tried);
        row(&mut s, "refused at input", self.refused);
        let flown: u64 = self.flown.values().sum();
        row(&mut s, "flown", flown);
        for (k, n) in &self.flown {
            row(&mut s, &format!("  {k}"), *n);
        }
        row(&mut s, "findings", self.total_findings());
        for (k, n) in &self.findings {
            row(&mut s, &format!("  {k}"), *n);
        }
        s += &format!(
            "slowest case: {} ({:.3} s)\n",
            self.slowest.0, self.slowest.1
        );
        for f in &self.finding_files {
            s += &format!("finding: {f}\n");
        }
        s
    }
}

/// Campaign settings.
pub struct Config {
    pub seed: u64,
    /// Cases from this index on.
    pub first: u64,
    /// At most this many cases.
    pub cases: u64,
    /// Stop starting cases after this long.
    pub seconds: f64,
    /// A case over this is a finding.
    pub bound: Duration,
    /// A case over this one is a hang: written down and the process ends.
    pub hang: Duration,
    /// Where findings' mutants go.
    pub findings_dir: PathBuf,
    pub repo: PathBuf,
}

fn write_finding(
    cfg: &Config,
    src: &str,
    i: u64,
    class: &str,
    what: &str,
    edits: &str,
    text: &str,
) -> String {
    let _ = std::fs::create_dir_all(&cfg.findings_dir);
    let path = cfg
        .findings_dir
        .join(format!("{class}-seed{}-case{i}.toml", cfg.seed));
    let mut head = format!(
        "# fuzz_problems finding: {class}\n# from {src}, seed {} case {i} (rerun: --seed {} --case {i})\n# mutations: {edits}\n",
        cfg.seed, cfg.seed
    );
    for l in what.lines() {
        head += &format!("# {l}\n");
    }
    let _ = std::fs::write(&path, format!("{head}{text}"));
    path.display().to_string()
}

/// Runs cases until `cfg.cases` or `cfg.seconds`, on a thread with the
/// main thread's 8 MB stack (`post-opt` reads files on its main thread),
/// under a watchdog that writes a hung case down and ends the process.
pub fn campaign(cfg: Config) -> Tally {
    quiet_panics();
    let lib = Arc::new(library(&cfg.repo));
    let tally = Arc::new(Mutex::new(Tally::default()));
    // The case in flight: (its index, when it began, source, edits, text).
    type Current = Option<(u64, Instant, String, String, String)>;
    let current: Arc<Mutex<Current>> = Arc::new(Mutex::new(None));
    let done = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let cfg = Arc::new(cfg);
    let started = Instant::now();
    let watchdog = {
        let (current, tally, done, cfg) =
            (current.clone(), tally.clone(), done.clone(), cfg.clone());
        std::thread::spawn(move || {
            while !done.load(std::sync::atomic::Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(100));
                let guard = current.lock().unwrap_or_else(|p| p.into_inner());
                if let Some((i, t0, src, edits, text)) = guard.as_ref()
                    && t0.elapsed() > cfg.hang
                {
                    let what = format!(
                        "still running after {:.0} s: a hang",
                        cfg.hang.as_secs_f64()
                    );
                    let file = write_finding(&cfg, src, *i, "hang", &what, edits, text);
                    let mut t = tally.lock().unwrap_or_else(|p| p.into_inner());
                    *t.findings.entry("hang").or_default() += 1;
                    t.finding_files.push(file);
                    eprint!("{}", t.table(cfg.seed, started.elapsed().as_secs_f64()));
                    eprintln!("FAILED: case {i} hung");
                    std::process::exit(1);
                }
            }
        })
    };
    let worker = {
        let (lib, tally, current, cfg) = (lib.clone(), tally.clone(), current.clone(), cfg.clone());
        std::thread::Builder::new()
            .stack_size(8 << 20)
            .spawn(move || {
                for i in cfg.first..cfg.first.saturating_add(cfg.cases) {
                    if started.elapsed().as_secs_f64() >= cfg.seconds {
                        break;
                    }
                    let (s, text, edits) = mutant(&lib, cfg.seed, i);
                    let name = lib[s].name.clone();
                    *current.lock().unwrap_or_else(|p| p.into_inner()) =
                        Some((i, Instant::now(), name.clone(), edits.clone(), text.clone()));
                    let t0 = Instant::now();
                    let outcome = run_case(&name, &text, cfg.bound);
                    let took = t0.elapsed().as_secs_f64();
                    *current.lock().unwrap_or_else(|p| p.into_inner()) = None;
                    let mut t = tally.lock().unwrap_or_else(|p| p.into_inner());
                    t.tried += 1;
                    if took > t.slowest.1 {
                        t.slowest = (i, took);
                    }
                    match outcome {
                        Outcome::Refused => t.refused += 1,
                        Outcome::Flown(k) => *t.flown.entry(k).or_default() += 1,
                        Outcome::Finding(class, what) => {
                            *t.findings.entry(class).or_default() += 1;
                            let file = write_finding(&cfg, &name, i, class, &what, &edits, &text);
                            eprintln!(
                                "finding ({class}) in case {i} from {name}: {what}\n  -> {file}"
                            );
                            t.finding_files.push(file);
                        }
                    }
                }
            })
            .unwrap_or_else(|e| panic!("cannot start the fuzz thread: {e}"))
    };
    let _ = worker.join();
    done.store(true, std::sync::atomic::Ordering::Relaxed);
    let _ = watchdog.join();
    let mut t = tally.lock().unwrap_or_else(|p| p.into_inner());
    std::mem::take(&mut *t)
}

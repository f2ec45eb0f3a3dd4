//! Bad-input messages, measured: every problem file of the library is
//! mutated at a deterministic sample of its values and keys (a number made a
//! string, a string a number, a table a number, a key deleted or misspelt, a
//! positive value made negative or zero, ...), each mutant read the way
//! `post-opt simulate` reads it, and every refusal's message checked: it has
//! a real line and column, names a key (a TOML syntax error has none to
//! name), gives a phase's name where the file has one, and uses none of the
//! program's internal type words.

mod common;

use post_opt::problem::InputError;
use post_opt::problem::build::parse_toml;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// Words of the program's types, not of the problem file.
const INTERNAL: &[&str] = &[
    "f64", "i128", "i64", "u64", "usize", "untagged", "enum", "variant", "struct", "Option", "Vec",
    "sequence", "map",
];

/// One edit: replace `text[start..end]` by `with`.
struct Edit {
    start: usize,
    end: usize,
    with: String,
}

/// Every edit the generator knows for the document at `text`.
fn edits(text: &str) -> Vec<Edit> {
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

/// A fixed-seed linear congruential generator (Knuth's MMIX constants):
/// the same sample on every run.
struct Lcg(u64);

impl Lcg {
    fn below(&mut self, n: usize) -> usize {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 33) % n as u64) as usize
    }
}

/// What is wrong with a refusal's message, if anything.
fn fault(mutant: &str, e: &InputError) -> Option<String> {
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

/// Mutants per problem file.
const PER_FILE: usize = 450;

#[test]
fn mutated_problem_files_get_messages_that_name_the_key_in_plain_words() {
    let mut files: Vec<_> = std::fs::read_dir(common::repo("problems"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 5, "{files:?}");
    let mut rng = Lcg(0x5eed);
    let (mut mutants, mut refused, mut bad) = (0, 0, Vec::new());
    for path in &files {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let text = std::fs::read_to_string(path).unwrap();
        let all = edits(&text);
        for _ in 0..PER_FILE.min(all.len()) {
            let edit = &all[rng.below(all.len())];
            let mutant = format!("{}{}{}", &text[..edit.start], edit.with, &text[edit.end..]);
            mutants += 1;
            // As `post-opt simulate` reads a file: built, and its
            // [optimize] checked.
            let result = parse_toml(&name, &mutant).and_then(|(_, file)| match file.optimize {
                Some(_) => post_opt::nlp::SimNlp::check(&name, &mutant, &file),
                None => Ok(()),
            });
            let Err(e) = result else { continue };
            refused += 1;
            if std::env::var_os("SHOW_MESSAGES").is_some() {
                eprintln!("{e}");
            }
            if let Some(why) = fault(&mutant, &e) {
                bad.push((why, e.to_string()));
            }
        }
    }
    // Counted by fault, a few distinct messages of each shown.
    let mut by_fault = std::collections::BTreeMap::<String, Vec<String>>::new();
    for (why, e) in &bad {
        by_fault.entry(why.clone()).or_default().push(e.clone());
    }
    let mut report = String::new();
    for (why, es) in &mut by_fault {
        let n = es.len();
        es.sort();
        es.dedup();
        report += &format!("\n{why}: {n} refusals, e.g.\n");
        for e in es.iter().step_by(es.len() / 12 + 1) {
            report += &format!("  - {e}\n");
        }
    }
    eprintln!(
        "{mutants} mutants, {refused} refused, {} with bad messages",
        bad.len()
    );
    assert!(
        bad.is_empty(),
        "{} of {refused} refusals ({mutants} mutants) have bad messages:{report}",
        bad.len()
    );
    assert!(refused > mutants / 2, "{refused} of {mutants}");
}

//! Bad-input messages, measured: every problem file of the library is
//! mutated at a deterministic sample of its values and keys (a number made a
//! string, a string a number, a table a number, a key deleted or misspelt, a
//! positive value made negative or zero, ...), each mutant read the way
//! `post-opt simulate` reads it, and every refusal's message checked: it has
//! a real line and column, names a key (a TOML syntax error has none to
//! name), gives a phase's name where the file has one, and uses none of the
//! program's internal type words.

mod common;

#[path = "common/fuzz.rs"]
mod fuzz;

use fuzz::{Lcg, edits, fault};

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
            let result = fuzz::read(&name, &mutant);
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

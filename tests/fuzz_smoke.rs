//! The problem-file fuzzer (examples/fuzz_problems.rs, run for 60 s by
//! .ci/run) on a fixed seed and a small number of cases, so that the suite
//! runs its checks too: no panic, no case over the time bound, no Ok run
//! with a non-finite state, every refusal's message by the rules.

#[path = "common/fuzz.rs"]
mod fuzz;

use std::time::Duration;

#[test]
fn a_fixed_sample_of_mutated_problems_reads_and_flies_without_findings() {
    let repo = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map_or_else(|| repo.join("target"), std::path::PathBuf::from);
    // A debug build flies some 20 times slower.
    let slow = if cfg!(debug_assertions) { 20 } else { 1 };
    let start = std::time::Instant::now();
    let tally = fuzz::campaign(fuzz::Config {
        seed: 0x5eed,
        first: 0,
        cases: 400,
        seconds: f64::INFINITY,
        bound: Duration::from_secs(5 * slow),
        hang: Duration::from_secs(60 * slow),
        findings_dir: target.join("fuzz-findings"),
        repo,
    });
    let table = tally.table(0x5eed, start.elapsed().as_secs_f64());
    eprint!("{table}");
    assert_eq!(tally.tried, 400, "{table}");
    assert_eq!(tally.total_findings(), 0, "{table}");
    // The sample both refuses and flies.
    assert!(tally.refused > 50, "{table}");
    assert!(tally.flown.values().sum::<u64>() > 50, "{table}");
}

//! A bounded fuzz campaign over the problem library: mutated copies of
//! problems/*.toml and docs/example.toml are read as `post-opt simulate`
//! reads them and flown, and every panic, case over the time bound, Ok run
//! with a non-finite state, or refusal with a bad message is a finding
//! (its mutant written under target/fuzz-findings/). The engine is
//! tests/common/fuzz.rs, which tests/fuzz_smoke.rs runs on a fixed seed.
//!
//! ```text
//! cargo run --release --example fuzz_problems -- --seconds 60 --seed 1
//! cargo run --release --example fuzz_problems -- --seed 1 --case 4711   # one case again
//! ```
//!
//! Options: `--seconds N` (default 60: stop starting cases after N s),
//! `--seed S` (default 1), `--case I` (only case I), `--cases N` (at most N
//! cases), `--bound-s B` (a case longer than B s is a finding, default 5),
//! `--findings DIR`. Prints the outcome table; exits 1 on any finding.

#[path = "../tests/common/fuzz.rs"]
mod fuzz;

use std::path::PathBuf;
use std::time::{Duration, Instant};

fn main() {
    let mut seed = 1u64;
    let mut seconds = 60.0;
    let mut first = 0u64;
    let mut cases = u64::MAX;
    let mut bound_s = 5.0;
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let target =
        std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| repo.join("target"), PathBuf::from);
    let mut findings_dir = target.join("fuzz-findings");
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = || {
            it.next().cloned().unwrap_or_else(|| {
                eprintln!("{a} needs a value");
                std::process::exit(2)
            })
        };
        let num = |v: String| -> f64 {
            v.parse().unwrap_or_else(|_| {
                eprintln!("{a}: not a number: {v}");
                std::process::exit(2)
            })
        };
        match a.as_str() {
            "--seed" => seed = num(value()) as u64,
            "--seconds" => seconds = num(value()),
            "--case" => {
                first = num(value()) as u64;
                cases = 1;
                seconds = f64::INFINITY;
            }
            "--cases" => cases = num(value()) as u64,
            "--bound-s" => bound_s = num(value()),
            "--findings" => findings_dir = PathBuf::from(value()),
            _ => {
                eprintln!(
                    "usage: fuzz_problems [--seconds N] [--seed S] [--case I] [--cases N] [--bound-s B] [--findings DIR]"
                );
                std::process::exit(2)
            }
        }
    }
    println!("fuzz_problems: seed {seed}, {seconds} s, bound {bound_s} s per case");
    let start = Instant::now();
    let tally = fuzz::campaign(fuzz::Config {
        seed,
        first,
        cases,
        seconds,
        bound: Duration::from_secs_f64(bound_s),
        // Past the bound a case is a finding when it ends; one that does
        // not end by then is a hang, and the campaign stops there.
        hang: Duration::from_secs_f64((bound_s * 6.0).max(30.0)),
        findings_dir,
        repo,
    });
    print!("{}", tally.table(seed, start.elapsed().as_secs_f64()));
    if tally.total_findings() > 0 {
        eprintln!("FAILED: {} findings", tally.total_findings());
        std::process::exit(1);
    }
}

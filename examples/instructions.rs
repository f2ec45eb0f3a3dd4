//! A fixed workload for `valgrind --tool=callgrind` instruction counts
//! (stable on a noisy machine, unlike timings):
//!
//! ```text
//! cargo build --release --examples
//! RAYON_NUM_THREADS=1 valgrind --tool=callgrind --callgrind-out-file=/tmp/cg.out \
//!     target/release/examples/instructions simulate
//! callgrind_annotate /tmp/cg.out | head -30
//! ```
//!
//! `simulate` flies the shuttle ascent once (after one untimed flight that
//! warms nothing but keeps the count comparable with the README's);
//! `solve` runs the shuttle's SQP solve from POST's pitch rates, `pgm` its
//! PGM solve. Subtract the `setup` count (parse and build only) to get the
//! workload alone.

use post_opt::nlp::SimNlp;
use post_opt::optim::{self, Method, Nlp};
use post_opt::problem::build::parse_toml;
use post_opt::{RunOptions, Simulator};

fn main() {
    let what = std::env::args().nth(1).unwrap_or_else(|| "simulate".into());
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/shuttle_ascent.toml");
    let text = std::fs::read_to_string(&path).expect("problem file");
    let (problem, _) = parse_toml("shuttle_ascent.toml", &text).expect("parse");
    match what.as_str() {
        "setup" => {}
        "simulate" => {
            let sim = Simulator::new(problem);
            let run = sim.run(RunOptions::default()).expect("run");
            println!("evaluations: {}", run.evaluations);
        }
        "solve" | "pgm" => {
            let nlp = SimNlp::from_path(&path).expect("optimize");
            let mut settings = nlp.settings.clone();
            if what == "pgm" {
                settings.method = Method::Pgm;
            }
            let sol = optim::solve(&nlp, &settings, &mut |_| {});
            println!(
                "{} {:.6} {} {} ({} variables)",
                sol.status.name(),
                sol.objective,
                sol.iterations,
                sol.evaluations,
                nlp.variables().len()
            );
        }
        other => {
            eprintln!("unknown workload '{other}' (setup, simulate, solve, pgm)");
            std::process::exit(2);
        }
    }
}

//! Simulation speed: one full shuttle ascent (11 phases, RK4), with switches
//! located (with and without trajectory recording) and flown as POST does,
//! and the 240-step analytic vertical ascent.

use criterion::{Criterion, criterion_group, criterion_main};
use post_opt::{Problem, RunOptions, Simulator};

fn problem(path: &str) -> Problem {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
    Problem::from_path(&p).expect("problem file")
}

fn bench(c: &mut Criterion) {
    let sim = Simulator::new(problem("problems/shuttle_ascent.toml"));
    c.bench_function("shuttle_ascent", |b| {
        b.iter(|| sim.run(RunOptions { record: false }).expect("run"))
    });
    c.bench_function("shuttle_ascent_recorded", |b| {
        b.iter(|| sim.run(RunOptions { record: true }).expect("run"))
    });
    // Flown as the original POST does (steps straddle breakpoints and the
    // autothrottle onset): the earlier rewrite's JSON of the same case.
    let json = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/post_shuttle_example.json");
    {
        let p = Problem::from_path(&json).expect("tests/data/post_shuttle_example.json");
        let sim = Simulator::new(p);
        c.bench_function("shuttle_ascent_as_post", |b| {
            b.iter(|| sim.run(RunOptions { record: false }).expect("run"))
        });
    }
    let sim = Simulator::new(problem("problems/mitre_vertical_ascent.toml"));
    c.bench_function("vertical_ascent_240_steps", |b| {
        b.iter(|| sim.run(RunOptions { record: false }).expect("run"))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);

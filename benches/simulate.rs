//! Simulation speed: one full shuttle ascent (11 phases, RK4 as POST), with
//! and without trajectory recording, and the one-day Dormand–Prince orbit.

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
    let sim = Simulator::new(problem("problems/mitre_vertical_ascent.toml"));
    c.bench_function("vertical_ascent_240_steps", |b| {
        b.iter(|| sim.run(RunOptions { record: false }).expect("run"))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! Optimization speed on the shuttle ascent: one black-box evaluation at a
//! new point (patch the built problem, fly) and the whole SQP and PGM solves
//! from the POST pitch rates (the Jacobian alone: `benches/jacobian.rs`).

use criterion::{Criterion, criterion_group, criterion_main};
use post_opt::nlp::SimNlp;
use post_opt::optim::{self, Method, Nlp};

fn bench(c: &mut Criterion) {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/shuttle_ascent.toml");
    let nlp = SimNlp::from_path(&path).expect("problem file with [optimize]");
    let x0: Vec<f64> = nlp.variables().iter().map(|v| v.initial).collect();
    // A new point each time (the first pitch rate moves by 1e-12 of itself):
    // everything after the first phase is flown; a point run before would
    // reuse the kept run's phases.
    let mut x = x0.clone();
    c.bench_function("nlp_eval", |b| {
        b.iter(|| {
            x[0] *= 1.0 + 1e-12;
            nlp.eval(&x).expect("eval")
        })
    });
    let mut group = c.benchmark_group("solve");
    group.sample_size(10);
    group.bench_function("shuttle_sqp", |b| {
        b.iter(|| optim::solve(&nlp, &nlp.settings, &mut |_| {}))
    });
    let pgm = optim::Settings {
        method: Method::Pgm,
        ..nlp.settings.clone()
    };
    group.bench_function("shuttle_pgm", |b| {
        b.iter(|| optim::solve(&nlp, &pgm, &mut |_| {}))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! Optimization speed on the shuttle ascent: one black-box evaluation (edit
//! the file struct, rebuild, fly), one finite-difference Jacobian batch
//! (8 evaluations, rayon), and the whole SQP solve from the POST pitch rates.

use criterion::{Criterion, criterion_group, criterion_main};
use post_opt::optim::{self, Nlp};
use post_opt::problem::build::parse_toml;
use post_opt::problem::optimize::SimNlp;
use rayon::prelude::*;

fn bench(c: &mut Criterion) {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/shuttle_ascent.toml");
    let text = std::fs::read_to_string(&path).expect("problem file");
    let (_, file) = parse_toml("shuttle_ascent.toml", &text).expect("parse");
    let nlp = SimNlp::new("shuttle_ascent.toml", &text, &file).expect("optimize section");
    let x0: Vec<f64> = nlp.variables().iter().map(|v| v.initial).collect();
    c.bench_function("nlp_eval", |b| b.iter(|| nlp.eval(&x0).expect("eval")));
    c.bench_function("fd_jacobian_8_parallel", |b| {
        b.iter(|| {
            (0..x0.len())
                .into_par_iter()
                .map(|j| {
                    let mut x = x0.clone();
                    x[j] *= 1.0 + 1e-6;
                    nlp.eval(&x).map(|e| e.f)
                })
                .collect::<Vec<_>>()
        })
    });
    let mut group = c.benchmark_group("solve");
    group.sample_size(10);
    group.bench_function("shuttle_sqp", |b| {
        b.iter(|| optim::solve(&nlp, &nlp.settings, &mut |_| {}))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

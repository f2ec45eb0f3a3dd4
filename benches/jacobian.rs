//! The shuttle ascent's forward-difference Jacobian (8 perturbed
//! simulations about the point last evaluated, as the solvers ask for them
//! with `Nlp::eval_near`: each flies only from the phase its pitch rate
//! belongs to): serially, and in parallel with rayon on all cores in the
//! solvers' order of work (`fd::Schedule`: the dearest columns first).
//! The `full_flights` pair flies every column from lift-off (an NLP that
//! has kept no run), the columns then all costing the same: the parallel
//! scaling without the unequal columns' tail.

use criterion::{Criterion, criterion_group, criterion_main};
use post_opt::nlp::SimNlp;
use post_opt::optim::Nlp;
use post_opt::optim::fd::Schedule;

fn perturbed(nlp: &SimNlp, x0: &[f64], j: usize) -> Vec<f64> {
    let mut x = x0.to_vec();
    x[j] *= 1.0 + 1e-6;
    nlp.eval_near(x0, &x).map(|e| e.c).unwrap_or_default()
}

fn bench(c: &mut Criterion) {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/shuttle_ascent.toml");
    let nlp = SimNlp::from_path(&path).expect("problem file with [optimize]");
    let x0: Vec<f64> = nlp.variables().iter().map(|v| v.initial).collect();
    nlp.eval(&x0).expect("base point");
    let mut group = c.benchmark_group("shuttle_jacobian");
    group.bench_function("serial", |b| {
        b.iter(|| {
            (0..x0.len())
                .map(|j| perturbed(&nlp, &x0, j))
                .collect::<Vec<_>>()
        })
    });
    let schedule = Schedule::new();
    group.bench_function("rayon", |b| {
        b.iter(|| schedule.run(x0.len(), |j| perturbed(&nlp, &x0, j)))
    });
    let cold = nlp.clone(); // a clone keeps no runs: every column flies it all
    group.bench_function("full_flights_serial", |b| {
        b.iter(|| {
            (0..x0.len())
                .map(|j| perturbed(&cold, &x0, j))
                .collect::<Vec<_>>()
        })
    });
    let schedule = Schedule::new();
    group.bench_function("full_flights_rayon", |b| {
        b.iter(|| schedule.run(x0.len(), |j| perturbed(&cold, &x0, j)))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

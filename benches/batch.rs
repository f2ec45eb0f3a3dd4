//! A batch of 8 shuttle-ascent optimizations (launch azimuth × target
//! altitude) on 1 and on 2 threads: the speed-up of `post-opt batch --jobs`.

use criterion::{Criterion, criterion_group, criterion_main};
use post_opt::batch::{Batch, BatchOptions, Cases};
use post_opt::nlp::Source;

fn bench(c: &mut Criterion) {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/shuttle_ascent.toml");
    let src = Source::read(&path).expect("problem file");
    let cases = Cases::from_sweeps(&[
        "launch.azimuth_deg=80:100:4".into(),
        "optimize.constraint.altitude_m.target=85000:110000:2".into(),
    ])
    .expect("sweeps");
    let batch = Batch::new(&src, cases, None, false).expect("batch");
    let out =
        std::env::temp_dir().join(format!("post-opt-bench-batch-{}.jsonl", std::process::id()));
    let mut group = c.benchmark_group("batch_8_shuttle_cases");
    group.sample_size(10);
    for jobs in [1, 2] {
        group.bench_function(format!("jobs_{jobs}"), |b| {
            b.iter(|| {
                let _ = std::fs::remove_file(&out);
                batch
                    .run(&BatchOptions {
                        jobs: Some(jobs),
                        out: Some(out.clone()),
                        ..BatchOptions::default()
                    })
                    .expect("batch")
            })
        });
    }
    group.finish();
    let _ = std::fs::remove_file(&out);
}

criterion_group!(benches, bench);
criterion_main!(benches);

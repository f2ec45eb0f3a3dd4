//! Flying only the phases a change reaches: a variation of a problem flown
//! from a kept run (`Simulator::run_reusing`, and `Nlp::eval_near` on top of
//! it) gives bit for bit what a full run gives, and flies less.

mod common;

use post_opt::nlp::SimNlp;
use post_opt::optim::Nlp;
use post_opt::{Run, RunOptions, Simulator};

fn same_bits(a: &Run, b: &Run) -> bool {
    a.status == b.status
        && a.phases.len() == b.phases.len()
        && a.phases.iter().zip(&b.phases).all(|(p, q)| {
            p.name == q.name
                && p.reason == q.reason
                && p.steps == q.steps
                && p.end
                    .values
                    .iter()
                    .zip(&q.end.values)
                    .all(|(x, y)| x.to_bits() == y.to_bits())
        })
}

#[test]
fn a_later_phase_changed_is_flown_from_its_start_with_the_same_result() {
    let base = Simulator::new(common::load("problems/shuttle_ascent.toml"));
    let (base_run, kept) = base.run_kept(None).unwrap();
    assert!(same_bits(
        &base_run,
        &base.run(RunOptions::default()).unwrap()
    ));
    let n = base.problem().phases.len();
    let mut flown_from = Vec::new();
    for pi in 1..n {
        let mut p = base.problem().clone();
        let post_opt::state::AngleLaw::Poly(pitch) = &mut p.phases[pi].steering.angles[2] else {
            continue;
        };
        if pitch.c[0] == 0.0 {
            continue;
        }
        pitch.c[0] *= 1.0 + 1e-6;
        let sim = Simulator::new(p);
        let full = sim.run(RunOptions::default()).unwrap();
        let (reused, first) = sim.run_reusing(&base, &kept).unwrap();
        assert_eq!(first, pi, "phase {pi}");
        assert!(same_bits(&full, &reused), "phase {pi}: results differ");
        assert!(
            reused.evaluations < full.evaluations,
            "phase {pi}: {} of {} evaluations",
            reused.evaluations,
            full.evaluations
        );
        flown_from.push(pi);
    }
    assert!(flown_from.len() >= 6, "{flown_from:?}");
}

#[test]
fn a_change_outside_the_phases_flies_everything() {
    let base = Simulator::new(common::load("problems/shuttle_ascent.toml"));
    let (_, kept) = base.run_kept(None).unwrap();
    let mut p = base.problem().clone();
    std::sync::Arc::make_mut(&mut p.vehicles)[0].structure_mass_kg += 1.0;
    let sim = Simulator::new(p);
    let (reused, first) = sim.run_reusing(&base, &kept).unwrap();
    assert_eq!(first, 0);
    let full = sim.run(RunOptions::default()).unwrap();
    assert!(same_bits(&full, &reused));
    assert_eq!(reused.evaluations, full.evaluations);
}

/// The shuttle problem's NLP; each call a fresh one (nothing kept).
fn shuttle_nlp() -> SimNlp {
    common::nlp_of("problems/shuttle_ascent.toml")
}

#[test]
fn evaluations_near_a_point_equal_fresh_evaluations() {
    let nlp = shuttle_nlp();
    let x0: Vec<f64> = nlp.variables().iter().map(|v| v.initial).collect();
    nlp.eval(&x0).unwrap();
    for j in 0..x0.len() {
        let mut x = x0.clone();
        x[j] += 1e-4;
        let near = nlp.eval_near(&x0, &x).unwrap();
        // A fresh NLP has nothing kept: it flies everything.
        let fresh = shuttle_nlp().eval(&x).unwrap();
        assert_eq!(near.f.to_bits(), fresh.f.to_bits(), "variable {j}");
        assert!(
            near.c
                .iter()
                .zip(&fresh.c)
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "variable {j}: {:?} vs {:?}",
            near.c,
            fresh.c
        );
    }
}

#[test]
fn successive_evaluations_reuse_each_other_and_equal_fresh_ones() {
    // As an outside optimizer's finite differences arrive on `post-opt
    // eval`: one point after another through `eval`.
    let nlp = shuttle_nlp();
    let x0: Vec<f64> = nlp.variables().iter().map(|v| v.initial).collect();
    let mut points = vec![x0.clone()];
    for j in (0..x0.len()).rev() {
        let mut x = x0.clone();
        x[j] -= 2e-4;
        points.push(x);
    }
    for (k, x) in points.iter().enumerate() {
        let e = nlp.eval(x).unwrap();
        let fresh = shuttle_nlp().eval(x).unwrap();
        assert_eq!(e, fresh, "point {k}");
        assert_eq!(e.f.to_bits(), fresh.f.to_bits(), "point {k}");
    }
}

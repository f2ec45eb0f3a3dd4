//! val: the analytic vertical ascent of the MITRE report (seed 002, section V).
//!
//! Tolerance budget: RK4 global error O(h⁴); at h = 1 s over 240 s the error
//! is below 1 mm in altitude and 1e-5 m/s in speed, and must shrink at least
//! 8× per halving of the step from 8 s to 2 s (ideal 16×).

mod common;

use post_opt::state::Var;

fn analytic(t: f64) -> (f64, f64) {
    let c = 300.0 * 9.806_65;
    let mdot = 3.0e6 / c;
    let m0 = 3.0e5;
    let g = 9.806_65;
    let l = m0 / (m0 - mdot * t);
    (
        c * l.ln() - g * t,
        c * t * (1.0 - l.ln() / (l - 1.0)) - 0.5 * g * t * t,
    )
}

fn errors(step_s: f64) -> (f64, f64) {
    let text =
        std::fs::read_to_string(common::repo("problems/mitre_vertical_ascent.toml")).unwrap();
    let (_, mut file) = common::parse(&text);
    file.phases[0].step_s = Some(step_s);
    let run = common::fly(common::rebuild(&file), false);
    let end = run.final_state().unwrap();
    let (v, h) = analytic(240.0);
    assert_eq!(end.get(Var::Time), 240.0);
    (
        (end.get(Var::VelocityInertialNorm) - v).abs(),
        (end.get(Var::Altitude) - h).abs(),
    )
}

#[test]
fn matches_the_analytic_solution() {
    let (ev, eh) = errors(1.0);
    assert!(ev < 1e-5, "speed error {ev} m/s");
    assert!(eh < 1e-3, "altitude error {eh} m");
}

#[test]
fn error_shrinks_with_the_step() {
    let e8 = errors(8.0);
    let e4 = errors(4.0);
    let e2 = errors(2.0);
    for (a, b) in [(e8, e4), (e4, e2)] {
        assert!(a.0 > 8.0 * b.0, "speed error {} → {}", a.0, b.0);
        assert!(a.1 > 8.0 * b.1, "altitude error {} → {}", a.1, b.1);
    }
}

#[test]
fn mass_follows_constant_flow() {
    let run = common::fly(common::load("problems/mitre_vertical_ascent.toml"), false);
    let end = run.final_state().unwrap();
    let mdot = 3.0e6 / (300.0 * 9.806_65);
    assert!((end.get(Var::Mass) - (3.0e5 - mdot * 240.0)).abs() < 1e-6);
    assert!(end.display(Var::FlightPathInertial) > 89.999_999);
}

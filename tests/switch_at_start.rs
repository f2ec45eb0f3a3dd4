//! A table axis that starts its phase exactly on a breakpoint (α = 0 and
//! Mach 0 on the pad) takes the segment it moves into at once, instead of a
//! search for a crossing at the start point.

mod common;

use post_opt::state::Var;

#[test]
fn an_axis_on_a_breakpoint_at_lift_off_switches_without_a_search() {
    let run = common::fly(common::load("problems/shuttle_ascent.toml"), true);
    // Lift-off: RK4 at 5 s to 15 s. No switch point is recorded near t = 0.
    let times: Vec<f64> = run
        .trajectory
        .iter()
        .filter(|p| p.phase == 0)
        .map(|p| p.values[Var::Time.index()])
        .collect();
    assert_eq!(times, [0.0, 5.0, 10.0, 15.0]);
    // α turns negative at once (the planet turns under the launch frame), so
    // C_D comes from the segment below α = 0 of its table: at Mach < 0.5,
    // C_D = 0.18 + (|α|/5°)(C_D(−5°) − 0.18), C_D(−5°) = 0.263 + 0.15 M.
    let at5 = &run.trajectory[1].values;
    let alpha_deg = at5[Var::AlphaDeg.index()].to_degrees();
    let mach = at5[Var::Mach.index()];
    assert!(alpha_deg < -0.01 && alpha_deg > -0.1, "α = {alpha_deg}°");
    let cd_minus5 = 0.263 + (0.338 - 0.263) * mach / 0.5;
    let expected = 0.18 + alpha_deg.abs() / 5.0 * (cd_minus5 - 0.18);
    let cd = at5[Var::Cd.index()];
    assert!((cd - expected).abs() < 1e-12, "C_D {cd} vs {expected}");
    // The search it replaces cost about 280 derivative evaluations.
    assert!(run.evaluations < 1_000, "{} evaluations", run.evaluations);
}

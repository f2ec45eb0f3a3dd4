//! CADAC's SSTO (Zipfel, problem 8.2, task 2) flown on the seed's schedule
//! against the burnout it publishes: t = 658 s, |u_E| = 7442 m/s, heading
//! 102°, γ = 6.4°, latitude 0.461 rad, longitude −1.074 rad, h = 106 km.
//!
//! Tolerance budget. The SSTO3 vehicle data are not in the seed: the
//! problem's thrust, Isp, dry mass and reference area were fitted so that
//! the schedule burns out at the published time, speed and altitude, so
//! those three are checked only to what the rounded fit leaves (0.1 s,
//! 2 m/s, 100 m). The other four are free: they differ from CADAC's by what
//! an unknown aerodynamic shape does over a 658-s skipping ascent —
//! heading 1°, γ 1° (ours 7.0°), latitude 0.01 rad, longitude 0.05 rad
//! (CADAC flies 3 % farther downrange).

mod common;

use post_opt::state::Var;

#[test]
fn the_seed_schedule_burns_out_where_cadac_does() {
    let text = std::fs::read_to_string(common::repo("problems/cadac_ssto.toml")).unwrap();
    let limit = "max_dynamic_pressure_pa = 60000.0";
    assert!(text.contains(limit));
    // The seed's task 2: the schedule alone, no q autothrottle.
    let (p, _) = common::parse(&text.replace(limit, ""));
    let run = common::fly(p, false);
    assert_eq!(run.status, post_opt::RunStatus::Completed);
    let b = run.final_state().unwrap();
    let check = |what: &str, got: f64, want: f64, tol: f64| {
        assert!(
            (got - want).abs() <= tol,
            "{what}: {got} vs CADAC {want} (± {tol})"
        );
    };
    check("t [s]", b.get(Var::Time), 658.0, 0.1);
    check("|u_E| [m/s]", b.get(Var::VelocityPlanetNorm), 7442.0, 2.0);
    check("h [m]", b.get(Var::Altitude), 106_000.0, 100.0);
    check("heading [deg]", b.display(Var::HeadingRelative), 102.0, 1.0);
    check("gamma [deg]", b.display(Var::FlightPathRelative), 6.4, 1.0);
    check("latitude [rad]", b.get(Var::Latitude), 0.461, 0.01);
    check("longitude [rad]", b.get(Var::Longitude), -1.074, 0.05);
}

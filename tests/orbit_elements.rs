//! Every orbit element that is defined has its value and every one that is
//! not is null: MITRE's vertical ascent flies a radial path (no orbit
//! plane), whose inclination, node, argument of perigee and true anomaly
//! are undefined, while its apogee (2a − 0, bound) and its impact point
//! (it falls back) are defined. They printed 0.0 for the angles, and null
//! for the apogee and the impact point.

mod common;

use post_opt::state::Var;

#[test]
fn a_radial_flight_has_an_apogee_and_an_impact_point_but_no_plane() {
    let run = common::fly(common::load("problems/mitre_vertical_ascent.toml"), false);
    let end = run.final_state().unwrap();
    for var in [
        Var::Inclination,
        Var::Raan,
        Var::ArgumentOfPerigee,
        Var::TrueAnomaly,
    ] {
        assert!(end.get(var).is_nan(), "{var:?} = {}", end.get(var));
    }
    let a = end.get(Var::SemiMajorAxis);
    assert!((end.get(Var::Eccentricity) - 1.0).abs() < 1e-9);
    // The apsides of the radial ellipse: the centre and 2a from it.
    let r_eq = 6_378_137.0;
    assert!((end.get(Var::PerigeeAltitude) + r_eq).abs() < 1.0);
    let apogee = end.get(Var::ApogeeAltitude);
    assert!((apogee - (2.0 * a - r_eq)).abs() < 1.0, "{apogee}");
    assert!((apogee - 544_166.0).abs() < 1_000.0, "{apogee}");
    // It falls back onto the pad (a non-rotating planet, launched at 0°, 0°).
    for var in [
        Var::ImpactLatitude,
        Var::ImpactLongitude,
        Var::ImpactDownrange,
    ] {
        assert!(end.get(var).abs() < 1e-6, "{var:?} = {}", end.get(var));
    }
    assert!(end.get(Var::ImpactTimeToGo) > 0.0);
    // A time to impact no shorter than the coast back from apogee's height.
    let r = end.get(Var::Radius);
    let mu = 3.986004418e14_f64;
    let rise = (2.0 * (2.0 * a - r) / (mu / (r * r))).sqrt();
    assert!(
        end.get(Var::ImpactTimeToGo) > rise,
        "{}",
        end.get(Var::ImpactTimeToGo)
    );
}

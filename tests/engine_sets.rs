//! Engine sets: which of a vehicle's engines burn in a phase (engine out,
//! a sustainer alone); inherited while the vehicle stays.

mod common;

use post_opt::state::Var;

/// The example's stack with a second engine (1.4 MN, another Isp); `first` and `second` are the engine lists of the first two phases.
fn example(first: &str, second: &str) -> String {
    let text = std::fs::read_to_string(common::repo("docs/example.toml")).unwrap();
    text.replacen(
        "exit_area_m2 = 1.0             # sea-level thrust = 1.9 MN - 1.0 m2 x 101325 Pa\n",
        "exit_area_m2 = 1.0\n\n[[vehicle.engine]]\nthrust_vac_n = 1.4e6\nisp_vac_s = 280.0\n",
        1,
    )
    .replacen(
        "name = \"vertical_rise\"",
        &format!("name = \"vertical_rise\"\n{first}"),
        1,
    )
    .replacen("name = \"kick\"", &format!("name = \"kick\"\n{second}"), 1)
}

fn flow_and_vacuum_thrust_at_start(text: &str, phase: &str) -> (f64, f64) {
    let run = common::fly(common::parse(text).0, true);
    let i = run.phases.iter().position(|p| p.name == phase).unwrap();
    let p = run.trajectory.iter().find(|p| p.phase == i).unwrap();
    let v = |var: Var| p.values[var.index()];
    (v(Var::MassFlow), v(Var::Thrust))
}

#[test]
fn only_the_engines_of_the_set_burn() {
    let g0 = 9.80665;
    let both = 1.9e6 / (300.0 * g0) + 1.4e6 / (280.0 * g0);
    let (flow, _) = flow_and_vacuum_thrust_at_start(&example("", ""), "vertical_rise");
    assert!((flow - both).abs() < 1e-9 * both, "{flow} vs {both}");
    let text = example("engines = [1]", "");
    let (flow, thrust) = flow_and_vacuum_thrust_at_start(&text, "vertical_rise");
    assert!((flow - 1.4e6 / (280.0 * g0)).abs() < 1e-9, "{flow}");
    // Engine 1 has no exit area: its thrust is its vacuum thrust.
    assert!((thrust - 1.4e6).abs() < 1e-6, "{thrust}");
    // The next phase inherits the set; another set replaces it.
    let (flow, _) = flow_and_vacuum_thrust_at_start(&text, "kick");
    assert!((flow - 1.4e6 / (280.0 * g0)).abs() < 1e-9);
    let (flow, _) =
        flow_and_vacuum_thrust_at_start(&example("engines = [1]", "engines = [0, 1]"), "kick");
    assert!((flow - both).abs() < 1e-9 * both);
}

#[test]
fn an_engine_the_vehicle_lacks_is_an_error_naming_the_key() {
    for (list, bad) in [
        ("[2]", "no engine 2"),
        ("[0, 0]", "listed twice"),
        ("[-1]", "no engine -1"),
        ("[]", "lists no engine"),
    ] {
        let text = example(&format!("engines = {list}"), "");
        let e = post_opt::problem::build::parse_toml("t.toml", &text)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("phase[0] \"vertical_rise\".engines") && e.contains(bad),
            "{list}: {e}"
        );
    }
}

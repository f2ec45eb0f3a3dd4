//! A dense but valid aerodynamic table flies: Falcon 9's drag against
//! 58,001 Mach points (cd between 0.30 and 0.40, a point every 1.7e-4 of
//! Mach) stopped with "more than 20000 mode switches", and with that limit
//! raised a run locating each crossing ended 20 km low. Such an axis is
//! looked up where it stands (`sim::switches`): the run ends 0.10 km from
//! the converged trajectory (steps / 20, no location) in burnout altitude,
//! closer than one flown without switch location (0.46 km). A table of
//! 1,000 points is still located: 0.07 km (0.52 km without location).

mod common;

use post_opt::problem::build::parse_toml;
use post_opt::state::Var;
use post_opt::{RunOptions, Simulator};

/// Falcon 9 with both stages' drag tables replaced by `n` Mach points from
/// a fixed-seed generator, its steps (1 and 2 s) divided by `divide`,
/// switch location as `locate` says.
fn falcon9_dense(n: usize, divide: f64, locate: bool) -> String {
    let text = std::fs::read_to_string(common::repo("problems/falcon9_leo.toml")).unwrap();
    let old = "axes = [{ variable = \"mach\", values = [0.0, 0.8, 1.1, 1.3, 2.0, 3.0, 5.0, 10.0] }]\ndata = [0.30, 0.32, 0.55, 0.50, 0.38, 0.30, 0.25, 0.22]";
    assert_eq!(text.matches(old).count(), 2);
    let mut state: u64 = 12345;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mach: Vec<String> = (0..n)
        .map(|i| format!("{}", 10.0 * i as f64 / (n - 1) as f64))
        .collect();
    let cd: Vec<String> = (0..n)
        .map(|_| format!("{:.4}", 0.30 + 0.10 * next()))
        .collect();
    let table = format!(
        "axes = [{{ variable = \"mach\", values = [{}] }}]\ndata = [{}]",
        mach.join(", "),
        cd.join(", ")
    );
    let first = format!(
        "\nstep_s = {}\n{}",
        1.0 / divide,
        if locate {
            ""
        } else {
            "locate_switches = false\n"
        }
    );
    let out = text
        .replace(old, &table)
        .replacen("\nstep_s = 1.0\n", &first, 1)
        .replacen(
            "\nstep_s = 2.0\n",
            &format!("\nstep_s = {}\n", 2.0 / divide),
            1,
        );
    assert!(locate || out.contains("locate_switches = false"));
    out
}

fn burnout_altitude_km(text: &str) -> f64 {
    let (problem, _) = parse_toml("f9.toml", text).unwrap();
    let run = Simulator::new(problem)
        .run(RunOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(run.status.name(), "completed");
    let end = run.phase_end("upper_burn").unwrap();
    assert!(end.values.iter().take(12).all(|v| v.is_finite()));
    end.get(Var::Altitude) / 1e3
}

#[test]
fn a_dense_drag_table_flies() {
    let converged = burnout_altitude_km(&falcon9_dense(58_001, 20.0, false));
    let located = burnout_altitude_km(&falcon9_dense(58_001, 1.0, true));
    let plain = burnout_altitude_km(&falcon9_dense(58_001, 1.0, false));
    assert!(
        (located - converged).abs() < 0.2,
        "{located} vs {converged} km"
    );
    assert!((plain - converged).abs() < 0.5, "{plain} vs {converged} km");
    println!("58,001 points: located {located:.3}, plain {plain:.3}, converged {converged:.3} km");
}

#[test]
fn a_table_below_the_density_limit_is_still_located() {
    let converged = burnout_altitude_km(&falcon9_dense(1_000, 20.0, false));
    let located = burnout_altitude_km(&falcon9_dense(1_000, 1.0, true));
    let plain = burnout_altitude_km(&falcon9_dense(1_000, 1.0, false));
    println!("1,000 points: located {located:.3}, plain {plain:.3}, converged {converged:.3} km");
    assert!(
        (located - converged).abs() < 0.1,
        "{located} vs {converged} km"
    );
}

//! The shuttle ascent with other targets than the POST case's, as a user
//! edits it: the launch azimuth as a ninth variable with an inclination
//! target, and the burnout altitude as a lower bound instead of a target.
//! Both methods must converge and agree. (SQP as of ae417f0 stopped
//! `infeasible` on the first.)

mod common;

use post_opt::nlp::SimNlp;
use post_opt::optim::{self, Method, Settings, Status};
use post_opt::problem::build::parse_toml;
use post_opt::state::Var;

/// The shuttle problem file with `edit` applied to its text.
fn edited(edit: impl Fn(&str) -> String) -> SimNlp {
    let text = std::fs::read_to_string(common::repo("problems/shuttle_ascent.toml")).unwrap();
    let text = edit(&text);
    let (_, file) = parse_toml("edited.toml", &text).unwrap_or_else(|e| panic!("{e}"));
    SimNlp::new("edited.toml", &text, &file).unwrap_or_else(|e| panic!("{e}"))
}

fn solve(nlp: &SimNlp, method: Method) -> optim::Solution {
    let settings = Settings {
        method,
        ..nlp.settings.clone()
    };
    optim::solve(nlp, &settings, &mut |_| {})
}

#[test]
fn azimuth_steered_to_an_inclination_target() {
    // 40° from Kennedy's 28.5°: SQP and PGM both take the south-east
    // azimuth (about 120°; the north-east one, near 61°, reaches 40° too).
    let nlp = edited(|t| {
        format!(
            "{t}\n[[optimize.variable]]\npath = \"launch.azimuth_deg\"\ntypical = 1.0\n\n\
             [[optimize.constraint]]\nvariable = \"inclination_deg\"\ntarget = 40.0\n\
             tolerance = 0.01\n"
        )
    });
    let mut speeds = Vec::new();
    for method in [Method::Sqp, Method::Pgm] {
        let sol = solve(&nlp, method);
        assert_eq!(sol.status, Status::Converged, "{method:?}: {}", sol.message);
        let end = nlp.run_at(&sol.x, false).unwrap();
        let end = end.final_state().unwrap();
        assert!((end.display(Var::Inclination) - 40.0).abs() <= 0.01);
        assert!((end.get(Var::Altitude) - 92_599.764).abs() <= 0.5);
        assert!(end.display(Var::FlightPathInertial).abs() <= 5e-4);
        // Less of the Earth's rotation to help: tens of m/s below 7,883.3.
        let v = end.get(Var::VelocityInertialNorm);
        assert!((7_800.0..7_860.0).contains(&v), "{method:?}: {v}");
        let azimuth = sol.x[8];
        assert!(
            (115.0..125.0).contains(&azimuth),
            "{method:?}: azimuth {azimuth}"
        );
        speeds.push(v);
        if method == Method::Sqp {
            assert!(sol.iterations <= 40, "SQP: {} iterations", sol.iterations);
        }
    }
    assert!(
        (speeds[0] - speeds[1]).abs() < 0.1,
        "SQP {} vs PGM {}",
        speeds[0],
        speeds[1]
    );
}

#[test]
fn altitude_as_a_lower_bound_reaches_the_target_optimum() {
    // Burning higher costs speed, so the bound is active at the optimum:
    // the answer of the equality form, 7,883.311 m/s.
    let nlp = edited(|t| t.replace("target = 92599.764          # 50 nmi", "min = 92599.764"));
    for (method, within) in [(Method::Sqp, 1e-3), (Method::Pgm, 0.05)] {
        let sol = solve(&nlp, method);
        assert_eq!(sol.status, Status::Converged, "{method:?}: {}", sol.message);
        assert!(sol.max_violation <= 1.0);
        assert!(
            (sol.objective - 7_883.311).abs() < within,
            "{method:?}: {}",
            sol.objective
        );
    }
}

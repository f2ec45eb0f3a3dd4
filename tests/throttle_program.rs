//! Throttle programs: a polynomial or a table in a state variable, clamped
//! to [min_throttle, 1]; their coefficients and table values are problem
//! paths; bad input names the key.

mod common;

use post_opt::nlp::SimNlp;
use post_opt::optim::Nlp;
use post_opt::state::Var;

/// The guide's example with the upper stage's throttle replaced by `law`.
fn example_with(law: &str) -> String {
    let text = std::fs::read_to_string(common::repo("docs/example.toml")).unwrap();
    let upper = "vehicle = \"upper\"              # staging: the stack's dry mass is dropped\nthrottle = 1.0";
    assert!(text.contains(upper));
    text.replace(upper, &format!("vehicle = \"upper\"\n{law}"))
}

/// (time since the phase began, throttle) of every recorded point of `phase`.
fn throttle_of(run: &post_opt::Run, phase: &str) -> Vec<(f64, f64)> {
    let i = run.phases.iter().position(|p| p.name == phase).unwrap();
    run.trajectory
        .iter()
        .filter(|p| p.phase == i)
        .map(|p| {
            (
                p.values[Var::TimeSincePhase.index()],
                p.values[Var::Throttle.index()],
            )
        })
        .collect()
}

#[test]
fn a_polynomial_program_is_flown_and_clamped() {
    // 1 − 0.004·t: from full to 0.2 at 200 s, then held at min_throttle 0.3.
    let text = example_with(
        "throttle = { variable = \"time_since_phase_s\", c0 = 1.0, c1 = -0.004 }\nmin_throttle = 0.3",
    );
    let run = common::fly(common::parse(&text).0, true);
    let pts = throttle_of(&run, "upper_burn");
    assert!(pts.len() > 50);
    for (t, eta) in pts {
        let want = (1.0 - 0.004 * t).clamp(0.3, 1.0);
        assert!((eta - want).abs() < 1e-12, "t = {t}: {eta} vs {want}");
    }
}

#[test]
fn a_table_program_is_piecewise_linear_in_its_variable() {
    let text = example_with(
        "throttle = { variable = \"time_since_phase_s\", values = [0.0, 50.0, 150.0], throttle = [1.0, 0.6, 0.8] }",
    );
    let run = common::fly(common::parse(&text).0, true);
    let table = |t: f64| {
        if t <= 50.0 {
            1.0 - 0.4 * t / 50.0
        } else if t <= 150.0 {
            0.6 + 0.2 * (t - 50.0) / 100.0
        } else {
            0.8
        }
    };
    let pts = throttle_of(&run, "upper_burn");
    for (t, eta) in &pts {
        assert!((eta - table(*t)).abs() < 1e-9, "t = {t}: {eta}");
    }
    // The breakpoints are located: recorded points land on 50 and 150 s.
    for b in [50.0, 150.0] {
        assert!(
            pts.iter().any(|(t, _)| (t - b).abs() < 1e-6),
            "no point at {b} s"
        );
    }
    // The mass flow follows the throttle: propellant used = ∫ η ṁ dt.
    let full_flow = 250e3 / (340.0 * 9.80665);
    let burn = &run.phases[run
        .phases
        .iter()
        .position(|p| p.name == "upper_burn")
        .unwrap()];
    let t_burn = burn.end.get(Var::TimeSincePhase);
    let integral = |t: f64| {
        // ∫0^t table
        let a = t.min(50.0);
        let mut s = a - 0.4 * a * a / 100.0;
        if t > 50.0 {
            let b = t.min(150.0) - 50.0;
            s += 0.6 * b + 0.2 * b * b / 200.0;
        }
        if t > 150.0 {
            s += 0.8 * (t - 150.0);
        }
        s
    };
    assert!(
        (integral(t_burn) * full_flow - 20_000.0).abs() < 1.0,
        "{t_burn} s burn uses {} kg",
        integral(t_burn) * full_flow
    );
}

#[test]
fn program_values_are_problem_paths() {
    let mut text = example_with(
        "throttle = { variable = \"time_since_phase_s\", values = [0.0, 100.0], throttle = [1.0, 0.9] }",
    );
    text.push_str(
        "\n[[optimize.variable]]\npath = \"phase.upper_burn.throttle.throttle[1]\"\nlower = 0.5\nupper = 1.0\n",
    );
    let (_, file) = common::parse(&text);
    let nlp = SimNlp::new("t.toml", &text, &file).unwrap();
    let v = nlp.variables().last().unwrap();
    assert_eq!(
        (v.name.as_str(), v.initial),
        ("phase.upper_burn.throttle.throttle[1]", 0.9)
    );
    let mut x: Vec<f64> = nlp.variables().iter().map(|v| v.initial).collect();
    *x.last_mut().unwrap() = 0.7;
    let run = nlp.run_at(&x, true).unwrap();
    let late = throttle_of(&run, "upper_burn")
        .into_iter()
        .find(|(t, _)| *t > 100.0)
        .unwrap();
    assert!((late.1 - 0.7).abs() < 1e-12, "{late:?}");
    // A polynomial's coefficient too.
    let mut poly = example_with("throttle = { c0 = 1.0, c1 = -0.001 }");
    poly.push_str("\n[[optimize.variable]]\npath = \"phase.upper_burn.throttle.c1\"\n");
    let (_, file) = common::parse(&poly);
    let nlp = SimNlp::new("t.toml", &poly, &file).unwrap();
    assert_eq!(nlp.variables().last().unwrap().initial, -0.001);
    // The wrong kind of path says what the program's paths are.
    let mut wrong = example_with("throttle = { c0 = 1.0 }");
    wrong.push_str("\n[[optimize.variable]]\npath = \"phase.upper_burn.throttle.values[0]\"\n");
    let (_, file) = common::parse(&wrong);
    let e = SimNlp::new("t.toml", &wrong, &file)
        .unwrap_err()
        .to_string();
    assert!(e.contains("throttle.c0 .. throttle.c3"), "{e}");
}

#[test]
fn bad_programs_name_their_key() {
    let err = |law: &str| {
        post_opt::problem::build::parse_toml("t.toml", &example_with(law))
            .unwrap_err()
            .to_string()
    };
    let e = err("throttle = 1.0\nmin_throttle = 1.5");
    assert!(
        e.contains("phase[4] \"upper_burn\".min_throttle") && e.contains("[0, 1]"),
        "{e}"
    );
    let e = err("throttle = 0.3\nmin_throttle = 0.4");
    assert!(
        e.contains("phase[4] \"upper_burn\".throttle") && e.contains("below min_throttle (0.4)"),
        "{e}"
    );
    // Off stays off under any floor.
    post_opt::problem::build::parse_toml(
        "t.toml",
        &example_with("throttle = 0.0\nmin_throttle = 0.4"),
    )
    .unwrap();
    let e = err("throttle = { values = [0.0, 10.0], throttle = [1.0, 1.2] }");
    assert!(
        e.contains("phase[4] \"upper_burn\".throttle.throttle[1]") && e.contains("[0, 1]"),
        "{e}"
    );
    let e = err("throttle = { values = [0.0, 10.0], throttle = [1.0] }");
    assert!(
        e.contains("phase[4] \"upper_burn\".throttle.throttle")
            && e.contains("one throttle per value"),
        "{e}"
    );
    let e = err("throttle = { c0 = 1.0, values = [0.0], throttle = [1.0] }");
    assert!(
        e.contains("phase[4] \"upper_burn\".throttle.c0") && e.contains("not both"),
        "{e}"
    );
    let e = err("throttle = { variable = \"thrust_n\", c0 = 1.0 }");
    assert!(
        e.contains("phase[4] \"upper_burn\".throttle.variable") && e.contains("thrust_n"),
        "{e}"
    );
    let e = err("throttle = \"full\"");
    assert!(e.contains("a throttle: a number from 0 to 1"), "{e}");
    let e = err("throttle = 1.0\nengines = [3]");
    assert!(
        e.contains("phase[4] \"upper_burn\".engines[0]") && e.contains("no engine 3"),
        "{e}"
    );
}

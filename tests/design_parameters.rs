//! Design parameters and expressions: `[design]` numbers, expressions and
//! tables, expressions in numeric fields, their evaluation at each build (so
//! a design variable moves what depends on it), their errors, and the
//! solved file keeping them.

mod common;

use post_opt::nlp::paths::set_path;
use post_opt::problem::Problem;
use post_opt::state::Var;

/// VLS-alfa with the upper stage sized by design parameters: bulk density
/// from the mixture ratio, Isp from a 2-D table over mixture ratio and
/// chamber pressure, the dry mass from the seed's relations (Eqs. 11, 12).
fn sized() -> String {
    let text = std::fs::read_to_string(common::repo("problems/vls_alfa.toml")).unwrap();
    let text = text.replacen(
        "[planet]",
        r#"[design]
mixture_ratio = 1.8
chamber_pressure_pa = 6.0e6
bulk_density_kgpm3 = "(1 + mixture_ratio) / (mixture_ratio / 1141 + 1 / 789)"
isp_table_s = { axes = [{ variable = "mixture_ratio", values = [1.4, 1.8, 2.2] }, { variable = "chamber_pressure_pa", values = [4e6, 8e6] }], data = [[300.0, 304.0], [314.0, 318.0], [310.0, 312.0]] }

[planet]"#,
        1,
    );
    let text = text.replacen(
        "structure_mass_kg = 987.422",
        r#"structure_mass_kg = "350 * (propellant_mass_kg / bulk_density_kgpm3)^0.666 + 4.74 * (thrust_vac_n / 1000)^0.75 - 500""#,
        1,
    );
    let text = text.replacen("isp_vac_s = 315.0", r#"isp_vac_s = "isp_table_s""#, 1);
    assert_eq!(
        text.matches("isp_table_s").count(),
        2,
        "the edit lost its place"
    );
    text
}

fn design_value(p: &Problem, path: &str) -> f64 {
    p.design
        .iter()
        .find(|d| d.path == path)
        .unwrap_or_else(|| panic!("no {path} in {:?}", p.design))
        .value
}

/// Equal to 1e-13 relative (the expression crate adds in its own order).
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-13 * b.abs()
}

fn bulk_density(mr: f64) -> f64 {
    (1.0 + mr) / (mr / 1141.0 + 1.0 / 789.0)
}

fn dry_mass(mr: f64) -> f64 {
    350.0 * (6900.0 / bulk_density(mr)).powf(0.666) + 4.74 * (73532.7f64 / 1000.0).powf(0.75)
        - 500.0
}

#[test]
fn an_expression_field_equals_its_hand_computed_value() {
    let (p, _) = common::parse(&sized());
    let m = design_value(&p, "vehicle.stage3.structure_mass_kg");
    assert!(close(m, dry_mass(1.8)), "{m}");
    assert!((m - 899.44).abs() < 0.01, "{m}");
    // Built into the vehicle (stage 3 carries nothing; its payload rides with the structure).
    assert_eq!(p.vehicles[2].structure_mass_kg, m + 400.0);
    // A 2-D table: MR 1.8 is a breakpoint, 6 MPa halfway between 4 and 8.
    assert_eq!(design_value(&p, "design.isp_table_s"), 316.0);
    assert_eq!(p.vehicles[2].engines[0].isp_vac_s, 316.0);
}

#[test]
fn a_design_parameter_moves_the_dry_mass_and_the_isp_as_the_relations_say() {
    let (_, mut file) = common::parse(&sized());
    set_path(&mut file, "design.mixture_ratio", 2.0).unwrap();
    set_path(&mut file, "design.chamber_pressure_pa", 7.0e6).unwrap();
    let p = common::rebuild(&file);
    assert!(close(
        design_value(&p, "vehicle.stage3.structure_mass_kg"),
        dry_mass(2.0)
    ));
    // Bilinear: halfway between MR 1.8 and 2.2, 3/4 of the way to 8 MPa.
    let isp = 0.5 * (314.0 + 0.75 * 4.0) + 0.5 * (310.0 + 0.75 * 2.0);
    assert!((p.vehicles[2].engines[0].isp_vac_s - isp).abs() < 1e-12);
    // Denser propellant, smaller tanks, a lighter stage.
    assert!(dry_mass(2.0) < dry_mass(1.8));
}

#[test]
fn a_design_parameter_is_an_optimization_variable_whose_points_are_rebuilt() {
    let text = sized().replacen(
        "[optimize.objective]",
        "[[optimize.variable]]\npath = \"design.mixture_ratio\"\nlower = 1.5\nupper = 2.1\n\n[optimize.objective]",
        1,
    );
    let (_, file) = common::parse(&text);
    let nlp = post_opt::nlp::SimNlp::new("sized", &text, &file).unwrap();
    // The file's values: coast, three pitch coefficients, payload, mixture ratio.
    let x0 = [200.0, -0.9, 0.004, -0.25, 400.0, 1.8];
    let mut x1 = x0;
    x1[5] = 2.0;
    let p = nlp.problem_at(&x1).unwrap();
    assert!(close(
        design_value(&p, "vehicle.stage3.structure_mass_kg"),
        dry_mass(2.0)
    ));
    let p0 = nlp.problem_at(&x0).unwrap();
    assert!(close(
        design_value(&p0, "vehicle.stage3.structure_mass_kg"),
        dry_mass(1.8)
    ));
}

/// The injection speed against the mixture ratio, through the Isp table and
/// the dry-mass expression (a lighter, faster stage burns out at a time that
/// moves with both): central and forward differences agree, and a scan
/// shows no jump.
#[test]
fn the_event_states_are_smooth_through_an_expression() {
    let text = sized();
    let speed = |mr: f64| {
        let (_, mut file) = common::parse(&text);
        set_path(&mut file, "design.mixture_ratio", mr).unwrap();
        let run = common::fly(common::rebuild(&file), false);
        run.phase_end("stage3_burn_2")
            .unwrap()
            .get(Var::VelocityInertialNorm)
    };
    let (x, h) = (1.7, 1e-6);
    let (f0, fp, fm) = (speed(x), speed(x + h), speed(x - h));
    let central = (fp - fm) / (2.0 * h);
    let forward = (fp - f0) / h;
    assert!(central.abs() > 10.0, "derivative {central} m/s per unit MR");
    assert!(
        ((forward - central) / central).abs() < 1e-3,
        "forward {forward} vs central {central}"
    );
    // Within one table cell (1.4..1.8) the scan is smooth.
    let scan: Vec<f64> = (0..=20).map(|k| speed(1.5 + 0.01 * k as f64)).collect();
    let inc: Vec<f64> = scan.windows(2).map(|w| w[1] - w[0]).collect();
    let mean = inc.iter().sum::<f64>() / inc.len() as f64;
    for w in inc.windows(2) {
        assert!(
            (w[1] - w[0]).abs() < 0.05 * mean.abs(),
            "jump: increments {} then {} (mean {mean})",
            w[0],
            w[1]
        );
    }
}

fn error_of(text: &str) -> String {
    match post_opt::problem::build::parse_toml("bad.toml", text) {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_expressions_give_errors_naming_the_key() {
    let base = sized();
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "bulk_density_kgpm3)^0.666",
            "bulk_density_kgmp3)^0.666",
            &[
                "vehicle[2] \"stage3\".structure_mass_kg",
                "unknown name 'bulk_density_kgmp3'",
                "did you mean 'bulk_density_kgpm3'",
            ],
        ),
        (
            "mixture_ratio = 1.8",
            "mixture_ratio = \"bulk_density_kgpm3 / 500\"",
            &[
                "design.",
                "depends on itself",
                "design.mixture_ratio → design.bulk_density_kgpm3",
            ],
        ),
        (
            " - 500\"",
            " - -thrust_vac_n^2\"",
            &["structure_mass_kg", "minus sign", "-(x^2)"],
        ),
        (
            " - 500\"",
            " / (mixture_ratio - 1.8)\"",
            &[
                "structure_mass_kg",
                "evaluates to inf",
                "mixture_ratio = 1.8",
            ],
        ),
        (
            "azimuth_deg = 90.0",
            "azimuth_deg = \"90 +\"",
            &[
                "launch.azimuth_deg",
                "\"90 +\" is neither a number nor an expression",
            ],
        ),
        (
            "mixture_ratio = 1.8",
            "mixture_ratio = 2.5",
            &[
                "design.isp_table_s.axes[0].variable",
                "mixture_ratio = 2.5 lies outside the table's 1.4 … 2.2",
                "extrapolate",
            ],
        ),
        (
            "mixture_ratio = 1.8",
            "\"mixture ratio\" = 1.8",
            &["design.", "letters, digits and '_'"],
        ),
        (
            "mixture_ratio = 1.8",
            "mixture_ratio = 1.8\nsin = 2.0",
            &["design.sin", "function or constant"],
        ),
        (
            "isp_vac_s = 257.9",
            "isp_vac_s = \"{vehicle.stage9.engine[0].isp_vac_s}\"",
            &[
                "vehicle[0] \"stage1\".engine[0].isp_vac_s",
                "no vehicle is named 'stage9'",
            ],
        ),
        (
            " - 500\"",
            " - 1,000\"",
            &["structure_mass_kg", "no thousands separators"],
        ),
        (
            " - 500\"",
            " - sqr(250000)\"",
            &["unknown function 'sqr' (did you mean 'sqrt'?)"],
        ),
        (
            " - 500\"",
            " - 2(250)\"",
            &["a number stands before the parenthesis", "2*(...)"],
        ),
        (
            "mixture_ratio = 1.8",
            "mixture_ratio = 1.8\ng0 = 9.81",
            &["design.g0", "standard gravity"],
        ),
        (
            "mixture_ratio = 1.8",
            "mixture_ratio = 1.8\npropellant_mass_kg = 6000.0",
            &[
                "structure_mass_kg",
                "'propellant_mass_kg' is both a field of this vehicle and a design parameter",
                "{design.propellant_mass_kg}",
            ],
        ),
        (
            "{ variable = \"mixture_ratio\", values = [1.4",
            "{ variable = \"mach\", values = [1.4",
            &[
                "design.isp_table_s.axes[0].variable",
                "unknown name 'mach'",
                "axes are design parameters",
            ],
        ),
        (
            "data = [2.865,",
            "data = [\"2.8 + 0.065\",",
            &["aero.cd.data", "expected a number"],
        ),
    ];
    for (from, to, want) in cases {
        assert!(base.contains(from), "the case lost its place: {from}");
        let e = match post_opt::problem::build::parse_toml("bad.toml", &base.replacen(from, to, 1))
        {
            Ok(_) => panic!("accepted: {to}"),
            Err(e) => e.to_string(),
        };
        for w in *want {
            assert!(e.contains(w), "{to}: wanted '{w}' in: {e}");
        }
        assert!(e.starts_with("bad.toml:"), "no line: {e}");
    }
}

#[test]
fn a_variable_on_an_expression_is_refused_naming_it() {
    let text = sized().replacen("value = 200.0 }", "value = \"100 * 2\" }", 1);
    let (_, file) = common::parse(&text);
    let e = post_opt::nlp::SimNlp::check("bad.toml", &text, &file)
        .unwrap_err()
        .to_string();
    for w in [
        "optimize.variable[0].path",
        "'phase.coast.end[0].value' is the expression \"100 * 2\"",
        "design parameter",
    ] {
        assert!(e.contains(w), "wanted '{w}' in: {e}");
    }
}

#[test]
fn an_expression_where_no_path_reaches_says_so() {
    let text = sized().replacen(
        "reference_area_m2 = 0.785\ncarries = \"stage2\"",
        "reference_area_m2 = 0.785\ncarries = \"stage2\"\n\n[vehicle.aero]\ncy = \"0.1 * 2\"",
        1,
    );
    let e = error_of(&text);
    assert!(e.contains("aero.cy"), "{e}");
    assert!(e.contains("a problem path names"), "{e}");
}

#[test]
fn the_written_file_keeps_its_expressions_and_flies_the_same() {
    let text = sized();
    let (p, file) = common::parse(&text);
    let written = file.to_toml().unwrap();
    assert!(written.contains("isp_vac_s = \"isp_table_s\""), "{written}");
    assert!(written.contains("(propellant_mass_kg / bulk_density_kgpm3)^0.666"));
    let (q, _) = common::parse(&written);
    assert_eq!(p, q);
    let (a, b) = (common::fly(p, false), common::fly(q, false));
    let bits = |r: &post_opt::Run| -> Vec<u64> {
        r.final_state()
            .unwrap()
            .values
            .iter()
            .map(|v| v.to_bits())
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
}

#[test]
fn a_number_set_where_an_expression_stood_replaces_it() {
    let (_, mut file) = common::parse(&sized());
    set_path(&mut file, "vehicle.stage3.structure_mass_kg", 1000.0).unwrap();
    set_path(&mut file, "design.mixture_ratio", 2.0).unwrap();
    let p = common::rebuild(&file);
    assert_eq!(p.vehicles[2].structure_mass_kg, 1400.0);
    assert!(
        p.design
            .iter()
            .all(|d| d.path != "vehicle.stage3.structure_mass_kg")
    );
}

#[test]
fn simulate_json_reports_the_evaluated_values() {
    let dir = std::env::temp_dir().join(format!("post-opt-design-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("sized.toml");
    std::fs::write(&path, sized()).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_post-opt"))
        .args(["simulate", "--json"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let design = doc["design"].as_array().unwrap();
    let get = |p: &str| {
        design
            .iter()
            .find(|d| d["path"] == p)
            .unwrap_or_else(|| panic!("{p}"))
            .clone()
    };
    assert!(close(
        get("design.bulk_density_kgpm3")["value"].as_f64().unwrap(),
        bulk_density(1.8)
    ));
    let m = get("vehicle.stage3.structure_mass_kg");
    assert!(close(m["value"].as_f64().unwrap(), dry_mass(1.8)));
    assert!(m["expression"].as_str().unwrap().starts_with("350 * "));
    assert!(get("design.mixture_ratio")["expression"].is_null());
    std::fs::remove_dir_all(&dir).ok();
}

/// The guide's example with its upper stage's Isp a design table over
/// `boost` (0 … 1) and `boost` free up to 2: the faster burnout lies past
/// the table, each trial beyond it is a failed point, and the solve that
/// ends at the edge says which table and which value.
#[test]
fn a_solve_that_ends_against_a_design_tables_edge_names_it() {
    let text = std::fs::read_to_string(common::repo("docs/example.toml"))
        .unwrap()
        .replacen(
            "[planet]",
            "[design]\nboost = 0.5\nisp_upper_s = { axes = [{ variable = \"boost\", values = [0.0, 1.0] }], data = [340.0, 350.0] }\n\n[planet]",
            1,
        )
        .replacen(
            "thrust_vac_n = 250e3\nisp_vac_s = 340.0",
            "thrust_vac_n = 250e3\nisp_vac_s = \"isp_upper_s\"",
            1,
        )
        .replacen(
            "[[optimize.variable]]",
            "[[optimize.variable]]\npath = \"design.boost\"\nlower = 0.0\nupper = 2.0\ntypical = 0.1\n\n[[optimize.variable]]",
            1,
        );
    assert!(text.contains("isp_vac_s = \"isp_upper_s\""));
    let (_, file) = common::parse(&text);
    let nlp = post_opt::nlp::SimNlp::new("edge", &text, &file).unwrap();
    let sol = post_opt::optim::solve(&nlp, &nlp.settings, &mut |_| {});
    assert_ne!(
        sol.status,
        post_opt::optim::Status::Converged,
        "{}",
        sol.message
    );
    assert!(
        sol.message.contains("design.isp_upper_s")
            && sol.message.contains("lies outside the table's 0 … 1")
            && sol.message.contains("trial points could not be flown"),
        "{}",
        sol.message
    );
    assert!((sol.x[0] - 1.0).abs() < 1e-3, "boost {}", sol.x[0]);
}

//! Bad input is a typed error naming the file, line:column and key.

mod common;

use post_opt::problem::build::parse_toml;

fn error_of(edit: impl Fn(&str) -> String) -> String {
    let text = std::fs::read_to_string(common::repo("problems/shuttle_ascent.toml")).unwrap();
    let bad = edit(&text);
    assert_ne!(bad, text, "the edit must change the file");
    match parse_toml("shuttle.toml", &bad) {
        Ok(_) => panic!("accepted a bad file"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn unknown_state_variable_is_located_with_a_suggestion() {
    let e = error_of(|t| {
        t.replacen(
            "variable = \"time_since_phase_s\", c1 = -0.45585362",
            "variable = \"time_since_fase_s\", c1 = -0.45585362",
            1,
        )
    });
    assert!(
        e.starts_with("shuttle.toml:117:31: phase[2] \"pitch_over_2\".steering.pitch.variable:"),
        "{e}"
    );
    assert!(e.contains("did you mean 'time_since_phase_s'"), "{e}");
}

#[test]
fn out_of_range_values_name_their_key() {
    let e = error_of(|t| t.replacen("step_s = 10.0", "step_s = -10.0", 1));
    assert!(
        e.starts_with(
            "shuttle.toml:138:10: phase[6] \"first_stage_burn\".step_s: must be positive"
        ),
        "{e}"
    );
    let e = error_of(|t| t.replacen("throttle = 1.0", "throttle = 1.5", 1));
    assert!(
        e.contains("phase[0] \"liftoff\".throttle: must be within [0, 1]"),
        "{e}"
    );
}

#[test]
fn unknown_keys_and_vehicles_are_rejected() {
    let e = error_of(|t| t.replacen("isp_vac_s = 439.0", "isp_vac = 439.0", 1));
    assert!(
        e.starts_with(
            "shuttle.toml:30:1: vehicle[0] \"first_stage\".engine[0].isp_vac: unknown key (did you mean 'isp_vac_s'?); this table takes thrust_vac_n, isp_vac_s,"
        ),
        "{e}"
    );
    let e = error_of(|t| t.replacen("vehicle = \"second_stage\"", "vehicle = \"second_stag\"", 1));
    assert!(
        e.contains("no [[vehicle]] is named 'second_stag' (did you mean 'second_stage'?)"),
        "{e}"
    );
}

#[test]
fn steering_cannot_depend_on_what_it_decides() {
    let e = error_of(|t| {
        t.replacen(
            "variable = \"time_since_phase_s\", c1 = -0.45585362",
            "variable = \"alpha_deg\", c1 = -0.45585362",
            1,
        )
    });
    assert!(e.contains("'alpha_deg' cannot be used for steering"), "{e}");
}

#[test]
fn table_shape_must_match_its_axes() {
    let e = error_of(|t| {
        t.replacen(
            "[0.18, 0.18, 0.2, 0.251, 0.495,",
            "[0.18, 0.2, 0.251, 0.495,",
            1,
        )
    });
    assert!(
        e.contains("vehicle[0] \"first_stage\".aero.cd.data: expected 12 entries"),
        "{e}"
    );
}

#[test]
fn phases_need_an_end() {
    let e = error_of(|t| t.replacen("end = { variable = \"time_s\", value = 25 }\n", "\n", 1));
    assert!(
        e.contains("phase 'pitch_over_1' needs an end condition"),
        "{e}"
    );
}

#[test]
fn missing_file_is_an_io_error() {
    let e = post_opt::Problem::from_path(std::path::Path::new("no/such/file.toml")).unwrap_err();
    assert!(e.to_string().starts_with("no/such/file.toml:"), "{e}");
}

#[test]
fn stacks_name_a_vehicle_that_exists_and_never_carry_themselves() {
    let e = error_of(|t| {
        t.replacen(
            "name = \"first_stage\"\n",
            "name = \"first_stage\"\ncarries = \"second_stag\"\n",
            1,
        )
    });
    assert!(
        e.contains("vehicle[0] \"first_stage\".carries")
            && e.contains("no vehicle is named 'second_stag'"),
        "{e}"
    );
    let e = error_of(|t| {
        t.replacen(
            "name = \"first_stage\"\n",
            "name = \"first_stage\"\ncarries = \"second_stage\"\n",
            1,
        )
        .replacen(
            "name = \"second_stage\"\n",
            "name = \"second_stage\"\ncarries = \"first_stage\"\n",
            1,
        )
    });
    assert!(e.contains("ends up carrying itself"), "{e}");
    let e = error_of(|t| {
        t.replacen(
            "name = \"first_stage\"\n",
            "name = \"first_stage\"\npayload_mass_kg = -1.0\n",
            1,
        )
    });
    assert!(
        e.contains("vehicle[0] \"first_stage\".payload_mass_kg"),
        "{e}"
    );
}

/// A file with its tables but no phase.
const NO_PHASE: &str = "[launch]\nlatitude_deg = 0\nlongitude_deg = 0\nazimuth_deg = 0\n\
                        [[vehicle]]\nname = \"a\"\nstructure_mass_kg = 1\npropellant_mass_kg = 0\n";

#[test]
fn a_file_level_error_names_the_table_and_a_place() {
    // Once `FILE:?: : needs at least one [[phase]]`: neither "?" nor an
    // empty key.
    let e = parse_toml("f.toml", &format!("phase = []\n{NO_PHASE}"))
        .unwrap_err()
        .to_string();
    assert_eq!(e, "f.toml:1:9: phase: needs at least one [[phase]]");
    // Absent altogether: the key, at the start of the file.
    let e = parse_toml("f.toml", NO_PHASE).unwrap_err().to_string();
    assert_eq!(e, "f.toml:1:1: phase: required, but not given");
    // A key missing from a table: the table's place.
    let e = parse_toml("f.toml", &NO_PHASE.replace("name = \"a\"\n", ""))
        .unwrap_err()
        .to_string();
    assert_eq!(e, "f.toml:5:1: vehicle[0].name: required, but not given");
}

#[test]
fn a_sweep_error_names_the_argument_without_a_place() {
    // A sweep is an argument, not a file: no line (once `--sweep:?:`).
    let e = post_opt::batch::Cases::from_sweeps(&["launch.azimuth_deg=80:100".into()])
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "--sweep: launch.azimuth_deg=80:100: expected PATH=START:STOP:COUNT, e.g. launch.azimuth_deg=80:100:11"
    );
}

#[test]
fn a_ragged_cases_row_names_the_column_count_the_file_and_the_line() {
    let parse = |text: &str| {
        post_opt::batch::Cases::parse_csv("c.csv", text)
            .unwrap_err()
            .to_string()
    };
    // Short: the column left without a value, at the row's end.
    assert_eq!(
        parse("# sweep\na, b, c\n1, 2, 3\n4, 5\n"),
        "c.csv:4:5: c: row 2 has 2 cells, but the header names 3 columns: no value for this column"
    );
    // Long: no column's key applies; the first cell past the last column.
    assert_eq!(
        parse("a,b\n1,2,3\n"),
        "c.csv:2:5: row 1 has 3 cells, but the header names 2 columns: the cells past the last column belong to none"
    );
    // A cell that is no number: its own line and column, its column's key.
    assert_eq!(
        parse("a, b\n1, 2\n3,  x\n"),
        "c.csv:3:5: b: row 2, column 2: 'x' is not a finite number"
    );
}

#[test]
fn a_cases_value_the_problem_refuses_is_located_at_its_cell() {
    use post_opt::batch::{Batch, Cases};
    let src = post_opt::nlp::Source::read(&common::repo("problems/shuttle_ascent.toml")).unwrap();
    let batch = |csv: &str| {
        let cases = Cases::parse_csv("c.csv", csv).unwrap();
        Batch::new(&src, cases, None, false)
            .err()
            .unwrap()
            .to_string()
    };
    // Once `c.csv:1:2: ...: column 2 names no problem path` for a value.
    assert_eq!(
        batch(
            "# max_iterations must be whole\nlaunch.azimuth_deg, optimize.max_iterations\n90, 1.5\n"
        ),
        "c.csv:3:5: optimize.max_iterations: the first case's value is refused: max_iterations must be a whole number >= 1, not 1.5"
    );
    // A path that names nothing: its header cell.
    let e = batch("launch.azimuth_deg, launch.azimut\n90, 1\n");
    assert!(
        e.starts_with("c.csv:1:21: launch.azimut: column 2 names no problem path:"),
        "{e}"
    );
}

#[test]
fn an_end_condition_names_its_own_field() {
    let e = error_of(|t| {
        t.replacen(
            "end = { variable = \"time_s\", value = 25 }",
            "end = { variable = \"time_s\", valu = 25 }",
            1,
        )
    });
    assert!(
        e.starts_with(
            "shuttle.toml:113:30: phase[1] \"pitch_over_1\".end.valu: unknown key (did you mean 'value'?)"
        ),
        "{e}"
    );
    let e = error_of(|t| {
        t.replacen(
            "end = { variable = \"time_s\", value = 25 }",
            "end = [{ variable = \"time_s\", value = \"x\" }]",
            1,
        )
    });
    assert!(
        e.contains(
            "phase[1] \"pitch_over_1\".end[0].value: expected a number, found the string \"x\""
        ),
        "{e}"
    );
}

/// A planet radius is refused under the key the file gave it with, and
/// past 1e12 m: the fuzzer's 1e300 flew to "completed" at an infinite
/// altitude (its squares overflow).
#[test]
fn planet_radii_are_bounded_and_named_as_written() {
    let text =
        std::fs::read_to_string(common::repo("problems/mitre_vertical_ascent.toml")).unwrap();
    let with = |r: &str| {
        let bad = text.replacen("radius_m = 6378137.0", &format!("radius_m = {r}"), 1);
        assert_ne!(bad, text);
        match parse_toml("mitre.toml", &bad) {
            Ok(_) => panic!("accepted radius_m = {r}"),
            Err(e) => e.to_string(),
        }
    };
    let e = with("1e300");
    assert_eq!(
        e,
        "mitre.toml:12:12: planet.radius_m: must be at most 1e12 m (got 1e300)"
    );
    let e = with("-1.0");
    assert!(
        e.starts_with("mitre.toml:12:12: planet.radius_m: must be positive"),
        "{e}"
    );
    // A "flat Earth" of a thousand Earth radii is still flown.
    let ok = text.replacen("radius_m = 6378137.0", "radius_m = 6.378e9", 1);
    parse_toml("mitre.toml", &ok).unwrap_or_else(|e| panic!("{e}"));
}

/// Masses each finite whose sum is not are refused at the vehicle: the
/// fuzzer's VLS with two masses at 1.8e308 "hit the ground" with an
/// infinite mass.
#[test]
fn a_vehicle_whose_masses_add_up_past_the_largest_number_is_refused() {
    let text = std::fs::read_to_string(common::repo("problems/vls.toml")).unwrap();
    let bad = text
        .replacen(
            "propellant_mass_kg = 28900.0",
            "propellant_mass_kg = 1.7976931348623157e308",
            1,
        )
        .replacen(
            "structure_mass_kg = 170.0",
            "structure_mass_kg = 1.7976931348623157e308",
            1,
        );
    let e = match parse_toml("vls.toml", &bad) {
        Ok(_) => panic!("accepted an infinite stack"),
        Err(e) => e.to_string(),
    };
    assert!(
        e.starts_with("vls.toml:22:1: vehicle[0] \"stage1\": its structure, payload, propellant"),
        "{e}"
    );
}

/// `[optimize]` numbers: a count below zero and zero are told apart, and a
/// tolerance or scale that is not a number says so.
#[test]
fn optimize_settings_say_what_is_wrong_with_the_number() {
    let text = std::fs::read_to_string(common::repo("problems/shuttle_ascent.toml")).unwrap();
    let err = |from: &str, to: &str| {
        let bad = text.replacen(from, to, 1);
        assert_ne!(bad, text);
        let file = common::parse(&bad).1;
        match post_opt::nlp::SimNlp::new("shuttle.toml", &bad, &file) {
            Ok(_) => panic!("accepted {to}"),
            Err(e) => e.to_string(),
        }
    };
    let e = err("max_iterations = 300", "max_iterations = -5");
    assert!(
        e.contains("optimize.max_iterations: expected a whole number, not negative"),
        "{e}"
    );
    let e = err("max_iterations = 300", "max_iterations = 0");
    assert!(e.contains("max_iterations must be at least 1"), "{e}");
    let e = err("tolerance = 0.5", "tolerance = nan");
    assert!(
        e.contains("optimize.constraint[0].tolerance: must be a positive number, not nan"),
        "{e}"
    );
    let e = err("tolerance = 0.5", "tolerance = -0.5");
    assert!(e.contains("tolerance: must be positive, not -0.5"), "{e}");
    let e = err(
        "scale = 1.0                 #",
        "scale = 0.0                 #",
    );
    assert!(
        e.contains("optimize.objective.scale: must be positive, not 0"),
        "{e}"
    );
    let e = err("optimality_tolerance = 0.1", "optimality_tolerance = nan");
    assert!(
        e.contains("optimality_tolerance must be a positive number, not nan"),
        "{e}"
    );
}

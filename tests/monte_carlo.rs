//! Monte Carlo runs (`batch --monte-carlo N --dispersions DISP.toml`):
//! statistics against a case whose answer is known, samples and statistics
//! independent of threads, shards and resuming, bad input named by its key,
//! the scale factors (density changes the flight as it should, and left at
//! 1 they change nothing), and the solve mode.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use post_opt::state::Var;
use serde_json::Value;

fn post_opt() -> Command {
    Command::new(env!("CARGO_BIN_EXE_post-opt"))
}

fn dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("post-opt-mc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A new file of the test's folder (removed if there).
fn tmp(name: &str) -> PathBuf {
    let p = dir().join(name);
    let _ = std::fs::remove_file(&p);
    p
}

/// A file of the test's folder as it is (not removed).
fn at(name: &str) -> PathBuf {
    dir().join(name)
}

fn write(name: &str, text: &str) -> PathBuf {
    let p = tmp(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The MITRE vertical ascent, ended at burnout: v_bo = Isp g0 (ln(m0/mf)
/// − g mp/T), linear in the specific impulse.
fn vertical_ascent(tag: &str) -> PathBuf {
    let text = std::fs::read_to_string(common::repo("problems/mitre_vertical_ascent.toml"))
        .unwrap()
        .replace(
            r#"end = { variable = "time_s", value = 240.0 }"#,
            r#"end = { variable = "propellant_mass_kg", value = 0.0 }"#,
        );
    write(&format!("vertical_{tag}.toml"), &text)
}

const ISP_DISP: &str = r#"
[[dispersion]]
path = "vehicle.rocket.engine[0].isp_vac_s"
distribution = "normal"
sigma_relative = 0.01

[[dispersion]]
path = "vehicle.rocket.structure_mass_kg"
distribution = "truncated_normal"
sigma = 0.0
"#;

fn batch(problem: &Path, args: &[&str]) -> Output {
    let o = post_opt()
        .arg("batch")
        .arg(problem)
        .args(args)
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn summary(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn output<'a>(s: &'a Value, key: &str) -> &'a Value {
    s["outputs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["key"] == key)
        .unwrap_or_else(|| panic!("no output {key} in {s}"))
}

/// The lines without their wall times.
fn stripped(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| {
            let mut v: Value = serde_json::from_str(l).unwrap();
            v.as_object_mut().unwrap().remove("wall_time_s");
            v.to_string()
        })
        .collect()
}

#[test]
fn burnout_speed_linear_in_a_normal_isp_has_the_mean_sigma_and_percentiles_it_must() {
    let problem = vertical_ascent("isp");
    let disp = write("isp.toml", ISP_DISP);
    let out = tmp("isp.jsonl");
    batch(
        &problem,
        &[
            "--monte-carlo",
            "2000",
            "--dispersions",
            disp.to_str().unwrap(),
            "--seed",
            "11",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    let s = summary(&at("isp.summary.json"));
    assert_eq!(s["samples"], 2000);
    assert_eq!(s["succeeded"], 2000);
    assert_eq!(s["statuses"]["completed"], 2000);
    let (g0, g) = (9.80665, 9.80665);
    let (m0, mf, mp, thrust) = (300_000.0f64, 50_000.0f64, 250_000.0, 3.0e6);
    let slope = g0 * ((m0 / mf).ln() - g * mp / thrust);
    let v = output(&s, "final.velocity_inertial_norm_mps");
    let isp = output(&s, "vehicle.rocket.engine[0].isp_vac_s");
    let f = |o: &Value, k: &str| o[k].as_f64().unwrap();
    let (mean, sigma) = (300.0 * slope, 3.0 * slope);
    assert!(
        (f(v, "mean") / mean - 1.0).abs() < 0.03 * sigma / mean,
        "{v}"
    );
    assert!(
        (f(v, "sigma") / sigma - 1.0).abs() < 0.03,
        "{v} against {sigma}"
    );
    // The speed is the Isp times the slope, sample by sample: so are its
    // statistics (to the integration's millimetres per second).
    for k in ["mean", "min", "max", "p0_135", "p50", "p99_865"] {
        let want = f(isp, k) * slope;
        assert!(
            (f(v, k) - want).abs() < 0.01,
            "{k}: {} against {want}",
            f(v, k)
        );
    }
    assert!((f(v, "sigma") - f(isp, "sigma") * slope).abs() < 1e-3);
    assert!(f(v, "p0_135") < f(v, "p50") && f(v, "p50") < f(v, "p99_865"));
    assert!((f(v, "p99_865") - f(v, "p0_135") - 6.0 * sigma).abs() < 0.2 * 6.0 * sigma);
    // σ = 0 draws the nominal itself.
    let m = output(&s, "vehicle.rocket.structure_mass_kg");
    assert_eq!((f(m, "min"), f(m, "max")), (50_000.0, 50_000.0));
}

#[test]
fn samples_and_statistics_do_not_depend_on_threads_shards_or_resuming() {
    let problem = vertical_ascent("det");
    let disp = write("det.toml", &format!("seed = 5\n{ISP_DISP}"));
    let d = disp.to_str().unwrap();
    let run = |name: &str, extra: &[&str]| {
        let out = if extra.contains(&"--resume") {
            at(name)
        } else {
            tmp(name)
        };
        let mut args = vec!["--monte-carlo", "120", "--dispersions", d, "--out"];
        args.push(out.to_str().unwrap());
        args.extend_from_slice(extra);
        batch(&problem, &args);
        out
    };
    let one = run("j1.jsonl", &["--jobs", "1"]);
    let two = run("j2.jsonl", &["--jobs", "2"]);
    assert_eq!(stripped(&one), stripped(&two));
    let s1 = std::fs::read(at("j1.summary.json")).unwrap();
    assert_eq!(s1, std::fs::read(at("j2.summary.json")).unwrap());
    // Shards, merged.
    let a = run("sh1.jsonl", &["--shard", "1/3", "--jobs", "2"]);
    let b = run("sh2.jsonl", &["--shard", "2/3", "--jobs", "1"]);
    let c = run("sh3.jsonl", &["--shard", "3/3", "--jobs", "2"]);
    let merged = tmp("merged.jsonl");
    let o = post_opt()
        .arg("merge")
        .args([&a, &b, &c])
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(stripped(&merged), stripped(&one));
    assert_eq!(std::fs::read(at("merged.summary.json")).unwrap(), s1);
    // Interrupted (half the lines and a torn one), then resumed.
    let text = std::fs::read_to_string(&one).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let cut = tmp("cut.jsonl");
    std::fs::write(
        &cut,
        format!("{}\n{}", lines[..60].join("\n"), &lines[60][..40]),
    )
    .unwrap();
    run("cut.jsonl", &["--resume", "--jobs", "2"]);
    assert_eq!(stripped(&cut), stripped(&one));
    assert_eq!(std::fs::read(at("cut.summary.json")).unwrap(), s1);
    // Another seed, other samples.
    let other = run("seed.jsonl", &["--seed", "6"]);
    assert_ne!(stripped(&other)[0], stripped(&one)[0]);
}

/// The stderr of a Monte Carlo batch that must refuse its input (exit 2).
fn refused(disp: &str, args: &[&str]) -> String {
    let d = write("bad.toml", disp);
    let o = post_opt()
        .arg("batch")
        .arg(vertical_ascent("bad"))
        .arg("--dispersions")
        .arg(&d)
        .args(args)
        .arg("--quiet")
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
    e
}

#[test]
fn bad_input_is_refused_naming_its_key() {
    let one = |fields: &str| {
        format!("[[dispersion]]\npath = \"vehicle.rocket.engine[0].isp_vac_s\"\n{fields}\n")
    };
    let n = ["--monte-carlo", "10"];
    let e = refused(&one("distribution = \"normal\"\nsigma = -1.0"), &n);
    assert!(
        e.contains("bad.toml:4:9: dispersion[0].sigma: must be zero or positive"),
        "{e}"
    );
    let e = refused(&one("distribution = \"lognormal\"\nsigma = 1.0"), &n);
    assert!(
        e.contains("dispersion[0].distribution") && e.contains("lognormal"),
        "{e}"
    );
    let e = refused(&one("distribution = \"uniform\"\nsigma = 1.0"), &n);
    assert!(
        e.contains("dispersion[0].sigma: a uniform distribution takes"),
        "{e}"
    );
    let e = refused(
        "[[dispersion]]\npath = \"optimize.max_iterations\"\ndistribution = \"normal\"\nsigma = 1.0\n",
        &n,
    );
    assert!(
        e.contains("dispersion[0].path: 'optimize.max_iterations' cannot be dispersed"),
        "{e}"
    );
    let e = refused(
        "[[dispersion]]\npath = \"vehicle.rocket.thrust_vac_n\"\ndistribution = \"normal\"\nsigma = 1.0\n",
        &n,
    );
    assert!(
        e.contains("dispersion[0].path") && e.contains("engine[i].thrust_vac_n"),
        "{e}"
    );
    let good = one("distribution = \"normal\"\nsigma = 1.0");
    let e = refused(&good, &["--monte-carlo", "0"]);
    assert!(e.contains("--monte-carlo 0"), "{e}");
    let e = refused(&good, &["--monte-carlo", "10", "--seed", "1.5"]);
    assert!(e.contains("--seed"), "{e}");
    let e = refused(&format!("seed = 1.5\n{good}"), &n);
    assert!(e.contains("bad.toml:1:8: seed"), "{e}");
    let e = refused(&good, &[]);
    assert!(e.contains("--dispersions needs --monte-carlo"), "{e}");
}

fn shuttle_file() -> (String, post_opt::problem::file::ProblemFile) {
    let text = std::fs::read_to_string(common::repo("problems/shuttle_ascent.toml")).unwrap();
    let file = common::parse(&text).1;
    (text, file)
}

#[test]
fn a_denser_atmosphere_costs_drag_and_its_density_is_scaled_exactly() {
    let (_, base) = shuttle_file();
    let mut dense = base.clone();
    post_opt::nlp::set_path(&mut dense, "atmosphere.density_scale", 1.2).unwrap();
    let p0 = common::rebuild(&base);
    let p1 = common::rebuild(&dense);
    for z in [0.0, 11_000.0, 50_000.0, 95_000.0] {
        let (a, b) = (p0.atmosphere.at(z), p1.atmosphere.at(z));
        assert_eq!(b.density_kgpm3, a.density_kgpm3 * 1.2, "{z}");
        assert_eq!(b.pressure_pa, a.pressure_pa);
    }
    let (r0, r1) = (common::fly(p0, false), common::fly(p1, false));
    let drag = |r: &post_opt::Run| r.delta_v_budget().unwrap().1[1];
    let ratio = drag(&r1) / drag(&r0);
    assert!(ratio > 1.1 && ratio < 1.3, "drag loss ×{ratio}");
    let v = |r: &post_opt::Run| r.final_state().unwrap().get(Var::VelocityInertialNorm);
    assert!(v(&r1) < v(&r0));
    // The drag coefficient's factor acts alike.
    let mut draggy = base.clone();
    post_opt::nlp::set_path(&mut draggy, "vehicle.first_stage.cd_scale", 1.2).unwrap();
    let r2 = common::fly(common::rebuild(&draggy), false);
    assert!(drag(&r2) > drag(&r0) * 1.1);
}

#[test]
fn scale_factors_at_one_change_nothing_and_are_not_written_back() {
    let (text, base) = shuttle_file();
    let run = common::fly(common::rebuild(&base), false);
    let explicit = text
        .replacen(
            "[atmosphere]\n",
            "[atmosphere]\ndensity_scale = 1.0\nwind_scale = 1.0\n",
            1,
        )
        .replacen(
            "name = \"first_stage\"\n",
            "name = \"first_stage\"\ncd_scale = 1.0\ncl_scale = 1.0\ncy_scale = 1.0\n",
            1,
        );
    assert_ne!(explicit, text);
    let (p, f) = common::parse(&explicit);
    // Debug prints every f64 to its bits (and NaN equal to NaN, as == does not).
    let flown = common::fly(p, false);
    assert!(
        format!("{flown:?}") == format!("{run:?}"),
        "not bit for bit"
    );
    let written = toml::to_string(&f).unwrap();
    assert!(!written.contains("_scale"), "{written}");
    // A factor of a coefficient the vehicle does not give is refused.
    let wrong = text.replacen(
        "name = \"first_stage\"\n",
        "name = \"first_stage\"\nca_scale = 1.1\n",
        1,
    );
    let e = post_opt::problem::build::parse_toml("s.toml", &wrong)
        .unwrap_err()
        .to_string();
    assert!(e.contains("vehicle[0] \"first_stage\".ca_scale"), "{e}");
}

#[test]
fn solve_mode_reoptimizes_each_sample_from_the_nominal() {
    let disp = write(
        "solve.toml",
        "[[dispersion]]\npath = \"vehicle.second_stage.engine[0].isp_vac_s\"\ndistribution = \"uniform\"\nhalf_width = 2.0\n",
    );
    let out = tmp("solve.jsonl");
    batch(
        &common::repo("problems/shuttle_ascent.toml"),
        &[
            "--monte-carlo",
            "3",
            "--dispersions",
            disp.to_str().unwrap(),
            "--mode",
            "solve",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    let s = summary(&at("solve.summary.json"));
    assert_eq!(s["mode"], "solve");
    assert_eq!(s["statuses"]["converged"], 3, "{s}");
    let text = std::fs::read_to_string(&out).unwrap();
    for l in text.lines() {
        let v: Value = serde_json::from_str(l).unwrap();
        // Each starts at the nominal optimum, not the file's rates.
        assert_ne!(v["variables"][0]["initial"], -0.40295911, "{l}");
        let isp = v["inputs"]["vehicle.second_stage.engine[0].isp_vac_s"]
            .as_f64()
            .unwrap();
        let speed = v["objective"].as_f64().unwrap();
        // About 17 m/s of burnout speed per second of Isp.
        assert!(
            (speed - 7883.3 - 17.0 * (isp - 459.0)).abs() < 15.0,
            "{isp} {speed}"
        );
    }
}

#[test]
fn a_monte_carlo_output_plots_a_histogram_a_scatter_and_the_impact_points() {
    let disp = write(
        "plot.toml",
        "[[dispersion]]\npath = \"atmosphere.density_scale\"\ndistribution = \"normal\"\nsigma = 0.05\n",
    );
    let out = tmp("plot.jsonl");
    batch(
        &common::repo("problems/shuttle_ascent.toml"),
        &[
            "--monte-carlo",
            "50",
            "--dispersions",
            disp.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
    );
    let figs = dir().join("figs");
    let o = post_opt()
        .args([
            "plot",
            out.to_str().unwrap(),
            "--out",
            figs.to_str().unwrap(),
        ])
        .args(["--x", "atmosphere.density_scale", "--format", "svg"])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{e}");
    for f in [
        "mc_histogram_objective.svg",
        "mc_scatter_atmosphere_density_scale_objective.svg",
        "mc_impact_staging_coast.svg",
    ] {
        let svg = std::fs::read_to_string(figs.join(f)).unwrap_or_else(|_| panic!("{f}: {e}"));
        assert!(svg.contains("<svg"), "{f}");
    }
    let impact = std::fs::read_to_string(figs.join("mc_impact_staging_coast.svg")).unwrap();
    assert!(impact.contains("3-sigma ellipse"));
    let o = post_opt()
        .args([
            "plot",
            out.to_str().unwrap(),
            "--out",
            figs.to_str().unwrap(),
            "--y",
            "nothing",
        ])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// A dispersed optimization variable (the shuttle's first pitch rate):
/// flown open-loop, its samples are summarized like any input; a solve
/// would choose its value, so `--mode solve` refuses it; an output no
/// sample has is said, with the closest one.
#[test]
fn a_dispersed_variable_is_summarized_open_loop_and_refused_by_a_solve() {
    let disp = write(
        "var.toml",
        "outputs = [\"phase.pitch_over_1.steering.pitch.c1\", \"final.altitud_m\"]\n\n[[dispersion]]\npath = \"phase.pitch_over_1.steering.pitch.c1\"\ndistribution = \"normal\"\nsigma = 0.01\n",
    );
    let shuttle = common::repo("problems/shuttle_ascent.toml");
    let out = tmp("var.jsonl");
    let o = post_opt()
        .arg("batch")
        .arg(&shuttle)
        .args(["--monte-carlo", "12", "--dispersions"])
        .arg(&disp)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let s = summary(&post_opt::batch::summary_path(&out));
    let c1 = output(&s, "phase.pitch_over_1.steering.pitch.c1");
    assert_eq!(c1["count"], 12, "{c1}");
    let sigma = c1["sigma"].as_f64().unwrap();
    assert!(sigma > 0.004 && sigma < 0.02, "{sigma}");
    assert!(
        err.contains(
            "warning: no sample has an output 'final.altitud_m' (did you mean 'final.altitude_m'?)"
        ),
        "{err}"
    );
    assert!(!err.contains("iterations per case"), "{err}");

    let o = post_opt()
        .arg("batch")
        .arg(&shuttle)
        .args(["--monte-carlo", "3", "--mode", "solve", "--dispersions"])
        .arg(&disp)
        .arg("--out")
        .arg(tmp("var_solve.jsonl"))
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("var.toml:4:8: dispersion[0].path: 'phase.pitch_over_1.steering.pitch.c1' is an optimization variable"),
        "{e}"
    );
}

/// Open-loop samples of a sized problem whose objective is a path: each
/// sample's objective is its own dispersed value, not the nominal's.
#[test]
fn an_objective_on_a_path_is_the_samples_own() {
    let text = std::fs::read_to_string(common::repo("problems/vls_alfa_l75_study.toml")).unwrap();
    let objective = "path = \"vehicle.stage3.payload_mass_kg\"    #";
    assert!(text.contains(objective));
    let text = text.replacen(
        objective,
        "path = \"vehicle.stage3.structure_mass_kg\" #",
        1,
    );
    let problem = write("sized.toml", &text);
    let disp = write(
        "sized_disp.toml",
        "[[dispersion]]\npath = \"design.tank_constant\"\ndistribution = \"normal\"\nsigma = 10.0\n",
    );
    let out = tmp("sized.jsonl");
    batch(
        &problem,
        &[
            "--monte-carlo",
            "6",
            "--dispersions",
            disp.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
    );
    let lines: Vec<Value> = std::fs::read_to_string(&out)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let objectives: Vec<f64> = lines
        .iter()
        .map(|l| l["objective"].as_f64().unwrap())
        .collect();
    let spread = objectives.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - objectives.iter().cloned().fold(f64::INFINITY, f64::min);
    // The tank term is 3.66 × C: σ 10 in C is about 37 kg of dry mass.
    assert!(spread > 5.0, "{objectives:?}");
}

#[test]
fn mode_and_bad_scale_factors_are_refused() {
    let o = post_opt()
        .arg("batch")
        .arg(common::repo("problems/gravity_turn.toml"))
        .args([
            "--sweep",
            "launch.latitude_deg=28.4:28.5:2",
            "--mode",
            "simulate",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--mode"));
    let shuttle = std::fs::read_to_string(common::repo("problems/shuttle_ascent.toml")).unwrap();
    let bad = |edit: &str, want: &str| {
        let text = shuttle.replacen(
            "name = \"first_stage\"",
            &format!("name = \"first_stage\"\n{edit}"),
            1,
        );
        let e = post_opt::problem::build::parse_toml("s.toml", &text)
            .unwrap_err()
            .to_string();
        assert!(e.contains(want), "{edit}: {e}");
    };
    bad(
        "cd_scale = -0.1",
        "vehicle[0] \"first_stage\".cd_scale: must be zero or positive",
    );
    let none = shuttle.replacen(
        "model = \"us1962\"",
        "model = \"none\"\ndensity_scale = 1.1",
        1,
    );
    assert_ne!(none, shuttle);
    let e = post_opt::problem::build::parse_toml("s.toml", &none)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("atmosphere.density_scale: model = \"none\" has no density"),
        "{e}"
    );
}

/// The shuttle launched from 175.5642° E drops its first stage on the
/// antimeridian: the impact longitudes (about ±180°) are one spread of
/// some 0.05°, not two clusters 360° apart with σ ≈ 180°; the plot's
/// ellipse is drawn around them.
#[test]
fn impact_longitudes_across_the_antimeridian_are_one_spread() {
    let (text, _) = shuttle_file();
    let problem = write(
        "antimeridian.toml",
        &text.replace("longitude_deg = 279.4", "longitude_deg = 175.5642"),
    );
    let disp = write(
        "antimeridian_disp.toml",
        "[[dispersion]]\npath = \"atmosphere.density_scale\"\ndistribution = \"normal\"\nsigma = 0.05\n\n[[dispersion]]\npath = \"launch.azimuth_deg\"\ndistribution = \"normal\"\nsigma = 0.5\n",
    );
    let out = tmp("antimeridian.jsonl");
    batch(
        &problem,
        &[
            "--monte-carlo",
            "40",
            "--dispersions",
            disp.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
    );
    let raw: Vec<f64> = std::fs::read_to_string(&out)
        .unwrap()
        .lines()
        .map(|l| {
            let v: Value = serde_json::from_str(l).unwrap();
            let ends = v["phase_ends"].as_array().unwrap().clone();
            let p = ends.iter().find(|p| p["name"] == "staging_coast").unwrap();
            p["end"]["impact_longitude_deg"].as_f64().unwrap()
        })
        .collect();
    // The samples do fall on both sides.
    assert!(raw.iter().any(|&x| x > 179.0) && raw.iter().any(|&x| x < -179.0));
    let s = summary(&at("antimeridian.summary.json"));
    let o = output(&s, "phase.staging_coast.impact_longitude_deg");
    let (mean, sigma, min, max) = (
        o["mean"].as_f64().unwrap(),
        o["sigma"].as_f64().unwrap(),
        o["min"].as_f64().unwrap(),
        o["max"].as_f64().unwrap(),
    );
    let east_of_180 = |x: f64| (x + 180.0).rem_euclid(360.0) - 180.0;
    assert!(east_of_180(mean - 180.0).abs() < 0.05, "{o}");
    assert!(sigma > 0.01 && sigma < 0.2, "{o}");
    assert!(max - min < 0.5 && min <= mean && mean <= max, "{o}");
    // σ by hand, the values taken about the first sample.
    let un: Vec<f64> = raw
        .iter()
        .map(|&x| raw[0] + east_of_180(x - raw[0]))
        .collect();
    let m = un.iter().sum::<f64>() / un.len() as f64;
    let sd = (un.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (un.len() - 1) as f64).sqrt();
    assert!(
        (m - mean).abs() < 1e-9 && (sd - sigma).abs() < 1e-9,
        "{m} {sd} {o}"
    );
}

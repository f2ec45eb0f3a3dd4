//! Figures: `post-opt plot`, and `--plot` on simulate, solve, compare and
//! batch. Checks the files are there, well formed, carry the axes, units and
//! phase labels, and that the PNGs hold drawn curves (not a blank canvas).

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn post_opt() -> Command {
    Command::new(env!("CARGO_BIN_EXE_post-opt"))
}

fn tmp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("post-opt-cli-plot-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn shuttle() -> PathBuf {
    common::repo("problems/shuttle_ascent.toml")
}

fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn svg(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        text.starts_with("<svg") && text.trim_end().ends_with("</svg>"),
        "{}",
        path.display()
    );
    text
}

/// Pixels of the PNG at `path` that are neither white nor grey (curves).
fn coloured_pixels(path: &Path) -> (u32, u32, usize) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    let coloured = buf[..info.buffer_size()]
        .chunks(channels)
        .filter(|p| {
            let (r, g, b) = (p[0] as i32, p[1] as i32, p[2] as i32);
            (r - g).abs().max((g - b).abs()).max((r - b).abs()) > 60
        })
        .count();
    (info.width, info.height, coloured)
}

const TRAJECTORY: [&str; 9] = [
    "altitude",
    "speed",
    "flight_path_angle",
    "dynamic_pressure",
    "acceleration_throttle",
    "attitude",
    "mass",
    "altitude_downrange",
    "ground_track",
];

#[test]
fn plot_draws_every_trajectory_figure_with_axes_units_and_phase_labels() {
    let dir = tmp_dir("plot");
    let out = post_opt()
        .arg("plot")
        .arg(shuttle())
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    ok(&out);
    for name in TRAJECTORY {
        let text = svg(&dir.join(format!("{name}.svg")));
        assert!(text.matches("<polyline").count() > 5, "{name}: no curves");
        let (w, h, coloured) = coloured_pixels(&dir.join(format!("{name}.png")));
        assert!(w >= 1000 && h >= 400, "{name}: {w}×{h}");
        assert!(coloured > 1500, "{name}: only {coloured} coloured pixels");
    }
    let alt = svg(&dir.join("altitude.svg"));
    for label in [
        "altitude [km]",
        "time [s]",
        "liftoff",
        "max_q",
        "staging_coast",
        "insertion",
    ] {
        assert!(alt.contains(label), "altitude.svg lacks '{label}'");
    }
    let two = svg(&dir.join("acceleration_throttle.svg"));
    assert!(two.contains("sensed acceleration [m/s²]") && two.contains("throttle [-]"));
    let track = svg(&dir.join("ground_track.svg"));
    assert!(track.contains("longitude [deg]") && track.contains("launch"));
    // The figure's y axis spans the flown altitudes: ticks up to 100 km.
    assert!(
        alt.contains(">\n100\n</text>") || alt.contains(">100</text>"),
        "no 100 km tick"
    );
}

#[test]
fn format_selects_the_files_and_unknown_formats_are_refused() {
    let dir = tmp_dir("format");
    let out = post_opt()
        .args(["plot", "--format", "svg"])
        .arg(shuttle())
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    ok(&out);
    assert!(dir.join("speed.svg").exists() && !dir.join("speed.png").exists());
    let bad = post_opt()
        .args(["plot", "--format", "pdf"])
        .arg(shuttle())
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("unknown figure format 'pdf'"));
}

#[test]
fn simulate_and_solve_plot_and_compare_draws_one_curve_per_method() {
    let dir = tmp_dir("solve");
    let sim = post_opt()
        .arg("simulate")
        .arg(shuttle())
        .arg("--plot")
        .arg(dir.join("sim"))
        .output()
        .unwrap();
    ok(&sim);
    assert!(dir.join("sim/altitude.png").exists());

    let solve = post_opt()
        .arg("solve")
        .arg(shuttle())
        .arg("--plot")
        .arg(dir.join("solve"))
        .output()
        .unwrap();
    ok(&solve);
    let conv = svg(&dir.join("solve/convergence.svg"));
    for label in [
        "iteration",
        "max violation [tolerances]",
        "tolerance",
        "sqp",
        "velocity_inertial_norm_mps",
    ] {
        assert!(conv.contains(label), "convergence.svg lacks '{label}'");
    }
    assert!(coloured_pixels(&dir.join("solve/convergence.png")).2 > 1000);
    // The optimum's trajectory, not the start's: the figures differ.
    assert_ne!(
        std::fs::read(dir.join("sim/attitude.svg")).unwrap(),
        std::fs::read(dir.join("solve/attitude.svg")).unwrap()
    );

    let cmp = post_opt()
        .arg("compare")
        .arg(shuttle())
        .args(["--plot-format", "svg", "--plot"])
        .arg(dir.join("compare"))
        .output()
        .unwrap();
    ok(&cmp);
    let conv = svg(&dir.join("compare/convergence.svg"));
    assert!(conv.contains("sqp") && conv.contains("pgm"));
}

#[test]
fn batch_plots_an_output_against_a_swept_input_one_curve_per_group() {
    let dir = tmp_dir("batch");
    std::fs::create_dir_all(&dir).unwrap();
    let lines = dir.join("sweep.jsonl");
    let out = post_opt()
        .arg("batch")
        .arg(shuttle())
        .args([
            "--sweep",
            "launch.azimuth_deg=85:95:3",
            "--sweep",
            "optimize.constraint.altitude_m.target=90000:100000:2",
            "--quiet",
            "--plot-x",
            "launch.azimuth_deg",
            "--plot-y",
            "final.inclination_deg",
            "--out",
        ])
        .arg(&lines)
        .arg("--plot")
        .arg(&dir)
        .output()
        .unwrap();
    ok(&out);
    let fig = svg(&dir.join("batch_final_inclination_deg.svg"));
    // Grouped by the other swept input, one legend entry per value.
    assert!(
        fig.contains("optimize.constraint.altitude_m.target = 90000"),
        "{fig}"
    );
    assert!(fig.contains("optimize.constraint.altitude_m.target = 100000"));
    assert!(fig.contains("launch.azimuth_deg"));
    assert!(coloured_pixels(&dir.join("batch_final_inclination_deg.png")).2 > 300);

    // The same figure from the file afterwards; an unknown key names the known ones.
    let again = post_opt()
        .arg("plot")
        .arg(&lines)
        .args(["--format", "svg", "--y", "objective", "--out"])
        .arg(dir.join("again"))
        .output()
        .unwrap();
    ok(&again);
    assert!(dir.join("again/batch_objective.svg").exists());
    let bad = post_opt()
        .arg("plot")
        .arg(&lines)
        .args(["--y", "payload_kg", "--out"])
        .arg(dir.join("bad"))
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("'payload_kg'") && err.contains("launch.azimuth_deg"),
        "{err}"
    );

    // --plot needs the lines in a file.
    let no_out = post_opt()
        .arg("batch")
        .arg(shuttle())
        .args(["--sweep", "launch.azimuth_deg=85:95:2", "--quiet", "--plot"])
        .arg(dir.join("x"))
        .output()
        .unwrap();
    assert_eq!(no_out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&no_out.stderr).contains("--plot needs --out"));
}

#[test]
fn a_missing_batch_file_is_named_and_a_torn_line_is_reported() {
    let dir = tmp_dir("torn");
    std::fs::create_dir_all(&dir).unwrap();
    let missing = dir.join("nonexistent.jsonl");
    let out = post_opt()
        .arg("plot")
        .arg(&missing)
        .arg("--out")
        .arg(dir.join("figs"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!(
            "{}: cannot read it: No such file",
            missing.display()
        )),
        "{err}"
    );

    // Three cases, the last line cut in half (a run killed while writing).
    let lines = dir.join("three.jsonl");
    let o = post_opt()
        .arg("batch")
        .arg(common::repo("docs/example.toml"))
        .args(["--sweep", "launch.azimuth_deg=80:100:3", "--quiet", "--out"])
        .arg(&lines)
        .output()
        .unwrap();
    ok(&o);
    let text = std::fs::read_to_string(&lines).unwrap();
    let cut = text.trim_end().rfind('\n').unwrap() + 40;
    std::fs::write(&lines, &text[..cut]).unwrap();
    let out = post_opt()
        .arg("plot")
        .arg(&lines)
        .args(["--format", "svg", "--out"])
        .arg(dir.join("figs"))
        .output()
        .unwrap();
    ok(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&format!(
            "warning: {}:3: a torn line (an interrupted batch?) is left out of the figure",
            lines.display()
        )),
        "{err}"
    );
    // The two whole cases are drawn.
    let fig = svg(&dir.join("figs/batch_objective.svg"));
    assert!(fig.contains("launch.azimuth_deg"), "{fig}");
    let _ = std::fs::remove_dir_all(&dir);
}

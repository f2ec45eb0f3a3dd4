//! The TOML problem-file schema, mirrored by serde structs (unknown keys are
//! errors). Units are in the key names; angles are degrees (`_deg`). Each
//! `[[phase]]` inherits every setting of the phase before it and overrides
//! only what it names. See the README for the full format.

use serde::{Deserialize, Serialize};

/// A whole problem file.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ProblemFile {
    #[serde(default)]
    pub planet: PlanetFile,
    #[serde(default)]
    pub atmosphere: AtmosphereFile,
    pub launch: LaunchFile,
    #[serde(rename = "vehicle")]
    pub vehicles: Vec<VehicleFile>,
    #[serde(rename = "phase")]
    pub phases: Vec<PhaseFile>,
    /// Optimization setup, read by the optimizer (not by `simulate`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimize: Option<toml::Value>,
}

/// Planet presets.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
pub enum PlanetModel {
    /// POST sample-case spherical Earth.
    #[default]
    #[serde(rename = "spherical")]
    Spherical,
    #[serde(rename = "fisher_1960")]
    Fisher1960,
    #[serde(rename = "smithsonian")]
    Smithsonian,
    /// Everything given explicitly.
    #[serde(rename = "custom")]
    Custom,
}

/// Gravity models.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum GravityModel {
    /// μ and the zonal harmonics J2..J4.
    #[default]
    Zonal,
    /// Uniform `uniform_gravity_mps2` toward the centre (analytic checks).
    Uniform,
}

/// `[planet]`: a preset, any of whose values may be overridden.
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PlanetFile {
    #[serde(default)]
    pub model: PlanetModel,
    /// Sets both radii (a sphere).
    pub radius_m: Option<f64>,
    pub equatorial_radius_m: Option<f64>,
    pub polar_radius_m: Option<f64>,
    pub mu_m3ps2: Option<f64>,
    pub j2: Option<f64>,
    pub j3: Option<f64>,
    pub j4: Option<f64>,
    pub rotation_rate_radps: Option<f64>,
    #[serde(default)]
    pub gravity: GravityModel,
    pub uniform_gravity_mps2: Option<f64>,
}

/// Atmosphere models.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum AtmosphereModel {
    /// 1962 U.S. Standard Atmosphere.
    #[default]
    Us1962,
    None,
    /// Columns `altitude_m`, `temperature_k`, `pressure_pa`, `density_kgpm3`.
    Table,
}

/// `[atmosphere]`.
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct AtmosphereFile {
    #[serde(default)]
    pub model: AtmosphereModel,
    pub altitude_m: Option<Vec<f64>>,
    pub temperature_k: Option<Vec<f64>>,
    pub pressure_pa: Option<Vec<f64>>,
    pub density_kgpm3: Option<Vec<f64>>,
    /// Constant wind (north, east, up) relative to the planet.
    pub wind_mps: Option<[f64; 3]>,
    pub wind_table: Option<WindTableFile>,
}

/// `[atmosphere.wind_table]`: wind against geometric altitude.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct WindTableFile {
    pub altitude_m: Vec<f64>,
    pub north_mps: Vec<f64>,
    pub east_mps: Vec<f64>,
    pub up_mps: Vec<f64>,
}

/// `[launch]`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LaunchFile {
    pub latitude_deg: f64,
    pub longitude_deg: f64,
    #[serde(default)]
    pub altitude_m: f64,
    pub azimuth_deg: f64,
    /// Initial inertial speed; absent = at rest on the rotating planet.
    pub speed_inertial_mps: Option<f64>,
    /// Initial inertial flight-path angle above the local horizontal (with `speed_inertial_mps`).
    #[serde(default)]
    pub flight_path_angle_deg: f64,
    /// Initial inertial heading from north (with `speed_inertial_mps`; default: the azimuth).
    pub heading_deg: Option<f64>,
}

/// `[[vehicle]]`: one stage stack.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleFile {
    pub name: String,
    pub structure_mass_kg: f64,
    pub propellant_mass_kg: f64,
    #[serde(default)]
    pub reference_area_m2: f64,
    #[serde(default, rename = "engine")]
    pub engines: Vec<EngineFile>,
    #[serde(default)]
    pub aero: AeroFile,
}

/// `[[vehicle.engine]]`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct EngineFile {
    pub thrust_vac_n: f64,
    pub isp_vac_s: f64,
    #[serde(default)]
    pub exit_area_m2: f64,
    #[serde(default)]
    pub incidence_pitch_deg: f64,
    #[serde(default)]
    pub incidence_yaw_deg: f64,
}

/// `[vehicle.aero]`: either C_D/C_L (and C_Y) or C_A/C_N (and C_Y).
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct AeroFile {
    pub cd: Option<CoeffFile>,
    pub cl: Option<CoeffFile>,
    pub ca: Option<CoeffFile>,
    pub cn: Option<CoeffFile>,
    pub cy: Option<CoeffFile>,
}

/// A coefficient: a number, or a table.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(untagged)]
pub enum CoeffFile {
    Constant(f64),
    Table(TableFile),
}

/// A 1-, 2- or 3-D table: `data[i][j][k]` at `axes[0].values[i]`, ….
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TableFile {
    pub axes: Vec<AxisFile>,
    pub data: toml::Value,
}

/// One table axis: a state variable (its key, e.g. `mach`, `alpha_deg`) and breakpoints in its unit.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct AxisFile {
    pub variable: String,
    pub values: Vec<f64>,
}

/// Integrators.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorFile {
    /// Fixed-step classical Runge–Kutta (POST).
    Rk4,
    /// Adaptive Dormand–Prince 5(4).
    Dopri5,
}

/// `[[phase]]`: every field but `end` is inherited when absent.
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseFile {
    pub name: Option<String>,
    /// Switching vehicle stages: the old one is jettisoned and the new one loaded.
    pub vehicle: Option<String>,
    /// Load the vehicle's full propellant at phase start (default: when the vehicle changes).
    pub reload_propellant: Option<bool>,
    pub integrator: Option<IntegratorFile>,
    pub step_s: Option<f64>,
    /// Relative tolerance of the adaptive integrator.
    pub tolerance: Option<f64>,
    pub max_step_s: Option<f64>,
    pub throttle: Option<f64>,
    /// Autothrottle: keep |sensed acceleration| at or below this (`inf` = off).
    pub max_sensed_acceleration_mps2: Option<f64>,
    pub max_duration_s: Option<f64>,
    /// Locate aerodynamic-table breakpoint crossings and autothrottle on/off
    /// exactly (default true): trajectories become smooth functions of the
    /// inputs. `false` lets RK4 steps straddle them, as the original POST does.
    pub locate_switches: Option<bool>,
    pub steering: Option<SteeringFile>,
    pub end: Option<EndsFile>,
}

/// `[phase.steering]`: Euler angles (roll/yaw/pitch) or aerodynamic angles
/// (alpha/sideslip/bank); angles not named are inherited.
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SteeringFile {
    pub roll: Option<PolyFile>,
    pub yaw: Option<PolyFile>,
    pub pitch: Option<PolyFile>,
    pub alpha: Option<PolyFile>,
    pub sideslip: Option<PolyFile>,
    pub bank: Option<PolyFile>,
}

/// angle_deg = c0 + c1·y + c2·y² + c3·y³ with y = `variable` in its key's unit;
/// without `c0` the angle continues from the previous phase.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PolyFile {
    #[serde(default = "default_poly_var")]
    pub variable: String,
    pub c0: Option<f64>,
    #[serde(default)]
    pub c1: f64,
    #[serde(default)]
    pub c2: f64,
    #[serde(default)]
    pub c3: f64,
}

fn default_poly_var() -> String {
    "time_since_phase_s".to_string()
}

/// One end condition or several (the first met ends the phase).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(untagged)]
pub enum EndsFile {
    One(EndFile),
    Many(Vec<EndFile>),
}

/// The phase ends when `variable` reaches `value` (in the variable's unit).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct EndFile {
    pub variable: String,
    pub value: f64,
    #[serde(default)]
    pub direction: DirectionFile,
}

/// Crossing direction.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum DirectionFile {
    #[default]
    Any,
    Increasing,
    Decreasing,
}

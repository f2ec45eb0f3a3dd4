//! One derivative evaluation: every quantity of the instant, computed in
//! dependency order (kinematics → atmosphere → attitude → aerodynamics →
//! throttle and thrust → accelerations), without allocation.

use nalgebra::{Matrix3, Vector3};

use super::orbit;
use super::steering::{self, Frame, ResolvedLaw};
use crate::models::aero::bracket;
use crate::models::aero::{Axis, LIVE, Table};
use crate::models::atmosphere::{AtmState, Atmosphere};
use crate::models::planet::Planet;
use crate::models::propulsion::{PropulsionSet, Vehicle};
use crate::problem::{Integrator, ThrottleLaw, Wind};
use crate::state::SteeringMode;
use crate::state::{Level, N_VARS, Var};

/// Per-simulation constants shared by all evaluations.
#[derive(Clone, Debug)]
pub struct Env {
    /// Planet model.
    pub planet: Planet,
    /// Atmosphere model.
    pub atmosphere: Atmosphere,
    /// Wind model.
    pub wind: Wind,
    /// Rows: launch-frame axes x_L (up), y_L, z_L (downrange) in inertial components.
    pub launch_axes: Matrix3<f64>,
    /// Unit vector to the launch site, planet-fixed.
    pub launch_site_unit: Vector3<f64>,
}

/// The settings of the phase being flown, resolved for the loop.
#[derive(Clone, Debug)]
pub struct PhaseRt<'a> {
    /// The vehicle flying.
    pub vehicle: &'a Vehicle,
    /// Its structure after the masses dropped so far.
    pub structure_mass_kg: f64,
    /// The engines that burn, pre-summed.
    pub propulsion: &'a PropulsionSet,
    /// Euler or aerodynamic steering.
    pub mode: SteeringMode,
    /// The three steering laws, polynomials' c0 resolved.
    pub laws: [ResolvedLaw; 3],
    /// The angle tables of the laws that are tables.
    pub angle_tables: &'a [Option<Table>; 3],
    /// The frame of Euler angles.
    pub frame: Frame,
    /// When a tangent pitch's denominator reaches zero (infinite: never).
    pub singular_after_s: f64,
    /// Commanded throttle.
    pub throttle: &'a ThrottleLaw,
    /// The least throttle the law and the autothrottles may give.
    pub min_throttle: f64,
    /// Autothrottle limit on the sensed acceleration (infinite: off).
    pub max_sensed_acceleration_mps2: f64,
    /// Autothrottle limit on the dynamic pressure (infinite: off).
    pub max_dynamic_pressure_pa: f64,
    /// Engines running (propellant left, throttle not off).
    pub burning: bool,
    /// Time the phase began.
    pub t_start_s: f64,
    /// The phase's integrator.
    pub integrator: Integrator,
    /// Hold the table segments and the throttle modes below (within a
    /// step); false only for the first evaluation of a phase.
    pub frozen: bool,
    /// Every table axis of the phase: the aerodynamic ones (see
    /// `Coefficients::axes`), then the throttle table's.
    pub axes: &'a [Axis],
    /// How many of `axes` are aerodynamic.
    pub n_aero_axes: usize,
    /// Segment of every axis.
    pub segments: Vec<usize>,
    /// Per axis: the first axis with the same variable and breakpoints (the
    /// axis itself unless it duplicates an earlier one).
    pub axis_primary: &'a [usize],
    /// Which throttle mode holds: [the sensed-acceleration limit, the
    /// dynamic-pressure limit, the throttle clamped to a bound].
    pub limiting: [bool; 3],
    /// The axis of the atmosphere's layers (see `PhaseSetup::density_axis`).
    pub density_axis: Option<usize>,
    /// Whether the throttle is clamped (held with `limiting[THROTTLE_CLAMP]`):
    /// a throttle program or `min_throttle` can leave [min_throttle, 1].
    pub clamps: bool,
    /// With the clamp held: at 1 (true) or at `min_throttle`.
    pub clamp_high: bool,
}

impl PhaseRt<'_> {
    /// Changes throttle mode `k` at a point whose throttle before the
    /// clamp is `raw` (a clamp switched on takes the nearer bound).
    pub fn toggle(&mut self, k: usize, raw: f64) {
        self.limiting[k] = !self.limiting[k];
        if k == THROTTLE_CLAMP && self.limiting[k] {
            self.clamp_high = raw - 1.0 > self.min_throttle - raw;
        }
    }
}

/// The throttle modes, in the order of `PhaseRt::limiting`.
pub const ACCELERATION_LIMIT: usize = 0;
/// See [`ACCELERATION_LIMIT`].
pub const DYNAMIC_PRESSURE_LIMIT: usize = 1;
/// See [`ACCELERATION_LIMIT`].
pub const THROTTLE_CLAMP: usize = 2;

/// The dynamic-pressure autothrottle steers q toward its limit with this
/// time constant (besides holding dq/dt at zero), so that what the
/// integration and the geocentric climb rate leave does not drift.
const Q_HOLD_TIME_S: f64 = 2.0;

/// Sutton–Graves constant for Earth's air, kg^½/m (q = k·√(ρ/r_n)·V³ in W/m²).
pub const SUTTON_GRAVES_EARTH: f64 = 1.7415e-4;

/// The quadratures a run keeps besides its state: heat loads and the Δv
/// budget, integrated by the trapezoid rule over the integration steps
/// (their integrands never act back on the flight).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quad;

impl Quad {
    /// How many.
    pub const N: usize = 7;
    /// ∫ ½ρV³ dt.
    pub const FREE_MOLECULAR_HEAT: usize = 0;
    /// ∫ stagnation heat flux dt.
    pub const STAGNATION_HEAT: usize = 1;
    /// ∫ throttle·ΣT_vac/m dt.
    pub const IDEAL: usize = 2;
    /// ∫ −g·v̂ dt.
    pub const GRAVITY: usize = 3;
    /// ∫ −A·v̂ dt (A the aerodynamic acceleration).
    pub const DRAG: usize = 4;
    /// ∫ |T|/m (1 − T̂·v̂) dt.
    pub const STEERING: usize = 5;
    /// ∫ (throttle·ΣT_vac − |T|)/m dt.
    pub const BACK_PRESSURE: usize = 6;
}

/// Integrated state: position (3), velocity (3), propellant mass.
pub type Y = [f64; 7];

/// Everything known at one instant (SI, radians).
#[derive(Clone, Debug, Default)]
pub struct Ctx {
    /// Time since launch.
    pub t: f64,
    /// Time since the phase began.
    pub t_phase: f64,
    /// Inertial position.
    pub r: Vector3<f64>,
    /// Inertial velocity.
    pub v: Vector3<f64>,
    /// Propellant remaining.
    pub propellant_kg: f64,
    /// Vehicle mass.
    pub mass_kg: f64,
    /// Planet-fixed position.
    pub r_fixed: Vector3<f64>,
    /// Planet-relative velocity in planet-fixed axes.
    pub v_fixed: Vector3<f64>,
    /// Planet-relative velocity, inertial components.
    pub v_rel: Vector3<f64>,
    /// Velocity relative to the air, inertial components.
    pub v_air: Vector3<f64>,
    /// Geodetic altitude.
    pub altitude_m: f64,
    /// Geopotential altitude.
    pub geopotential_m: f64,
    /// Gravitational acceleration, inertial.
    pub gravity: Vector3<f64>,
    /// Atmosphere at the altitude.
    pub atm: AtmState,
    /// Speed relative to the air.
    pub airspeed: f64,
    /// Mach number.
    pub mach: f64,
    /// Dynamic pressure.
    pub q_pa: f64,
    /// Rows: body axes in inertial components.
    pub body: Matrix3<f64>,
    /// Euler roll, yaw, pitch (rad).
    pub euler: [f64; 3],
    /// Angle of attack (rad).
    pub alpha: f64,
    /// Its sine and cosine.
    pub alpha_sin_cos: (f64, f64),
    /// Sideslip and bank (rad) when steered by aerodynamic angles; under
    /// Euler steering (None) they are found from the attitude when asked for.
    steered_sideslip_bank: Option<(f64, f64)>,
    /// C_A, C_N, C_Y, C_D, C_L.
    pub coeffs: [f64; 5],
    /// Aerodynamic force, body axes.
    pub aero_body_n: Vector3<f64>,
    /// Throttle after the autothrottle.
    pub throttle: f64,
    /// Thrust, body axes.
    pub thrust_body_n: Vector3<f64>,
    /// Propellant mass flow.
    pub mass_flow_kgps: f64,
    /// Sensed acceleration (thrust + aero) / mass, body axes.
    pub sensed_body: Vector3<f64>,
    /// Total inertial acceleration.
    pub accel: Vector3<f64>,
    /// Throttle-mode switching functions ([`ACCELERATION_LIMIT`],
    /// [`DYNAMIC_PRESSURE_LIMIT`], [`THROTTLE_CLAMP`]): positive when the
    /// mode should change.
    pub throttle_switch: [f64; 3],
    /// The throttle before the clamp to [min_throttle, 1].
    pub throttle_raw: f64,
    /// The stagnation-point heat flux (NaN: no nose radius).
    pub stagnation_heat_flux: f64,
    /// The quadratures since launch, as of the point this context ended a
    /// step at (see [`Quad`]).
    pub quad: [f64; Quad::N],
    /// Highest level filled so far.
    level: Option<Level>,
    /// The planet's turn angle at the last time evaluated: (time, (sin, cos)).
    /// RK4's middle stages share a time, as do its last stage and the step's
    /// end point, so half the evaluations reuse it.
    turn: Option<(f64, (f64, f64))>,
    /// Euler angles the body axes were last built from (None: built by
    /// aerodynamic steering); the same angles reuse them.
    body_euler: Option<[f64; 3]>,
}

impl Ctx {
    /// Fills the state-level quantities (no steering, no forces).
    pub fn kinematics(&mut self, env: &Env, structure_kg: f64, t: f64, t_phase: f64, y: &Y) {
        let p = &env.planet;
        self.t = t;
        self.t_phase = t_phase;
        self.r = Vector3::new(y[0], y[1], y[2]);
        self.v = Vector3::new(y[3], y[4], y[5]);
        self.propellant_kg = y[6];
        self.mass_kg = structure_kg + y[6];
        let w = p.rotation_rate_radps;
        let (s, c) = match self.turn {
            Some((t_turn, sc)) if t_turn == t => sc,
            _ => {
                let sc = (w * t).sin_cos();
                self.turn = Some((t, sc));
                sc
            }
        };
        let r = &self.r;
        self.r_fixed = to_fixed((s, c), r);
        self.v_rel = Vector3::new(self.v.x + w * r.y, self.v.y - w * r.x, self.v.z);
        self.v_fixed = to_fixed((s, c), &self.v_rel);
        let alt = p.altitude(&self.r_fixed);
        self.altitude_m = alt;
        let ra = p.mean_radius_m();
        self.geopotential_m = ra * alt / (ra + alt);
        self.gravity = p.gravity(&self.r);
        self.atm = env.atmosphere.at(alt);
        self.v_air = match &env.wind {
            Wind::None => self.v_rel,
            Wind::Constant { north_east_up_mps } => {
                self.v_rel - self.wind_inertial(env, *north_east_up_mps, s, c)
            }
            Wind::Table {
                altitude_m,
                north_mps,
                east_mps,
                up_mps,
            } => {
                let (i, wt) = bracket(altitude_m, alt);
                let f = |v: &[f64]| {
                    if v.len() == 1 {
                        v[0]
                    } else {
                        v[i] + wt * (v[i + 1] - v[i])
                    }
                };
                self.v_rel - self.wind_inertial(env, [f(north_mps), f(east_mps), f(up_mps)], s, c)
            }
        };
        self.airspeed = self.v_air.norm();
        self.mach = if self.atm.speed_of_sound_mps > 0.0 {
            self.airspeed / self.atm.speed_of_sound_mps
        } else {
            0.0
        };
        self.q_pa = 0.5 * self.atm.density_kgpm3 * self.airspeed * self.airspeed;
        self.level = Some(Level::State);
    }

    fn wind_inertial(&self, env: &Env, neu: [f64; 3], s: f64, c: f64) -> Vector3<f64> {
        let (n, e, u) = Planet::ned_axes(self.latitude(env), self.longitude());
        let f = n * neu[0] + e * neu[1] + u * neu[2];
        // planet-fixed → inertial: rotate by +ωt
        Vector3::new(c * f.x - s * f.y, s * f.x + c * f.y, f.z)
    }

    /// Geodetic latitude (rad).
    fn latitude(&self, env: &Env) -> f64 {
        env.planet.geodetic(&self.r_fixed).0
    }

    /// Longitude (rad).
    fn longitude(&self) -> f64 {
        self.r_fixed.y.atan2(self.r_fixed.x)
    }

    /// Sideslip and bank (rad) of the steered attitude: given by aerodynamic
    /// steering, else found from the body axes and the air-relative velocity.
    pub fn sideslip_bank(&self) -> (f64, f64) {
        if let Some(angles) = self.steered_sideslip_bank {
            return angles;
        }
        let (v_hat, sideslip) = if self.airspeed > 1e-9 {
            let vb = self.body * self.v_air;
            let sideslip = (vb.y / self.airspeed).clamp(-1.0, 1.0).asin();
            (self.v_air / self.airspeed, sideslip)
        } else {
            (self.resting_direction(), 0.0)
        };
        let (y0, z0) = steering::wind_reference(&v_hat, &self.up());
        let yb = Vector3::new(self.body[(1, 0)], self.body[(1, 1)], self.body[(1, 2)]);
        let yw = yb - v_hat * sideslip.sin();
        (sideslip, yw.dot(&z0).atan2(yw.dot(&y0)))
    }

    /// Reference direction without airspeed: the inertial velocity, else up.
    fn resting_direction(&self) -> Vector3<f64> {
        if self.v.norm() > 1e-9 {
            self.v / self.v.norm()
        } else {
            self.up()
        }
    }

    /// Local geocentric up (inertial).
    fn up(&self) -> Vector3<f64> {
        self.r / self.r.norm()
    }

    /// [`Ctx::value`] of a table axis: the usual ones without the
    /// catalogue's dispatch.
    #[inline(always)]
    pub fn axis_value(&self, var: Var, env: &Env) -> f64 {
        match var {
            Var::Mach => self.mach,
            Var::AlphaDeg => self.alpha,
            Var::Altitude => self.altitude_m,
            Var::DynamicPressure => self.q_pa,
            _ => self.value(var, env),
        }
    }

    /// The angle (rad) a law commands now.
    #[inline(always)]
    fn law_rad(&self, env: &Env, ph: &PhaseRt, law: &ResolvedLaw) -> f64 {
        match law {
            // Time, the usual variable, without the catalogue's dispatch.
            ResolvedLaw::Poly(p) => p.eval_rad(match p.var {
                Var::TimeSincePhase => self.t_phase,
                Var::Time => self.t,
                v => self.value(v, env),
            }),
            _ => self.other_law_rad(env, ph, law),
        }
    }

    /// [`Ctx::law_rad`] of a table or a tangent law.
    #[inline(never)]
    fn other_law_rad(&self, env: &Env, ph: &PhaseRt, law: &ResolvedLaw) -> f64 {
        match law {
            ResolvedLaw::Poly(p) => p.eval_rad(self.value(p.var, env)),
            ResolvedLaw::Table { k, axis } => match &ph.angle_tables[*k] {
                Some(t) => {
                    let segments = ph.frozen.then(|| std::slice::from_ref(&ph.segments[*axis]));
                    t.eval_in(|v| self.value(v, env), segments).to_radians()
                }
                None => 0.0,
            },
            ResolvedLaw::Tangent(t) => t.pitch_rad(self.t_phase),
        }
    }

    /// The local horizon here, fixed for a phase that starts here: x up, z
    /// the horizontal inertial velocity's direction (the launch plane's
    /// downrange direction when there is none).
    pub fn phase_start_rows(&self, env: &Env) -> Matrix3<f64> {
        let horizon = self.frame_rows(env, &Frame::LocalHorizontal);
        let z = Vector3::new(horizon[(2, 0)], horizon[(2, 1)], horizon[(2, 2)]);
        let up = self.up();
        let horizontal = self.v - up * self.v.dot(&up);
        if horizontal.norm() < 1e-3 {
            return horizon;
        }
        steering::frame_rows(&up, &horizontal, &z)
    }

    /// The rows of a frame Euler angles are measured in, here.
    pub fn frame_rows(&self, env: &Env, frame: &Frame) -> Matrix3<f64> {
        let up = self.up();
        let z_launch = Vector3::new(
            env.launch_axes[(2, 0)],
            env.launch_axes[(2, 1)],
            env.launch_axes[(2, 2)],
        );
        let y_launch = Vector3::new(
            env.launch_axes[(1, 0)],
            env.launch_axes[(1, 1)],
            env.launch_axes[(1, 2)],
        );
        // Forward: the horizontal in the launch plane (up × its normal),
        // downrange however far the flight has gone around the planet.
        let horizon = || steering::frame_rows(&up, &up.cross(&y_launch), &z_launch);
        match frame {
            Frame::Launch => env.launch_axes,
            Frame::LocalHorizontal => horizon(),
            Frame::Velocity => steering::along_rows(&up, &self.v, &horizon()),
            Frame::RelativeVelocity => steering::along_rows(&up, &self.v_rel, &horizon()),
            Frame::Fixed(m) => *m,
        }
    }

    /// Attitude from the steering law, then α, β, bank.
    pub fn attitude(&mut self, env: &Env, ph: &PhaseRt) {
        let a0 = self.law_rad(env, ph, &ph.laws[0]);
        let a1 = self.law_rad(env, ph, &ph.laws[1]);
        let a2 = self.law_rad(env, ph, &ph.laws[2]);
        match ph.mode {
            SteeringMode::Euler if !matches!(ph.frame, Frame::Launch) => {
                // Pitch above the frame's horizontal: the launch-frame form
                // has it from "up".
                let bl = steering::body_from_launch(a0, a1, a2 - std::f64::consts::FRAC_PI_2);
                self.body = bl * self.frame_rows(env, &ph.frame);
                self.body_euler = None;
                let (r, y, p) =
                    steering::euler_from_body_launch(&(self.body * env.launch_axes.transpose()));
                self.euler = [r, y, p];
                self.steered_sideslip_bank = None;
                let vb = self.body * self.v_air;
                let n = vb.x.hypot(vb.z);
                (self.alpha, self.alpha_sin_cos) = if self.airspeed > 1e-9 && n > 0.0 {
                    (vb.z.atan2(vb.x), (vb.z / n, vb.x / n))
                } else {
                    (0.0, (0.0, 1.0))
                };
            }
            SteeringMode::Euler => {
                if self.body_euler != Some([a0, a1, a2]) {
                    let bl = steering::body_from_launch(a0, a1, a2);
                    self.body = bl * env.launch_axes;
                    self.body_euler = Some([a0, a1, a2]);
                }
                self.euler = [a0, a1, a2];
                self.steered_sideslip_bank = None;
                let vb = self.body * self.v_air;
                let n = vb.x.hypot(vb.z);
                (self.alpha, self.alpha_sin_cos) = if self.airspeed > 1e-9 && n > 0.0 {
                    (vb.z.atan2(vb.x), (vb.z / n, vb.x / n))
                } else {
                    (0.0, (0.0, 1.0))
                };
            }
            SteeringMode::Aerodynamic => {
                let up = self.up();
                let v_hat = if self.airspeed > 1e-9 {
                    self.v_air / self.airspeed
                } else {
                    self.resting_direction()
                };
                let [xb, yb, zb] = steering::body_from_aero_angles(&v_hat, &up, a0, a1, a2);
                self.body = Matrix3::from_rows(&[xb.transpose(), yb.transpose(), zb.transpose()]);
                self.body_euler = None;
                let bl = self.body * env.launch_axes.transpose();
                let (r, y, p) = steering::euler_from_body_launch(&bl);
                self.euler = [r, y, p];
                self.alpha = a0;
                self.alpha_sin_cos = a0.sin_cos();
                self.steered_sideslip_bank = Some((a1, a2));
            }
        }
        self.level = Some(Level::Attitude);
    }

    /// Aerodynamics, throttle, thrust and the resulting accelerations.
    pub fn forces(&mut self, env: &Env, ph: &PhaseRt) {
        let veh = ph.vehicle;
        let segments = if ph.frozen {
            Some(ph.segments.as_slice())
        } else {
            None
        };
        let n_aero = ph.n_aero_axes;
        let coeffs = {
            let me = &*self;
            let value_of = |var| me.axis_value(var, env);
            veh.aero
                .body(self.alpha_sin_cos, value_of, segments.map(|s| &s[..n_aero]))
        };
        self.coeffs = coeffs;
        let qs = self.q_pa * veh.reference_area_m2;
        self.aero_body_n = Vector3::new(-coeffs[0] * qs, coeffs[2] * qs, -coeffs[1] * qs);
        self.throttle_switch = [0.0; 3];
        if ph.burning {
            let eta_c = self.commanded_throttle(env, ph);
            let eta = if ph.max_dynamic_pressure_pa.is_finite() {
                self.throttle_with_q_limit(env, ph, eta_c)
            } else {
                self.throttle_with_acceleration_limit(ph, eta_c)
            };
            let eta = if ph.clamps {
                self.clamped(ph, eta)
            } else {
                eta
            };
            let th = ph.propulsion.thrust(eta, self.atm.pressure_pa);
            self.throttle = th.throttle;
            self.thrust_body_n = th.thrust_body_n;
            self.mass_flow_kgps = th.mass_flow_kgps;
        } else {
            self.throttle = 0.0;
            self.thrust_body_n = Vector3::zeros();
            self.mass_flow_kgps = 0.0;
        }
        self.stagnation_heat_flux = match veh.nose_radius_m {
            Some(r) => {
                SUTTON_GRAVES_EARTH * (self.atm.density_kgpm3 / r).sqrt() * self.airspeed.powi(3)
            }
            None => f64::NAN,
        };
        self.sensed_body = (self.thrust_body_n + self.aero_body_n) / self.mass_kg;
        self.accel = self.body.transpose() * self.sensed_body + self.gravity;
        self.level = Some(Level::Force);
    }

    /// The throttle `eta` of the law and the autothrottles within
    /// [min_throttle, 1]: held at a bound, or free, within a step, the
    /// switch located where `eta` crosses the bound (a kink left inside a
    /// step would make the results jump as it moves across a grid node).
    fn clamped(&mut self, ph: &PhaseRt, eta: f64) -> f64 {
        let (lo, hi) = (ph.min_throttle, 1.0);
        self.throttle_raw = eta;
        if !ph.frozen {
            return eta.clamp(lo, hi);
        }
        if !ph.limiting[THROTTLE_CLAMP] {
            self.throttle_switch[THROTTLE_CLAMP] = (eta - hi).max(lo - eta);
            eta
        } else if ph.clamp_high {
            self.throttle_switch[THROTTLE_CLAMP] = hi - eta;
            hi
        } else {
            self.throttle_switch[THROTTLE_CLAMP] = eta - lo;
            lo
        }
    }

    /// The phase's throttle law at this instant (the table in its held
    /// segment within a step), before the clamp to [min_throttle, 1].
    #[inline]
    pub fn commanded_throttle(&self, env: &Env, ph: &PhaseRt) -> f64 {
        if let ThrottleLaw::Constant(x) = ph.throttle {
            return *x;
        }
        self.throttle_program(env, ph)
    }

    /// [`Ctx::commanded_throttle`] of a polynomial or a table.
    #[inline(never)]
    fn throttle_program(&self, env: &Env, ph: &PhaseRt) -> f64 {
        match ph.throttle {
            ThrottleLaw::Constant(x) => *x,
            ThrottleLaw::Poly { var, scale, c } => {
                let y = self.value(*var, env) * scale;
                c[0] + y * (c[1] + y * (c[2] + y * c[3]))
            }
            ThrottleLaw::Table(t) => {
                let segments = ph.frozen.then(|| &ph.segments[ph.n_aero_axes..]);
                t.eval_in(|v| self.value(v, env), segments)
            }
        }
    }

    /// The throttle under the sensed-acceleration limit alone (the
    /// commanded one when it is off), and its switching function.
    #[inline]
    fn throttle_with_acceleration_limit(&mut self, ph: &PhaseRt, eta_c: f64) -> f64 {
        let (p, m, a_max) = (
            self.atm.pressure_pa,
            self.mass_kg,
            ph.max_sensed_acceleration_mps2,
        );
        let prop = ph.propulsion;
        if !a_max.is_finite() {
            eta_c
        } else if !ph.frozen {
            prop.limited_throttle(eta_c, a_max, &self.aero_body_n, p, m)
        } else if ph.limiting[ACCELERATION_LIMIT] {
            let eta = prop.throttle_at_limit(a_max, &self.aero_body_n, p, m);
            self.throttle_switch[ACCELERATION_LIMIT] = eta - eta_c;
            eta
        } else {
            self.throttle_switch[ACCELERATION_LIMIT] =
                prop.onset(eta_c, a_max, &self.aero_body_n, p, m);
            eta_c
        }
    }

    /// The throttle with the dynamic-pressure limit on (and the
    /// acceleration limit, when it is on too: the tighter wins), and both
    /// switching functions. A limit switches on when its quantity reaches
    /// it and off when the throttle it asks for exceeds what the command
    /// and the other limit give.
    fn throttle_with_q_limit(&mut self, env: &Env, ph: &PhaseRt, eta_c: f64) -> f64 {
        let (p, m, a_max) = (
            self.atm.pressure_pa,
            self.mass_kg,
            ph.max_sensed_acceleration_mps2,
        );
        let q_max = ph.max_dynamic_pressure_pa;
        let prop = ph.propulsion;
        let eta_q = self.throttle_holding_q(env, ph, q_max, eta_c);
        let accel_on = a_max.is_finite();
        if !ph.frozen {
            let a = if accel_on {
                prop.limited_throttle(eta_c, a_max, &self.aero_body_n, p, m)
            } else {
                eta_c
            };
            return if self.q_pa > q_max && eta_q < a {
                eta_q
            } else {
                a
            };
        }
        let [lim_a, lim_q, _] = ph.limiting;
        let eta_a = if accel_on && lim_a {
            prop.throttle_at_limit(a_max, &self.aero_body_n, p, m)
        } else {
            eta_c
        };
        // What each limit is measured against: the command, and the other
        // limit where it holds.
        let ref_a = if lim_q { eta_c.min(eta_q) } else { eta_c };
        let ref_q = if lim_a { eta_c.min(eta_a) } else { eta_c };
        if accel_on {
            self.throttle_switch[ACCELERATION_LIMIT] = if lim_a {
                eta_a - ref_a
            } else {
                prop.onset(ref_a, a_max, &self.aero_body_n, p, m)
            };
        }
        // Off, the limit switches on where q exceeds it and the throttle it
        // asks for is below what the command and the other limit give (where
        // that throttle would let q fall anyway, it stays off).
        self.throttle_switch[DYNAMIC_PRESSURE_LIMIT] = if lim_q {
            eta_q - ref_q
        } else {
            ((self.q_pa - q_max) / q_max).min(ref_q - eta_q)
        };
        match (lim_a, lim_q) {
            (false, false) => eta_c,
            (true, false) => eta_a,
            (false, true) => eta_q,
            (true, true) => eta_a.min(eta_q),
        }
    }

    /// The throttle at which dq/dt = −(q − q_max)/τ: the dynamic pressure
    /// held at its limit. dq/dt = ½ρ'ḣ|v_a|² + ρ v_a·(a − ω × (v + w)) is
    /// linear in the throttle through the acceleration a; ḣ is taken
    /// geocentric and the wind as turning with the planet (what they leave
    /// out, τ takes up). `fallback` where the thrust cannot change q.
    fn throttle_holding_q(&self, env: &Env, ph: &PhaseRt, q_max: f64, fallback: f64) -> f64 {
        let rho = self.atm.density_kgpm3;
        if rho.is_nan() || rho <= 0.0 {
            return fallback;
        }
        let prop = ph.propulsion;
        let m = self.mass_kg;
        let bt = self.body.transpose();
        let omega = env.planet.omega();
        let wind = self.v_rel - self.v_air;
        let a0 = self.gravity
            + bt * ((self.aero_body_n - prop.exit_body_m2() * self.atm.pressure_pa) / m);
        let a1 = bt * (prop.vac_body_n() / m);
        let h_dot = self.v_rel.dot(&self.up());
        let drho = match ph.density_axis {
            Some(k) if ph.frozen && ph.segments[k] != LIVE => env
                .atmosphere
                .density_gradient_in(self.altitude_m, ph.segments[k]),
            _ => env.atmosphere.density_gradient(self.altitude_m),
        };
        let turn = omega.cross(&(self.v + wind));
        let c0 =
            0.5 * drho * h_dot * self.airspeed * self.airspeed + rho * self.v_air.dot(&(a0 - turn));
        let c1 = rho * self.v_air.dot(&a1);
        if c1.is_nan() || c1 <= 0.0 {
            return fallback;
        }
        let goal = -(self.q_pa - q_max) / Q_HOLD_TIME_S;
        ((goal - c0) / c1).max(0.0)
    }

    /// ½ρV³ (V the airspeed).
    fn free_molecular_heat_flux(&self) -> f64 {
        0.5 * self.atm.density_kgpm3 * self.airspeed * self.airspeed * self.airspeed
    }

    /// |v| − √(μ/r).
    fn circular_speed_error(&self, env: &Env) -> f64 {
        self.v.norm() - (env.planet.mu_m3ps2 / self.r.norm()).sqrt()
    }

    /// The integrands of the quadratures (see [`Quad`]) at this instant
    /// (forces evaluated).
    pub fn integrands(&self, ph: &PhaseRt) -> [f64; Quad::N] {
        let m = self.mass_kg;
        let speed = self.v.norm();
        // At rest the speed grows along the acceleration.
        let v_hat = if speed > 0.0 {
            self.v / speed
        } else if self.accel.norm() > 0.0 {
            self.accel / self.accel.norm()
        } else {
            Vector3::zeros()
        };
        let thrust = self.thrust_body_n.norm();
        let ideal = if self.mass_flow_kgps > 0.0 {
            self.throttle * ph.propulsion.vac_total_n() / m
        } else {
            0.0
        };
        // The velocity's direction in body axes, for both forces.
        let v_body = self.body * v_hat;
        let thrust_along = self.thrust_body_n.dot(&v_body);
        let aero_along = self.aero_body_n.dot(&v_body);
        [
            self.free_molecular_heat_flux(),
            self.stagnation_heat_flux,
            ideal,
            -self.gravity.dot(&v_hat),
            -aero_along / m,
            (thrust - thrust_along) / m,
            ideal - thrust / m,
        ]
    }

    /// Full evaluation; returns dy/dt.
    #[inline(never)]
    pub fn eval(&mut self, env: &Env, ph: &PhaseRt, t: f64, t_phase: f64, y: &Y) -> Y {
        self.kinematics(env, ph.structure_mass_kg, t, t_phase, y);
        self.attitude(env, ph);
        self.forces(env, ph);
        [
            self.v.x,
            self.v.y,
            self.v.z,
            self.accel.x,
            self.accel.y,
            self.accel.z,
            -self.mass_flow_kgps,
        ]
    }

    /// Value (SI) of a catalogue variable. Must only be asked for variables of
    /// a level already computed (guaranteed by the problem builder).
    pub fn value(&self, var: Var, env: &Env) -> f64 {
        debug_assert!(
            self.level.is_some_and(|l| l >= var.level()),
            "{var:?} asked too early"
        );
        let fpa = |v: &Vector3<f64>| {
            let n = v.norm();
            if n > 0.0 {
                (self.r.dot(v) / (self.r.norm() * n))
                    .clamp(-1.0, 1.0)
                    .asin()
            } else {
                0.0
            }
        };
        let heading = |v: &Vector3<f64>| {
            // geocentric north/east at the current inertial position
            let up = self.up();
            let east = Vector3::z().cross(&up);
            let en = east.norm();
            if en < 1e-12 {
                return 0.0;
            }
            let east = east / en;
            let north = up.cross(&east);
            v.dot(&east).atan2(v.dot(&north))
        };
        let orbit = || orbit::elements(&self.r, &self.v, env.planet.mu_m3ps2);
        match var {
            Var::Time => self.t,
            Var::TimeSincePhase => self.t_phase,
            Var::PositionInertialX => self.r.x,
            Var::PositionInertialY => self.r.y,
            Var::PositionInertialZ => self.r.z,
            Var::Radius => self.r.norm(),
            Var::VelocityInertialX => self.v.x,
            Var::VelocityInertialY => self.v.y,
            Var::VelocityInertialZ => self.v.z,
            Var::VelocityInertialNorm => self.v.norm(),
            Var::PositionPlanetX => self.r_fixed.x,
            Var::PositionPlanetY => self.r_fixed.y,
            Var::PositionPlanetZ => self.r_fixed.z,
            Var::VelocityPlanetX => self.v_fixed.x,
            Var::VelocityPlanetY => self.v_fixed.y,
            Var::VelocityPlanetZ => self.v_fixed.z,
            Var::VelocityPlanetNorm => self.v_rel.norm(),
            Var::VelocityAtmosphereX => self.v_air.x,
            Var::VelocityAtmosphereY => self.v_air.y,
            Var::VelocityAtmosphereZ => self.v_air.z,
            Var::VelocityAtmosphereNorm => self.airspeed,
            Var::Altitude => self.altitude_m,
            Var::GeopotentialAltitude => self.geopotential_m,
            Var::Latitude => self.latitude(env),
            Var::Longitude => self.longitude(),
            Var::Downrange => ground_range(env, &self.r_fixed),
            Var::FlightPathInertial => fpa(&self.v),
            Var::HeadingInertial => heading(&self.v),
            Var::FlightPathRelative => fpa(&self.v_rel),
            Var::HeadingRelative => heading(&self.v_rel),
            Var::Mass => self.mass_kg,
            Var::PropellantMass => self.propellant_kg,
            Var::GravityX => self.gravity.x,
            Var::GravityY => self.gravity.y,
            Var::GravityZ => self.gravity.z,
            Var::GravityNorm => self.gravity.norm(),
            Var::Temperature => self.atm.temperature_k,
            Var::Pressure => self.atm.pressure_pa,
            Var::Density => self.atm.density_kgpm3,
            Var::SpeedOfSound => self.atm.speed_of_sound_mps,
            Var::Mach => self.mach,
            Var::DynamicPressure => self.q_pa,
            Var::HeatFluxFreeMolecular => self.free_molecular_heat_flux(),
            Var::HeatFluxStagnation => self.stagnation_heat_flux,
            Var::SemiMajorAxis => orbit().semi_major_axis_m,
            Var::Eccentricity => orbit().eccentricity,
            Var::Inclination => orbit().inclination_rad,
            Var::Raan => orbit().raan_rad,
            Var::ArgumentOfPerigee => orbit().argument_of_perigee_rad,
            Var::TrueAnomaly => orbit().true_anomaly_rad,
            Var::ApogeeAltitude => orbit().apoapsis_radius_m - env.planet.equatorial_radius_m,
            Var::PerigeeAltitude => orbit().periapsis_radius_m - env.planet.equatorial_radius_m,
            Var::SpecificEnergy => orbit().energy_jpkg,
            Var::AngularMomentum => self.r.cross(&self.v).norm(),
            Var::CircularSpeedError => self.circular_speed_error(env),
            Var::ImpactLatitude => self.impact_point(env)[0],
            Var::ImpactLongitude => self.impact_point(env)[1],
            Var::ImpactDownrange => self.impact_point(env)[2],
            Var::ImpactTimeToGo => self.impact_point(env)[3],
            Var::Roll => self.euler[0],
            Var::Yaw => self.euler[1],
            Var::Pitch => self.euler[2],
            Var::AlphaDeg => self.alpha,
            Var::Sideslip => self.sideslip_bank().0,
            Var::Bank => self.sideslip_bank().1,
            Var::Ca => self.coeffs[0],
            Var::Cn => self.coeffs[1],
            Var::Cy => self.coeffs[2],
            Var::Cd => self.coeffs[3],
            Var::Cl => self.coeffs[4],
            Var::AeroForceBodyX => self.aero_body_n.x,
            Var::AeroForceBodyY => self.aero_body_n.y,
            Var::AeroForceBodyZ => self.aero_body_n.z,
            Var::Throttle => self.throttle,
            Var::Thrust => self.thrust_body_n.norm(),
            Var::ThrustBodyX => self.thrust_body_n.x,
            Var::ThrustBodyY => self.thrust_body_n.y,
            Var::ThrustBodyZ => self.thrust_body_n.z,
            Var::MassFlow => self.mass_flow_kgps,
            Var::SensedAcceleration => self.sensed_body.norm(),
            Var::SensedBodyX => self.sensed_body.x,
            Var::SensedBodyY => self.sensed_body.y,
            Var::SensedBodyZ => self.sensed_body.z,
            Var::HeatLoadFreeMolecular => self.quad[Quad::FREE_MOLECULAR_HEAT],
            Var::HeatLoad => self.quad[Quad::STAGNATION_HEAT],
            Var::IdealDeltaV => self.quad[Quad::IDEAL],
            Var::GravityLoss => self.quad[Quad::GRAVITY],
            Var::DragLoss => self.quad[Quad::DRAG],
            Var::SteeringLoss => self.quad[Quad::STEERING],
            Var::BackPressureLoss => self.quad[Quad::BACK_PRESSURE],
        }
    }

    /// Instantaneous impact point: geodetic latitude, longitude (rad), ground
    /// range from the launch site (m) and time of flight (s) of a vacuum
    /// two-body fall to the spheroid, the planet turning meanwhile; NaN when
    /// the path does not come down.
    fn impact_point(&self, env: &Env) -> [f64; 4] {
        let p = &env.planet;
        let (a, b) = (p.equatorial_radius_m, p.polar_radius_m);
        let surface = |d: &Vector3<f64>| {
            let u = d / d.norm();
            1.0 / ((u.x * u.x + u.y * u.y) / (a * a) + u.z * u.z / (b * b)).sqrt()
        };
        let Some((pos, tof)) = orbit::impact(&self.r, &self.v, p.mu_m3ps2, surface) else {
            return [f64::NAN; 4];
        };
        let fixed = to_fixed((p.rotation_rate_radps * (self.t + tof)).sin_cos(), &pos);
        let (lat, _) = p.geodetic(&fixed);
        [lat, fixed.y.atan2(fixed.x), ground_range(env, &fixed), tof]
    }

    /// All catalogue values (SI), in [`Var::ALL`] order.
    pub fn snapshot(&self, env: &Env) -> [f64; N_VARS] {
        let mut out = [0.0; N_VARS];
        let el = orbit::elements(&self.r, &self.v, env.planet.mu_m3ps2);
        let iip = self.impact_point(env);
        for (slot, var) in out.iter_mut().zip(Var::ALL) {
            *slot = match var {
                Var::SemiMajorAxis => el.semi_major_axis_m,
                Var::Eccentricity => el.eccentricity,
                Var::Inclination => el.inclination_rad,
                Var::Raan => el.raan_rad,
                Var::ArgumentOfPerigee => el.argument_of_perigee_rad,
                Var::TrueAnomaly => el.true_anomaly_rad,
                Var::ApogeeAltitude => el.apoapsis_radius_m - env.planet.equatorial_radius_m,
                Var::PerigeeAltitude => el.periapsis_radius_m - env.planet.equatorial_radius_m,
                Var::SpecificEnergy => el.energy_jpkg,
                Var::ImpactLatitude => iip[0],
                Var::ImpactLongitude => iip[1],
                Var::ImpactDownrange => iip[2],
                Var::ImpactTimeToGo => iip[3],
                _ => self.value(*var, env),
            };
        }
        out
    }
}

/// Inertial components to planet-fixed ones, the planet turned by an angle
/// whose (sin, cos) is `sc` about the z axis.
fn to_fixed((s, c): (f64, f64), v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(c * v.x + s * v.y, -s * v.x + c * v.y, v.z)
}

/// Great-circle ground range from the launch site to a planet-fixed
/// position (equatorial radius).
fn ground_range(env: &Env, fixed: &Vector3<f64>) -> f64 {
    let u = fixed / fixed.norm();
    let s = u.cross(&env.launch_site_unit).norm();
    let c = u.dot(&env.launch_site_unit);
    s.atan2(c) * env.planet.equatorial_radius_m
}

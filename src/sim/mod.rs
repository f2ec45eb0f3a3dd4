//! The simulator: compiles a [`Problem`] into an immutable, `Sync` [`Simulator`]
//! and flies it phase by phase. Knows nothing of optimization.
//!
//! Rooms: [`run`](mod@run) what a simulation gives (the run, its phases and
//! trajectory, or the error); `ctx` one derivative evaluation (every
//! quantity of an instant); `integrator` the Runge–Kutta methods as
//! tableaux behind one stage loop; `events` event location as pure
//! functions of a probe; `switches` the held modes (table segments,
//! autothrottle) and their location; `phase` the phase runner; `reuse`
//! flying a variation from the first phase it changes; [`orbit`] osculating
//! elements and the impact point; [`steering`] the body axes a law commands.
//!
//! Each phase is integrated with fixed-step RK4 (POST's method) or adaptive
//! Dormand–Prince 5(4). A phase ends when one of its end conditions is met;
//! crossings are located by iterating the last step, so event states are
//! smooth functions of the inputs. Time-like events shorten the step to land
//! exactly. Propellant depletion is located the same way and shuts the
//! engines down; ground impact and a phase's time limit end the run with a
//! status.
//!
//! Uses the state catalogue, the models and the validated problem.

pub mod ctx;
mod events;
mod integrator;
pub mod orbit;
mod phase;
mod reuse;
pub mod run;
pub mod steering;
mod switches;

use nalgebra::{Matrix3, Vector3};

use crate::models::aero::Axis;
use crate::models::aero::{Extrapolate, Table};
use crate::models::propulsion::PropulsionSet;
use crate::problem::{InitialVelocity, Problem};
use crate::state::{AngleLaw, Reference};
use ctx::{Ctx, Env, PhaseRt, Quad, Y};
use steering::{Frame, ResolvedLaw, ResolvedPoly};

pub use reuse::{Kept, PhaseStart};
pub use run::{
    DIVERGED_SPEED_MPS, EndReason, PhaseOutcome, RECORD_LIMIT, Run, RunOptions, RunStatus,
    SimError, Snapshot, TableEdge, TrajectoryPoint,
};

/// An immutable, compiled problem; cheap to run many times, shareable across threads.
#[derive(Clone, Debug)]
pub struct Simulator {
    problem: Problem,
    env: Env,
    /// What the phases fly with, resolved once: phases that share their
    /// vehicle, engines, throttle table, steering tables and q limit share
    /// a setup.
    setups: Vec<PhaseSetup>,
    /// Per phase: its index in `setups`.
    phase_setup: Vec<usize>,
    /// Per phase: the vehicle's structure after the masses dropped so far.
    structure_mass_kg: Vec<f64>,
    y0: Y,
    /// Integration steps a run may take (all phases together).
    step_limit: usize,
}

/// Integration steps a run may take unless its caller says otherwise: about
/// a second of flying on a shuttle-sized problem, far beyond any phase a
/// sensible step flies (a step of 1 ms for 500 s), so that a step too
/// short or a phase that never ends fails in bounded time.
pub const RUN_STEP_LIMIT: usize = 500_000;
/// A Δv budget that misses the speed gained by more than this fraction of
/// the ideal Δv, and by more than [`DELTA_V_MISS_MPS`], gets a note.
const DELTA_V_MISS: f64 = 0.005;
const DELTA_V_MISS_MPS: f64 = 20.0;

/// What a phase flies with, resolved when the simulator is compiled.
#[derive(Clone, Debug)]
struct PhaseSetup {
    /// The engines that burn, pre-summed.
    propulsion: PropulsionSet,
    /// Every table axis of the phase: the vehicle's aerodynamic axes, then
    /// the throttle table's.
    axes: Vec<Axis>,
    /// How many of `axes` are aerodynamic.
    n_aero_axes: usize,
    /// The angle tables of the steering laws that are tables, and the
    /// index of each one's axis in `axes`.
    angle_tables: [Option<Table>; 3],
    angle_axes: [usize; 3],
    /// Per axis: the first axis with the same variable and breakpoints (its
    /// segment always equals that one's, so only the first is watched).
    axis_primary: Vec<usize>,

    /// With the dynamic-pressure autothrottle: the axis of the atmosphere's
    /// layers in altitude, whose density gradient the throttle holding q
    /// uses (held, so that it has no jump inside a step).
    density_axis: Option<usize>,
}

/// The table a phase's axis belongs to (named only when a report needs it).
#[derive(Clone, Copy, Debug)]
enum AxisTable {
    /// The vehicle's aerodynamic coefficient of this name.
    Aero(&'static str),
    /// The phase's throttle program.
    Throttle,
    /// The phase's steering angle `k` (in its mode's law order).
    Steering(usize),
    /// The atmosphere's layers (no table of the user's).
    Atmosphere,
}

impl PhaseSetup {
    /// The table axis `k` of the phase belongs to: the vehicle's
    /// aerodynamic tables' axes come first, then the throttle table's, the
    /// steering tables' and the atmosphere's layers.
    fn axis_table(&self, vehicle: &crate::models::propulsion::Vehicle, k: usize) -> AxisTable {
        let mut first = 0;
        for (name, t) in vehicle.aero.names().into_iter().zip(vehicle.aero.tables()) {
            first += t.axes.len();
            if k < first {
                return AxisTable::Aero(name);
            }
        }
        if self.density_axis == Some(k) {
            AxisTable::Atmosphere
        } else if let Some(j) =
            (0..3).find(|&j| self.angle_tables[j].is_some() && self.angle_axes[j] == k)
        {
            AxisTable::Steering(j)
        } else {
            AxisTable::Throttle
        }
    }
}

impl AxisTable {
    /// The table's name in reports (`vehicle 'stage1' aero.cl`, the phase's
    /// own `throttle` and `steering.pitch`) and whether leaving it is
    /// expected (its `extrapolate` given); None for the atmosphere's layers.
    fn describe(
        self,
        vehicle: &crate::models::propulsion::Vehicle,
        phase: &crate::problem::Phase,
        setup: &PhaseSetup,
    ) -> Option<(String, bool)> {
        match self {
            AxisTable::Aero(name) => {
                let names = vehicle.aero.names();
                let k = names.iter().position(|n| *n == name)?;
                let expected = vehicle.aero.tables()[k].edges_expected;
                Some((format!("vehicle '{}' aero.{name}", vehicle.name), expected))
            }
            AxisTable::Throttle => {
                let expected = match &phase.throttle {
                    crate::problem::ThrottleLaw::Table(t) => t.edges_expected,
                    _ => false,
                };
                Some(("throttle".to_string(), expected))
            }
            AxisTable::Steering(k) => Some((
                format!("steering.{}", phase.steering.mode.angle_names()[k]),
                setup.angle_tables[k]
                    .as_ref()
                    .is_some_and(|t| t.edges_expected),
            )),
            AxisTable::Atmosphere => None,
        }
    }
}

/// Integration state at one instant.
#[derive(Clone)]
struct Point {
    t: f64,
    tp: f64,
    y: Y,
    f: Y,
    /// The quadratures' integrands here (for the next step's trapezoid).
    integ: [f64; Quad::N],
    /// Every quantity of the instant; `ctx.quad` the quadratures up to here.
    ctx: Ctx,
}

impl Simulator {
    /// Compiles a validated problem.
    pub fn new(problem: Problem) -> Self {
        let p = &problem.planet;
        let l = &problem.launch;
        let (lat, lon, az) = (l.latitude_rad, l.longitude_rad, l.azimuth_rad);
        let neu = |[n, e, u]: [f64; 3]| {
            let (north, east, up) = crate::models::planet::Planet::ned_axes(lat, lon);
            north * n + east * e + up * u
        };
        let (r0, v0) = match l.velocity {
            InitialVelocity::Orbit {
                position_m,
                velocity_mps,
            } => (Vector3::from(position_m), Vector3::from(velocity_mps)),
            ref other => {
                let r0 = p.geodetic_to_fixed(lat, lon, l.altitude_m);
                let v0 = match other {
                    InitialVelocity::Inertial(v) => neu(*v),
                    InitialVelocity::Relative(v) => p.omega().cross(&r0) + neu(*v),
                    _ => p.omega().cross(&r0),
                };
                (r0, v0)
            }
        };
        let (sl, cl) = lat.sin_cos();
        let (so, co) = lon.sin_cos();
        let (sa, ca) = az.sin_cos();
        let xl = Vector3::new(cl * co, cl * so, sl);
        let yl = Vector3::new(sl * co * sa - ca * so, ca * co + sa * sl * so, -sa * cl);
        let zl = Vector3::new(-sa * so - ca * sl * co, sa * co - ca * sl * so, ca * cl);
        let launch_axes = Matrix3::from_rows(&[xl.transpose(), yl.transpose(), zl.transpose()]);
        let env = Env {
            planet: problem.planet.clone(),
            atmosphere: problem.atmosphere.clone(),
            wind: problem.wind.clone(),
            launch_axes,
            launch_site_unit: r0 / r0.norm(),
        };
        let mut setups: Vec<PhaseSetup> = Vec::with_capacity(problem.phases.len());
        let mut phase_setup = Vec::with_capacity(problem.phases.len());
        let mut structure_mass_kg = Vec::with_capacity(problem.phases.len());
        for (i, ph) in problem.phases.iter().enumerate() {
            let v = &problem.vehicles[ph.vehicle];
            // Masses dropped by this vehicle since it was switched to.
            let same_vehicle = problem.phases[..=i]
                .iter()
                .rev()
                .take_while(|p| p.vehicle == ph.vehicle);
            let dropped: f64 = same_vehicle
                .flat_map(|p| p.jettison.iter().map(|j| j.mass_kg))
                .sum();
            structure_mass_kg.push(v.structure_mass_kg - dropped);
            let alike = |q: &crate::problem::Phase| {
                q.vehicle == ph.vehicle
                    && q.engines == ph.engines
                    && q.throttle.table() == ph.throttle.table()
                    && q.max_dynamic_pressure_pa.is_finite()
                        == ph.max_dynamic_pressure_pa.is_finite()
                    && q.steering.mode == ph.steering.mode
                    && (0..3).all(|k| match (&q.steering.angles[k], &ph.steering.angles[k]) {
                        (AngleLaw::Table(a), AngleLaw::Table(b)) => a == b,
                        (AngleLaw::Table(_), _) | (_, AngleLaw::Table(_)) => false,
                        _ => true,
                    })
            };
            if let Some(j) = problem.phases[..i].iter().position(alike) {
                phase_setup.push(phase_setup[j]);
                continue;
            }
            phase_setup.push(setups.len());
            let mut axes: Vec<Axis> = v.aero.axes().cloned().collect();
            let n_aero_axes = axes.len();
            if let Some(t) = ph.throttle.table() {
                axes.extend(t.axes.iter().cloned());
            }
            let mut angle_axes = [0; 3];
            let angle_tables: [Option<Table>; 3] =
                std::array::from_fn(|k| match &ph.steering.angles[k] {
                    AngleLaw::Table(t) => {
                        let axis = Axis {
                            var: t.var,
                            breakpoints: t.breakpoints.clone(),
                        };
                        angle_axes[k] = axes.len();
                        axes.push(axis.clone());
                        Some(Table {
                            axes: vec![axis],
                            data: t.angles_deg.clone(),
                            extrapolate: if t.linear {
                                Extrapolate::Linear
                            } else {
                                Extrapolate::Clamp
                            },
                            edges_expected: t.edges_expected,
                        })
                    }
                    _ => None,
                });
            let layers = if ph.max_dynamic_pressure_pa.is_finite() {
                env.atmosphere.gradient_breakpoints()
            } else {
                Vec::new()
            };
            let density_axis = (!layers.is_empty()).then(|| {
                axes.push(Axis {
                    var: crate::state::Var::Altitude,
                    breakpoints: layers,
                });
                axes.len() - 1
            });
            let axis_primary = (0..axes.len())
                .map(|k| axes.iter().position(|a| *a == axes[k]).unwrap_or(k))
                .collect();
            setups.push(PhaseSetup {
                propulsion: PropulsionSet::of(ph.engines.iter().map(|&e| &v.engines[e])),
                axes,
                n_aero_axes,
                angle_tables,
                angle_axes,
                axis_primary,
                density_axis,
            });
        }
        let prop0 = problem
            .phases
            .first()
            .map(|ph| problem.vehicles[ph.vehicle].propellant_mass_kg)
            .unwrap_or(0.0);
        let y0 = [r0.x, r0.y, r0.z, v0.x, v0.y, v0.z, prop0];
        Simulator {
            problem,
            env,
            setups,
            phase_setup,
            structure_mass_kg,
            y0,
            step_limit: RUN_STEP_LIMIT,
        }
    }

    /// The simulator with at most `steps` integration steps per run (a
    /// caller that knows what a run should cost cuts runaways off sooner).
    pub fn with_step_limit(mut self, steps: usize) -> Simulator {
        self.step_limit = steps;
        self
    }

    /// The problem this simulator was built from.
    pub fn problem(&self) -> &Problem {
        &self.problem
    }

    /// Flies all phases.
    pub fn run(&self, opts: RunOptions) -> Result<Run, SimError> {
        self.fly(None, opts, None)
    }

    /// Flies all phases, and on a failure also keeps what was flown: the
    /// phases completed and, when recording, the trajectory up to the
    /// failure (for a CSV of a run that did not finish).
    pub fn run_partial(&self, opts: RunOptions) -> (Run, Option<SimError>) {
        let mut run = self.empty_run();
        let err = self.fly_into(&mut run, None, opts, None).err();
        (run, err)
    }

    fn empty_run(&self) -> Run {
        Run {
            status: RunStatus::Completed,
            phases: Vec::with_capacity(self.problem.phases.len()),
            trajectory: Vec::new(),
            record_stride: 1,
            since_recorded: 0,
            evaluations: 0,
            initial_speed_mps: Vector3::new(self.y0[3], self.y0[4], self.y0[5]).norm(),
        }
    }

    /// Flies from phase 0, or from the start of phase `first` of `kept`;
    /// pushes the state at each phase start to `starts` when given.
    fn fly(
        &self,
        from: Option<(&Kept, usize)>,
        opts: RunOptions,
        starts: Option<&mut Vec<PhaseStart>>,
    ) -> Result<Run, SimError> {
        let mut run = self.empty_run();
        self.fly_into(&mut run, from, opts, starts)?;
        Ok(run)
    }

    /// [`Simulator::fly`] into `run`, which keeps what was flown when a
    /// phase fails.
    fn fly_into(
        &self,
        run: &mut Run,
        from: Option<(&Kept, usize)>,
        opts: RunOptions,
        mut starts: Option<&mut Vec<PhaseStart>>,
    ) -> Result<(), SimError> {
        let mut t = 0.0;
        let mut y = self.y0;
        let mut prev: Option<Ctx> = None;
        let mut first = 0;
        if let Some((kept, i)) = from {
            let s = &kept.starts[i];
            run.phases.extend_from_slice(&kept.phases[..i]);
            (t, y, prev, first) = (s.t, s.y, s.prev.clone(), i);
        }
        for (pi, phase) in self.problem.phases.iter().enumerate().skip(first) {
            if let Some(starts) = starts.as_deref_mut() {
                starts.push(PhaseStart {
                    t,
                    y,
                    prev: prev.clone(),
                });
            }
            let vehicle = &self.problem.vehicles[phase.vehicle];
            let setup = &self.setups[self.phase_setup[pi]];
            let structure_kg = self.structure_mass_kg[pi];
            if pi == 0 || phase.reload_propellant {
                y[6] = vehicle.propellant_mass_kg;
            }
            // Resolve c0 of each angle for continuity with the previous phase,
            // in the frame this phase flies its Euler angles in.
            let mut k = Ctx::default();
            k.kinematics(&self.env, structure_kg, t, 0.0, &y);
            let tangent = matches!(phase.steering.angles[2], AngleLaw::Tangent(_))
                && phase.steering.mode == crate::state::SteeringMode::Euler;
            let frame = if tangent {
                Frame::Fixed(k.phase_start_rows(&self.env))
            } else {
                match phase.steering.reference {
                    Reference::Launch => Frame::Launch,
                    Reference::LocalHorizontal => Frame::LocalHorizontal,
                    Reference::Velocity => Frame::Velocity,
                    Reference::RelativeVelocity => Frame::RelativeVelocity,
                }
            };
            let prev_angles = match (&prev, phase.steering.mode) {
                (None, _) => [0.0; 3],
                (Some(p), crate::state::SteeringMode::Euler) if frame == Frame::Launch => p.euler,
                (Some(p), crate::state::SteeringMode::Euler) => {
                    let rows = k.frame_rows(&self.env, &frame);
                    let (r, yw, pt) =
                        steering::euler_from_body_launch(&(p.body * rows.transpose()));
                    [r, yw, pt + std::f64::consts::FRAC_PI_2]
                }
                (Some(p), crate::state::SteeringMode::Aerodynamic) => {
                    let (sideslip, bank) = p.sideslip_bank();
                    [p.alpha, sideslip, bank]
                }
            };
            let laws: [ResolvedLaw; 3] = std::array::from_fn(|i| match &phase.steering.angles[i] {
                AngleLaw::Poly(a) => {
                    let scale = a.var.display_scale();
                    let c0 = a.c0.unwrap_or_else(|| {
                        let y_start = k.value(a.var, &self.env) * scale;
                        prev_angles[i].to_degrees() - a.varying_deg(y_start)
                    });
                    ResolvedLaw::Poly(ResolvedPoly {
                        var: a.var,
                        scale,
                        c: [c0, a.c[0], a.c[1], a.c[2]],
                    })
                }
                AngleLaw::Table(_) => ResolvedLaw::Table {
                    k: i,
                    axis: setup.angle_axes[i],
                },
                AngleLaw::Tangent(t) => ResolvedLaw::Tangent(*t),
            });
            let propulsion = &setup.propulsion;
            let clamps = !matches!(phase.throttle, crate::problem::ThrottleLaw::Constant(_))
                || phase.min_throttle > 0.0;
            let ph = PhaseRt {
                vehicle,
                structure_mass_kg: structure_kg,
                propulsion,
                mode: phase.steering.mode,
                laws,
                angle_tables: &setup.angle_tables,
                frame,
                singular_after_s: match &phase.steering.angles[2] {
                    AngleLaw::Tangent(t) if tangent => {
                        t.singular_after_s().unwrap_or(f64::INFINITY)
                    }
                    _ => f64::INFINITY,
                },
                throttle: &phase.throttle,
                min_throttle: phase.min_throttle,
                max_sensed_acceleration_mps2: phase.max_sensed_acceleration_mps2,
                max_dynamic_pressure_pa: phase.max_dynamic_pressure_pa,
                burning: propulsion.has_engines() && y[6] > 0.0 && !phase.throttle.is_off(),
                t_start_s: t,
                integrator: phase.integrator,
                frozen: false,
                axes: &setup.axes,
                n_aero_axes: setup.n_aero_axes,
                segments: vec![0; setup.axes.len()],
                axis_primary: &setup.axis_primary,
                limiting: [false; 3],
                density_axis: setup.density_axis,
                clamps,
                clamp_high: false,
            };
            let quad0 = prev.as_ref().map_or([0.0; Quad::N], |c| c.quad);
            let (outcome, end) = self.fly_phase(pi, ph, (t, y, quad0), run, opts)?;
            t = end.t;
            y = end.y;
            prev = Some(end.ctx);
            let stop = match outcome.reason {
                EndReason::Event { .. } => false,
                EndReason::TimeLimit { .. } => {
                    run.status = RunStatus::PhaseTimeLimit;
                    true
                }
                EndReason::GroundImpact => {
                    run.status = RunStatus::GroundImpact;
                    true
                }
            };
            run.phases.push(outcome);
            if stop {
                break;
            }
        }
        // The Δv budget closes to a few m/s when the integration is
        // accurate (the library: 4 m/s at most); a step long against the
        // flight leaves it open by hundreds while the run looks complete.
        if let Some((ideal, losses, gain)) = run.delta_v_budget() {
            let budget = ideal - losses.iter().sum::<f64>();
            let miss = (budget - gain).abs();
            if miss > (DELTA_V_MISS * ideal.abs()).max(DELTA_V_MISS_MPS)
                && let Some(last) = run.phases.last_mut()
            {
                last.warnings.push(format!(
                    "the Δv budget ({budget:.1} m/s) misses the inertial speed gained ({gain:.1} m/s) by {miss:.1} m/s: the integration is inaccurate; shorten step_s (dopri5: tolerance or max_step_s)"
                ));
            }
        }
        Ok(())
    }
}

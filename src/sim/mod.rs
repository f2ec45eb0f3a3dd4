//! The simulator: compiles a [`Problem`] into an immutable, `Sync` [`Simulator`]
//! and flies it phase by phase. Knows nothing of optimization.
//!
//! Each phase is integrated with fixed-step RK4 (POST's method) or adaptive
//! Dormand–Prince 5(4). A phase ends when one of its end conditions is met;
//! crossings are located by iterating the last step (inverse quadratic
//! interpolation on the step length, bracketed, with Illinois regula falsi
//! as the fallback; to ~1e-12 of the step), so event states are smooth
//! functions of the inputs. Time-like events shorten the step to land exactly.
//! Propellant depletion is located the same way and shuts the engines down;
//! ground impact and a phase's time limit end the run with a status.

pub mod ctx;
pub mod orbit;
pub mod steering;

use nalgebra::{Matrix3, Vector3};

use crate::models::propulsion::PropulsionSet;
use crate::problem::{Direction, Integrator, Problem};
use crate::state::{N_VARS, Var};
use ctx::{Ctx, Env, PhaseRt, Y};
use steering::ResolvedPoly;

/// An inertial speed no flight from a planet reaches (Earth escape is 11.2
/// km/s, a heliocentric orbit at 1 AU 30 km/s): a state beyond it is a
/// diverged integration, not a trajectory.
pub const DIVERGED_SPEED_MPS: f64 = 1e5;

/// A simulation that could not be completed (the optimizer can step back from it).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The state became NaN or infinite.
    #[error("state became non-finite in phase '{phase}' at t = {time_s:.3} s")]
    NonFinite {
        /// Phase name.
        phase: String,
        /// Time of the failure.
        time_s: f64,
    },
    /// The vehicle mass fell to zero or below.
    #[error("mass is not positive ({mass_kg:.3} kg) in phase '{phase}' at t = {time_s:.3} s")]
    NonPositiveMass {
        /// Phase name.
        phase: String,
        /// Time of the failure.
        time_s: f64,
        /// The mass reached.
        mass_kg: f64,
    },
    /// The inertial speed passed [`DIVERGED_SPEED_MPS`]: a fixed step far too
    /// long for the dynamics there (a dive into dense air at hundreds of g),
    /// where RK4 blows up instead of giving a state to report.
    #[error(
        "the integration diverged in phase '{phase}' at t = {time_s:.3} s (inertial speed {speed_mps:.3e} m/s): the step is too long for the dynamics there; shorten step_s"
    )]
    Diverged {
        /// Phase name.
        phase: String,
        /// Time of the failure.
        time_s: f64,
        /// The speed reached.
        speed_mps: f64,
    },
    /// The adaptive step fell below its floor.
    #[error("step size collapsed to {step_s:e} s in phase '{phase}' at t = {time_s:.3} s")]
    StepTooSmall {
        /// Phase name.
        phase: String,
        /// Time of the failure.
        time_s: f64,
        /// The step reached.
        step_s: f64,
    },
    /// A phase needed more steps than the safety limit.
    #[error("more than {limit} integration steps in phase '{phase}'")]
    TooManySteps {
        /// Phase name.
        phase: String,
        /// The step limit.
        limit: usize,
    },
    /// Table segments or the autothrottle switched more often in one phase
    /// than the safety limit (a mode chattering on its boundary).
    #[error("more than {limit} mode switches in phase '{phase}' (chattering at t = {time_s} s)")]
    TooManySwitches {
        /// Phase name.
        phase: String,
        /// The switch limit.
        limit: usize,
        /// Time of the last switch.
        time_s: f64,
    },
}

/// Why a phase ended.
#[derive(Clone, Debug, PartialEq)]
pub enum EndReason {
    /// End condition number `index` of the phase was met.
    Event {
        /// Position in the phase's `end` list.
        index: usize,
        /// The variable that reached its value.
        var: Var,
        /// The value (SI).
        value: f64,
    },
    /// The phase reached its maximum duration.
    TimeLimit {
        /// The limit.
        max_duration_s: f64,
    },
    /// Altitude reached zero while descending.
    GroundImpact,
}

impl std::fmt::Display for EndReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EndReason::Event { var, value, .. } => {
                write!(f, "{} = {}", var.key(), value * var.display_scale())
            }
            EndReason::TimeLimit { max_duration_s } => write!(f, "time limit ({max_duration_s} s)"),
            EndReason::GroundImpact => write!(f, "ground impact"),
        }
    }
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunStatus {
    /// Every phase ended by one of its end conditions.
    Completed,
    /// The vehicle hit the ground.
    GroundImpact,
    /// A phase ran into its maximum duration.
    PhaseTimeLimit,
}

impl RunStatus {
    /// Short lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            RunStatus::Completed => "completed",
            RunStatus::GroundImpact => "ground_impact",
            RunStatus::PhaseTimeLimit => "phase_time_limit",
        }
    }
}

/// All catalogue values at one instant (SI).
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    /// Every catalogue variable, SI, indexed by `Var::index`.
    pub values: [f64; N_VARS],
}

impl Snapshot {
    /// SI value.
    pub fn get(&self, var: Var) -> f64 {
        self.values[var.index()]
    }
    /// Value in the unit of the variable's key.
    pub fn display(&self, var: Var) -> f64 {
        self.values[var.index()] * var.display_scale()
    }
}

/// The outcome of one phase.
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseOutcome {
    /// Phase name.
    pub name: String,
    /// Why it ended.
    pub reason: EndReason,
    /// The state at its end.
    pub end: Snapshot,
    /// Integration steps taken.
    pub steps: usize,
}

/// One recorded trajectory point.
#[derive(Clone, Debug, PartialEq)]
pub struct TrajectoryPoint {
    /// Index of the phase the point belongs to.
    pub phase: usize,
    /// Every catalogue variable, SI.
    pub values: [f64; N_VARS],
}

/// Result of one simulation.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    /// How the run ended.
    pub status: RunStatus,
    /// The phases flown, in order.
    pub phases: Vec<PhaseOutcome>,
    /// Empty unless recording was asked for.
    pub trajectory: Vec<TrajectoryPoint>,
    /// Derivative evaluations used.
    pub evaluations: usize,
}

impl Run {
    /// The state at the end of the run.
    pub fn final_state(&self) -> Option<&Snapshot> {
        self.phases.last().map(|p| &p.end)
    }
    /// The end state of the phase called `name`.
    pub fn phase_end(&self, name: &str) -> Option<&Snapshot> {
        self.phases.iter().find(|p| p.name == name).map(|p| &p.end)
    }
}

/// The state at the start of one phase of a run.
#[derive(Clone, Debug)]
pub struct PhaseStart {
    t: f64,
    y: Y,
    /// The previous phase's end (steering continuity).
    prev: Option<Ctx>,
}

/// What a run keeps so that variations of its problem can be flown from
/// the first phase they change (see [`Simulator::run_reusing`]).
#[derive(Clone, Debug)]
pub struct Kept {
    phases: Vec<PhaseOutcome>,
    starts: Vec<PhaseStart>,
}

/// Run options.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunOptions {
    /// Record every integration step (for CSV output and plots).
    pub record: bool,
}

/// Safety net against runaway phases.
const MAX_STEPS_PER_PHASE: usize = 5_000_000;
/// Altitude within which a vehicle counts as standing on the ground.
const GROUND_TOLERANCE_M: f64 = 1e-3;
/// Safety limit on located mode switches per phase: a located switch costs
/// some forty derivative evaluations, so this bounds a chattering phase to
/// about a second instead of the step limit's minutes.
const MAX_SWITCHES_PER_PHASE: usize = 20_000;

#[derive(Clone, Copy, Debug, PartialEq)]
enum EvKind {
    End(usize),
    Depletion,
    Impact,
    TimeLimit,
    /// A table axis leaving its held segment (index into `Coefficients::axes`).
    Segment(usize),
    /// The autothrottle switching on or off.
    Throttle,
}

/// A table axis approaching a boundary of its held segment from inside
/// (`sign`·(value − boundary) < 0), with the curvature of its recent path.
struct Excursion {
    var: Var,
    sign: f64,
    boundary: f64,
    curvature: f64,
}

#[derive(Clone, Copy, Debug)]
struct Ev {
    kind: EvKind,
    var: Var,
    target: f64,
    dir: Direction,
}

fn crossed(g0: f64, g1: f64, dir: Direction) -> bool {
    let up = g0 < 0.0 && g1 >= 0.0;
    let down = g0 > 0.0 && g1 <= 0.0;
    match dir {
        Direction::Any => up || down,
        Direction::Increasing => up,
        Direction::Decreasing => down,
    }
}

/// The table axes watched for segment switches (each distinct axis once),
/// with their index and held segment.
fn watched_axes<'a>(
    ph: &'a PhaseRt,
) -> impl Iterator<Item = (usize, (&'a usize, &'a crate::models::aero::Axis))> {
    let axes = ph.segments.iter().zip(ph.vehicle.aero.axes());
    axes.enumerate().filter(|(k, _)| ph.axis_primary[*k] == *k)
}

/// The root in (0, h] of the parabola through `(t_p, g_p)` (t_p < 0),
/// `(0, g0)` and `(h, g1)`, g0 and g1 of opposite signs.
fn quadratic_root((t_p, g_p): (f64, f64), g0: f64, (h, g1): (f64, f64)) -> Option<f64> {
    // q(τ) = g0 + s·τ + c·τ²
    let c = ((g1 - g0) / h - (g0 - g_p) / -t_p) / (h - t_p);
    let s = (g1 - g0) / h - c * h;
    let disc = s * s - 4.0 * c * g0;
    if !(disc >= 0.0 && c.is_finite() && s.is_finite()) {
        return None;
    }
    let q = -0.5 * (s + disc.sqrt().copysign(s));
    let roots = [q / c, g0 / q];
    roots
        .into_iter()
        .filter(|r| *r > 0.0 && *r <= h)
        .min_by(f64::total_cmp)
}

fn is_time(var: Var) -> bool {
    matches!(var, Var::Time | Var::TimeSincePhase)
}

/// An immutable, compiled problem; cheap to run many times, shareable across threads.
#[derive(Clone, Debug)]
pub struct Simulator {
    problem: Problem,
    env: Env,
    propulsion: Vec<PropulsionSet>,
    /// Per vehicle, per table axis: the first axis with the same variable and
    /// breakpoints (its segment always equals that one's, so only the first
    /// is watched for switches).
    axis_primary: Vec<Vec<usize>>,
    y0: Y,
}

/// Integration state at one instant.
#[derive(Clone)]
struct Point {
    t: f64,
    tp: f64,
    y: Y,
    f: Y,
    ctx: Ctx,
}

impl Simulator {
    /// Compiles a validated problem.
    pub fn new(problem: Problem) -> Self {
        let p = &problem.planet;
        let l = &problem.launch;
        let (lat, lon, az) = (l.latitude_rad, l.longitude_rad, l.azimuth_rad);
        let r0 = p.geodetic_to_fixed(lat, lon, l.altitude_m);
        let v0 = match l.velocity_neu_mps {
            None => p.omega().cross(&r0),
            Some([n, e, u]) => {
                let (north, east, up) = crate::models::planet::Planet::ned_axes(lat, lon);
                north * n + east * e + up * u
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
        let propulsion = problem
            .vehicles
            .iter()
            .map(|v| PropulsionSet::new(&v.engines))
            .collect();
        let axis_primary = problem
            .vehicles
            .iter()
            .map(|v| {
                let axes: Vec<_> = v.aero.axes().collect();
                (0..axes.len())
                    .map(|k| axes.iter().position(|a| *a == axes[k]).unwrap_or(k))
                    .collect()
            })
            .collect();
        let prop0 = problem
            .phases
            .first()
            .map(|ph| problem.vehicles[ph.vehicle].propellant_mass_kg)
            .unwrap_or(0.0);
        let y0 = [r0.x, r0.y, r0.z, v0.x, v0.y, v0.z, prop0];
        Simulator {
            problem,
            env,
            propulsion,
            axis_primary,
            y0,
        }
    }

    /// The problem this simulator was built from.
    pub fn problem(&self) -> &Problem {
        &self.problem
    }

    /// Flies all phases.
    pub fn run(&self, opts: RunOptions) -> Result<Run, SimError> {
        self.fly(None, opts, None)
    }

    /// Flies all phases without recording (reusing what it shares with
    /// `base`, as [`Simulator::run_reusing`] does) and keeps the state at
    /// each phase start, for later runs to reuse.
    pub fn run_kept(&self, base: Option<(&Simulator, &Kept)>) -> Result<(Run, Kept), SimError> {
        let first = base.map_or(0, |(b, k)| self.shared_phases(b, k));
        let mut starts = Vec::with_capacity(self.problem.phases.len());
        let from = match base {
            Some((_, k)) if first > 0 => {
                starts.extend_from_slice(&k.starts[..first]);
                Some((k, first))
            }
            _ => None,
        };
        let run = self.fly(from, RunOptions::default(), Some(&mut starts))?;
        let kept = Kept {
            phases: run.phases.clone(),
            starts,
        };
        Ok((run, kept))
    }

    /// Flies this problem without recording, taking the phases it shares
    /// with `base` (everything outside the phases equal, and the phases
    /// before the first that differs) from `kept`, a [`Simulator::run_kept`]
    /// of `base`: the result is the same, bit for bit, as [`Simulator::run`]
    /// gives. `evaluations` counts only the derivative evaluations of the
    /// phases flown. Also returns the index of the first phase flown.
    pub fn run_reusing(&self, base: &Simulator, kept: &Kept) -> Result<(Run, usize), SimError> {
        let first = self.shared_phases(base, kept);
        if first == 0 {
            return Ok((self.run(RunOptions::default())?, 0));
        }
        let run = self.fly(Some((kept, first)), RunOptions::default(), None)?;
        Ok((run, first))
    }

    /// The phase [`Simulator::run_reusing`] would start flying at (0: all).
    pub fn shared_phases(&self, base: &Simulator, kept: &Kept) -> usize {
        let (a, b) = (&self.problem, &base.problem);
        let shared = if a.planet == b.planet
            && a.atmosphere == b.atmosphere
            && a.wind == b.wind
            && a.launch == b.launch
            && (std::sync::Arc::ptr_eq(&a.vehicles, &b.vehicles) || a.vehicles == b.vehicles)
        {
            a.phases
                .iter()
                .zip(&b.phases)
                .take_while(|(p, q)| p == q)
                .count()
        } else {
            0
        };
        shared.min(kept.starts.len().saturating_sub(1))
    }

    /// Flies from phase 0, or from the start of phase `first` of `kept`;
    /// pushes the state at each phase start to `starts` when given.
    fn fly(
        &self,
        from: Option<(&Kept, usize)>,
        opts: RunOptions,
        mut starts: Option<&mut Vec<PhaseStart>>,
    ) -> Result<Run, SimError> {
        let mut run = Run {
            status: RunStatus::Completed,
            phases: Vec::with_capacity(self.problem.phases.len()),
            trajectory: Vec::new(),
            evaluations: 0,
        };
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
            if pi == 0 || phase.reload_propellant {
                y[6] = vehicle.propellant_mass_kg;
            }
            // Resolve c0 of each angle for continuity with the previous phase.
            let mut k = Ctx::default();
            k.kinematics(&self.env, vehicle.structure_mass_kg, t, 0.0, &y);
            let prev_angles = match (&prev, phase.steering.mode) {
                (None, _) => [0.0; 3],
                (Some(p), crate::state::SteeringMode::Euler) => p.euler,
                (Some(p), crate::state::SteeringMode::Aerodynamic) => {
                    let (sideslip, bank) = p.sideslip_bank();
                    [p.alpha, sideslip, bank]
                }
            };
            let polys: [ResolvedPoly; 3] = std::array::from_fn(|i| {
                let a = &phase.steering.angles[i];
                let scale = a.var.display_scale();
                let c0 = a.c0.unwrap_or_else(|| {
                    let y_start = k.value(a.var, &self.env) * scale;
                    prev_angles[i].to_degrees() - a.varying_deg(y_start)
                });
                ResolvedPoly {
                    var: a.var,
                    scale,
                    c: [c0, a.c[0], a.c[1], a.c[2]],
                }
            });
            let propulsion = &self.propulsion[phase.vehicle];
            let mut ph = PhaseRt {
                vehicle,
                propulsion,
                mode: phase.steering.mode,
                polys,
                throttle: phase.throttle,
                max_sensed_acceleration_mps2: phase.max_sensed_acceleration_mps2,
                burning: propulsion.has_engines() && y[6] > 0.0 && phase.throttle > 0.0,
                t_start_s: t,
                integrator: phase.integrator,
                frozen: false,
                segments: vec![0; vehicle.aero.axes().count()],
                axis_primary: &self.axis_primary[phase.vehicle],
                limiting: false,
            };
            let (outcome, end) = self.fly_phase(pi, &mut ph, t, y, &mut run, opts)?;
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
        Ok(run)
    }

    /// The phase's events; time-like targets are converted to absolute time.
    fn events(&self, pi: usize, ph: &PhaseRt) -> Vec<Ev> {
        let phase = &self.problem.phases[pi];
        let abs = |var: Var, value: f64| {
            if var == Var::TimeSincePhase {
                ph.t_start_s + value
            } else {
                value
            }
        };
        let mut evs: Vec<Ev> = phase
            .ends
            .iter()
            .enumerate()
            .map(|(i, e)| Ev {
                kind: EvKind::End(i),
                var: e.var,
                target: abs(e.var, e.value),
                dir: e.direction,
            })
            .collect();
        if ph.burning {
            evs.push(Ev {
                kind: EvKind::Depletion,
                var: Var::PropellantMass,
                target: 0.0,
                dir: Direction::Decreasing,
            });
        }
        evs.push(Ev {
            kind: EvKind::Impact,
            var: Var::Altitude,
            target: 0.0,
            dir: Direction::Decreasing,
        });
        evs.push(Ev {
            kind: EvKind::TimeLimit,
            var: Var::TimeSincePhase,
            target: ph.t_start_s + phase.max_duration_s,
            dir: Direction::Increasing,
        });
        evs
    }

    /// Event function; time-like events compare absolute times, so that a
    /// step landed on the event time gives exactly zero.
    fn g(&self, ev: &Ev, p: &Point) -> f64 {
        if ev.kind == EvKind::Throttle {
            return p.ctx.throttle_switch;
        }
        match ev.var {
            Var::Time | Var::TimeSincePhase => p.t - ev.target,
            v => p.ctx.value(v, &self.env) - ev.target,
        }
    }

    fn check(&self, phase: &str, p: &Point) -> Result<(), SimError> {
        if !p.y.iter().all(|v| v.is_finite()) || !p.f.iter().all(|v| v.is_finite()) {
            return Err(SimError::NonFinite {
                phase: phase.to_string(),
                time_s: p.t,
            });
        }
        let speed_mps = (p.y[3] * p.y[3] + p.y[4] * p.y[4] + p.y[5] * p.y[5]).sqrt();
        if speed_mps > DIVERGED_SPEED_MPS {
            return Err(SimError::Diverged {
                phase: phase.to_string(),
                time_s: p.t,
                speed_mps,
            });
        }
        if p.ctx.mass_kg <= 0.0 {
            return Err(SimError::NonPositiveMass {
                phase: phase.to_string(),
                time_s: p.t,
                mass_kg: p.ctx.mass_kg,
            });
        }
        Ok(())
    }

    /// Sets the held modes (table segments, autothrottle) from the values at `p`.
    fn set_modes(&self, ph: &mut PhaseRt, p: &Point) {
        for (seg, axis) in ph.segments.iter_mut().zip(ph.vehicle.aero.axes()) {
            let xs = &axis.breakpoints;
            let x = p.ctx.value(axis.var, &self.env);
            // A located crossing usually lands exactly on the breakpoint: a tie
            // means the held segment is being left across that breakpoint.
            *seg = if !ph.frozen {
                crate::models::aero::segment(xs, x)
            } else if *seg < xs.len() && x == xs[*seg] {
                *seg + 1
            } else if *seg >= 1 && x == xs[*seg - 1] {
                *seg - 1
            } else {
                crate::models::aero::segment(xs, x)
            };
        }
        if ph.frozen {
            if p.ctx.throttle_switch > 0.0 {
                ph.limiting = !ph.limiting;
            }
        } else {
            let a_max = ph.max_sensed_acceleration_mps2;
            ph.limiting = ph.burning
                && a_max.is_finite()
                && ph.propulsion.onset(
                    ph.throttle,
                    a_max,
                    &p.ctx.aero_body_n,
                    p.ctx.atm.pressure_pa,
                    p.ctx.mass_kg,
                ) > 0.0;
        }
        ph.frozen = true;
    }

    /// Mode switches due between `cur` and `next`: an axis leaving its held
    /// segment (crossing the breakpoint on that side) or the autothrottle
    /// switching function turning positive.
    fn switches(&self, ph: &PhaseRt, next: &Point, out: &mut Vec<Ev>) {
        out.clear();
        for (k, (seg, axis)) in watched_axes(ph) {
            let xs = &axis.breakpoints;
            let now = crate::models::aero::segment(xs, next.ctx.value(axis.var, &self.env));
            if now != *seg {
                let (boundary, dir) = if now > *seg {
                    (xs[*seg], Direction::Increasing)
                } else {
                    (xs[*seg - 1], Direction::Decreasing)
                };
                out.push(Ev {
                    kind: EvKind::Segment(k),
                    var: axis.var,
                    target: boundary,
                    dir,
                });
            }
        }
        if next.ctx.throttle_switch > 0.0 {
            out.push(Ev {
                kind: EvKind::Throttle,
                var: Var::Throttle,
                target: 0.0,
                dir: Direction::Increasing,
            });
        }
    }

    fn fly_phase(
        &self,
        pi: usize,
        ph: &mut PhaseRt,
        t0: f64,
        y0: Y,
        run: &mut Run,
        opts: RunOptions,
    ) -> Result<(PhaseOutcome, Point), SimError> {
        let phase = &self.problem.phases[pi];
        let mut ctx = Ctx::default();
        // A first evaluation without held modes tells which modes hold at the start.
        ph.frozen = false;
        let f = ctx.eval(&self.env, ph, t0, 0.0, &y0);
        let mut cur = Point {
            t: t0,
            tp: 0.0,
            y: y0,
            f,
            ctx,
        };
        run.evaluations += 1;
        if phase.locate_switches {
            self.set_modes(ph, &cur);
            cur.f = cur.ctx.eval(&self.env, ph, t0, 0.0, &y0);
            run.evaluations += 1;
        }
        self.check(&phase.name, &cur)?;
        if opts.record {
            run.trajectory.push(TrajectoryPoint {
                phase: pi,
                values: cur.ctx.snapshot(&self.env),
            });
        }
        let mut evs = self.events(pi, ph);
        let finish = |reason: EndReason, p: Point, steps: usize| {
            let end = Snapshot {
                values: p.ctx.snapshot(&self.env),
            };
            Ok((
                PhaseOutcome {
                    name: phase.name.clone(),
                    reason,
                    end,
                    steps,
                },
                p,
            ))
        };
        // The reason for ending by the phase's end condition `j`.
        let end_condition = |j: usize| EndReason::Event {
            index: j,
            var: phase.ends[j].var,
            value: phase.ends[j].value,
        };
        // An end condition already exactly met (or a time already passed) ends the phase at once.
        for (i, e) in phase.ends.iter().enumerate() {
            let g = self.g(&evs[i], &cur);
            if g == 0.0 || (e.var == Var::Time && g > 0.0) {
                return finish(end_condition(i), cur, 0);
            }
        }
        let mut g_cur: Vec<f64> = evs.iter().map(|e| self.g(e, &cur)).collect();
        let mut pending: Vec<Ev> = Vec::with_capacity(ph.segments.len() + 1);
        let mut recheck: Vec<Ev> = Vec::with_capacity(ph.segments.len() + 1);
        let mut h_next = phase.step_s;
        let mut steps = 0usize;
        let mut switches = 0usize;
        let mut grid_k: u64 = 1;
        // RK4 grid steps split at located switches carry the truncation error
        // of the unsplit step (see `split_correction`): `split` holds the grid
        // step's start and the same pieces flown in its starting modes (`ph_l`).
        let correct = phase.locate_switches && matches!(ph.integrator, Integrator::Rk4);
        let mut ph_l = ph.clone();
        // Axes switched at once at the phase start (see below).
        let mut switched_at_start: Vec<usize> = Vec::with_capacity(ph.segments.len());
        let mut split: Option<(Point, Point, (f64, Y))> = None;
        // Table-axis values at the point before `cur` (time NaN: none yet).
        let mut t_prev = f64::NAN;
        let mut axis_prev = vec![0.0; ph.segments.len()];
        loop {
            steps += 1;
            if steps > MAX_STEPS_PER_PHASE {
                return Err(SimError::TooManySteps {
                    phase: phase.name.clone(),
                    limit: MAX_STEPS_PER_PHASE,
                });
            }
            // RK4 keeps the phase's step grid t0 + k·h: a located event or switch
            // shortens the next step back onto it, so switches that appear or
            // vanish with the inputs do not shift every later step.
            let mut h = h_next;
            if matches!(ph.integrator, Integrator::Rk4) {
                while t0 + grid_k as f64 * phase.step_s - cur.t <= 1e-12 * phase.step_s {
                    grid_k += 1;
                }
                h = t0 + grid_k as f64 * phase.step_s - cur.t;
            }
            // Land exactly on the nearest time-like event.
            let mut t_land = None;
            for e in &evs {
                if is_time(e.var) && e.target > cur.t && e.target - cur.t <= h {
                    h = e.target - cur.t;
                    t_land = Some(e.target);
                }
            }
            let (next, h_used, h_suggest) = self.step(ph, &cur, h, t_land, phase, run)?;
            self.check(&phase.name, &next)?;
            // The earliest of the events and mode switches crossed during the step.
            if phase.locate_switches {
                self.switches(ph, &next, &mut pending);
            }
            // An axis that starts its phase exactly on a breakpoint (α = 0 at
            // rest) and leaves it away from the segment first held switches
            // at once, before anything is flown. Once per axis: one whose
            // dynamics turn it back across (chattering) is located like any
            // other crossing.
            let at_once = pending.iter().find_map(|e| match e.kind {
                EvKind::Segment(k)
                    if cur.tp == 0.0
                        && self.g(e, &cur) == 0.0
                        && !switched_at_start.contains(&k) =>
                {
                    Some((k, e.dir))
                }
                _ => None,
            });
            if let Some((k, dir)) = at_once {
                switched_at_start.push(k);
                for (j, seg) in ph.segments.iter_mut().enumerate() {
                    if ph.axis_primary[j] == k {
                        *seg = if dir == Direction::Increasing {
                            *seg + 1
                        } else {
                            *seg - 1
                        };
                    }
                }
                cur.f = cur.ctx.eval(&self.env, ph, cur.t, cur.tp, &cur.y);
                run.evaluations += 1;
                g_cur.clear();
                g_cur.extend(evs.iter().map(|e| self.g(e, &cur)));
                continue;
            }
            let mut best: Option<(Ev, Point, f64)> = None;
            // A pending switch starts on the valid side of its boundary by
            // construction (a located switch may sit exactly on it).
            let start_side = |e: &Ev| {
                let g = self.g(e, &cur);
                if e.dir == Direction::Increasing {
                    g.min(-f64::MIN_POSITIVE)
                } else {
                    g.max(f64::MIN_POSITIVE)
                }
            };
            // A vehicle standing on the ground (altitude zero to rounding, as
            // on the pad) that sinks has hit it: an impact needs no height
            // to fall from.
            let on_ground = |e: &Ev, g0: f64| {
                if e.kind == EvKind::Impact && g0.abs() <= GROUND_TOLERANCE_M {
                    f64::MIN_POSITIVE
                } else {
                    g0
                }
            };
            let candidates = evs
                .iter()
                .zip(g_cur.iter().copied())
                .map(|(e, g0)| (e, on_ground(e, g0)))
                .chain(pending.iter().map(|e| (e, start_side(e))));
            for (e, g0) in candidates {
                let g1 = self.g(e, &next);
                if !crossed(g0, g1, e.dir) {
                    continue;
                }
                if is_time(e.var) && !matches!(e.kind, EvKind::Segment(_)) {
                    if best.as_ref().is_none_or(|b| b.2 > h_used) {
                        best = Some((*e, next.clone(), h_used));
                    }
                    continue;
                }
                let hb = best.as_ref().map_or(h_used, |b| b.2);
                let g_end = if hb < h_used {
                    self.g(e, &self.fixed_step(ph, &cur, hb, None, run))
                } else {
                    g1
                };
                if !crossed(g0, g_end, e.dir) {
                    continue;
                }
                // A table axis crossing over the whole step: the parabola
                // through the previous point, `cur` and `next` puts the
                // first probe far closer than the secant does.
                let first = match e.kind {
                    EvKind::Segment(k) if hb == h_used && t_prev.is_finite() => quadratic_root(
                        (t_prev - cur.t, axis_prev[k] - e.target),
                        g0,
                        (h_used, g_end),
                    ),
                    _ => None,
                };
                let (p, hs) = self.locate(ph, &cur, e, (g0, first), hb, g_end, run);
                best = Some((*e, p, hs));
            }
            // A table axis can leave its held segment and come back within the
            // step (its ends then agree): look for that before the earliest
            // crossing found, so such a pair appears with zero width.
            if phase.locate_switches && t_prev.is_finite() {
                let (hb, end) = best.as_ref().map_or((h_used, &next), |b| (b.2, &b.1));
                if let Some(found) =
                    self.hidden_excursion(ph, &cur, (t_prev, &axis_prev), end, hb, run)
                {
                    best = Some(found);
                }
            }
            // A held segment can be left and re-entered within one step (the
            // endpoints then agree): any axis found out of its segment at the
            // located point crossed earlier, so locate that crossing instead.
            if phase.locate_switches {
                let mut guard = 0;
                while let Some((hit, p, hp)) = &best {
                    guard += 1;
                    if guard > 2 * ph.segments.len() + 2 {
                        break;
                    }
                    self.switches(ph, p, &mut recheck);
                    let earlier = recheck
                        .iter()
                        .filter(|e| !(e.var == hit.var && e.target == hit.target))
                        .map(|e| (e, start_side(e)))
                        .find(|(e, g0)| crossed(*g0, self.g(e, p), e.dir));
                    let Some((e, g0)) = earlier else { break };
                    let (e, g_end, h1) = (*e, self.g(e, p), *hp);
                    let (q, hq) = self.locate(ph, &cur, &e, (g0, None), h1, g_end, run);
                    best = Some((e, q, hq));
                }
            }
            let Some((hit, mut p, _)) = best else {
                let mut next = next;
                if let Some((base, chain, unsplit)) = split.take() {
                    self.apply_split_correction(ph, &ph_l, &base, &chain, unsplit, &mut next, run);
                }
                if !pending.is_empty() {
                    // (Not expected: a held segment left without a sign change.)
                    let mut n = next;
                    self.set_modes(ph, &n);
                    n.f = n.ctx.eval(&self.env, ph, n.t, n.tp, &n.y);
                    run.evaluations += 1;
                    g_cur.clear();
                    g_cur.extend(evs.iter().map(|e| self.g(e, &n)));
                    self.remember(ph, &cur, &mut t_prev, &mut axis_prev);
                    cur = n;
                } else {
                    g_cur
                        .iter_mut()
                        .zip(&evs)
                        .for_each(|(g, e)| *g = self.g(e, &next));
                    self.remember(ph, &cur, &mut t_prev, &mut axis_prev);
                    cur = next;
                }
                h_next = h_suggest;
                if opts.record {
                    run.trajectory.push(TrajectoryPoint {
                        phase: pi,
                        values: cur.ctx.snapshot(&self.env),
                    });
                }
                continue;
            };
            // A switch located a hair after an event (the event's function
            // already past zero there, by rounding) is that event: flown on
            // as a switch, the crossing would be left behind and never seen.
            let at_switch = matches!(hit.kind, EvKind::Segment(_) | EvKind::Throttle);
            let passed = evs
                .iter()
                .zip(&g_cur)
                .find(|(e, g0)| at_switch && crossed(**g0, self.g(e, &p), e.dir))
                .map(|(e, _)| e.kind);
            let hit_kind = passed.unwrap_or(hit.kind);
            let switch = at_switch && passed.is_none();
            if switch && correct {
                // Fly this piece in the grid step's starting modes too.
                let piece_end = p.t;
                match &mut split {
                    None => {
                        ph_l.segments.copy_from_slice(&ph.segments);
                        ph_l.limiting = ph.limiting;
                        ph_l.burning = ph.burning;
                        ph_l.frozen = true;
                        // `p` is the located step from `cur` in these modes.
                        split = Some((cur.clone(), p.clone(), (next.t, next.y)));
                    }
                    Some((_, chain, _)) => {
                        *chain = self.rk4(&ph_l, chain, piece_end - chain.t, Some(piece_end), run);
                    }
                }
            } else if let Some((base, chain, unsplit)) = split.take() {
                self.apply_split_correction(ph, &ph_l, &base, &chain, unsplit, &mut p, run);
            }
            if opts.record {
                run.trajectory.push(TrajectoryPoint {
                    phase: pi,
                    values: p.ctx.snapshot(&self.env),
                });
            }
            if switch {
                switches += 1;
                if switches > MAX_SWITCHES_PER_PHASE {
                    return Err(SimError::TooManySwitches {
                        phase: phase.name.clone(),
                        limit: MAX_SWITCHES_PER_PHASE,
                        time_s: p.t,
                    });
                }
                // Change of held mode: continue from the located point.
                if hit.kind == EvKind::Throttle && p.ctx.throttle_switch <= 0.0 {
                    ph.limiting = !ph.limiting;
                }
                self.set_modes(ph, &p);
                p.f = p.ctx.eval(&self.env, ph, p.t, p.tp, &p.y);
                run.evaluations += 1;
                g_cur.clear();
                g_cur.extend(evs.iter().map(|e| self.g(e, &p)));
                self.remember(ph, &cur, &mut t_prev, &mut axis_prev);
                cur = p;
                h_next = h_suggest;
                continue;
            }
            // Which events are met at the located point: crossed, or their
            // function within 1e-9 of its change over the step from zero
            // (events on one variable, as an end on propellant and the
            // burnout, are located apart and land up to the location
            // tolerance from each other).
            let met: Vec<bool> = evs
                .iter()
                .zip(&g_cur)
                .map(|(e, g0)| {
                    let g = self.g(e, &p);
                    let tol = 1e-9 * (1.0 + e.target.abs()).max((g - g0).abs());
                    e.kind == hit_kind || crossed(*g0, g, e.dir) || g.abs() <= tol
                })
                .collect();
            let is_met = |k: EvKind| evs.iter().zip(&met).any(|(e, m)| *m && e.kind == k);
            let end_event = evs
                .iter()
                .zip(&met)
                .filter(|(_, m)| **m)
                .map(|(e, _)| e.kind)
                .find(|k| matches!(k, EvKind::End(_)));
            if let Some(EvKind::End(j)) = end_event {
                if is_met(EvKind::Depletion) {
                    p.y[6] = 0.0;
                }
                return finish(end_condition(j), p, steps);
            }
            if is_met(EvKind::Impact) {
                return finish(EndReason::GroundImpact, p, steps);
            }
            if is_met(EvKind::TimeLimit) {
                return finish(
                    EndReason::TimeLimit {
                        max_duration_s: phase.max_duration_s,
                    },
                    p,
                    steps,
                );
            }
            // Burnout inside the phase: engines off, continue (in the modes
            // of a switch located at the same instant).
            if at_switch {
                self.set_modes(ph, &p);
            }
            ph.burning = false;
            ph.limiting = false;
            p.y[6] = 0.0;
            p.f = p.ctx.eval(&self.env, ph, p.t, p.tp, &p.y);
            run.evaluations += 1;
            // An end condition the burnout itself meets (propellant at zero, a
            // thrust or acceleration dropping past its value) ends the phase.
            let ended = evs.iter().zip(&g_cur).find_map(|(e, g0)| match e.kind {
                EvKind::End(j) => {
                    let g = self.g(e, &p);
                    (g == 0.0 || crossed(*g0, g, e.dir)).then_some(j)
                }
                _ => None,
            });
            if let Some(j) = ended {
                return finish(end_condition(j), p, steps);
            }
            evs.retain(|e| e.kind != EvKind::Depletion);
            g_cur.clear();
            g_cur.extend(evs.iter().map(|e| self.g(e, &p)));
            self.remember(ph, &cur, &mut t_prev, &mut axis_prev);
            cur = p;
            h_next = h_suggest;
        }
    }

    /// Stores the time and table-axis values of `p` (the point before the next `cur`).
    fn remember(&self, ph: &PhaseRt, p: &Point, t_prev: &mut f64, values: &mut [f64]) {
        *t_prev = p.t;
        for (v, axis) in values.iter_mut().zip(ph.vehicle.aero.axes()) {
            *v = p.ctx.value(axis.var, &self.env);
        }
    }

    /// A table axis that leaves its held segment and returns within the step
    /// `cur → end` (`h`), both ends inside it: the entry crossing, located.
    /// Searched only where the parabola through the previous point, `cur` and
    /// `end` puts an extremum inside the step near a boundary.
    fn hidden_excursion(
        &self,
        ph: &PhaseRt,
        cur: &Point,
        prev: (f64, &[f64]),
        end: &Point,
        h: f64,
        run: &mut Run,
    ) -> Option<(Ev, Point, f64)> {
        let (t_prev, v_prev) = prev;
        let (t0, t1) = (cur.t, end.t);
        if !(t1 > t0 && t0 > t_prev) {
            return None;
        }
        let mut found: Option<(Ev, Point, f64)> = None;
        for (k, (seg, axis)) in watched_axes(ph) {
            let xs = &axis.breakpoints;
            let v0 = cur.ctx.value(axis.var, &self.env);
            let v1 = end.ctx.value(axis.var, &self.env);
            // q(t) = v0 + s·(t − t0) + c·(t − t0)² through the three points.
            let d = t1 - t0;
            let c = ((v1 - v0) / d - (v0 - v_prev[k]) / (t0 - t_prev)) / (t1 - t_prev);
            if c == 0.0 || !c.is_finite() {
                continue;
            }
            let s = (v1 - v0) / d - c * d;
            let t_ext = t0 - s / (2.0 * c);
            if !(t_ext > t0 && t_ext < t1) {
                continue;
            }
            let v_ext = v0 - s * s / (4.0 * c);
            let (boundary, sign) = if c < 0.0 {
                match xs.get(*seg) {
                    Some(b) => (*b, 1.0),
                    None => continue,
                }
            } else {
                match seg.checked_sub(1).and_then(|i| xs.get(i)) {
                    Some(b) => (*b, -1.0),
                    None => continue,
                }
            };
            let gap = |v: f64| sign * (v - boundary);
            // Outside by more than the parabola's own bulge: nothing hidden.
            if !(gap(v0) < 0.0 && gap(v1) < 0.0) || gap(v_ext) < -c.abs() * d * d {
                continue;
            }
            let h_lim = found.as_ref().map_or(h, |f| f.2);
            let shape = Excursion {
                var: axis.var,
                sign,
                boundary,
                curvature: c.abs(),
            };
            if let Some((tau, p)) = self.peak_search(ph, cur, &shape, h_lim, run) {
                let ev = Ev {
                    kind: EvKind::Segment(k),
                    var: axis.var,
                    target: boundary,
                    dir: if sign > 0.0 {
                        Direction::Increasing
                    } else {
                        Direction::Decreasing
                    },
                };
                let g0 = self.g(&ev, cur);
                let g1 = self.g(&ev, &p);
                let (q, hq) = self.locate(ph, cur, &ev, (g0, None), tau, g1, run);
                found = Some((ev, q, hq));
            }
        }
        found
    }

    /// Golden-section search of `(0, h)` for a point where `shape` reaches its
    /// boundary; gives up once the bracket is too short for the curvature to
    /// close the remaining gap.
    fn peak_search(
        &self,
        ph: &PhaseRt,
        cur: &Point,
        shape: &Excursion,
        h: f64,
        run: &mut Run,
    ) -> Option<(f64, Point)> {
        const INV_PHI: f64 = 0.618_033_988_749_894_8;
        let probe = |tau: f64, run: &mut Run| {
            let p = self.fixed_step(ph, cur, tau, None, run);
            let gap = shape.sign * (p.ctx.value(shape.var, &self.env) - shape.boundary);
            (gap, p)
        };
        let (mut a, mut b) = (0.0, h);
        let mut x1 = b - INV_PHI * (b - a);
        let mut x2 = a + INV_PHI * (b - a);
        let (mut f1, p) = probe(x1, run);
        if f1 >= 0.0 {
            return Some((x1, p));
        }
        let (mut f2, p) = probe(x2, run);
        if f2 >= 0.0 {
            return Some((x2, p));
        }
        for _ in 0..40 {
            if f1.max(f2) + 2.0 * shape.curvature * (b - a) * (b - a) < 0.0 {
                return None;
            }
            if f1 > f2 {
                b = x2;
                x2 = x1;
                f2 = f1;
                x1 = b - INV_PHI * (b - a);
                let (f, p) = probe(x1, run);
                if f >= 0.0 {
                    return Some((x1, p));
                }
                f1 = f;
            } else {
                a = x1;
                x1 = x2;
                f1 = f2;
                x2 = a + INV_PHI * (b - a);
                let (f, p) = probe(x2, run);
                if f >= 0.0 {
                    return Some((x2, p));
                }
                f2 = f;
            }
        }
        None
    }

    /// Adds to `end` (reached through pieces split at mode switches since
    /// `base`) the difference between one RK4 step `base → end` and the same
    /// pieces, both flown in the modes held at `base` (`ph_l`; `chain` is those
    /// pieces up to the last switch). The split step then has the truncation
    /// error of the unsplit one: a switch pair that appears with the inputs
    /// (a table axis dipping across a breakpoint) changes the result by the
    /// physics of the dip (∝ width³) instead of by moving RK4 nodes (∝ √ of
    /// the input change), which kept the results from being smooth.
    #[allow(clippy::too_many_arguments)]
    fn apply_split_correction(
        &self,
        ph: &PhaseRt,
        ph_l: &PhaseRt,
        base: &Point,
        chain: &Point,
        unsplit: (f64, Y),
        end: &mut Point,
        run: &mut Run,
    ) {
        let t_e = end.t;
        if t_e <= base.t {
            return;
        }
        // The unsplit step is the one first tried from `base`, unless an
        // event cut the grid step short.
        let full = if unsplit.0 == t_e {
            unsplit.1
        } else {
            self.rk4(ph_l, base, t_e - base.t, Some(t_e), run).y
        };
        let last = if t_e > chain.t {
            self.rk4(ph_l, chain, t_e - chain.t, Some(t_e), run)
        } else {
            chain.clone()
        };
        for ((y, f), l) in end.y.iter_mut().zip(&full).zip(&last.y) {
            *y += f - l;
        }
        end.f = end.ctx.eval(&self.env, ph, end.t, end.tp, &end.y);
        run.evaluations += 1;
    }

    /// One accepted step of at most `h` (adaptive integrators may take less).
    /// Returns the new point, the step taken and the suggested next step.
    fn step(
        &self,
        ph: &PhaseRt,
        cur: &Point,
        h: f64,
        t_land: Option<f64>,
        phase: &crate::problem::Phase,
        run: &mut Run,
    ) -> Result<(Point, f64, f64), SimError> {
        match ph.integrator {
            Integrator::Rk4 => Ok((self.fixed_step(ph, cur, h, t_land, run), h, phase.step_s)),
            Integrator::DormandPrince {
                rel_tol,
                max_step_s,
            } => {
                let mut h = h.min(max_step_s);
                let mut land =
                    t_land.filter(|tl| (tl - cur.t - h).abs() <= 1e-12 * tl.abs().max(1.0));
                loop {
                    let (p, err) = self.fixed_step_dp(ph, cur, h, land, rel_tol, run);
                    let factor = if err > 0.0 {
                        (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
                    } else {
                        5.0
                    };
                    if err <= 1.0 {
                        return Ok((p, h, (h * factor).min(max_step_s)));
                    }
                    h *= factor.min(0.9);
                    land = None;
                    if h < 1e-10 * cur.t.abs().max(1.0) {
                        return Err(SimError::StepTooSmall {
                            phase: phase.name.clone(),
                            time_s: cur.t,
                            step_s: h,
                        });
                    }
                }
            }
        }
    }

    /// One step of exactly `h` with the phase's integrator (no error control).
    fn fixed_step(
        &self,
        ph: &PhaseRt,
        cur: &Point,
        h: f64,
        t_land: Option<f64>,
        run: &mut Run,
    ) -> Point {
        match ph.integrator {
            Integrator::Rk4 => self.rk4(ph, cur, h, t_land, run),
            Integrator::DormandPrince { rel_tol, .. } => {
                self.fixed_step_dp(ph, cur, h, t_land, rel_tol, run).0
            }
        }
    }

    /// The point reached at the end of a step, evaluated in the scratch
    /// context of the step's stages (`ctx`, every field overwritten).
    #[allow(clippy::too_many_arguments)]
    fn end_point(
        &self,
        ph: &PhaseRt,
        cur: &Point,
        h: f64,
        t_land: Option<f64>,
        y: Y,
        mut ctx: Ctx,
        run: &mut Run,
    ) -> Point {
        let t = t_land.unwrap_or(cur.t + h);
        let tp = t - ph.t_start_s;
        let f = ctx.eval(&self.env, ph, t, tp, &y);
        run.evaluations += 1;
        Point { t, tp, y, f, ctx }
    }

    fn rk4(&self, ph: &PhaseRt, cur: &Point, h: f64, t_land: Option<f64>, run: &mut Run) -> Point {
        let mut c = cur.ctx.clone();
        let (t, tp, y) = (cur.t, cur.tp, &cur.y);
        let k1 = &cur.f;
        let add = |a: &Y, k: &Y, s: f64| -> Y { std::array::from_fn(|i| a[i] + s * k[i]) };
        let k2 = c.eval(
            &self.env,
            ph,
            t + 0.5 * h,
            tp + 0.5 * h,
            &add(y, k1, 0.5 * h),
        );
        let k3 = c.eval(
            &self.env,
            ph,
            t + 0.5 * h,
            tp + 0.5 * h,
            &add(y, &k2, 0.5 * h),
        );
        let k4 = c.eval(&self.env, ph, t + h, tp + h, &add(y, &k3, h));
        run.evaluations += 3;
        let y1: Y =
            std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        self.end_point(ph, cur, h, t_land, y1, c, run)
    }

    /// Dormand–Prince 5(4) step of exactly `h`; returns the 5th-order point and
    /// the scaled error norm (≤ 1 accepts).
    fn fixed_step_dp(
        &self,
        ph: &PhaseRt,
        cur: &Point,
        h: f64,
        t_land: Option<f64>,
        rel_tol: f64,
        run: &mut Run,
    ) -> (Point, f64) {
        const A: [[f64; 6]; 6] = [
            [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
            [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
            [
                19372.0 / 6561.0,
                -25360.0 / 2187.0,
                64448.0 / 6561.0,
                -212.0 / 729.0,
                0.0,
                0.0,
            ],
            [
                9017.0 / 3168.0,
                -355.0 / 33.0,
                46732.0 / 5247.0,
                49.0 / 176.0,
                -5103.0 / 18656.0,
                0.0,
            ],
            [
                35.0 / 384.0,
                0.0,
                500.0 / 1113.0,
                125.0 / 192.0,
                -2187.0 / 6784.0,
                11.0 / 84.0,
            ],
        ];
        const C: [f64; 6] = [1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
        const E: [f64; 7] = [
            71.0 / 57600.0,
            0.0,
            -71.0 / 16695.0,
            71.0 / 1920.0,
            -17253.0 / 339200.0,
            22.0 / 525.0,
            -1.0 / 40.0,
        ];
        let mut c = cur.ctx.clone();
        let mut k = [[0.0f64; 7]; 7];
        k[0] = cur.f;
        let y = &cur.y;
        for s in 0..5 {
            let ys: Y =
                std::array::from_fn(|i| y[i] + h * (0..=s).map(|j| A[s][j] * k[j][i]).sum::<f64>());
            k[s + 1] = c.eval(&self.env, ph, cur.t + C[s] * h, cur.tp + C[s] * h, &ys);
        }
        run.evaluations += 5;
        let y5: Y =
            std::array::from_fn(|i| y[i] + h * (0..6).map(|j| A[5][j] * k[j][i]).sum::<f64>());
        let p = self.end_point(ph, cur, h, t_land, y5, c, run);
        k[6] = p.f;
        let err: Y = std::array::from_fn(|i| h * (0..7).map(|j| E[j] * k[j][i]).sum::<f64>());
        let scale = |a: f64, b: f64| 1e-9 * rel_tol + rel_tol * a.max(b);
        let ep = (err[0].powi(2) + err[1].powi(2) + err[2].powi(2)).sqrt();
        let ev = (err[3].powi(2) + err[4].powi(2) + err[5].powi(2)).sqrt();
        let r0 = (y[0].powi(2) + y[1].powi(2) + y[2].powi(2)).sqrt();
        let v0 = (y[3].powi(2) + y[4].powi(2) + y[5].powi(2)).sqrt();
        let e = (ep / scale(r0, r0))
            .max(ev / scale(v0, v0))
            .max(err[6].abs() / scale(y[6].abs() + ph.vehicle.structure_mass_kg, 0.0));
        (p, e)
    }

    /// The crossing of `ev` within (0, h1], by bracketed inverse quadratic
    /// interpolation on the step length (through the bracket's ends and the
    /// point last dropped from it), Illinois regula falsi where it has no
    /// usable estimate; `first`, when given, is the first probe (a table
    /// axis's parabola through the last three points). Each probe is one
    /// step from `cur`. Returns the point just past (or on) the crossing:
    /// to 1e-12 of the step for events, whose located state is a result; to
    /// 1e-7 for mode switches, where a switch δt late changes the state by
    /// the table's change of slope times δt² (RK4's own error is far larger).
    #[allow(clippy::too_many_arguments)]
    fn locate(
        &self,
        ph: &PhaseRt,
        cur: &Point,
        ev: &Ev,
        (g0, first): (f64, Option<f64>),
        h1: f64,
        g1: f64,
        run: &mut Run,
    ) -> (Point, f64) {
        let switch = matches!(ev.kind, EvKind::Segment(_) | EvKind::Throttle);
        let tol = if switch { 1e-7 * h1 } else { 1e-12 * h1 };
        let (mut a, mut ga) = (0.0, g0);
        let (mut b, mut gb) = (h1, g1);
        // g at b and at a without Illinois' halving, for the secant's
        // distances from them to the root.
        let (mut gb_true, mut ga_true) = (g1, g0);
        let mut pb: Option<Point> = None;
        let mut dropped: Option<(f64, f64)> = None;
        let mut side = 0i8;
        for _ in 0..100 {
            if gb == 0.0 || (b - a) <= tol {
                break;
            }
            let mut h = match first {
                Some(h) if pb.is_none() && a == 0.0 && h > 0.0 && h < b => h,
                _ => b - gb * (b - a) / (gb - ga),
            };
            // A negligible value at b: b is the root. A negligible value at a
            // reached by iterating: the root is just past a, so step twice the
            // secant distance from a to land on the crossed side. Bisect when
            // the secant is unusable: outside the bracket, or a crossing that
            // starts exactly on its boundary (a = 0, g clamped). A switch
            // counts the values as negligible by the time to the root.
            let (near_b, near_a) = if switch && pb.is_some() && a > 0.0 {
                let per_g = (b - a) / (gb_true - ga_true).abs();
                (
                    gb_true.abs() * per_g <= tol,
                    ga_true.abs() * per_g <= 0.5 * tol,
                )
            } else {
                (
                    gb.abs() < 1e-10 * ga.abs(),
                    ga.abs() < 1e-10 * gb.abs() && a > 0.0,
                )
            };
            if near_b {
                break;
            }
            if near_a {
                let past = -2.0 * ga * (b - a) / (gb - ga);
                h = a + past.max(0.25e-12 * h1).min(0.5 * (b - a));
            } else if ga.abs() < 1e-10 * gb.abs() {
                h = 0.5 * (a + b);
            } else {
                // Inverse quadratic interpolation through the bracket's ends
                // and the point last dropped from it, where it lands inside.
                if let Some((c, gc)) = dropped {
                    let (fa, fb) = (ga_true, gb_true);
                    if fa != fb && fa != gc && fb != gc {
                        let q = a * fb * gc / ((fa - fb) * (fa - gc))
                            + b * fa * gc / ((fb - fa) * (fb - gc))
                            + c * fa * fb / ((gc - fa) * (gc - fb));
                        // A switch's probe is aimed half a tolerance past
                        // the estimate, so that a converged estimate lands on
                        // the crossed side.
                        if q > a && q < b {
                            h = if switch && a > 0.0 {
                                (q + 0.5 * tol).min(0.5 * (q + b))
                            } else {
                                q
                            };
                        }
                    }
                }
                if !(h > a && h < b) {
                    h = 0.5 * (a + b);
                }
            }
            let p = self.fixed_step(ph, cur, h, None, run);
            let g = self.g(ev, &p);
            if crossed(ga, g, Direction::Any) || g == 0.0 {
                dropped = Some((b, gb_true));
                b = h;
                gb = g;
                gb_true = g;
                pb = Some(p);
                if side == -1 {
                    ga *= 0.5;
                }
                side = -1;
            } else {
                dropped = Some((a, ga_true));
                a = h;
                ga = g;
                ga_true = g;
                if side == 1 {
                    gb *= 0.5;
                }
                side = 1;
            }
        }
        let p = match pb {
            Some(p) => p,
            None => self.fixed_step(ph, cur, b, None, run),
        };
        (p, b)
    }
}

//! What a simulation gives: the run (how it ended, the phases flown with
//! their end states, the recorded trajectory) or the error that stopped it.

use crate::state::{N_VARS, Var};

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
    #[error(
        "step size collapsed to {step_s:e} s in phase '{phase}' at t = {time_s:.3} s: the state changes there faster than any step follows (an attitude that flips, a mode that chatters); `simulate --csv` writes the flight up to there"
    )]
    StepTooSmall {
        /// Phase name.
        phase: String,
        /// Time of the failure.
        time_s: f64,
        /// The step reached.
        step_s: f64,
    },
    /// A run needed more integration steps than its limit.
    #[error(
        "the run needed more than {limit} integration steps (phase '{phase}', t = {time_s:.3} s): the phase's step_s is too short for its length, or it never reaches its end condition"
    )]
    TooManySteps {
        /// Phase name.
        phase: String,
        /// The run's step limit.
        limit: usize,
        /// Where the limit was reached.
        time_s: f64,
    },
    /// A bilinear-tangent pitch whose denominator c + d·t reached zero: the
    /// commanded attitude flips by 180°.
    #[error(
        "phase '{phase}', steering.pitch: the tangent law's denominator c + d·t reaches zero {time_s:.3} s into the phase, where the pitch would flip by 180°: keep d > −c / (the phase's duration)"
    )]
    SteeringSingular {
        /// Phase name.
        phase: String,
        /// Time since the phase began.
        time_s: f64,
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
                write!(
                    f,
                    "{} = {}",
                    var.key(),
                    as_given(value * var.display_scale())
                )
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
    /// The table lookups that left their tables' range in the phase.
    pub table_edges: Vec<TableEdge>,
    /// What a user should know about how the phase was flown.
    pub warnings: Vec<String>,
}

/// A table lookup beyond the table's breakpoints during a phase (clamped
/// or extrapolated, as the table says).
#[derive(Clone, Debug, PartialEq)]
pub struct TableEdge {
    /// Which table (`vehicle 'stage1' aero.cl`, or the phase's `throttle`,
    /// `steering.pitch`, ...).
    pub table: String,
    /// The table's `extrapolate` was given: its user expected this.
    pub expected: bool,
    /// The axis that left.
    pub axis: Var,
    /// The axis's range (SI).
    pub range: (f64, f64),
    /// The farthest it went below the first breakpoint (SI; 0: never).
    pub below: f64,
    /// The farthest it went above the last breakpoint (SI; 0: never).
    pub above: f64,
    /// How long it was outside (the parts of steps beyond the breakpoints,
    /// the axis taken linear over a step).
    pub duration_s: f64,
    /// When it first was.
    pub first_time_s: f64,
}

impl std::fmt::Display for TableEdge {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let k = self.axis.display_scale();
        let unit = match self.axis.unit() {
            "-" => String::new(),
            u => format!(" {u}"),
        };
        let (lo, hi) = (as_given(self.range.0 * k), as_given(self.range.1 * k));
        write!(
            f,
            "{}: {} left its breakpoints [{lo}, {hi}]{unit}",
            self.table,
            self.axis.key()
        )?;
        if self.below > 0.0 {
            write!(f, ", up to {}{unit} below", amount(self.below * k))?;
        }
        if self.above > 0.0 {
            write!(f, ", up to {}{unit} above", amount(self.above * k))?;
        }
        write!(
            f,
            ", for {:.3} s from t = {:.3} s",
            self.duration_s, self.first_time_s
        )
    }
}

/// How far an axis went beyond its table: four decimals, or four
/// significant digits when that would print zero.
fn amount(x: f64) -> String {
    if x.abs() < 1e-3 {
        format!("{x:.3e}")
    } else {
        format!("{x:.4}")
    }
}

/// A value in display units rounded to ten significant digits: what the
/// file gave, not its round trip through radians (29.999999999999996).
fn as_given(x: f64) -> f64 {
    format!("{x:.9e}").parse().unwrap_or(x)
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
    /// Empty unless recording was asked for. Every step up to
    /// [`RECORD_LIMIT`] points; past that every other one is dropped (the
    /// phases' first and last points kept) and later steps are recorded
    /// at twice the stride, so that memory stays bounded however long the
    /// run.
    pub trajectory: Vec<TrajectoryPoint>,
    /// Steps per recorded point now (1 until the limit was first reached).
    pub record_stride: usize,
    /// Steps offered for recording since the last one kept.
    pub(crate) since_recorded: usize,
    /// Derivative evaluations used.
    pub evaluations: usize,
    /// The inertial speed at the start of the flight.
    pub initial_speed_mps: f64,
}

/// Recorded points a run keeps at most (some 100 MB of snapshots).
pub const RECORD_LIMIT: usize = 65_536;

impl Run {
    /// Whether the next step offered is to be recorded (at the stride).
    pub(crate) fn wants_step(&mut self) -> bool {
        self.since_recorded += 1;
        if self.since_recorded >= self.record_stride {
            self.since_recorded = 0;
            true
        } else {
            false
        }
    }

    /// Appends a recorded point, thinning the trajectory first when it is
    /// full: every other point goes, each phase's first and last stay, and
    /// the stride doubles.
    pub(crate) fn record(&mut self, point: TrajectoryPoint) {
        if self.trajectory.len() >= RECORD_LIMIT {
            let n = self.trajectory.len();
            let mut write = 0;
            let mut prev_phase = usize::MAX;
            for read in 0..n {
                let phase = self.trajectory[read].phase;
                let first = phase != prev_phase;
                let last = read + 1 == n || self.trajectory[read + 1].phase != phase;
                prev_phase = phase;
                if read % 2 == 0 || first || last {
                    self.trajectory.swap(write, read);
                    write += 1;
                }
            }
            self.trajectory.truncate(write);
            self.record_stride *= 2;
        }
        self.trajectory.push(point);
    }

    /// The Δv budget at the end of the run: (ideal, [gravity, drag,
    /// steering, back-pressure losses], the gain in inertial speed).
    pub fn delta_v_budget(&self) -> Option<(f64, [f64; 4], f64)> {
        let end = self.final_state()?;
        let losses = [
            Var::GravityLoss,
            Var::DragLoss,
            Var::SteeringLoss,
            Var::BackPressureLoss,
        ]
        .map(|v| end.get(v));
        let gain = end.get(Var::VelocityInertialNorm) - self.initial_speed_mps;
        Some((end.get(Var::IdealDeltaV), losses, gain))
    }

    /// Every phase's table edges, in flight order.
    pub fn table_edges(&self) -> impl Iterator<Item = (&str, &TableEdge)> {
        self.phases
            .iter()
            .flat_map(|p| p.table_edges.iter().map(move |e| (p.name.as_str(), e)))
    }

    /// Every phase's warnings, in flight order.
    pub fn warnings(&self) -> impl Iterator<Item = &str> {
        self.phases
            .iter()
            .flat_map(|p| p.warnings.iter().map(String::as_str))
    }

    /// The state at the end of the run.
    pub fn final_state(&self) -> Option<&Snapshot> {
        self.phases.last().map(|p| &p.end)
    }
    /// The end state of the phase called `name`.
    pub fn phase_end(&self, name: &str) -> Option<&Snapshot> {
        self.phases.iter().find(|p| p.name == name).map(|p| &p.end)
    }
}

/// Run options.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunOptions {
    /// Record every integration step (for CSV output and plots).
    pub record: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn end_values_print_as_the_file_gives_them() {
        let end = |var: Var, value_in_unit: f64| {
            EndReason::Event {
                index: 0,
                var,
                value: value_in_unit / var.display_scale(),
            }
            .to_string()
        };
        assert_eq!(
            end(Var::FlightPathInertial, 30.0),
            "flight_path_angle_inertial_deg = 30"
        );
        assert_eq!(end(Var::Time, 437.456932), "time_s = 437.456932");
        assert_eq!(end(Var::Altitude, 92599.764), "altitude_m = 92599.764");
        assert_eq!(
            end(Var::DynamicPressure, 1e-7),
            "dynamic_pressure_pa = 0.0000001"
        );
    }
}

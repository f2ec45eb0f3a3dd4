//! Steering laws as data: what a phase commands (cubic polynomials of the
//! Euler angles relative to the launch frame, or of the aerodynamic angles),
//! read by the problem builder and flown by the simulator.

use super::vars::Var;

/// angle = c0 + c1·y + c2·y² + c3·y³ in degrees, y the variable in its key's unit.
/// `c0 = None` continues the angle from the end of the previous phase.
#[derive(Clone, Debug, PartialEq)]
pub struct AnglePoly {
    /// Independent variable of the polynomial.
    pub var: Var,
    /// Constant term; `None`: continue from the previous phase's angle.
    pub c0: Option<f64>,
    /// c1, c2, c3, in degrees per power of the variable in its key's unit.
    pub c: [f64; 3],
}

impl AnglePoly {
    /// Constant angle continued from the previous phase.
    pub fn hold() -> Self {
        AnglePoly {
            var: Var::TimeSincePhase,
            c0: None,
            c: [0.0; 3],
        }
    }

    /// The non-constant part c1·y + c2·y² + c3·y³ (degrees) at display value `y`.
    pub fn varying_deg(&self, y: f64) -> f64 {
        y * (self.c[0] + y * (self.c[1] + y * self.c[2]))
    }
}

/// What the three polynomials command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SteeringMode {
    /// [roll, yaw, pitch], inertial Euler angles relative to the launch frame.
    Euler,
    /// [alpha, sideslip, bank] relative to the air-relative velocity.
    Aerodynamic,
}

impl SteeringMode {
    /// The catalogue variables of the three angles, in polynomial order.
    pub fn angle_vars(self) -> [Var; 3] {
        match self {
            SteeringMode::Euler => [Var::Roll, Var::Yaw, Var::Pitch],
            SteeringMode::Aerodynamic => [Var::AlphaDeg, Var::Sideslip, Var::Bank],
        }
    }
}

/// A phase's steering law.
#[derive(Clone, Debug, PartialEq)]
pub struct Steering {
    /// Euler or aerodynamic angles.
    pub mode: SteeringMode,
    /// The three angles: roll, yaw, pitch (Euler) or alpha, sideslip, bank (aerodynamic).
    pub angles: [AnglePoly; 3],
}

impl Default for Steering {
    fn default() -> Self {
        Steering {
            mode: SteeringMode::Euler,
            angles: [AnglePoly::hold(), AnglePoly::hold(), AnglePoly::hold()],
        }
    }
}

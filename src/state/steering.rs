//! Steering laws as data: what a phase commands, read by the problem
//! builder and flown by the simulator. Each of the three angles (Euler
//! roll, yaw, pitch in a reference frame, or angle of attack, sideslip and
//! bank about the air-relative velocity) follows a cubic polynomial in a
//! state variable, a piecewise-linear table in one, or (pitch) the
//! bilinear-tangent law.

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

/// The angle (degrees) piecewise linear in a variable through
/// (`breakpoints[i]`, `angles_deg[i]`), breakpoints SI.
#[derive(Clone, Debug, PartialEq)]
pub struct AngleTable {
    /// The independent variable.
    pub var: Var,
    /// Its breakpoints, increasing, SI.
    pub breakpoints: Vec<f64>,
    /// The angle at each, degrees.
    pub angles_deg: Vec<f64>,
    /// Beyond the ends: the end interval's line continued (else held).
    pub linear: bool,
    /// `extrapolate` was given: leaving the breakpoints is expected (not
    /// noted in the summary).
    pub edges_expected: bool,
}

/// tan θ = (a + b·t)/(c + d·t), t the time since the phase began, θ the
/// pitch above the horizontal of the frame fixed at the phase's start (the
/// linear-tangent law when d = 0). The denominator must stay positive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tangent {
    /// a (dimensionless).
    pub a: f64,
    /// b (1/s).
    pub b: f64,
    /// c (dimensionless, positive).
    pub c: f64,
    /// d (1/s).
    pub d: f64,
}

impl Tangent {
    /// The pitch above the frame's horizontal (rad) at `t_s` into the phase.
    pub fn pitch_rad(&self, t_s: f64) -> f64 {
        (self.a + self.b * t_s).atan2(self.c + self.d * t_s)
    }

    /// When the denominator c + d·t reaches zero, if ever after the start.
    pub fn singular_after_s(&self) -> Option<f64> {
        (self.d < 0.0).then(|| -self.c / self.d)
    }
}

/// How one angle is commanded.
#[derive(Clone, Debug, PartialEq)]
pub enum AngleLaw {
    /// A cubic polynomial (c0 possibly continued from the previous phase).
    Poly(AnglePoly),
    /// A piecewise-linear table.
    Table(AngleTable),
    /// The bilinear-tangent law (pitch only).
    Tangent(Tangent),
}

impl AngleLaw {
    /// The angle continued from the previous phase, constant.
    pub fn hold() -> Self {
        AngleLaw::Poly(AnglePoly::hold())
    }

    /// The law as a phase that inherits it flies it: a polynomial
    /// continues from where the previous phase left the angle; a table or
    /// a tangent law is flown as given.
    pub fn inherited(&self) -> Self {
        match self {
            AngleLaw::Poly(p) => AngleLaw::Poly(AnglePoly {
                c0: None,
                ..p.clone()
            }),
            other => other.clone(),
        }
    }
}

/// What the three laws command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SteeringMode {
    /// [roll, yaw, pitch], Euler angles relative to the reference frame.
    Euler,
    /// [alpha, sideslip, bank] relative to the air-relative velocity.
    Aerodynamic,
}

impl SteeringMode {
    /// The file keys of the three angles, in law order.
    pub fn angle_names(self) -> [&'static str; 3] {
        match self {
            SteeringMode::Euler => ["roll", "yaw", "pitch"],
            SteeringMode::Aerodynamic => ["alpha", "sideslip", "bank"],
        }
    }

    /// The catalogue variables of the three angles, in law order.
    pub fn angle_vars(self) -> [Var; 3] {
        match self {
            SteeringMode::Euler => [Var::Roll, Var::Yaw, Var::Pitch],
            SteeringMode::Aerodynamic => [Var::AlphaDeg, Var::Sideslip, Var::Bank],
        }
    }
}

/// The frame Euler angles are measured in. In every frame x is "up", z
/// "forward" and y = z × x "right": roll, yaw, pitch are applied pitch (about
/// y), then yaw (about z), then roll (about the body's x). In the launch
/// frame pitch 0 is the launch vertical and −90° horizontal downrange; in the
/// others pitch is the angle above the frame's horizontal (0 = along z).
/// Positive yaw turns the nose toward y, to the right of forward.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Reference {
    /// The launch frame, fixed at lift-off (x up, z along the launch azimuth).
    #[default]
    Launch,
    /// The local geocentric horizon: x the local vertical, z the launch
    /// plane's downrange direction there (the launch frame's z projected
    /// onto the horizontal).
    LocalHorizontal,
    /// The inertial velocity: z along it, x the vertical rotated to be
    /// perpendicular to it.
    Velocity,
    /// The planet-relative velocity, as [`Reference::Velocity`].
    RelativeVelocity,
}

/// A phase's steering law.
#[derive(Clone, Debug, PartialEq)]
pub struct Steering {
    /// Euler or aerodynamic angles.
    pub mode: SteeringMode,
    /// The frame of Euler angles; a tangent pitch flies in the local
    /// horizon fixed at the phase's start instead (z the horizontal
    /// inertial velocity's direction there).
    pub reference: Reference,
    /// The three angles: roll, yaw, pitch (Euler) or alpha, sideslip, bank (aerodynamic).
    pub angles: [AngleLaw; 3],
}

impl Default for Steering {
    fn default() -> Self {
        Steering {
            mode: SteeringMode::Euler,
            reference: Reference::Launch,
            angles: [AngleLaw::hold(), AngleLaw::hold(), AngleLaw::hold()],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tangent_law_gives_its_angle_and_its_singular_time() {
        let lin = Tangent {
            a: 1.0,
            b: -0.01,
            c: 1.0,
            d: 0.0,
        };
        assert!((lin.pitch_rad(0.0) - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
        assert!(lin.pitch_rad(100.0).abs() < 1e-15);
        assert_eq!(lin.singular_after_s(), None);
        let bi = Tangent { d: -0.02, ..lin };
        assert_eq!(bi.singular_after_s(), Some(50.0));
    }
}

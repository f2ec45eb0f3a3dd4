//! The base room: the catalogue of state variables and the steering laws as
//! data. Models, the problem schema and the simulator all use these; this
//! room uses nothing of the crate.

pub mod steering;
pub mod vars;

pub use steering::{AngleLaw, AnglePoly, AngleTable, Reference, Steering, SteeringMode, Tangent};
pub use vars::{Level, N_VARS, Var};

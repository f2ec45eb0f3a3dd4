//! Physical models, one module each: planet (shape, rotation, gravity),
//! atmosphere, aerodynamic tables, propulsion.
//!
//! Uses only the state catalogue (the variables a table is indexed by).

pub mod aero;
pub mod atmosphere;
pub mod planet;
pub mod propulsion;

//! Physical models, one module each: planet (shape, rotation, gravity),
//! atmosphere, aerodynamic tables, propulsion.

pub mod aero;
pub mod atmosphere;
pub mod planet;
pub mod propulsion;

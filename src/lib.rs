#![warn(missing_docs)]
//! post-opt: a re-implementation of NASA's POST (Program to Optimize Simulated
//! Trajectories). A multi-phase 3-DoF point-mass launch-vehicle simulator
//! ([`sim`]) over physical models ([`models`]), driven by problem files
//! ([`problem`]) whose variables are the state catalogue ([`state`]); [`nlp`]
//! makes the simulator a nonlinear program, [`optim`] solves it, [`batch`]
//! solves many cases; [`report`] turns runs and solves into records, tables,
//! JSON and CSV, [`plot`] into figures.
//!
//! Imports run one way: state ← models ← problem ← sim ← nlp → optim (which
//! knows only its `Nlp` trait) ← batch, report, plot ← the command line.

pub mod batch;
pub mod models;
pub mod nlp;
pub mod optim;
pub mod plot;
pub mod problem;
pub mod report;
pub mod sim;
pub mod state;

pub use problem::{InputError, Problem};
pub use sim::{Run, RunOptions, RunStatus, SimError, Simulator};

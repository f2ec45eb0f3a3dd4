#![warn(missing_docs)]
//! post-opt: a re-implementation of NASA's POST (Program to Optimize Simulated
//! Trajectories). A multi-phase 3-DoF point-mass launch-vehicle simulator
//! ([`sim`]) over physical models ([`models`]), driven by problem files
//! ([`problem`]); [`optim`] solves them, [`batch`] solves many cases; [`report`]
//! turns runs into tables, JSON and CSV, [`plot`] into figures.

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

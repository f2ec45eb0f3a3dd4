//! Phase reuse: a run keeps the state at each phase start, and a problem
//! that shares its first k phases (and everything outside the phases) with
//! a kept run is flown from phase k, with the same result bit for bit.
//! Finite differences of a variable that only later phases use then fly
//! only those.

use super::ctx::{Ctx, Y};
use super::{PhaseOutcome, Run, RunOptions, SimError, Simulator};

/// The state at the start of one phase of a run.
#[derive(Clone, Debug)]
pub struct PhaseStart {
    pub(super) t: f64,
    pub(super) y: Y,
    /// The previous phase's end (steering continuity).
    pub(super) prev: Option<Ctx>,
}

/// What a run keeps so that variations of its problem can be flown from
/// the first phase they change (see [`Simulator::run_reusing`]).
#[derive(Clone, Debug)]
pub struct Kept {
    pub(super) phases: Vec<PhaseOutcome>,
    pub(super) starts: Vec<PhaseStart>,
}

impl Simulator {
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
}

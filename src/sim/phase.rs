//! One phase flown: the phase runner steps from the phase's start until an
//! end condition, the ground or the time limit; each step is checked for
//! the earliest event or mode switch crossed in it, which is then located
//! (see [`super::events`]) and either ends the phase, switches a held mode
//! (see [`super::switches`]) or shuts the engines down at burnout.

use super::ctx::{Ctx, PhaseRt, Quad, Y};
use super::events::{Ev, EvKind, crossed, is_time, locate, quadratic_root};
use super::switches::{AxisHistory, Split};
use super::{
    DIVERGED_SPEED_MPS, EndReason, PhaseOutcome, Point, Run, RunOptions, SimError, Simulator,
    Snapshot, TableEdge, TrajectoryPoint,
};
use crate::problem::{Direction, InitialVelocity, Integrator, Phase};
use crate::state::Var;

/// Altitude within which a vehicle counts as standing on the ground.
const GROUND_TOLERANCE_M: f64 = 1e-3;
/// Safety limit on located mode switches per phase, beyond
/// [`SWITCHES_PER_BREAKPOINT`] per table breakpoint: a located switch costs
/// some forty derivative evaluations, so this bounds a chattering phase to
/// about a second instead of the step limit's minutes.
const MAX_SWITCHES_PER_PHASE: usize = 20_000;
/// Switches a phase may locate per breakpoint of its tables on top of
/// [`MAX_SWITCHES_PER_PHASE`]: a dense table (tens of thousands of Mach
/// points) is crossed once per point and flies; chattering is one
/// breakpoint crossed back and forth without end.
const SWITCHES_PER_BREAKPOINT: usize = 4;

impl Simulator {
    /// The phase's events; time-like targets are converted to absolute time.
    fn events(&self, phase: &Phase, ph: &PhaseRt) -> Vec<Ev> {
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
    pub(super) fn g(&self, ev: &Ev, p: &Point) -> f64 {
        if let EvKind::Throttle(k) = ev.kind {
            return p.ctx.throttle_switch[k];
        }
        match (ev.var, ev.kind) {
            // A table axis's breakpoints are in the axis's own variable.
            (v, EvKind::Segment(_)) => p.ctx.value(v, &self.env) - ev.target,
            (Var::Time | Var::TimeSincePhase, _) => p.t - ev.target,
            (v, _) => p.ctx.value(v, &self.env) - ev.target,
        }
    }

    /// [`locate`] on steps from `cur`: the point just past (or on) the
    /// crossing of `ev` within (0, h1] and its step length.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn locate(
        &self,
        ph: &PhaseRt,
        cur: &Point,
        ev: &Ev,
        start: (f64, Option<f64>),
        h1: f64,
        g1: f64,
        run: &mut Run,
    ) -> (Point, f64) {
        let switch = matches!(ev.kind, EvKind::Segment(_) | EvKind::Throttle(_));
        let probe = |h: f64| {
            let p = self.fixed_step(ph, cur, h, None, run);
            (self.g(ev, &p), p)
        };
        let (p, b) = locate(probe, start, h1, g1, switch);
        let p = match p {
            Some(p) => p,
            None => self.fixed_step(ph, cur, b, None, run),
        };
        (p, b)
    }

    /// A state that cannot be flown on is an error the optimizer can step back from.
    fn check(&self, phase: &str, p: &Point) -> Result<(), SimError> {
        self.check_flown(phase, p, true)
    }

    /// [`Simulator::check`], the mass only when `mass` says: a step that
    /// overshoots burnout (a step long against the burn) ends with the
    /// propellant below zero, and it is the burnout located in it that
    /// counts, not its end.
    fn check_flown(&self, phase: &str, p: &Point, mass: bool) -> Result<(), SimError> {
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
        if mass && p.ctx.mass_kg <= 0.0 {
            return Err(SimError::NonPositiveMass {
                phase: phase.to_string(),
                time_s: p.t,
                mass_kg: p.ctx.mass_kg,
            });
        }
        Ok(())
    }

    /// Flies phase `pi` from `(t0, y0)` in the settings `ph`; returns how
    /// it ended and its last point.
    pub(super) fn fly_phase<'s>(
        &'s self,
        pi: usize,
        ph: PhaseRt<'s>,
        start: (f64, Y, [f64; Quad::N]),
        run: &mut Run,
        opts: RunOptions,
    ) -> Result<(PhaseOutcome, Point), SimError> {
        let mut r = PhaseRunner::start(self, pi, ph, start, run, opts)?;
        if let Some(j) = r.met_at_start() {
            let (reason, p) = (r.end_condition(j), (*r.cur).clone());
            return Ok(r.finish(reason, p));
        }
        loop {
            if let Some((reason, p)) = r.pass()? {
                return Ok(r.finish(reason, p));
            }
        }
    }
}

/// The state of a phase being flown (what one pass of its loop reads and
/// changes).
struct PhaseRunner<'s, 'r> {
    sim: &'s Simulator,
    pi: usize,
    phase: &'s Phase,
    /// The settings flown, with the modes held now.
    ph: PhaseRt<'s>,
    /// The modes the current RK4 grid step started in (split correction).
    ph_l: PhaseRt<'s>,
    run: &'r mut Run,
    record: bool,
    t0: f64,
    /// The current point, and the buffer the next step is flown into:
    /// accepting a step swaps the two, so the loop copies no point.
    cur: Box<Point>,
    next: Box<Point>,
    evs: Vec<Ev>,
    /// Each event's function at `cur`.
    g_cur: Vec<f64>,
    /// Mode switches due in the step just flown.
    pending: Vec<Ev>,
    /// Mode switches due before a located point (scratch).
    recheck: Vec<Ev>,
    h_next: f64,
    steps: usize,
    /// Steps this phase may take: the run's limit less the earlier phases'.
    step_budget: usize,
    /// Mode switches this phase may locate.
    switch_limit: usize,
    switches: usize,
    /// Index of the next RK4 grid point t0 + k·step.
    grid_k: u64,
    /// Split RK4 grid steps get the unsplit step's truncation error.
    correct: bool,
    /// Axes switched at once at the phase start.
    switched_at_start: Vec<usize>,
    split: Option<Split>,
    prev: AxisHistory,
    /// What a user should know about how the phase was flown.
    warnings: Vec<String>,
    /// The highest dynamic pressure while burning with a q limit, and when.
    q_peak: (f64, f64),
}

impl<'s, 'r> PhaseRunner<'s, 'r> {
    /// The first point of the phase: evaluated once without held modes to
    /// tell which modes hold at the start, then in them.
    fn start(
        sim: &'s Simulator,
        pi: usize,
        mut ph: PhaseRt<'s>,
        (t0, y0, quad0): (f64, Y, [f64; Quad::N]),
        run: &'r mut Run,
        opts: RunOptions,
    ) -> Result<Self, SimError> {
        let phase = &sim.problem.phases[pi];
        let mut ctx = Ctx::default();
        ph.frozen = false;
        let f = ctx.eval(&sim.env, &ph, t0, 0.0, &y0);
        ctx.quad = quad0;
        let mut cur = Point {
            t: t0,
            tp: 0.0,
            y: y0,
            f,
            integ: [0.0; Quad::N],
            ctx,
        };
        run.evaluations += 1;
        if phase.locate_switches {
            sim.set_modes(&mut ph, &cur);
            cur.f = cur.ctx.eval(&sim.env, &ph, t0, 0.0, &y0);
            run.evaluations += 1;
        }
        cur.integ = cur.ctx.integrands(&ph);
        let mut warnings = Vec::new();
        let moving = !matches!(sim.problem.launch.velocity, InitialVelocity::AtRest);
        if pi == 0
            && moving
            && cur.ctx.airspeed > 1.0
            && cur.ctx.alpha.abs() > std::f64::consts::FRAC_PI_2
        {
            warnings.push(format!(
                "phase '{}' starts at an angle of attack of {:.1}°: the vehicle flies backwards through the air (an aircraft's airspeed is launch.speed_relative_mps; speed_inertial_mps is inertial)",
                phase.name,
                cur.ctx.alpha.to_degrees()
            ));
        }
        sim.check(&phase.name, &cur)?;
        if opts.record {
            run.record(TrajectoryPoint {
                phase: pi,
                values: cur.ctx.snapshot(&sim.env),
            });
        }
        let evs = sim.events(phase, &ph);
        let g_cur = evs.iter().map(|e| sim.g(e, &cur)).collect();
        let axes = ph.segments.len();
        let correct = phase.locate_switches && matches!(ph.integrator, Integrator::Rk4);
        let switch_limit = MAX_SWITCHES_PER_PHASE
            + SWITCHES_PER_BREAKPOINT * ph.axes.iter().map(|a| a.breakpoints.len()).sum::<usize>();
        let step_budget = sim
            .step_limit
            .saturating_sub(run.phases.iter().map(|p| p.steps).sum());
        Ok(PhaseRunner {
            sim,
            pi,
            phase,
            ph_l: ph.clone(),
            ph,
            run,
            record: opts.record,
            t0,
            next: Box::new(cur.clone()),
            cur: Box::new(cur),
            evs,
            g_cur,
            pending: Vec::with_capacity(axes + 1),
            recheck: Vec::with_capacity(axes + 1),
            h_next: phase.step_s,
            steps: 0,
            step_budget,
            switch_limit,
            switches: 0,
            grid_k: 1,
            correct,
            switched_at_start: Vec::with_capacity(axes),
            split: None,
            prev: AxisHistory::new(axes),
            warnings,
            q_peak: (f64::NEG_INFINITY, f64::NAN),
        })
    }

    /// An end condition already exactly met (or a time already passed)
    /// ends the phase at once.
    fn met_at_start(&mut self) -> Option<usize> {
        let j = self.phase.ends.iter().enumerate().find_map(|(i, e)| {
            let g = self.sim.g(&self.evs[i], &self.cur);
            (g == 0.0 || (e.var == Var::Time && g > 0.0)).then_some(i)
        })?;
        self.warnings.push(format!(
            "phase '{}' ended as it began: its end condition {} was already met",
            self.phase.name,
            self.end_condition(j)
        ));
        Some(j)
    }

    /// The reason for ending by the phase's end condition `j`.
    fn end_condition(&self, j: usize) -> EndReason {
        EndReason::Event {
            index: j,
            var: self.phase.ends[j].var,
            value: self.phase.ends[j].value,
        }
    }

    fn finish(mut self, reason: EndReason, p: Point) -> (PhaseOutcome, Point) {
        let end = Snapshot {
            values: p.ctx.snapshot(&self.sim.env),
        };
        // The last step counts for the table edges too.
        if p.t > self.cur.t || self.steps == 0 {
            self.prev.remember(self.sim, &self.ph, &p);
        }
        let q_max = self.phase.max_dynamic_pressure_pa;
        let (q_peak, t_peak) = self.q_peak;
        if q_peak > 1.005 * q_max {
            self.warnings.push(format!(
                "phase '{}': the dynamic pressure rose to {q_peak:.0} Pa at t = {t_peak:.3} s, {:.1} % above max_dynamic_pressure_pa ({q_max} Pa): throttling back cannot hold it there (the vehicle dives or the throttle is at its floor); steer to keep it, or constrain it with a path constraint",
                self.phase.name,
                100.0 * (q_peak / q_max - 1.0)
            ));
        }
        let setup = &self.sim.setups[self.sim.phase_setup[self.pi]];
        let vehicle = &self.sim.problem.vehicles[self.phase.vehicle];
        let table_edges = self
            .prev
            .edges
            .iter()
            .zip(self.ph.axes)
            .enumerate()
            .filter(|(_, (e, _))| e.0 > 0.0 || e.1 > 0.0)
            .filter_map(|(k, (e, axis))| {
                let table = setup
                    .axis_table(vehicle, k)
                    .describe(vehicle, self.phase, setup)?;
                Some((e, axis, table))
            })
            .map(
                |((below, above, duration_s, first_time_s), axis, (table, expected))| TableEdge {
                    table,
                    expected,
                    axis: axis.var,
                    range: (
                        axis.breakpoints[0],
                        axis.breakpoints[axis.breakpoints.len() - 1],
                    ),
                    below: *below,
                    above: *above,
                    duration_s: *duration_s,
                    first_time_s: *first_time_s,
                },
            )
            .collect();
        (
            PhaseOutcome {
                name: self.phase.name.clone(),
                reason,
                end,
                steps: self.steps,
                table_edges,
                warnings: self.warnings,
            },
            p,
        )
    }

    /// Records `p` when recording (`cur`, a plain step, at the run's
    /// stride, when `p` is None; located points always).
    fn record_point(&mut self, p: Option<&Point>) {
        if !self.record || (p.is_none() && !self.run.wants_step()) {
            return;
        }
        let stride = self.run.record_stride;
        let p = p.unwrap_or(&self.cur);
        self.run.record(TrajectoryPoint {
            phase: self.pi,
            values: p.ctx.snapshot(&self.sim.env),
        });
        if self.run.record_stride != stride {
            self.warnings.push(format!(
                "phase '{}': the recorded trajectory reached {} points at t = {:.3} s; from there it keeps one step in {}",
                self.phase.name,
                super::RECORD_LIMIT,
                p.t,
                self.run.record_stride
            ));
        }
    }

    /// Each event's function at `p` (`cur` when None), into `g_cur`.
    fn set_g_cur(&mut self, p: Option<&Point>) {
        let p = p.unwrap_or(&self.cur);
        self.g_cur.clear();
        let sim = self.sim;
        self.g_cur.extend(self.evs.iter().map(|e| sim.g(e, p)));
    }

    /// Makes `p` the current point (its predecessor remembered).
    #[inline(always)]
    fn move_to(&mut self, p: Point, h_suggest: f64) {
        self.prev.remember(self.sim, &self.ph, &self.cur);
        *self.cur = p;
        self.h_next = h_suggest;
        self.watch_q();
    }

    /// Makes the step just flown (`next`) the current point.
    #[inline(always)]
    fn move_to_next(&mut self, h_suggest: f64) {
        self.prev.remember(self.sim, &self.ph, &self.cur);
        std::mem::swap(&mut self.cur, &mut self.next);
        self.h_next = h_suggest;
        self.watch_q();
    }

    /// Keeps the highest dynamic pressure flown under a q limit.
    #[inline(always)]
    fn watch_q(&mut self) {
        if self.ph.max_dynamic_pressure_pa.is_finite()
            && self.ph.burning
            && self.cur.ctx.q_pa > self.q_peak.0
        {
            self.q_peak = (self.cur.ctx.q_pa, self.cur.t);
        }
    }

    /// One step and what it crossed; the end of the phase when it came.
    #[inline(always)]
    fn pass(&mut self) -> Result<Option<(EndReason, Point)>, SimError> {
        self.steps += 1;
        if self.steps > self.step_budget {
            return Err(SimError::TooManySteps {
                phase: self.phase.name.clone(),
                limit: self.sim.step_limit,
                time_s: self.cur.t,
            });
        }
        let (h, t_land) = self.step_length()?;
        let (h_used, h_suggest) = self.sim.step_into(
            &self.ph,
            &self.cur,
            h,
            t_land,
            self.phase,
            &mut self.next,
            self.run,
        )?;
        let burnout_ahead = self.ph.burning && self.next.y[6] < 0.0;
        self.sim
            .check_flown(&self.phase.name, &self.next, !burnout_ahead)?;
        if self.next.tp >= self.ph.singular_after_s {
            return Err(SimError::SteeringSingular {
                phase: self.phase.name.clone(),
                time_s: self.ph.singular_after_s,
            });
        }
        if self.phase.locate_switches {
            self.sim.switches(&self.ph, &self.next, &mut self.pending);
        }
        if self.switch_at_once() {
            return Ok(None);
        }
        match self.earliest_crossing(h_used) {
            None => {
                self.advance(h_suggest);
                Ok(None)
            }
            Some((hit, p, _)) => self.at_crossing(hit, p, h_suggest),
        }
    }

    /// The next step's length, and the time it lands on exactly when a
    /// time-like event comes within it. RK4 keeps the phase's step grid
    /// t0 + k·h: a located event or switch shortens the next step back onto
    /// it, so switches that appear or vanish with the inputs do not shift
    /// every later step.
    #[inline(always)]
    fn step_length(&mut self) -> Result<(f64, Option<f64>), SimError> {
        let step_s = self.phase.step_s;
        let mut h = self.h_next;
        if matches!(self.ph.integrator, Integrator::Rk4) {
            let (t0, t) = (self.t0, self.cur.t);
            let ahead = |k: u64| t0 + k as f64 * step_s - t > 1e-12 * step_s;
            // The next grid point is almost always one on; after a long
            // located stretch it is taken from the time itself (counting
            // on spins forever where the step is below the time's rounding).
            if !ahead(self.grid_k) {
                self.grid_k += 1;
                if !ahead(self.grid_k) {
                    let k_now = ((t - t0) / step_s).floor();
                    if k_now.is_finite() && k_now > self.grid_k as f64 {
                        self.grid_k = k_now as u64;
                    }
                    for _ in 0..3 {
                        if ahead(self.grid_k) {
                            break;
                        }
                        self.grid_k += 1;
                    }
                }
            }
            h = self.t0 + self.grid_k as f64 * step_s - self.cur.t;
        }
        // A step that cannot move the time on is a step too short for it.
        if h.is_nan() || self.cur.t + h <= self.cur.t {
            return Err(SimError::StepTooSmall {
                phase: self.phase.name.clone(),
                time_s: self.cur.t,
                step_s: h,
            });
        }
        let mut t_land = None;
        for e in &self.evs {
            if is_time(e.var) && e.target > self.cur.t && e.target - self.cur.t <= h {
                h = e.target - self.cur.t;
                t_land = Some(e.target);
            }
        }
        Ok((h, t_land))
    }

    /// An axis that starts its phase exactly on a breakpoint (α = 0 at
    /// rest) and leaves it away from the segment first held switches at
    /// once, before anything is flown. Once per axis: one whose dynamics
    /// turn it back across (chattering) is located like any other crossing.
    /// True when it did (the step is to be flown again).
    #[inline(always)]
    fn switch_at_once(&mut self) -> bool {
        let at_once = self.pending.iter().find_map(|e| match e.kind {
            EvKind::Segment(k)
                if self.cur.tp == 0.0
                    && self.sim.g(e, &self.cur) == 0.0
                    && !self.switched_at_start.contains(&k) =>
            {
                Some((k, e.dir))
            }
            _ => None,
        });
        let Some((k, dir)) = at_once else {
            return false;
        };
        self.switched_at_start.push(k);
        for (j, seg) in self.ph.segments.iter_mut().enumerate() {
            if self.ph.axis_primary[j] == k {
                *seg = if dir == Direction::Increasing {
                    *seg + 1
                } else {
                    *seg - 1
                };
            }
        }
        let c = &mut self.cur;
        c.f = c.ctx.eval(&self.sim.env, &self.ph, c.t, c.tp, &c.y);
        c.integ = c.ctx.integrands(&self.ph);
        self.run.evaluations += 1;
        self.set_g_cur(None);
        true
    }

    /// The earliest of the events and mode switches crossed during the step
    /// `cur → next` (`h_used`), located: the event, the point just past it
    /// and its step length.
    #[inline(always)]
    fn earliest_crossing(&mut self, h_used: f64) -> Option<(Ev, Point, f64)> {
        let (sim, ph, cur, next) = (self.sim, &self.ph, &*self.cur, &*self.next);
        let mut best: Option<(Ev, Point, f64)> = None;
        // A vehicle standing on the ground (altitude zero to rounding, as
        // on the pad) that sinks has hit it: an impact needs no height
        // to fall from. One that climbs, however little (a short first
        // step from a pad a rounding below zero), has not.
        let on_ground = |e: &Ev, g0: f64| {
            if e.kind == EvKind::Impact && g0.abs() <= GROUND_TOLERANCE_M {
                f64::MIN_POSITIVE
            } else {
                g0
            }
        };
        let candidates = self
            .evs
            .iter()
            .zip(self.g_cur.iter().copied())
            .map(|(e, g0)| (e, on_ground(e, g0), g0))
            .chain(self.pending.iter().map(|e| {
                let g0 = start_side(sim, cur, e);
                (e, g0, g0)
            }));
        for (e, g0, g0_flown) in candidates {
            let g1 = sim.g(e, next);
            // On the ground, the altitude's rounding (some 1e-9 m at the
            // Earth's radius) exceeds the climb of a short first step:
            // a vehicle that moves up has not hit the ground, whatever the
            // last digits of its altitude say.
            let rising =
                || g0_flown.abs() <= GROUND_TOLERANCE_M && next.ctx.v_rel.dot(&next.ctx.r) > 0.0;
            if !crossed(g0, g1, e.dir) || (e.kind == EvKind::Impact && (g1 >= g0_flown || rising()))
            {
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
                sim.g(e, &sim.fixed_step(ph, cur, hb, None, self.run))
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
                EvKind::Segment(k) if hb == h_used && self.prev.t.is_finite() => quadratic_root(
                    (self.prev.t - cur.t, self.prev.values[k] - e.target),
                    g0,
                    (h_used, g_end),
                ),
                _ => None,
            };
            let (p, hs) = sim.locate(ph, cur, e, (g0, first), hb, g_end, self.run);
            best = Some((*e, p, hs));
        }
        // A table axis can leave its held segment and come back within the
        // step (its ends then agree): look for that before the earliest
        // crossing found, so such a pair appears with zero width.
        if self.phase.locate_switches && self.prev.t.is_finite() {
            let (hb, end) = best.as_ref().map_or((h_used, next), |b| (b.2, &b.1));
            if let Some(found) = sim.hidden_excursion(ph, cur, &self.prev, end, hb, self.run) {
                best = Some(found);
            }
        }
        // A held segment can be left and re-entered within one step (the
        // endpoints then agree): any axis found out of its segment at the
        // located point crossed earlier, so locate that crossing instead.
        if self.phase.locate_switches {
            let mut guard = 0;
            while let Some((hit, p, hp)) = &best {
                guard += 1;
                if guard > 2 * ph.segments.len() + 2 {
                    break;
                }
                sim.switches(ph, p, &mut self.recheck);
                let earlier = self
                    .recheck
                    .iter()
                    .filter(|e| !(e.var == hit.var && e.target == hit.target))
                    .map(|e| (e, start_side(sim, cur, e)))
                    .find(|(e, g0)| crossed(*g0, sim.g(e, p), e.dir));
                let Some((e, g0)) = earlier else { break };
                let (e, g_end, h1) = (*e, sim.g(e, p), *hp);
                let (q, hq) = sim.locate(ph, cur, &e, (g0, None), h1, g_end, self.run);
                best = Some((e, q, hq));
            }
        }
        best
    }

    /// Nothing crossed: the step's end becomes the current point.
    #[inline(always)]
    fn advance(&mut self, h_suggest: f64) {
        if let Some(split) = self.split.take() {
            self.sim
                .apply_split_correction(&self.ph, &self.ph_l, &split, &mut self.next, self.run);
        }
        if !self.pending.is_empty() {
            // (Not expected: a held segment left without a sign change.)
            let next = &mut *self.next;
            self.sim.set_modes(&mut self.ph, next);
            next.f = next
                .ctx
                .eval(&self.sim.env, &self.ph, next.t, next.tp, &next.y);
            next.integ = next.ctx.integrands(&self.ph);
            self.run.evaluations += 1;
            let sim = self.sim;
            self.g_cur.clear();
            self.g_cur
                .extend(self.evs.iter().map(|e| sim.g(e, &self.next)));
        } else {
            let sim = self.sim;
            let next = &*self.next;
            self.g_cur
                .iter_mut()
                .zip(&self.evs)
                .for_each(|(g, e)| *g = sim.g(e, next));
        }
        self.move_to_next(h_suggest);
        self.record_point(None);
    }

    /// Something crossed at `p` (located within the step to `next`): a mode
    /// switch flown on from, or an end, an impact, a time limit, a burnout.
    #[inline(always)]
    fn at_crossing(
        &mut self,
        hit: Ev,
        mut p: Point,
        h_suggest: f64,
    ) -> Result<Option<(EndReason, Point)>, SimError> {
        let sim = self.sim;
        // A switch located a hair after an event (the event's function
        // already past zero there, by rounding) is that event: flown on
        // as a switch, the crossing would be left behind and never seen.
        let at_switch = matches!(hit.kind, EvKind::Segment(_) | EvKind::Throttle(_));
        let passed = self
            .evs
            .iter()
            .zip(&self.g_cur)
            .find(|(e, g0)| at_switch && crossed(**g0, sim.g(e, &p), e.dir))
            .map(|(e, _)| e.kind);
        let hit_kind = passed.unwrap_or(hit.kind);
        let switch = at_switch && passed.is_none();
        if switch && self.correct {
            // Fly this piece in the grid step's starting modes too.
            let piece_end = p.t;
            match &mut self.split {
                None => {
                    let ph_l = &mut self.ph_l;
                    ph_l.segments.copy_from_slice(&self.ph.segments);
                    ph_l.limiting = self.ph.limiting;
                    ph_l.clamp_high = self.ph.clamp_high;
                    ph_l.burning = self.ph.burning;
                    ph_l.frozen = true;
                    // `p` is the located step from `cur` in these modes.
                    self.split = Some(Split {
                        base: (*self.cur).clone(),
                        chain: p.clone(),
                        unsplit: (self.next.t, self.next.y),
                    });
                }
                Some(split) => {
                    split.chain = sim.rk4(
                        &self.ph_l,
                        &split.chain,
                        piece_end - split.chain.t,
                        Some(piece_end),
                        self.run,
                    );
                }
            }
        } else if let Some(split) = self.split.take() {
            sim.apply_split_correction(&self.ph, &self.ph_l, &split, &mut p, self.run);
        }
        // A located point is a state flown on (or ended at) like any other.
        sim.check(&self.phase.name, &p)?;
        self.record_point(Some(&p));
        if switch {
            self.switches += 1;
            if self.switches > self.switch_limit {
                return Err(SimError::TooManySwitches {
                    phase: self.phase.name.clone(),
                    limit: self.switch_limit,
                    time_s: p.t,
                });
            }
            // Change of held mode: continue from the located point.
            if let EvKind::Throttle(k) = hit.kind
                && p.ctx.throttle_switch[k] <= 0.0
            {
                self.ph.toggle(k, p.ctx.throttle_raw);
            }
            sim.set_modes(&mut self.ph, &p);
            p.f = p.ctx.eval(&sim.env, &self.ph, p.t, p.tp, &p.y);
            self.run.evaluations += 1;
            // A switch can make another due at once (a density layer
            // crossed, the throttle holding q jumps past the command):
            // take it here, or the step would start in the wrong mode.
            for _ in 0..3 {
                let due = p.ctx.throttle_switch.iter().position(|&s| s > 0.0);
                let Some(k) = due else { break };
                self.ph.toggle(k, p.ctx.throttle_raw);
                p.f = p.ctx.eval(&sim.env, &self.ph, p.t, p.tp, &p.y);
                self.run.evaluations += 1;
            }
            p.integ = p.ctx.integrands(&self.ph);
            self.set_g_cur(Some(&p));
            self.move_to(p, h_suggest);
            return Ok(None);
        }
        // Which events are met at the located point: crossed, or their
        // function within 1e-9 of its change over the step from zero
        // (events on one variable, as an end on propellant and the
        // burnout, are located apart and land up to the location
        // tolerance from each other).
        let met: Vec<bool> = self
            .evs
            .iter()
            .zip(&self.g_cur)
            .map(|(e, g0)| {
                let g = sim.g(e, &p);
                let tol = 1e-9 * (1.0 + e.target.abs()).max((g - g0).abs());
                e.kind == hit_kind || crossed(*g0, g, e.dir) || g.abs() <= tol
            })
            .collect();
        let is_met = |k: EvKind| self.evs.iter().zip(&met).any(|(e, m)| *m && e.kind == k);
        let end_event = self
            .evs
            .iter()
            .zip(&met)
            .filter(|(_, m)| **m)
            .map(|(e, _)| e.kind)
            .find(|k| matches!(k, EvKind::End(_)));
        if let Some(EvKind::End(j)) = end_event {
            if is_met(EvKind::Depletion) {
                p.y[6] = 0.0;
            }
            return Ok(Some((self.end_condition(j), p)));
        }
        if is_met(EvKind::Impact) {
            return Ok(Some((EndReason::GroundImpact, p)));
        }
        if is_met(EvKind::TimeLimit) {
            let max_duration_s = self.phase.max_duration_s;
            return Ok(Some((EndReason::TimeLimit { max_duration_s }, p)));
        }
        // Burnout inside the phase: engines off, continue (in the modes
        // of a switch located at the same instant).
        if at_switch {
            sim.set_modes(&mut self.ph, &p);
        }
        self.ph.burning = false;
        self.ph.limiting = [false; 3];
        p.y[6] = 0.0;
        p.f = p.ctx.eval(&sim.env, &self.ph, p.t, p.tp, &p.y);
        p.integ = p.ctx.integrands(&self.ph);
        self.run.evaluations += 1;
        // An end condition the burnout itself meets (propellant at zero, a
        // thrust or acceleration dropping past its value) ends the phase.
        let ended = self
            .evs
            .iter()
            .zip(&self.g_cur)
            .find_map(|(e, g0)| match e.kind {
                EvKind::End(j) => {
                    let g = sim.g(e, &p);
                    (g == 0.0 || crossed(*g0, g, e.dir)).then_some(j)
                }
                _ => None,
            });
        if let Some(j) = ended {
            return Ok(Some((self.end_condition(j), p)));
        }
        self.evs.retain(|e| e.kind != EvKind::Depletion);
        self.set_g_cur(Some(&p));
        self.move_to(p, h_suggest);
        Ok(None)
    }
}

/// A pending switch starts on the valid side of its boundary by
/// construction (a located switch may sit exactly on it): its function at
/// `cur`, kept strictly on that side.
fn start_side(sim: &Simulator, cur: &Point, e: &Ev) -> f64 {
    let g = sim.g(e, cur);
    if e.dir == Direction::Increasing {
        g.min(-f64::MIN_POSITIVE)
    } else {
        g.max(f64::MIN_POSITIVE)
    }
}

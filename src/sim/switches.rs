//! Mode switches inside a phase: the segment each aerodynamic-table axis
//! is held in and whether the autothrottle holds its limit. With
//! `locate_switches` a step holds the modes it started in; a switch due
//! within it (a breakpoint crossed, the autothrottle's switching function
//! turning positive) is located like an event, and a table axis that leaves
//! its segment and returns within one step is searched for where the
//! parabola through its recent values says it may. An RK4 grid step split
//! at switches is given the truncation error of the unsplit one.

use super::ctx::{ACCELERATION_LIMIT, DYNAMIC_PRESSURE_LIMIT, PhaseRt, THROTTLE_CLAMP, Y};
use super::events::{Ev, EvKind, Parabola, peak_search};
use super::{Point, Run, Simulator};
use crate::models::aero::{Axis, LIVE, segment};
use crate::problem::Direction;
use crate::state::Var;

/// An axis with more breakpoints than this is looked up where it stands
/// rather than held and its crossings located: a dense table (a Mach
/// point every 0.001) is crossed many times in one step, and locating each
/// crossing costs some forty derivative evaluations and, piece by piece,
/// accuracy; at that density the table is as smooth as its data.
const DENSE_AXIS_POINTS: usize = 1000;

/// The table axes watched for segment switches (each distinct axis once),
/// with their index and held segment.
pub(super) fn watched_axes<'a>(
    ph: &'a PhaseRt,
) -> impl Iterator<Item = (usize, (&'a usize, &'a Axis))> {
    let axes = ph.segments.iter().zip(ph.axes.iter());
    axes.enumerate()
        .filter(|(k, (seg, _))| ph.axis_primary[*k] == *k && **seg != LIVE)
}

/// The time and table-axis values of the point before the current one
/// (time NaN: none yet), for the parabolas through the last three points;
/// and how far and how long each axis has been beyond its table.
pub(super) struct AxisHistory {
    pub t: f64,
    pub values: Vec<f64>,
    /// Per axis: (farthest below, farthest above, time outside, first time outside).
    pub edges: Vec<(f64, f64, f64, f64)>,
}

impl AxisHistory {
    pub fn new(axes: usize) -> Self {
        AxisHistory {
            t: f64::NAN,
            values: vec![0.0; axes],
            edges: vec![(0.0, 0.0, 0.0, f64::NAN); axes],
        }
    }

    /// Stores the time and table-axis values of `p`, a point the flight
    /// passed through, and counts the part of the step to it that each
    /// axis spent outside its table (the axis taken linear over the step:
    /// a located crossing ends or starts a step on the breakpoint).
    pub fn remember(&mut self, sim: &Simulator, ph: &PhaseRt, p: &Point) {
        let (t0, first) = (self.t, !self.t.is_finite());
        let step = if first { 0.0 } else { p.t - t0 };
        self.t = p.t;
        for (k, axis) in ph.axes.iter().enumerate() {
            let j = ph.axis_primary[k];
            let v0 = self.values[k];
            let v = if j < k {
                self.values[j]
            } else {
                p.ctx.axis_value(axis.var, &sim.env)
            };
            self.values[k] = v;
            let xs = &axis.breakpoints;
            let (lo, hi) = (xs[0], xs[xs.len() - 1]);
            let outside = v < lo || v > hi;
            if !outside && (first || (v0 >= lo && v0 <= hi)) {
                continue;
            }
            // How far beyond the table (negative inside).
            let beyond = |x: f64| (lo - x).max(x - hi);
            let e1 = beyond(v);
            let e0 = if first { e1 } else { beyond(v0) };
            // The fraction of the step outside, from its end backwards.
            let outside = if e0 >= 0.0 && e1 >= 0.0 {
                if e0 > 0.0 || e1 > 0.0 { 1.0 } else { 0.0 }
            } else if e1 > 0.0 {
                e1 / (e1 - e0)
            } else if e0 > 0.0 {
                -e0 / (e1 - e0)
            } else {
                0.0
            };
            let e = &mut self.edges[k];
            e.0 = e.0.max(lo - v);
            e.1 = e.1.max(v - hi);
            e.2 += outside * step;
            if e.3.is_nan() {
                e.3 = if first {
                    p.t
                } else if e0 >= 0.0 {
                    t0
                } else {
                    p.t - outside * step
                };
            }
        }
    }
}

/// An RK4 grid step being split at located switches: its start, the same
/// pieces flown in its starting modes (up to the last switch), and the
/// unsplit step first tried (end time and state).
pub(super) struct Split {
    pub base: Point,
    pub chain: Point,
    pub unsplit: (f64, Y),
}

impl Simulator {
    /// Sets the held modes (table segments, autothrottle) from the values at `p`.
    pub(super) fn set_modes(&self, ph: &mut PhaseRt, p: &Point) {
        for (seg, axis) in ph.segments.iter_mut().zip(ph.axes.iter()) {
            let xs = &axis.breakpoints;
            if xs.len() > DENSE_AXIS_POINTS {
                *seg = LIVE;
                continue;
            }
            let x = p.ctx.axis_value(axis.var, &self.env);
            // A located crossing usually lands exactly on the breakpoint: a tie
            // means the held segment is being left across that breakpoint.
            *seg = if !ph.frozen {
                segment(xs, x)
            } else if *seg < xs.len() && x == xs[*seg] {
                *seg + 1
            } else if *seg >= 1 && x == xs[*seg - 1] {
                *seg - 1
            } else {
                segment(xs, x)
            };
        }
        if ph.frozen {
            for (k, s) in p.ctx.throttle_switch.into_iter().enumerate() {
                if s > 0.0 {
                    ph.toggle(k, p.ctx.throttle_raw);
                }
            }
        } else {
            let a_max = ph.max_sensed_acceleration_mps2;
            let eta_c = p.ctx.commanded_throttle(&self.env, ph);
            ph.limiting[ACCELERATION_LIMIT] = ph.burning
                && a_max.is_finite()
                && ph.propulsion.onset(
                    eta_c,
                    a_max,
                    &p.ctx.aero_body_n,
                    p.ctx.atm.pressure_pa,
                    p.ctx.mass_kg,
                ) > 0.0;
            // Where the first evaluation throttled for q (see
            // `Ctx::throttle_with_q_limit`).
            ph.limiting[DYNAMIC_PRESSURE_LIMIT] = ph.burning
                && ph.max_dynamic_pressure_pa.is_finite()
                && p.ctx.q_pa > ph.max_dynamic_pressure_pa
                && p.ctx.throttle < eta_c;
            let raw = p.ctx.throttle_raw;
            ph.limiting[THROTTLE_CLAMP] =
                ph.burning && ph.clamps && (raw > 1.0 || raw < ph.min_throttle);
            ph.clamp_high = raw > 1.0;
        }
        ph.frozen = true;
    }

    /// Mode switches due between `cur` and `next`: an axis leaving its held
    /// segment (crossing the breakpoint on that side) or the autothrottle
    /// switching function turning positive.
    pub(super) fn switches(&self, ph: &PhaseRt, next: &Point, out: &mut Vec<Ev>) {
        out.clear();
        for (k, (seg, axis)) in watched_axes(ph) {
            let xs = &axis.breakpoints;
            let now = segment(xs, next.ctx.axis_value(axis.var, &self.env));
            if now != *seg {
                let (boundary, dir) = if now > *seg {
                    (xs[*seg], Direction::Increasing)
                } else {
                    (xs[*seg - 1], Direction::Decreasing)
                };
                out.push(Ev {
                    kind: EvKind::Segment(k),
                    var: axis.var,
                    target: boundary,
                    dir,
                });
            }
        }
        for (k, var) in [Var::Throttle, Var::DynamicPressure, Var::Throttle]
            .into_iter()
            .enumerate()
        {
            if next.ctx.throttle_switch[k] > 0.0 {
                out.push(Ev {
                    kind: EvKind::Throttle(k),
                    var,
                    target: 0.0,
                    dir: Direction::Increasing,
                });
            }
        }
    }

    /// A table axis that leaves its held segment and returns within the step
    /// `cur → end` (`h`), both ends inside it: the entry crossing, located.
    /// Searched only where the parabola through the previous point, `cur` and
    /// `end` puts an extremum inside the step near a boundary.
    pub(super) fn hidden_excursion(
        &self,
        ph: &PhaseRt,
        cur: &Point,
        prev: &AxisHistory,
        end: &Point,
        h: f64,
        run: &mut Run,
    ) -> Option<(Ev, Point, f64)> {
        let (t_prev, v_prev) = (prev.t, &prev.values);
        let (t0, t1) = (cur.t, end.t);
        if !(t1 > t0 && t0 > t_prev) {
            return None;
        }
        let mut found: Option<(Ev, Point, f64)> = None;
        for (k, (seg, axis)) in watched_axes(ph) {
            let xs = &axis.breakpoints;
            let v0 = cur.ctx.axis_value(axis.var, &self.env);
            let v1 = end.ctx.axis_value(axis.var, &self.env);
            let Some(q) = Parabola::through((t_prev, v_prev[k]), (t0, v0), (t1, v1)) else {
                continue;
            };
            let t_ext = q.extremum_time(t0);
            if !(t_ext > t0 && t_ext < t1) {
                continue;
            }
            let v_ext = q.extremum_value(v0);
            let (boundary, sign) = if q.c < 0.0 {
                match xs.get(*seg) {
                    Some(b) => (*b, 1.0),
                    None => continue,
                }
            } else {
                match seg.checked_sub(1).and_then(|i| xs.get(i)) {
                    Some(b) => (*b, -1.0),
                    None => continue,
                }
            };
            let gap = |v: f64| sign * (v - boundary);
            // Outside by more than the parabola's own bulge: nothing hidden.
            let d = t1 - t0;
            if !(gap(v0) < 0.0 && gap(v1) < 0.0) || gap(v_ext) < -q.c.abs() * d * d {
                continue;
            }
            let h_lim = found.as_ref().map_or(h, |f| f.2);
            let probe = |tau: f64| {
                let p = self.fixed_step(ph, cur, tau, None, run);
                (sign * (p.ctx.axis_value(axis.var, &self.env) - boundary), p)
            };
            if let Some((tau, p)) = peak_search(probe, h_lim, q.c.abs()) {
                let ev = Ev {
                    kind: EvKind::Segment(k),
                    var: axis.var,
                    target: boundary,
                    dir: if sign > 0.0 {
                        Direction::Increasing
                    } else {
                        Direction::Decreasing
                    },
                };
                let g0 = self.g(&ev, cur);
                let g1 = self.g(&ev, &p);
                let (q, hq) = self.locate(ph, cur, &ev, (g0, None), tau, g1, run);
                found = Some((ev, q, hq));
            }
        }
        found
    }

    /// Adds to `end` (reached through pieces split at mode switches since
    /// the split's base) the difference between one RK4 step `base → end`
    /// and the same pieces, both flown in the modes held at the base
    /// (`ph_l`; the split's chain is those pieces up to the last switch).
    /// The split step then has the truncation error of the unsplit one: a
    /// switch pair that appears with the inputs (a table axis dipping across
    /// a breakpoint) changes the result by the physics of the dip (∝ width³)
    /// instead of by moving RK4 nodes (∝ √ of the input change), which kept
    /// the results from being smooth.
    pub(super) fn apply_split_correction(
        &self,
        ph: &PhaseRt,
        ph_l: &PhaseRt,
        split: &Split,
        end: &mut Point,
        run: &mut Run,
    ) {
        let Split {
            base,
            chain,
            unsplit,
        } = split;
        let t_e = end.t;
        if t_e <= base.t {
            return;
        }
        // The unsplit step is the one first tried from `base`, unless an
        // event cut the grid step short.
        let full = if unsplit.0 == t_e {
            unsplit.1
        } else {
            self.rk4(ph_l, base, t_e - base.t, Some(t_e), run).y
        };
        let last = if t_e > chain.t {
            self.rk4(ph_l, chain, t_e - chain.t, Some(t_e), run)
        } else {
            chain.clone()
        };
        for ((y, f), l) in end.y.iter_mut().zip(&full).zip(&last.y) {
            *y += f - l;
        }
        end.f = end.ctx.eval(&self.env, ph, end.t, end.tp, &end.y);
        end.integ = end.ctx.integrands(ph);
        run.evaluations += 1;
    }
}

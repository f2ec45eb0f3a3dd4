//! The outputs an objective or a constraint reads from a run: a state
//! variable at a phase end or at the end of the flight, or its extreme
//! along a phase or the whole flight (a path constraint), or along one
//! window in time of it (a hump of a path with several); and the form of a
//! constraint (`c = value − target`, `c = bound − value ≤ 0`, ...).

use crate::optim::EvalError;
use crate::problem::paths::Slot;
use crate::sim::{Run, RunStatus};
use crate::state::Var;

/// Where an output is read.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum At {
    Final,
    PhaseEnd(String),
    /// Extreme over a phase (None = whole flight); true = maximum; within
    /// the window of flight time.
    Path(Option<String>, bool, Window),
}

/// A span of flight time, `after_s ≤ t < before_s` (unbounded: the whole
/// path).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Window {
    pub after_s: f64,
    pub before_s: f64,
}

impl Window {
    /// The whole path.
    pub const ALL: Window = Window {
        after_s: f64::NEG_INFINITY,
        before_s: f64::INFINITY,
    };

    fn holds(&self, t: f64) -> bool {
        t >= self.after_s && t < self.before_s
    }
}

/// A state variable read somewhere in a run.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Output {
    pub var: Var,
    pub at: At,
}

/// What an objective reads: a state variable in the run, or the value of a
/// problem path at the point (a variable's, or an expression's).
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum ObjectiveOutput {
    State(Output),
    Path(Slot, String),
}

/// How a constraint compares its output.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum ConForm {
    /// value − target
    Eq(f64),
    /// bound − value ≤ 0
    Min(f64),
    /// value − bound ≤ 0
    Max(f64),
}

impl ConForm {
    /// The constraint function of an output value.
    pub fn c(&self, v: f64) -> f64 {
        match self {
            ConForm::Eq(t) => v - t,
            ConForm::Min(lo) => lo - v,
            ConForm::Max(hi) => v - hi,
        }
    }

    /// The target or bound.
    pub fn bound(&self) -> f64 {
        match self {
            ConForm::Eq(t) | ConForm::Min(t) | ConForm::Max(t) => *t,
        }
    }
}

impl Output {
    /// Whether reading it needs the recorded trajectory.
    pub fn needs_trajectory(&self) -> bool {
        matches!(self.at, At::Path(..))
    }

    /// Its value in a run, in the unit of the variable's key.
    pub fn value(&self, run: &Run) -> Result<f64, EvalError> {
        let idx = self.var.index();
        let scale = self.var.display_scale();
        match &self.at {
            At::Final => {
                if run.status != RunStatus::Completed {
                    return Err(EvalError(format!(
                        "the flight ended early ({})",
                        ended_early(run)
                    )));
                }
                Ok(run.final_state().map_or(f64::NAN, |s| s.values[idx]) * scale)
            }
            At::PhaseEnd(ph) => {
                let s = run.phase_end(ph).ok_or_else(|| {
                    EvalError(format!(
                        "phase '{ph}' was not reached ({})",
                        ended_early(run)
                    ))
                })?;
                Ok(s.values[idx] * scale)
            }
            At::Path(_, max, window) => {
                let mut pts = self.samples(run)?;
                pts.retain(|(t, _)| window.holds(*t));
                Ok(path_extreme(&pts, *max))
            }
        }
    }

    /// The samples `(t, v)` of a path output in a run over its phase or the
    /// whole flight (v in the key's unit; its window not applied); an
    /// error for other outputs or a phase the run did not reach.
    pub fn samples(&self, run: &Run) -> Result<Vec<(f64, f64)>, EvalError> {
        let At::Path(ph, _, _) = &self.at else {
            return Err(EvalError("not a path output".into()));
        };
        let phase_index = match ph {
            None => None,
            Some(name) => Some(
                run.phases
                    .iter()
                    .position(|p| &p.name == name)
                    .ok_or_else(|| EvalError(format!("phase '{name}' was not reached")))?,
            ),
        };
        let (idx, scale) = (self.var.index(), self.var.display_scale());
        Ok(run
            .trajectory
            .iter()
            .filter(|p| phase_index.is_none_or(|i| p.phase == i))
            .map(|p| (p.values[Var::Time.index()], p.values[idx] * scale))
            .collect())
    }
}

/// At most this many humps of one path constraint become rows.
pub(crate) const MAX_HUMPS: usize = 4;

/// The humps of a sampled path `(t, v)` toward its maxima (`max`) or
/// minima: the times of the dips that separate them, each dip lower than
/// both humps beside it by at least `prominence`. Lesser wiggles belong to
/// the larger hump beside them, and at most [`MAX_HUMPS`] humps are kept
/// (the least prominent merged first).
pub(crate) fn hump_dips(pts: &[(f64, f64)], max: bool, prominence: f64) -> Vec<f64> {
    let sign = if max { 1.0 } else { -1.0 };
    let w: Vec<f64> = pts.iter().map(|p| sign * p.1).collect();
    let n = w.len();
    if n < 3 || w.iter().any(|v| !v.is_finite()) {
        return Vec::new();
    }
    // Turning points, alternating: peaks[k] < dips[k] < peaks[k + 1] (an
    // end counts as a peak when the path falls away from it).
    let mut peaks: Vec<usize> = Vec::new();
    let mut dips: Vec<usize> = Vec::new();
    let mut dir = 0.0;
    for i in 1..n {
        let d = w[i] - w[i - 1];
        if d == 0.0 {
            continue;
        }
        let d = d.signum();
        if dir == 0.0 {
            if d < 0.0 {
                peaks.push(0);
            }
        } else if d != dir {
            if dir > 0.0 {
                peaks.push(i - 1);
            } else {
                dips.push(i - 1);
            }
        }
        dir = d;
    }
    if dir > 0.0 {
        peaks.push(n - 1);
    }
    // Merge across the dip of least prominence while one is too shallow,
    // or while there are too many humps.
    while let Some((k, prom)) = dips
        .iter()
        .enumerate()
        .map(|(k, &d)| (k, w[peaks[k]].min(w[peaks[k + 1]]) - w[d]))
        .min_by(|a, b| a.1.total_cmp(&b.1))
    {
        if prom >= prominence && peaks.len() <= MAX_HUMPS {
            break;
        }
        // The lower hump joins the higher one; the deeper of its two dips
        // stays between the survivors.
        let drop = if w[peaks[k]] < w[peaks[k + 1]] {
            k
        } else {
            k + 1
        };
        peaks.remove(drop);
        let d = dips.remove(k);
        let side = if drop == k { k.checked_sub(1) } else { Some(k) };
        if let Some(j) = side
            && j < dips.len()
            && w[d] < w[dips[j]]
        {
            dips[j] = d;
        }
    }
    dips.iter().map(|&d| pts[d].0).collect()
}

/// The largest (or smallest) value of sampled points `(t, v)` on the
/// piecewise-cubic Hermite curve through them (slopes from the three-point
/// parabola at each sample, one-sided at the ends and at repeated times).
/// The largest sample jumps from step to step as the inputs change (and
/// optimizers are drawn to those kinks); the curve's extreme is the maximum
/// of functions continuous in the samples, so it moves continuously, which
/// finite-difference gradients need.
fn path_extreme(pts: &[(f64, f64)], max: bool) -> f64 {
    let sign = if max { 1.0 } else { -1.0 };
    let n = pts.len();
    // Work on sign·v, so the extreme is a maximum.
    let v = |i: usize| sign * pts[i].1;
    let usable =
        |a: usize| a + 1 < n && v(a).is_finite() && v(a + 1).is_finite() && pts[a + 1].0 > pts[a].0;
    let slope = |a: usize| (v(a + 1) - v(a)) / (pts[a + 1].0 - pts[a].0);
    let derivative = |c: usize| -> f64 {
        let left = c > 0 && usable(c - 1);
        let right = usable(c);
        match (left, right) {
            (true, true) => {
                let (h0, h1) = (pts[c].0 - pts[c - 1].0, pts[c + 1].0 - pts[c].0);
                (h1 * slope(c - 1) + h0 * slope(c)) / (h0 + h1)
            }
            (true, false) => slope(c - 1),
            (false, true) => slope(c),
            (false, false) => 0.0,
        }
    };
    let mut best = f64::NEG_INFINITY;
    for i in 0..n {
        if v(i).is_finite() {
            best = best.max(v(i));
        }
    }
    if !best.is_finite() {
        return -sign * f64::INFINITY;
    }
    for a in 0..n.saturating_sub(1) {
        if !usable(a) {
            continue;
        }
        let h = pts[a + 1].0 - pts[a].0;
        let (v0, v1) = (v(a), v(a + 1));
        let (m0, m1) = (h * derivative(a), h * derivative(a + 1));
        // p(s) = c3 s³ + c2 s² + m0 s + v0 on s in [0, 1].
        let c3 = 2.0 * (v0 - v1) + m0 + m1;
        let c2 = 3.0 * (v1 - v0) - 2.0 * m0 - m1;
        let p = |s: f64| ((c3 * s + c2) * s + m0) * s + v0;
        // Roots of p'(s) = 3 c3 s² + 2 c2 s + m0 inside (0, 1).
        let (qa, qb, qc) = (3.0 * c3, 2.0 * c2, m0);
        let mut roots = [f64::NAN; 2];
        if qa.abs() <= 1e-14 * (qb.abs() + qc.abs()) {
            if qb != 0.0 {
                roots[0] = -qc / qb;
            }
        } else {
            let disc = qb * qb - 4.0 * qa * qc;
            if disc >= 0.0 {
                let r = disc.sqrt();
                // Stable form of the two roots.
                let q = -0.5 * (qb + qb.signum() * r);
                roots[0] = q / qa;
                if q != 0.0 {
                    roots[1] = qc / q;
                }
            }
        }
        for s in roots {
            if s > 0.0 && s < 1.0 {
                best = best.max(p(s));
            }
        }
    }
    sign * best
}

/// How and where a run that did not complete ended: its status, the phase
/// it ended in and when (`ground_impact in phase 'boost' at t = 84.2 s`).
fn ended_early(run: &Run) -> String {
    match run.phases.last() {
        Some(p) => format!(
            "{} in phase '{}' at t = {:.1} s",
            run.status.name(),
            p.name,
            p.end.get(crate::state::Var::Time)
        ),
        None => run.status.name().to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::{MAX_HUMPS, hump_dips, path_extreme};

    fn sampled(f: impl Fn(f64) -> f64, t_end: f64) -> Vec<(f64, f64)> {
        (0..=(10.0 * t_end) as usize)
            .map(|k| k as f64 * 0.1)
            .map(|t| (t, f(t)))
            .collect()
    }

    #[test]
    fn humps_are_split_at_their_dips_and_wiggles_stay_in_their_hump() {
        // Two humps (peaks 10 at t = 2 and 8 at t = 7, dip near t = 5) and
        // a wiggle of 0.05 on the first one's flank.
        let f = |t: f64| {
            10.0 * (-(t - 2.0) * (t - 2.0)).exp()
                + 8.0 * (-(t - 7.0) * (t - 7.0)).exp()
                + 0.05 * (9.0 * t).sin() * (-(t - 1.0) * (t - 1.0) * 4.0).exp()
        };
        let pts = sampled(f, 10.0);
        let dips = hump_dips(&pts, true, 0.5);
        assert_eq!(dips.len(), 1, "{dips:?}");
        assert!((dips[0] - 4.8).abs() < 0.3, "{dips:?}");
        // A prominence above the lower hump's: one hump.
        assert!(hump_dips(&pts, true, 9.0).is_empty());
        // Toward minima: the mirrored path has the same dip.
        let neg: Vec<(f64, f64)> = pts.iter().map(|&(t, v)| (t, -v)).collect();
        assert_eq!(hump_dips(&neg, false, 0.5), dips);
        // Monotonic: one hump at the end.
        assert!(hump_dips(&sampled(|t| t * t, 5.0), true, 0.1).is_empty());
    }

    #[test]
    fn at_most_four_humps_keep_the_deepest_dips() {
        // Six humps of height 1 (at odd multiples of π) over dips at 2πk
        // whose depth grows with t: the two shallowest dips (2π, 4π) are
        // merged away.
        let pi = std::f64::consts::PI;
        let f = |t: f64| 1.0 - (0.2 + 0.02 * t) * (0.5 + 0.5 * t.cos());
        let pts = sampled(f, 12.0 * pi);
        let all = hump_dips(&pts, true, 0.01);
        assert_eq!(all.len(), MAX_HUMPS - 1, "{all:?}");
        for (d, k) in all.iter().zip([3.0, 4.0, 5.0]) {
            assert!((d - 2.0 * pi * k).abs() < 0.1, "{all:?}");
        }
    }

    #[test]
    fn path_extremes_are_refined_between_samples() {
        let par = |t: f64| 5.0 - (t - 1.3) * (t - 1.3);
        let pts: Vec<(f64, f64)> = [0.0, 1.0, 2.0, 3.0].iter().map(|&t| (t, par(t))).collect();
        assert!(
            (path_extreme(&pts, true) - 5.0).abs() < 1e-12,
            "{}",
            path_extreme(&pts, true)
        );
        // Unequal steps still give the exact vertex of a parabola (away from the ends).
        let pts: Vec<(f64, f64)> = [0.0, 0.5, 1.0, 2.5, 2.7]
            .iter()
            .map(|&t| (t, par(t)))
            .collect();
        assert!((path_extreme(&pts, true) - 5.0).abs() < 1e-12);
        // Minimum of the mirrored samples.
        let neg: Vec<(f64, f64)> = pts.iter().map(|&(t, v)| (t, -v)).collect();
        assert!((path_extreme(&neg, false) + 5.0).abs() < 1e-12);
        // Extreme at an end (monotonic): the sample itself.
        let mono = [(0.0, 1.0), (1.0, 2.0), (2.0, 4.0)];
        assert_eq!(path_extreme(&mono, true), 4.0);
        assert_eq!(path_extreme(&mono, false), 1.0);
        assert_eq!(path_extreme(&[], true), f64::NEG_INFINITY);
    }

    #[test]
    fn a_path_extreme_is_continuous_as_the_samples_slide_past_the_peak() {
        // An asymmetric peak sampled every 1 s on a grid shifted by `off`: a
        // parabola through the largest sample and its neighbours jumps where
        // that sample changes; the Hermite curve's maximum does not.
        let f = |t: f64| 5.0 + (1.1 * (t - 2.3)).cos() + 0.3 * (0.8 * t).sin();
        let peak = |off: f64| {
            let pts: Vec<(f64, f64)> = (0..6).map(|k| k as f64 + off).map(|t| (t, f(t))).collect();
            path_extreme(&pts, true)
        };
        let vals: Vec<f64> = (0..=1000).map(|k| peak(k as f64 / 1000.0)).collect();
        let worst = vals
            .windows(2)
            .map(|w| (w[1] - w[0]).abs())
            .fold(0.0, f64::max);
        // The peak's own motion is ~1e-4 per shift; a jump would be ~1e-2.
        assert!(
            worst < 1e-3,
            "largest change between neighbouring shifts: {worst}"
        );
        let true_peak = (0..=400_000)
            .map(|k| f(0.5 + k as f64 * 1e-5))
            .fold(f64::NEG_INFINITY, f64::max);
        let (mut err, mut err_raw) = (0.0, 0.0);
        for (k, v) in vals.iter().enumerate() {
            let off = k as f64 / 1000.0;
            let raw = (0..6)
                .map(|j| f(j as f64 + off))
                .fold(f64::NEG_INFINITY, f64::max);
            assert!(
                *v >= raw - 1e-12 && (v - true_peak).abs() < 0.05,
                "{v} vs {true_peak}"
            );
            err += (v - true_peak).abs();
            err_raw += (raw - true_peak).abs();
        }
        assert!(
            err < 0.3 * err_raw,
            "mean error {err} vs sampled {err_raw} (×1000)"
        );
    }
}

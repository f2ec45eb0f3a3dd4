//! The integrators: explicit Runge–Kutta methods as data (Butcher
//! tableaux) behind one stage loop, and the step-size control of the
//! adaptive one. RK4 is POST's fixed-step method; Dormand–Prince 5(4)
//! controls its step by the embedded error estimate.

use super::ctx::{PhaseRt, Y};
use super::{Point, Run, SimError, Simulator};
use crate::problem::{Integrator, Phase};

/// An explicit Runge–Kutta method of `S` stages. Stage 0 is the derivative
/// at the step's start; stage s (1 ≤ s < S) is evaluated at t + c[s]·h and
/// y + h·Σ_{j<s} a[s][j]·k[j]; the step ends at y + (h / b_divisor)·Σ b[j]·k[j].
/// Weights are written as the method's usual fractions so that a tableau
/// gives the same numbers, bit for bit, as its hand-written form.
pub(super) struct Tableau<const S: usize> {
    pub c: [f64; S],
    pub a: [[f64; S]; S],
    pub b: [f64; S],
    pub b_divisor: f64,
    /// Error weights of an embedded pair: over the stages, and (`e_end`)
    /// over the derivative at the step's end (first same as last).
    pub e: Option<([f64; S], f64)>,
}

/// The classical fourth-order Runge–Kutta method (POST's).
pub(super) const RK4: Tableau<4> = Tableau {
    c: [0.0, 0.5, 0.5, 1.0],
    a: [
        [0.0; 4],
        [0.5, 0.0, 0.0, 0.0],
        [0.0, 0.5, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
    ],
    b: [1.0, 2.0, 2.0, 1.0],
    b_divisor: 6.0,
    e: None,
};

/// Dormand–Prince 5(4): the fifth-order solution, and the difference to
/// the embedded fourth-order one as the error estimate.
pub(super) const DOPRI5: Tableau<6> = Tableau {
    c: [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0],
    a: [
        [0.0; 6],
        [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
        [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
        [
            19372.0 / 6561.0,
            -25360.0 / 2187.0,
            64448.0 / 6561.0,
            -212.0 / 729.0,
            0.0,
            0.0,
        ],
        [
            9017.0 / 3168.0,
            -355.0 / 33.0,
            46732.0 / 5247.0,
            49.0 / 176.0,
            -5103.0 / 18656.0,
            0.0,
        ],
    ],
    b: [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
    b_divisor: 1.0,
    e: Some((
        [
            71.0 / 57600.0,
            0.0,
            -71.0 / 16695.0,
            71.0 / 1920.0,
            -17253.0 / 339200.0,
            22.0 / 525.0,
        ],
        -1.0 / 40.0,
    )),
};

/// y + h·Σ a_j·k_j over the nonzero a_j (j < `upto`), summed left to right
/// from the first (no zero terms: a stage that uses one derivative gets
/// exactly y + h·a·k). The test of a_j is made once per stage, not per
/// component.
#[inline(always)]
fn stage_state<const S: usize>(y: &Y, h: f64, a: &[f64; S], k: &[Y; S], upto: usize) -> Y {
    let mut acc: Option<Y> = None;
    for j in 0..upto {
        let aj = a[j];
        if aj != 0.0 {
            acc = Some(match acc {
                None => std::array::from_fn(|i| aj * k[j][i]),
                Some(s) => std::array::from_fn(|i| s[i] + aj * k[j][i]),
            });
        }
    }
    match acc {
        Some(s) => std::array::from_fn(|i| y[i] + h * s[i]),
        None => std::array::from_fn(|i| y[i] + h * 0.0),
    }
}

impl Simulator {
    /// One step of exactly `h` by `tab` from `cur` into `out`, ending at
    /// `t_land` when given (a time event landed on exactly). The stages are
    /// evaluated in `out`'s context, whose every field they overwrite (its
    /// caches are keyed by what they hold, so any earlier point's will do):
    /// no context is copied. Returns the stages' derivatives.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn rk_step<const S: usize>(
        &self,
        tab: &Tableau<S>,
        ph: &PhaseRt,
        cur: &Point,
        h: f64,
        t_land: Option<f64>,
        out: &mut Point,
        run: &mut Run,
    ) -> [Y; S] {
        let c = &mut out.ctx;
        let mut k = [[0.0f64; 7]; S];
        k[0] = cur.f;
        for s in 1..S {
            let ys = stage_state(&cur.y, h, &tab.a[s], &k, s);
            k[s] = c.eval(
                &self.env,
                ph,
                cur.t + tab.c[s] * h,
                cur.tp + tab.c[s] * h,
                &ys,
            );
        }
        run.evaluations += S - 1;
        let y1: Y = std::array::from_fn(|i| {
            cur.y[i] + h / tab.b_divisor * (0..S).map(|j| tab.b[j] * k[j][i]).sum::<f64>()
        });
        self.end_point(ph, cur, h, t_land, y1, out, run);
        k
    }

    /// A classical RK4 step of exactly `h` into `out`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn rk4_into(
        &self,
        ph: &PhaseRt,
        cur: &Point,
        h: f64,
        t_land: Option<f64>,
        out: &mut Point,
        run: &mut Run,
    ) {
        self.rk_step(&RK4, ph, cur, h, t_land, out, run);
    }

    /// A classical RK4 step of exactly `h`.
    pub(super) fn rk4(
        &self,
        ph: &PhaseRt,
        cur: &Point,
        h: f64,
        t_land: Option<f64>,
        run: &mut Run,
    ) -> Point {
        let mut out = cur.clone();
        self.rk4_into(ph, cur, h, t_land, &mut out, run);
        out
    }

    /// A Dormand–Prince 5(4) step of exactly `h` into `out` (the
    /// fifth-order point); returns the scaled error norm (≤ 1 accepts).
    #[allow(clippy::too_many_arguments)]
    fn dopri5_into(
        &self,
        ph: &PhaseRt,
        cur: &Point,
        h: f64,
        t_land: Option<f64>,
        rel_tol: f64,
        out: &mut Point,
        run: &mut Run,
    ) -> f64 {
        let k = self.rk_step(&DOPRI5, ph, cur, h, t_land, out, run);
        match DOPRI5.e {
            Some((e, e_end)) => {
                let err: Y = std::array::from_fn(|i| {
                    h * ((0..6).map(|j| e[j] * k[j][i]).sum::<f64>() + e_end * out.f[i])
                });
                error_norm(&err, &cur.y, rel_tol, ph.structure_mass_kg)
            }
            None => 0.0,
        }
    }

    /// The end of a step at `y`, evaluated in `out`'s context (the step's
    /// stages were evaluated there), with the quadratures carried on.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn end_point(
        &self,
        ph: &PhaseRt,
        cur: &Point,
        h: f64,
        t_land: Option<f64>,
        y: Y,
        out: &mut Point,
        run: &mut Run,
    ) {
        let t = t_land.unwrap_or(cur.t + h);
        let tp = t - ph.t_start_s;
        out.f = out.ctx.eval(&self.env, ph, t, tp, &y);
        run.evaluations += 1;
        out.integ = out.ctx.integrands(ph);
        let half = 0.5 * (t - cur.t);
        out.ctx.quad =
            std::array::from_fn(|i| cur.ctx.quad[i] + half * (cur.integ[i] + out.integ[i]));
        out.t = t;
        out.tp = tp;
        out.y = y;
    }

    /// One step of exactly `h` with the phase's integrator (no error
    /// control) into `out`.
    pub(super) fn fixed_step_into(
        &self,
        ph: &PhaseRt,
        cur: &Point,
        h: f64,
        t_land: Option<f64>,
        out: &mut Point,
        run: &mut Run,
    ) {
        match ph.integrator {
            Integrator::Rk4 => self.rk4_into(ph, cur, h, t_land, out, run),
            Integrator::DormandPrince { rel_tol, .. } => {
                self.dopri5_into(ph, cur, h, t_land, rel_tol, out, run);
            }
        }
    }

    /// One step of exactly `h` with the phase's integrator (no error control).
    pub(super) fn fixed_step(
        &self,
        ph: &PhaseRt,
        cur: &Point,
        h: f64,
        t_land: Option<f64>,
        run: &mut Run,
    ) -> Point {
        let mut out = cur.clone();
        self.fixed_step_into(ph, cur, h, t_land, &mut out, run);
        out
    }

    /// One accepted step of at most `h` (the adaptive integrator may take
    /// less) into `out`. Returns the step taken and the suggested next step.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn step_into(
        &self,
        ph: &PhaseRt,
        cur: &Point,
        h: f64,
        t_land: Option<f64>,
        phase: &Phase,
        out: &mut Point,
        run: &mut Run,
    ) -> Result<(f64, f64), SimError> {
        match ph.integrator {
            Integrator::Rk4 => {
                self.rk4_into(ph, cur, h, t_land, out, run);
                Ok((h, phase.step_s))
            }
            Integrator::DormandPrince {
                rel_tol,
                max_step_s,
            } => {
                let mut h = h.min(max_step_s);
                let mut land =
                    t_land.filter(|tl| (tl - cur.t - h).abs() <= 1e-12 * tl.abs().max(1.0));
                loop {
                    let err = self.dopri5_into(ph, cur, h, land, rel_tol, out, run);
                    let factor = if err > 0.0 {
                        (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
                    } else {
                        5.0
                    };
                    if err <= 1.0 {
                        return Ok((h, (h * factor).min(max_step_s)));
                    }
                    h *= factor.min(0.9);
                    land = None;
                    if h < 1e-10 * cur.t.abs().max(1.0) {
                        return Err(SimError::StepTooSmall {
                            phase: phase.name.clone(),
                            time_s: cur.t,
                            step_s: h,
                        });
                    }
                }
            }
        }
    }
}

/// The error estimate `err` of a step from `y`, scaled by the tolerance:
/// position and velocity errors relative to their vectors' sizes, the
/// propellant's to the vehicle's mass; ≤ 1 accepts.
fn error_norm(err: &Y, y: &Y, rel_tol: f64, structure_mass_kg: f64) -> f64 {
    let scale = |a: f64, b: f64| 1e-9 * rel_tol + rel_tol * a.max(b);
    let ep = (err[0].powi(2) + err[1].powi(2) + err[2].powi(2)).sqrt();
    let ev = (err[3].powi(2) + err[4].powi(2) + err[5].powi(2)).sqrt();
    let r0 = (y[0].powi(2) + y[1].powi(2) + y[2].powi(2)).sqrt();
    let v0 = (y[3].powi(2) + y[4].powi(2) + y[5].powi(2)).sqrt();
    (ep / scale(r0, r0))
        .max(ev / scale(v0, v0))
        .max(err[6].abs() / scale(y[6].abs() + structure_mass_kg, 0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y' = λy over one step, by the stage loop's arithmetic.
    fn step<const S: usize>(tab: &Tableau<S>, lambda: f64, h: f64) -> (f64, Option<f64>) {
        let mut k = [[0.0f64; 7]; S];
        k[0][0] = lambda;
        for s in 1..S {
            let mut y = [0.0; 7];
            y[0] = 1.0;
            let ys = stage_state(&y, h, &tab.a[s], &k, s)[0];
            k[s][0] = lambda * ys;
        }
        let y1 = 1.0 + h / tab.b_divisor * (0..S).map(|j| tab.b[j] * k[j][0]).sum::<f64>();
        let err = tab.e.map(|(e, e_end)| {
            h * ((0..S).map(|j| e[j] * k[j][0]).sum::<f64>() + e_end * lambda * y1)
        });
        (y1, err)
    }

    #[test]
    fn tableaux_are_consistent() {
        fn check<const S: usize>(tab: &Tableau<S>) {
            // Row sums equal the nodes; the weights sum to one.
            for s in 1..S {
                let row: f64 = tab.a[s].iter().sum();
                assert!((row - tab.c[s]).abs() < 1e-15, "row {s}");
            }
            let b: f64 = tab.b.iter().sum::<f64>() / tab.b_divisor;
            assert!((b - 1.0).abs() < 1e-15);
            if let Some((e, e_end)) = tab.e {
                assert!((e.iter().sum::<f64>() + e_end).abs() < 1e-15);
            }
        }
        check(&RK4);
        check(&DOPRI5);
    }

    #[test]
    fn orders_show_in_the_error_of_exponential_growth() {
        // One-step errors shrink as h^(p+1): 32× (RK4) and 64× (DP5) per halving.
        let ratio = |f: &dyn Fn(f64) -> f64| {
            let e = |h: f64| (f(h) - h.exp()).abs();
            e(0.1) / e(0.05)
        };
        let rk4 = ratio(&|h| step(&RK4, 1.0, h).0);
        let dp5 = ratio(&|h| step(&DOPRI5, 1.0, h).0);
        assert!((rk4 - 32.0).abs() < 2.0, "{rk4}");
        assert!((dp5 - 64.0).abs() < 6.0, "{dp5}");
        // The embedded estimate is of the fourth-order solution's error.
        let (y5, err) = step(&DOPRI5, 1.0, 0.1);
        let err = err.unwrap();
        assert!(err.abs() > (y5 - 0.1f64.exp()).abs(), "{err}");
        assert!(err.abs() < 1e-6, "{err}");
    }

    #[test]
    fn the_tableau_reproduces_the_hand_written_rk4_bit_for_bit() {
        let (lambda, h) = (-0.37, 0.731);
        let k1 = lambda;
        let k2 = lambda * (1.0 + 0.5 * h * k1);
        let k3 = lambda * (1.0 + 0.5 * h * k2);
        let k4 = lambda * (1.0 + h * k3);
        let hand = 1.0 + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        assert_eq!(step(&RK4, lambda, h).0.to_bits(), hand.to_bits());
    }
}

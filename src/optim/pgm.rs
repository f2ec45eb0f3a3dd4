//! POST's projected-gradient method (see docs/pgm.md), in scaled
//! variables with W = I. Each iteration:
//! 1. active set P: all equalities, and inequalities violated or within
//!    their tolerance of the bound; an inequality whose multiplier says the
//!    cost improves by moving into the feasible side leaves it (Rosen);
//!    variables on a bound the descent direction pushes against are held
//!    (projection and correction act on the others only);
//! 2. correction Δu_c = −Pᵀ(PPᵀ)⁻¹ĉ (minimum-norm Newton step);
//! 3. optimization Δu_o = K d along the projected gradient d = −g_p =
//!    −(I − Pᵀ(PPᵀ)⁻¹P) g, or, while the point is feasible and the active
//!    and held sets are those of the last step taken, along the projected
//!    conjugate gradient d = −g_p + β Π d_prev (Polak–Ribière+, Π the same
//!    projection, restarted after as many steps as there are free
//!    dimensions or when d is not clearly downhill); K from the desired cost
//!    change Δφ_d = −K gᵀd (POST's "desired change in cost");
//! 4. a one-dimensional search on α in u + Δu_c + αΔu_o (α ∈ {0, ½, 1, 2} and
//!    the minimum of the quadratic through α = 0, 1, 2, up to 8: a conjugate
//!    direction down a valley often wants a longer step) picks, from a
//!    feasible point, the lowest corrected cost (f − λᵀĉ over the active set: the cost once
//!    the next correction has taken the point onto the constraints) whose
//!    violation does not exceed the correction-only point's or two
//!    tolerances; from an infeasible one the least violated
//!    trial (cost breaks ties among feasible ones), so that feasibility comes
//!    first. A trial more than a tenth of a tolerance off the
//!    constraints is first restored: up to three more correction steps with
//!    the same sensitivities (capped like the step), each kept when it
//!    lowers the violation, the next flown while the last one halved it
//!    (with tight tolerances one is not enough). The optimization step leaves the constraint surface at
//!    second order; judged by the raw cost, cost bought with violation
//!    within the tolerance is handed back by the next correction, a limit
//!    cycle on curved constraints (VLS-alfa's orbit constraints, where the
//!    cost then wandered by ±0.01 kg and POST's rule never fired);
//! 5. per-variable caps scale the whole step (direction kept). When not even
//!    the correction alone can be simulated (it flies too far), the whole
//!    step is shortened to ½, ¼ or ⅛ until one can.
//!
//! Choices where docs/pgm.md leaves room: the conjugate direction of step 3,
//! still first-order and still on the linearized constraints (PΔu_o = 0):
//! steepest descent zig-zags along a narrow curved valley (the shuttle's
//! pitch rates) with ever smaller steps until POST's rule stops it; Δφ_d
//! starts at 1e-3 of the scaled cost and follows the achieved change of the corrected cost (×1.5, at most
//! 10×/iteration; ×¼ when none or when the step was refused, whose gain is
//! only what the correction hands back; held while the point is
//! infeasible, where trials are chosen for feasibility); the merit
//! of step 4 is a filter (cost subject to no worse violation) rather than a
//! fixed-weight penalty, which needs no weights and keeps POST's intent that
//! the optimization step not disturb the constraints. Converged when all
//! constraints are within tolerance and either the first-order optimality
//! (measured as SQP measures it) is within tolerance, or — POST's rule — the
//! corrected cost changed by less than 1e-7 of itself (scaled, at least
//! 1e-7) over three iterations (a refused step counts only once Δφ_d itself
//! is below that) with the optimality within ten tolerances relative to
//! the cost gradient (×‖g‖∞ when that exceeds 1, as docs/pgm.md measures the
//! projected gradient against |g|); the message says which. A first-order
//! method crawls along a flat, curved valley: on VLS-alfa the cost is at
//! the optimum to 1e-6 kg while the absolute optimality is still 4e-3 per
//! 100 kg of payload gradient. A cost that no longer changes otherwise is a
//! stall.

use faer::Mat;
use faer::linalg::solvers::Solve;

use super::dense::{dot, norm_inf};
use super::driver::{Progress, Solver, State};
use super::kkt::{kkt_multipliers, mask, on_bounds, optimality};
use super::nlp::{Eval, Scaled};
use super::{Settings, Status};

/// Restoring corrections at most per trial of the optimization step.
const RESTORATIONS: usize = 3;

/// PGM's state between iterations.
pub(crate) struct Pgm {
    settings: Settings,
    /// The current point (scaled) and its evaluation.
    x: Vec<f64>,
    e: Eval,
    /// The desired cost change Δφ_d.
    desired: f64,
    /// Restarts of the desired cost change after a stall while feasible.
    restarts: usize,
    last_step: f64,
    /// W^-½ of the diagonal variable weight.
    w_inv_sqrt: Vec<f64>,
    /// The last positive change of the corrected cost.
    last_gain: f64,
    /// The conjugate-gradient memory of the last step taken (ũ).
    cg: Option<Conjugate>,
}

/// What the next iteration's conjugate direction is built from: the
/// optimization direction and the projected gradient of the iteration that
/// took it, and the set it was projected on (a change restarts).
#[derive(Clone)]
struct Conjugate {
    dir: Vec<f64>,
    gp: Vec<f64>,
    active: Vec<usize>,
    held: Vec<bool>,
    steps: usize,
}

impl Pgm {
    /// PGM from the scaled start `(x, e)`.
    pub(crate) fn new(settings: &Settings, x: Vec<f64>, e: Eval) -> Pgm {
        let n = x.len();
        Pgm {
            settings: settings.clone(),
            desired: 1e-3 * e.f.abs().max(1e-6),
            x,
            e,
            restarts: 0,
            last_step: 0.0,
            w_inv_sqrt: vec![1.0; n],
            last_gain: 0.0,
            cg: None,
        }
    }
}

impl Solver for Pgm {
    fn current(&self) -> Option<(&Eval, f64)> {
        Some((&self.e, self.last_step))
    }

    fn iterate(&mut self, st: &mut State, k: usize) -> Progress {
        let settings = &self.settings;
        // Targeting minimizes the scaled change ½‖x̂ − x̂₀‖² (the driver's
        // objective): only the weights and the infeasibility test see it.
        let (n, targeting) = (self.x.len(), st.targeting());
        let (xh, e) = (self.x.clone(), self.e.clone());
        let mut desired = self.desired;
        let mut restarts = self.restarts;
        let mut last_step = self.last_step;
        let mut w_inv_sqrt = self.w_inv_sqrt.clone();
        let mut last_gain = self.last_gain;
        let (mut sens, mut g) = match st.derivatives(k, &xh, &e, settings, last_step, None) {
            Ok(d) => d,
            Err(msg) => return Progress::stop(Status::SimulationFailed, msg, k),
        };
        if k == 0
            && !targeting
            && n <= settings.fd_hessian_max_variables
            && let Some(w) = variable_weights(st, &xh, &e, &g, &sens.jac)
        {
            w_inv_sqrt = w;
        }
        // Convergence is measured as SQP measures it, in û; POST's cost-change
        // rule takes the optimality relative to the cost gradient (PGM.md).
        let g_scale = norm_inf(&g).max(1.0);
        let kkt = optimality(&st.sc, &xh, &g, &sens.jac, &e.c);
        for (j, w) in w_inv_sqrt.iter().enumerate() {
            g[j] *= w;
            sens.jac.iter_mut().for_each(|row| row[j] *= w);
        }
        let Projection {
            active,
            held,
            p,
            lam,
            gp,
        } = projection(&st.sc, &xh, &e, &g, &sens.jac);
        let c_act: Vec<f64> = active.iter().map(|&i| e.c[i]).collect();
        let du_c = min_norm_correction(n, &p, &c_act);
        // The cost corrected to first order for the active constraints'
        // residuals: what the point would cost once the correction step
        // brought it onto them. Judged by it, cost bought with violation
        // within the tolerance is no gain (a limit cycle on curved
        // constraints otherwise: VLS-alfa's orbit).
        let corrected = |t: &Eval| {
            t.f - active
                .iter()
                .zip(&lam)
                .map(|(&i, l)| l * t.c[i])
                .sum::<f64>()
        };
        let f_corr = corrected(&e);
        let viol = st.sc.violation(&e.c);
        let opt = kkt;
        st.log(k, &e, opt, last_step);
        if viol <= 1.0 && opt <= settings.optimality_tolerance {
            return Progress::stop(
                Status::Converged,
                "constraints met and projected gradient small",
                k,
            );
        }
        if st.stalled() {
            // POST's rule: the cost no longer changes over successive iterations.
            if viol <= 1.0 && opt <= 10.0 * settings.optimality_tolerance * g_scale {
                return Progress::stop(
                    Status::Converged,
                    "constraints met and the cost change below tolerance for three iterations (POST's rule)",
                    k,
                );
            }
            // Feasible but not yet stationary: the desired cost change has
            // shrunk too far (zig-zag); start it over a few times first.
            if viol <= 1.0 && restarts < 5 {
                restarts += 1;
                st.moving();
                // From the last gain achieved: near the optimum the
                // starting size would only be refused again.
                desired = if last_gain > 0.0 {
                    1.5 * last_gain
                } else {
                    1e-3 * e.f.abs().max(1e-6)
                };
            } else {
                let msg = if viol > 1.0 {
                    "stalled: the cost no longer changes, constraints not met"
                } else {
                    "stalled: the cost no longer changes, optimality above ten tolerances"
                };
                return Progress::stop(Status::LineSearchFailed, msg, k);
            }
        }
        // A projected gradient at rounding level (a square system: no
        // freedom left) gives no optimization step, and no trials of one.
        let gp2 = dot(&gp, &gp);
        let no_freedom = gp2.sqrt() <= 1e-8 * norm_inf(&g).max(1e-300);
        let free = held
            .iter()
            .filter(|h| !**h)
            .count()
            .saturating_sub(active.len());
        let dir = conjugate_direction(self.cg.as_ref(), &gp, &active, &held, &p, free)
            .filter(|_| viol <= 1.0);
        let (dir, steps) = match dir {
            Some((d, s)) => (d, s),
            None => (gp.iter().map(|v| -v).collect(), 0),
        };
        // Δφ_d = K (−gᵀd), and −gᵀd = −g_pᵀd with d in P's null space
        // (‖g_p‖² along the projected gradient).
        let slope = -dot(&gp, &dir);
        let du_o: Vec<f64> = if no_freedom {
            vec![0.0; n]
        } else {
            let kk = desired / slope;
            dir.iter().map(|v| kk * v).collect()
        };
        // Back from ũ to û.
        let du_c: Vec<f64> = du_c.iter().zip(&w_inv_sqrt).map(|(d, w)| d * w).collect();
        let du_o: Vec<f64> = du_o.iter().zip(&w_inv_sqrt).map(|(d, w)| d * w).collect();
        let cap = settings.max_step;
        let (lower, upper) = (st.sc.lower.clone(), st.sc.upper.clone());
        // `from + d`, d scaled down to the cap (direction kept), within the bounds.
        let step_from = |from: &[f64], mut d: Vec<f64>| -> Vec<f64> {
            let dn = norm_inf(&d);
            if dn > cap {
                d.iter_mut().for_each(|v| *v *= cap / dn);
            }
            from.iter()
                .zip(&d)
                .enumerate()
                .map(|(j, (x, di))| (x + di).clamp(lower[j], upper[j]))
                .collect()
        };
        let trial = |alpha: f64| -> Vec<f64> {
            step_from(
                &xh,
                du_c.iter().zip(&du_o).map(|(a, b)| a + alpha * b).collect(),
            )
        };
        let mut tried: Vec<(f64, Vec<f64>, Eval)> = Vec::new();
        let alphas: &[f64] = if no_freedom {
            &[0.0]
        } else {
            &[0.0, 0.5, 1.0, 2.0]
        };
        // Flies the trial at α; a failed simulation is no trial.
        let attempt = |a: f64, st: &mut State, tried: &mut Vec<(f64, Vec<f64>, Eval)>| {
            let xt = trial(a);
            let Some(et) = st.trial(&xt) else { return };
            // Restoration: the optimization step leaves the constraint surface
            // at second order; corrections with the same sensitivities (a
            // chord Newton iteration, one flight each) bring the trial back
            // before it is judged, for as long as each one still halves the
            // violation. With tight tolerances one is not enough: the
            // departure, in tolerances, grows with their inverse.
            let (mut xt, mut et) = (xt, et);
            if a > 0.0 && !active.is_empty() {
                for _ in 0..RESTORATIONS {
                    let v = st.sc.violation(&et.c);
                    if v <= 0.1 {
                        break;
                    }
                    let c_t: Vec<f64> = active.iter().map(|&i| et.c[i]).collect();
                    let d: Vec<f64> = min_norm_correction(n, &p, &c_t)
                        .iter()
                        .zip(&w_inv_sqrt)
                        .map(|(dj, w)| dj * w)
                        .collect();
                    let xr = step_from(&xt, d);
                    match st.trial(&xr) {
                        Some(er) if st.sc.violation(&er.c) < v => {
                            let halved = st.sc.violation(&er.c) <= 0.5 * v;
                            (xt, et) = (xr, er);
                            if !halved {
                                break;
                            }
                        }
                        _ => break,
                    }
                }
            }
            tried.push((a, xt, et));
        };
        for &a in alphas {
            attempt(a, st, &mut tried);
        }
        if !no_freedom && tried.len() == 4 {
            // Minimum of the quadratic through α = 0, 1, 2 in cost.
            let (f0, f1, f2) = (tried[0].2.f, tried[2].2.f, tried[3].2.f);
            let curv = f2 - 2.0 * f1 + f0;
            if curv > 0.0 {
                let a = (0.5 * (3.0 * f0 - 4.0 * f1 + f2) / curv).clamp(0.0, 8.0);
                if ![0.0, 0.5, 1.0, 2.0].contains(&a) {
                    attempt(a, st, &mut tried);
                }
            }
        }
        // None better than the correction alone: the cost is curved on a
        // shorter scale than the desired change; backtrack along the step.
        if !no_freedom && tried.len() >= 2 {
            let f_corr = tried[0].2.f;
            let v0 = st.sc.violation(&tried[0].2.c).max(10.0);
            let better = |t: &(f64, Vec<f64>, Eval), st: &State| {
                t.0 > 0.0 && t.2.f < f_corr && st.sc.violation(&t.2.c) <= v0
            };
            if tried[0].0 == 0.0 && !tried.iter().any(|t| better(t, st)) {
                for a in [0.1, 0.01, 0.001] {
                    attempt(a, st, &mut tried);
                    if tried.last().is_some_and(|t| better(t, st)) {
                        break;
                    }
                }
            }
        }
        // The correction alone could not be simulated (it flies too far):
        // shorten the whole step until it can.
        if !tried.iter().any(|t| t.0 == 0.0) {
            let full = trial(0.0);
            for s in [0.5, 0.25, 0.125] {
                let xt: Vec<f64> = xh.iter().zip(&full).map(|(x, f)| x + s * (f - x)).collect();
                if let Some(et) = st.trial(&xt) {
                    tried.insert(0, (0.0, xt, et));
                    break;
                }
            }
        }
        // Filter: lowest cost among trials no more violated than the correction alone.
        let Some(v_corr) = tried
            .iter()
            .find(|t| t.0 == 0.0)
            .map(|t| st.sc.violation(&t.2.c))
        else {
            // Even a shortened correction could not be simulated.
            return Progress::stop(
                Status::LineSearchFailed,
                "the correction step could not be simulated",
                k + 1,
            );
        };
        // Up to two tolerances (or what the correction alone leaves): cost
        // bought with a larger violation is handed back by the next
        // correction, and trading it back and forth is a limit cycle, not
        // progress.
        let limit = v_corr.max(2.0);
        // Off the constraints, feasibility first (PGM.md's first phase): the
        // least violated trial, cost deciding only among the feasible.
        let infeasible = viol > 1.0;
        let Some((alpha, xt, et)) = tried
            .into_iter()
            .filter(|t| st.sc.violation(&t.2.c) <= limit)
            .min_by(|a, b| {
                if infeasible {
                    let (va, vb) = (st.sc.violation(&a.2.c), st.sc.violation(&b.2.c));
                    va.max(1.0)
                        .total_cmp(&vb.max(1.0))
                        .then(a.2.f.total_cmp(&b.2.f))
                } else {
                    corrected(&a.2).total_cmp(&corrected(&b.2))
                }
            })
        else {
            return Progress::stop(
                Status::LineSearchFailed,
                "no trial step was acceptable",
                k + 1,
            );
        };
        if viol <= 1.0 && v_corr > viol.max(1.0) && alpha == 0.0 && e.f <= et.f {
            st.stalled_once_more();
        }
        let change = f_corr - corrected(&et);
        // A step refused (the correction alone kept) is no evidence of
        // convergence while the desired change is still above the cost
        // tolerance: it only says that the step was too long.
        let cost_tol = 1e-7 * e.f.abs().max(1.0);
        if change.abs() < cost_tol && (alpha > 0.0 || desired <= cost_tol) {
            st.stalled_once_more();
        } else {
            st.moving();
        }
        if change > 0.0 && alpha > 0.0 {
            last_gain = change;
        }
        // Off the constraints the trials are chosen for feasibility, and the
        // corrected cost says nothing of the step's size: keep it. A refused
        // step (the correction alone taken) gains only what the correction
        // hands back, nothing the optimization step could do: it shrinks.
        if !infeasible {
            desired = if change > 0.0 && alpha > 0.0 {
                (1.5 * change).min(10.0 * desired)
            } else {
                0.25 * desired
            }
            .max(1e-12);
        }
        if targeting && viol > 1.0 && st.sc.violation(&et.c) >= viol {
            return Progress::stop(
                Status::Infeasible,
                "the correction step no longer reduces the violation",
                k + 1,
            );
        }
        last_step = norm_inf(&xt.iter().zip(&xh).map(|(a, b)| a - b).collect::<Vec<_>>());
        self.cg = (alpha > 0.0 && !no_freedom && !infeasible).then(|| Conjugate {
            dir,
            gp,
            active,
            held,
            steps: steps + 1,
        });
        self.x = xt;
        self.e = et;
        self.desired = desired;
        self.restarts = restarts;
        self.last_step = last_step;
        self.w_inv_sqrt = w_inv_sqrt;
        self.last_gain = last_gain;
        Progress::Continue
    }
}

/// The diagonal weight W (POST's variable weighting) as W^-½: |diag ∇²L|
/// from one finite-difference batch at the start, normalized to a geometric
/// mean of 1. The method then runs in ũ = W^½ û, where W = I. None when the
/// batch fails or gives no curvature.
fn variable_weights(
    st: &mut State,
    xh: &[f64],
    e: &Eval,
    g: &[f64],
    jac: &[Vec<f64>],
) -> Option<Vec<f64>> {
    let n = xh.len();
    let (_, hf, hc) = super::fd::hessians(&st.sc, xh, e, 1e-3).ok()?;
    st.evaluations += n + n * (n + 1) / 2;
    // Every inequality is a candidate (those the weights are for may
    // become active only later), kept when its multiplier has the
    // sign of an active one.
    let candidates = vec![0.0; e.c.len()];
    let (lam, _) = kkt_multipliers(&st.sc, xh, g, jac, &candidates);
    let diag: Vec<f64> = (0..n)
        .map(|j| (hf[j][j] + lam.iter().zip(&hc).map(|(l, h)| l * h[j][j]).sum::<f64>()).abs())
        .collect();
    let top = diag.iter().fold(0.0f64, |a, v| a.max(*v));
    if !(top > 0.0 && top.is_finite()) {
        return None;
    }
    let floored: Vec<f64> = diag.iter().map(|v| v.max(1e-6 * top)).collect();
    let mean = (floored.iter().map(|v| v.ln()).sum::<f64>() / n as f64).exp();
    Some(floored.iter().map(|v| (mean / v).sqrt()).collect())
}

/// One iteration's projection (weighted derivatives).
struct Projection {
    /// The active constraints by Rosen's rule.
    active: Vec<usize>,
    /// The variables held on a bound (masked out of all that follows).
    held: Vec<bool>,
    /// The active rows P.
    p: Vec<Vec<f64>>,
    /// The projection coefficients λ = (PPᵀ)⁻¹P g.
    lam: Vec<f64>,
    /// The projected gradient g_p.
    gp: Vec<f64>,
}

/// The active set by Rosen's rule and the projection on it, with the
/// variables held on a bound masked out (weighted derivatives `g`, `jac`).
fn projection(sc: &Scaled, xh: &[f64], e: &Eval, g: &[f64], jac: &[Vec<f64>]) -> Projection {
    // Variables on a bound that the descent direction pushes against are
    // held: they join the active set as bound rows, so the projection
    // and the correction leave them where they are and the step stays
    // on the linearized constraints (zeroing their components after
    // the projection instead took the step off them, and the
    // restoration and the desired cost change then fought each other:
    // HS71, whose x0 ends on its bound, crawled).
    let on_bound = |j: usize| on_bounds(sc, xh, j);
    let mut held: Vec<bool> = (0..xh.len())
        .map(|j| {
            let (lo, up) = on_bound(j);
            lo || up
        })
        .collect();
    loop {
        let jac_free: Vec<Vec<f64>> = jac.iter().map(|row| mask(row, &held)).collect();
        let g_free = mask(g, &held);
        // Active set with Rosen's rule.
        let mut active: Vec<usize> = (0..e.c.len())
            .filter(|&i| sc.eq[i] || e.c[i] >= -1.0)
            .collect();
        let (mut p, mut lam) = project(&jac_free, &active, &g_free);
        loop {
            let drop = active
                .iter()
                .enumerate()
                // λ is the projection coefficient (−1 × the KKT multiplier):
                // λ > 0 means the cost improves by moving into the feasible side.
                .find(|(k, i)| !sc.eq[**i] && e.c[**i] <= 0.0 && lam[*k] > 0.0)
                .map(|(k, _)| k);
            match drop {
                Some(k) => {
                    active.remove(k);
                    (p, lam) = project(&jac_free, &active, &g_free);
                }
                None => break,
            }
        }
        // g_p = g − Pᵀλ (zero on the held variables).
        let mut gp = g_free;
        for (r, l) in p.iter().zip(&lam) {
            for (x, v) in gp.iter_mut().zip(r) {
                *x -= l * v;
            }
        }
        // A held variable whose full component points inward is let go.
        let inward: Vec<usize> = (0..xh.len())
            .filter(|&j| held[j])
            .filter(|&j| {
                let full = g[j]
                    - active
                        .iter()
                        .zip(&lam)
                        .map(|(&i, l)| l * jac[i][j])
                        .sum::<f64>();
                let (lo, up) = on_bound(j);
                !((lo && full >= 0.0) || (up && full <= 0.0))
            })
            .collect();
        if inward.is_empty() {
            return Projection {
                active,
                held,
                p,
                lam,
                gp,
            };
        }
        for j in inward {
            held[j] = false;
        }
    }
}

/// The projected Polak–Ribière (PR+) direction −g_p + β Π d_prev, with Π
/// the projection on the current active rows' null space, and how many
/// conjugate steps it continues; None (a restart along −g_p) when there is
/// no last step, the active or held set changed, the free dimensions are
/// used up, β is not positive, or the direction is not clearly downhill.
fn conjugate_direction(
    cg: Option<&Conjugate>,
    gp: &[f64],
    active: &[usize],
    held: &[bool],
    p: &[Vec<f64>],
    free: usize,
) -> Option<(Vec<f64>, usize)> {
    let cg = cg?;
    if cg.active != active || cg.held != held || cg.steps >= free.max(1) {
        return None;
    }
    let prev2 = dot(&cg.gp, &cg.gp);
    let beta = (dot(gp, gp) - dot(gp, &cg.gp)) / prev2;
    if !(beta > 0.0 && beta.is_finite()) {
        return None;
    }
    let mut d: Vec<f64> = cg.dir.iter().map(|v| beta * v).collect();
    let y = solve_ppt(p, &p.iter().map(|r| dot(r, &d)).collect::<Vec<_>>());
    for (r, yi) in p.iter().zip(&y) {
        for (dj, v) in d.iter_mut().zip(r) {
            *dj -= yi * v;
        }
    }
    for (dj, g) in d.iter_mut().zip(gp) {
        *dj -= g;
    }
    let downhill = -dot(gp, &d);
    (downhill >= 0.2 * dot(gp, gp).sqrt() * dot(&d, &d).sqrt()).then_some((d, cg.steps))
}

/// Active rows P and multipliers λ = (PPᵀ)⁻¹P g.
fn project(jac: &[Vec<f64>], active: &[usize], g: &[f64]) -> (Vec<Vec<f64>>, Vec<f64>) {
    let p: Vec<Vec<f64>> = active.iter().map(|&i| jac[i].clone()).collect();
    let pg: Vec<f64> = p.iter().map(|r| dot(r, g)).collect();
    let lam = solve_ppt(&p, &pg);
    (p, lam)
}

/// Δu_c = −Pᵀ(PPᵀ)⁻¹c.
fn min_norm_correction(n: usize, p: &[Vec<f64>], c: &[f64]) -> Vec<f64> {
    let y = solve_ppt(p, c);
    let mut d = vec![0.0; n];
    for (r, yi) in p.iter().zip(&y) {
        for (dj, v) in d.iter_mut().zip(r) {
            *dj -= yi * v;
        }
    }
    d
}

/// Solves (PPᵀ + εI) y = r with faer (ε guards dependent constraints).
fn solve_ppt(p: &[Vec<f64>], r: &[f64]) -> Vec<f64> {
    let m = p.len();
    if m == 0 {
        return Vec::new();
    }
    let mut a = Mat::<f64>::from_fn(m, m, |i, j| dot(&p[i], &p[j]));
    let trace: f64 = (0..m).map(|i| a[(i, i)]).sum();
    for i in 0..m {
        a[(i, i)] += 1e-14 * trace.max(1e-300);
    }
    let rhs = Mat::<f64>::from_fn(m, 1, |i, _| r[i]);
    let y = a.full_piv_lu().solve(&rhs);
    (0..m).map(|i| y[(i, 0)]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn memory(dir: Vec<f64>, gp: Vec<f64>) -> Conjugate {
        Conjugate {
            dir,
            gp,
            active: vec![0],
            held: vec![false; 3],
            steps: 1,
        }
    }

    #[test]
    fn the_conjugate_direction_stays_on_the_constraints_and_goes_downhill() {
        // One active row x0 + x1 + x2; last step along −g_p,prev.
        let p = vec![vec![1.0, 1.0, 1.0]];
        let cg = memory(vec![-1.0, 1.0, 0.0], vec![1.0, -1.0, 0.0]);
        let gp = [0.5, 0.5, -1.0];
        let (d, steps) = conjugate_direction(Some(&cg), &gp, &[0], &[false; 3], &p, 2).unwrap();
        assert_eq!(steps, 1);
        // β = (‖g_p‖² − g_p·g_p,prev)/‖g_p,prev‖² = (1.5 − 0)/2 = 0.75.
        let expect = [-0.5 - 0.75, -0.5 + 0.75, 1.0];
        for (a, b) in d.iter().zip(expect) {
            assert!((a - b).abs() < 1e-12, "{d:?}");
        }
        assert!(dot(&p[0], &d).abs() < 1e-12);
        assert!(dot(&gp, &d) < 0.0);
    }

    #[test]
    fn the_conjugate_direction_restarts() {
        let p = vec![vec![1.0, 1.0, 1.0]];
        let cg = memory(vec![-1.0, 1.0, 0.0], vec![1.0, -1.0, 0.0]);
        let gp = [0.5, 0.5, -1.0];
        let held = [false; 3];
        // No memory, another active set, a held variable, the free
        // dimensions used up, β ≤ 0 (the gradient came back).
        assert!(conjugate_direction(None, &gp, &[0], &held, &p, 2).is_none());
        assert!(conjugate_direction(Some(&cg), &gp, &[1], &held, &p, 2).is_none());
        let one_held = [true, false, false];
        assert!(conjugate_direction(Some(&cg), &gp, &[0], &one_held, &p, 2).is_none());
        assert!(conjugate_direction(Some(&cg), &gp, &[0], &held, &p, 1).is_none());
        let back = [1.0, -1.0, 0.0];
        assert!(conjugate_direction(Some(&cg), &back, &[0], &held, &p, 2).is_none());
        // β = 75: the old direction swamps −g_p, and d is nearly
        // perpendicular to it (cosine 0.01).
        let small = memory(vec![-1.0, 1.0, 0.0], vec![0.1, -0.1, 0.0]);
        assert!(conjugate_direction(Some(&small), &gp, &[0], &held, &p, 2).is_none());
    }
}

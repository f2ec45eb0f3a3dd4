//! SQP: at each iterate a QP with the damped-BFGS Hessian of the Lagrangian
//! and the linearized constraints, solved by Clarabel. The QP is always posed
//! in elastic (ℓ1-penalty) form, so inconsistent linearizations give the step
//! that reduces the violation most instead of failing. Steps are limited by a
//! trust radius and the bounds, and accepted by a backtracking line search on
//! the ℓ1 merit f̂ + μ‖ĉ violation‖₁ (violations within 1 % of their
//! tolerance free, μ following the multipliers down as well as up); a trial
//! point whose simulation fails is a rejected step. Convergence is tested
//! on the scaled KKT conditions; as in PGM (POST's rule), a feasible point
//! whose optimality is within ten tolerances also counts when the objective
//! has stopped changing (relative change below 1e-7 for three iterations) or
//! the QP predicts no gain: the simulated trajectory is only C¹ where a
//! table axis touches a breakpoint, and near such optima the gradient is too
//! sharp for the tolerance itself.
//! When no trial step is accepted, or the accepted steps creep far below the
//! finite-difference step, the derivatives at the point are taken once more
//! with 1/16 of the finite-difference step before the solver gives up: a
//! forward difference that straddles a small jump of the simulation (a
//! located switch moving onto the step grid) gives a column of nonsense.
//! Without an objective (targeting) the QP minimizes ½‖d‖²: the minimum-norm
//! change of the scaled variables that meets the linearized targets.

use super::qp::{self, Qp};
use super::{Iteration, Nlp, Settings, Solution, Status, Tracker, dot, norm_inf};

/// Elastic penalty relative to the merit penalty.
const ELASTIC_FACTOR: f64 = 100.0;
/// Violations below this fraction of their tolerance cost nothing in the
/// merit function when optimizing. Each QP still aims at zero; but with
/// tight tolerances the multipliers, and so the penalty, are large, and a
/// step along curved constraints, whose miss grows with the step squared,
/// failed the ratio test on misses far inside the tolerance until the
/// trust region collapsed.
const MERIT_SLACK: f64 = 0.01;
/// Factor on the merit penalty at each iteration before the multipliers
/// raise it again. Chosen on the shuttle (from POST's and from half its
/// pitch rates), a payload-maximizing launcher with orbit targets and the
/// tight-circle test: 0.7 to 0.8 served them all, and at 0.9 the launcher
/// needed over 60 iterations, while the penalty followed the QP's
/// multipliers even with the trust radius binding. Since they count only
/// inside the radius the launcher takes 7 iterations at 0.5, 0.7 and 0.9
/// alike; the shuttle takes 19 / 12 / 12 iterations (cold start 18 / 18 /
/// 19) and two_burn_transfer 19 / 12 / 12.
const PENALTY_DECAY: f64 = 0.7;
/// Accepted steps in a row below CREEPING_FRACTION of the finite-difference
/// step after which the derivatives are taken afresh with a smaller step;
/// twice as many, and the solve counts as stalled.
const CREEPING_STEPS: usize = 3;
const CREEPING_FRACTION: f64 = 1e-2;

/// Runs SQP.
pub fn solve(nlp: &dyn Nlp, settings: &Settings, observer: &mut dyn FnMut(&Iteration)) -> Solution {
    let (mut tr, mut xh, mut e) = match Tracker::start(nlp) {
        Ok(s) => s,
        Err(sol) => return sol,
    };
    let n = xh.len();
    let targeting = nlp.objective().is_none();
    let mut b = identity(n);
    let mut mu = 1.0f64;
    // Trust region: accept at ratio ≥ 0.1, grow ×2 above 0.5 at the boundary,
    // shrink to half the step below 0.25.
    let (acc, grow_at, shrink_at) = (0.1, 0.5, 0.25);
    let mut radius = settings.max_step;
    let mut prev: Option<(Vec<f64>, Vec<f64>)> = None; // (x, ∇L at x with the new λ computed later)
    let mut prev_grad: Option<(Vec<f64>, Vec<Vec<f64>>)> = None;
    let mut last_step = 0.0;
    let fd_hessian = !targeting && n <= settings.fd_hessian_max_variables;
    let mut restarted = false;
    // Finite-difference step factor: a step that finds no progress is retried
    // once with derivatives from 1/16 of the step (a forward difference that
    // straddles a tiny jump of the simulation gives a column of nonsense).
    let mut fd_factor = 1.0;
    let mut f_prev = f64::NAN;
    let mut stationary = 0;
    let mut creeping = 0;
    for k in 0..settings.max_iterations {
        // At the start of a small problem one batch gives the Hessian and the
        // derivatives together; otherwise plain finite differences.
        let start_batch = if k == 0 && fd_hessian && !targeting {
            super::fd::hessians(&tr.sc, &xh, &e, 1e-3).ok()
        } else {
            None
        };
        let fd_settings = Settings {
            fd_step: Some(settings.step() * fd_factor),
            ..settings.clone()
        };
        let (sens, g) = match tr.derivatives(
            observer,
            k,
            &xh,
            &e,
            &fd_settings,
            last_step,
            start_batch.as_ref().map(|(s, _, _)| s.clone()),
        ) {
            Ok(d) => d,
            Err(msg) => return tr.finish(Status::SimulationFailed, msg, k),
        };
        let (lam_kkt, held) = kkt_multipliers(&tr, &xh, &g, &sens.jac, &e.c);
        // Damped BFGS update of the Lagrangian Hessian (identity when targeting).
        if let (Some((_, hf, hc)), false) = (&start_batch, targeting) {
            b = initial_hessian(&g, &lam_kkt, hf, hc, settings);
        } else if k == 0 && !targeting {
            let scale = (norm_inf(&g) / settings.max_step).max(1e-8);
            b.iter_mut().enumerate().for_each(|(i, r)| r[i] = scale);
        }
        if let (Some((xp, _)), Some((gp, jp)), false) = (&prev, &prev_grad, targeting) {
            let s: Vec<f64> = xh.iter().zip(xp).map(|(a, b)| a - b).collect();
            // Multipliers for the update: least squares at the new point on
            // the active constraints (the QP's are distorted whenever the
            // trust region binds).
            let gl_new = grad_lagrangian(&g, &sens.jac, &lam_kkt);
            let gl_old = grad_lagrangian(gp, jp, &lam_kkt);
            let y: Vec<f64> = gl_new.iter().zip(&gl_old).map(|(a, b)| a - b).collect();
            if k == 1 && !fd_hessian {
                // Shanno–Phua: rescale the initial matrix to the observed curvature.
                let (sy, yy) = (dot(&s, &y), dot(&y, &y));
                if sy > 0.0 {
                    b = identity(n);
                    b.iter_mut().enumerate().for_each(|(i, r)| r[i] = yy / sy);
                }
            }
            bfgs_update(&mut b, &s, &y);
        }
        let opt = stationarity(&g, &sens.jac, &lam_kkt, &held);
        let viol = tr.sc.violation(&e.c);
        tr.log(observer, k, &e, opt, last_step);
        if k > 0 && viol <= 1.0 && opt <= settings.optimality_tolerance {
            return tr.finish(Status::Converged, "KKT conditions met", k);
        }
        let acceptable = viol <= 1.0 && opt <= 10.0 * settings.optimality_tolerance;
        if !targeting && (e.f - f_prev).abs() < 1e-7 * e.f.abs().max(1.0) {
            stationary += 1;
        } else {
            stationary = 0;
        }
        f_prev = e.f;
        if acceptable && stationary >= 3 {
            return tr.finish(
                Status::Converged,
                "constraints met, optimality within ten tolerances and the objective stationary for three iterations (POST's rule)",
                k,
            );
        }
        // Steps far below the finite-difference step are noise: the solve
        // has stopped moving, even with derivatives taken afresh.
        if creeping >= 2 * CREEPING_STEPS {
            return tr.finish(
                Status::LineSearchFailed,
                "stalled: the steps stay far below the finite-difference step",
                k,
            );
        }
        // Trust-region loop: QP step, accepted on the ratio of actual to
        // predicted merit reduction; a rejected step gets one second-order
        // correction (the QP again with the constraint values at the trial
        // point), then the radius shrinks.
        let mut accepted = None;
        let mut stalled = None;
        // The penalty may fall again (by PENALTY_DECAY per iteration, never
        // below what the QP's multipliers ask for, in the spirit of Powell's
        // rule): one that only grows keeps weighing constraint misses by its
        // start value or by multipliers long outgrown.
        mu *= PENALTY_DECAY;
        let l1 = tr.sc.violation_l1(&e.c);
        let lam_ls_max = lam_kkt.iter().fold(0.0f64, |a, l| a.max(l.abs()));
        for _ in 0..12 {
            let (d, lam_qp) = match qp_step(
                &tr,
                &xh,
                &e.c,
                &g,
                &sens.jac,
                &b,
                radius,
                ELASTIC_FACTOR * mu.max(1.0),
            ) {
                Ok(r) => r,
                Err(msg) => {
                    radius *= 0.25;
                    if radius < 1e-12 {
                        return tr.finish(Status::LineSearchFailed, msg, k + 1);
                    }
                    continue;
                }
            };
            let dn = norm_inf(&d);
            // Multipliers at the elastic weight belong to constraints the QP
            // could not meet; they must not drive the merit penalty.
            let rho = ELASTIC_FACTOR * mu.max(1.0);
            let lam_met = lam_qp
                .iter()
                .filter(|l| l.abs() < 0.5 * rho)
                .fold(0.0f64, |a, l| a.max(l.abs()));
            let model = if targeting {
                0.0
            } else {
                dot(&g, &d) + 0.5 * dot(&d, &mat_vec(&b, &d))
            };
            // The multipliers price the constraints for the merit penalty. The
            // QP's are used when its step lies inside the trust region; when
            // the radius binds they price the radius too and can be far too
            // large (HS71 from its start: 3.6e3 against 6e-7, which then
            // weighs rounding-size misses for thirty iterations), so the
            // least-squares multipliers on the active set are used instead.
            // Beyond that the penalty makes the step a descent direction of
            // the merit: the model's increase is paid by at most half the
            // predicted decrease in violation (Nocedal & Wright, 18.36).
            let lam_est = if dn >= 0.999 * radius {
                lam_ls_max
            } else {
                lam_met
            };
            let lin: Vec<f64> =
                e.c.iter()
                    .zip(&sens.jac)
                    .map(|(c, row)| c + dot(row, &d))
                    .collect();
            let lin_l1 = tr.sc.violation_l1(&lin);
            let steer = if model > 0.0 && l1 - lin_l1 > 1e-12 * l1.max(1.0) {
                model / (0.5 * (l1 - lin_l1))
            } else {
                0.0
            };
            mu = mu.max(1.2 * lam_est + 1e-8).max(steer);
            // The merit counts violations beyond MERIT_SLACK of their
            // tolerance when that still predicts a gain (a step that only
            // restores feasibility inside the slack is judged without it).
            let slack = if targeting { 0.0 } else { MERIT_SLACK };
            let pred_at = |s: f64| {
                let (now, then) = (
                    tr.sc.violation_l1_beyond(&e.c, s),
                    tr.sc.violation_l1_beyond(&lin, s),
                );
                -model + mu * (now - then)
            };
            let tiny = 1e-10 * (e.f + mu * l1).abs().max(1.0);
            let slack = if pred_at(slack) > tiny { slack } else { 0.0 };
            let phi0 = e.f + mu * tr.sc.violation_l1_beyond(&e.c, slack);
            let pred = pred_at(slack);
            if dn < 1e-12 || pred <= 1e-10 * phi0.abs().max(1.0) {
                let (status, msg) = if viol > 1.0 {
                    (
                        Status::Infeasible,
                        "the linearized constraints cannot be reduced further",
                    )
                } else if opt <= settings.optimality_tolerance {
                    (Status::Converged, "KKT conditions met")
                } else if acceptable && !targeting {
                    (
                        Status::Converged,
                        "constraints met, optimality within ten tolerances and no further gain predicted",
                    )
                } else {
                    stalled = Some("stalled: no improvement predicted, optimality above tolerance");
                    break;
                };
                return tr.finish(status, msg, k + 1);
            }
            let try_point = |tr: &mut Tracker, d: &[f64]| -> Option<(Vec<f64>, super::Eval, f64)> {
                let xt: Vec<f64> = xh
                    .iter()
                    .zip(d)
                    .enumerate()
                    .map(|(j, (x, di))| (x + di).clamp(tr.sc.lower[j], tr.sc.upper[j]))
                    .collect();
                tr.evaluations += 1;
                let et = tr.sc.eval(&xt).ok()?;
                tr.offer(&xt, &et);
                let phi = et.f + mu * tr.sc.violation_l1_beyond(&et.c, slack);
                Some((xt, et, (phi0 - phi) / pred))
            };
            let first = try_point(&mut tr, &d);
            let mut chosen = match &first {
                Some((xt, et, ratio)) if *ratio >= acc => Some((xt.clone(), et.clone(), *ratio)),
                _ => None,
            };
            if chosen.is_none()
                && let Some((_, et, _)) = &first
            {
                // Second-order correction: linearize about the trial constraint values.
                let c_soc: Vec<f64> =
                    et.c.iter()
                        .zip(&sens.jac)
                        .map(|(ct, row)| ct - dot(row, &d))
                        .collect();
                if let Ok((d2, _)) = qp_step(
                    &tr,
                    &xh,
                    &c_soc,
                    &g,
                    &sens.jac,
                    &b,
                    radius,
                    ELASTIC_FACTOR * mu.max(1.0),
                ) && let Some((xt, et2, ratio)) = try_point(&mut tr, &d2)
                    && ratio >= acc
                {
                    chosen = Some((xt, et2, ratio));
                }
            }
            match chosen {
                Some((xt, et, ratio)) => {
                    if ratio > grow_at && dn >= 0.9 * radius {
                        radius = (2.0 * radius).min(10.0 * settings.max_step);
                    } else if ratio < shrink_at {
                        radius = 0.5 * dn;
                    }
                    accepted = Some((xt, et, lam_qp, 1.0, dn));
                    break;
                }
                None => {
                    radius = 0.5 * dn.min(radius);
                    if radius < 1e-12 {
                        break;
                    }
                }
            }
        }
        if accepted.is_none() && fd_factor == 1.0 {
            fd_factor = 1.0 / 16.0;
            radius = settings.max_step;
            prev = None;
            prev_grad = None;
            continue;
        }
        if let Some(msg) = stalled {
            return tr.finish(Status::LineSearchFailed, msg, k + 1);
        }
        let Some((xt, et, _, alpha, dn)) = accepted else {
            // The quasi-Newton model has gone bad: rebuild it once from finite
            // differences at the current point and start the radius over.
            if !restarted
                && !targeting
                && n <= settings.fd_hessian_max_variables
                && let Ok((_, hf, hc)) = super::fd::hessians(&tr.sc, &xh, &e, 1e-3)
            {
                tr.evaluations += n + n * (n + 1) / 2;
                b = initial_hessian(&g, &lam_kkt, &hf, &hc, settings);
                radius = settings.max_step;
                restarted = true;
                prev = None;
                prev_grad = None;
                continue;
            }
            return tr.finish(
                Status::LineSearchFailed,
                "no step reduced the merit function (trust region collapsed)",
                k + 1,
            );
        };
        fd_factor = 1.0;
        last_step = alpha * dn;
        if last_step < CREEPING_FRACTION * settings.step() {
            creeping += 1;
        } else {
            creeping = 0;
        }
        prev = Some((xh.clone(), vec![]));
        prev_grad = Some((g, sens.jac));
        xh = xt;
        e = et;
        if creeping == CREEPING_STEPS {
            // Creeping, as when no step is accepted, most often means a column
            // of nonsense (a difference straddling a jump, which also shows as
            // an optimality spike): the next derivatives take 1/16 of the
            // step, and the radius and the curvature pairs start over.
            fd_factor = 1.0 / 16.0;
            radius = settings.max_step;
            prev = None;
            prev_grad = None;
        }
    }
    let k = settings.max_iterations;
    tr.finish(Status::MaxIterations, "iteration limit reached", k)
}

/// Starting Hessian of the Lagrangian: by finite differences when the problem
/// is small (one batch of n(n+1)/2 + n parallel simulations), with λ from
/// [`kkt_multipliers`] and eigenvalues made positive (|μ_i|, floored);
/// otherwise a multiple of the identity for the gradient's size.
fn initial_hessian(
    g: &[f64],
    lam: &[f64],
    hf: &[Vec<f64>],
    hc: &[Vec<Vec<f64>>],
    settings: &Settings,
) -> Vec<Vec<f64>> {
    let n = g.len();
    let scaled_identity = || {
        let scale = (norm_inf(g) / settings.max_step).max(1e-8);
        let mut b = identity(n);
        b.iter_mut().enumerate().for_each(|(i, r)| r[i] = scale);
        b
    };
    let mut h = hf.to_vec();
    for (l, hci) in lam.iter().zip(hc) {
        for i in 0..n {
            for j in 0..n {
                h[i][j] += l * hci[i][j];
            }
        }
    }
    let mat = faer::Mat::<f64>::from_fn(n, n, |i, j| 0.5 * (h[i][j] + h[j][i]));
    let Ok(eig) = mat.self_adjoint_eigen(faer::Side::Lower) else {
        return scaled_identity();
    };
    let u = eig.U();
    let vals: Vec<f64> = (0..n).map(|i| eig.S()[i]).collect();
    let top = vals.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if top <= 0.0 || !top.is_finite() {
        return scaled_identity();
    }
    let fixed: Vec<f64> = vals.iter().map(|v| v.abs().max(1e-6 * top)).collect();
    (0..n)
        .map(|i| {
            (0..n)
                .map(|j| (0..n).map(|k| u[(i, k)] * fixed[k] * u[(j, k)]).sum())
                .collect()
        })
        .collect()
}

/// λ minimizing ‖g + Jᵀλ‖₂ (faer least squares via the normal equations).
pub(crate) fn least_squares_multipliers(g: &[f64], jac: &[Vec<f64>]) -> Vec<f64> {
    use faer::linalg::solvers::Solve;
    let m = jac.len();
    if m == 0 {
        return Vec::new();
    }
    let a = faer::Mat::<f64>::from_fn(m, m, |i, j| dot(&jac[i], &jac[j]));
    let rhs = faer::Mat::<f64>::from_fn(m, 1, |i, _| -dot(&jac[i], g));
    let y = a.full_piv_lu().solve(&rhs);
    (0..m).map(|i| y[(i, 0)]).collect()
}

fn identity(n: usize) -> Vec<Vec<f64>> {
    (0..n)
        .map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
        .collect()
}

fn mat_vec(a: &[Vec<f64>], x: &[f64]) -> Vec<f64> {
    a.iter().map(|r| dot(r, x)).collect()
}

fn grad_lagrangian(g: &[f64], jac: &[Vec<f64>], lam: &[f64]) -> Vec<f64> {
    let mut out = g.to_vec();
    for (row, l) in jac.iter().zip(lam) {
        for (o, r) in out.iter_mut().zip(row) {
            *o += l * r;
        }
    }
    out
}

/// Powell-damped BFGS update of `b` with step `s` and gradient change `y`.
fn bfgs_update(b: &mut [Vec<f64>], s: &[f64], y: &[f64]) {
    let bs = mat_vec(b, s);
    let sbs = dot(s, &bs);
    if sbs <= 1e-300 {
        return;
    }
    let sy = dot(s, y);
    let theta = if sy >= 0.2 * sbs {
        1.0
    } else {
        0.8 * sbs / (sbs - sy)
    };
    let r: Vec<f64> = y
        .iter()
        .zip(&bs)
        .map(|(yi, bi)| theta * yi + (1.0 - theta) * bi)
        .collect();
    let sr = dot(s, &r);
    if sr <= 1e-300 {
        return;
    }
    for i in 0..s.len() {
        for j in 0..s.len() {
            b[i][j] += r[i] * r[j] / sr - bs[i] * bs[j] / sbs;
        }
    }
}

/// A scaled variable this close to a bound (relative to the bound's size
/// when that is above 1) counts as on it in the optimality test: a step
/// the line search cut short can leave it a rounding error away, which is
/// far below the finite-difference step.
const AT_BOUND: f64 = 1e-8;

/// Whether scaled variable `j` is on (or beyond) its lower and its upper
/// bound, within [`AT_BOUND`].
pub(crate) fn on_bounds(tr: &Tracker, xh: &[f64], j: usize) -> (bool, bool) {
    let near = |b: f64| b.is_finite() && (xh[j] - b).abs() <= AT_BOUND * b.abs().max(1.0);
    (
        xh[j] <= tr.sc.lower[j] || near(tr.sc.lower[j]),
        xh[j] >= tr.sc.upper[j] || near(tr.sc.upper[j]),
    )
}

/// `v` with the held components zeroed.
pub(crate) fn mask(v: &[f64], held: &[bool]) -> Vec<f64> {
    v.iter()
        .zip(held)
        .map(|(x, &h)| if h { 0.0 } else { *x })
        .collect()
}

/// Scaled first-order optimality: ‖∇f̂ + Ĵᵀλ‖∞ over the variables not held
/// at a bound, λ from [`kkt_multipliers`].
pub(crate) fn optimality(tr: &Tracker, xh: &[f64], g: &[f64], jac: &[Vec<f64>], c: &[f64]) -> f64 {
    let (lam, held) = kkt_multipliers(tr, xh, g, jac, c);
    stationarity(g, jac, &lam, &held)
}

/// ‖∇f̂ + Ĵᵀλ‖∞ over the variables not held at a bound.
fn stationarity(g: &[f64], jac: &[Vec<f64>], lam: &[f64], held: &[bool]) -> f64 {
    grad_lagrangian(g, jac, lam)
        .iter()
        .zip(held)
        .filter(|(_, h)| !**h)
        .fold(0.0f64, |w, (v, _)| w.max(v.abs()))
}

/// Least-squares multipliers of the equalities and of the inequalities
/// within tolerance of their bound (an inequality whose multiplier comes
/// out negative is dropped and λ recomputed; the others get 0), and which
/// variables are held at a bound. A variable at a bound is held there while
/// its component of ∇L points outward; the multipliers are fitted to the
/// other components only, since the bound's own multiplier takes up the
/// rest (fitting it as well would leave a residual on the free ones at a
/// true optimum). Inactive inequalities must get no multiplier: their
/// curvature would otherwise enter the Lagrangian's Hessian.
pub(crate) fn kkt_multipliers(
    tr: &Tracker,
    xh: &[f64],
    g: &[f64],
    jac: &[Vec<f64>],
    c: &[f64],
) -> (Vec<f64>, Vec<bool>) {
    let n = xh.len();
    let at_lower = |j: usize| on_bounds(tr, xh, j).0;
    let at_upper = |j: usize| on_bounds(tr, xh, j).1;
    let mut held: Vec<bool> = (0..n).map(|j| at_lower(j) || at_upper(j)).collect();
    loop {
        let free = |v: &[f64]| mask(v, &held);
        let g_free = free(g);
        let mut active: Vec<usize> = (0..c.len())
            .filter(|&i| tr.sc.eq[i] || c[i] >= -1.0)
            .collect();
        let lam_active = loop {
            let rows: Vec<Vec<f64>> = active.iter().map(|&i| free(&jac[i])).collect();
            let lam = least_squares_multipliers(&g_free, &rows);
            match active
                .iter()
                .zip(&lam)
                .position(|(&i, l)| !tr.sc.eq[i] && *l < 0.0)
            {
                Some(k) => {
                    active.remove(k);
                }
                None => break lam,
            }
        };
        let mut lam = vec![0.0; c.len()];
        for (&i, l) in active.iter().zip(&lam_active) {
            lam[i] = *l;
        }
        // A held variable whose component points inward is freed (each pass
        // frees at least one, so this ends).
        let gl = grad_lagrangian(g, jac, &lam);
        let inward: Vec<usize> = (0..n)
            .filter(|&j| held[j])
            .filter(|&j| !((at_lower(j) && gl[j] >= 0.0) || (at_upper(j) && gl[j] <= 0.0)))
            .collect();
        if inward.is_empty() {
            return (lam, held);
        }
        for j in inward {
            held[j] = false;
        }
    }
}

/// Elastic QP: variables [d, s⁺ (eq), s⁻ (eq), t (ineq)], all slacks ≥ 0.
/// Returns the step and the multipliers.
#[allow(clippy::too_many_arguments)]
fn qp_step(
    tr: &Tracker,
    xh: &[f64],
    c: &[f64],
    g: &[f64],
    jac: &[Vec<f64>],
    b: &[Vec<f64>],
    radius: f64,
    rho: f64,
) -> Result<(Vec<f64>, Vec<f64>), String> {
    let n = xh.len();
    // Inside the trust region a linearized constraint changes by at most
    // radius·‖J_i‖₁: clamping c_i beyond twice that leaves the step unchanged
    // (the slack takes the rest) and keeps the QP's numbers bounded.
    let c_qp: Vec<f64> = c
        .iter()
        .zip(jac)
        .map(|(ci, row)| {
            let reach = 2.0 * radius * row.iter().map(|v| v.abs()).sum::<f64>() + 1.0;
            ci.clamp(-reach, reach)
        })
        .collect();
    let eq_idx: Vec<usize> = (0..c.len()).filter(|&i| tr.sc.eq[i]).collect();
    let in_idx: Vec<usize> = (0..c.len()).filter(|&i| !tr.sc.eq[i]).collect();
    let (ne, ni) = (eq_idx.len(), in_idx.len());
    let nz = n + 2 * ne + ni;
    let mut p = vec![vec![0.0; nz]; nz];
    for i in 0..n {
        p[i][..n].copy_from_slice(&b[i]);
    }
    let mut q = vec![0.0; nz];
    q[..n].copy_from_slice(g);
    for v in q.iter_mut().skip(n) {
        *v = rho;
    }
    let mut a_eq = Vec::with_capacity(ne);
    let mut b_eq = Vec::with_capacity(ne);
    for (k, &i) in eq_idx.iter().enumerate() {
        let mut row = vec![0.0; nz];
        row[..n].copy_from_slice(&jac[i]);
        row[n + k] = -1.0;
        row[n + ne + k] = 1.0;
        a_eq.push(row);
        b_eq.push(-c_qp[i]);
    }
    let mut a_in = Vec::new();
    let mut b_in = Vec::new();
    for (k, &i) in in_idx.iter().enumerate() {
        let mut row = vec![0.0; nz];
        row[..n].copy_from_slice(&jac[i]);
        row[n + 2 * ne + k] = -1.0;
        a_in.push(row);
        b_in.push(-c_qp[i]);
    }
    for j in 0..n {
        let mut up = vec![0.0; nz];
        up[j] = 1.0;
        a_in.push(up);
        b_in.push((tr.sc.upper[j] - xh[j]).min(radius).max(0.0));
        let mut lo = vec![0.0; nz];
        lo[j] = -1.0;
        a_in.push(lo);
        b_in.push((xh[j] - tr.sc.lower[j]).min(radius).max(0.0));
    }
    for k in n..nz {
        let mut row = vec![0.0; nz];
        row[k] = -1.0;
        a_in.push(row);
        b_in.push(0.0);
    }
    let sol = qp::solve(&Qp {
        p,
        q,
        a_eq,
        b_eq,
        a_in,
        b_in,
    })
    .map_err(|e| e.to_string())?;
    let d = sol.z[..n].to_vec();
    let mut lam = vec![0.0; c.len()];
    for (k, &i) in eq_idx.iter().enumerate() {
        lam[i] = sol.y_eq[k];
    }
    for (k, &i) in in_idx.iter().enumerate() {
        lam[i] = sol.w_in[k].max(0.0);
    }
    Ok((d, lam))
}

//! SQP: at each iterate a QP with the damped-BFGS Hessian of the Lagrangian
//! and the linearized constraints, solved by Clarabel. The QP is always posed
//! in elastic (ℓ1-penalty) form, so inconsistent linearizations give the step
//! that reduces the violation most instead of failing. Steps are limited by a
//! trust radius and the bounds, and accepted on the ratio of actual to
//! predicted reduction of the ℓ1 merit f̂ + μ‖ĉ violation‖₁ (violations within
//! 1 % of their tolerance free, μ following the multipliers down as well as
//! up); a trial point whose simulation fails is a rejected step. Convergence
//! is tested on the scaled KKT conditions; as in PGM (POST's rule), a
//! feasible point whose optimality is within ten tolerances also counts when
//! the objective has stopped changing (relative change below 1e-7 for three
//! iterations) or the QP predicts no gain: the simulated trajectory is only
//! C¹ where a table axis touches a breakpoint, and near such optima the
//! gradient is too sharp for the tolerance itself.
//! When no trial step is accepted, or the accepted steps creep far below the
//! finite-difference step, the derivatives at the point are taken once more
//! with 1/16 of the finite-difference step before the solver gives up: a
//! forward difference that straddles a small jump of the simulation (a
//! located switch moving onto the step grid) gives a column of nonsense.
//! Without an objective (targeting) the objective is ½‖x̂ − x̂₀‖², the
//! scaled change from the start, with its exact gradient and an identity
//! first Hessian: the first QP step is the minimum-norm one, and the solve
//! ends at the smallest change that meets the targets (not merely the first
//! point that meets them).

use super::dense::{dot, identity, mat_vec, norm_inf};
use super::driver::{Progress, Solver, State};
use super::fd::Sensitivities;
use super::kkt::{grad_lagrangian, kkt_multipliers, stationarity};
use super::nlp::{Eval, Scaled};
use super::qp::{self, Qp};
use super::{Settings, Status};

/// Elastic penalty relative to the merit penalty.
const ELASTIC_FACTOR: f64 = 100.0;
/// Violations below this fraction of their tolerance cost nothing in the
/// merit function when optimizing. Each QP still aims at zero; but with
/// tight tolerances the multipliers, and so the penalty, are large, and a
/// step along curved constraints, whose miss grows with the step squared,
/// would fail the ratio test on misses far inside the tolerance until the
/// trust region collapsed.
const MERIT_SLACK: f64 = 0.01;
/// Factor on the merit penalty at each iteration before the multipliers
/// raise it again: a penalty that only grows keeps weighing constraint
/// misses by its start value or by multipliers long outgrown, and one that
/// falls too slowly does the same for many iterations.
const PENALTY_DECAY: f64 = 0.7;
/// Accepted steps in a row below CREEPING_FRACTION of the finite-difference
/// step after which the derivatives are taken afresh with a smaller step;
/// twice as many, and the solve counts as stalled.
const CREEPING_STEPS: usize = 3;
const CREEPING_FRACTION: f64 = 1e-2;
/// Trust region: a step is accepted at a ratio ≥ ACCEPT, the radius grows
/// ×2 above GROW_AT when the step reached it, and shrinks to half the step
/// below SHRINK_AT.
const ACCEPT: f64 = 0.1;
const GROW_AT: f64 = 0.5;
const SHRINK_AT: f64 = 0.25;

/// The iterate before the last accepted step: where it was and its
/// derivatives (for the BFGS pair).
struct Previous {
    x: Vec<f64>,
    g: Vec<f64>,
    jac: Vec<Vec<f64>>,
}

/// What an iteration knows at its point once the derivatives are in.
struct Local {
    sens: Sensitivities,
    g: Vec<f64>,
    lam_kkt: Vec<f64>,
}

/// How a trust-region search ended.
enum Search {
    /// A step was accepted: the new point, its evaluation, the step's size.
    Accepted(Vec<f64>, Eval, f64),
    /// No step was accepted (the radius collapsed).
    Rejected,
    /// The solve ends there.
    Stop(Progress),
    /// No gain predicted with optimality above tolerance.
    Stalled(&'static str),
}

/// SQP's state between iterations.
pub(crate) struct Sqp {
    settings: Settings,
    targeting: bool,
    /// The current point (scaled) and its evaluation.
    x: Vec<f64>,
    e: Eval,
    /// The Lagrangian's Hessian approximation.
    b: Vec<Vec<f64>>,
    /// Merit penalty.
    mu: f64,
    radius: f64,
    prev: Option<Previous>,
    last_step: f64,
    /// The first Hessian by finite differences (a small problem).
    fd_hessian: bool,
    /// The Hessian was rebuilt from finite differences once already.
    restarted: bool,
    /// Finite-difference step factor: a step that finds no progress is
    /// retried once with derivatives from 1/16 of the step (a forward
    /// difference that straddles a tiny jump of the simulation gives a
    /// column of nonsense).
    fd_factor: f64,
    f_prev: f64,
    /// Accepted steps in a row below CREEPING_FRACTION of the FD step.
    creeping: usize,
}

impl Sqp {
    /// SQP from the scaled start `(x, e)`.
    pub(crate) fn new(st: &State, settings: &Settings, x: Vec<f64>, e: Eval) -> Sqp {
        let n = x.len();
        let targeting = st.targeting();
        Sqp {
            settings: settings.clone(),
            targeting,
            x,
            e,
            b: identity(n),
            mu: 1.0,
            radius: settings.max_step,
            prev: None,
            last_step: 0.0,
            fd_hessian: !targeting && n <= settings.fd_hessian_max_variables,
            restarted: false,
            fd_factor: 1.0,
            f_prev: f64::NAN,
            creeping: 0,
        }
    }

    /// The derivatives at the point (at the start of a small problem with
    /// the Hessian, in one batch), the KKT multipliers, and the Hessian
    /// approximation updated (from the identity when targeting: the
    /// objective's own Hessian).
    fn derivatives(&mut self, st: &mut State, k: usize) -> Result<(Local, Vec<bool>), String> {
        let settings = &self.settings;
        let start_batch = if k == 0 && self.fd_hessian && !self.targeting {
            super::fd::hessians(&st.sc, &self.x, &self.e, 1e-3).ok()
        } else {
            None
        };
        let fd_settings = Settings {
            fd_step: Some(settings.step() * self.fd_factor),
            ..settings.clone()
        };
        let (sens, g) = st.derivatives(
            k,
            &self.x,
            &self.e,
            &fd_settings,
            self.last_step,
            start_batch.as_ref().map(|(s, _, _)| s.clone()),
        )?;
        let (lam_kkt, held) = kkt_multipliers(&st.sc, &self.x, &g, &sens.jac, &self.e.c);
        if let (Some((_, hf, hc)), false) = (&start_batch, self.targeting) {
            self.b = initial_hessian(&g, &lam_kkt, hf, hc, settings);
        } else if k == 0 && !self.targeting {
            let scale = (norm_inf(&g) / settings.max_step).max(1e-8);
            self.b
                .iter_mut()
                .enumerate()
                .for_each(|(i, r)| r[i] = scale);
        }
        if let Some(p) = &self.prev {
            let s: Vec<f64> = self.x.iter().zip(&p.x).map(|(a, b)| a - b).collect();
            // Multipliers for the update: least squares at the new point on
            // the active constraints (the QP's are distorted whenever the
            // trust region binds).
            let gl_new = grad_lagrangian(&g, &sens.jac, &lam_kkt);
            let gl_old = grad_lagrangian(&p.g, &p.jac, &lam_kkt);
            let y: Vec<f64> = gl_new.iter().zip(&gl_old).map(|(a, b)| a - b).collect();
            if k == 1 && !self.fd_hessian && !self.targeting {
                // Shanno–Phua: rescale the initial matrix to the observed curvature.
                let (sy, yy) = (dot(&s, &y), dot(&y, &y));
                if sy > 0.0 {
                    self.b = identity(self.x.len());
                    self.b
                        .iter_mut()
                        .enumerate()
                        .for_each(|(i, r)| r[i] = yy / sy);
                }
            }
            bfgs_update(&mut self.b, &s, &y);
        }
        Ok((Local { sens, g, lam_kkt }, held))
    }

    /// Trust-region loop: QP step, accepted on the ratio of actual to
    /// predicted merit reduction; a rejected step gets one second-order
    /// correction (the QP again with the constraint values at the trial
    /// point), then the radius shrinks.
    fn search(
        &mut self,
        st: &mut State,
        k: usize,
        loc: &Local,
        opt: f64,
        acceptable: bool,
    ) -> Search {
        let settings = &self.settings;
        let (sens, g) = (&loc.sens, &loc.g);
        let (xh, e) = (&self.x, &self.e);
        let viol = st.sc.violation(&e.c);
        // The penalty may fall again (by PENALTY_DECAY per iteration, never
        // below what the QP's multipliers ask for, in the spirit of Powell's
        // rule).
        self.mu *= PENALTY_DECAY;
        let l1 = st.sc.violation_l1(&e.c);
        let lam_ls_max = loc.lam_kkt.iter().fold(0.0f64, |a, l| a.max(l.abs()));
        for _ in 0..12 {
            let (d, lam_qp) = match qp_step(
                &st.sc,
                xh,
                &e.c,
                g,
                &sens.jac,
                &self.b,
                self.radius,
                ELASTIC_FACTOR * self.mu.max(1.0),
            ) {
                Ok(r) => r,
                Err(msg) => {
                    self.radius *= 0.25;
                    if self.radius < 1e-12 {
                        return Search::Stop(Progress::stop(Status::LineSearchFailed, msg, k + 1));
                    }
                    continue;
                }
            };
            let dn = norm_inf(&d);
            // Multipliers at the elastic weight belong to constraints the QP
            // could not meet; they must not drive the merit penalty.
            let rho = ELASTIC_FACTOR * self.mu.max(1.0);
            let lam_met = lam_qp
                .iter()
                .filter(|l| l.abs() < 0.5 * rho)
                .fold(0.0f64, |a, l| a.max(l.abs()));
            let model = dot(g, &d) + 0.5 * dot(&d, &mat_vec(&self.b, &d));
            // The multipliers price the constraints for the merit penalty. The
            // QP's are used when its step lies inside the trust region; when
            // the radius binds they price the radius too and can be far too
            // large (which then weighs rounding-size misses for many
            // iterations), so the least-squares multipliers on the active set
            // are used instead. Beyond that the penalty makes the step a
            // descent direction of the merit: the model's increase is paid by
            // at most half the predicted decrease in violation (Nocedal &
            // Wright, 18.36).
            let lam_est = if dn >= 0.999 * self.radius {
                lam_ls_max
            } else {
                lam_met
            };
            let lin: Vec<f64> =
                e.c.iter()
                    .zip(&sens.jac)
                    .map(|(c, row)| c + dot(row, &d))
                    .collect();
            let lin_l1 = st.sc.violation_l1(&lin);
            let steer = if model > 0.0 && l1 - lin_l1 > 1e-12 * l1.max(1.0) {
                model / (0.5 * (l1 - lin_l1))
            } else {
                0.0
            };
            self.mu = self.mu.max(1.2 * lam_est + 1e-8).max(steer);
            let mu = self.mu;
            // The merit counts violations beyond MERIT_SLACK of their
            // tolerance when that still predicts a gain (a step that only
            // restores feasibility inside the slack is judged without it).
            let slack = MERIT_SLACK;
            let pred_at = |s: f64| {
                let (now, then) = (
                    st.sc.violation_l1_beyond(&e.c, s),
                    st.sc.violation_l1_beyond(&lin, s),
                );
                -model + mu * (now - then)
            };
            let tiny = 1e-10 * (e.f + mu * l1).abs().max(1.0);
            let slack = if pred_at(slack) > tiny { slack } else { 0.0 };
            let phi0 = e.f + mu * st.sc.violation_l1_beyond(&e.c, slack);
            let pred = pred_at(slack);
            if dn < 1e-12 || pred <= 1e-10 * phi0.abs().max(1.0) {
                let (status, msg) = if viol > 1.0 {
                    (
                        Status::Infeasible,
                        "the linearized constraints cannot be reduced further",
                    )
                } else if opt <= settings.optimality_tolerance {
                    (Status::Converged, "KKT conditions met")
                } else if acceptable {
                    (
                        Status::Converged,
                        "constraints met, optimality within ten tolerances and no further gain predicted",
                    )
                } else {
                    return Search::Stalled(
                        "stalled: no improvement predicted, optimality above tolerance",
                    );
                };
                return Search::Stop(Progress::stop(status, msg, k + 1));
            }
            let try_point = |st: &mut State, d: &[f64]| -> Option<(Vec<f64>, Eval, f64)> {
                let xt: Vec<f64> = xh
                    .iter()
                    .zip(d)
                    .enumerate()
                    .map(|(j, (x, di))| (x + di).clamp(st.sc.lower[j], st.sc.upper[j]))
                    .collect();
                let et = st.trial(&xt)?;
                let phi = et.f + mu * st.sc.violation_l1_beyond(&et.c, slack);
                Some((xt, et, (phi0 - phi) / pred))
            };
            let first = try_point(st, &d);
            let mut chosen = match &first {
                Some((xt, et, ratio)) if *ratio >= ACCEPT => Some((xt.clone(), et.clone(), *ratio)),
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
                    &st.sc,
                    xh,
                    &c_soc,
                    g,
                    &sens.jac,
                    &self.b,
                    self.radius,
                    ELASTIC_FACTOR * mu.max(1.0),
                ) && let Some((xt, et2, ratio)) = try_point(st, &d2)
                    && ratio >= ACCEPT
                {
                    chosen = Some((xt, et2, ratio));
                }
            }
            match chosen {
                Some((xt, et, ratio)) => {
                    if ratio > GROW_AT && dn >= 0.9 * self.radius {
                        self.radius = (2.0 * self.radius).min(10.0 * settings.max_step);
                    } else if ratio < SHRINK_AT {
                        self.radius = 0.5 * dn;
                    }
                    return Search::Accepted(xt, et, dn);
                }
                None => {
                    self.radius = 0.5 * dn.min(self.radius);
                    if self.radius < 1e-12 {
                        break;
                    }
                }
            }
        }
        Search::Rejected
    }

    /// Forgets the curvature pairs and starts the radius over.
    fn start_over(&mut self) {
        self.radius = self.settings.max_step;
        self.prev = None;
    }
}

impl Solver for Sqp {
    fn current(&self) -> Option<(&Eval, f64)> {
        Some((&self.e, self.last_step))
    }

    fn iterate(&mut self, st: &mut State, k: usize) -> Progress {
        let (loc, held) = match self.derivatives(st, k) {
            Ok(d) => d,
            Err(msg) => return Progress::stop(Status::SimulationFailed, msg, k),
        };
        let tol = self.settings.optimality_tolerance;
        let opt = stationarity(&loc.g, &loc.sens.jac, &loc.lam_kkt, &held);
        let viol = st.sc.violation(&self.e.c);
        st.log(k, &self.e, opt, self.last_step);
        if k > 0 && viol <= 1.0 && opt <= tol {
            return Progress::stop(Status::Converged, "KKT conditions met", k);
        }
        let acceptable = viol <= 1.0 && opt <= 10.0 * tol;
        if (self.e.f - self.f_prev).abs() < 1e-7 * self.e.f.abs().max(1.0) {
            st.stalled_once_more();
        } else {
            st.moving();
        }
        self.f_prev = self.e.f;
        if acceptable && st.stalled() {
            return Progress::stop(
                Status::Converged,
                "constraints met, optimality within ten tolerances and the objective stationary for three iterations (POST's rule)",
                k,
            );
        }
        // Steps far below the finite-difference step are noise: the solve
        // has stopped moving, even with derivatives taken afresh.
        if self.creeping >= 2 * CREEPING_STEPS {
            return Progress::stop(
                Status::LineSearchFailed,
                "stalled: the steps stay far below the finite-difference step",
                k,
            );
        }
        let (xt, et, dn) = match self.search(st, k, &loc, opt, acceptable) {
            Search::Accepted(xt, et, dn) => (xt, et, dn),
            Search::Stop(p) => return p,
            Search::Stalled(msg) => {
                if self.fd_factor == 1.0 {
                    self.fd_factor = 1.0 / 16.0;
                    self.start_over();
                    return Progress::Continue;
                }
                return Progress::stop(Status::LineSearchFailed, msg, k + 1);
            }
            Search::Rejected => {
                if self.fd_factor == 1.0 {
                    self.fd_factor = 1.0 / 16.0;
                    self.start_over();
                    return Progress::Continue;
                }
                // The quasi-Newton model has gone bad: rebuild it once from
                // finite differences at the current point and start the
                // radius over.
                let n = self.x.len();
                if !self.restarted
                    && !self.targeting
                    && n <= self.settings.fd_hessian_max_variables
                    && let Ok((_, hf, hc)) = super::fd::hessians(&st.sc, &self.x, &self.e, 1e-3)
                {
                    st.evaluations += n + n * (n + 1) / 2;
                    self.b = initial_hessian(&loc.g, &loc.lam_kkt, &hf, &hc, &self.settings);
                    self.restarted = true;
                    self.start_over();
                    return Progress::Continue;
                }
                return Progress::stop(
                    Status::LineSearchFailed,
                    "no step reduced the merit function (trust region collapsed)",
                    k + 1,
                );
            }
        };
        self.fd_factor = 1.0;
        self.last_step = dn;
        if self.last_step < CREEPING_FRACTION * self.settings.step() {
            self.creeping += 1;
        } else {
            self.creeping = 0;
        }
        self.prev = Some(Previous {
            x: std::mem::replace(&mut self.x, xt),
            g: loc.g,
            jac: loc.sens.jac,
        });
        self.e = et;
        if self.creeping == CREEPING_STEPS {
            // Creeping, as when no step is accepted, most often means a column
            // of nonsense (a difference straddling a jump, which also shows as
            // an optimality spike): the next derivatives take 1/16 of the
            // step, and the radius and the curvature pairs start over.
            self.fd_factor = 1.0 / 16.0;
            self.start_over();
        }
        Progress::Continue
    }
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

/// Elastic QP: variables [d, s⁺ (eq), s⁻ (eq), t (ineq)], all slacks ≥ 0.
/// Returns the step and the multipliers.
#[allow(clippy::too_many_arguments)]
fn qp_step(
    sc: &Scaled,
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
    let eq_idx: Vec<usize> = (0..c.len()).filter(|&i| sc.eq[i]).collect();
    let in_idx: Vec<usize> = (0..c.len()).filter(|&i| !sc.eq[i]).collect();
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
        b_in.push((sc.upper[j] - xh[j]).min(radius).max(0.0));
        let mut lo = vec![0.0; nz];
        lo[j] = -1.0;
        a_in.push(lo);
        b_in.push((xh[j] - sc.lower[j]).min(radius).max(0.0));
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

//! First-order optimality, shared by the methods: which variables are held
//! on a bound, the multipliers of the active constraints fitted to the free
//! variables, and the scaled stationarity measure the convergence tests use.

use super::dense::dot;
use super::nlp::Scaled;

/// A scaled variable this close to a bound (relative to the bound's size
/// when that is above 1) counts as on it in the optimality test: a step
/// the line search cut short can leave it a rounding error away, which is
/// far below the finite-difference step.
const AT_BOUND: f64 = 1e-8;

/// Whether scaled variable `j` is on (or beyond) its lower and its upper
/// bound, within [`AT_BOUND`].
pub(crate) fn on_bounds(sc: &Scaled, xh: &[f64], j: usize) -> (bool, bool) {
    let near = |b: f64| b.is_finite() && (xh[j] - b).abs() <= AT_BOUND * b.abs().max(1.0);
    (
        xh[j] <= sc.lower[j] || near(sc.lower[j]),
        xh[j] >= sc.upper[j] || near(sc.upper[j]),
    )
}

/// `v` with the held components zeroed.
pub(crate) fn mask(v: &[f64], held: &[bool]) -> Vec<f64> {
    v.iter()
        .zip(held)
        .map(|(x, &h)| if h { 0.0 } else { *x })
        .collect()
}

/// ∇f + Jᵀλ.
pub(crate) fn grad_lagrangian(g: &[f64], jac: &[Vec<f64>], lam: &[f64]) -> Vec<f64> {
    let mut out = g.to_vec();
    for (row, l) in jac.iter().zip(lam) {
        for (o, r) in out.iter_mut().zip(row) {
            *o += l * r;
        }
    }
    out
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

/// Scaled first-order optimality: ‖∇f̂ + Ĵᵀλ‖∞ over the variables not held
/// at a bound, λ from [`kkt_multipliers`].
pub(crate) fn optimality(sc: &Scaled, xh: &[f64], g: &[f64], jac: &[Vec<f64>], c: &[f64]) -> f64 {
    let (lam, held) = kkt_multipliers(sc, xh, g, jac, c);
    stationarity(g, jac, &lam, &held)
}

/// ‖∇f̂ + Ĵᵀλ‖∞ over the variables not held at a bound.
pub(crate) fn stationarity(g: &[f64], jac: &[Vec<f64>], lam: &[f64], held: &[bool]) -> f64 {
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
    sc: &Scaled,
    xh: &[f64],
    g: &[f64],
    jac: &[Vec<f64>],
    c: &[f64],
) -> (Vec<f64>, Vec<bool>) {
    let n = xh.len();
    let at_lower = |j: usize| on_bounds(sc, xh, j).0;
    let at_upper = |j: usize| on_bounds(sc, xh, j).1;
    let mut held: Vec<bool> = (0..n).map(|j| at_lower(j) || at_upper(j)).collect();
    loop {
        let free = |v: &[f64]| mask(v, &held);
        let g_free = free(g);
        let mut active: Vec<usize> = (0..c.len()).filter(|&i| sc.eq[i] || c[i] >= -1.0).collect();
        let lam_active = loop {
            let rows: Vec<Vec<f64>> = active.iter().map(|&i| free(&jac[i])).collect();
            let lam = least_squares_multipliers(&g_free, &rows);
            match active
                .iter()
                .zip(&lam)
                .position(|(&i, l)| !sc.eq[i] && *l < 0.0)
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

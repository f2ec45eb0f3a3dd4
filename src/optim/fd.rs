//! Finite-difference sensitivities: one perturbed evaluation per variable
//! (two for central differences), run in parallel with rayon. Each evaluation
//! is independent and results are gathered in index order, so the Jacobian is
//! bitwise identical for any thread count.

use rayon::prelude::*;

use super::nlp::{Eval, EvalError, Scaled};

/// Forward or central differences.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FdKind {
    /// f(x + h) − f(x): n evaluations.
    Forward,
    /// f(x + h) − f(x − h): 2n evaluations, second-order accurate.
    Central,
}

/// Gradient of f̂ and Jacobian of ĉ (rows = constraints) in scaled variables.
#[derive(Clone, Debug, PartialEq)]
pub struct Sensitivities {
    /// Gradient of the objective.
    pub grad: Vec<f64>,
    /// Jacobian of the constraints, one row per constraint.
    pub jac: Vec<Vec<f64>>,
    /// Evaluations used.
    pub evaluations: usize,
}

/// Differences at scaled point `xh` with base values `base`; `rel_step` is the
/// step in scaled units (variables are scaled by their typical size). A step
/// that would leave the bounds, or whose simulation fails, is taken on the
/// other side instead.
pub(crate) fn sensitivities(
    p: &Scaled,
    xh: &[f64],
    base: &Eval,
    kind: FdKind,
    rel_step: f64,
) -> Result<Sensitivities, EvalError> {
    let n = xh.len();
    let m = base.c.len();
    let columns: Vec<Result<(Vec<f64>, usize), EvalError>> = (0..n)
        .into_par_iter()
        // One task per column: their costs may differ widely (`Nlp::eval_near`).
        .with_max_len(1)
        .map(|j| {
            let at = |h: f64| -> Result<Eval, EvalError> {
                let mut x = xh.to_vec();
                x[j] += h;
                p.eval_near(xh, &x)
            };
            let h = rel_step * xh[j].abs().max(1.0);
            match kind {
                FdKind::Forward => {
                    let first = if xh[j] + h <= p.upper[j] { h } else { -h };
                    let (e, hh) = match at(first) {
                        Ok(e) => (e, first),
                        Err(_) => (at(-first)?, -first),
                    };
                    let mut col = Vec::with_capacity(m + 1);
                    col.push((e.f - base.f) / hh);
                    col.extend(e.c.iter().zip(&base.c).map(|(a, b)| (a - b) / hh));
                    Ok((col, 1))
                }
                FdKind::Central => {
                    let ep = at(h)?;
                    let em = at(-h)?;
                    let mut col = Vec::with_capacity(m + 1);
                    col.push((ep.f - em.f) / (2.0 * h));
                    col.extend(ep.c.iter().zip(&em.c).map(|(a, b)| (a - b) / (2.0 * h)));
                    Ok((col, 2))
                }
            }
        })
        .collect();
    let mut grad = vec![0.0; n];
    let mut jac = vec![vec![0.0; n]; m];
    let mut evaluations = 0;
    for (j, col) in columns.into_iter().enumerate() {
        let (col, k) = col?;
        evaluations += k;
        grad[j] = col[0];
        for i in 0..m {
            jac[i][j] = col[i + 1];
        }
    }
    Ok(Sensitivities {
        grad,
        jac,
        evaluations,
    })
}

/// First derivatives, Hessian of f̂ and Hessians of each ĉ.
pub(crate) type SecondOrder = (Sensitivities, Vec<Vec<f64>>, Vec<Vec<Vec<f64>>>);

/// Second derivatives of f̂ and of each ĉ by forward second differences with
/// step `h` (scaled units): n + n(n+1)/2 evaluations, in parallel. The same
/// points give first derivatives by the second-order one-sided formula
/// (4F(x+h) − F(x+2h) − 3F(x)) / 2h. Returns (first derivatives, H_f, [H_c]).
pub(crate) fn hessians(
    p: &Scaled,
    xh: &[f64],
    base: &Eval,
    h: f64,
) -> Result<SecondOrder, EvalError> {
    let n = xh.len();
    let m = base.c.len();
    let steps: Vec<f64> = xh.iter().map(|x| h * x.abs().max(1.0)).collect();
    let mut pairs: Vec<(usize, usize)> = (0..n).map(|i| (i, usize::MAX)).collect();
    for i in 0..n {
        for j in i..n {
            pairs.push((i, j));
        }
    }
    let values: Vec<Result<Vec<f64>, EvalError>> = pairs
        .par_iter()
        .with_max_len(1)
        .map(|&(i, j)| {
            let mut x = xh.to_vec();
            x[i] += steps[i];
            if j != usize::MAX {
                x[j] += steps[j];
            }
            let e = p.eval_near(xh, &x)?;
            let mut v = Vec::with_capacity(m + 1);
            v.push(e.f);
            v.extend(e.c);
            Ok(v)
        })
        .collect();
    let values: Vec<Vec<f64>> = values.into_iter().collect::<Result<_, _>>()?;
    let f0: Vec<f64> = std::iter::once(base.f)
        .chain(base.c.iter().copied())
        .collect();
    let single = &values[..n];
    let mut hs = vec![vec![vec![0.0; n]; n]; m + 1];
    for (k, &(i, j)) in pairs.iter().enumerate().skip(n) {
        for (o, hk) in hs.iter_mut().enumerate() {
            let d = (values[k][o] - single[i][o] - single[j][o] + f0[o]) / (steps[i] * steps[j]);
            hk[i][j] = d;
            hk[j][i] = d;
        }
    }
    // F(x + 2h e_i) is the (i, i) pair.
    let mut first = vec![vec![0.0; n]; m + 1];
    for (k, &(i, j)) in pairs.iter().enumerate().skip(n) {
        if i == j {
            for (o, fo) in first.iter_mut().enumerate() {
                fo[i] = (4.0 * single[i][o] - values[k][o] - 3.0 * f0[o]) / (2.0 * steps[i]);
            }
        }
    }
    let grad = first.remove(0);
    let hf = hs.remove(0);
    Ok((
        Sensitivities {
            grad,
            jac: first,
            evaluations: pairs.len(),
        },
        hf,
        hs,
    ))
}

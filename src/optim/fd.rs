//! Finite-difference sensitivities: one perturbed evaluation per variable
//! (two for central differences), run in parallel with rayon. Each evaluation
//! is independent and results are gathered in index order, so the Jacobian is
//! bitwise identical for any thread count.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use super::nlp::{Eval, EvalError, Scaled};

/// Runs a batch of independent evaluations on the rayon pool, the dearest
/// first. Perturbing one variable of a simulation may cost a fraction of
/// another's (`Nlp::eval_near` flies only what changed), and a batch is a
/// handful of tasks: in index order the last dear one can leave a core
/// idle. The schedule remembers how long each task of the last batch took
/// and hands tasks out from one queue in that order. The calling thread
/// takes tasks too, and helpers join from the pool as they wake: a solver's
/// batch follows serial work during which the pool has gone to sleep, and
/// handing the whole batch to the pool would wait for two wake-ups. What it
/// remembers decides only the order of work, never a result: results are
/// returned in index order.
#[derive(Debug, Default)]
pub struct Schedule {
    seconds: Mutex<Vec<f64>>,
}

impl Schedule {
    /// A schedule with no timings yet (the first batch runs in index order).
    pub fn new() -> Self {
        Self::default()
    }

    /// `task(0..n)` on the calling thread and the other threads of the
    /// current rayon pool; `None` only if a task could not be run (a panic in
    /// a task propagates instead).
    pub fn run<T: Send>(&self, n: usize, task: impl Fn(usize) -> T + Sync) -> Option<Vec<T>> {
        let mut order: Vec<usize> = (0..n).collect();
        if let Ok(last) = self.seconds.lock()
            && last.len() == n
        {
            // Stable: ties (and a first batch) keep index order.
            order.sort_by(|&a, &b| last[b].total_cmp(&last[a]));
        }
        let next = AtomicUsize::new(0);
        let finished = AtomicUsize::new(0);
        let slots: Vec<Mutex<Option<(T, f64)>>> = (0..n).map(|_| Mutex::new(None)).collect();
        let work = || {
            while let Some(&j) = order.get(next.fetch_add(1, Ordering::Relaxed)) {
                // Counts the task as finished even if it unwinds.
                let _done = Finished(&finished);
                let start = Instant::now();
                let v = task(j);
                if let Ok(mut slot) = slots[j].lock() {
                    *slot = Some((v, start.elapsed().as_secs_f64()));
                }
            }
        };
        rayon::in_place_scope(|s| {
            for _ in 1..rayon::current_num_threads().min(n) {
                s.spawn(|_| work());
            }
            work();
            // A caller outside the pool would otherwise sleep until a helper's
            // last task ends and then wait to be woken: it spins instead, for
            // at most that task (a pool thread waits the rayon way, taking
            // other work meanwhile).
            if rayon::current_thread_index().is_none() {
                while finished.load(Ordering::Acquire) < next.load(Ordering::Relaxed).min(n) {
                    std::hint::spin_loop();
                }
            }
        });
        let done: Vec<(T, f64)> = slots
            .into_iter()
            .map(|slot| slot.into_inner().ok().flatten())
            .collect::<Option<_>>()?;
        if let Ok(mut last) = self.seconds.lock() {
            *last = done.iter().map(|(_, s)| *s).collect();
        }
        Some(done.into_iter().map(|(v, _)| v).collect())
    }
}

/// Increments its counter when dropped.
struct Finished<'a>(&'a AtomicUsize);

impl Drop for Finished<'_> {
    fn drop(&mut self) {
        self.0.fetch_add(1, Ordering::Release);
    }
}

fn lost() -> EvalError {
    EvalError("internal error: a finite-difference evaluation was not run".into())
}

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
    let columns = p
        .fd_schedule
        .run(n, |j| -> Result<(Vec<f64>, usize), EvalError> {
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
                    // A side beyond a bound is not flown, and a side whose
                    // simulation fails is dropped: the other side then gives
                    // a one-sided difference from the base point.
                    let side = |h: f64| {
                        let inside = xh[j] + h <= p.upper[j] && xh[j] + h >= p.lower[j];
                        inside.then(|| at(h))
                    };
                    let (plus, minus) = (side(h), side(-h));
                    let mut flown = usize::from(plus.is_some()) + usize::from(minus.is_some());
                    let (hi, lo, dx) = match (plus, minus) {
                        (Some(Ok(ep)), Some(Ok(em))) => (ep, em, 2.0 * h),
                        (Some(Ok(ep)), _) => (ep, base.clone(), h),
                        (_, Some(Ok(em))) => (base.clone(), em, h),
                        (Some(Err(e)), _) | (_, Some(Err(e))) => return Err(e),
                        (None, None) => {
                            // Bounds closer than the step: both sides anyway.
                            flown = 2;
                            (at(h)?, at(-h)?, 2.0 * h)
                        }
                    };
                    let mut col = Vec::with_capacity(m + 1);
                    col.push((hi.f - lo.f) / dx);
                    col.extend(hi.c.iter().zip(&lo.c).map(|(a, b)| (a - b) / dx));
                    Ok((col, flown))
                }
            }
        })
        .ok_or_else(lost)?;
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
    let values = p
        .hessian_schedule
        .run(pairs.len(), |k| -> Result<Vec<f64>, EvalError> {
            let (i, j) = pairs[k];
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
        .ok_or_else(lost)?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    /// Runs `n` tasks on a pool of `threads`, task `slow` sleeping 20 ms;
    /// returns the results and the order the tasks started in.
    fn batch(s: &Schedule, threads: usize, n: usize, slow: usize) -> (Vec<usize>, Vec<usize>) {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let started = Mutex::new(Vec::new());
        let out = pool.install(|| {
            s.run(n, |j| {
                started.lock().unwrap().push(j);
                if j == slow {
                    std::thread::sleep(Duration::from_millis(20));
                }
                10 * j
            })
        });
        (out.unwrap(), started.into_inner().unwrap())
    }

    #[test]
    fn results_come_in_index_order_and_the_dearest_task_starts_first_next_time() {
        let s = Schedule::new();
        let (out, order) = batch(&s, 1, 5, 3);
        assert_eq!(out, vec![0, 10, 20, 30, 40]);
        assert_eq!(order, vec![0, 1, 2, 3, 4], "no timings yet: index order");
        let (out, order) = batch(&s, 1, 5, 1);
        assert_eq!(out, vec![0, 10, 20, 30, 40]);
        assert_eq!(order[0], 3, "task 3 took longest last time: {order:?}");
        let (out, order) = batch(&s, 2, 5, 1);
        assert_eq!(out, vec![0, 10, 20, 30, 40]);
        assert_eq!(order.len(), 5);
        // A batch of another size starts over in index order.
        let (out, order) = batch(&s, 1, 3, 0);
        assert_eq!((out, order), (vec![0, 10, 20], vec![0, 1, 2]));
    }

    #[test]
    fn a_panicking_task_propagates_from_outside_the_pool_without_hanging() {
        // The test thread is not a pool thread: it takes the spinning wait.
        let s = Schedule::new();
        let r = std::panic::catch_unwind(|| {
            s.run(6, |j| {
                std::thread::sleep(Duration::from_millis(2));
                assert_ne!(j, 4, "task 4 fails");
                j
            })
        });
        assert!(r.is_err());
        assert_eq!(s.run(3, |j| j + 1), Some(vec![1, 2, 3]));
    }

    /// f = x0³, c = 2·x0 + x1²; the "simulation" fails for x0 > 1.
    struct Cubic {
        vars: Vec<crate::optim::VarInfo>,
        cons: Vec<crate::optim::ConInfo>,
        obj: crate::optim::ObjInfo,
    }

    impl crate::optim::Nlp for Cubic {
        fn variables(&self) -> &[crate::optim::VarInfo] {
            &self.vars
        }
        fn constraints(&self) -> &[crate::optim::ConInfo] {
            &self.cons
        }
        fn objective(&self) -> Option<&crate::optim::ObjInfo> {
            Some(&self.obj)
        }
        fn eval(&self, x: &[f64]) -> Result<Eval, EvalError> {
            if x[0] > 1.0 {
                return Err(EvalError("cannot fly".into()));
            }
            Ok(Eval {
                f: x[0].powi(3),
                c: vec![2.0 * x[0] + x[1] * x[1]],
            })
        }
    }

    fn cubic(upper0: f64) -> Cubic {
        let var = |name: &str, upper: f64| crate::optim::VarInfo {
            name: name.into(),
            initial: 1.0,
            lower: f64::NEG_INFINITY,
            upper,
            typical: 1.0,
        };
        Cubic {
            vars: vec![var("x0", upper0), var("x1", f64::INFINITY)],
            cons: vec![crate::optim::ConInfo {
                name: "c".into(),
                kind: crate::optim::ConKind::Eq,
                scale: 1.0,
            }],
            obj: crate::optim::ObjInfo {
                name: "f".into(),
                maximize: false,
                scale: Some(1.0),
            },
        }
    }

    #[test]
    fn central_differences_go_one_sided_at_a_bound_or_a_failed_side() {
        let h = 1e-4;
        for (upper0, why) in [
            (f64::INFINITY, "x0 + h cannot fly"),
            (1.0, "x0 = its bound"),
        ] {
            let nlp = cubic(upper0);
            let sc = Scaled::new(&nlp, 1.0);
            let x = [1.0, 1.0];
            let base = sc.eval(&x).unwrap();
            let s = sensitivities(&sc, &x, &base, FdKind::Central, h).unwrap();
            // x0 backward only: (1 − (1−h)³)/h = 3 − 3h + h²; x1 central: exact.
            assert!(
                (s.grad[0] - (3.0 - 3.0 * h + h * h)).abs() < 1e-9,
                "{why}: {:?}",
                s.grad
            );
            assert!(s.grad[1].abs() < 1e-12, "{why}");
            assert!((s.jac[0][0] - 2.0).abs() < 1e-9, "{why}");
            assert!((s.jac[0][1] - 2.0).abs() < 1e-9, "{why}");
            // The failed side counts as flown; the side beyond the bound is not.
            let flown = if upper0.is_finite() { 3 } else { 4 };
            assert_eq!(s.evaluations, flown, "{why}");
        }
    }
}

//! Event location as pure functions of a probe. A probe flies one step of
//! a given length from the point where a step started and returns the event
//! function there (with whatever it flew, for the caller to keep); the
//! functions below decide where to probe. They know nothing of the
//! simulator, so they are tested on plain functions.

use crate::problem::Direction;
use crate::state::Var;

/// What an event watches for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum EvKind {
    /// End condition `i` of the phase.
    End(usize),
    /// The propellant running out.
    Depletion,
    /// The ground.
    Impact,
    /// The phase's maximum duration.
    TimeLimit,
    /// A table axis leaving its held segment (index into `Coefficients::axes`).
    Segment(usize),
    /// Autothrottle `k` (see `ctx::ACCELERATION_LIMIT`) switching on or off.
    Throttle(usize),
}

/// An event: a variable reaching a target value (SI; time-like targets are
/// absolute times), crossing in a given direction.
#[derive(Clone, Copy, Debug)]
pub(super) struct Ev {
    pub kind: EvKind,
    pub var: Var,
    pub target: f64,
    pub dir: Direction,
}

/// Whether a variable is a time, which steps land on instead of locating.
pub(super) fn is_time(var: Var) -> bool {
    matches!(var, Var::Time | Var::TimeSincePhase)
}

/// Whether an event function went from `g0` to `g1` across zero in the
/// direction waited for (reaching zero counts, leaving it does not).
pub(super) fn crossed(g0: f64, g1: f64, dir: Direction) -> bool {
    let up = g0 < 0.0 && g1 >= 0.0;
    let down = g0 > 0.0 && g1 <= 0.0;
    match dir {
        Direction::Any => up || down,
        Direction::Increasing => up,
        Direction::Decreasing => down,
    }
}

/// The root in (0, h] of the parabola through `(t_p, g_p)` (t_p < 0),
/// `(0, g0)` and `(h, g1)`, g0 and g1 of opposite signs.
pub(super) fn quadratic_root((t_p, g_p): (f64, f64), g0: f64, (h, g1): (f64, f64)) -> Option<f64> {
    // q(τ) = g0 + s·τ + c·τ²
    let c = ((g1 - g0) / h - (g0 - g_p) / -t_p) / (h - t_p);
    let s = (g1 - g0) / h - c * h;
    let disc = s * s - 4.0 * c * g0;
    if !(disc >= 0.0 && c.is_finite() && s.is_finite()) {
        return None;
    }
    let q = -0.5 * (s + disc.sqrt().copysign(s));
    let roots = [q / c, g0 / q];
    roots
        .into_iter()
        .filter(|r| *r > 0.0 && *r <= h)
        .min_by(f64::total_cmp)
}

/// The parabola through three samples of a variable, `(t_prev, v_prev)`,
/// `(t0, v0)` and `(t1, v1)` (t_prev < t0 < t1), written
/// q(t) = v0 + s·(t − t0) + c·(t − t0)².
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Parabola {
    /// Slope at t0.
    pub s: f64,
    /// Curvature (half the second derivative).
    pub c: f64,
}

impl Parabola {
    /// Through the three samples; `None` when it is a straight line (or the
    /// samples give no finite curvature).
    pub fn through(prev: (f64, f64), at: (f64, f64), next: (f64, f64)) -> Option<Parabola> {
        let ((t_prev, v_prev), (t0, v0), (t1, v1)) = (prev, at, next);
        let d = t1 - t0;
        let c = ((v1 - v0) / d - (v0 - v_prev) / (t0 - t_prev)) / (t1 - t_prev);
        if c == 0.0 || !c.is_finite() {
            return None;
        }
        Some(Parabola {
            s: (v1 - v0) / d - c * d,
            c,
        })
    }

    /// The time of its extremum, given the time t0 it is written about.
    pub fn extremum_time(&self, t0: f64) -> f64 {
        t0 - self.s / (2.0 * self.c)
    }

    /// Its value at the extremum, given its value `v0` at t0.
    pub fn extremum_value(&self, v0: f64) -> f64 {
        v0 - self.s * self.s / (4.0 * self.c)
    }
}

/// The crossing of an event function within (0, h1], by bracketed inverse
/// quadratic interpolation on the step length (through the bracket's ends
/// and the point last dropped from it), Illinois regula falsi where it has
/// no usable estimate. `g0` is the function at the step's start, `g1` at
/// `h1`; `first`, when given, is the first probe (a table axis's parabola
/// through the last three points). `probe(h)` flies a step of length h and
/// gives the function there and what it flew.
///
/// Returns what the last probe on the crossed side flew (None if no probe
/// landed there: the crossing is at `h1` itself) and the step length of the
/// point just past (or on) the crossing: to 1e-12 of the step for events,
/// whose located state is a result; to 1e-7 for mode switches (`switch`),
/// where a switch δt late changes the state by the table's change of slope
/// times δt² (RK4's own error is far larger).
#[inline(always)]
pub(super) fn locate<P>(
    mut probe: impl FnMut(f64) -> (f64, P),
    (g0, first): (f64, Option<f64>),
    h1: f64,
    g1: f64,
    switch: bool,
) -> (Option<P>, f64) {
    let tol = if switch { 1e-7 * h1 } else { 1e-12 * h1 };
    let (mut a, mut ga) = (0.0, g0);
    let (mut b, mut gb) = (h1, g1);
    // g at b and at a without Illinois' halving, for the secant's
    // distances from them to the root.
    let (mut gb_true, mut ga_true) = (g1, g0);
    let mut pb: Option<P> = None;
    let mut dropped: Option<(f64, f64)> = None;
    let mut side = 0i8;
    for _ in 0..100 {
        if gb == 0.0 || (b - a) <= tol {
            break;
        }
        let mut h = match first {
            Some(h) if pb.is_none() && a == 0.0 && h > 0.0 && h < b => h,
            _ => b - gb * (b - a) / (gb - ga),
        };
        // A negligible value at b: b is the root. A negligible value at a
        // reached by iterating: the root is just past a, so step twice the
        // secant distance from a to land on the crossed side. Bisect when
        // the secant is unusable: outside the bracket, or a crossing that
        // starts exactly on its boundary (a = 0, g clamped). A switch
        // counts the values as negligible by the time to the root.
        let (near_b, near_a) = if switch && pb.is_some() && a > 0.0 {
            let per_g = (b - a) / (gb_true - ga_true).abs();
            (
                gb_true.abs() * per_g <= tol,
                ga_true.abs() * per_g <= 0.5 * tol,
            )
        } else {
            (
                gb.abs() < 1e-10 * ga.abs(),
                ga.abs() < 1e-10 * gb.abs() && a > 0.0,
            )
        };
        if near_b {
            break;
        }
        if near_a {
            let past = -2.0 * ga * (b - a) / (gb - ga);
            h = a + past.max(0.25e-12 * h1).min(0.5 * (b - a));
        } else if ga.abs() < 1e-10 * gb.abs() {
            h = 0.5 * (a + b);
        } else {
            // Inverse quadratic interpolation through the bracket's ends
            // and the point last dropped from it, where it lands inside.
            if let Some((c, gc)) = dropped {
                let (fa, fb) = (ga_true, gb_true);
                if fa != fb && fa != gc && fb != gc {
                    let q = a * fb * gc / ((fa - fb) * (fa - gc))
                        + b * fa * gc / ((fb - fa) * (fb - gc))
                        + c * fa * fb / ((gc - fa) * (gc - fb));
                    // A switch's probe is aimed half a tolerance past
                    // the estimate, so that a converged estimate lands on
                    // the crossed side.
                    if q > a && q < b {
                        h = if switch && a > 0.0 {
                            (q + 0.5 * tol).min(0.5 * (q + b))
                        } else {
                            q
                        };
                    }
                }
            }
            if !(h > a && h < b) {
                h = 0.5 * (a + b);
            }
        }
        let (g, p) = probe(h);
        if crossed(ga, g, Direction::Any) || g == 0.0 {
            dropped = Some((b, gb_true));
            b = h;
            gb = g;
            gb_true = g;
            pb = Some(p);
            if side == -1 {
                ga *= 0.5;
            }
            side = -1;
        } else {
            dropped = Some((a, ga_true));
            a = h;
            ga = g;
            ga_true = g;
            if side == 1 {
                gb *= 0.5;
            }
            side = 1;
        }
    }
    (pb, b)
}

/// A golden-section search of (0, h) for a step length where `probe`'s gap
/// (negative inside, as at both ends) reaches zero: a variable that leaves
/// its interval and returns within the step. Gives up once the bracket is
/// too short for the curvature `curvature` (of the variable's recent path)
/// to close the remaining gap. Returns the step length found and what its
/// probe flew.
#[inline(always)]
pub(super) fn peak_search<P>(
    mut probe: impl FnMut(f64) -> (f64, P),
    h: f64,
    curvature: f64,
) -> Option<(f64, P)> {
    const INV_PHI: f64 = 0.618_033_988_749_894_8;
    let (mut a, mut b) = (0.0, h);
    let mut x1 = b - INV_PHI * (b - a);
    let mut x2 = a + INV_PHI * (b - a);
    let (mut f1, p) = probe(x1);
    if f1 >= 0.0 {
        return Some((x1, p));
    }
    let (mut f2, p) = probe(x2);
    if f2 >= 0.0 {
        return Some((x2, p));
    }
    for _ in 0..40 {
        if f1.max(f2) + 2.0 * curvature * (b - a) * (b - a) < 0.0 {
            return None;
        }
        if f1 > f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - INV_PHI * (b - a);
            let (f, p) = probe(x1);
            if f >= 0.0 {
                return Some((x1, p));
            }
            f1 = f;
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + INV_PHI * (b - a);
            let (f, p) = probe(x2);
            if f >= 0.0 {
                return Some((x2, p));
            }
            f2 = f;
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A probe of `g` that counts its calls.
    fn counted(
        g: impl Fn(f64) -> f64,
    ) -> (
        impl FnMut(f64) -> (f64, f64),
        std::rc::Rc<std::cell::Cell<usize>>,
    ) {
        let n = std::rc::Rc::new(std::cell::Cell::new(0));
        let m = n.clone();
        (
            move |h| {
                m.set(m.get() + 1);
                (g(h), h)
            },
            n,
        )
    }

    #[test]
    fn crossings_count_in_the_direction_waited_for() {
        assert!(crossed(-1.0, 1.0, Direction::Increasing));
        assert!(!crossed(-1.0, 1.0, Direction::Decreasing));
        assert!(crossed(1.0, -1.0, Direction::Any));
        assert!(crossed(-1.0, 0.0, Direction::Any), "reaching zero counts");
        assert!(!crossed(0.0, 1.0, Direction::Any), "leaving zero does not");
        assert!(!crossed(1.0, 2.0, Direction::Any));
    }

    #[test]
    fn the_quadratic_root_of_a_parabola_is_exact() {
        // g(τ) = τ² − 2 sampled at −1, 0 and 2: root √2.
        let g = |t: f64| t * t - 2.0;
        let r = quadratic_root((-1.0, g(-1.0)), g(0.0), (2.0, g(2.0))).unwrap();
        assert!((r - 2f64.sqrt()).abs() < 1e-15, "{r}");
        // No sign change inside (0, h]: none.
        assert_eq!(quadratic_root((-1.0, g(-1.0)), g(0.0), (1.0, g(1.0))), None);
    }

    #[test]
    fn an_event_is_located_to_1e_12_of_the_step_in_few_probes() {
        // g(τ) = τ³ + τ − 1 over (0, 1]: root 0.6823278038280193.
        let root = 0.682_327_803_828_019_3;
        let g = |t: f64| t * t * t + t - 1.0;
        let (probe, n) = counted(g);
        let (p, b) = locate(probe, (g(0.0), None), 1.0, g(1.0), false);
        assert!(b >= root && b - root <= 1e-12, "b = {b}");
        assert_eq!(p, Some(b), "the point returned is the one flown at b");
        assert!(g(b) >= 0.0, "on the crossed side");
        assert!(n.get() <= 12, "{} probes", n.get());
    }

    #[test]
    fn a_switch_is_located_to_1e_7_and_a_first_guess_is_probed_first() {
        let g = |t: f64| (3.0 * t).sin() - 0.5; // root asin(0.5)/3 in (0, 1]
        let root = (0.5f64).asin() / 3.0;
        let (probe, n) = counted(g);
        let (_, b) = locate(probe, (g(0.0), None), 1.0, g(1.0), true);
        assert!(
            b >= root - 1e-15 && b - root <= 1e-7,
            "b − root = {}",
            b - root
        );
        let loose = n.get();
        // A first probe at the root itself: found at once.
        let seen = std::cell::RefCell::new(Vec::new());
        let probe = |h: f64| {
            seen.borrow_mut().push(h);
            (g(h), h)
        };
        let (_, b) = locate(probe, (g(0.0), Some(root + 1e-9)), 1.0, g(1.0), true);
        assert_eq!(seen.borrow()[0], root + 1e-9);
        assert!(seen.borrow().len() < loose, "{:?}", seen.borrow());
        assert!(b - root <= 1e-7);
    }

    #[test]
    fn a_crossing_at_the_end_of_the_step_needs_no_probe() {
        let (probe, n) = counted(|t| t - 1.0);
        let (p, b) = locate(probe, (-1.0, None), 1.0, 0.0, false);
        assert_eq!((p, b, n.get()), (None, 1.0, 0));
    }

    #[test]
    fn a_hidden_excursion_is_found_and_a_shallow_one_is_not() {
        // A bump over the boundary (gap > 0 on (0.45, 0.55)), both ends inside.
        let gap = |t: f64| 0.01 - (t - 0.5) * (t - 0.5) * 4.0 - 0.005;
        let (probe, _) = counted(gap);
        let (t, _) = peak_search(probe, 1.0, 4.0).expect("found");
        assert!(gap(t) >= 0.0, "{t}");
        // Below the boundary everywhere: the curvature bound gives up.
        let low = |t: f64| -0.01 - (t - 0.5) * (t - 0.5) * 4.0;
        let (probe, n) = counted(low);
        assert!(peak_search(probe, 1.0, 4.0).is_none());
        assert!(n.get() < 40, "{} probes", n.get());
    }

    #[test]
    fn a_parabola_through_three_samples_gives_its_vertex() {
        let f = |t: f64| 3.0 - 2.0 * (t - 1.7) * (t - 1.7);
        let p = Parabola::through((0.5, f(0.5)), (1.0, f(1.0)), (2.5, f(2.5))).unwrap();
        assert!((p.extremum_time(1.0) - 1.7).abs() < 1e-12);
        assert!((p.extremum_value(f(1.0)) - 3.0).abs() < 1e-12);
        assert_eq!(Parabola::through((0.0, 0.0), (1.0, 1.0), (2.0, 2.0)), None);
    }
}

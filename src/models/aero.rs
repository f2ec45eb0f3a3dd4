//! Aerodynamic coefficient tables (0 to 3 dimensions in any state variable,
//! linear interpolation, clamped at the edges) and the vehicle's coefficient set.

use crate::state::Var;

/// A segment that is not held (in a `segments` argument): the axis is
/// looked up at its current value, as when nothing is held.
pub const LIVE: usize = usize::MAX;

/// Index `i` and weight `w` so that x ≈ `xs[i] + w (xs[i+1] − xs[i])`, clamped to
/// the table (w ∈ [0, 1]). `xs` is strictly increasing; a single point gives (0, 0).
#[inline]
pub fn bracket(xs: &[f64], x: f64) -> (usize, f64) {
    let n = xs.len();
    if n < 2 || x <= xs[0] || x.is_nan() {
        return (0, 0.0);
    }
    if x >= xs[n - 1] {
        return (n - 2, 1.0);
    }
    // partition_point: first index with xs[k] > x; x lies in [xs[k-1], xs[k]).
    let k = xs.partition_point(|&b| b <= x);
    let i = k - 1;
    (i, (x - xs[i]) / (xs[i + 1] - xs[i]))
}

/// Segment of `x` among breakpoints `xs`: 0 below the first, `xs.len()` at or
/// above the last, k when `xs[k−1] ≤ x < xs[k]`. Segments 0 and `len` are the
/// clamped (constant) ends.
#[inline]
pub fn segment(xs: &[f64], x: f64) -> usize {
    xs.partition_point(|&b| b <= x)
}

/// Index and weight for `x` in a given segment: linear (extrapolated beyond
/// the segment's ends if `x` has left it); in the end segments constant
/// (`Clamp`) or the end interval's line (`Linear`).
#[inline]
fn in_segment(xs: &[f64], seg: usize, x: f64, extrapolate: Extrapolate) -> (usize, f64) {
    let n = xs.len();
    if n < 2 {
        return (0, 0.0);
    }
    let i = match (seg, extrapolate) {
        (0, Extrapolate::Clamp) => return (0, 0.0),
        (s, Extrapolate::Clamp) if s >= n => return (n - 2, 1.0),
        (0, Extrapolate::Linear) => 0,
        (s, Extrapolate::Linear) if s >= n => n - 2,
        (s, _) => s - 1,
    };
    (i, (x - xs[i]) / (xs[i + 1] - xs[i]))
}

/// What a table gives beyond its breakpoints.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Extrapolate {
    /// The value at the nearest end (POST's tables).
    #[default]
    Clamp,
    /// The end interval's line continued.
    Linear,
}

/// One table axis: the state variable it is indexed by and its breakpoints (SI).
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The state variable along this axis.
    pub var: Var,
    /// Increasing breakpoints in the variable's key unit.
    pub breakpoints: Vec<f64>,
}

/// A coefficient table; `data` is row-major over the axes (first axis slowest).
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// One to three axes.
    pub axes: Vec<Axis>,
    /// Values, row-major (last axis fastest).
    pub data: Vec<f64>,
    /// Beyond the breakpoints.
    pub extrapolate: Extrapolate,
    /// `extrapolate` was given: lookups beyond the breakpoints are
    /// expected, reported in the run's records but not noted.
    pub edges_expected: bool,
}

impl Table {
    /// A constant coefficient.
    pub fn constant(value: f64) -> Self {
        Table {
            axes: Vec::new(),
            data: vec![value],
            extrapolate: Extrapolate::Clamp,
            edges_expected: false,
        }
    }

    /// Interpolated value; `value_of` gives the current value of an axis variable.
    #[inline]
    pub fn eval(&self, value_of: impl Fn(Var) -> f64) -> f64 {
        self.eval_in(value_of, None)
    }

    /// Interpolated value with each axis held in a given segment (`segments`,
    /// one per axis; `None` = the segment of the current value). Holding the
    /// segments over an integration step keeps the right-hand side smooth; the
    /// simulator locates the crossing of a breakpoint and then moves on.
    #[inline(always)]
    pub fn eval_in(&self, value_of: impl Fn(Var) -> f64, segments: Option<&[usize]>) -> f64 {
        match self.axes.len() {
            0 => self.data[0],
            1 => self.interp::<1>(value_of, segments),
            2 => self.interp::<2>(value_of, segments),
            _ => self.interp::<3>(value_of, segments),
        }
    }

    /// Multilinear interpolation over `D` axes: the weighted sum of the 2^D
    /// corners of the cell, corners of a single-point axis left out.
    #[inline(always)]
    fn interp<const D: usize>(
        &self,
        value_of: impl Fn(Var) -> f64,
        segments: Option<&[usize]>,
    ) -> f64 {
        let mut idx = [0usize; D];
        let mut wts = [0.0f64; D];
        let mut stride = [0usize; D];
        let mut single = [false; D];
        let mut s = 1;
        for k in (0..D).rev() {
            stride[k] = s;
            let xs = &self.axes[k].breakpoints;
            s *= xs.len();
            let x = value_of(self.axes[k].var);
            let seg = match segments {
                Some(sg) if sg[k] != LIVE => sg[k],
                _ => segment(xs, x),
            };
            let (i, w) = in_segment(xs, seg, x, self.extrapolate);
            idx[k] = i;
            single[k] = xs.len() == 1;
            wts[k] = if single[k] { 0.0 } else { w };
        }
        let mut sum = 0.0;
        for corner in 0..(1usize << D) {
            let mut weight = 1.0;
            let mut off = 0;
            for k in 0..D {
                let up = (corner >> k) & 1 == 1;
                if up && single[k] {
                    weight = 0.0;
                    break;
                }
                weight *= if up { wts[k] } else { 1.0 - wts[k] };
                off += (idx[k] + usize::from(up)) * stride[k];
            }
            if weight != 0.0 {
                sum += weight * self.data[off];
            }
        }
        sum
    }
}

/// How the vehicle's force coefficients are given.
#[derive(Clone, Debug, PartialEq)]
pub enum Coefficients {
    /// Drag, lift and side force (wind axes), rotated to body axes by α.
    LiftDrag {
        /// Drag coefficient.
        cd: Table,
        /// Lift coefficient.
        cl: Table,
        /// Side-force coefficient.
        cy: Table,
    },
    /// Axial, normal and side force directly in body axes.
    AxialNormal {
        /// Axial-force coefficient.
        ca: Table,
        /// Normal-force coefficient.
        cn: Table,
        /// Side-force coefficient.
        cy: Table,
    },
}

impl Coefficients {
    /// No aerodynamic force.
    pub fn zero() -> Self {
        Coefficients::LiftDrag {
            cd: Table::constant(0.0),
            cl: Table::constant(0.0),
            cy: Table::constant(0.0),
        }
    }

    /// (C_A, C_N, C_Y, C_D, C_L) at the angle of attack whose sine and cosine
    /// are `alpha_sin_cos`; `segments` holds every axis of the three tables
    /// in order (see [`Table::eval_in`]).
    #[inline]
    pub fn body(
        &self,
        alpha_sin_cos: (f64, f64),
        value_of: impl Fn(Var) -> f64 + Copy,
        segments: Option<&[usize]>,
    ) -> [f64; 5] {
        let (sa, ca_) = alpha_sin_cos;
        let [t0, t1, t2] = self.tables();
        let (n0, n1) = (t0.axes.len(), t1.axes.len());
        let (s0, s1, s2) = match segments {
            Some(s) => (Some(&s[..n0]), Some(&s[n0..n0 + n1]), Some(&s[n0 + n1..])),
            None => (None, None, None),
        };
        let (v0, v1, v2) = (
            t0.eval_in(value_of, s0),
            t1.eval_in(value_of, s1),
            t2.eval_in(value_of, s2),
        );
        match self {
            Coefficients::LiftDrag { .. } => [v0 * ca_ - v1 * sa, v0 * sa + v1 * ca_, v2, v0, v1],
            Coefficients::AxialNormal { .. } => {
                [v0, v1, v2, v0 * ca_ + v1 * sa, v1 * ca_ - v0 * sa]
            }
        }
    }

    /// Every axis of the three tables, in the order of the `segments` argument.
    pub fn axes(&self) -> impl Iterator<Item = &Axis> + '_ {
        self.tables().into_iter().flat_map(|t| t.axes.iter())
    }

    /// The tables' names, in the order of [`Coefficients::tables`].
    pub fn names(&self) -> [&'static str; 3] {
        match self {
            Coefficients::LiftDrag { .. } => ["cd", "cl", "cy"],
            Coefficients::AxialNormal { .. } => ["ca", "cn", "cy"],
        }
    }

    /// All tables, for dependency checks.
    pub fn tables(&self) -> [&Table; 3] {
        match self {
            Coefficients::LiftDrag { cd, cl, cy } => [cd, cl, cy],
            Coefficients::AxialNormal { ca, cn, cy } => [ca, cn, cy],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bracket_clamps_and_interpolates() {
        let xs = [0.0, 1.0, 3.0];
        assert_eq!(bracket(&xs, -1.0), (0, 0.0));
        assert_eq!(bracket(&xs, 5.0), (1, 1.0));
        let (i, w) = bracket(&xs, 2.0);
        assert_eq!(i, 1);
        assert!((w - 0.5).abs() < 1e-15);
    }

    #[test]
    fn bilinear_matches_hand_value() {
        let t = Table {
            axes: vec![
                Axis {
                    var: Var::AlphaDeg,
                    breakpoints: vec![0.0, 1.0],
                },
                Axis {
                    var: Var::Mach,
                    breakpoints: vec![0.0, 2.0, 4.0],
                },
            ],
            data: vec![1.0, 2.0, 3.0, 10.0, 20.0, 30.0],
            extrapolate: Extrapolate::Clamp,
            edges_expected: false,
        };
        let v = t.eval(|var| if var == Var::AlphaDeg { 0.25 } else { 3.0 });
        // row 0 at mach 3: 2.5; row 1: 25; alpha 0.25 → 2.5 + 0.25*22.5
        assert!((v - 8.125).abs() < 1e-12, "{v}");
        // clamped beyond the last Mach
        let v = t.eval(|var| if var == Var::AlphaDeg { 1.0 } else { 9.0 });
        assert!((v - 30.0).abs() < 1e-12);
    }
}

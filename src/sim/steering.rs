//! Steering geometry: the polynomials of a phase resolved for the loop, and
//! the body axes they command, either from inertial Euler angles relative to
//! the launch frame (roll–yaw–pitch) or from aerodynamic angles (angle of
//! attack, sideslip, bank about the air-relative velocity). The laws
//! themselves are data in [`crate::state::steering`].

use nalgebra::{Matrix3, Vector3};

use crate::state::Var;

/// A polynomial ready for the integration loop: all four coefficients, degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResolvedPoly {
    /// Independent variable.
    pub var: Var,
    /// SI → display factor of the variable.
    pub scale: f64,
    /// c0..c3, in degrees per power of the variable in its key's unit.
    pub c: [f64; 4],
}

impl ResolvedPoly {
    /// Angle in radians for the SI value `y_si` of the variable.
    #[inline]
    pub fn eval_rad(&self, y_si: f64) -> f64 {
        let y = y_si * self.scale;
        (self.c[0] + y * (self.c[1] + y * (self.c[2] + y * self.c[3]))).to_radians()
    }
}

/// How the loop flies one angle law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ResolvedLaw {
    /// A polynomial, c0 resolved.
    Poly(ResolvedPoly),
    /// The angle table of law `k` of the phase (see `PhaseRt::angle_tables`),
    /// its axis at `axis` among the phase's axes.
    Table {
        /// Which of the three laws.
        k: usize,
        /// Its axis's index among the phase's table axes.
        axis: usize,
    },
    /// The bilinear-tangent pitch.
    Tangent(crate::state::Tangent),
}

/// The frame Euler angles are flown in (rows x "up", y, z "forward").
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Frame {
    /// The launch frame (its pitch 0 = up).
    Launch,
    /// The local horizon in the launch plane (pitch above the horizontal).
    LocalHorizontal,
    /// The inertial velocity (pitch above it).
    Velocity,
    /// The planet-relative velocity (pitch above it).
    RelativeVelocity,
    /// A frame fixed for the phase (rows), pitch above its horizontal.
    Fixed(Matrix3<f64>),
}

/// Frame rows from an "up" direction and a "forward" direction, forward
/// made perpendicular to up; `fallback` forward when it is along up.
pub fn frame_rows(
    up: &Vector3<f64>,
    forward: &Vector3<f64>,
    fallback: &Vector3<f64>,
) -> Matrix3<f64> {
    let x = up.normalize();
    let mut z = forward - x * forward.dot(&x);
    if z.norm() < 1e-9 * forward.norm().max(1e-300) || z.norm() == 0.0 {
        z = fallback - x * fallback.dot(&x);
    }
    let z = z.normalize();
    let y = z.cross(&x);
    Matrix3::from_rows(&[x.transpose(), y.transpose(), z.transpose()])
}

/// Frame rows with "forward" along `forward` and "up" the vertical `up`
/// made perpendicular to it (a velocity frame); the local horizon frame
/// when `forward` vanishes.
pub fn along_rows(
    up: &Vector3<f64>,
    forward: &Vector3<f64>,
    horizon: &Matrix3<f64>,
) -> Matrix3<f64> {
    let n = forward.norm();
    if n < 1e-9 {
        return *horizon;
    }
    let z = forward / n;
    let mut x = up - z * up.dot(&z);
    if x.norm() < 1e-12 {
        // Straight up or down: the horizon's forward turned up.
        x = Vector3::new(horizon[(2, 0)], horizon[(2, 1)], horizon[(2, 2)]);
        x -= z * x.dot(&z);
    }
    let x = x.normalize();
    let y = z.cross(&x);
    Matrix3::from_rows(&[x.transpose(), y.transpose(), z.transpose()])
}

/// `[BL]`: rows are the body axes in launch-frame components, for Euler angles
/// applied pitch (about y_L) first, then yaw (about z), then roll (about x_B).
/// With roll = yaw = 0: x_B = cos θ x_L − sin θ z_L.
#[inline]
pub fn body_from_launch(roll: f64, yaw: f64, pitch: f64) -> Matrix3<f64> {
    // Roll and yaw are usually zero: skip their trigonometry.
    let sin_cos = |a: f64| if a == 0.0 { (0.0, 1.0) } else { a.sin_cos() };
    let (sf, cf) = sin_cos(roll);
    let (sp, cp) = sin_cos(yaw);
    let (st, ct) = pitch.sin_cos();
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cf, sf, 0.0, -sf, cf);
    let rz = Matrix3::new(cp, sp, 0.0, -sp, cp, 0.0, 0.0, 0.0, 1.0);
    let ry = Matrix3::new(ct, 0.0, -st, 0.0, 1.0, 0.0, st, 0.0, ct);
    rx * rz * ry
}

/// Inverse of [`body_from_launch`]: (roll, yaw, pitch) of a `[BL]` matrix.
pub fn euler_from_body_launch(m: &Matrix3<f64>) -> (f64, f64, f64) {
    let yaw = m[(0, 1)].clamp(-1.0, 1.0).asin();
    let pitch = (-m[(0, 2)]).atan2(m[(0, 0)]);
    let roll = (-m[(2, 1)]).atan2(m[(1, 1)]);
    (roll, yaw, pitch)
}

/// Reference wind axes without bank: x along the air-relative velocity `v_hat`,
/// z toward "down" (−`up`) in the vertical plane, y = z × x.
pub fn wind_reference(v_hat: &Vector3<f64>, up: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let down = -up;
    let mut z0 = down - v_hat * down.dot(v_hat);
    let n = z0.norm();
    if n < 1e-12 {
        // Velocity along the vertical: any horizontal reference will do.
        let t = if up.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        z0 = t - v_hat * t.dot(v_hat);
        z0 /= z0.norm();
    } else {
        z0 /= n;
    }
    let y0 = z0.cross(v_hat);
    (y0, z0)
}

/// Body axes (inertial components) for aerodynamic angles relative to the
/// air-relative velocity direction `v_hat`, with bank about it from the vertical plane.
pub fn body_from_aero_angles(
    v_hat: &Vector3<f64>,
    up: &Vector3<f64>,
    alpha: f64,
    beta: f64,
    bank: f64,
) -> [Vector3<f64>; 3] {
    let (y0, z0) = wind_reference(v_hat, up);
    let (ss, cs) = bank.sin_cos();
    let yw = y0 * cs + z0 * ss;
    let zw = z0 * cs - y0 * ss;
    let (sa, ca) = alpha.sin_cos();
    let (sb, cb) = beta.sin_cos();
    let xb = v_hat * (ca * cb) - yw * (ca * sb) - zw * sa;
    let yb = v_hat * sb + yw * cb;
    let zb = v_hat * (sa * cb) - yw * (sa * sb) + zw * ca;
    [xb, yb, zb]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_round_trip() {
        let (r, y, p) = (0.3, -0.2, -1.1);
        let m = body_from_launch(r, y, p);
        let (r2, y2, p2) = euler_from_body_launch(&m);
        assert!((r - r2).abs() < 1e-12 && (y - y2).abs() < 1e-12 && (p - p2).abs() < 1e-12);
        assert!((m * m.transpose() - Matrix3::identity()).norm() < 1e-12);
    }

    #[test]
    fn pitch_minus_ninety_points_downrange() {
        let m = body_from_launch(0.0, 0.0, (-90.0f64).to_radians());
        // x_B = +z_L
        assert!((m[(0, 2)] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn aero_angles_reproduce_alpha_and_beta() {
        let v = Vector3::new(0.6, 0.8, 0.0);
        let up = Vector3::new(0.0, 0.0, 1.0);
        let [xb, yb, zb] = body_from_aero_angles(&v, &up, 0.1, -0.05, 0.7);
        let vb = Vector3::new(v.dot(&xb), v.dot(&yb), v.dot(&zb));
        assert!((vb.z.atan2(vb.x) - 0.1).abs() < 1e-12);
        assert!((vb.y.asin() + 0.05).abs() < 1e-12);
        assert!((xb.cross(&yb) - zb).norm() < 1e-12);
    }
}

//! Osculating two-body orbit elements from an inertial state.

use nalgebra::Vector3;

/// Classical elements; angles in radians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Elements {
    /// Semi-major axis (negative if hyperbolic).
    pub semi_major_axis_m: f64,
    /// Eccentricity.
    pub eccentricity: f64,
    /// Inclination.
    pub inclination_rad: f64,
    /// Right ascension of the ascending node.
    pub raan_rad: f64,
    /// Argument of periapsis.
    pub argument_of_perigee_rad: f64,
    /// True anomaly.
    pub true_anomaly_rad: f64,
    /// Apoapsis radius (infinite if unbound).
    pub apoapsis_radius_m: f64,
    /// Periapsis radius.
    pub periapsis_radius_m: f64,
    /// Specific orbital energy v²/2 − μ/r.
    pub energy_jpkg: f64,
}

fn wrap_2pi(a: f64) -> f64 {
    let t = a.rem_euclid(std::f64::consts::TAU);
    if t.is_finite() { t } else { 0.0 }
}

/// Elements of (r, v) about a body of gravitational parameter `mu`.
/// Circular orbits put perigee at the node (or at the x axis if also equatorial).
pub fn elements(r: &Vector3<f64>, v: &Vector3<f64>, mu: f64) -> Elements {
    let rn = r.norm();
    let h = r.cross(v);
    let hn = h.norm();
    let energy = 0.5 * v.norm_squared() - mu / rn;
    let e_vec = (v.cross(&h)) / mu - r / rn;
    let e = e_vec.norm();
    let a = -mu / (2.0 * energy);
    let p = hn * hn / mu;
    let inc = (h.z / hn).clamp(-1.0, 1.0).acos();
    let node = Vector3::new(-h.y, h.x, 0.0);
    let nn = node.norm();
    let raan = if nn > 1e-12 * hn {
        wrap_2pi(node.y.atan2(node.x))
    } else {
        0.0
    };
    // Reference direction in the orbit plane for angles: the node line, or x.
    let n_hat = if nn > 1e-12 * hn {
        node / nn
    } else {
        Vector3::x()
    };
    let m_hat = h.cross(&n_hat) / hn;
    let arg_lat = wrap_2pi(r.dot(&m_hat).atan2(r.dot(&n_hat)));
    let (argp, nu) = if e > 1e-11 {
        let argp = wrap_2pi(e_vec.dot(&m_hat).atan2(e_vec.dot(&n_hat)));
        (argp, wrap_2pi(arg_lat - argp))
    } else {
        (0.0, arg_lat)
    };
    let rp = p / (1.0 + e);
    let ra = if e < 1.0 {
        p / (1.0 - e)
    } else {
        f64::INFINITY
    };
    Elements {
        semi_major_axis_m: a,
        eccentricity: e,
        inclination_rad: inc,
        raan_rad: raan,
        argument_of_perigee_rad: argp,
        true_anomaly_rad: nu,
        apoapsis_radius_m: ra,
        periapsis_radius_m: rp,
        energy_jpkg: energy,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circular_equatorial_and_inclined() {
        let mu: f64 = 3.986e14;
        let r = 7.0e6;
        let vc = (mu / r).sqrt();
        let el = elements(&Vector3::new(r, 0.0, 0.0), &Vector3::new(0.0, vc, 0.0), mu);
        assert!((el.semi_major_axis_m - r).abs() < 1e-3);
        assert!(el.eccentricity < 1e-12);
        let i = 0.5f64;
        let el = elements(
            &Vector3::new(0.0, r, 0.0),
            &(Vector3::new(-vc, 0.0, 0.0) * 1.1),
            mu,
        );
        assert!(el.eccentricity > 0.2);
        let el2 = elements(
            &Vector3::new(r, 0.0, 0.0),
            &Vector3::new(0.0, vc * i.cos(), vc * i.sin()),
            mu,
        );
        assert!((el2.inclination_rad - i).abs() < 1e-12);
        assert!(el.apoapsis_radius_m > el.periapsis_radius_m);
    }
}

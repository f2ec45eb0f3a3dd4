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

/// Angular momentum `hn` below 1e-10 of r·v: a radial path.
fn is_radial(rn: f64, hn: f64, v: &Vector3<f64>) -> bool {
    hn <= 1e-10 * rn * v.norm()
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
    // A radial path (straight up or down) has no orbit plane: its
    // inclination, node, argument of perigee and true anomaly are undefined
    // (NaN); its semi-major axis, eccentricity (1), apsides and energy are.
    let radial = is_radial(rn, hn, v);
    let inc = if radial {
        f64::NAN
    } else {
        (h.z / hn).clamp(-1.0, 1.0).acos()
    };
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
    let ra = if e < 1.0 && !radial {
        p / (1.0 - e)
    } else if energy < 0.0 {
        // Bound with e = 1 to rounding, either side (radial): p / (1 − e)
        // is rounding over rounding, but the apsides still sum to 2a.
        2.0 * a - rp
    } else {
        f64::INFINITY
    };
    let plane = |x: f64| if radial { f64::NAN } else { x };
    Elements {
        semi_major_axis_m: a,
        eccentricity: e,
        inclination_rad: inc,
        raan_rad: plane(raan),
        argument_of_perigee_rad: plane(argp),
        true_anomaly_rad: plane(nu),
        apoapsis_radius_m: ra,
        periapsis_radius_m: rp,
        energy_jpkg: energy,
    }
}

/// Where the two-body (vacuum, non-rotating-gravity) path from `(r, v)`
/// first comes down to the surface, `surface_radius(direction)` from the
/// centre: the inertial impact position and the time of flight to it. `None`
/// if it never comes down (the periapsis is above the surface, or the path
/// is unbound). A state already below the surface impacts at once.
pub fn impact(
    r: &Vector3<f64>,
    v: &Vector3<f64>,
    mu: f64,
    surface_radius: impl Fn(&Vector3<f64>) -> f64,
) -> Option<(Vector3<f64>, f64)> {
    use std::f64::consts::TAU;
    let rn = r.norm();
    if rn.is_nan() || rn <= 0.0 {
        return None;
    }
    if rn <= surface_radius(r) {
        return Some((*r, 0.0));
    }
    let h = r.cross(v);
    let hn = h.norm();
    if is_radial(rn, hn, v) {
        return radial_impact(r, v, mu, surface_radius(r));
    }
    let e_vec = v.cross(&h) / mu - r / rn;
    let e = e_vec.norm();
    if e.is_nan() || e >= 1.0 || hn == 0.0 || e < 1e-12 {
        return None; // unbound, radial, or circular above the surface
    }
    let p = hn * hn / mu;
    let r_hat = r / rn;
    let s_hat = h.cross(r) / (hn * rn); // in-plane, 90° ahead of r
    // True anomaly now, in [0, 2π).
    let nu0 = {
        let c = e_vec.dot(&r_hat) / e;
        let s = e_vec.cross(&r_hat).dot(&h) / (e * hn);
        s.atan2(c).rem_euclid(TAU)
    };
    let mut radius = surface_radius(r);
    let mut nu_i = f64::NAN;
    let mut pos = *r;
    for _ in 0..6 {
        let c = (p / radius - 1.0) / e;
        if c > 1.0 {
            return None; // periapsis above this radius: it never comes down
        }
        if c < -1.0 {
            return Some((*r, 0.0)); // apoapsis below it: the whole orbit is
        }
        // The descending crossing, true anomaly in [π, 2π).
        nu_i = TAU - c.acos();
        if nu_i < nu0 {
            return Some((*r, 0.0)); // below the surface already (descending)
        }
        let dnu = nu_i - nu0;
        let ri = p / (1.0 + e * nu_i.cos());
        pos = (r_hat * dnu.cos() + s_hat * dnu.sin()) * ri;
        let next = surface_radius(&pos);
        let converged = (next - radius).abs() <= 1e-9 * radius;
        radius = next;
        if converged {
            break;
        }
    }
    let a = p / (1.0 - e * e);
    let n = (mu / (a * a * a)).sqrt();
    let mean = |nu: f64| {
        let ecc =
            2.0 * ((1.0 - e).sqrt() * (0.5 * nu).sin()).atan2((1.0 + e).sqrt() * (0.5 * nu).cos());
        let ecc = ecc.rem_euclid(TAU);
        ecc - e * ecc.sin()
    };
    let tof = (mean(nu_i) - mean(nu0)) / n;
    Some((pos, tof.max(0.0)))
}

/// [`impact`] of a radial path from `r` (above the surface radius `big_r`
/// along it): a bound one comes straight back down. On the radial ellipse
/// r = a(1 − cos E), t = √(a³/μ)(E − sin E), E from 0 to 2π.
fn radial_impact(
    r: &Vector3<f64>,
    v: &Vector3<f64>,
    mu: f64,
    big_r: f64,
) -> Option<(Vector3<f64>, f64)> {
    use std::f64::consts::TAU;
    let rn = r.norm();
    let energy = 0.5 * v.norm_squared() - mu / rn;
    if energy.is_nan() || energy >= 0.0 {
        return None; // it escapes
    }
    let a = -mu / (2.0 * energy);
    if big_r >= 2.0 * a {
        return Some((*r, 0.0)); // its apoapsis is below the surface
    }
    let ecc = |x: f64| (1.0 - x / a).clamp(-1.0, 1.0).acos();
    let e0 = if v.dot(r) >= 0.0 {
        ecc(rn)
    } else {
        TAU - ecc(rn)
    };
    let e_i = TAU - ecc(big_r);
    let t = |e: f64| (a * a * a / mu).sqrt() * (e - e.sin());
    Some((r * (big_r / rn), (t(e_i) - t(e0)).max(0.0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn impact_of_a_ballistic_arc_is_where_and_when_it_lands() {
        // A ballistic arc launched from the surface at 45°: the impact point
        // and time agree with a step-by-step RK4 integration to the surface.
        let mu: f64 = 3.986004418e14;
        let big_r = 6.378e6;
        let (speed, gamma) = (3000.0, 45f64.to_radians());
        let r0 = Vector3::new(big_r + 1.0, 0.0, 0.0);
        let v0 = Vector3::new(speed * gamma.sin(), speed * gamma.cos(), 0.0);
        let (pos, tof) = impact(&r0, &v0, mu, |_| big_r).unwrap();
        assert!((pos.norm() - big_r).abs() < 1e-6);
        // Integrate with small RK4 steps to the same radius.
        let acc = |r: &Vector3<f64>| -r * (mu / r.norm().powi(3));
        let (mut r, mut v, mut t, dt) = (r0, v0, 0.0, 0.01);
        while !(r.norm() < big_r && v.dot(&r) < 0.0) {
            let (k1r, k1v) = (v, acc(&r));
            let (k2r, k2v) = (v + k1v * (dt / 2.0), acc(&(r + k1r * (dt / 2.0))));
            let (k3r, k3v) = (v + k2v * (dt / 2.0), acc(&(r + k2r * (dt / 2.0))));
            let (k4r, k4v) = (v + k3v * dt, acc(&(r + k3r * dt)));
            r += (k1r + k2r * 2.0 + k3r * 2.0 + k4r) * (dt / 6.0);
            v += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (dt / 6.0);
            t += dt;
        }
        assert!((t - tof).abs() < 0.02, "{t} vs {tof}");
        assert!((r - pos).norm() < 50.0, "{}", (r - pos).norm());
        // Downrange (+y), not behind the start.
        assert!(pos.y > 0.0);
        // In orbit above the surface: no impact; below it: at once.
        let vc = (mu / (big_r + 3e5)).sqrt();
        assert!(
            impact(
                &Vector3::new(big_r + 3e5, 0.0, 0.0),
                &Vector3::new(0.0, vc, 0.0),
                mu,
                |_| big_r
            )
            .is_none()
        );
        let below = Vector3::new(big_r - 10.0, 0.0, 0.0);
        assert_eq!(impact(&below, &v0, mu, |_| big_r), Some((below, 0.0)));
    }

    #[test]
    fn a_radial_path_has_apsides_and_an_impact_but_no_plane() {
        // Straight up at 2 km/s from 6,400 km: energy fixes a; the rise and
        // fall take what an RK4 integration of the radial motion takes.
        let mu: f64 = 3.986004418e14;
        let (r0, v0) = (6.4e6, 2000.0);
        let r = Vector3::new(0.6, 0.0, 0.8) * r0;
        let v = Vector3::new(0.6, 0.0, 0.8) * v0;
        let el = elements(&r, &v, mu);
        let a = -mu / (2.0 * (0.5 * v0 * v0 - mu / r0));
        assert!((el.semi_major_axis_m - a).abs() < 1e-6 * a);
        assert!((el.eccentricity - 1.0).abs() < 1e-9);
        assert!((el.apoapsis_radius_m - 2.0 * a).abs() < 1e-6 * a);
        // Whichever side of 1 the rounding puts e (a state further up).
        for k in 1..200 {
            let up = Vector3::new(0.6, 0.0, 0.8) * (r0 + 997.0 * k as f64);
            let el = elements(&up, &(v * (1.0 - 1e-4 * k as f64)), mu);
            let a = el.semi_major_axis_m;
            assert!(
                (el.apoapsis_radius_m - 2.0 * a).abs() < 1e-6 * a,
                "{k}: {el:?}"
            );
        }
        assert!(el.periapsis_radius_m.abs() < 1.0);
        for x in [
            el.inclination_rad,
            el.raan_rad,
            el.argument_of_perigee_rad,
            el.true_anomaly_rad,
        ] {
            assert!(x.is_nan());
        }
        // (The surface a metre below the start.)
        let (pos, tof) = impact(&r, &v, mu, |_| r0 - 1.0).unwrap();
        assert!((pos - r * ((r0 - 1.0) / r0)).norm() < 1e-6);
        let (mut x, mut u, mut t, dt) = (r0, v0, 0.0, 0.01);
        while !(x < r0 - 1.0 && u < 0.0) {
            let f = |x: f64| -mu / (x * x);
            let (k1x, k1u) = (u, f(x));
            let (k2x, k2u) = (u + 0.5 * dt * k1u, f(x + 0.5 * dt * k1x));
            let (k3x, k3u) = (u + 0.5 * dt * k2u, f(x + 0.5 * dt * k2x));
            let (k4x, k4u) = (u + dt * k3u, f(x + dt * k3x));
            x += dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
            u += dt / 6.0 * (k1u + 2.0 * k2u + 2.0 * k3u + k4u);
            t += dt;
        }
        assert!((t - tof).abs() < 0.02, "{t} vs {tof}");
        // Fast enough to escape: no impact.
        assert!(impact(&r, &(v * 6.0), mu, |_| r0 - 1.0).is_none());
    }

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

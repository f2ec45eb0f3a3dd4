//! Planet model: shape (oblate spheroid), rotation and gravity (point mass plus
//! zonal harmonics J2..J4, or uniform gravity for analytic checks).

use nalgebra::Vector3;

/// How gravitational acceleration is computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Gravity {
    /// Point mass plus the zonal harmonics J2, J3, J4 (zero terms cost nothing).
    Zonal,
    /// Uniform magnitude toward the planet centre (analytic checks only).
    Uniform {
        /// Acceleration, towards the planet centre.
        g_mps2: f64,
    },
}

/// Immutable planet description, SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct Planet {
    /// Equatorial radius.
    pub equatorial_radius_m: f64,
    /// Polar radius (equal to the equatorial one for a sphere).
    pub polar_radius_m: f64,
    /// Gravitational parameter.
    pub mu_m3ps2: f64,
    /// Zonal harmonic J2.
    pub j2: f64,
    /// Zonal harmonic J3.
    pub j3: f64,
    /// Zonal harmonic J4.
    pub j4: f64,
    /// Rotation rate about the polar axis.
    pub rotation_rate_radps: f64,
    /// The gravity model.
    pub gravity: Gravity,
}

/// 1 ft in metres.
pub const FT_M: f64 = 0.3048;

impl Planet {
    /// The spherical Earth of the POST sample case: R = 20,925,741 ft,
    /// μ = 1.4076539e16 ft³/s², ω = 7.29211e-5 rad/s.
    pub fn spherical() -> Self {
        let r = 20_925_741.0 * FT_M;
        Planet {
            equatorial_radius_m: r,
            polar_radius_m: r,
            mu_m3ps2: 1.407_653_9e16 * FT_M * FT_M * FT_M,
            j2: 0.0,
            j3: 0.0,
            j4: 0.0,
            rotation_rate_radps: 7.292_11e-5,
            gravity: Gravity::Zonal,
        }
    }

    /// POST's Fisher 1960 Earth: oblate, J2 only.
    pub fn fisher_1960() -> Self {
        Planet {
            equatorial_radius_m: 20_925_741.0 * FT_M,
            polar_radius_m: 20_855_590.0 * FT_M,
            mu_m3ps2: 1.407_653_9e16 * FT_M * FT_M * FT_M,
            j2: 1.082_3e-3,
            j3: 0.0,
            j4: 0.0,
            rotation_rate_radps: 7.292_11e-5,
            gravity: Gravity::Zonal,
        }
    }

    /// POST's Smithsonian Earth: oblate, J2..J4.
    pub fn smithsonian() -> Self {
        Planet {
            equatorial_radius_m: 6_378_165.856_8,
            polar_radius_m: 6_356_783.832,
            mu_m3ps2: 3.986_012e14,
            j2: 1.082_639e-3,
            j3: -2.565e-6,
            j4: -1.608e-6,
            rotation_rate_radps: 7.292_11e-5,
            gravity: Gravity::Zonal,
        }
    }

    /// Mean of equatorial and polar radius (POST's R_A, used for geopotential altitude).
    pub fn mean_radius_m(&self) -> f64 {
        0.5 * (self.equatorial_radius_m + self.polar_radius_m)
    }

    /// Flattening f = (a − b)/a.
    pub fn flattening(&self) -> f64 {
        (self.equatorial_radius_m - self.polar_radius_m) / self.equatorial_radius_m
    }

    /// Angular velocity vector (about inertial z), rad/s.
    pub fn omega(&self) -> Vector3<f64> {
        Vector3::new(0.0, 0.0, self.rotation_rate_radps)
    }

    /// Gravitational acceleration at inertial position `r_m` (z along the spin axis).
    pub fn gravity(&self, r_m: &Vector3<f64>) -> Vector3<f64> {
        let r2 = r_m.norm_squared();
        let r = r2.sqrt();
        match self.gravity {
            Gravity::Uniform { g_mps2 } => -r_m * (g_mps2 / r),
            Gravity::Zonal => {
                let (x, y, z) = (r_m.x, r_m.y, r_m.z);
                let mu_r3 = self.mu_m3ps2 / (r2 * r);
                let s = z / r;
                let s2 = s * s;
                let q = self.equatorial_radius_m / r;
                let q2 = q * q;
                // Multipliers of x (and y) and of z in a = −μ/r³ (kx·x, kx·y, kz·z) + extra_z.
                let mut kx = 1.0;
                let mut kz = 1.0;
                let mut extra_z = 0.0;
                if self.j2 != 0.0 {
                    let c = 1.5 * self.j2 * q2;
                    kx -= c * (5.0 * s2 - 1.0);
                    kz -= c * (5.0 * s2 - 3.0);
                }
                if self.j3 != 0.0 {
                    let c = 2.5 * self.j3 * q2 * q;
                    kx += c * (3.0 * s - 7.0 * s2 * s);
                    // a_z = −μ/r² · (5/2) J3 q³ (6s² − 7s⁴ − 3/5)
                    extra_z -= self.mu_m3ps2 / r2 * c * (6.0 * s2 - 7.0 * s2 * s2 - 0.6);
                }
                if self.j4 != 0.0 {
                    let c = 15.0 / 8.0 * self.j4 * q2 * q2;
                    kx -= c * (1.0 - 14.0 * s2 + 21.0 * s2 * s2);
                    kz -= c * (5.0 - 70.0 / 3.0 * s2 + 21.0 * s2 * s2);
                }
                Vector3::new(-mu_r3 * kx * x, -mu_r3 * kx * y, -mu_r3 * kz * z + extra_z)
            }
        }
    }

    /// Gravitational potential (positive, U = μ/r(1 − Σ Jn (R/r)^n Pn)), for tests and energy checks.
    pub fn potential(&self, r_m: &Vector3<f64>) -> f64 {
        let r = r_m.norm();
        match self.gravity {
            Gravity::Uniform { g_mps2 } => -g_mps2 * r,
            Gravity::Zonal => {
                let s = r_m.z / r;
                let q = self.equatorial_radius_m / r;
                let p2 = 0.5 * (3.0 * s * s - 1.0);
                let p3 = 0.5 * (5.0 * s * s * s - 3.0 * s);
                let p4 = (35.0 * s.powi(4) - 30.0 * s * s + 3.0) / 8.0;
                self.mu_m3ps2 / r
                    * (1.0
                        - self.j2 * q * q * p2
                        - self.j3 * q.powi(3) * p3
                        - self.j4 * q.powi(4) * p4)
            }
        }
    }

    /// Height above the spheroid (m) of a planet-fixed position (as
    /// [`Planet::geodetic`], without the latitude on a sphere).
    #[inline]
    pub fn altitude(&self, p_m: &Vector3<f64>) -> f64 {
        if self.equatorial_radius_m == self.polar_radius_m {
            p_m.norm() - self.equatorial_radius_m
        } else {
            self.heikkinen(p_m).0
        }
    }

    /// Geodetic latitude (rad) and height above the spheroid (m) of a planet-fixed
    /// position. Closed form (Heikkinen 1982), exact to rounding and smooth.
    pub fn geodetic(&self, p_m: &Vector3<f64>) -> (f64, f64) {
        let a = self.equatorial_radius_m;
        let b = self.polar_radius_m;
        let rho = (p_m.x * p_m.x + p_m.y * p_m.y).sqrt();
        let z = p_m.z;
        if a == b {
            let r = (rho * rho + z * z).sqrt();
            return (z.atan2(rho), r - a);
        }
        let (h, (sin_like, cos_like)) = self.heikkinen(p_m);
        (sin_like.atan2(cos_like), h)
    }

    /// Height above the spheroid and (y, x) whose `atan2` is the geodetic
    /// latitude, of a planet-fixed position (oblate planet).
    fn heikkinen(&self, p_m: &Vector3<f64>) -> (f64, (f64, f64)) {
        let a = self.equatorial_radius_m;
        let b = self.polar_radius_m;
        let rho = (p_m.x * p_m.x + p_m.y * p_m.y).sqrt();
        let z = p_m.z;
        let e2 = 1.0 - (b * b) / (a * a);
        let ep2 = (a * a) / (b * b) - 1.0;
        if rho < 1e-9 * a {
            // On the axis.
            return (z.abs() - b, (z.signum(), 0.0));
        }
        let f = 54.0 * b * b * z * z;
        let g = rho * rho + (1.0 - e2) * z * z - e2 * (a * a - b * b);
        let c = e2 * e2 * f * rho * rho / (g * g * g);
        let s = (1.0 + c + (c * c + 2.0 * c).sqrt()).cbrt();
        let k = s + 1.0 + 1.0 / s;
        let pp = f / (3.0 * k * k * g * g);
        let q = (1.0 + 2.0 * e2 * e2 * pp).sqrt();
        let r0 = -(pp * e2 * rho) / (1.0 + q)
            + (0.5 * a * a * (1.0 + 1.0 / q)
                - pp * (1.0 - e2) * z * z / (q * (1.0 + q))
                - 0.5 * pp * rho * rho)
                .max(0.0)
                .sqrt();
        let t = rho - e2 * r0;
        let u = (t * t + z * z).sqrt();
        let v = (t * t + (1.0 - e2) * z * z).sqrt();
        let z0 = b * b * z / (a * v);
        let h = u * (1.0 - b * b / (a * v));
        (h, (z + ep2 * z0, rho))
    }

    /// Planet-fixed position of a geodetic latitude/longitude (rad) and height (m).
    pub fn geodetic_to_fixed(&self, lat_rad: f64, lon_rad: f64, h_m: f64) -> Vector3<f64> {
        let a = self.equatorial_radius_m;
        let e2 = self.flattening() * (2.0 - self.flattening());
        let (sl, cl) = lat_rad.sin_cos();
        let n = a / (1.0 - e2 * sl * sl).sqrt();
        Vector3::new(
            (n + h_m) * cl * lon_rad.cos(),
            (n + h_m) * cl * lon_rad.sin(),
            (n * (1.0 - e2) + h_m) * sl,
        )
    }

    /// Unit vectors (north, east, up) of the local geodetic frame at latitude/longitude (rad).
    pub fn ned_axes(lat_rad: f64, lon_rad: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let (sl, cl) = lat_rad.sin_cos();
        let (so, co) = lon_rad.sin_cos();
        let up = Vector3::new(cl * co, cl * so, sl);
        let east = Vector3::new(-so, co, 0.0);
        let north = Vector3::new(-sl * co, -sl * so, cl);
        (north, east, up)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gravity_is_gradient_of_potential() {
        let p = Planet::smithsonian();
        let r = Vector3::new(4.1e6, -3.3e6, 3.9e6);
        let g = p.gravity(&r);
        let h = 1.0;
        for i in 0..3 {
            let mut rp = r;
            let mut rm = r;
            rp[i] += h;
            rm[i] -= h;
            let d = (p.potential(&rp) - p.potential(&rm)) / (2.0 * h);
            assert!(
                (d - g[i]).abs() < 1e-7 * g.norm(),
                "component {i}: {d} vs {}",
                g[i]
            );
        }
    }

    #[test]
    fn geodetic_round_trip() {
        let p = Planet::smithsonian();
        for &(lat_deg, h) in &[
            (0.0, 0.0),
            (28.5, 92_000.0),
            (-62.0, 400e3),
            (89.9, 10.0),
            (45.0, -300.0),
        ] {
            let lat: f64 = f64::to_radians(lat_deg);
            let fixed = p.geodetic_to_fixed(lat, 1.1, h);
            let (lat2, h2) = p.geodetic(&fixed);
            assert!((lat2 - lat).abs() < 1e-12, "{lat_deg}");
            assert!((h2 - h).abs() < 1e-6, "{lat_deg}: {h2} vs {h}");
        }
    }

    #[test]
    fn altitude_is_the_geodetic_height() {
        for p in [Planet::spherical(), Planet::fisher_1960()] {
            for &(lat_deg, h) in &[(0.0, 10.0), (28.5, 92_600.0), (-63.0, 400e3)] {
                let r = p.geodetic_to_fixed(f64::to_radians(lat_deg), 1.3, h);
                let (_, h_geodetic) = p.geodetic(&r);
                assert!((p.altitude(&r) - h).abs() < 1e-6, "{lat_deg} {h}");
                assert!((p.altitude(&r) - h_geodetic).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn spherical_matches_post_constants() {
        let p = Planet::spherical();
        assert!((p.mu_m3ps2 - 3.986_031_954e14).abs() < 1e6);
        assert!((p.equatorial_radius_m - 6_378_165.856_8).abs() < 1e-6);
    }
}

//! Propulsion: engines with pressure-corrected thrust, the vehicle (stage) that
//! carries them, and the maximum-sensed-acceleration autothrottle.

use nalgebra::Vector3;

use super::aero::Coefficients;
use super::atmosphere::G0_MPS2;

/// One engine, fixed in the body frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Engine {
    /// Vacuum thrust at full throttle.
    pub thrust_vac_n: f64,
    /// Vacuum specific impulse.
    pub isp_vac_s: f64,
    /// Nozzle exit area (thrust loses exit area × ambient pressure).
    pub exit_area_m2: f64,
    /// Pitch incidence of the thrust line in the body frame.
    pub incidence_pitch_rad: f64,
    /// Yaw incidence of the thrust line in the body frame.
    pub incidence_yaw_rad: f64,
}

impl Engine {
    /// Thrust direction in body axes: (cos ip cos iy, sin iy, cos iy sin ip).
    pub fn direction_body(&self) -> Vector3<f64> {
        let (sp, cp) = self.incidence_pitch_rad.sin_cos();
        let (sy, cy) = self.incidence_yaw_rad.sin_cos();
        Vector3::new(cp * cy, sy, cy * sp)
    }

    /// Mass flow at full throttle, kg/s.
    pub fn mass_flow_kgps(&self) -> f64 {
        self.thrust_vac_n / (self.isp_vac_s * G0_MPS2)
    }
}

/// A vehicle configuration (one stage stack): masses, reference area, engines, aerodynamics.
#[derive(Clone, Debug, PartialEq)]
pub struct Vehicle {
    /// Name the phases refer to.
    pub name: String,
    /// Everything but the propellant (payload included).
    pub structure_mass_kg: f64,
    /// Propellant loaded when the vehicle is switched to.
    pub propellant_mass_kg: f64,
    /// Reference area of the aerodynamic coefficients.
    pub reference_area_m2: f64,
    /// Nose radius for the stagnation-point heat flux (None: not reported).
    pub nose_radius_m: Option<f64>,
    /// Engines, all burning together.
    pub engines: Vec<Engine>,
    /// Aerodynamic coefficients.
    pub aero: Coefficients,
}

/// Engine data pre-summed for the integration loop.
#[derive(Clone, Debug, PartialEq)]
pub struct PropulsionSet {
    /// Per engine: vacuum thrust vector (N) and exit-area vector (m²) in body axes.
    engines: Vec<(Vector3<f64>, Vector3<f64>, f64, f64)>,
    vac_body_n: Vector3<f64>,
    exit_body_m2: Vector3<f64>,
    mass_flow_full_kgps: f64,
    vac_total_n: f64,
}

/// Thrust at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ThrustState {
    /// Throttle setting used (after the autothrottle).
    pub throttle: f64,
    /// Thrust in body axes.
    pub thrust_body_n: Vector3<f64>,
    /// Propellant mass flow (positive when burning).
    pub mass_flow_kgps: f64,
}

impl PropulsionSet {
    /// Pre-sums the engines of a vehicle.
    pub fn new(engines: &[Engine]) -> Self {
        Self::of(engines.iter())
    }

    /// [`PropulsionSet::new`] of engines picked from a list.
    pub fn of<'a>(engines: impl ExactSizeIterator<Item = &'a Engine>) -> Self {
        let mut set = PropulsionSet {
            engines: Vec::with_capacity(engines.len()),
            vac_body_n: Vector3::zeros(),
            exit_body_m2: Vector3::zeros(),
            mass_flow_full_kgps: 0.0,
            vac_total_n: 0.0,
        };
        for e in engines {
            let d = e.direction_body();
            set.engines.push((
                d * e.thrust_vac_n,
                d * e.exit_area_m2,
                e.thrust_vac_n,
                e.exit_area_m2,
            ));
            set.vac_body_n += d * e.thrust_vac_n;
            set.exit_body_m2 += d * e.exit_area_m2;
            set.mass_flow_full_kgps += e.mass_flow_kgps();
            set.vac_total_n += e.thrust_vac_n;
        }
        set
    }

    /// Σ vacuum thrust over the engines, body axes (N).
    pub fn vac_body_n(&self) -> Vector3<f64> {
        self.vac_body_n
    }

    /// Σ exit area along each thrust line, body axes (m²).
    pub fn exit_body_m2(&self) -> Vector3<f64> {
        self.exit_body_m2
    }

    /// Σ vacuum thrust magnitudes (N): what the rocket equation's Δv counts.
    pub fn vac_total_n(&self) -> f64 {
        self.vac_total_n
    }

    /// Propellant mass flow at full throttle (kg/s).
    pub fn mass_flow_full_kgps(&self) -> f64 {
        self.mass_flow_full_kgps
    }

    /// True when there is at least one engine.
    pub fn has_engines(&self) -> bool {
        !self.engines.is_empty()
    }

    /// Thrust at throttle `eta` and ambient pressure; an engine whose back-pressure
    /// loss exceeds its thrust gives none (never negative thrust).
    #[inline]
    pub fn thrust(&self, eta: f64, pressure_pa: f64) -> ThrustState {
        if eta <= 0.0 || self.engines.is_empty() {
            return ThrustState::default();
        }
        let all_positive = self
            .engines
            .iter()
            .all(|&(_, _, t, a)| eta * t > a * pressure_pa);
        let thrust_body_n = if all_positive {
            self.vac_body_n * eta - self.exit_body_m2 * pressure_pa
        } else {
            let mut sum = Vector3::zeros();
            for &(vac, exit, t, a) in &self.engines {
                if eta * t > a * pressure_pa {
                    sum += vac * eta - exit * pressure_pa;
                }
            }
            sum
        };
        ThrustState {
            throttle: eta,
            thrust_body_n,
            mass_flow_kgps: eta * self.mass_flow_full_kgps,
        }
    }

    /// Sensed acceleration is η·a + b: a = Σ T_vac û / m, b = (F_aero − p Σ A_e û) / m.
    #[inline]
    fn limit_terms(
        &self,
        aero_body_n: &Vector3<f64>,
        pressure_pa: f64,
        mass_kg: f64,
    ) -> (Vector3<f64>, Vector3<f64>) {
        (
            self.vac_body_n / mass_kg,
            (aero_body_n - self.exit_body_m2 * pressure_pa) / mass_kg,
        )
    }

    /// |thrust + aero|/m − a_max at throttle `eta`: positive when the limit is exceeded.
    #[inline]
    pub fn excess(
        &self,
        eta: f64,
        a_max_mps2: f64,
        aero_body_n: &Vector3<f64>,
        pressure_pa: f64,
        mass_kg: f64,
    ) -> f64 {
        let (a, b) = self.limit_terms(aero_body_n, pressure_pa, mass_kg);
        (a * eta + b).norm() - a_max_mps2
    }

    /// The throttle that puts |thrust + aero|/m exactly at `a_max` (the larger
    /// root; not clamped above, at least 0). Where no throttle meets the limit
    /// (the aerodynamic force alone exceeds it), the one that comes closest:
    /// the minimum of |η·a + b|, the roots' meeting point, so the throttle is
    /// continuous as the roots disappear.
    #[inline]
    pub fn throttle_at_limit(
        &self,
        a_max_mps2: f64,
        aero_body_n: &Vector3<f64>,
        pressure_pa: f64,
        mass_kg: f64,
    ) -> f64 {
        let (a, b) = self.limit_terms(aero_body_n, pressure_pa, mass_kg);
        let aa = a.norm_squared();
        if aa == 0.0 {
            return 0.0;
        }
        let ab = a.dot(&b);
        let disc = ab * ab - aa * (b.norm_squared() - a_max_mps2 * a_max_mps2);
        if disc < 0.0 {
            (-ab / aa).max(0.0)
        } else {
            ((-ab + disc.sqrt()) / aa).max(0.0)
        }
    }

    /// Switching function of the autothrottle while it is off: positive where
    /// the limit binds, i.e. `eta_max` exceeds it and `throttle_at_limit`
    /// lies below `eta_max` (there `limited_throttle` throttles down). Where
    /// `eta_max` exceeds the limit but only a larger throttle would meet it
    /// (aerodynamic force beyond the limit, opposed by the thrust), the limit
    /// does not bind: `limited_throttle` gives `eta_max` and this is negative.
    /// Without that case the autothrottle would switch on and off forever.
    #[inline]
    pub fn onset(
        &self,
        eta_max: f64,
        a_max_mps2: f64,
        aero_body_n: &Vector3<f64>,
        pressure_pa: f64,
        mass_kg: f64,
    ) -> f64 {
        let ex = self.excess(eta_max, a_max_mps2, aero_body_n, pressure_pa, mass_kg);
        if ex <= 0.0 {
            return ex;
        }
        let eta = self.throttle_at_limit(a_max_mps2, aero_body_n, pressure_pa, mass_kg);
        if eta < eta_max { ex } else { eta_max - eta }
    }

    /// Largest throttle in [0, `eta_max`] that keeps |thrust + aero|/m ≤ `a_max`.
    /// Solves |η·a + b| = a_max with a = Σ T_vac û / m and b = (F_aero − p Σ A_e û)/m.
    #[inline]
    pub fn limited_throttle(
        &self,
        eta_max: f64,
        a_max_mps2: f64,
        aero_body_n: &Vector3<f64>,
        pressure_pa: f64,
        mass_kg: f64,
    ) -> f64 {
        if self.excess(eta_max, a_max_mps2, aero_body_n, pressure_pa, mass_kg) <= 0.0 {
            return eta_max;
        }
        self.throttle_at_limit(a_max_mps2, aero_body_n, pressure_pa, mass_kg)
            .clamp(0.0, eta_max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn engine() -> Engine {
        Engine {
            thrust_vac_n: 1.0e6,
            isp_vac_s: 300.0,
            exit_area_m2: 1.0,
            incidence_pitch_rad: 0.0,
            incidence_yaw_rad: 0.0,
        }
    }

    #[test]
    fn thrust_is_pressure_corrected_and_never_negative() {
        let s = PropulsionSet::new(&[engine()]);
        let t = s.thrust(1.0, 1.0e5);
        assert!((t.thrust_body_n.x - 9.0e5).abs() < 1e-6);
        assert!((t.mass_flow_kgps - 1.0e6 / (300.0 * G0_MPS2)).abs() < 1e-9);
        let t = s.thrust(0.05, 1.0e5);
        assert_eq!(t.thrust_body_n.x, 0.0);
    }

    #[test]
    fn autothrottle_does_not_bind_when_only_more_thrust_would_meet_the_limit() {
        // 10 m/s² of thrust per unit throttle against 49.42 m/s² of drag: at
        // full throttle the deceleration (39.4) exceeds the 29.42 limit, and
        // only η = 7.884 would bring it back (thrust lowers it).
        let s = PropulsionSet::new(&[engine()]);
        let m = 1.0e5;
        let a_max = 29.42;
        let drag = Vector3::new(-(a_max + 20.0) * m, 0.0, 0.0);
        assert!(s.excess(1.0, a_max, &drag, 0.0, m) > 0.0);
        let eta = s.throttle_at_limit(a_max, &drag, 0.0, m);
        assert!((eta - 7.884).abs() < 1e-9, "{eta}");
        assert_eq!(s.limited_throttle(1.0, a_max, &drag, 0.0, m), 1.0);
        assert!((s.onset(1.0, a_max, &drag, 0.0, m) - (1.0 - eta)).abs() < 1e-12);
        // A side force alone beyond the limit: no throttle meets it, and the
        // throttle is the one that comes closest (the roots' meeting point).
        let side = |ax: f64| Vector3::new(ax * m, 0.0, -40.0 * m);
        assert_eq!(s.throttle_at_limit(a_max, &side(-20.0), 0.0, m), 2.0);
        assert_eq!(s.limited_throttle(1.0, a_max, &side(-20.0), 0.0, m), 1.0);
        assert_eq!(s.throttle_at_limit(a_max, &side(20.0), 0.0, m), 0.0);
        // The ordinary onset is the excess itself.
        let light = Vector3::new(-0.1 * m, 0.0, 0.0);
        let heavy = 0.3 * m;
        assert_eq!(
            s.onset(1.0, 3.0, &light, 0.0, heavy),
            s.excess(1.0, 3.0, &light, 0.0, heavy)
        );
        assert!(s.onset(1.0, 3.0, &light, 0.0, heavy) > 0.0);
    }

    #[test]
    fn autothrottle_hits_the_limit() {
        let s = PropulsionSet::new(&[engine()]);
        let aero = Vector3::new(-2.0e4, 0.0, -5.0e3);
        let m = 2.0e4;
        let eta = s.limited_throttle(1.0, 30.0, &aero, 10.0, m);
        let th = s.thrust(eta, 10.0);
        let sensed = (th.thrust_body_n + aero) / m;
        assert!(eta < 1.0 && eta > 0.0);
        assert!((sensed.norm() - 30.0).abs() < 1e-9, "{}", sensed.norm());
    }
}

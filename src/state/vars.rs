//! The catalogue of state variables: one name per output, usable for steering,
//! tables, events, constraints and the trajectory output. Keys carry their unit
//! (`altitude_m`, `alpha_deg`); values inside the simulator are SI and radians,
//! and `display_scale` converts to the key's unit.

/// When in a derivative evaluation a variable becomes known. Steering may use
/// `State` variables only, aerodynamic tables `State` and `Attitude`, events
/// and outputs everything. Checked when a problem is built.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    /// From time, position, velocity and mass alone (incl. atmosphere, orbit).
    State,
    /// Needs the attitude (steering) of the current instant.
    Attitude,
    /// Needs forces (aerodynamics, thrust, throttle).
    Force,
}

const DEG: f64 = 180.0 / std::f64::consts::PI;

macro_rules! catalogue {
    ($( $v:ident => $key:literal, $level:ident, $scale:expr, $doc:literal; )*) => {
        /// A named state variable.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum Var { $( #[doc = $doc] $v ),* }

        impl Var {
            /// Every variable, in output order.
            pub const ALL: &'static [Var] = &[$(Var::$v),*];

            /// The key used in problem files and outputs (unit suffix included).
            pub fn key(self) -> &'static str { match self { $(Var::$v => $key),* } }

            /// When the value becomes known in a derivative evaluation.
            pub fn level(self) -> Level { match self { $(Var::$v => Level::$level),* } }

            /// Factor from the SI value to the key's unit (180/π for `_deg`, else 1).
            pub fn display_scale(self) -> f64 { match self { $(Var::$v => $scale),* } }

            /// One-line description.
            pub fn description(self) -> &'static str { match self { $(Var::$v => $doc),* } }
        }
    };
}

catalogue! {
    Time => "time_s", State, 1.0, "time since launch";
    TimeSincePhase => "time_since_phase_s", State, 1.0, "time since the current phase began";
    PositionInertialX => "position_inertial_x_m", State, 1.0, "inertial position, x (Greenwich at t = 0)";
    PositionInertialY => "position_inertial_y_m", State, 1.0, "inertial position, y";
    PositionInertialZ => "position_inertial_z_m", State, 1.0, "inertial position, z (north pole)";
    Radius => "radius_m", State, 1.0, "distance from the planet centre";
    VelocityInertialX => "velocity_inertial_x_mps", State, 1.0, "inertial velocity, x";
    VelocityInertialY => "velocity_inertial_y_mps", State, 1.0, "inertial velocity, y";
    VelocityInertialZ => "velocity_inertial_z_mps", State, 1.0, "inertial velocity, z";
    VelocityInertialNorm => "velocity_inertial_norm_mps", State, 1.0, "inertial speed";
    PositionPlanetX => "position_planet_x_m", State, 1.0, "planet-fixed position, x";
    PositionPlanetY => "position_planet_y_m", State, 1.0, "planet-fixed position, y";
    PositionPlanetZ => "position_planet_z_m", State, 1.0, "planet-fixed position, z";
    VelocityPlanetX => "velocity_planet_x_mps", State, 1.0, "planet-relative velocity in planet-fixed axes, x";
    VelocityPlanetY => "velocity_planet_y_mps", State, 1.0, "planet-relative velocity in planet-fixed axes, y";
    VelocityPlanetZ => "velocity_planet_z_mps", State, 1.0, "planet-relative velocity in planet-fixed axes, z";
    VelocityPlanetNorm => "velocity_planet_norm_mps", State, 1.0, "planet-relative speed";
    VelocityAtmosphereX => "velocity_atmosphere_x_mps", State, 1.0, "velocity relative to the air (wind included), inertial axes, x";
    VelocityAtmosphereY => "velocity_atmosphere_y_mps", State, 1.0, "velocity relative to the air, inertial axes, y";
    VelocityAtmosphereZ => "velocity_atmosphere_z_mps", State, 1.0, "velocity relative to the air, inertial axes, z";
    VelocityAtmosphereNorm => "velocity_atmosphere_norm_mps", State, 1.0, "airspeed";
    Altitude => "altitude_m", State, 1.0, "geodetic altitude above the spheroid";
    GeopotentialAltitude => "geopotential_altitude_m", State, 1.0, "geopotential altitude R_A·h/(R_A + h)";
    Latitude => "latitude_deg", State, DEG, "geodetic latitude";
    Longitude => "longitude_deg", State, DEG, "planet-fixed longitude, east positive";
    Downrange => "downrange_m", State, 1.0, "great-circle ground range from the launch site (equatorial radius)";
    FlightPathInertial => "flight_path_angle_inertial_deg", State, DEG, "inertial flight-path angle (geocentric horizon)";
    HeadingInertial => "heading_inertial_deg", State, DEG, "inertial heading (azimuth of the inertial velocity, from north)";
    FlightPathRelative => "flight_path_angle_relative_deg", State, DEG, "planet-relative flight-path angle";
    HeadingRelative => "heading_relative_deg", State, DEG, "planet-relative heading, from north";
    Mass => "mass_kg", State, 1.0, "vehicle mass";
    PropellantMass => "propellant_mass_kg", State, 1.0, "propellant remaining";
    GravityX => "gravity_x_mps2", State, 1.0, "gravitational acceleration, inertial x";
    GravityY => "gravity_y_mps2", State, 1.0, "gravitational acceleration, inertial y";
    GravityZ => "gravity_z_mps2", State, 1.0, "gravitational acceleration, inertial z";
    GravityNorm => "gravity_mps2", State, 1.0, "magnitude of the gravitational acceleration";
    Temperature => "temperature_k", State, 1.0, "atmospheric temperature";
    Pressure => "pressure_pa", State, 1.0, "atmospheric pressure";
    Density => "density_kgpm3", State, 1.0, "atmospheric density";
    SpeedOfSound => "speed_of_sound_mps", State, 1.0, "speed of sound";
    Mach => "mach", State, 1.0, "Mach number";
    DynamicPressure => "dynamic_pressure_pa", State, 1.0, "dynamic pressure ½ρV²";
    HeatFluxFreeMolecular => "free_molecular_heat_flux_wpm2", State, 1.0, "free-molecular heat flux ½ρV³ (airspeed V), the usual fairing-jettison criterion";
    HeatFluxStagnation => "stagnation_heat_flux_wpm2", State, 1.0, "stagnation-point convective heat flux, Sutton–Graves 1.7415e-4·√(ρ/r_n)·V³ (r_n the vehicle's nose_radius_m; NaN without one)";
    SemiMajorAxis => "semi_major_axis_m", State, 1.0, "osculating semi-major axis (negative if hyperbolic)";
    Eccentricity => "eccentricity", State, 1.0, "osculating eccentricity";
    Inclination => "inclination_deg", State, DEG, "osculating inclination; NaN (null) on a radial path, which has no orbit plane";
    Raan => "raan_deg", State, DEG, "right ascension of the ascending node (inertial x axis; 0 in an equatorial orbit); NaN on a radial path";
    ArgumentOfPerigee => "argument_of_perigee_deg", State, DEG, "argument of perigee (0 in a circular orbit, perigee put at the node); NaN on a radial path";
    TrueAnomaly => "true_anomaly_deg", State, DEG, "true anomaly (from the node in a circular orbit); NaN on a radial path";
    ApogeeAltitude => "apogee_altitude_m", State, 1.0, "apogee radius minus equatorial radius (2a minus the perigee radius on a radial path; infinite if unbound)";
    PerigeeAltitude => "perigee_altitude_m", State, 1.0, "perigee radius minus equatorial radius (the centre, 0 − R, on a radial path)";
    SpecificEnergy => "specific_energy_jpkg", State, 1.0, "two-body orbital energy v²/2 − μ/r";
    AngularMomentum => "angular_momentum_m2ps", State, 1.0, "specific angular momentum |r × v| (inertial)";
    CircularSpeedError => "circular_speed_error_mps", State, 1.0, "inertial speed minus the circular speed √(μ/r) at the current radius";
    ImpactLatitude => "impact_latitude_deg", State, DEG, "instantaneous impact point (vacuum two-body fall to the spheroid), geodetic latitude (a radial path falls back where it rose, in inertial space); NaN if in orbit or escaping";
    ImpactLongitude => "impact_longitude_deg", State, DEG, "instantaneous impact point, longitude";
    ImpactDownrange => "impact_downrange_m", State, 1.0, "instantaneous impact point, ground range from the launch site";
    ImpactTimeToGo => "impact_time_to_go_s", State, 1.0, "time of flight to the instantaneous impact point";
    Roll => "roll_deg", Attitude, DEG, "inertial Euler roll angle relative to the launch frame";
    Yaw => "yaw_deg", Attitude, DEG, "inertial Euler yaw angle relative to the launch frame";
    Pitch => "pitch_deg", Attitude, DEG, "inertial Euler pitch angle (0 = launch vertical, −90 = horizontal downrange)";
    AlphaDeg => "alpha_deg", Attitude, DEG, "angle of attack";
    Sideslip => "sideslip_deg", Attitude, DEG, "sideslip angle";
    Bank => "bank_deg", Attitude, DEG, "bank angle about the air-relative velocity";
    Cd => "cd", Force, 1.0, "drag coefficient";
    Cl => "cl", Force, 1.0, "lift coefficient";
    Ca => "ca", Force, 1.0, "axial-force coefficient";
    Cn => "cn", Force, 1.0, "normal-force coefficient";
    Cy => "cy", Force, 1.0, "side-force coefficient";
    AeroForceBodyX => "aero_force_body_x_n", Force, 1.0, "aerodynamic force, body x";
    AeroForceBodyY => "aero_force_body_y_n", Force, 1.0, "aerodynamic force, body y";
    AeroForceBodyZ => "aero_force_body_z_n", Force, 1.0, "aerodynamic force, body z";
    Throttle => "throttle", Force, 1.0, "throttle setting (after the autothrottle)";
    Thrust => "thrust_n", Force, 1.0, "thrust magnitude";
    ThrustBodyX => "thrust_body_x_n", Force, 1.0, "thrust, body x";
    ThrustBodyY => "thrust_body_y_n", Force, 1.0, "thrust, body y";
    ThrustBodyZ => "thrust_body_z_n", Force, 1.0, "thrust, body z";
    MassFlow => "mass_flow_kgps", Force, 1.0, "propellant mass flow (positive when burning)";
    SensedAcceleration => "sensed_acceleration_mps2", Force, 1.0, "magnitude of the sensed (thrust + aero) acceleration";
    SensedBodyX => "sensed_acceleration_body_x_mps2", Force, 1.0, "sensed acceleration, body x";
    SensedBodyY => "sensed_acceleration_body_y_mps2", Force, 1.0, "sensed acceleration, body y";
    SensedBodyZ => "sensed_acceleration_body_z_mps2", Force, 1.0, "sensed acceleration, body z";
    HeatLoadFreeMolecular => "free_molecular_heat_load_jpm2", Force, 1.0, "time integral of the free-molecular heat flux since launch";
    HeatLoad => "heat_load_jpm2", Force, 1.0, "time integral of the stagnation-point heat flux since launch (NaN once a vehicle without nose_radius_m has flown)";
    IdealDeltaV => "ideal_delta_v_mps", Force, 1.0, "∫ throttle·ΣT_vac/m dt since launch: the rocket equation's Δv";
    GravityLoss => "gravity_loss_mps", Force, 1.0, "∫ −g·v̂ dt since launch (v̂ the inertial velocity's direction)";
    DragLoss => "drag_loss_mps", Force, 1.0, "∫ −F_aero·v̂/m dt since launch";
    SteeringLoss => "steering_loss_mps", Force, 1.0, "∫ |T|/m·(1 − cos ∠(T, v)) dt since launch";
    BackPressureLoss => "back_pressure_loss_mps", Force, 1.0, "∫ (throttle·ΣT_vac − |T|)/m dt since launch: the nozzles' back pressure (and any cant between engines); ideal − all four losses = the gain in inertial speed";
}

/// Number of catalogue variables.
pub const N_VARS: usize = Var::ALL.len();

impl Var {
    /// Looks a variable up by its key.
    pub fn from_key(key: &str) -> Option<Var> {
        Var::ALL.iter().copied().find(|v| v.key() == key)
    }

    /// The unit of the key, read off its suffix (`-` for a pure number).
    pub fn unit(self) -> &'static str {
        const SUFFIXES: [(&str, &str); 15] = [
            ("_mps2", "m/s²"),
            ("_m2ps", "m²/s"),
            ("_wpm2", "W/m²"),
            ("_jpm2", "J/m²"),
            ("_mps", "m/s"),
            ("_kgpm3", "kg/m³"),
            ("_kgps", "kg/s"),
            ("_jpkg", "J/kg"),
            ("_deg", "deg"),
            ("_kg", "kg"),
            ("_pa", "Pa"),
            ("_m", "m"),
            ("_s", "s"),
            ("_n", "N"),
            ("_k", "K"),
        ];
        let key = self.key();
        SUFFIXES
            .iter()
            .find(|(s, _)| key.ends_with(s))
            .map_or("-", |(_, u)| u)
    }

    /// Position of the variable in [`Var::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// The variable the earlier rewrite's JSON format calls `name`.
    pub fn from_legacy(name: &str) -> Option<Var> {
        Some(match name {
            "time" => Var::Time,
            "time_since_event" => Var::TimeSincePhase,
            "position1" => Var::PositionInertialX,
            "position2" => Var::PositionInertialY,
            "position3" => Var::PositionInertialZ,
            "position_norm" => Var::Radius,
            "position_planet1" => Var::PositionPlanetX,
            "position_planet2" => Var::PositionPlanetY,
            "position_planet3" => Var::PositionPlanetZ,
            "altitude" => Var::Altitude,
            "altitude_geopotential" => Var::GeopotentialAltitude,
            "velocity1" => Var::VelocityInertialX,
            "velocity2" => Var::VelocityInertialY,
            "velocity3" => Var::VelocityInertialZ,
            "velocity_norm" => Var::VelocityInertialNorm,
            "velocity_planet1" => Var::VelocityPlanetX,
            "velocity_planet2" => Var::VelocityPlanetY,
            "velocity_planet3" => Var::VelocityPlanetZ,
            "velocity_planet_norm" => Var::VelocityPlanetNorm,
            "velocity_atmosphere1" => Var::VelocityAtmosphereX,
            "velocity_atmosphere2" => Var::VelocityAtmosphereY,
            "velocity_atmosphere3" => Var::VelocityAtmosphereZ,
            "velocity_atmosphere_norm" => Var::VelocityAtmosphereNorm,
            "gravity_acceleration1" => Var::GravityX,
            "gravity_acceleration2" => Var::GravityY,
            "gravity_acceleration3" => Var::GravityZ,
            "gravity_acceleration_norm" => Var::GravityNorm,
            "mass" => Var::Mass,
            "propellant_mass" => Var::PropellantMass,
            "temperature" => Var::Temperature,
            "pressure" => Var::Pressure,
            "density" => Var::Density,
            "mach_number" => Var::Mach,
            "dynamic_pressure" => Var::DynamicPressure,
            "alpha" => Var::AlphaDeg,
            "euler_angles_roll" => Var::Roll,
            "euler_angles_yaw" => Var::Yaw,
            "euler_angles_pitch" => Var::Pitch,
            _ => return None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_unique_and_round_trip() {
        for (i, v) in Var::ALL.iter().enumerate() {
            assert_eq!(v.index(), i);
            assert_eq!(Var::from_key(v.key()), Some(*v));
        }
        let mut keys: Vec<_> = Var::ALL.iter().map(|v| v.key()).collect();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), N_VARS);
    }

    #[test]
    fn units_follow_the_key_suffix() {
        assert_eq!(Var::SensedAcceleration.unit(), "m/s²");
        assert_eq!(Var::VelocityInertialNorm.unit(), "m/s");
        assert_eq!(Var::Density.unit(), "kg/m³");
        assert_eq!(Var::MassFlow.unit(), "kg/s");
        assert_eq!(Var::Mass.unit(), "kg");
        assert_eq!(Var::Thrust.unit(), "N");
        assert_eq!(Var::Temperature.unit(), "K");
        assert_eq!(Var::Time.unit(), "s");
        assert_eq!(Var::Latitude.unit(), "deg");
        assert_eq!(Var::Mach.unit(), "-");
        assert_eq!(Var::Eccentricity.unit(), "-");
        assert_eq!(Var::SpecificEnergy.unit(), "J/kg");
        assert_eq!(Var::HeatFluxFreeMolecular.unit(), "W/m²");
        assert_eq!(Var::HeatLoad.unit(), "J/m²");
        assert_eq!(Var::AngularMomentum.unit(), "m²/s");
    }
}

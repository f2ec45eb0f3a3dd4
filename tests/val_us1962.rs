//! val: 1962 U.S. Standard Atmosphere against published table values.
//!
//! Below 51 km the 1962 and 1976 standards are identical; the values here are
//! the standard's tables at geometric altitude (r0 = 6,356,766 m), printed to
//! six digits. Tolerance budget: temperature 2e-3 K (printed digits),
//! pressure and density 2e-5 relative (printed digits), sound speed 1e-5.

use post_opt::models::atmosphere::Us1962;

#[test]
fn matches_published_tables() {
    let atm = Us1962::new(Us1962::STANDARD_R0_M);
    // z [m], T [K], p [Pa], rho [kg/m3], a [m/s]
    let table = [
        (0.0, 288.150, 101_325.0, 1.225_00, 340.294),
        (5_000.0, 255.676, 54_048.3, 0.736_429, 320.545),
        (10_000.0, 223.252, 26_499.9, 0.413_510, 299.532),
        (20_000.0, 216.650, 5_529.31, 0.088_909_7, 295.069),
        (30_000.0, 226.509, 1_197.03, 0.018_410_1, 301.709),
        (40_000.0, 250.350, 287.143, 0.003_995_66, 317.189),
    ];
    for (z, t, p, rho, a) in table {
        let s = atm.at(z);
        assert!(
            (s.temperature_k - t).abs() < 2e-3,
            "T at {z}: {}",
            s.temperature_k
        );
        assert!(
            (s.pressure_pa / p - 1.0).abs() < 2e-5,
            "p at {z}: {}",
            s.pressure_pa
        );
        assert!(
            (s.density_kgpm3 / rho - 1.0).abs() < 2e-5,
            "rho at {z}: {}",
            s.density_kgpm3
        );
        assert!(
            (s.speed_of_sound_mps / a - 1.0).abs() < 1e-5,
            "a at {z}: {}",
            s.speed_of_sound_mps
        );
    }
}

#[test]
fn upper_layers_follow_the_1962_temperature_profile() {
    let atm = Us1962::new(Us1962::STANDARD_R0_M);
    // Isothermal 180.65 K between 79 km geopotential and 90 km geometric.
    assert!((atm.at(85_000.0).temperature_k - 180.65).abs() < 1e-9);
    // Molecular-scale temperature linear in geometric altitude above 90 km.
    for (z, t) in [
        (95_000.0, 195.65),
        (100_000.0, 210.65),
        (120_000.0, 360.65),
        (200_000.0, 1_400.65),
    ] {
        assert!((atm.at(z).temperature_k - t).abs() < 1e-9, "T at {z}");
    }
    // Pressure falls monotonically through every layer boundary.
    let mut last = f64::INFINITY;
    for k in 0..700 {
        let p = atm.at(k as f64 * 1_000.0).pressure_pa;
        assert!(p < last && p > 0.0, "p at {k} km");
        last = p;
    }
}

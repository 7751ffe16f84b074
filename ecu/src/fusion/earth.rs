//! Earth model for the local-level (NED) mechanisation: WGS-84 radii of curvature, normal gravity, Earth
//! rotation and transport rate in NED, and the chi-square quantiles of the gates.

use crate::geodesy::{WGS84_A, WGS84_E2};
use nalgebra::Vector3;

/// Earth rotation rate (WGS-84), rad/s.
pub const OMEGA_IE_RADPS: f64 = 7.292_115e-5;

/// Meridian radius R_M = a (1 - e^2) / (1 - e^2 sin^2 L)^1.5 and prime-vertical radius
/// R_N = a / sqrt(1 - e^2 sin^2 L), m.
pub fn radii(lat_rad: f64) -> (f64, f64) {
    let s = lat_rad.sin();
    let d = 1.0 - WGS84_E2 * s * s;
    (WGS84_A * (1.0 - WGS84_E2) / (d * d.sqrt()), WGS84_A / d.sqrt())
}

/// Normal gravity magnitude (Somigliana on the ellipsoid, free-air gradient -3.086e-6 s^-2 with height),
/// m/s^2, pointing down (NED +z).
pub fn gravity_mps2(lat_rad: f64, alt_m: f64) -> f64 {
    let s2 = lat_rad.sin().powi(2);
    let g0 = 9.780_325_335_9 * (1.0 + 0.001_931_852_652_41 * s2) / (1.0 - WGS84_E2 * s2).sqrt();
    g0 - 3.086e-6 * alt_m
}

/// Earth rate in NED at latitude L: omega_ie^n = w_e [cos L, 0, -sin L].
pub fn omega_ie_ned(lat_rad: f64) -> Vector3<f64> {
    let (s, c) = lat_rad.sin_cos();
    Vector3::new(OMEGA_IE_RADPS * c, 0.0, -OMEGA_IE_RADPS * s)
}

/// Transport rate (rotation of NED over the ellipsoid):
/// omega_en^n = [v_E / (R_N + h), -v_N / (R_M + h), -v_E tan L / (R_N + h)].
pub fn omega_en_ned(lat_rad: f64, alt_m: f64, vel_ned: &Vector3<f64>) -> Vector3<f64> {
    let (rm, rn) = radii(lat_rad);
    Vector3::new(vel_ned.y / (rn + alt_m), -vel_ned.x / (rm + alt_m), -vel_ned.y * lat_rad.tan() / (rn + alt_m))
}

/// Standard normal quantile for p in (0.5, 1) (Abramowitz & Stegun 26.2.23, |error| < 4.5e-4).
fn normal_quantile(p: f64) -> f64 {
    let t = (-2.0 * (1.0 - p).ln()).sqrt();
    t - (2.515_517 + 0.802_853 * t + 0.010_328 * t * t) / (1.0 + 1.432_788 * t + 0.189_269 * t * t + 0.001_308 * t * t * t)
}

/// Chi-square quantile with `dof` degrees of freedom at probability p: exact for 1 (z_{(1+p)/2}^2 up to
/// the normal-quantile approximation) and 2 (-2 ln(1 - p)), Wilson-Hilferty above.
pub fn chi2_quantile(dof: usize, p: f64) -> f64 {
    match dof {
        0 => 0.0,
        1 => normal_quantile(0.5 + 0.5 * p).powi(2),
        2 => -2.0 * (1.0 - p).ln(),
        k => {
            let k = k as f64;
            let z = normal_quantile(p);
            k * (1.0 - 2.0 / (9.0 * k) + z * (2.0 / (9.0 * k)).sqrt()).powi(3)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chi2_quantiles_match_tables() {
        // scipy.stats.chi2.ppf
        let cases = [(1, 0.95, 3.841), (2, 0.95, 5.991), (3, 0.95, 7.815), (1, 0.999, 10.828), (3, 0.9999, 21.108)];
        for (k, p, want) in cases {
            let got = chi2_quantile(k, p);
            assert!((got - want).abs() / want < 0.01, "chi2({k}, {p}) = {got}, want {want}");
        }
    }

    #[test]
    fn gravity_and_radii() {
        assert!((gravity_mps2(0.0, 0.0) - 9.780_325).abs() < 1e-5);
        assert!((gravity_mps2(core::f64::consts::FRAC_PI_2, 0.0) - 9.832_184).abs() < 1e-5);
        let (rm, rn) = radii(0.0);
        assert!((rn - WGS84_A).abs() < 1e-6 && (rm - 6_335_439.327).abs() < 1e-2);
    }
}

//! WGS-84 geodesy in f64: geodetic <-> ECEF <-> local NED at a reference point.
//!
//! Checked against pymap3d (`ecu/core/scripts/make_golden_geodesy.py` -> `ecu/core/tests/golden/geodesy.json`).
//! Angles in radians, heights ellipsoidal in metres.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// WGS-84 semi-major axis, m.
pub const WGS84_A: f64 = 6_378_137.0;
/// WGS-84 flattening.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
/// First eccentricity squared, e^2 = f (2 - f).
pub const WGS84_E2: f64 = WGS84_F * (2.0 - WGS84_F);

/// Geodetic coordinates on WGS-84 (serialised as `{ lat_rad, lon_rad, alt_m }`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Geodetic {
    /// Latitude, rad.
    pub lat_rad: f64,
    /// Longitude, rad.
    pub lon_rad: f64,
    /// Ellipsoidal height, m.
    pub alt_m: f64,
}

impl Geodetic {
    /// From degrees (the CSV edge).
    pub fn from_deg(lat_deg: f64, lon_deg: f64, alt_m: f64) -> Self {
        Self { lat_rad: lat_deg.to_radians(), lon_rad: lon_deg.to_radians(), alt_m }
    }
}

/// Prime-vertical radius of curvature N(lat) = a / sqrt(1 - e^2 sin^2 lat).
pub fn prime_vertical_radius(lat_rad: f64) -> f64 {
    let s = lat_rad.sin();
    WGS84_A / (1.0 - WGS84_E2 * s * s).sqrt()
}

/// Geodetic -> ECEF: x = (N + h) cos(lat) cos(lon), y = (N + h) cos(lat) sin(lon), z = (N (1 - e^2) + h) sin(lat).
pub fn geodetic_to_ecef(g: &Geodetic) -> Vector3<f64> {
    let n = prime_vertical_radius(g.lat_rad);
    let (sl, cl) = g.lat_rad.sin_cos();
    let (so, co) = g.lon_rad.sin_cos();
    Vector3::new((n + g.alt_m) * cl * co, (n + g.alt_m) * cl * so, (n * (1.0 - WGS84_E2) + g.alt_m) * sl)
}

/// ECEF -> geodetic by fixed-point iteration on the latitude (converges to machine precision within a
/// few iterations for any point outside the Earth's core region); the height uses the form
/// h = p cos(lat) + z sin(lat) - a sqrt(1 - e^2 sin^2 lat), accurate at every latitude including the poles.
pub fn ecef_to_geodetic(ecef: &Vector3<f64>) -> Geodetic {
    let (x, y, z) = (ecef.x, ecef.y, ecef.z);
    let p = x.hypot(y);
    let lon = y.atan2(x);
    let mut lat = z.atan2(p * (1.0 - WGS84_E2));
    for _ in 0..20 {
        let s = lat.sin();
        let n = WGS84_A / (1.0 - WGS84_E2 * s * s).sqrt();
        let next = (z + WGS84_E2 * n * s).atan2(p);
        let done = (next - lat).abs() < 1e-15;
        lat = next;
        if done {
            break;
        }
    }
    let (s, c) = lat.sin_cos();
    let h = p * c + z * s - WGS84_A * (1.0 - WGS84_E2 * s * s).sqrt();
    Geodetic { lat_rad: lat, lon_rad: lon, alt_m: h }
}

/// Rotation from ECEF to NED at (lat, lon): v_ned = R v_ecef.
pub fn ecef_to_ned_rotation(lat_rad: f64, lon_rad: f64) -> Matrix3<f64> {
    let (sl, cl) = lat_rad.sin_cos();
    let (so, co) = lon_rad.sin_cos();
    Matrix3::new(-sl * co, -sl * so, cl, -so, co, 0.0, -cl * co, -cl * so, -sl)
}

/// A local NED frame at a reference point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalNed {
    /// Reference point.
    pub origin: Geodetic,
    origin_ecef: Vector3<f64>,
    r_ned_ecef: Matrix3<f64>,
}

impl LocalNed {
    /// NED frame at `origin`.
    pub fn new(origin: Geodetic) -> Self {
        Self { origin, origin_ecef: geodetic_to_ecef(&origin), r_ned_ecef: ecef_to_ned_rotation(origin.lat_rad, origin.lon_rad) }
    }
    /// ECEF -> NED.
    pub fn ecef_to_ned(&self, ecef: &Vector3<f64>) -> Vector3<f64> {
        self.r_ned_ecef * (ecef - self.origin_ecef)
    }
    /// NED -> ECEF.
    pub fn ned_to_ecef(&self, ned: &Vector3<f64>) -> Vector3<f64> {
        self.r_ned_ecef.transpose() * ned + self.origin_ecef
    }
    /// Geodetic -> NED.
    pub fn geodetic_to_ned(&self, g: &Geodetic) -> Vector3<f64> {
        self.ecef_to_ned(&geodetic_to_ecef(g))
    }
    /// NED -> geodetic.
    pub fn ned_to_geodetic(&self, ned: &Vector3<f64>) -> Geodetic {
        ecef_to_geodetic(&self.ned_to_ecef(ned))
    }
}
